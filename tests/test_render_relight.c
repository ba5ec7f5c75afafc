/* The relighting cache (render/relight.h) against the full per-pixel path it stands for:
 * the same rnd_render call with the cache detached renders every pass on the GPU (the
 * caches' blend, the direct shader with all lit luminaires at once) and is the second
 * method. A floor, a wall and an occluder lit by one luminaire of each kind (spot with a
 * shadow, isotropic, lambertian, area panel, an asymmetric LM-63 table), coloured, with
 * bounced light from 352 caches (E = Sb x, Sb made up here, three channels):
 *  - frames with changed levels, one luminaire 0 -> on -> 0, both tone mappings: every
 *    pixel's luminance within 1e-3 relative (+ 1e-6 of the frame's brightest), every
 *    8-bit code within 1, linear RGB within the same at sampled pixels;
 *  - the view changed: the cache is built again (and equal again); the view back: again;
 *  - a block too small for the view: the full path renders, rlt_fallback says so once;
 *  - no heap call while relighting (malloc counted here), and the heap does not grow
 *    over view changes (the builds' GL passes). */
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>

#include "../core/ies.h"
#include "../core/view.h"
#include "../render/direct.h"
#include "../core/interp.h"
#include "../render/relight.h"
#include "../render/rnd.h"
#include "harness.h"
#include "heap_count.h"

#define NLUM 5
#define NC_FLOOR 256
#define NC_WALL 96
#define NCACHE (NC_FLOOR + NC_WALL)

static uint32_t W = 1280u, H = 720u;
static lux_venue V;
static lux_surface surf[3];
static lux_cache cache[NCACHE];
static lux_luminaire lum[NLUM];
static lux_ies ies;
static float verts[3 * 12];
static uint32_t tris[3 * 6], tsurf[6];
static float S[1], E[3 * NCACHE];
static rnd_ctx *R;
static rdir_ctx D;
static rlt_ctx RL;
static void *R_mem, *D_mem, *L_mem;
static size_t D_bytes, L_bytes;
static int ok_gl, have_ies;
static float *lin_a, *lum_a;
static uint8_t *rgb_a;

static void quad(const float q[12], uint32_t s)
{
    uint32_t v0 = V.nverts, t = V.ntris;
    memcpy(verts + 3 * v0, q, 12 * sizeof(float));
    V.nverts += 4;
    uint32_t idx[6] = {v0, v0 + 1, v0 + 2, v0, v0 + 2, v0 + 3};
    memcpy(tris + 3 * t, idx, sizeof idx);
    tsurf[t] = tsurf[t + 1] = s;
    V.ntris += 2;
}

static lux_luminaire make_lum(uint32_t type, float x, float y, float z, float ax, float ay,
                              float az, float peak, float r, float g, float b)
{
    lux_luminaire l;
    memset(&l, 0, sizeof l);
    snprintf(l.name, sizeof l.name, "L%u", type);
    l.type = type;
    l.pos[0] = x, l.pos[1] = y, l.pos[2] = z;
    float n = sqrtf(ax * ax + ay * ay + az * az);
    l.aim[0] = ax / n, l.aim[1] = ay / n, l.aim[2] = az / n;
    l.color[0] = r, l.color[1] = g, l.color[2] = b;
    l.peak_cd = peak;
    l.scale = 10000;
    l.candidate_set = -1;
    return l;
}

