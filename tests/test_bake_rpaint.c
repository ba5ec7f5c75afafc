/* Painting from the relighting cache (render/rpaint.c's rpaint_relit: the blend weights,
 * rho and mask the deep framebuffer keeps, no GL pass) against painting from the view's
 * G-buffer (rpaint_gbuf: a G-buffer pass, the caches' weights from positions and normals
 * through the interpolation grid, core/paint.c) as the second method, on each shipped
 * venue (scenes/blackbox, gallery, meeting, baked here through bake_venue with few rays:
 * painting reads only the caches and the geometry) at its first view's own size. For 24
 * strokes per venue at fixed pseudo-random points:
 *  - the same pixels painted, with the same reflectance (within float rounding);
 *  - at every painted pixel the same caches with the same normalised weights, within
 *    1e-3 (the cache stores weights as fp16, 2^-11 relative; a cache below 1e-3 in one
 *    may be absent in the other);
 *  - the stroke's solve: the same caches under it, every new illuminance within 0.5 %
 *    (+ 1e-3 lx) and the painted RMS within 1 % of the G-buffer path's. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */
#include "../core/interp.h"
#include "../core/paint.h"
#include "../core/view.h"
#include "../render/direct.h"
#include "../render/relight.h"
#include "../render/rnd.h"
#include "../render/rpaint.h"
#include "harness.h"

#define NSTROKE 24
#define RADIUS 30.0f
#define ROWS (2u * 64u + 3u)

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

/* Normalised weights of one pixel's reach. */
static uint32_t weights(const interp_grid *g, const paint_gbuf *gb, uint32_t x, uint32_t y,
                        uint32_t *idx, double *w)
{
    uint32_t n = paint_reach(g, gb, x, y, idx, w);
    if (n > PAINT_MAX_REACH)
        return n;
    double s = 0;
    for (uint32_t k = 0; k < n; k++)
        s += w[k];
    for (uint32_t k = 0; k < n; k++)
        w[k] = s > 0 ? w[k] / s : 0;
    return n;
}

static double weight_of(uint32_t c, const uint32_t *idx, const double *w, uint32_t n)
{
    for (uint32_t k = 0; k < n; k++)
        if (idx[k] == c)
            return w[k];
    return 0;
}

static double luma(const float *rho)
{
    return 0.2126 * rho[0] + 0.7152 * rho[1] + 0.0722 * rho[2];
}

/* What one venue's strokes found: counts of disagreements and the worst differences. */
typedef struct tally {
    long pixels, mask_bad, rho_bad, w_bad, e_bad, strokes;
    double w_worst, e_worst;
} tally;

/* The state both solves start from and the columns the first one touched. */
typedef struct solve_bufs {
    float *Ea, *Eb, *Ia, *Ib;
    uint8_t *Pa, *Pb;
    uint32_t *cola;
} solve_bufs;

/* Every pixel under the stroke: the same mask, reflectance and normalised cache weights
 * in ga (G-buffer pass) and gr (relighting cache), rows y0.. of width W. */
static void compare_pixels(const interp_grid *grid, const paint_gbuf *ga, const paint_gbuf *gr,
                           const paint_stroke *s, uint32_t W, uint32_t y0, uint32_t rows,
                           tally *t)
{
    for (uint32_t y = y0; y < y0 + rows; y++)
        for (uint32_t x = 0; x < W; x++) {
            double dx = x + 0.5 - s->x, dy = y + 0.5 - s->y;
            if (dx * dx + dy * dy > (double)s->r * s->r)
                continue;
            size_t i = (size_t)(y - y0) * W + x;
            int ma = ga->pos[4 * i + 3] == 1.0f, mb = gr->pos[4 * i + 3] == 1.0f;
            t->mask_bad += ma != mb;
            if (!ma || !mb)
                continue;
            double ra = luma(ga->rho + 4 * i), rr = luma(gr->rho + 4 * i);
            t->rho_bad += fabs(ra - rr) > 1e-6 * fmax(ra, rr) + 1e-9;
            uint32_t ia[PAINT_MAX_REACH], ib[PAINT_MAX_REACH];
            double wa[PAINT_MAX_REACH], wr[PAINT_MAX_REACH];
            uint32_t na = weights(grid, ga, x, y, ia, wa);
            uint32_t nb = weights(grid, gr, x, y, ib, wr);
            t->pixels++;
            if (na > PAINT_MAX_REACH || nb > PAINT_MAX_REACH) {
                t->w_bad += na != nb;
                continue;
            }
            double worst = 0;
            for (uint32_t q = 0; q < na; q++)
                worst = fmax(worst, fabs(wa[q] - weight_of(ia[q], ib, wr, nb)));
            for (uint32_t q = 0; q < nb; q++)
                worst = fmax(worst, fabs(wr[q] - weight_of(ib[q], ia, wa, na)));
            t->w_bad += worst > 1e-3;
            t->w_worst = fmax(t->w_worst, worst);
        }
}

