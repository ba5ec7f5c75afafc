/* Cache placement, independent of any viewpoint: area-proportional random samples over
 * every triangle side that light can reach, thinned to a Poisson-disk set under the
 * thesis' symmetric normal-aware distance (eq. 2.18-2.19), so creased and curved regions
 * keep more caches; every surface above a small area gets at least one. A hash grid over
 * cache positions answers neighbour queries for placement and for interpolation.
 * Triangles are two-sided: a side gets caches when light can reach it -- a luminaire sees
 * it directly, or probe rays from a side already reached hit it (a flood from the lit
 * sides); the outer faces of a closed room or the inside of a closed slab get none.
 * Touching and lying-on surfaces: a candidate point whose normal ray hits geometry
 * within CACHE_COVER_FRAC of the spacing lies under a rug, behind
 * a poster or a painting, inside a joint: it gets no cache (dark caches there would be
 * blended into what covers them). Caches of one surface keep the spacing among themselves
 * only, so a rug and the floor beside it are each covered up to their common edge. */
#ifndef LUX_CACHES_H
#define LUX_CACHES_H

#include <stdint.h>

#include "../core/status.h"
#include "../core/venue.h"
#include "import.h"
#include "rt.h"

/* Hash grid over points: chains through head/next; cells of edge `cell`. */
typedef struct cache_hash {
    float cell;
    uint32_t mask;         /* buckets - 1 (a power of two minus one) */
    int32_t *head;         /* (size mask+1) first item of each bucket, -1 empty */
    int32_t *next;         /* (size cap) next item in the same bucket, -1 end */
    uint32_t cap;
} cache_hash;

lux_status cache_hash_init(cache_hash *h, float cell, uint32_t cap);
void cache_hash_free(cache_hash *h);
/* Insert item i at position p (i < cap). */
void cache_hash_insert(cache_hash *h, uint32_t i, const float p[3]);
/* Cell coordinates of p. */
void cache_hash_cell(const cache_hash *h, const float p[3], int32_t c[3]);
/* First item of the bucket of cell c (-1 when empty); follow h->next. Items of other cells
 * may share a bucket: callers compare cells (cache_hash_cell) to skip them. */
int32_t cache_hash_first(const cache_hash *h, const int32_t c[3]);

/* The symmetric placement distance D(p, q) of eq. 2.19 (INFINITY for normals facing
 * apart). */
double cache_sym_dist(const float p[3], const float np[3], const float q[3],
                      const float nq[3]);

typedef struct cache_opts {
    double spacing;        /* m: minimum symmetric distance between caches */
    double radius_factor;  /* interpolation radius = radius_factor * spacing (0: 1.5) */
    double oversample;     /* candidates per spacing^2 of area (0: 8) */
    uint32_t seed;
    const float *lights;   /* (size 3*nlights) luminaire points for the side test */
    uint32_t nlights;
    /* appended: [material] sides = per surface, 0 auto (the flood decides), 1 (one side:
       the one a luminaire sees, else the one the flood reached, else the winding's
       front), 2 (both); NULL: all auto */
    const uint8_t *sides;  /* (size nsurfaces) */
    /* appended: 1 asks every light in turn whether it sees a side's probe point (the
       reference the tests hold the light tree to; slow at thousands of candidates) */
    int brute_seeds;
    /* appended: threads for the side test (0: 1); the caches do not depend on it */
    int threads;
} cache_opts;

typedef struct cache_set {
    uint32_t n;
    lux_cache *c;          /* (size n) */
    float *area;           /* (size n) surface area each cache stands for, m^2 */
    uint32_t sides_kept, sides_dropped; /* triangle sides with / without caches */
    uint32_t forced;       /* caches added so a small surface has one */
    /* appended: what the geometry decided against or beside the model's winding */
    uint32_t faces_flipped;   /* triangles with caches on their back side only */
    uint32_t faces_two_sided; /* triangles with caches on both sides */
    uint32_t covered;         /* candidate points dropped: covered by a surface lying on
                                 or touching them (within CACHE_COVER_FRAC of the spacing) */
    uint32_t coplanar_tris;   /* triangles with such a point under a parallel surface */
    double decide_s;          /* wall clock of the side flood, the covered and enclosed
                                 tests, the coverage pass and the caches' parts (what
                                 issue 15's decisions cost) */
    uint32_t *part;           /* (size n) the part each cache lies on (core/parts.h), as
                                 the runtime finds it when it loads the venue */
    uint8_t *reach;           /* (size n * LUX_REACH_DIRS) how far each cache reaches along
                                 its surface (core/interp.h), stored in the .lpv */
    double reach_s;           /* wall clock of the reach probes */
} cache_set;

#define CACHE_COVER_FRAC 0.25 /* covering surface nearer than this x spacing (<= 0.1 m) */

/* m->tri_part from m's geometry and owners (core/parts.h); caches_place and the gather
 * need it. Errors: LUX_ENOMEM. */
lux_status caches_mesh_parts(bake_mesh *m);

/* Place caches over mesh m (surfaces' rho copied into each cache; m->tri_part set), the
 * dart throwing and the coverage pass within each part. Errors: LUX_ENOMEM, LUX_EINVAL
 * (spacing not positive, nothing to place on). */
lux_status caches_place(const bake_mesh *m, const lux_rt *rt, const cache_opts *o,
                        cache_set *out, lux_diag *d);
void caches_free(cache_set *s);

#endif
