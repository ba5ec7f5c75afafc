/* Per-pixel direct light (render/direct.c) against closed forms at 1280x720, each pixel's
 * surface point found by a CPU ray cast through the pixel centre (core/view.h):
 *  - a spot over a plane: L = rho/pi I(theta) cos / d^2 with the profile written out here
 *    from DESIGN.md (0.5 at beam/2, 0.1 at field/2, super-Gaussian between, 0 beyond),
 *    within 2 % inside the field, 0 outside, wherever the analytic classification of the
 *    pixel's neighbours within 1 px agrees (the edge lies within 1 px);
 *  - an occluder between a point source and the plane: the shadow is the analytic
 *    projection of the square, outside 2 px of its outline;
 *  - an asymmetric LM-63 file on a wall: the candela table (ies_candela at the angles
 *    computed here) within 2 %;
 *  - the CPU twin (rdir_point, lum.c photometry + CPU shadow lookup, as measure uses)
 *    equals the shader's pixel at the G-buffer point;
 *  - a profile's table with a faint tail: no light past the angle (found from the table)
 *    beyond which it stays below RDIR_IES_CUT of its peak, the table within 2 % inside,
 *    the twin cutting the same.
 * Every test runs twice: through the full per-pixel path, then with a relighting cache
 * attached (render/relight.h: the frame composited on the CPU from the cache the first
 * frame of the view builds), against the same closed forms. */
#include <stdio.h>
#include <stdlib.h>

#include "../core/ies.h"
#include "../core/lum.h"
#include "../core/view.h"
#include "../render/direct.h"
#include "../render/relight.h"
#include "../render/rnd.h"
#include "harness.h"

/* 1280x720; 320x180 under softpipe (the aarch64 run under qemu), where a frame of the
 * full size takes minutes: the tolerances are in pixels and hold at either size. */
static uint32_t W = 1280u, H = 720u;
static double SCALE = 1.0; /* pixel counts relative to 1280x720 */
#define PI 3.14159265358979323846
#define RHO 0.5f

static lux_venue V;
static lux_surface surf[1];
static lux_cache cache[1];
static lux_luminaire lum[1];
static float verts[3 * 12];
static uint32_t tris[3 * 6], tsurf[6];
static float S[1];
static rnd_ctx *R;
static rdir_ctx D;
static void *R_mem, *D_mem, *L_mem;
static size_t D_bytes, L_bytes;
static rlt_ctx RL;
static int RELIT; /* 1: frames through the relighting cache */
static view_cam cam;
static int ok_gl;

static void quad(const float q[12])
{
    uint32_t v0 = V.nverts, t = V.ntris;
    memcpy(verts + 3 * v0, q, 12 * sizeof(float));
    V.nverts += 4;
    uint32_t idx[6] = {v0, v0 + 1, v0 + 2, v0, v0 + 2, v0 + 3};
    memcpy(tris + 3 * t, idx, sizeof idx);
    tsurf[t] = tsurf[t + 1] = 0;
    V.ntris += 2;
}

/* The floor z = 0 over [-10, 10]^2 facing +z, and optionally a square occluder of half
 * side 0.5 at z = 2 or a wall at y = 3 facing -y. One luminaire l. */
static void scene(int occluder, int wall, const lux_luminaire *l)
{
    memset(&V, 0, sizeof V);
    memset(surf, 0, sizeof surf);
    snprintf(surf[0].material, sizeof surf[0].material, "grey");
    surf[0].rho[0] = surf[0].rho[1] = surf[0].rho[2] = RHO;
    surf[0].area = 1;
    static const float fl[12] = {-10, -10, 0, 10, -10, 0, 10, 10, 0, -10, 10, 0};
    static const float oc[12] = {-0.5f, -0.5f, 2, 0.5f, -0.5f, 2, 0.5f, 0.5f, 2, -0.5f, 0.5f, 2};
    static const float wl[12] = {-10, 3, -1, 10, 3, -1, 10, 3, 9, -10, 3, 9};
    V.verts = verts, V.tris = tris, V.tri_surface = tsurf;
    quad(fl);
    if (occluder)
        quad(oc);
    if (wall)
        quad(wl);
    memset(cache, 0, sizeof cache);
    cache[0].p[0] = 9, cache[0].p[1] = 9, cache[0].n[2] = 1, cache[0].r = 0.3f;
    cache[0].rho[0] = cache[0].rho[1] = cache[0].rho[2] = RHO;
    lum[0] = *l;
    V.nsurfaces = 1, V.surfaces = surf, V.ncaches = 1, V.caches = cache;
    V.nlum = 1, V.lum = lum, V.nchannels = 1, V.S = S, V.up = 2;
}

