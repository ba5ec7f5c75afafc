/* The preview renderer against a second method: the luminance in the float image at a
 * pixel equals the CPU interpolation (core/interp) at the surface point a CPU ray cast
 * through that pixel hits, and the closed-form point-source luminance where caches are
 * dense; tone mapping against its formula; every mode free of GL errors. */
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>

#include "../core/interp.h"
#include "../core/view.h"
#include "../render/png.h"
#include "../render/rnd.h"
#include "harness.h"
#include "box_fixture.h"

#define W 128u
#define H 96u
#define PI 3.14159265358979323846

static lux_venue V;
static rnd_ctx *R;
static void *R_mem;
static int R_ok;
static float *E;
static interp_grid G;
static void *G_mem;
static const float LPOS[6] = {2.0f, 2.6f, 2.4f, 2.6f, 3.2f, 1.6f};
static const char *tmpdir;

static void setup(void)
{
    fx_build(&V, 16, 1.6f, 2, LPOS, 400.0f);
    E = calloc(V.ncaches, sizeof(float));
    for (uint32_t i = 0; i < V.ncaches; i++) /* levels 1 and 0.5 */
        E[i] = V.S[i] + 0.5f * V.S[V.ncaches + i];
    size_t gb = interp_grid_bytes(V.caches, V.ncaches);
    G_mem = malloc(gb);
    if (interp_grid_build(&G, V.caches, V.ncaches, G_mem, gb) != LUX_OK)
        fprintf(stderr, "interp grid build failed\n");
    /* the caches' reach against a wall standing at x = 1.7 (data only, no geometry): both
       shading paths must apply the reach rule as interp_at does */
    static uint8_t reach[4096 * LUX_REACH_DIRS];
    if (V.ncaches <= 4096) {
        for (uint32_t i = 0; i < V.ncaches; i++) {
            double t1[3], t2[3];
            interp_reach_frame(V.caches[i].n, t1, t2);
            for (int k = 0; k < LUX_REACH_DIRS; k++) {
                double f = 2 * PI * k / LUX_REACH_DIRS;
                double ux = cos(f) * t1[0] + sin(f) * t2[0], t = (1.7 - V.caches[i].p[0]) / ux;
                reach[i * LUX_REACH_DIRS + (uint32_t)k] =
                    interp_reach_code(t > 0 ? t : INFINITY, V.caches[i].r);
            }
        }
        V.cache_reach = reach;
        G.reach = reach;
    }
    size_t rb = rnd_workspace_bytes(W, H, V.ncaches);
    R_mem = malloc(rb);
    lux_diag d = {0};
    lux_status st = rnd_open(&R, W, H, V.ncaches, R_mem, rb, &d);
    if (st == LUX_OK)
        st = rnd_set_venue(R, &V, &d);
    if (st != LUX_OK)
        fprintf(stderr, "renderer: %s: %s\n", lux_strerror(st), d.msg);
    R_ok = st == LUX_OK;
    tmpdir = getenv("LUX_TMP") ? getenv("LUX_TMP") : "/tmp";
}

static lux_status cam_of(view_cam *c)
{
    static const float eye[3] = {2.0f, 2.2f, 7.0f}, target[3] = {1.8f, 1.2f, 0.5f};
    return view_setup(c, eye, target, 55.0f, 1, W, H, NULL);
}

static lux_status render_lit(view_cam *cam, int fixed, double ev)
{
    rnd_frame f = {.mode = RND_LIT, .E = E, .fixed_exposure = fixed, .ev = ev};
    lux_diag d = {0};
    lux_status st = cam_of(cam);
    if (st == LUX_OK)
        st = rnd_render(R, cam, &f, &d);
    if (st != LUX_OK)
        fprintf(stderr, "render: %s\n", d.msg);
    return st;
}

