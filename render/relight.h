/* Relighting cache for a fixed view (issue 16's frame rate): a deep framebuffer in the
 * manner of lighting previewers (Pixar's Lpics; Ragan-Kelley et al., Lightspeed, 2007).
 * A preview is mostly re-rendered with new LEVELS on the same view (painting, solving,
 * fades, serve), and the lit frame is linear in them:
 *   L(p) = rho(p)/pi (sum_i w_i(p) E_i + sum_j level_j colour_j f_j(p))
 * with E the caches' bounced light the caller passes (rnd_frame.E), w_i(p) the renderer's
 * blend of those caches at pixel p and f_j(p) luminaire j's direct illuminance at level 1
 * (render/direct.c: its distribution, inverse square, cosine, shadow map).
 *   build   (the first lit frame of a view, or when the view, the size, the venue or the
 *           shadow maps change) one cache-only frame of the renderer gives the G-buffer and
 *           its tile lists; the blend weights are evaluated on the CPU with the tiled
 *           shader's rule (own owner and side, else any surface on that side; normalised),
 *           per renderer tile and pixel; f_j(p) comes from the direct shader itself, three
 *           luminaires a pass (one per colour channel, level 1, no reflectance) for every
 *           luminaire that has a map, kept per 8 x 8 tile only where it is not zero.
 *           Weights and f_j are stored as fp16 (f_j relative to its tile's largest value:
 *           rounding 2^-12 relative), rho/pi and the mask per pixel as read.
 *   frame   (every lit frame with per-pixel direct light on a view the cache holds) the
 *           sums above in single-threaded loops on the CPU, then the renderer's tone mapping
 *           (core/tonemap.h) and markers: no GL pass at all.
 * Everything lives in the block given to rlt_open: nothing is allocated after it. A view
 * whose cache does not fit the block is rendered by the full path instead, and
 * rlt_fallback says why once. rnd_render uses the cache by itself once rlt_open attached
 * it (callers keep calling rnd_render); rnd_pixel reads the relit frame. */
#ifndef LUX_RELIGHT_H
#define LUX_RELIGHT_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"
#include "../core/view.h"

struct rnd_ctx;
struct rdir_ctx;
struct rnd_frame;

#define RLT_TILE 8u /* side of a direct-light block, pixels */

typedef struct rlt_dblock {  /* f_j on one 8 x 8 tile */
    uint32_t tile;           /* tile index, row-major over the image in GL rows */
    uint16_t lum, pad;       /* luminaire */
    float scale;             /* largest value of the tile, lux */
    uint32_t pad2;           /* (144 bytes: blocks are carved 16-aligned, back to back) */
    uint16_t v[RLT_TILE * RLT_TILE]; /* fp16 of value / scale, row-major in the tile */
} rlt_dblock;

typedef struct rlt_ctx {
    struct rnd_ctx *r;
    struct rdir_ctx *D;
    uint32_t cap_w, cap_h, nlum;
    float *rho;            /* (size 3 * pixels) rho / pi, 0 off the surface */
    float *lin;            /* (size 3 * pixels) the last relit frame, linear RGB cd/m^2 */
    uint8_t *mask;         /* (size pixels) 1 on a surface */
    float *nrm;            /* (size 4 * cap_w * RND_STRIP) build scratch: G-buffer normals */
    float *acc;            /* (size 3 * 4096) one renderer tile's planar sums */
    float *lc;             /* (size 3 * nlum) this frame's level x colour */
    uint32_t *cursor;      /* (size renderer tiles) build scratch */
    uint32_t *btab;        /* (size 2 * renderer tiles) offset, count in bidx per tile */
    unsigned char *pool;   /* per-view data: bidx, bw, blocks */
    size_t pool_bytes, pool_used;
    uint32_t *bidx;        /* caches of each renderer tile, as its tile list */
    uint16_t *bw;          /* fp16 weights: per tile entry, ts x ts pixels */
    rlt_dblock *blk;       /* f_j blocks */
    uint32_t nblk;
    uint32_t *bord;        /* blocks in tile order */
    uint32_t *bstart;      /* (size 8x8 tiles + 1) first of each tile's blocks in bord */
    /* the view held */
    int valid, failed, building;
    view_cam cam;
    const void *venue;
    uint64_t maps_gen;     /* the shadow maps' generation the cache was built with */
    uint32_t w, h, ts, tx, ty;
    /* figures */
    double build_ms;       /* wall clock of the last build */
    size_t view_bytes;     /* pool bytes the view needs (also when it did not fit) */
    uint32_t passes;       /* direct passes of the last build */
    uint32_t builds;       /* views built since rlt_open */
    double ms_sum, ms_logavg, ms_map; /* the last frame's sums, log-average, tone map (wall) */
    char why[200];         /* why the last view fell back to the full path */
    int why_new;           /* why not yet reported by rlt_fallback */
} rlt_ctx;

/* Bytes of the block for frames up to w x h besides the per-view pool (rlt_open's bytes
 * = this + the pool). */
size_t rlt_fixed_bytes(uint32_t w, uint32_t h, uint32_t nlum);

/* Attach a relighting cache to r (rnd_set_venue done) and D (rdir_open done, attached to
 * r) in mem[0..bytes). Errors: LUX_ENOMEM (bytes below rlt_fixed_bytes). */
lux_status rlt_open(rlt_ctx *L, struct rnd_ctx *r, struct rdir_ctx *D, void *mem,
                    size_t bytes, lux_diag *d);

/* For rnd_render (lit mode, per-pixel direct): the frame from the cache, building it for
 * a new view; *done 0 when the full path must render it (the cache does not fit, or the
 * renderer could not bin the view's caches into tiles). r->tm must be set. */
lux_status rlt_frame(rlt_ctx *L, const view_cam *cam, const struct rnd_frame *f, int *done,
                     lux_diag *d);

/* The last relit frame at (x, y), as rnd_pixel. */
int rlt_pixel(const rlt_ctx *L, uint32_t x, uint32_t y, float rgba[4]);

/* 1 when the cache holds view cam as built (same venue and shadow maps): its per-pixel
 * blend weights, rho/pi and mask stand for the view's G-buffer (painting reads them). */
int rlt_holds(const rlt_ctx *L, const view_cam *cam);

/* The caches whose blend weight at pixel (x, y) of the view held is not 0, and their
 * weights (normalised per pixel as the renderer blends, fp16-rounded: 2^-11 relative):
 * their count, or max + 1 when more than max have one. (x, y) must be in the view. */
uint32_t rlt_weights_at(const rlt_ctx *L, uint32_t x, uint32_t y, uint32_t max, uint32_t *idx,
                        double *w);

/* Drop the view held (the next lit frame builds again). */
void rlt_invalidate(rlt_ctx *L);

/* Why the last view was not relit from the cache, once per new reason; NULL otherwise. */
const char *rlt_fallback(rlt_ctx *L);

void rlt_close(rlt_ctx *L);

#endif