static lux_luminaire make_lum(uint32_t type, float x, float y, float z, float ax, float ay,
                              float az, float peak)
{
    lux_luminaire l;
    memset(&l, 0, sizeof l);
    snprintf(l.name, sizeof l.name, "L");
    l.type = type;
    l.pos[0] = x, l.pos[1] = y, l.pos[2] = z;
    l.aim[0] = ax, l.aim[1] = ay, l.aim[2] = az;
    l.color[0] = l.color[1] = l.color[2] = 1;
    l.peak_cd = peak;
    l.scale = 10000;
    l.candidate_set = -1;
    return l;
}

/* Open the renderer and the maps for V and render one lit frame with the luminaire at
 * full, the caches contributing nothing (E = 0). */
static int render_direct(const float eye[3], const float target[3])
{
    lux_diag d = {0};
    static float E0[1];
    double lv[1] = {1.0};
    if (!ok_gl)
        return 0;
    if (rnd_set_venue(R, &V, &d) != LUX_OK || view_setup(&cam, eye, target, 60.0f, 2, W, H, &d) != LUX_OK) {
        fprintf(stderr, "set-up: %s\n", d.msg);
        return 0;
    }
    if (rdir_open(&D, R, lv, D_mem, D_bytes, &d) != LUX_OK) {
        fprintf(stderr, "rdir_open: %s\n", d.msg);
        return 0;
    }
    if (RELIT && rlt_open(&RL, R, &D, L_mem, L_bytes, &d) != LUX_OK) {
        fprintf(stderr, "rlt_open: %s\n", d.msg);
        return 0;
    }
    rnd_frame f = {.mode = RND_LIT, .E = E0, .fixed_exposure = 1, .ev = 6, .direct_levels = lv};
    if (rnd_render(R, &cam, &f, &d) != LUX_OK) {
        fprintf(stderr, "rnd_render: %s\n", d.msg);
        return 0;
    }
    if (RELIT && !rnd_relit(R)) {
        fprintf(stderr, "relight: the frame did not come from the cache (%s)\n", RL.why);
        return 0;
    }
    return 1;
}

/* The point where the ray through pixel centre (x, y) meets plane k = c (k: 1 y, 2 z);
 * 0 when it does not (behind the eye). */
static int hit(double x, double y, int k, double c, double p[3])
{
    double dir[3];
    view_ray(&cam, x + 0.5, y + 0.5, dir);
    if (fabs(dir[k]) < 1e-12)
        return 0;
    double t = (c - cam.eye[k]) / dir[k];
    for (int i = 0; i < 3; i++)
        p[i] = cam.eye[i] + t * dir[i];
    return t > 0;
}

static double lum_at(uint32_t x, uint32_t y)
{
    return rnd_lum(R)[(size_t)y * W + x];
}

/* DESIGN.md's spot: I = peak exp(-ln2 (t / tb)^p), p = ln(ln 10 / ln 2) / ln(tf / tb). */
static double spot_I(double peak, double beam, double field, double t)
{
    double tb = 0.5 * beam * PI / 180, tf = 0.5 * field * PI / 180;
    if (t > tf)
        return 0;
    double p = log(log(10.0) / log(2.0)) / log(tf / tb);
    return peak * exp(-log(2.0) * pow(t / tb, p));
}

/* The CPU twin measure uses (rdir_point: lum.c photometry and the read-back maps) at the
 * G-buffer point of sampled pixels of the last frame against the shader's luminance
 * there: how many of the *n sampled differ by more than 2 %. */
static size_t twin_differ(size_t *n)
{
    double lv[1] = {1.0};
    size_t bad = 0;
    *n = 0;
    for (uint32_t y = 3; y < H; y += 7)
        for (uint32_t x = 5; x < W; x += 11) {
            float pp[3], pn[3];
            if (!rnd_probe(R, x, y, pp, pn))
                continue;
            double p[3] = {pp[0], pp[1], pp[2]}, nn[3] = {pn[0], pn[1], pn[2]}, e[3];
            rdir_point(&D, lv, p, nn, e);
            double L = RHO / PI * e[0], Lg = lum_at(x, y);
            (*n)++;
            bad += fabs(L - Lg) > 0.02 * fmax(L, Lg) + 1e-9;
        }
    return bad;
}

