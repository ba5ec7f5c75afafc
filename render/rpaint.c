/* paint_env callbacks backed by the preview renderer and libpng; see rpaint.h. */
#include "rpaint.h"

#include <string.h>

#include "../core/arena.h"
#include "../core/photo.h"

size_t rpaint_bytes(uint32_t w, uint32_t rows, int image)
{
    size_t px = (size_t)w * rows;
    return 3 * arena_need(px * 4 * sizeof(float), 16) + arena_need(image ? px * 4 : 1, 16);
}

lux_status rpaint_init(rpaint_ctx *p, rnd_ctx *rnd, uint32_t w, uint32_t rows, int image,
                       void *mem, size_t bytes, lux_diag *d)
{
    memset(p, 0, sizeof *p);
    lux_arena a;
    arena_init(&a, mem, bytes, 0);
    size_t px = (size_t)w * rows;
    void *q[4];
    size_t sz[4] = {px * 16, px * 16, px * 16, image ? px * 4 : 1};
    for (int i = 0; i < 4; i++)
        if (arena_alloc(&a, sz[i], 16, &q[i]) != LUX_OK)
            return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "paint buffers: %zu bytes given, %zu "
                                "needed", bytes, rpaint_bytes(w, rows, image));
    p->rnd = rnd;
    p->cap_w = w;
    p->cap_rows = rows;
    p->image = image;
    p->pos = q[0];
    p->nrm = q[1];
    p->rho = q[2];
    p->rgba = q[3];
    return LUX_OK;
}

lux_status rpaint_gbuf(void *ctx, const lux_venue *v, const lux_view *view, uint32_t y0,
                       uint32_t rows, paint_gbuf *out, lux_diag *d)
{
    rpaint_ctx *p = ctx;
    view_cam cam;
    lux_status st = view_of(&cam, v, view, 0, 0, d);
    if (st != LUX_OK)
        return st;
    if (rows == 0)
        y0 = 0, rows = cam.h;
    if (cam.w > p->cap_w || rows > p->cap_rows)
        return lux_diag_set(d, LUX_ERANGE, 0, NULL,
                            "view '%s': painting needs %u rows of %u pixels, it was sized for "
                            "%u of %u", view->name, rows, cam.w, p->cap_rows, p->cap_w);
    if (rnd_venue(p->rnd) != v && (st = rnd_set_venue(p->rnd, v, d)) != LUX_OK)
        return st;
    st = rnd_gbuffer(p->rnd, &cam, y0, rows, p->pos, p->nrm, p->rho, d);
    if (st != LUX_OK)
        return st;
    out->w = cam.w;
    out->h = cam.h;
    out->y0 = y0;
    out->rows = rows;
    out->pos = p->pos;
    out->nrm = p->nrm;
    out->rho = p->rho;
    for (int k = 0; k < 3; k++) /* the renderer's third step sees from here */
        out->eye[k] = (float)cam.eye[k];
    out->has_eye = 1;
    out->reach = NULL;
    return LUX_OK;
}

static uint32_t relit_at(const void *ctx, uint32_t x, uint32_t y, uint32_t *idx, double *w)
{
    return rlt_weights_at(ctx, x, y, PAINT_MAX_REACH, idx, w);
}

lux_status rpaint_relit(rpaint_ctx *p, const rlt_ctx *L, uint32_t y0, uint32_t rows,
                        paint_gbuf *out, lux_diag *d)
{
    if (!L->valid)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "the relighting cache holds no view");
    uint32_t w = L->w, h = L->h;
    if (rows == 0)
        y0 = 0, rows = h;
    if (w > p->cap_w || rows > p->cap_rows || y0 >= h || rows > h - y0)
        return lux_diag_set(d, LUX_ERANGE, 0, NULL,
                            "painting needs rows %u..%u of %u pixels, it was sized for %u of %u",
                            y0, y0 + rows, w, p->cap_rows, p->cap_w);
    size_t n = (size_t)w * rows, base = (size_t)y0 * w;
    for (size_t i = 0; i < n; i++) {
        float *q = p->pos + 4 * i, *c = p->rho + 4 * i;
        const float *rp = L->rho + 3 * (base + i);
        q[0] = q[1] = q[2] = 0.0f;
        q[3] = L->mask[base + i] ? 1.0f : 0.0f;
        for (int k = 0; k < 3; k++) /* the cache keeps rho / pi */
            c[k] = rp[k] * (float)LUX_PI;
        c[3] = 0.0f;
    }
    p->src.at = relit_at;
    p->src.ctx = L;
    memset(out, 0, sizeof *out);
    out->w = w;
    out->h = h;
    out->pos = p->pos;
    out->nrm = p->nrm;
    out->rho = p->rho;
    out->y0 = y0;
    out->rows = rows;
    out->reach = &p->src;
    return LUX_OK;
}

lux_status rpaint_image(void *ctx, const char *path, uint32_t w, uint32_t h,
                        const uint8_t **rgba, lux_diag *d)
{
    rpaint_ctx *p = ctx;
    if (!p->image || w > p->cap_w || h > p->cap_rows)
        return lux_diag_set(d, LUX_ERANGE, 0, NULL, "painting was not sized for a %ux%u image",
                            w, h);
    lux_status st = png_read_rgba(path, w, h, p->rgba, rnd_png(p->rnd), d);
    if (st == LUX_OK)
        *rgba = p->rgba;
    return st;
}

paint_env rpaint_env(rpaint_ctx *p, paint_work *work, const interp_grid *grid,
                     const paint_opts *opts)
{
    paint_env e = {.gbuf = rpaint_gbuf, .image = rpaint_image, .ctx = p, .work = work,
                   .grid = grid, .opts = opts ? *opts : paint_default_opts()};
    return e;
}