/* The stroke's solve both ways, from the same state of n caches: the same caches painted,
 * the same new illuminance and RMS. */
static void compare_solve(paint_work *wk, const interp_grid *grid, const paint_gbuf *ga,
                          const paint_gbuf *gr, const paint_stroke *s, uint32_t n,
                          const solve_bufs *b, tally *t)
{
    for (uint32_t c = 0; c < n; c++) {
        b->Ea[c] = b->Eb[c] = 5.0f + (float)(c % 7);
        b->Ia[c] = b->Ib[c] = 0.1f;
        b->Pa[c] = b->Pb[c] = 0;
    }
    paint_state sa = {n, b->Ea, b->Ia, b->Pa}, sb = {n, b->Eb, b->Ib, b->Pb};
    paint_result pa2, pb2;
    paint_opts o = paint_default_opts();
    lux_diag d = {0};
    lux_status ka = paint_stroke_apply(wk, grid, ga, s, &o, &sa, &pa2, &d);
    uint32_t nca = pa2.caches;
    if (ka == LUX_OK)
        memcpy(b->cola, wk->cols, nca * sizeof(uint32_t));
    lux_status kb = paint_stroke_apply(wk, grid, gr, s, &o, &sb, &pb2, &d);
    CHECK_EQ_INT(kb, ka);
    if (ka != LUX_OK || kb != LUX_OK)
        return; /* a stroke on the background: refused the same way by both */
    t->strokes++;
    CHECK_EQ_INT(pb2.samples, pa2.samples);
    CHECK_EQ_INT(pb2.caches, nca);
    for (uint32_t q = 0; q < nca; q++)
        CHECK(b->Pb[b->cola[q]] == 1);
    for (uint32_t c = 0; c < n; c++) {
        double e = fabs((double)b->Ea[c] - b->Eb[c]);
        t->e_bad += e > 5e-3 * fmax(fabs(b->Ea[c]), fabs(b->Eb[c])) + 1e-3;
        if (b->Ea[c] > 1e-3f)
            t->e_worst = fmax(t->e_worst, e / b->Ea[c]);
    }
    CHECK_NEAR(pb2.rms_after, pa2.rms_after, 1e-2 * pa2.rms_before + 1e-6);
}

