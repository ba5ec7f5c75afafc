/* Ray queries the baker needs, as a small ops table so the transfer code never names the
 * ray tracer (rt_embree.c fills it with Embree 3; a test may fill it with a fault or a
 * brute-force tracer). A scene is immutable once built and safe to query from many
 * threads at once. Coordinates in metres; triangles are two-sided. */
#ifndef LUX_RT_H
#define LUX_RT_H

#include <stdint.h>

#include "../core/status.h"

typedef struct rt_ops {
    /* 1 when the open segment from -> to hits a triangle (ends excluded by a small
     * relative margin), else 0. */
    int (*occluded)(void *impl, const float from[3], const float to[3]);
    /* Nearest hit along org + t dir (dir unit, 0 < t < tmax): 1 and *t, *tri, or 0. */
    int (*intersect)(void *impl, const float org[3], const float dir[3], float tmax, float *t,
                     uint32_t *tri);
    void (*destroy)(void *impl);
} rt_ops;

typedef struct lux_rt {
    const rt_ops *ops;
    void *impl;
} lux_rt;

static inline int rt_occluded(const lux_rt *rt, const float from[3], const float to[3])
{
    return rt->ops->occluded(rt->impl, from, to);
}

static inline int rt_intersect(const lux_rt *rt, const float org[3], const float dir[3],
                               float tmax, float *t, uint32_t *tri)
{
    return rt->ops->intersect(rt->impl, org, dir, tmax, t, tri);
}

/* Release the scene (safe on a zeroed lux_rt). */
void rt_destroy(lux_rt *rt);

/* Build an Embree scene over verts (size 3*nverts) and tris (size 3*ntris); the arrays are
 * copied. Errors: LUX_EINVAL (no triangles), LUX_ENOMEM / LUX_EIO (Embree device or build
 * failure, message in the diag). */
lux_status rt_embree_create(const float *verts, uint32_t nverts, const uint32_t *tris,
                            uint32_t ntris, lux_rt *rt, lux_diag *d);

#endif
