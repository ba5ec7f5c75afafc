/* Four-double vectors for the runtime's hot loops (the rank-k products of core/sop.c and
 * the Gram of core/sopn.c), in GCC's vector extension: plain SSE2 pairs by default and,
 * on x86-64, a second copy of each LUX_CLONES function for AVX2 picked when the CPU has
 * it. -std=c11 contracts no a * b + c into an FMA, and both copies do the same operations
 * in the same order, so the results are the same bits on either. */
#ifndef LUX_SIMD_H
#define LUX_SIMD_H
#include <string.h>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define LUX_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define LUX_CLONES
#endif

/* the helpers below are static inline: no call passes a vector, so the ABI note is moot */
#pragma GCC diagnostic ignored "-Wpsabi"

typedef double lux_v4d __attribute__((vector_size(32)));
typedef float lux_v4f __attribute__((vector_size(16)));

static inline lux_v4d lux_ld4f(const float *p)
{
    lux_v4f f;
    memcpy(&f, p, sizeof f);
    return __builtin_convertvector(f, lux_v4d);
}
static inline lux_v4d lux_ld4(const double *p)
{
    lux_v4d d;
    memcpy(&d, p, sizeof d);
    return d;
}
static inline void lux_st4(double *p, lux_v4d d) { memcpy(p, &d, sizeof d); }
static inline lux_v4d lux_set4(double a) { return (lux_v4d){a, a, a, a}; }
static inline double lux_hsum4(lux_v4d v) { return (v[0] + v[1]) + (v[2] + v[3]); }

/* a . b for float a and double b (len), four lanes then the tail. */
static inline double lux_dot_fd(const float *a, const double *b, size_t len)
{
    lux_v4d acc = lux_set4(0);
    size_t i = 0;
    for (; i + 4 <= len; i += 4)
        acc += lux_ld4f(a + i) * lux_ld4(b + i);
    double t = lux_hsum4(acc);
    for (; i < len; i++)
        t += (double)a[i] * b[i];
    return t;
}

#endif
