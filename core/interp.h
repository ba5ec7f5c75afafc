/* Interpolation of per-cache values at surface points, with the thesis' weights
 * (eq. 2.15-2.18): w(x, c) = K(dist(x, c) / r_c) * max(0, n_c . n_x)^2, K(t) = 2t^3 -
 * 3t^2 + 1 for t <= 1 else 0, dist(x, c) = |(x - c) + sigma ((x - c) . n_c) n_c|, sigma =
 * 2; value(x) = sum_c w v_c / sum_c w. A uniform grid over the caches answers "which
 * caches can reach x" in O(1) cells; its memory is caller-owned (arena at runtime). */
#ifndef LUX_INTERP_H
#define LUX_INTERP_H

#include <stddef.h>
#include <stdint.h>

#include "status.h"
#include "venue.h"

#define INTERP_SIGMA 2.0

/* Reach (issue 15: "reachable without crossing geometry"). The bake casts LUX_REACH_DIRS
 * rays from each cache, in its tangent plane (interp_reach_frame) at angles 2 pi k / K,
 * lifted off the surface (bake/caches.c), out to its radius, and keeps one byte per
 * direction: b < 255 the ray met geometry at (b + 0.5) / 255 of the radius, 255 nothing
 * within it. The reach polygon joins the hit points of neighbouring directions (exact for
 * a straight wall: 1/reach is linear in the direction); a point past its edge by e gets
 * the cache's weight times 1 - smoothstep(0, INTERP_REACH_SOFT r, e), never below
 * INTERP_REACH_FLOOR, so a point every cache is cut from still takes light (their plain
 * blend) and a dark side is never lit by a cache behind a wall it can reach. */
#define LUX_REACH_DIRS 12
#define LUX_REACH_CLEAR 255u
#define INTERP_REACH_SOFT 0.1
#define INTERP_REACH_FLOOR 1e-6

/* The tangent frame of normal n the reach directions use (the renderer's GLSL and the
 * splat shader use the same): t1 = unit(n x (|n_x| < 0.9 ? x : y)), t2 = n x t1. */
void interp_reach_frame(const float n[3], double t1[3], double t2[3]);

/* Reach direction k (0..LUX_REACH_DIRS-1) in the frame t1, t2 of interp_reach_frame:
 * cos(2 pi k / K) t1 + sin(2 pi k / K) t2, from the same table interp_reach reads. */
void interp_reach_dir(const double t1[3], const double t2[3], int k, double dir[3]);

/* The byte for a probe that met geometry at distance t (INFINITY: none) of radius r. */
uint8_t interp_reach_code(double t, double r);

/* The distance from cache c within which interp_reach is 1 whatever the direction
 * (INFINITY when nothing stops it, or reach is NULL): the shortest reach times cos(15 deg),
 * the polygon's inner radius. The renderer skips the rule for tiles wholly inside it. */
double interp_reach_safe(const lux_cache *c, const uint8_t *reach);

/* The reach factor of cache c (reach: its LUX_REACH_DIRS bytes; NULL: 1) at point x, in
 * [INTERP_REACH_FLOOR, 1]: 1 inside the reach polygon. */
double interp_reach(const lux_cache *c, const uint8_t *reach, const float x[3]);

/* The weight of cache c at point x with unit normal nx (0 when out of reach). */
double interp_weight(const lux_cache *c, const float x[3], const float nx[3]);

/* The one rule for "does cache c belong to this surface point seen from this side", shared
 * by the bake's gather (bake/transfer.c), the renderer (its GLSL mirrors it: render/rnd_glsl.c),
 * painting (core/paint.c) and measure: c (its part key ckey) belongs to point x (key key)
 * seen from the side of unit normal nx (the side facing the eye, or the side measure
 * names) when both lie on one part (core/parts.h: edge-connected triangles of one
 * material; a venue without parts compares lux_surface.owner) and on that side (n_c . nx
 * > 0); then its weight is interp_weight, else 0. Caches of a rug never light the floor
 * under it, nor a desk's the chair pushed against it. The winding plays no part. */
double interp_weight_on(const lux_cache *c, uint32_t ckey, uint32_t key, const float x[3],
                        const float nx[3]);

/* interp_weight times interp_reach: the weight of cache c (its reach bytes, NULL: none)
 * with the reach rule; for key UINT32_MAX any part, else only part key (as above). */
double interp_weight_reach(const lux_cache *c, const uint8_t *reach, uint32_t ckey,
                           uint32_t key, const float x[3], const float nx[3]);

/* The owner of surface s (s itself when surfaces is NULL). */
static inline uint32_t interp_owner(const lux_surface *surfaces, uint32_t s)
{
    return surfaces != NULL ? surfaces[s].owner : s;
}

typedef struct interp_grid {
    float lo[3];             /* grid origin, m */
    float cell;              /* cell edge, m (>= the largest cache radius) */
    uint32_t dim[3];         /* cells per axis */
    uint32_t *start;         /* (size ncells+1) first item of each cell */
    uint32_t *items;         /* (size ncaches) cache indices grouped by cell */
    const lux_cache *caches; /* not owned */
    uint32_t ncaches;
    const lux_surface *surfaces; /* owners for interp_at_on (NULL after build: each surface
                                    its own; callers set v->surfaces) */
    const uint32_t *cache_part;  /* the caches' parts (lux_venue.cache_part; NULL: owners) */
    const uint8_t *reach;        /* the caches' reach (lux_venue.cache_reach, LUX_REACH_DIRS
                                    bytes each; NULL: no reach rule) */
} interp_grid;