/* Both shading paths (tiles, and splatting as the fallback) against the CPU. */
static void lit_check(int force_splat)
{
    view_cam cam;
    rnd_force_splat(R, force_splat);
    CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    CHECK_EQ_INT(rnd_stats_of(R).tiled, !force_splat);
    /* the tile bounds cull entries (caches on the far walls of a corner tile, behind a
       tile's surface): the comparisons below then also check the culling is safe */
    if (!force_splat)
        CHECK(rnd_stats_of(R).list_used < rnd_stats_of(R).list_raw);
    rnd_force_splat(R, 0);
    int compared = 0, closed = 0, edge = 0;
    double worst = 0, worst_closed = 0;
    for (uint32_t y = 1; y < H; y += 3) {
        for (uint32_t x = 2; x < W; x += 3) {
            double dir[3];
            view_ray(&cam, x + 0.5, y + 0.5, dir);
            double t;
            float hit[3];
            int f = fx_raycast(cam.eye, dir, &t, hit);
            size_t i = (size_t)y * W + x;
            if (f < 0) {
                CHECK(rnd_mask(R)[i] == 0);
                continue;
            }
            float n[3];
            fx_normal(&fx_faces[f], n);
            /* near a face edge the rasteriser may pick the other face: skip those */
            double mind = 1e9;
            for (int k = 0; k < 3; k++) {
                if (n[k] != 0)
                    continue;
                double a = hit[k], b = FX_L - hit[k];
                mind = fmin(mind, fmin(a, b));
            }
            if (mind < 0.02) {
                edge++;
                continue;
            }
            CHECK(rnd_mask(R)[i] == 1);
            double e = 0;
            double wsum = interp_at(&G, hit, n, E, 1, 1, &e);
            if (!(wsum > 0))
                continue;
            double Lcpu = fx_faces[f].rho * e / PI;
            double rel = fabs(rnd_lum(R)[i] - Lcpu) / Lcpu;
            worst = fmax(worst, rel);
            compared++;
            /* well inside a face: caches dense on every side; and off the virtual wall's
               band, where each side blends its own caches only */
            if (mind > 0.6 && fabsf(hit[0] - 1.7f) > V.caches[0].r) {
                double Ec = fx_closed_E(&V.lum[0], hit, n) + 0.5 * fx_closed_E(&V.lum[1], hit, n);
                double Lc = fx_faces[f].rho * Ec / PI;
                worst_closed = fmax(worst_closed, fabs(rnd_lum(R)[i] - Lc) / Lc);
                closed++;
            }
        }
    }
    CHECK(compared > 800);
    CHECK(closed > 300);
    CHECK(worst <= 2e-3);
    CHECK(worst_closed <= 0.03);
    fprintf(stderr, "lit (%s): %d pixels vs interp_at, worst rel %.2e; %d vs closed form, "
                    "worst %.2e; %d edge pixels skipped\n",
            force_splat ? "splatted" : "tiled", compared, worst, closed, worst_closed, edge);
}

TEST(lit_matches_cpu_interpolation_and_closed_form)
{
    if (!R_ok)
        FAIL("no OSMesa context");
    lit_check(0);
    size_t n = (size_t)W * H;
    float *tiled = malloc(n * sizeof(float));
    memcpy(tiled, rnd_lum(R), n * sizeof(float));
    lit_check(1);
    /* the two GPU paths agree on every pixel */
    double worst = 0;
    size_t wi = 0;
    for (size_t i = 0; i < n; i++) {
        double a = tiled[i], b = rnd_lum(R)[i];
        double rel = fabs(a - b) / fmax(fabs(b), 1e-6);
        if (rel > worst)
            worst = rel, wi = i;
    }
    if (worst > 1e-4)
        fprintf(stderr, "tiled vs splatted: worst %.3g at pixel %zu,%zu (%g vs %g)\n", worst,
                wi % W, wi / W, (double)tiled[wi], (double)rnd_lum(R)[wi]);
    CHECK(worst <= 1e-4);
    /* lists that overflow at the base tile side are binned with larger tiles: same image */
    uint32_t cap = rnd_stats_of(R).list_cap;
    view_cam cam;
    CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    rnd_set_list_cap(R, rnd_stats_of(R).list_used * 2 / 3);
    CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    CHECK(rnd_stats_of(R).tiled && rnd_stats_of(R).frame_tile > rnd_stats_of(R).tile);
    rnd_set_list_cap(R, cap);
    worst = 0;
    for (size_t i = 0; i < n; i++) { /* (an fmax reduction here crashes aarch64 gcc 12) */
        double rel = fabs(tiled[i] - rnd_lum(R)[i]) / fmax(fabs(rnd_lum(R)[i]), 1e-6);
        if (rel > worst)
            worst = rel, wi = i;
    }
    if (worst > 1e-4)
        fprintf(stderr, "larger tiles: worst %.3g at pixel %zu\n", worst, wi);
    CHECK(worst <= 1e-4);
    free(tiled);
}