static void scene(void)
{
    memset(&V, 0, sizeof V);
    static const float rho[3][3] = {{0.5f, 0.4f, 0.3f}, {0.6f, 0.6f, 0.7f}, {0.3f, 0.3f, 0.3f}};
    for (uint32_t s = 0; s < 3; s++) {
        memset(&surf[s], 0, sizeof surf[s]);
        snprintf(surf[s].material, sizeof surf[s].material, "m%u", s);
        memcpy(surf[s].rho, rho[s], sizeof rho[s]);
        surf[s].area = 1;
        surf[s].owner = s;
    }
    static const float fl[12] = {-8, -8, 0, 8, -8, 0, 8, 8, 0, -8, 8, 0};
    static const float wl[12] = {-8, 5, 0, 8, 5, 0, 8, 5, 6, -8, 5, 6};
    static const float oc[12] = {0.5f, -0.5f, 1.5f, 1.5f, -0.5f, 1.5f, 1.5f, 0.5f, 1.5f,
                                 0.5f, 0.5f, 1.5f};
    V.verts = verts, V.tris = tris, V.tri_surface = tsurf;
    quad(fl, 0);
    quad(wl, 1);
    quad(oc, 2);
    for (uint32_t i = 0; i < NCACHE; i++) {
        lux_cache *c = &cache[i];
        memset(c, 0, sizeof *c);
        if (i < NC_FLOOR) {
            c->p[0] = -7.5f + (float)(i % 16), c->p[1] = -7.5f + (float)(i / 16), c->n[2] = 1;
        } else {
            uint32_t k = i - NC_FLOOR;
            c->p[0] = -7.5f + (float)(k % 16), c->p[1] = 5, c->p[2] = 0.5f + (float)(k / 16);
            c->n[1] = -1, c->surface = 1;
        }
        c->r = 1.4f;
        memcpy(c->rho, surf[c->surface].rho, sizeof c->rho);
    }
    lum[0] = make_lum(LUX_LUM_SPOT, 1, 0, 4, 0, 0, -1, 8000, 1, 0.9f, 0.8f);
    lum[0].beam_deg = 25, lum[0].field_deg = 40;
    lum[1] = make_lum(LUX_LUM_ISOTROPIC, -3, 2, 2.5f, 0, 0, -1, 300, 0.8f, 0.9f, 1.1f);
    lum[2] = make_lum(LUX_LUM_LAMBERTIAN, 4, -3, 3, 0, 0, -1, 500, 1.1f, 1, 0.8f);
    lum[3] = make_lum(LUX_LUM_AREA, -4, -3, 3.5f, 0, 0, -1, 400, 1, 1, 1);
    lum[3].size[0] = 1, lum[3].size[1] = 0.6f;
    lum[3].across[0] = 1;
    lum[4] = make_lum(LUX_LUM_IES, 0, -2, 0.5f, 0, 1, 0.4f, 0, 0.9f, 1, 1.05f);
    if (!have_ies) /* without the table: a second spot */
        lum[4] = make_lum(LUX_LUM_SPOT, -2, 1, 3, 0.3f, 0.5f, -1, 5000, 0.9f, 1, 1.05f),
        lum[4].beam_deg = 20, lum[4].field_deg = 35;
    V.nsurfaces = 3, V.surfaces = surf, V.ncaches = NCACHE, V.caches = cache;
    V.nlum = NLUM, V.lum = lum, V.nchannels = 3, V.S = S, V.up = 2;
    /* the floor caches' reach against a wall standing at x = 0.3 (data only: no geometry
       there), so relit frames follow the shaders' reach rule too (interp_reach) */
    static uint8_t reach[NCACHE * LUX_REACH_DIRS];
    for (uint32_t i = 0; i < NCACHE; i++) {
        double t1[3], t2[3];
        interp_reach_frame(cache[i].n, t1, t2);
        for (int k = 0; k < LUX_REACH_DIRS; k++) {
            double f = 2 * 3.14159265358979323846 * k / LUX_REACH_DIRS;
            double ux = cos(f) * t1[0] + sin(f) * t2[0], t = (0.3 - cache[i].p[0]) / ux;
            reach[i * LUX_REACH_DIRS + (uint32_t)k] =
                interp_reach_code(i < NC_FLOOR && t > 0 ? t : INFINITY, cache[i].r);
        }
    }
    V.cache_reach = reach;
    if (have_ies)
        V.nies = 1, V.ies = &ies;
}

