/* Stroke relighting against independent truth: the caches whose targets change are
 * exactly those a brute-force back-projection of the stroke disc reaches (every pixel
 * centre ray-cast against the box, every cache's weight tested); the new illuminances
 * satisfy the KKT conditions of the thesis' objective (3.18) built densely here; painted
 * luminance moves to the target; importance history follows its recurrence.
 * The G-buffer here comes from a CPU ray cast, so this test needs no GL. */
#include <stdio.h>
#include <stdlib.h>

#include "../core/interp.h"
#include "../core/paint.h"
#include "../core/tonemap.h"
#include "../core/view.h"
#include "harness.h"
#include "box_fixture.h"

#define W 160u
#define H 120u
#define PI 3.14159265358979323846

static lux_venue V;
static interp_grid G;
static void *G_mem;
static view_cam CAM;
static float *POS, *NRM, *RHO;
static paint_gbuf GB;
static paint_work WK;
static void *WK_mem;
static const float LPOS[3] = {2.0f, 3.0f, 2.2f};

static void setup(void)
{
    fx_build(&V, 12, 1.6f, 1, LPOS, 300.0f);
    size_t gb = interp_grid_bytes(V.caches, V.ncaches);
    G_mem = malloc(gb);
    interp_grid_build(&G, V.caches, V.ncaches, G_mem, gb);
    const float eye[3] = {2.0f, 2.2f, 7.0f}, target[3] = {1.8f, 1.2f, 0.5f};
    view_setup(&CAM, eye, target, 55.0f, 1, W, H, NULL);
    size_t n = (size_t)W * H;
    POS = calloc(4 * n, sizeof(float));
    NRM = calloc(4 * n, sizeof(float));
    RHO = calloc(4 * n, sizeof(float));
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            double dir[3], t;
            float hit[3];
            view_ray(&CAM, x + 0.5, y + 0.5, dir);
            int f = fx_raycast(CAM.eye, dir, &t, hit);
            if (f < 0)
                continue;
            size_t i = (size_t)y * W + x;
            memcpy(POS + 4 * i, hit, sizeof hit);
            POS[4 * i + 3] = 1.0f;
            fx_normal(&fx_faces[f], NRM + 4 * i);
            RHO[4 * i] = RHO[4 * i + 1] = RHO[4 * i + 2] = fx_faces[f].rho;
        }
    GB = (paint_gbuf){.w = W, .h = H, .pos = POS, .nrm = NRM, .rho = RHO};
    size_t wb = paint_workspace_bytes(V.ncaches, PAINT_MAX_SAMPLES);
    WK_mem = malloc(wb);
    paint_work_init(&WK, V.ncaches, PAINT_MAX_SAMPLES, WK_mem, wb);
}

typedef struct pstate {
    paint_state st;
    float E[4 * 144], imp[4 * 144];
    uint8_t painted[4 * 144];
} pstate;

static void state_init(pstate *p, float base)
{
    p->st = (paint_state){V.ncaches, p->E, p->imp, p->painted};
    for (uint32_t i = 0; i < V.ncaches; i++) {
        p->E[i] = V.S[i]; /* the look: the one source at full */
        p->imp[i] = base;
        p->painted[i] = 0;
    }
}

/* Brute force: caches reached from the surface point of any pixel centre in the disc. */
static void under_disc(const paint_stroke *s, uint8_t *under, int *npix)
{
    memset(under, 0, V.ncaches);
    *npix = 0;
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            double dx = x + 0.5 - s->x, dy = y + 0.5 - s->y;
            if (dx * dx + dy * dy > (double)s->r * s->r)
                continue;
            double dir[3], t;
            float hit[3], n[3];
            view_ray(&CAM, x + 0.5, y + 0.5, dir);
            int f = fx_raycast(CAM.eye, dir, &t, hit);
            if (f < 0)
                continue;
            fx_normal(&fx_faces[f], n);
            (*npix)++;
            for (uint32_t c = 0; c < V.ncaches; c++)
                if (interp_weight(&V.caches[c], hit, n) > 0)
                    under[c] = 1;
        }
}

static double lum_at_pixel(const float *E, uint32_t x, uint32_t y)
{
    size_t i = (size_t)y * W + x;
    double e = 0;
    interp_at(&G, POS + 4 * i, NRM + 4 * i, E, 1, 1, &e);
    return RHO[4 * i] * e / PI;
}