/* Caches that sit off their surface (pushed along the normal by up to 0.3 r) with tilted
 * normals reach pixels through the whole depth of their support and at grazing cosines:
 * the tile-bounds culling (sphere, normal slab, normal cone) must keep every cache that
 * gives weight, so the tiled image equals the splatted one on every pixel. */
TEST(tile_culling_keeps_every_cache_that_gives_weight)
{
    if (!R_ok)
        FAIL("no OSMesa context");
    lux_venue V2 = V;
    lux_cache *cs = malloc(V.ncaches * sizeof *cs);
    for (uint32_t i = 0; i < V.ncaches; i++) {
        lux_cache c = V.caches[i];
        double off = 0.3 * c.r * ((int)(i % 5) - 2) / 2.0, tilt = 1.5 * ((int)(i % 3) - 1);
        int a = fabsf(c.n[0]) > 0.5f ? 1 : 0; /* a tangent axis */
        float n[3] = {c.n[0], c.n[1], c.n[2]};
        n[a] += (float)tilt;
        float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int k = 0; k < 3; k++) {
            c.p[k] += (float)(off * c.n[k]);
            c.n[k] = n[k] / len;
        }
        cs[i] = c;
    }
    V2.caches = cs;
    lux_diag d = {0};
    CHECK_EQ_INT(rnd_set_venue(R, &V2, &d), LUX_OK);
    size_t n = (size_t)W * H;
    float *tiled = malloc(n * sizeof(float));
    view_cam cam;
    CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    CHECK(rnd_stats_of(R).tiled && rnd_stats_of(R).list_used < rnd_stats_of(R).list_raw);
    memcpy(tiled, rnd_lum(R), n * sizeof(float));
    rnd_force_splat(R, 1);
    CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    rnd_force_splat(R, 0);
    double worst = 0;
    size_t lit = 0;
    for (size_t i = 0; i < n; i++) {
        double rel = fabs(tiled[i] - rnd_lum(R)[i]) / fmax(fabs(rnd_lum(R)[i]), 1e-6);
        if (rel > worst)
            worst = rel;
        lit += rnd_lum(R)[i] > 0;
    }
    fprintf(stderr, "off-surface caches: %u of %u list entries kept, %zu lit pixels, "
                    "tiled vs splatted worst rel %.2e\n",
            rnd_stats_of(R).list_used, rnd_stats_of(R).list_raw, lit, worst);
    CHECK(lit > n / 2);
    CHECK(worst <= 1e-4);
    CHECK_EQ_INT(rnd_set_venue(R, &V, &d), LUX_OK);
    free(tiled);
    free(cs);
}

