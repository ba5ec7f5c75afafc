/* Connected parts of a venue's surfaces (issue 15: "a cache belongs to the surface it
 * shades"). A part is a set of triangles of one owner (lux_surface.owner: one material)
 * joined across the edges exactly two of them share, the corners welded by position (the
 * winding and the vertex numbering play no part): a chair's leg, a desk top, the five
 * groups of one stage floor when they share their edges. Two objects of one material that
 * only touch are two parts, also when they touch along a common edge (four triangles
 * meet there).
 * A part is named by its lowest triangle index; a cache's part is the part of the triangle
 * of its owner it lies on (the nearest, lowest index on a tie). The renderer, painting,
 * measure and the bake's gather blend only caches of the part they shade (core/interp.h).
 * Memory is the caller's: the runtime takes it from its arena while loading (core/lpv.c),
 * the bake from the heap. */
#ifndef LUX_PARTS_H
#define LUX_PARTS_H

#include <stddef.h>
#include <stdint.h>

#include "status.h"
#include "venue.h"

/* Scratch bytes parts_build needs at most for these counts (0 on overflow). */
size_t parts_scratch_bytes(uint32_t nverts, uint32_t ntris, uint32_t ncaches);

/* tri_part[t] (size v->ntris) and cache_part[i] (size v->ncaches) of v, scratch in
 * mem[0..bytes) (aligned to 8). A cache no triangle of its owner holds within a
 * millimetre (a venue built by hand) takes its owner's index. Errors: LUX_ENOMEM (bytes
 * too small), LUX_EINVAL (NULL arrays, a cache the grid refuses). */
lux_status parts_build(const lux_venue *v, uint32_t *tri_part, uint32_t *cache_part, void *mem,
                       size_t bytes);

/* The part key of a point on triangle t of v (its part; its surface's owner when v has no
 * parts), and of cache i: the keys the blending rule compares. */
static inline uint32_t parts_tri_key(const lux_venue *v, uint32_t t)
{
    return v->tri_part != NULL ? v->tri_part[t] : v->surfaces[v->tri_surface[t]].owner;
}
static inline uint32_t parts_cache_key(const lux_venue *v, uint32_t i)
{
    return v->cache_part != NULL ? v->cache_part[i] : v->surfaces[v->caches[i].surface].owner;
}

#endif