/* Load scenes/ies/NAME.ies of the repository (LUX_ROOT); 0 when it cannot be read. */
static int load_ies(const char *name, lux_ies *t)
{
    const char *root = getenv("LUX_ROOT");
    char path[1024];
    lux_diag d = {0};
    snprintf(path, sizeof path, "%s/scenes/ies/%s.ies", root ? root : ".", name);
    return ies_load(path, t, &d) == LUX_OK;
}

TEST(spot_over_a_plane_matches_the_closed_form_and_its_edge)
{
    lux_luminaire l = make_lum(LUX_LUM_SPOT, 0.3f, -0.2f, 4, 0, 0, -1, 20000);
    l.beam_deg = 30, l.field_deg = 45;
    scene(0, 0, &l);
    static const float eye[3] = {0, -7, 7}, tg[3] = {0, 0, 0};
    if (!render_direct(eye, tg))
        SKIP("no GL context");
    const double pos[3] = {0.3, -0.2, 4}, tf = 22.5 * PI / 180;
    size_t inside = 0, outside = 0, bad = 0;
    double worst = 0;
    for (uint32_t y = 1; y + 1 < H; y++)
        for (uint32_t x = 1; x + 1 < W; x++) {
            int cls[9], same = 1;
            double p[3] = {0, 0, 0}, ref = 0;
            for (int q = 0; q < 9; q++) {
                double pq[3];
                int dx = q % 3 - 1, dy = q / 3 - 1;
                if (!hit((double)x + dx, (double)y + dy, 2, 0, pq))
                    return;
                double dv[3] = {pq[0] - pos[0], pq[1] - pos[1], pq[2] - pos[2]};
                double dist = sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]);
                double t = acos(-dv[2] / dist);
                cls[q] = t < tf;
                if (q == 4) {
                    memcpy(p, pq, sizeof p);
                    ref = RHO / PI * spot_I(20000, 30, 45, t) * (-dv[2] / dist) / (dist * dist);
                }
                same &= cls[q] == cls[0];
            }
            if (fabs(p[0]) > 9.5 || fabs(p[1]) > 9.5 || !same)
                continue; /* within 1 px of the analytic edge, or off the floor */
            double L = lum_at(x, y);
            if (cls[4]) {
                inside++;
                double e = fabs(L - ref) / ref;
                worst = e > worst ? e : worst;
                bad += e > 0.02;
            } else {
                outside++;
                bad += L != 0.0;
            }
        }
    printf("spot: %zu pixels inside, %zu outside, worst %.4f\n", inside, outside, worst);
    CHECK(inside > 20000 * SCALE && outside > 20000 * SCALE);
    CHECK_EQ_INT(bad, 0);
}

TEST(occluder_shadow_is_the_analytic_projection)
{
    lux_luminaire l = make_lum(LUX_LUM_ISOTROPIC, 0, 0, 4, 0, 0, -1, 5000);
    scene(1, 0, &l);
    static const float eye[3] = {0.5f, -6, 8}, tg[3] = {0, 0, 0};
    if (!render_direct(eye, tg))
        SKIP("no GL context");
    size_t shadow = 0, lit = 0, bad = 0;
    for (uint32_t y = 2; y + 2 < H; y++)
        for (uint32_t x = 2; x + 2 < W; x++) {
            int cls[25], same = 1, sees_occluder = 0;
            double p[3] = {0, 0, 0};
            for (int q = 0; q < 25; q++) {
                double pq[3], po[3];
                int dx = q % 5 - 2, dy = q / 5 - 2;
                if (!hit((double)x + dx, (double)y + dy, 2, 0, pq))
                    return;
                if (hit((double)x + dx, (double)y + dy, 2, 2, po) && fabs(po[0]) <= 0.5 && fabs(po[1]) <= 0.5)
                    sees_occluder = 1;
                cls[q] = fabs(pq[0]) < 1.0 && fabs(pq[1]) < 1.0; /* the square x 4/2 */
                if (q == 12)
                    memcpy(p, pq, sizeof p);
                same &= cls[q] == cls[0];
            }
            if (sees_occluder || !same || fabs(p[0]) > 9.5 || fabs(p[1]) > 9.5)
                continue;
            double L = lum_at(x, y);
            double d2 = p[0] * p[0] + p[1] * p[1] + 16, ref = RHO / PI * 5000 * (4 / sqrt(d2)) / d2;
            if (cls[12]) {
                shadow++;
                bad += L != 0.0;
            } else {
                lit++;
                bad += fabs(L - ref) > 0.02 * ref;
            }
        }
    printf("shadow: %zu shadowed, %zu lit pixels\n", shadow, lit);
    CHECK(shadow > 5000 * SCALE && lit > 100000 * SCALE);
    CHECK_EQ_INT(bad, 0);
}