TEST(colour_venue_shades_each_channel)
{
    if (!R_ok)
        FAIL("no OSMesa context");
    static const float col[3] = {1.3f, 0.9f, 0.4f};
    lux_venue v3 = V;
    v3.nchannels = 3;
    float *E3 = malloc(3 * (size_t)V.ncaches * sizeof(float));
    for (int c = 0; c < 3; c++)
        for (uint32_t i = 0; i < V.ncaches; i++)
            E3[(size_t)c * V.ncaches + i] = col[c] * E[i] * (1.0f + 0.1f * (float)c * V.caches[i].p[0]);
    CHECK_EQ_INT(rnd_set_venue(R, &v3, NULL), LUX_OK);
    view_cam cam;
    CHECK_EQ_INT(cam_of(&cam), LUX_OK);
    rnd_frame f = {.mode = RND_LIT, .E = E3};
    CHECK_EQ_INT(rnd_render(R, &cam, &f, NULL), LUX_OK);
    CHECK_EQ_INT(rnd_stats_of(R).tiled, 1);
    int compared = 0;
    double worst = 0;
    for (uint32_t y = 3; y < H; y += 5)
        for (uint32_t x = 3; x < W; x += 5) {
            double dir[3], t, e[3];
            float hit[3], n[3];
            view_ray(&cam, x + 0.5, y + 0.5, dir);
            int fc = fx_raycast(cam.eye, dir, &t, hit);
            size_t i = (size_t)y * W + x;
            if (fc < 0 || !rnd_mask(R)[i])
                continue;
            fx_normal(&fx_faces[fc], n);
            float px4[4];
            int ok = rnd_pixel(R, x, y, px4);
            for (int c = 0; c < 3 && ok; c++) {
                ok = interp_at(&G, hit, n, E3 + (size_t)c * V.ncaches, 1, 1, &e[c]) > 0;
                double Lc = fx_faces[fc].rho * e[c] / PI;
                double rel = fabs(px4[c] - Lc) / Lc;
                if (rel > 0.05)
                    ok = 0; /* an edge pixel won by the other face */
                else if (rel > worst) {
                    worst = rel;
                    if (rel > 2e-3)
                        fprintf(stderr, "colour: pixel %u,%u channel %d: %g vs %g\n", x, y, c,
                                (double)px4[c], Lc);
                }
            }
            compared += ok;
        }
    CHECK(compared > 200);
    CHECK(worst <= 2e-3);
    /* error mode in colour: one tiled pass (three channels and the miss per entry) gives
       the splatted two-pass image, in the colour look's tone mapping */
    float *err = malloc(V.ncaches * sizeof(float)), *tiled = malloc(W * H * sizeof(float));
    for (uint32_t i = 0; i < V.ncaches; i++)
        err[i] = 0.5f + V.caches[i].p[1];
    rnd_frame fe = {.mode = RND_ERROR, .E = E3, .err = err};
    CHECK_EQ_INT(rnd_render(R, &cam, &fe, NULL), LUX_OK);
    CHECK_EQ_INT(rnd_stats_of(R).tiled, 1);
    double key = rnd_tonemap(R)->log_avg;
    memcpy(tiled, rnd_lum(R), W * H * sizeof(float));
    rnd_force_splat(R, 1);
    CHECK_EQ_INT(rnd_render(R, &cam, &fe, NULL), LUX_OK);
    rnd_force_splat(R, 0);
    CHECK_NEAR(rnd_tonemap(R)->log_avg, key, 1e-5 * key);
    worst = 0;
    for (size_t i = 0; i < (size_t)W * H; i++) {
        double rel = fabs(tiled[i] - rnd_lum(R)[i]) / fmax(fabs(rnd_lum(R)[i]), 1e-6);
        worst = rel > worst ? rel : worst;
    }
    CHECK(worst <= 1e-4);
    free(err);
    free(tiled);
    CHECK_EQ_INT(rnd_set_venue(R, &V, NULL), LUX_OK);
    free(E3);
}