/* The bounced light of the caches at levels lv: E = Sb lv, Sb made up (positive). */
static void bounced(const double *lv)
{
    for (uint32_t c = 0; c < 3; c++)
        for (uint32_t i = 0; i < NCACHE; i++) {
            double e = 0;
            for (uint32_t j = 0; j < NLUM; j++)
                e += lv[j] * (2.0 + 1.5 * sin(0.7 * i + 1.3 * j) + 0.4 * c);
            E[c * NCACHE + i] = (float)e;
        }
}

static int set_view(view_cam *cam, int k)
{
    static const float eye[2][3] = {{0, -7, 5}, {5, -6, 3}}, tg[2][3] = {{0, 2, 0.5f}, {-1, 3, 1}};
    lux_diag d = {0};
    return view_setup(cam, eye[k], tg[k], 60.0f, 2, W, H, &d) == LUX_OK;
}

static int frame(const view_cam *cam, const double *lv, int fixed)
{
    lux_diag d = {0};
    bounced(lv);
    rnd_frame f = {.mode = RND_LIT, .E = E, .fixed_exposure = fixed, .ev = 3,
                   .direct_levels = lv};
    if (rnd_render(R, cam, &f, &d) != LUX_OK) {
        fprintf(stderr, "rnd_render: %s\n", d.msg);
        return 0;
    }
    return 1;
}

/* Render at lv through the cache (must come from it) and by the full path; count the
 * pixels that differ beyond the tolerance. Returns -1 when a frame failed. */
static long compare(const view_cam *cam, const double *lv, int fixed, double *worst)
{
    size_t n = (size_t)W * H;
    if (!frame(cam, lv, fixed) || !rnd_relit(R))
        return -1;
    memcpy(lin_a, RL.lin, 3 * n * sizeof(float));
    memcpy(lum_a, rnd_lum(R), n * sizeof(float));
    memcpy(rgb_a, rnd_rgb(R), 3 * n);
    rnd_set_relight(R, NULL); /* the full path */
    int ok = frame(cam, lv, fixed);
    rnd_set_relight(R, &RL);
    if (!ok || rnd_relit(R))
        return -1;
    double top = 0;
    for (size_t i = 0; i < n; i++)
        top = rnd_lum(R)[i] > top ? rnd_lum(R)[i] : top;
    long bad = 0;
    *worst = 0;
    for (size_t i = 0; i < n; i++) {
        double a = lum_a[i], b = rnd_lum(R)[i], e = fabs(a - b);
        double rel = e / (fmax(a, b) + 1e-30);
        if (e > 1e-6 * top && rel > *worst)
            *worst = rel;
        bad += e > 1e-3 * fmax(a, b) + 1e-6 * top;
        for (int c = 0; c < 3; c++)
            bad += abs((int)rgb_a[3 * i + (size_t)c] - (int)rnd_rgb(R)[3 * i + (size_t)c]) > 1;
    }
    for (uint32_t y = 1; y < H; y += 13) /* linear RGB at sampled pixels */
        for (uint32_t x = 2; x < W; x += 17) {
            float o[4];
            int on = rnd_pixel(R, x, y, o);
            const float *q = lin_a + 3 * ((size_t)y * W + x);
            for (int c = 0; c < 3 && on; c++)
                bad += fabs(q[c] - o[c]) > 1e-3 * fmax(q[c], o[c]) + 1e-6 * top;
        }
    return bad;
}

static int open_all(size_t pool)
{
    lux_diag d = {0};
    if (!ok_gl)
        return 0;
    if (rnd_set_venue(R, &V, &d) != LUX_OK || rdir_open(&D, R, NULL, D_mem, D_bytes, &d) != LUX_OK ||
        rlt_open(&RL, R, &D, L_mem, rlt_fixed_bytes(W, H, NLUM) + pool, &d) != LUX_OK) {
        fprintf(stderr, "set-up: %s\n", d.msg);
        return 0;
    }
    return 1;
}