/* The reach bytes of cache i of g (NULL when g has none). */
static inline const uint8_t *interp_cache_reach(const interp_grid *g, uint32_t i)
{
    return g->reach != NULL ? g->reach + (size_t)i * LUX_REACH_DIRS : NULL;
}

/* The part key of cache i of g, as interp_weight_on compares it. */
static inline uint32_t interp_cache_key(const interp_grid *g, uint32_t i)
{
    return g->cache_part != NULL ? g->cache_part[i]
                                 : interp_owner(g->surfaces, g->caches[i].surface);
}

/* Bytes interp_grid_build needs for these caches (0 when a cache has a non-finite
 * position or a radius that is not positive and finite: the build refuses them). The grid
 * has at most 4 ncaches + 64 cells: scattered caches get a cell larger than any radius. */
size_t interp_grid_bytes(const lux_cache *caches, uint32_t ncaches);

/* Build the grid in mem[0..bytes) (mem aligned to 4 bytes; caches must outlive g).
 * Errors: LUX_ENOMEM (bytes too small), LUX_EINVAL (bad cache, NULL or misaligned mem). */
lux_status interp_grid_build(interp_grid *g, const lux_cache *caches, uint32_t ncaches,
                             void *mem, size_t bytes);

/* Give g the venue's surfaces and parts (v->cache_part, may be NULL), whose keys
 * interp_at_on compares, and its caches' reach (v->cache_reach, may be NULL), which
 * interp_at, interp_at_on, interp_at_seen and interp_weights apply (LUX_OK; chains in
 * start-up expressions). */
lux_status interp_grid_owners(interp_grid *g, const lux_venue *v);

/* Interpolate values (value of cache i, channel k at values[i*stride + k], k < nvals) at
 * x with normal nx into out[0..nvals). Returns the weight sum (0: no cache reaches x,
 * out left 0). */
double interp_at(const interp_grid *g, const float x[3], const float nx[3],
                 const float *values, int stride, int nvals, double *out);

/* The caches reaching x (normal nx) and their weights, not normalised: the first cap of
 * them into idx and w (caller's arrays), their weight sum into *wsum. Returns how many
 * reach x (more than cap means some were left out of idx, w and *wsum). For gathers that
 * want the weights themselves (bake/grids.c), so one pass serves every luminaire. */
uint32_t interp_weights(const interp_grid *g, const float x[3], const float nx[3],
                        uint32_t *idx, double *w, uint32_t cap, double *wsum);

/* interp_at with interp_weight_on: only the caches of part `key` (parts_tri_key of the
 * point's triangle) count; where none of them reaches x (a sliver thinner than the cache
 * spacing), the caches of any surface on that side do. A side with no cache near at all (the back of a closed slab) stays
 * dark: light is never borrowed from the other side. The renderer's GLSL applies the
 * same two steps. Returns the weight sum used (0: none reaches). */
double interp_at_on(const interp_grid *g, uint32_t key, const float x[3],
                    const float nx[3], const float *values, int stride, int nvals,
                    double *out);

/* interp_at_on for a point seen from eye (the renderer's rule, its GLSL mirrors it):
 * where no cache on nx's side reaches x (a pixel seeing into a closed pocket through a
 * crack between two faces: a window sill's inside past its front face's edge), the caches
 * in reach whose normal faces the eye, weighted K(t) (n_c . v)^2 with v the unit vector
 * from x to eye. A surface seen from outside a closed room stays dark: the caches there
 * face into the room. Returns the weight sum used (0: none). */
double interp_at_seen(const interp_grid *g, uint32_t key, const float x[3],
                      const float nx[3], const float eye[3], const float *values, int stride,
                      int nvals, double *out);

/* Squared distance from p to triangle a, b, c; the triangle's unit normal (of that corner
 * order) into n, 0 when degenerate. */
double interp_tri_dist2(const float p[3], const float *a, const float *b, const float *c,
                        double n[3]);

/* The triangle of v nearest to x, as interp_surface_at chooses it (UINT32_MAX: none). */
uint32_t interp_tri_at(const lux_venue *v, const float x[3], const float nx[3], double *dist);

/* The surface of the triangle of v nearest to x (point-triangle distance; of those within
 * a micrometre of the nearest, the one whose plane best faces nx either way), its distance
 * in *dist; UINT32_MAX when v has no triangles. Brute force over v's triangles: for single
 * queries (measure), not per pixel. */
uint32_t interp_surface_at(const lux_venue *v, const float x[3], const float nx[3],
                           double *dist);

/* Distance from x to the nearest cache centre, and that cache's index (lowest index on a
 * tie). Only caches within g->cell of x are considered: returns UINT32_MAX (and *dist =
 * INFINITY) when there are none that close. */
uint32_t interp_nearest(const interp_grid *g, const float x[3], double *dist);

/* 1 when some cache c has |x - c| <= r_c (DESIGN.md: `measure` at a point farther than
 * one cache radius from every cache is bad input), else 0. */
int interp_covered(const interp_grid *g, const float x[3]);

#endif