TEST(gbuffer_holds_the_surface_point_of_each_pixel)
{
    if (!R_ok)
        FAIL("no OSMesa context");
    view_cam cam;
    CHECK_EQ_INT(cam_of(&cam), LUX_OK);
    size_t n = (size_t)W * H;
    float *pos = malloc(n * 4 * sizeof(float)), *nrm = malloc(n * 4 * sizeof(float)),
          *rho = malloc(n * 4 * sizeof(float));
    CHECK_EQ_INT(rnd_gbuffer(R, &cam, 0, 0, pos, nrm, rho, NULL), LUX_OK);
    /* each cache centre in view lands on the pixel whose G-buffer point is nearest it */
    int checked = 0;
    for (uint32_t c = 0; c < V.ncaches; c += 7) {
        double p[3] = {V.caches[c].p[0], V.caches[c].p[1], V.caches[c].p[2]}, px, py, z;
        if (!view_project(&cam, p, &px, &py, &z) || px < 0 || py < 0 || px >= W || py >= H)
            continue;
        size_t i = (size_t)py * W + (size_t)px;
        if (pos[4 * i + 3] != 1.0f)
            continue;
        double nd = 0, off = 0, q[3];
        for (size_t k = 0; k < 3; k++) {
            q[k] = pos[4 * i + k];
            off += (q[k] - p[k]) * V.caches[c].n[k];
            nd += nrm[4 * i + k] * V.caches[c].n[k];
        }
        if (nd < 0.999)
            continue; /* on an edge, another face won the pixel */
        /* the stored point lies on the cache's plane and projects into this very pixel */
        CHECK(fabs(off) < 1e-4);
        double qx, qy, qz;
        CHECK(view_project(&cam, q, &qx, &qy, &qz));
        CHECK(fabs(qx - (floor(px) + 0.5)) < 1e-2 && fabs(qy - (floor(py) + 0.5)) < 1e-2);
        CHECK_NEAR(rho[4 * i], V.caches[c].rho[0], 1e-6);
        checked++;
    }
    CHECK(checked > 30);
    free(pos);
    free(nrm);
    free(rho);
}

TEST(tone_mapping_follows_reinhard_and_fixed_exposure)
{
    if (!R_ok)
        FAIL("no OSMesa context");
    view_cam cam;
    CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    size_t n = (size_t)W * H;
    double s = 0;
    size_t cnt = 0;
    for (size_t i = 0; i < n; i++) {
        if (rnd_mask(R)[i]) {
            s += log(1e-4 + rnd_lum(R)[i]);
            cnt++;
        }
    }
    double lavg = exp(s / (double)cnt);
    CHECK_REL(rnd_tonemap(R)->log_avg, lavg, 1e-9);
    int bad = 0;
    for (size_t i = 0; i < n; i += 5) {
        if (!rnd_mask(R)[i])
            continue;
        double Ls = 0.18 * rnd_lum(R)[i] / lavg, Ld = Ls / (1 + Ls); /* grey surfaces */
        double enc = Ld <= 0.0031308 ? 12.92 * Ld : 1.055 * pow(Ld, 1 / 2.4) - 0.055;
        int want = (int)floor(enc * 255 + 0.5);
        if (abs((int)rnd_rgb(R)[3 * i + 1] - want) > 1)
            bad++;
    }
    CHECK_EQ_INT(bad, 0);
    /* fixed exposure: Ld = L / (1.2 * 2^EV) */
    CHECK_EQ_INT(render_lit(&cam, 1, 3.0), LUX_OK);
    bad = 0;
    for (size_t i = 0; i < n; i += 5) {
        if (!rnd_mask(R)[i])
            continue;
        double Ld = fmin(1.0, rnd_lum(R)[i] / (1.2 * 8.0));
        double enc = Ld <= 0.0031308 ? 12.92 * Ld : 1.055 * pow(Ld, 1 / 2.4) - 0.055;
        if (abs((int)rnd_rgb(R)[3 * i] - (int)floor(enc * 255 + 0.5)) > 1)
            bad++;
    }
    CHECK_EQ_INT(bad, 0);
}