TEST(relit_frames_equal_the_full_path)
{
    if (!open_all(L_bytes - rlt_fixed_bytes(W, H, NLUM)))
        SKIP("no GL context");
    static const double lv[6][NLUM] = {{1, 1, 1, 1, 1},       {0.3, 0, 0.7, 1, 0.5},
                                       {0.3, 0.6, 0.7, 1, 0.5}, {0.3, 0, 0.7, 1, 0.5},
                                       {0.05, 0, 0, 0, 0},      {0, 0, 0, 0, 0}};
    view_cam cam;
    int nk = W < 1280 ? 4 : 6, nv = W < 1280 ? 1 : 3; /* softpipe under qemu: fewer */
    CHECK(set_view(&cam, 0));
    for (int k = 0; k < nk; k++) {
        double worst = 0;
        long bad = compare(&cam, lv[k], k % 2, &worst);
        printf("view 0, levels %d: %ld pixels differ, worst %.2g relative; cache %.1f MiB, "
               "%u blocks, built in %.0f ms\n", k, bad, worst, (double)RL.view_bytes / 1048576.0,
               RL.nblk, RL.build_ms);
        CHECK_EQ_INT(bad, 0);
    }
    CHECK_EQ_INT(RL.builds, 1);
    CHECK(RL.nblk > 0 && RL.passes == 2);
    for (int v = 1; v >= 0; v--) { /* another view, then back: built again each time */
        CHECK(set_view(&cam, v));
        for (int k = 0; k < nv; k++) {
            double worst = 0;
            long bad = compare(&cam, lv[k], 0, &worst);
            printf("view %d, levels %d: %ld pixels differ, worst %.2g\n", v, k, bad, worst);
            CHECK_EQ_INT(bad, 0);
        }
    }
    CHECK_EQ_INT(RL.builds, 3);
    rlt_close(&RL);
}

TEST(a_cache_too_large_for_the_block_falls_back_to_the_full_path)
{
    if (!open_all(4096))
        SKIP("no GL context");
    static const double lv[NLUM] = {1, 0.5, 0.2, 1, 0.7};
    view_cam cam;
    CHECK(set_view(&cam, 0));
    CHECK(frame(&cam, lv, 0));
    CHECK(!rnd_relit(R));
    const char *why = rlt_fallback(&RL);
    CHECK(why != NULL && strstr(why, "MiB") != NULL);
    if (why)
        printf("fallback: %s\n", why);
    memcpy(lum_a, rnd_lum(R), (size_t)W * H * sizeof(float));
    rnd_set_relight(R, NULL);
    CHECK(frame(&cam, lv, 0));
    rnd_set_relight(R, &RL);
    CHECK(memcmp(lum_a, rnd_lum(R), (size_t)W * H * sizeof(float)) == 0);
    CHECK(frame(&cam, lv, 0) && !rnd_relit(R));
    CHECK(rlt_fallback(&RL) == NULL); /* said once */
    rlt_close(&RL);
}

/* Shadow maps set up again (rdir_open on the same context and memory, here for fewer lit
 * luminaires: fewer layers, finer maps) are a new generation: the view held no longer stands
 * for them, the next frame builds again and equals the full path on the new maps. */
TEST(new_shadow_maps_rebuild_the_view)
{
    if (!open_all(L_bytes - rlt_fixed_bytes(W, H, NLUM)))
        SKIP("no GL context");
    static const double lv[NLUM] = {1, 0, 0.6, 0, 0.8};
    view_cam cam;
    CHECK(set_view(&cam, 0));
    CHECK(frame(&cam, lv, 0) && rnd_relit(R) && rlt_holds(&RL, &cam));
    uint32_t res0 = D.res, builds0 = RL.builds;
    uint64_t gen0 = D.generation;
    lux_diag d = {0};
    rdir_close(&D);
    CHECK(rdir_open(&D, R, lv, D_mem, D_bytes, &d) == LUX_OK);
    CHECK(D.generation != gen0);
    CHECK(!rlt_holds(&RL, &cam));
    double worst = 0;
    long bad = compare(&cam, lv, 0, &worst);
    printf("maps %u -> %u px: %ld pixels differ from the full path, worst %.2g\n", res0, D.res,
           bad, worst);
    CHECK_EQ_INT(bad, 0);
    CHECK_EQ_INT(RL.builds, builds0 + 1);
    CHECK(rlt_holds(&RL, &cam));
    rlt_close(&RL);
}