/* The CPU twin measure uses: lum.c photometry and the read-back maps at the G-buffer
 * point of sampled pixels, against the shader's luminance there. */
TEST(cpu_twin_equals_the_shader)
{
    lux_luminaire l = make_lum(LUX_LUM_ISOTROPIC, 0, 0, 4, 0, 0, -1, 5000);
    scene(1, 0, &l);
    static const float eye[3] = {0.5f, -6, 8}, tg[3] = {0, 0, 0};
    if (!render_direct(eye, tg))
        SKIP("no GL context");
    size_t n = 0, bad = twin_differ(&n);
    printf("twin: %zu pixels, %zu differ\n", n, bad);
    CHECK(n > 5000 * SCALE);
    CHECK(bad <= n / 500); /* texel-boundary pixels of the shadow outline */
}

TEST(asymmetric_ies_on_a_wall_follows_its_table)
{
    static lux_ies t;
    if (!load_ies("cyc-flood-asym", &t))
        SKIP("scenes/ies/cyc-flood-asym.ies not readable");
    lux_luminaire l = make_lum(LUX_LUM_IES, 0, 0, 0.5f, 0.3f, 1, 0.4f, 0);
    l.ies_table = 0;
    scene(0, 1, &l);
    V.nies = 1;
    V.ies = &t;
    lum_model m; /* the luminaire's frame (C0, C90) as the bake defines it */
    lux_luminaire lc = l;
    CHECK_EQ_INT(lum_model_init_up(&m, &lc, &t, 2), LUX_OK);
    double peak = ies_peak(&t);
    static const float eye[3] = {0, -3, 2}, tg[3] = {0, 3, 2};
    if (!render_direct(eye, tg)) {
        ies_free(&t);
        SKIP("no GL context");
    }
    size_t n = 0, bad = 0;
    double worst = 0;
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            double p[3];
            if (!hit(x, y, 1, 3, p) || p[2] < 0.05 || p[2] > 8.9) /* above the floor */
                continue;
            double dv[3] = {p[0] - m.pos[0], p[1] - m.pos[1], p[2] - m.pos[2]};
            double dist = sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]), u[3];
            for (int k = 0; k < 3; k++)
                u[k] = dv[k] / dist;
            double g = acos(u[0] * m.axis[0] + u[1] * m.axis[1] + u[2] * m.axis[2]) * 180 / PI;
            double c = atan2(u[0] * m.c90[0] + u[1] * m.c90[1] + u[2] * m.c90[2],
                             u[0] * m.c0[0] + u[1] * m.c0[1] + u[2] * m.c0[2]) * 180 / PI;
            double I = ies_candela(&t, g, c);
            if (I < 0.05 * peak || g > 88)
                continue; /* the dim rim and the table's last gamma row */
            double ref = RHO / PI * I * u[1] / (dist * dist); /* wall normal -y */
            double e = fabs(lum_at(x, y) - ref) / ref;
            worst = e > worst ? e : worst;
            n++;
            bad += e > 0.02;
        }
    printf("ies wall: %zu pixels, worst %.4f\n", n, worst);
    CHECK(n > 100000 * SCALE);
    CHECK_EQ_INT(bad, 0);
    ies_free(&t);
}

/* An ies table with a faint tail (the profile's: a few cd out to 89.5 deg) is cut where
 * the table stays below RDIR_IES_CUT of its peak: found here from the table itself, the
 * floor beyond it gets no light, the tail dropped there is within that fraction of the
 * peak, inside the beam the light follows the table, and the CPU twin cuts the same. */