TEST(stroke_changes_exactly_the_caches_under_it)
{
    pstate p;
    state_init(&p, (float)TGT_V_DEFAULT); /* the default v (thesis table 5.1) */
    paint_stroke s = {70.0f, 50.0f, 14.0f, 60.0f};
    uint8_t under[4 * 144];
    int npix;
    under_disc(&s, under, &npix);
    paint_opts o = paint_default_opts();
    paint_result res;
    lux_diag d = {0};
    CHECK_EQ_INT(paint_stroke_apply(&WK, &G, &GB, &s, &o, &p.st, &res, &d), LUX_OK);
    CHECK_EQ_INT(res.samples, npix);
    int nunder = 0, mismatch = 0, changed_outside = 0;
    for (uint32_t c = 0; c < V.ncaches; c++) {
        nunder += under[c];
        mismatch += (p.painted[c] != 0) != (under[c] != 0);
        if (!under[c] && p.E[c] != V.S[c])
            changed_outside++;
        if (under[c])
            CHECK_NEAR(p.imp[c], 1.0, 0);
        else /* (1 - delta) v + delta w with w = v stays v */
            CHECK_NEAR(p.imp[c], TGT_V_DEFAULT, 1e-7);
    }
    CHECK(nunder >= 4);
    CHECK_EQ_INT(res.caches, nunder);
    CHECK_EQ_INT(mismatch, 0);
    CHECK_EQ_INT(changed_outside, 0);
    CHECK(res.rms_after < 0.5 * res.rms_before);
    /* the centre of the stroke now shows (close to) the painted luminance */
    double before = lum_at_pixel(V.S, 70, 50), after = lum_at_pixel(p.E, 70, 50);
    fprintf(stderr, "stroke: %u samples, %u caches, %u CG iterations; centre %.2f -> %.2f "
                    "cd/m2 (target 60), rms %.2f -> %.2f\n",
            res.samples, res.caches, res.iterations, before, after, res.rms_before,
            res.rms_after);
    CHECK(fabs(after - 60) < 0.1 * 60);
    CHECK(fabs(after - 60) < 0.5 * fabs(before - 60));
}

/* A pixel whose side no cache reaches (a crack into a closed box: here the normals of a
 * few pixels turned away from the eye) paints, with the eye given, exactly the caches in
 * reach that face the eye (interp_at_seen's third step, brute force over every cache);
 * without the eye it paints none. */
TEST(crack_pixels_paint_the_caches_facing_the_eye)
{
    float *flip = malloc(4 * (size_t)W * H * sizeof *flip);
    memcpy(flip, NRM, 4 * (size_t)W * H * sizeof *flip);
    paint_stroke s = {70.0f, 50.0f, 1.5f, 60.0f};
    uint8_t *want = calloc(V.ncaches, 1);
    int npix = 0;
    for (uint32_t y = 48; y <= 52; y++)
        for (uint32_t x = 68; x <= 72; x++) {
            double dx = x + 0.5 - s.x, dy = y + 0.5 - s.y;
            size_t i = (size_t)y * W + x;
            if (dx * dx + dy * dy > (double)s.r * s.r || POS[4 * i + 3] == 0)
                continue;
            npix++;
            for (int k = 0; k < 3; k++)
                flip[4 * i + (size_t)k] = -NRM[4 * i + (size_t)k];
            float ve[3];
            double l = 0;
            for (int k = 0; k < 3; k++)
                l += ((double)CAM.eye[k] - POS[4 * i + (size_t)k]) *
                     ((double)CAM.eye[k] - POS[4 * i + (size_t)k]);
            for (int k = 0; k < 3; k++)
                ve[k] = (float)(((double)CAM.eye[k] - POS[4 * i + (size_t)k]) / sqrt(l));
            for (uint32_t c = 0; c < V.ncaches; c++) {
                CHECK(interp_weight(&V.caches[c], POS + 4 * i, flip + 4 * i) == 0.0);
                want[c] |= interp_weight(&V.caches[c], POS + 4 * i, ve) > 0;
            }
        }
    int nwant = 0;
    for (uint32_t c = 0; c < V.ncaches; c++)
        nwant += want[c];
    paint_gbuf gb = GB;
    gb.nrm = flip;
    pstate p;
    state_init(&p, 0.1f);
    paint_result res;
    lux_diag d = {0};
    lux_status st = paint_stroke_apply(&WK, &G, &gb, &s, NULL, &p.st, &res, &d);
    fprintf(stderr, "crack: %d pixels, no eye: status %d; ", npix, (int)st);
    CHECK(st != LUX_OK || res.caches == 0);
    gb.has_eye = 1;
    memcpy(gb.eye, (float[3]){(float)CAM.eye[0], (float)CAM.eye[1], (float)CAM.eye[2]},
           sizeof gb.eye);
    state_init(&p, 0.1f);
    CHECK_EQ_INT(paint_stroke_apply(&WK, &G, &gb, &s, NULL, &p.st, &res, &d), LUX_OK);
    int mismatch = 0;
    for (uint32_t c = 0; c < V.ncaches; c++)
        mismatch += (p.painted[c] != 0) != (want[c] != 0);
    fprintf(stderr, "with the eye: %u caches painted, %d facing the eye in reach\n",
            res.caches, nwant);
    CHECK(npix >= 4 && nwant >= 1);
    CHECK_EQ_INT(res.caches, nwant);
    CHECK_EQ_INT(mismatch, 0);
    free(want);
    free(flip);
}

