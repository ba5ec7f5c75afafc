/* Tile binning for the renderer's tiled shading (render/rnd.h), without GL: each cache joins
 * the list of every screen tile that the projection of its support box covers and whose
 * surface points it can reach from the front, judged by the tile bounds the G-buffer
 * reduction pass reads back (per tile the world box of its covered pixels and the cone of
 * their normals). The lists are then scattered into tile order as the entries fs_tiled
 * reads. No allocation: every array is the caller's. */
#ifndef LUX_RND_BIN_H
#define LUX_RND_BIN_H

#include <stddef.h>
#include <stdint.h>

#include "../core/venue.h"
#include "../core/view.h"

#define RND_ENTRY_TEXELS 4u /* a tile list entry: 4 RGBA32F texels (fs_tiled) */

typedef struct rnd_bins {
    /* in */
    const view_cam *cam;     /* the frame's camera: cam->w x cam->h pixels */
    double near;             /* its near plane (m along cam->fwd) */
    uint32_t ts;             /* tile side, pixels */
    const float *bounds;     /* (size 12 tiles) tile bounds, tiles in row order, nt of them:
                                lo at 4 t (w: covered pixels), hi at 4 (nt + t), cone at
                                4 (2 nt + t) (unit axis, least cosine to it; w <= 0: none) */
    const lux_cache *caches; /* (size ncaches) */
    uint32_t ncaches;
    uint32_t cap;            /* room in list */
    uint32_t *tab;           /* (size 2 tiles) out: each tile's first entry and count */
    uint32_t *list;          /* (size cap) out: the tiles each cache reaches, cache by cache */
    uint32_t *ccount;        /* (size ncaches) out: how many of list each cache has */
    /* out (set only when the lists fit) */
    uint32_t tx, ty;         /* tiles across and down */
    uint32_t used;           /* entries kept */
    uint32_t raw;            /* entries of the rectangles before culling by tile bounds */
} rnd_bins;

/* Tile rectangle rect = {x0, y0, x1, y1} (inclusive, tiles of side ts) that holds the
 * projection of cache c's support box (half-extents 1.01 r along two tangents, 1.01 r /
 * (1 + sigma) along the normal) with a pixel of margin, clipped to the image; 0 when it is
 * off screen or wholly behind the near plane. A box whose seen part does not project to a
 * finite rectangle takes the whole image. */
int rnd_bin_rect(const view_cam *cam, double near, uint32_t ts, const lux_cache *c,
                 int32_t rect[4]);

/* 1 when cache c can give weight to a point of tile t (of nt): some covered point lies in the
 * support's sphere (radius r) and slab (|d . n| < r / (1 + sigma)), and some normal there
 * faces the cache's (the cone test). */
int rnd_bin_keeps(const float *bounds, size_t nt, size_t t, const lux_cache *c);

/* Bin b->caches: b->list gets, cache by cache, the tiles of its rectangle it keeps, b->tab
 * each tile's count and the running offset of its entries in tile order. Returns 1 when
 * they fit b->cap (tx, ty, used, raw set), 0 when not. */
int rnd_bin_lists(rnd_bins *b);

/* The farthest point of tile t's world box (of nt) from p, squared. */
double rnd_bin_far2(const float *bounds, size_t nt, size_t t, const float p[3]);

/* Scatter the lists of a successful rnd_bin_lists into tile order: b->used entries of
 * RND_ENTRY_TEXELS x 4 floats at out, within a tile in cache order: centre, radius; normal,
 * vals[4 c]; vals[4 c + 1..3], the cache's part key; its reach (rnd_reach_pack, the radius
 * stored negative when the tile is not wholly within safe[c] and the rule applies). v holds
 * the caches and their reach; b->tab's counts are used as cursors and left as they were. */
void rnd_bin_entries(const rnd_bins *b, const lux_venue *v, const float *vals,
                     const double *safe, float *out);

/* A cache's LUX_REACH_DIRS reach bytes (NULL: none) as the shaders read them: 3 bytes an
 * integer-valued float (exact in float), all -1 for none or all clear (factor 1). */
void rnd_reach_pack(const uint8_t *b, float o[4]);

#endif
