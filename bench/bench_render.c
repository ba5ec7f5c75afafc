/* Render and paint speed: frames per second at a given size and time per stroke (G-buffer
 * read-back + stroke relighting), for an in-memory box with a given number of caches and
 * for .lpv venues named on the command line (every view, at 1280x720).
 * Usage: bench_render [--size WxH] [--caches N] [--frames N] [VENUE.lpv ...]
 * Prints Markdown table rows (the .sh script adds the headers). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "../core/arena.h"
#include "../core/interp.h"
#include "../core/lpv.h"
#include "../core/paint.h"
#include "../core/view.h"
#include "../render/rnd.h"
#include "clock.h"
#include "../tests/box_fixture.h"



static double last_cpu_per_frame; /* CPU seconds (all threads) per frame of the last fps() */

/* Frames per second of mode m from cam over `frames` frames (after one warm-up). */
static double fps(rnd_ctx *R, const view_cam *cam, rnd_mode m, const float *E, const float *x,
                  int frames)
{
    rnd_frame f = {.mode = m, .E = E, .err = x, .importance = x};
    lux_diag d = {0};
    if (rnd_render(R, cam, &f, &d) != LUX_OK) {
        fprintf(stderr, "bench_render: %s\n", d.msg);
        return 0;
    }
    double t0 = now(), c0 = cpu_seconds();
    for (int i = 0; i < frames; i++)
        rnd_render(R, cam, &f, NULL);
    last_cpu_per_frame = (cpu_seconds() - c0) / frames;
    return frames / (now() - t0);
}

/* Mean milliseconds per stroke of radius r px at the image centre: read-back of the
 * G-buffer rows the disc spans plus relighting (what `paint` does per stroke once the
 * venue is loaded, core/paint.c paint_apply). */
static double stroke_ms(rnd_ctx *R, const view_cam *cam, const lux_venue *v,
                        const interp_grid *g, paint_work *wk, float r, int reps,
                        unsigned *ncaches, unsigned *nsamples)
{
    size_t px = (size_t)cam->w * cam->h;
    float *pos = malloc(px * 16), *nrm = malloc(px * 16), *rho = malloc(px * 16);
    float *E = malloc(v->ncaches * sizeof(float)), *imp = malloc(v->ncaches * sizeof(float));
    uint8_t *painted = malloc(v->ncaches);
    for (uint32_t i = 0; i < v->ncaches; i++) {
        E[i] = v->S[i];
        imp[i] = 0.1f;
        painted[i] = 0;
    }
    paint_state st = {v->ncaches, E, imp, painted};
    paint_gbuf gb = {.w = cam->w, .h = cam->h, .pos = pos, .nrm = nrm, .rho = rho};
    paint_stroke s = {(float)cam->w * 0.5f, (float)cam->h * 0.6f, r, 40.0f};
    paint_result res = {0};
    double t0 = now();
    int ok = 1;
    uint32_t y0, rows;
    paint_stroke_rows(&s, cam->h, &y0, &rows);
    gb.y0 = y0;
    gb.rows = rows;
    for (int i = 0; i < reps && ok; i++) {
        ok = rnd_gbuffer(R, cam, y0, rows, pos, nrm, rho, NULL) == LUX_OK &&
             paint_stroke_apply(wk, g, &gb, &s, NULL, &st, &res, NULL) == LUX_OK;
    }
    double ms = ok ? (now() - t0) * 1e3 / reps : -1;
    *ncaches = res.caches;
    *nsamples = res.samples;
    free(pos), free(nrm), free(rho), free(E), free(imp), free(painted);
    return ms;
}