/* Returns the number of caches the solution holds at zero. */
static int check_kkt(paint_stroke s, double lambda)
{
    pstate p;
    state_init(&p, 0.1f);
    paint_opts o = paint_default_opts();
    o.lambda = lambda;
    CHECK_EQ_INT(paint_stroke_apply(&WK, &G, &GB, &s, &o, &p.st, NULL, NULL), LUX_OK);
    /* dense gradient of f(p) = sum_s (phi_s p - t)^2 + lambda sum_c (rho_c/pi)^2 (p - pold)^2 */
    double *grad = calloc(V.ncaches, sizeof(double)), *phi = calloc(V.ncaches, sizeof(double));
    double gscale = 0;
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            double dx = x + 0.5 - s.x, dy = y + 0.5 - s.y;
            size_t i = (size_t)y * W + x;
            if (dx * dx + dy * dy > (double)s.r * s.r || POS[4 * i + 3] != 1.0f)
                continue;
            double ws = 0, pred = 0, pold = 0;
            for (uint32_t c = 0; c < V.ncaches; c++) {
                phi[c] = interp_weight(&V.caches[c], POS + 4 * i, NRM + 4 * i);
                ws += phi[c];
            }
            for (uint32_t c = 0; c < V.ncaches; c++) {
                phi[c] *= RHO[4 * i] / PI / ws;
                pred += phi[c] * p.E[c];
                pold += phi[c] * V.S[c];
            }
            for (uint32_t c = 0; c < V.ncaches; c++)
                grad[c] += 2 * phi[c] * (pred - s.L);
            gscale += 2 * fmax(s.L, pold) * RHO[4 * i] / PI; /* size of a gradient term */
        }
    int bad = 0, at_zero = 0;
    for (uint32_t c = 0; c < V.ncaches; c++) {
        if (!p.painted[c])
            continue;
        double dc = V.caches[c].rho[0] / PI;
        grad[c] += 2 * o.lambda * dc * dc * (p.E[c] - V.S[c]);
        if (p.E[c] > 0)
            bad += fabs(grad[c]) > 1e-4 * gscale;
        else {
            at_zero++;
            bad += grad[c] < -1e-4 * gscale;
        }
    }
    CHECK_EQ_INT(bad, 0);
    free(grad);
    free(phi);
    return at_zero;
}

TEST(solution_satisfies_the_kkt_conditions_of_the_objective)
{
    /* darker than the look, strong similarity: an interior optimum */
    CHECK_EQ_INT(check_kkt((paint_stroke){100.0f, 70.0f, 9.0f, 5.0f}, 3.0), 0);
    /* paint black with almost no similarity: the bound p >= 0 becomes active */
    int held = check_kkt((paint_stroke){60.0f, 60.0f, 12.0f, 0.0f}, 1e-3);
    fprintf(stderr, "kkt: %d caches held at zero when painting black\n", held);
    CHECK(held > 0);
}