TEST(relighting_makes_no_heap_call)
{
#ifdef HEAP_COUNT_SKIP
    SKIP("heap accounting is not meaningful under ASan");
#else
    if (!open_all(L_bytes - rlt_fixed_bytes(W, H, NLUM)))
        SKIP("no GL context");
    double lv[NLUM] = {1, 1, 1, 1, 1};
    view_cam cam[2];
    CHECK(set_view(&cam[0], 0) && set_view(&cam[1], 1));
    for (int v = 0; v < 2; v++) /* both views built once: Mesa's first-use allocations */
        CHECK(frame(&cam[v], lv, 0));
    size_t before = mallinfo2().uordblks;
    for (int v = 0; v < 2; v++) {
        CHECK(frame(&cam[v], lv, 0) && rnd_relit(R));
        heap_counting = 1;
        for (int k = 0; k < 8; k++) { /* a fade on a fixed view */
            for (uint32_t j = 0; j < NLUM; j++)
                lv[j] = 0.5 + 0.5 * cos(0.4 * k + j);
            frame(&cam[v], lv, k % 2);
        }
        heap_counting = 0;
        CHECK(rnd_relit(R));
    }
    size_t after = mallinfo2().uordblks;
    printf("heap calls while relighting: %ld; heap in use %zu before, %zu after two view "
           "changes\n", heap_calls, before, after);
    CHECK_EQ_INT(heap_calls, 0);
    CHECK(after <= before + 4096);
    rlt_close(&RL);
#endif
}

int main(void)
{
    const char *root = getenv("LUX_ROOT");
    char path[1024];
    lux_diag d = {0};
    snprintf(path, sizeof path, "%s/scenes/ies/cyc-flood-asym.ies", root ? root : ".");
    have_ies = ies_load(path, &ies, &d) == LUX_OK;
    if (!have_ies)
        printf("%s not readable: a second spot instead of the ies unit\n", path);
    size_t rb = rnd_workspace_bytes(W, H, NCACHE);
    D_bytes = rdir_fixed_bytes(NLUM, W, H) + rdir_maps_bytes(NLUM, 0);
    R_mem = malloc(rb);
    D_mem = malloc(D_bytes);
    ok_gl = R_mem && D_mem && rnd_open(&R, W, H, NCACHE, R_mem, rb, &d) == LUX_OK;
    if (ok_gl && strstr(rnd_gl_version(R), "softpipe") != NULL) {
        rnd_close(R);
        W = 320, H = 180;
        ok_gl = rnd_open(&R, W, H, NCACHE, R_mem, rb, &d) == LUX_OK;
        printf("softpipe: %ux%u\n", W, H);
    }
    if (!ok_gl)
        fprintf(stderr, "rnd_open: %s\n", d.msg);
    L_bytes = rlt_fixed_bytes(W, H, NLUM) + (size_t)W * H * 40;
    L_mem = malloc(L_bytes);
    lin_a = malloc(3 * (size_t)W * H * sizeof(float));
    lum_a = malloc((size_t)W * H * sizeof(float));
    rgb_a = malloc(3 * (size_t)W * H);
    scene();
    RUN(relit_frames_equal_the_full_path);
    RUN(a_cache_too_large_for_the_block_falls_back_to_the_full_path);
    RUN(new_shadow_maps_rebuild_the_view);
    RUN(relighting_makes_no_heap_call);
    if (ok_gl)
        rnd_close(R);
    if (have_ies)
        ies_free(&ies);
    free(R_mem);
    free(D_mem);
    free(L_mem);
    free(lin_a);
    free(lum_a);
    free(rgb_a);
    return TEST_DONE();
}