static void bench_venue(const char *label, const lux_venue *v, const view_cam *cams,
                        int ncams, int frames, int strokes)
{
    uint32_t maxw = 0, maxh = 0;
    for (int i = 0; i < ncams; i++) {
        maxw = cams[i].w > maxw ? cams[i].w : maxw;
        maxh = cams[i].h > maxh ? cams[i].h : maxh;
    }
    size_t rb = rnd_workspace_bytes(maxw, maxh, v->ncaches);
    void *rm = malloc(rb);
    rnd_ctx *R = NULL;
    lux_diag d = {0};
    if (rnd_open(&R, maxw, maxh, v->ncaches, rm, rb, &d) != LUX_OK ||
        rnd_set_venue(R, v, &d) != LUX_OK) {
        fprintf(stderr, "bench_render: %s: %s\n", label, d.msg);
        free(rm);
        return;
    }
    size_t m = (size_t)v->nchannels * v->ncaches;
    float *E = calloc(m + 1, sizeof(float)), *x = calloc(v->ncaches + 1, sizeof(float));
    for (uint32_t j = 0; j < v->nlum; j++)
        for (size_t i = 0; i < m; i++)
            E[i] += v->S[(size_t)j * m + i];
    for (uint32_t i = 0; i < v->ncaches; i++)
        x[i] = 0.5f;
    size_t gbytes = interp_grid_bytes(v->caches, v->ncaches);
    void *gm = malloc(gbytes + 16);
    interp_grid g;
    interp_grid_build(&g, v->caches, v->ncaches, gm, gbytes);
    size_t wb = paint_workspace_bytes(v->ncaches, PAINT_MAX_SAMPLES);
    void *wm = malloc(wb);
    paint_work wk;
    paint_work_init(&wk, v->ncaches, PAINT_MAX_SAMPLES, wm, wb);
    for (int c = 0; c < ncams; c++) {
        double lit = fps(R, &cams[c], RND_LIT, E, x, frames);
        double lit_cpu = last_cpu_per_frame;
        rnd_stats rs = rnd_stats_of(R);
        fprintf(stderr, "%s view %d: %s, %u list entries (%u before culling by tile bounds) for %u "
                "tiles of %u px; last frame: G-buffer "
                "%.1f ms, shading %.1f ms, tone mapping %.1f ms\n", label, c,
                rs.tiled ? "tiled" : "splatted", rs.list_used, rs.list_raw,
                rs.tiles_x * rs.tiles_y, rs.frame_tile, rs.ms_gbuffer, rs.ms_shade, rs.ms_post);
        double alb = fps(R, &cams[c], RND_ALBEDO, E, x, frames);
        double err = fps(R, &cams[c], RND_ERROR, E, x, frames / 2 > 0 ? frames / 2 : 1);
        printf("| %s view %d | %ux%u | %u | %.1f | %.0f ms (%.1f fps on 2 idle cores) | "
               "%.1f | %.1f |\n",
               label, c, cams[c].w, cams[c].h, v->ncaches, lit, lit_cpu * 1e3,
               2.0 / lit_cpu, err, alb);
    }
    if (strokes && v->nchannels == 1) {
        static const float radii[3] = {10, 40, 120};
        for (int k = 0; k < 3; k++) {
            unsigned nc = 0, ns = 0;
            double ms = stroke_ms(R, &cams[0], v, &g, &wk, radii[k], 5, &nc, &ns);
            fprintf(stderr, "stroke r=%g: %u samples, %u caches, %.1f ms\n", (double)radii[k],
                    ns, nc, ms);
            printf("STROKE| %s | %ux%u | %.0f px | %u | %u | %.1f |\n", label, cams[0].w,
                   cams[0].h, (double)radii[k], ns, nc, ms);
        }
    }
    free(E), free(x), free(gm), free(wm);
    rnd_close(R);
    free(rm);
}

int main(int argc, char **argv)
{
    uint32_t w = 1280, h = 720;
    int target_caches = 5000, frames = 20, i = 1;
    for (; i < argc; i++) {
        if (strcmp(argv[i], "--size") == 0 && i + 1 < argc)
            view_parse_size(argv[++i], &w, &h, NULL);
        else if (strcmp(argv[i], "--caches") == 0 && i + 1 < argc)
            target_caches = atoi(argv[++i]);
        else if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc)
            frames = atoi(argv[++i]);
        else
            break;
    }
    /* the box: 4 faces of g x g caches, radius 1.6 spacing; one point source */
    int gside = 1;
    while (4 * (gside + 1) * (gside + 1) <= target_caches)
        gside++;
    lux_venue v;
    static const float lpos[3] = {2.0f, 3.0f, 2.2f};
    fx_build(&v, gside, 1.6f, 1, lpos, 500.0f);
    view_cam cam;
    static const float eye[3] = {2.0f, 2.2f, 7.0f}, target[3] = {1.8f, 1.2f, 0.5f};
    view_setup(&cam, eye, target, 55.0f, 1, w, h, NULL);
    char label[64];
    snprintf(label, sizeof label, "box %u caches", v.ncaches);
    bench_venue(label, &v, &cam, 1, frames, 1);
    fx_free(&v);

    for (; i < argc; i++) {
        lpv_info info;
        lux_diag d = {0};
        if (lpv_probe(argv[i], &info, &d) != LUX_OK) {
            fprintf(stderr, "bench_render: %s: %s\n", argv[i], d.msg);
            continue;
        }
        void *blk = malloc(info.load_bytes);
        lux_arena a;
        arena_init(&a, blk, info.load_bytes, 0);
        lux_venue lv;
        if (lpv_load(argv[i], &a, &lv, &d) != LUX_OK || lv.nviews == 0) {
            fprintf(stderr, "bench_render: %s: %s\n", argv[i], d.msg[0] ? d.msg : "no views");
            free(blk);
            continue;
        }
        view_cam cams[8];
        int nc = 0;
        for (uint32_t k = 0; k < lv.nviews && nc < 8; k++)
            if (view_of(&cams[nc], &lv, &lv.views[k], w, h, NULL) == LUX_OK)
                nc++;
        const char *base = strrchr(argv[i], '/');
        bench_venue(base ? base + 1 : argv[i], &lv, cams, nc, frames / 2 > 0 ? frames / 2 : 1,
                    1);
        free(blk);
    }
    return 0;
}