TEST(importance_history_decays_earlier_strokes)
{
    pstate p;
    state_init(&p, 0.1f);
    paint_opts o = paint_default_opts();
    o.history = 0.5;
    o.base_importance = 0.1;
    paint_stroke a = {40.0f, 40.0f, 6.0f, 30.0f}, b = {130.0f, 90.0f, 6.0f, 30.0f};
    uint8_t ua[4 * 144], ub[4 * 144];
    int n;
    under_disc(&a, ua, &n);
    under_disc(&b, ub, &n);
    CHECK_EQ_INT(paint_stroke_apply(&WK, &G, &GB, &a, &o, &p.st, NULL, NULL), LUX_OK);
    CHECK_EQ_INT(paint_stroke_apply(&WK, &G, &GB, &b, &o, &p.st, NULL, NULL), LUX_OK);
    int checked = 0;
    for (uint32_t c = 0; c < V.ncaches; c++) {
        if (ub[c])
            CHECK_NEAR(p.imp[c], 1.0, 0);
        else if (ua[c]) { /* painted by a, then one decay step: 0.5*0.1 + 0.5*1 */
            CHECK_NEAR(p.imp[c], 0.55, 1e-6);
            checked++;
        } else
            CHECK_NEAR(p.imp[c], 0.1, 1e-6);
        CHECK_EQ_INT(p.painted[c] != 0, ua[c] || ub[c]);
    }
    CHECK(checked > 0);
}

TEST(painted_image_sets_targets_from_grey_through_exposure)
{
    pstate p;
    state_init(&p, 0.1f);
    size_t n = (size_t)W * H;
    uint8_t *img = calloc(4 * n, 1);
    /* a painted square on the back wall, grey 200 at EV 5 */
    for (uint32_t y = 30; y < 50; y++)
        for (uint32_t x = 60; x < 90; x++) {
            uint8_t *c = img + 4 * ((size_t)y * W + x);
            c[0] = c[1] = c[2] = 200;
            c[3] = 255;
        }
    double target = tm_grey_to_luminance(5, 200);
    paint_result res;
    CHECK_EQ_INT(paint_image_apply(&WK, &G, &GB, img, 5.0, NULL, &p.st, &res, NULL), LUX_OK);
    CHECK_EQ_INT(res.samples, 20 * 30);
    double after = lum_at_pixel(p.E, 75, 40);
    CHECK(fabs(after - target) < 0.1 * target);
    /* the touched set equals the caches reached from the painted pixels */
    int mismatch = 0;
    for (uint32_t c = 0; c < V.ncaches; c++) {
        int reached = 0;
        for (uint32_t y = 30; y < 50 && !reached; y++)
            for (uint32_t x = 60; x < 90 && !reached; x++) {
                size_t i = (size_t)y * W + x;
                reached = interp_weight(&V.caches[c], POS + 4 * i, NRM + 4 * i) > 0;
            }
        mismatch += reached != (p.painted[c] != 0);
    }
    CHECK_EQ_INT(mismatch, 0);
    free(img);
}

/* A second G-buffer source for paint_apply: the CPU ray cast above. */
static lux_status cpu_gbuf(void *ctx, const lux_venue *v, const lux_view *view, uint32_t y0,
                           uint32_t rows, paint_gbuf *out, lux_diag *d)
{
    (void)ctx;
    (void)v;
    (void)view;
    (void)d;
    /* hand out just the rows asked for, as the renderer's callback does */
    *out = GB;
    if (rows > 0 && y0 < H) {
        out->y0 = y0;
        out->rows = y0 + rows > H ? H - y0 : rows;
        out->pos = POS + 4 * (size_t)y0 * W;
        out->nrm = NRM + 4 * (size_t)y0 * W;
        out->rho = RHO + 4 * (size_t)y0 * W;
    }
    return LUX_OK;
}

static lux_status no_image(void *ctx, const char *path, uint32_t w, uint32_t h,
                           const uint8_t **rgba, lux_diag *d)
{
    (void)ctx;
    (void)rgba;
    return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "%s: image is 1x1, the view is %ux%u", path,
                        w, h);
}