TEST(every_mode_renders_without_gl_error)
{
    if (!R_ok)
        FAIL("no OSMesa context");
    view_cam cam;
    CHECK_EQ_INT(cam_of(&cam), LUX_OK);
    float *err = calloc(V.ncaches, sizeof(float)), *imp = calloc(V.ncaches, sizeof(float));
    for (uint32_t i = 0; i < V.ncaches; i++) {
        err[i] = 0.25f * E[i];
        imp[i] = (float)(i % 10) / 10.0f;
    }
    static const double levels[2] = {1.0, 0.0};
    for (int m = RND_LIT; m <= RND_ALBEDO; m++) {
        rnd_frame f = {.mode = (rnd_mode)m, .E = E, .err = err, .importance = imp,
                       .levels = levels};
        lux_diag d = {0};
        lux_status st = rnd_render(R, &cam, &f, &d);
        if (st != LUX_OK)
            fprintf(stderr, "mode %d: %s\n", m, d.msg);
        CHECK_EQ_INT(st, LUX_OK);
        size_t lit = 0;
        for (size_t i = 0; i < (size_t)W * H; i++)
            lit += rnd_mask(R)[i];
        CHECK(lit > (size_t)W * H / 2);
        if (m == RND_ALBEDO) { /* the back wall (rho 0.7) is at the centre of the view */
            float px4[4];
            CHECK(rnd_pixel(R, W / 2, H / 2, px4));
            CHECK_NEAR(px4[0], 0.7, 1e-6);
        }
        if (m == RND_LIT) { /* luminaire P1 (level 1) marker at its projected pixel */
            double p[3] = {LPOS[0], LPOS[1], LPOS[2]}, px, py, z;
            CHECK(view_project(&cam, p, &px, &py, &z));
            size_t c = (size_t)py * W + (size_t)px;
            CHECK_EQ_INT(rnd_rgb(R)[3 * c], 255);
            CHECK_EQ_INT(rnd_rgb(R)[3 * c + 2], 40);
        }
    }
    rnd_frame bad = {.mode = RND_ERROR, .E = E};
    CHECK_EQ_INT(rnd_render(R, &cam, &bad, NULL), LUX_EINVAL);
    free(err);
    free(imp);
}

/* The miss image of error mode against interp_at of the misses, on the path chosen by
 * force_splat; returns how many pixels were compared. */
static int error_check(const view_cam *cam, const float *err, int force_splat)
{
    rnd_frame f = {.mode = RND_ERROR, .E = E, .err = err};
    rnd_force_splat(R, force_splat);
    CHECK_EQ_INT(rnd_render(R, cam, &f, NULL), LUX_OK);
    rnd_force_splat(R, 0);
    CHECK_EQ_INT(rnd_stats_of(R).tiled, !force_splat);
    int compared = 0;
    double worst = 0;
    for (uint32_t y = 2; y < H; y += 5) {
        for (uint32_t x = 2; x < W; x += 5) {
            double dir[3], t;
            float hit[3], n[3];
            view_ray(cam, x + 0.5, y + 0.5, dir);
            int fc = fx_raycast(cam->eye, dir, &t, hit);
            size_t i = (size_t)y * W + x;
            if (fc < 0 || !rnd_mask(R)[i])
                continue;
            fx_normal(&fx_faces[fc], n);
            double e = 0;
            if (!(interp_at(&G, hit, n, err, 1, 1, &e) > 0))
                continue;
            double lcpu = e; /* grey: luminance of (e, e, e) is e */
            double rel = fabs(rnd_lum(R)[i] - lcpu) / lcpu;
            if (rel > 0.05)
                continue; /* an edge pixel won by the other face */
            worst = fmax(worst, rel);
            compared++;
        }
    }
    CHECK(compared > 200);
    CHECK(worst <= 2e-3);
    return compared;
}

/* Error mode: the miss, interpolated like the light, in the lit frame's tone mapping; by
 * tiles in one pass with the light, and by splatting in two, to the same image. */
TEST(error_mode_shows_interpolated_miss_in_cdm2)
{
    if (!R_ok)
        FAIL("no OSMesa context");
    view_cam cam;
    CHECK_EQ_INT(cam_of(&cam), LUX_OK);
    float *err = calloc(V.ncaches, sizeof(float));
    for (uint32_t i = 0; i < V.ncaches; i++)
        err[i] = (float)(1.0 + V.caches[i].p[0]); /* a linear field of "misses" */
    size_t n = (size_t)W * H;
    float *tiled = malloc(n * sizeof(float));
    uint8_t *trgb = malloc(3 * n);
    error_check(&cam, err, 0);
    double key_tiled = rnd_tonemap(R)->log_avg;
    float px[4];
    CHECK(rnd_pixel(R, W / 2, H / 2, px)); /* the pixel read is the miss image's */
    CHECK_NEAR(px[0], rnd_lum(R)[(size_t)(H / 2) * W + W / 2], 1e-5 * fabs(px[0]) + 1e-9);
    memcpy(tiled, rnd_lum(R), n * sizeof(float));
    memcpy(trgb, rnd_rgb(R), 3 * n);
    error_check(&cam, err, 1);
    CHECK_NEAR(rnd_tonemap(R)->log_avg, key_tiled, 1e-5 * key_tiled); /* the key comes from the light */
    double worst = 0;
    int rgb_off = 0;
    for (size_t i = 0; i < n; i++) {
        double rel = fabs(tiled[i] - rnd_lum(R)[i]) / fmax(fabs(rnd_lum(R)[i]), 1e-6);
        worst = rel > worst ? rel : worst;
        for (int k = 0; k < 3; k++)
            rgb_off += abs((int)trgb[3 * i + (size_t)k] - (int)rnd_rgb(R)[3 * i + (size_t)k]) > 1;
    }
    fprintf(stderr, "error mode: tiled (one pass) vs splatted (two), worst rel %.2e\n", worst);
    CHECK(worst <= 1e-4);
    CHECK_EQ_INT(rgb_off, 0);
    free(tiled);
    free(trgb);
    free(err);
}

