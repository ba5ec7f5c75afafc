/* The render half of painting: paint_env callbacks (core/paint.h) that read a view's
 * G-buffer through the preview renderer and a painted PNG through libpng, into buffers
 * carved from a caller block at start-up. */
#ifndef LUX_RPAINT_H
#define LUX_RPAINT_H

#include "../core/paint.h"
#include "relight.h"
#include "rnd.h"

typedef struct rpaint_ctx {
    rnd_ctx *rnd;              /* not owned; must be opened for the largest view painted */
    uint32_t cap_w, cap_rows;  /* widest view, most G-buffer rows held at once */
    int image;                 /* 1 when sized for painted images (4*cap_w*cap_rows bytes) */
    float *pos, *nrm, *rho;    /* (size 4*cap_w*cap_rows each) the last G-buffer rows */
    uint8_t *rgba;             /* (size 4*cap_w*cap_rows, when image) the painted image */
    paint_reach_src src;       /* rpaint_relit's: the relighting cache's weights */
} rpaint_ctx;

/* Bytes rpaint_init needs for views up to w wide, holding up to rows G-buffer rows (a
 * stroke of radius R spans 2R + 2 rows; a painted image needs the view's full height),
 * with room for a painted image of w x rows when image is set. 48 bytes per pixel held,
 * plus 4 for an image. */
size_t rpaint_bytes(uint32_t w, uint32_t rows, int image);

/* Errors: LUX_ENOMEM (block too small). */
lux_status rpaint_init(rpaint_ctx *p, rnd_ctx *rnd, uint32_t w, uint32_t rows, int image,
                       void *mem, size_t bytes, lux_diag *d);

/* paint_gbuf_fn: rows [y0, y0+rows) of the G-buffer of view (at its own size) in venue v;
 * ctx is an rpaint_ctx. Errors: LUX_ERANGE when more rows are asked than it holds. */
lux_status rpaint_gbuf(void *ctx, const lux_venue *v, const lux_view *view, uint32_t y0,
                       uint32_t rows, paint_gbuf *out, lux_diag *d);

/* Rows [y0, y0+rows) of the view the relighting cache L holds (rlt_holds), without a GL
 * pass: pos .w (1 on a surface; pos xyz and nrm are not filled) and rho from the cache,
 * and out->reach its per-pixel blend weights, the renderer's own (within fp16 rounding of
 * the G-buffer path's weights). Errors: LUX_ERANGE (more rows than held), LUX_EINVAL (L
 * holds no view). */
lux_status rpaint_relit(rpaint_ctx *p, const rlt_ctx *L, uint32_t y0, uint32_t rows,
                        paint_gbuf *out, lux_diag *d);

/* paint_image_fn: read the PNG at path, which must be w x h (LUX_EFORMAT otherwise). */
lux_status rpaint_image(void *ctx, const char *path, uint32_t w, uint32_t h,
                        const uint8_t **rgba, lux_diag *d);

/* A paint_env using the two callbacks above. */
paint_env rpaint_env(rpaint_ctx *p, paint_work *work, const interp_grid *grid,
                     const paint_opts *opts);

#endif