TEST(paint_apply_runs_a_section_and_refuses_bad_ones)
{
    lux_view views[2] = {{.name = "front", .fov_deg = 55}, {.name = "lit", .fov_deg = 55,
                                                          .has_exposure = 1,
                                                          .exposure_ev = 4}};
    V.views = views;
    V.nviews = 2;
    pstate p;
    state_init(&p, 0.1f);
    paint_env env = {.gbuf = cpu_gbuf, .image = no_image, .work = &WK, .grid = &G,
                     .opts = paint_default_opts()};
    paint_stroke strokes[2] = {{70, 50, 8, 40}, {72, 52, 8, 40}};
    paint_section sec = {.view = "front", .strokes = strokes, .nstrokes = 2};
    lux_diag d = {0};
    CHECK_EQ_INT(paint_apply(&env, &V, &sec, &p.st, &d), LUX_OK);
    int painted = 0;
    for (uint32_t c = 0; c < V.ncaches; c++)
        painted += p.painted[c];
    CHECK(painted > 0);
    /* the section, run on G-buffer bands, equals its strokes run on the whole buffer */
    pstate q;
    state_init(&q, 0.1f);
    for (int k = 0; k < 2; k++)
        CHECK_EQ_INT(paint_stroke_apply(&WK, &G, &GB, &strokes[k], NULL, &q.st, NULL, NULL),
                     LUX_OK);
    int differ = 0;
    for (uint32_t c = 0; c < V.ncaches; c++)
        differ += p.E[c] != q.E[c] || p.imp[c] != q.imp[c] || p.painted[c] != q.painted[c];
    CHECK_EQ_INT(differ, 0);
    snprintf(sec.view, sizeof sec.view, "balcony");
    CHECK_EQ_INT(paint_apply(&env, &V, &sec, &p.st, &d), LUX_EINVAL);
    CHECK(strstr(d.msg, "balcony") != NULL);
    paint_section img = {.view = "front", .image = "x.png"};
    CHECK_EQ_INT(paint_apply(&env, &V, &img, &p.st, &d), LUX_EINVAL); /* no exposure */
    snprintf(img.view, sizeof img.view, "lit");
    CHECK_EQ_INT(paint_apply(&env, &V, &img, &p.st, &d), LUX_EFORMAT);
    paint_stroke off = {500, 50, 5, 10};
    CHECK_EQ_INT(paint_stroke_apply(&WK, &G, &GB, &off, NULL, &p.st, NULL, &d), LUX_EINVAL);
    paint_stroke sky = {2, 2, 1, 10}; /* top-left corner: outside the box */
    CHECK_EQ_INT(paint_stroke_apply(&WK, &G, &GB, &sky, NULL, &p.st, NULL, &d), LUX_EINVAL);
    V.views = NULL;
    V.nviews = 0;
}

TEST(stroke_syntax)
{
    paint_stroke s;
    CHECK_EQ_INT(paint_parse_stroke("640, 520, 60, 70", &s, NULL), LUX_OK);
    CHECK(s.x == 640 && s.y == 520 && s.r == 60 && s.L == 70);
    CHECK_EQ_INT(paint_parse_stroke("1,2,3", &s, NULL), LUX_EINVAL);
    CHECK_EQ_INT(paint_parse_stroke("1,2,3,4,5", &s, NULL), LUX_EINVAL);
    CHECK_EQ_INT(paint_parse_stroke("1,2,0,4", &s, NULL), LUX_EINVAL);
    CHECK_EQ_INT(paint_parse_stroke("1,2,3,-4", &s, NULL), LUX_EINVAL);
    CHECK_EQ_INT(paint_parse_stroke("1,nan,3,4", &s, NULL), LUX_EINVAL);
}

int main(void)
{
    setup();
    RUN(stroke_changes_exactly_the_caches_under_it);
    RUN(crack_pixels_paint_the_caches_facing_the_eye);
    RUN(solution_satisfies_the_kkt_conditions_of_the_objective);
    RUN(importance_history_decays_earlier_strokes);
    RUN(painted_image_sets_targets_from_grey_through_exposure);
    RUN(paint_apply_runs_a_section_and_refuses_bad_ones);
    RUN(stroke_syntax);
    free(POS);
    free(NRM);
    free(RHO);
    free(G_mem);
    free(WK_mem);
    fx_free(&V);
    return TEST_DONE();
}