TEST(ies_tail_is_cut_below_a_fraction_of_the_peak)
{
    static lux_ies t;
    if (!load_ies("profile-26deg", &t))
        SKIP("scenes/ies/profile-26deg.ies not readable");
    double peak = ies_peak(&t), cut = 0;
    for (int iv = 0; iv < t.nv; iv++)
        for (int ih = 0; ih < t.nh; ih++)
            if (t.cd[(size_t)ih * (size_t)t.nv + (size_t)iv] > RDIR_IES_CUT * peak)
                cut = iv + 1 < t.nv ? t.v[iv + 1] : t.v[iv];
    CHECK(cut < 60); /* the tail itself reaches further */
    lux_luminaire l = make_lum(LUX_LUM_IES, 0, 0, 4, 0, 0, -1, 0);
    l.ies_table = 0;
    scene(0, 0, &l);
    V.nies = 1;
    V.ies = &t;
    static const float eye[3] = {0, -7, 7}, tg[3] = {0, 0, 0};
    if (!render_direct(eye, tg)) {
        ies_free(&t);
        SKIP("no GL context");
    }
    size_t beyond = 0, inside = 0, bad = 0, tail = 0;
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            double p[3];
            if (!hit(x, y, 2, 0, p) || fabs(p[0]) > 9.5 || fabs(p[1]) > 9.5)
                continue;
            double dist = sqrt(p[0] * p[0] + p[1] * p[1] + 16), cg = 4 / dist;
            double g = acos(cg) * 180 / PI, I = ies_candela(&t, g, 0), L = lum_at(x, y);
            if (g > cut + 0.5) { /* well past the cut (1 px is < 0.5 deg here) */
                beyond++;
                bad += L != 0.0;
                tail += I > 0 && I <= RDIR_IES_CUT * peak;
                bad += I > RDIR_IES_CUT * peak;
            } else if (g < cut - 0.5 && I >= 0.05 * peak) {
                inside++;
                double ref = RHO / PI * I * cg / (dist * dist);
                bad += fabs(L - ref) > 0.02 * ref;
            }
        }
    size_t n = 0, twin_bad = twin_differ(&n);
    printf("ies cut at %.1f deg: %zu pixels beyond (%zu with a dropped tail), %zu inside, "
           "twin %zu of %zu differ\n", cut, beyond, tail, inside, twin_bad, n);
    CHECK(beyond > 100000 * SCALE && tail > 10000 * SCALE && inside > 5000 * SCALE);
    CHECK_EQ_INT(bad, 0);
    CHECK(n > 5000 * SCALE && twin_bad <= n / 500);
    ies_free(&t);
}

int main(void)
{
    size_t rb = rnd_workspace_bytes(W, H, 1);
    D_bytes = rdir_fixed_bytes(1, W, H) + 6u * 1024 * 1024 * 4 + 4096;
    R_mem = malloc(rb);
    D_mem = malloc(D_bytes);
    lux_diag d = {0};
    ok_gl = R_mem && D_mem && rnd_open(&R, W, H, 1, R_mem, rb, &d) == LUX_OK;
    if (ok_gl && strstr(rnd_gl_version(R), "softpipe") != NULL) {
        rnd_close(R);
        W = 320, H = 180, SCALE = (double)W * H / (1280.0 * 720.0);
        ok_gl = rnd_open(&R, W, H, 1, R_mem, rb, &d) == LUX_OK;
        printf("softpipe: %ux%u\n", W, H);
    }
    if (!ok_gl)
        fprintf(stderr, "rnd_open: %s\n", d.msg);
    L_bytes = rlt_fixed_bytes(W, H, 1) + ((size_t)8 << 20);
    L_mem = malloc(L_bytes);
    for (RELIT = 0; RELIT < 2; RELIT++) {
        if (RELIT)
            printf("through the relighting cache:\n");
        RUN(spot_over_a_plane_matches_the_closed_form_and_its_edge);
        RUN(occluder_shadow_is_the_analytic_projection);
        RUN(cpu_twin_equals_the_shader);
        RUN(asymmetric_ies_on_a_wall_follows_its_table);
        RUN(ies_tail_is_cut_below_a_fraction_of_the_peak);
        if (RELIT)
            rlt_close(&RL);
    }
    free(L_mem);
    if (ok_gl)
        rnd_close(R);
    free(R_mem);
    free(D_mem);
    return TEST_DONE();
}
