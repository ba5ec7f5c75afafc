/* A small deterministic generator (splitmix64) for reproducible bakes: the same --seed
 * gives the same caches and rays whatever the thread count, because every stream is
 * seeded from (seed, stream index) rather than shared. */
#ifndef LUX_RNG_H
#define LUX_RNG_H

#include <stdint.h>

typedef struct bake_rng {
    uint64_t s;
} bake_rng;

static inline uint64_t rng_next(bake_rng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, 1). */
static inline double rng_uniform(bake_rng *r)
{
    return (double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

static inline bake_rng rng_stream(uint64_t seed, uint64_t stream)
{
    bake_rng r = {seed * 0x2545F4914F6CDD1Dull ^ (stream + 0x632BE59BD9B4E019ull)};
    rng_next(&r);
    return r;
}

#endif