static void one_venue(const char *name)
{
    const char *root = getenv("LUX_ROOT");
    char ini[1024];
    snprintf(ini, sizeof ini, "%s/scenes/%s/venue.ini", root ? root : ".", name);
    bake_params bp;
    memset(&bp, 0, sizeof bp);
    bp.rays = 16;
    bp.bounces = 0;
    bp.threads = 2;
    bp.seed = 7;
    bake_result br;
    lux_diag d = {0};
    if (bake_venue(ini, &bp, &br, &d) != LUX_OK) {
        fprintf(stderr, "bake %s: %s\n", ini, d.msg);
        bake_result_free(&br);
        FAIL("the shipped venue did not bake");
    }
    const lux_venue *v = &br.v;
    const lux_view *view = &v->views[0];
    view_cam cam;
    CHECK_EQ_INT(view_of(&cam, v, view, 0, 0, &d), LUX_OK);
    uint32_t W = cam.w, H = cam.h, n = v->ncaches;
    size_t rb = rnd_workspace_bytes(W, H, n), db = rdir_fixed_bytes(v->nlum, W, H) +
                                                  rdir_maps_bytes(v->nlum, 16u << 20);
    size_t lb = rlt_fixed_bytes(W, H, v->nlum) + (size_t)W * H * 96, pb = rpaint_bytes(W, ROWS, 0);
    size_t gb = interp_grid_bytes(v->caches, n), wb = paint_workspace_bytes(n, PAINT_MAX_SAMPLES);
    void *rm = malloc(rb), *dm = malloc(db), *lm = malloc(lb), *pa = malloc(pb), *pm = malloc(pb);
    void *gm = malloc(gb), *wm = malloc(wb);
    float *E = calloc(3 * (size_t)n, sizeof(float)), *Ea = calloc(n, sizeof(float));
    float *Eb = calloc(n, sizeof(float)), *Ia = calloc(n, sizeof(float));
    float *Ib = calloc(n, sizeof(float));
    uint8_t *Pa = calloc(n, 1), *Pb = calloc(n, 1);
    uint32_t *cola = calloc(n, sizeof(uint32_t));
    double *lv = calloc(v->nlum ? v->nlum : 1, sizeof(double));
    static rnd_ctx *R;
    static rdir_ctx D;
    static rlt_ctx L;
    static rpaint_ctx A, B;
    interp_grid grid;
    paint_work wk;
    int gl = 0, ok = rm && dm && lm && pa && pm && gm && wm && E && Ea && Eb && Ia && Ib && Pa &&
                     Pb && cola && lv;
    if (ok)
        gl = rnd_open(&R, W, H, n, rm, rb, &d) == LUX_OK;
    if (ok && !gl)
        fprintf(stderr, "rnd_open: %s\n", d.msg);
    ok = ok && gl && rnd_set_venue(R, v, &d) == LUX_OK &&
         rdir_open(&D, R, NULL, dm, db, &d) == LUX_OK &&
         rlt_open(&L, R, &D, lm, lb, &d) == LUX_OK &&
         rpaint_init(&A, R, W, ROWS, 0, pa, pb, &d) == LUX_OK &&
         rpaint_init(&B, R, W, ROWS, 0, pm, pb, &d) == LUX_OK &&
         interp_grid_build(&grid, v->caches, n, gm, gb) == LUX_OK &&
         interp_grid_owners(&grid, v) == LUX_OK &&
         paint_work_init(&wk, n, PAINT_MAX_SAMPLES, wm, wb) == LUX_OK;
    if (!ok) {
        fprintf(stderr, "%s: set-up: %s\n", name, d.msg);
        CHECK(!gl || ok); /* only a missing GL context is a skip */
    }
    if (ok) {
        for (uint32_t j = 0; j < v->nlum; j++)
            lv[j] = D.slot[j] >= 0 ? 1.0 : 0.0;
        for (size_t i = 0; i < 3 * (size_t)n; i++)
            E[i] = 10.0f;
        rnd_frame f = {.mode = RND_LIT, .E = E, .direct_levels = lv};
        CHECK_EQ_INT(rnd_render(R, &cam, &f, &d), LUX_OK); /* builds the view's cache */
        CHECK(rnd_relit(R) && rlt_holds(&L, &cam));
        if (!rlt_holds(&L, &cam))
            fprintf(stderr, "%s: %s\n", name, L.why);
    }
    uint32_t seed = 12345u;
    tally t = {0};
    const solve_bufs sb = {Ea, Eb, Ia, Ib, Pa, Pb, cola};
    for (int k = 0; ok && rlt_holds(&L, &cam) && k < NSTROKE; k++) {
        paint_stroke s = {(float)(lcg(&seed) % (W - 60) + 30), (float)(lcg(&seed) % (H - 60) + 30),
                          RADIUS, 20.0f + (float)(lcg(&seed) % 80)};
        uint32_t y0, rows;
        paint_stroke_rows(&s, H, &y0, &rows);
        paint_gbuf ga, gr;
        if (rpaint_gbuf(&A, v, view, y0, rows, &ga, &d) != LUX_OK ||
            rpaint_relit(&B, &L, y0, rows, &gr, &d) != LUX_OK) {
            fprintf(stderr, "%s: rows: %s\n", name, d.msg);
            CHECK(0);
            break;
        }
        gr.eye[0] = ga.eye[0], gr.eye[1] = ga.eye[1], gr.eye[2] = ga.eye[2], gr.has_eye = 1;
        compare_pixels(&grid, &ga, &gr, &s, W, y0, rows, &t);
        compare_solve(&wk, &grid, &ga, &gr, &s, n, &sb, &t);
    }
    printf("%s (view %s, %ux%u, %u caches): %ld strokes solved, %ld painted pixels; mask "
           "differs at %ld, rho at %ld, weights beyond 1e-3 at %ld (worst %.2g); new "
           "illuminance beyond 0.5 %% at %ld caches (worst %.2g relative); cache %.1f MiB\n",
           name, view->name, W, H, n, t.strokes, t.pixels, t.mask_bad, t.rho_bad, t.w_bad,
           t.w_worst, t.e_bad, t.e_worst, (double)L.view_bytes / 1048576.0);
    if (ok) {
        CHECK(t.strokes >= NSTROKE / 2);
        CHECK(t.pixels > 0);
        CHECK_EQ_INT(t.mask_bad, 0);
        CHECK_EQ_INT(t.rho_bad, 0);
        CHECK_EQ_INT(t.w_bad, 0);
        CHECK_EQ_INT(t.e_bad, 0);
        rlt_close(&L);
        rdir_close(&D);
    }
    if (gl)
        rnd_close(R);
    free(rm), free(dm), free(lm), free(pa), free(pm), free(gm), free(wm);
    free(E), free(Ea), free(Eb), free(Ia), free(Ib), free(Pa), free(Pb), free(cola), free(lv);
    bake_result_free(&br);
    if (!gl)
        SKIP("no GL context");
}

TEST(blackbox_paints_the_same_from_the_relighting_cache) { one_venue("blackbox"); }
TEST(gallery_paints_the_same_from_the_relighting_cache) { one_venue("gallery"); }
TEST(meeting_paints_the_same_from_the_relighting_cache) { one_venue("meeting"); }

int main(void)
{
    RUN(blackbox_paints_the_same_from_the_relighting_cache);
    RUN(gallery_paints_the_same_from_the_relighting_cache);
    RUN(meeting_paints_the_same_from_the_relighting_cache);
    return TEST_DONE();
}