TEST(pfm_and_png_read_back_what_was_rendered)
{
    if (!R_ok)
        FAIL("no OSMesa context");
    view_cam cam;
    CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    char p1[512], p2[512];
    snprintf(p1, sizeof p1, "%s/test_render.pfm", tmpdir);
    snprintf(p2, sizeof p2, "%s/test_render.png", tmpdir);
    CHECK_EQ_INT(rnd_write(R, p1, NULL), LUX_OK);
    CHECK_EQ_INT(rnd_write(R, p2, NULL), LUX_OK);
    size_t n = (size_t)W * H;
    float *v = malloc(n * sizeof(float));
    uint8_t *rgba = malloc(n * 4);
    CHECK_EQ_INT(pfm_read(p1, W, H, v, NULL), LUX_OK);
    CHECK(memcmp(v, rnd_lum(R), n * sizeof(float)) == 0);
    unsigned char *scratch = malloc(png_scratch_bytes(W));
    png_scratch s = {scratch, png_scratch_bytes(W), 0};
    CHECK_EQ_INT(png_read_rgba(p2, W, H, rgba, &s, NULL), LUX_OK);
    int diff = 0;
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++)
            diff += rgba[4 * i + (size_t)k] != rnd_rgb(R)[3 * i + (size_t)k];
    CHECK_EQ_INT(diff, 0);
    lux_diag d = {0};
    CHECK_EQ_INT(png_read_rgba(p2, W + 1, H, rgba, &s, &d), LUX_EFORMAT);
    CHECK(strstr(d.msg, "128x96") != NULL);
    free(v);
    free(rgba);
    free(scratch);
}

TEST(frames_do_not_grow_the_heap)
{
#if defined(__SANITIZE_ADDRESS__)
    SKIP("heap accounting is not meaningful under ASan");
#else
    if (!R_ok)
        FAIL("no OSMesa context");
    view_cam cam;
    for (int i = 0; i < 2; i++)
        CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    size_t before = mallinfo2().uordblks;
    for (int i = 0; i < 4; i++)
        CHECK_EQ_INT(render_lit(&cam, 0, 0), LUX_OK);
    size_t after = mallinfo2().uordblks;
    fprintf(stderr, "heap in use: %zu before, %zu after 4 more frames\n", before, after);
    CHECK(after <= before + 4096);
#endif
}

int main(void)
{
    setup();
    RUN(lit_matches_cpu_interpolation_and_closed_form);
    RUN(tile_culling_keeps_every_cache_that_gives_weight);
    RUN(colour_venue_shades_each_channel);
    RUN(gbuffer_holds_the_surface_point_of_each_pixel);
    RUN(tone_mapping_follows_reinhard_and_fixed_exposure);
    RUN(every_mode_renders_without_gl_error);
    RUN(error_mode_shows_interpolated_miss_in_cdm2);
    RUN(pfm_and_png_read_back_what_was_rendered);
    RUN(frames_do_not_grow_the_heap);
    rnd_close(R);
    free(R_mem);
    free(G_mem);
    free(E);
    fx_free(&V);
    return TEST_DONE();
}
