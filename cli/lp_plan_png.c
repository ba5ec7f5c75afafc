/* Plan view for luxpaint plan: see lp_plan_png.h. */
#include "lp_plan_png.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../core/arena.h"
#include "../core/view.h"
#include "../render/rnd.h"
#include "../core/looks.h"
#include "../core/photo.h"

#define FOV_DEG 20.0f

size_t lp_plan_png_bytes(uint32_t nchannels, uint32_t ncaches, uint32_t ntris)
{
    size_t m = (size_t)nchannels * ncaches;
    return arena_need((m + 1) * sizeof(float), 64) + arena_need((3 * (size_t)ntris + 1) * 4, 64) +
           arena_need(((size_t)ntris + 1) * 4, 64) +
           arena_need(rnd_workspace_bytes(PLAN_PNG_MAX, PLAN_PNG_MAX, ncaches), 64);
}

int lp_plan_png(const lux_venue *v, const double *levels, const uint32_t *order,
                uint32_t used, const char *path, void *mem, size_t bytes)
{
    const int u = (int)v->up;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < (size_t)v->nverts; i++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], v->verts[3 * i + (size_t)k]);
            hi[k] = fmax(hi[k], v->verts[3 * i + (size_t)k]);
        }
    if (!(hi[u] >= lo[u])) {
        fprintf(stderr, "%s: the venue has no preview geometry\n", path);
        return LUX_EXIT_INPUT;
    }
    /* the cut: just under the lowest fixture used, else a tenth below the top */
    double cut = hi[u] - 0.1 * (hi[u] - lo[u]);
    for (uint32_t k = 0; k < used; k++)
        cut = fmin(cut, (double)v->lum[order[k]].pos[u] - 0.05);
    if (!(cut > lo[u]))
        cut = lo[u] + 0.5 * (hi[u] - lo[u]);

    lux_arena a;
    arena_init(&a, mem, bytes, 0);
    size_t m = (size_t)v->nchannels * v->ncaches;
    float *E;
    uint32_t *tris, *tsurf;
    void *rmem;
    size_t rbytes = rnd_workspace_bytes(PLAN_PNG_MAX, PLAN_PNG_MAX, v->ncaches);
    if (arena_array(&a, m ? m : 1, sizeof *E, (void **)&E) != LUX_OK ||
        arena_array(&a, 3 * (size_t)v->ntris + 1, sizeof *tris, (void **)&tris) != LUX_OK ||
        arena_array(&a, (size_t)v->ntris + 1, sizeof *tsurf, (void **)&tsurf) != LUX_OK ||
        arena_alloc(&a, rbytes, 64, &rmem) != LUX_OK) {
        fprintf(stderr, "%s: plan view memory too small\n", path);
        return LUX_EXIT_BUDGET;
    }
    lux_venue cutv = *v;
    cutv.ntris = 0;
    for (uint32_t t = 0; t < v->ntris; t++) {
        double low = INFINITY;
        for (int k = 0; k < 3; k++)
            low = fmin(low, v->verts[3 * (size_t)v->tris[3 * (size_t)t + (size_t)k] + (size_t)u]);
        if (low >= cut)
            continue;
        memcpy(&tris[3 * (size_t)cutv.ntris], &v->tris[3 * (size_t)t], 3 * sizeof *tris);
        tsurf[cutv.ntris++] = v->tri_surface[t];
    }
    cutv.tris = tris;
    cutv.tri_surface = tsurf;

    /* camera straight down; first a square frame to learn which world axes the image
     * axes are, then the size and distance that fit the floor plan */
    lux_diag d = {0};
    float eye[3], target[3];
    for (int k = 0; k < 3; k++)
        eye[k] = target[k] = (float)(0.5 * (lo[k] + hi[k]));
    eye[u] = (float)(hi[u] + 1.0);
    target[u] = (float)hi[u];
    view_cam cam;
    lux_status s = view_setup(&cam, eye, target, FOV_DEG, v->up, 64, 64, &d);
    int ax = 0, ay = 0;
    for (int k = 1; k < 3; k++) {
        if (fabs(cam.right[k]) > fabs(cam.right[ax]))
            ax = k;
        if (fabs(cam.up[k]) > fabs(cam.up[ay]))
            ay = k;
    }
    double ex = fmax(hi[ax] - lo[ax], 1e-3), ey = fmax(hi[ay] - lo[ay], 1e-3);
    uint32_t w = PLAN_PNG_MAX, h = PLAN_PNG_MAX;
    if (ex >= ey)
        h = (uint32_t)fmax(64, round(PLAN_PNG_MAX * ey / ex));
    else
        w = (uint32_t)fmax(64, round(PLAN_PNG_MAX * ex / ey));
    const double th = tan(0.5 * FOV_DEG * LUX_PI / 180.0);
    const double dist = 1.08 * fmax(0.5 * ey / th, 0.5 * ex / (th * (double)w / h));
    eye[u] = (float)(cut + dist);
    target[u] = (float)cut;
    if (s == LUX_OK)
        s = view_setup(&cam, eye, target, FOV_DEG, v->up, w, h, &d);
    rnd_ctx *R = NULL;
    if (s == LUX_OK)
        s = rnd_open(&R, PLAN_PNG_MAX, PLAN_PNG_MAX, v->ncaches, rmem, rbytes, &d);
    if (s == LUX_OK)
        s = rnd_set_venue(R, &cutv, &d);
    if (s == LUX_OK) {
        looks_light(v, levels, E);
        rnd_frame f = {.mode = RND_LIT, .E = E};
        s = rnd_render(R, &cam, &f, &d);
    }
    if (s == LUX_OK) {
        static const uint8_t grey[3] = {150, 150, 150};
        for (uint32_t j = 0; j < v->nlum; j++) { /* positions offered but not used */
            double p[3] = {v->lum[j].pos[0], v->lum[j].pos[1], v->lum[j].pos[2]}, px, py, z;
            p[u] = cut; /* in plan: where it hangs, without parallax */
            if (v->lum[j].candidate_set >= 0 && !(levels[j] > 0) &&
                view_project(&cam, p, &px, &py, &z))
                rnd_disc(R, px, py, 2, grey, 0);
        }
        printf("png_width %u\npng_height %u\n", cam.w, cam.h);
        for (uint32_t k = 0; k < used; k++) {
            const lux_luminaire *l = &v->lum[order[k]];
            double p[3] = {l->pos[0], l->pos[1], l->pos[2]}, px = -1, py = -1, z;
            p[u] = cut;
            double t = levels[order[k]] > 1 ? 1 : levels[order[k]];
            uint8_t c[3] = {(uint8_t)(60 + 195 * t), (uint8_t)(60 + 170 * t),
                            (uint8_t)(160 - 120 * t)};
            if (view_project(&cam, p, &px, &py, &z)) {
                rnd_disc(R, px, py, 6, c, 1);
                rnd_label(R, (int)px + 9, (int)py - 5, k + 1);
            }
            printf("marker %u %s %.1f %.1f\n", k + 1, l->name, px, py);
        }
        s = rnd_write(R, path, &d);
    }
    rnd_close(R);
    if (s != LUX_OK) {
        fprintf(stderr, "%s: plan view: %s\n", path, d.msg[0] ? d.msg : lux_strerror(s));
        return lux_exit_code(s);
    }
    return 0;
}
