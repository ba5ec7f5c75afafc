/* core/interp: the thesis' weight against hand-computed values (eq. 2.16-2.18, sigma = 2),
 * grid queries against brute force over every cache, interpolation of a linear field on a
 * plane of caches, partition of unity, out-of-reach, and the cap on the grid size. */
#include "harness.h"
#include "../core/interp.h"

#include <math.h>
#include <stdint.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static lux_cache mk(float px, float py, float pz, float nx, float ny, float nz, float r)
{
    lux_cache c;
    memset(&c, 0, sizeof c);
    c.p[0] = px; c.p[1] = py; c.p[2] = pz;
    c.n[0] = nx; c.n[1] = ny; c.n[2] = nz;
    c.r = r;
    return c;
}

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static double urand(void) /* xorshift64*, [0, 1) */
{
    rng ^= rng >> 12; rng ^= rng << 25; rng ^= rng >> 27;
    return (double)((rng * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

static void unit_rand(float n[3])
{
    double v[3], s;
    do {
        s = 0;
        for (int k = 0; k < 3; k++) {
            v[k] = 2 * urand() - 1;
            s += v[k] * v[k];
        }
    } while (s > 1 || s < 1e-4);
    s = sqrt(s);
    for (int k = 0; k < 3; k++)
        n[k] = (float)(v[k] / s);
}

static void *grid_for(interp_grid *g, const lux_cache *c, uint32_t n)
{
    size_t bytes = interp_grid_bytes(c, n);
    void *mem = malloc(bytes);
    if (mem == NULL || interp_grid_build(g, c, n, mem, bytes) != LUX_OK) {
        free(mem);
        return NULL;
    }
    return mem;
}

TEST(weight_by_hand)
{
    lux_cache c = mk(0, 0, 0, 0, 0, 1, 1.0f);
    float up[3] = {0, 0, 1};
    /* In the tangent plane: dist 0.5, K = 2/8 - 3/4 + 1 = 0.5, normal term 1. */
    float x1[3] = {0.3f, 0.4f, 0};
    CHECK_NEAR(interp_weight(&c, x1, up), 0.5, 1e-6);
    /* At the centre: K(0) = 1. */
    float x0[3] = {0, 0, 0};
    CHECK_NEAR(interp_weight(&c, x0, up), 1.0, 1e-12);
    /* Off the plane by 0.2: the normal part is stretched by 1 + sigma = 3, so the offset
     * (0.3, 0, 0.2) measures as (0.3, 0, 0.6): t^2 = 0.45; normal (0, 0.6, 0.8) gives
     * (0.8)^2 = 0.64. */
    float x2[3] = {0.3f, 0, 0.2f}, n2[3] = {0, 0.6f, 0.8f};
    double t = sqrt(0.45);
    double want = (2 * 0.45 * t - 3 * 0.45 + 1) * 0.64; /* = 0.162392... */
    CHECK_NEAR(interp_weight(&c, x2, n2), want, 1e-6);
    CHECK_NEAR(want, 0.16239, 1e-5);
    /* Euclidean 0.825 < r, but squashed (0.8, 0, 0.6) has length 1: out of reach. */
    float x3[3] = {0.8f, 0, 0.2f};
    CHECK_NEAR(interp_weight(&c, x3, up), 0.0, 1e-6);
    /* Normals at 90 degrees or facing away weigh nothing. */
    float side[3] = {1, 0, 0}, down[3] = {0, 0, -1};
    CHECK(interp_weight(&c, x1, side) == 0.0);
    CHECK(interp_weight(&c, x1, down) == 0.0);
    /* Radius scales the kernel: r = 2, dist 1 -> t = 0.5, K = 0.5; 60 deg normal -> 0.25. */
    lux_cache c2 = mk(1, 1, 1, 1, 0, 0, 2.0f);
    float x4[3] = {1, 1.6f, 1.8f}, n4[3] = {0.5f, 0, 0.8660254f};
    CHECK_NEAR(interp_weight(&c2, x4, n4), 0.5 * 0.25, 1e-6);
}

/* Brute-force interpolation over every cache. */
static double brute_at(const lux_cache *c, uint32_t n, const float x[3], const float nx[3],
                       const float *vals, int nv, double *out)
{
    double ws = 0;
    for (int k = 0; k < nv; k++)
        out[k] = 0;
    for (uint32_t i = 0; i < n; i++) {
        double w = interp_weight(&c[i], x, nx);
        ws += w;
        for (int k = 0; k < nv; k++)
            out[k] += w * vals[i * (uint32_t)nv + (uint32_t)k];
    }
    if (ws > 0)
        for (int k = 0; k < nv; k++)
            out[k] /= ws;
    return ws;
}

TEST(grid_matches_brute_force)
{
    for (int trial = 0; trial < 6; trial++) {
        uint32_t n = 50u + (uint32_t)trial * 90u;
        lux_cache *c = malloc(n * sizeof *c);
        float *vals = malloc(n * 3 * sizeof *vals);
        double scale = trial < 3 ? 4.0 : 40.0; /* dense, then sparse (grid cap matters) */
        for (uint32_t i = 0; i < n; i++) {
            float nn[3];
            unit_rand(nn);
            c[i] = mk((float)(scale * urand()), (float)(scale * urand()),
                      (float)(0.5 * scale * urand()), nn[0], nn[1], nn[2],
                      (float)(0.2 + 0.8 * urand()));
            for (int k = 0; k < 3; k++)
                vals[3 * i + (uint32_t)k] = (float)(100 * urand());
        }
        interp_grid g;
        void *mem = grid_for(&g, c, n);
        CHECK(mem != NULL);
        if (mem == NULL) {
            free(c); free(vals);
            continue;
        }
        CHECK((size_t)g.dim[0] * g.dim[1] * g.dim[2] <= 4u * n + 64u);
        CHECK(g.cell >= 0.2f);
        int reached = 0;
        for (int q = 0; q < 400; q++) {
            float x[3], nx[3];
            /* Half the queries near a cache (so many are in reach), half anywhere. */
            if (q % 2 == 0) {
                const lux_cache *ci = &c[(uint32_t)(urand() * n) % n];
                for (int k = 0; k < 3; k++)
                    x[k] = ci->p[k] + (float)(0.6 * (urand() - 0.5));
                if (urand() < 0.7) {
                    for (int k = 0; k < 3; k++)
                        nx[k] = ci->n[k];
                } else {
                    unit_rand(nx);
                }
            } else {
                for (int k = 0; k < 3; k++)
                    x[k] = (float)(scale * (1.2 * urand() - 0.1));
                unit_rand(nx);
            }
            double a[3], b[3];
            double wa = interp_at(&g, x, nx, vals, 3, 3, a);
            double wb = brute_at(c, n, x, nx, vals, 3, b);
            CHECK_NEAR(wa, wb, 1e-9 * (1 + wb));
            for (int k = 0; k < 3; k++)
                CHECK_NEAR(a[k], b[k], 1e-9 * (1 + fabs(b[k])));
            reached += wb > 0;

            /* Nearest within one cell edge, by brute force (lowest index on a tie). */
            uint32_t bi = UINT32_MAX;
            double bd = INFINITY;
            for (uint32_t i = 0; i < n; i++) {
                double d2 = 0;
                for (int k = 0; k < 3; k++)
                    d2 += ((double)x[k] - c[i].p[k]) * ((double)x[k] - c[i].p[k]);
                double d = sqrt(d2);
                if (d <= g.cell && d < bd) {
                    bd = d;
                    bi = i;
                }
            }
            double gd;
            uint32_t gi = interp_nearest(&g, x, &gd);
            CHECK_EQ_INT(gi, bi);
            if (bi != UINT32_MAX)
                CHECK_NEAR(gd, bd, 1e-9);
            else
                CHECK(isinf(gd));

            int cov = 0;
            for (uint32_t i = 0; i < n && !cov; i++) {
                double d2 = 0;
                for (int k = 0; k < 3; k++)
                    d2 += ((double)x[k] - c[i].p[k]) * ((double)x[k] - c[i].p[k]);
                cov = d2 <= (double)c[i].r * c[i].r;
            }
            CHECK_EQ_INT(interp_covered(&g, x), cov);
        }
        CHECK(reached > 50); /* the comparison must not be all zeros */
        free(mem);
        free(c);
        free(vals);
    }
}

/* A regular plane of caches at spacing h, radius 1.6 h, value a + b x + c y. */
#define PN 12
TEST(linear_field_on_plane)
{
    const float h = 0.5f;
    lux_cache c[PN * PN];
    float v[PN * PN];
    for (int j = 0; j < PN; j++)
        for (int i = 0; i < PN; i++) {
            c[j * PN + i] = mk((float)i * h, (float)j * h, 1.0f, 0, 0, 1, 1.6f * h);
            v[j * PN + i] = 3.0f + 2.0f * (float)i * h - 1.5f * (float)j * h;
        }
    interp_grid g;
    void *mem = grid_for(&g, c, PN * PN);
    CHECK(mem != NULL);
    if (mem == NULL)
        return;
    float up[3] = {0, 0, 1};
    /* Exact at interior cache centres: the neighbours sit symmetrically, so their linear
     * values average to the centre value. */
    for (int j = 2; j < PN - 2; j++)
        for (int i = 2; i < PN - 2; i++) {
            double out;
            float x[3] = {(float)i * h, (float)j * h, 1.0f};
            CHECK(interp_at(&g, x, up, v, 1, 1, &out) > 0);
            CHECK_NEAR(out, v[j * PN + i], 1e-5);
        }
    /* Anywhere: a convex combination, so between the least and the largest value of the
     * caches that reach the point. */
    for (int q = 0; q < 500; q++) {
        float x[3] = {(float)(urand() * (PN - 1) * h), (float)(urand() * (PN - 1) * h), 1.0f};
        double out, lo = INFINITY, hi = -INFINITY;
        for (int i = 0; i < PN * PN; i++)
            if (interp_weight(&c[i], x, up) > 0) {
                if (v[i] < lo) lo = v[i];
                if (v[i] > hi) hi = v[i];
            }
        CHECK(interp_at(&g, x, up, v, 1, 1, &out) > 0);
        CHECK(out >= lo - 1e-6 && out <= hi + 1e-6);
        /* and close to the field itself (within one spacing's worth of slope) */
        CHECK_NEAR(out, 3.0 + 2.0 * x[0] - 1.5 * x[1], 2.5 * h);
    }
    free(mem);
}

TEST(partition_of_unity_and_reach)
{
    uint32_t n = 200;
    lux_cache *c = malloc(n * sizeof *c);
    float *ones = malloc(n * 2 * sizeof *ones);
    for (uint32_t i = 0; i < n; i++) {
        float nn[3];
        unit_rand(nn);
        c[i] = mk((float)(3 * urand()), (float)(3 * urand()), (float)(3 * urand()), nn[0],
                  nn[1], nn[2], 0.7f);
        ones[2 * i] = 1.0f;
        ones[2 * i + 1] = 42.0f;
    }
    interp_grid g;
    void *mem = grid_for(&g, c, n);
    CHECK(mem != NULL);
    if (mem == NULL) {
        free(c); free(ones);
        return;
    }
    int hits = 0;
    for (int q = 0; q < 300; q++) {
        float x[3] = {(float)(3 * urand()), (float)(3 * urand()), (float)(3 * urand())}, nx[3];
        unit_rand(nx);
        double out[2];
        double w = interp_at(&g, x, nx, ones, 2, 2, out);
        if (w > 0) {
            hits++;
            CHECK_NEAR(out[0], 1.0, 1e-12);
            CHECK_NEAR(out[1], 42.0, 1e-10);
        }
    }
    CHECK(hits > 100);
    /* Far away: nothing reaches, output zeroed, nearest none. */
    float far[3] = {50, 50, 50}, nx[3] = {0, 0, 1};
    double out[2] = {7, 7}, d = 0;
    CHECK(interp_at(&g, far, nx, ones, 2, 2, out) == 0.0);
    CHECK(out[0] == 0.0 && out[1] == 0.0);
    CHECK(interp_nearest(&g, far, &d) == UINT32_MAX);
    CHECK(isinf(d));
    CHECK(interp_covered(&g, far) == 0);
    /* NaN query: no crash, nothing reached. */
    float bad[3] = {NAN, 0, 0};
    CHECK(interp_at(&g, bad, nx, ones, 2, 2, out) == 0.0);
    free(mem);
    free(c);
    free(ones);
}

/* interp_at_seen: a pixel seeing a closed box's inside through the crack at its front
 * face's bottom edge (front face x = 0 facing -x, its caches lit; the bottom z = 0 seen
 * from above, no cache on that side) takes the front face's caches, weighted by hand as
 * K(t) (n_c . v)^2; from outside a closed room (caches facing in, away from the eye) it
 * stays dark; where a cache of the point's side reaches, the third step plays no part. */
TEST(seen_through_a_crack)
{
    lux_cache c[4] = {mk(0, 0.1f, 0.05f, -1, 0, 0, 0.375f), mk(0, -0.2f, 0.1f, -1, 0, 0, 0.375f),
                      mk(0, 0.3f, 0.12f, -1, 0, 0, 0.375f), mk(0.5f, 2, 0.15f, 0, 0, -1, 0.375f)};
    const float vals[4] = {700, 600, 800, 5};
    for (uint32_t i = 0; i < 4; i++)
        c[i].surface = i == 3 ? 1u : 0u;
    interp_grid g;
    void *mem = grid_for(&g, c, 4);
    CHECK(mem != NULL);
    if (mem == NULL)
        return;
    const float x[3] = {0.0005f, 0.05f, 0}, up[3] = {0, 0, 1}, eye[3] = {-3, -0.6f, 0.6f};
    double out = -1, want = 0, ws = 0;
    CHECK(interp_at_on(&g, 1, x, up, vals, 1, 1, &out) == 0.0);
    double l = sqrt((double)(eye[0] - x[0]) * (eye[0] - x[0]) + (double)(eye[1] - x[1]) * (eye[1] - x[1]) +
                    (double)(eye[2] - x[2]) * (eye[2] - x[2]));
    for (int i = 0; i < 3; i++) {
        double ce = -(eye[0] - x[0]) / l; /* n_c = -x */
        double d[3] = {x[0] - c[i].p[0], x[1] - c[i].p[1], x[2] - c[i].p[2]};
        double dn = -d[0], q0 = d[0] + 2 * dn * -1.0;
        double t = sqrt(q0 * q0 + d[1] * d[1] + d[2] * d[2]) / 0.375;
        if (t >= 1)
            continue;
        double w = (2 * t * t * t - 3 * t * t + 1) * ce * ce;
        want += w * vals[i];
        ws += w;
    }
    CHECK(ws > 0);
    double w = interp_at_seen(&g, 1, x, up, eye, vals, 1, 1, &out);
    CHECK_NEAR(w, ws, 1e-6 * ws); /* v is a float unit vector */
    CHECK_NEAR(out, want / ws, 1e-6 * want / ws);
    /* from behind the face (the eye at +x, outside): nothing faces the eye, dark */
    const float behind[3] = {3, 0, 0.5f};
    CHECK(interp_at_seen(&g, 1, x, up, behind, vals, 1, 1, &out) == 0.0);
    CHECK(out == 0.0);
    /* a point the bottom's own side reaches: its own cache, the front face's play no part */
    const float y[3] = {0.45f, 2, 0.1f}, down[3] = {0, 0, -1};
    CHECK(interp_at_seen(&g, 1, y, down, eye, vals, 1, 1, &out) > 0);
    CHECK_NEAR(out, 5.0, 1e-12);
    free(mem);
}

TEST(grid_size_is_capped_and_errors)
{
    /* Two tiny caches a kilometre apart would want 1e15 cells at cell = r. */
    lux_cache c[3] = {mk(0, 0, 0, 0, 0, 1, 0.01f), mk(1000, 1000, 1000, 0, 0, 1, 0.01f),
                      mk(500, 0, 0, 0, 0, 1, 0.01f)};
    size_t bytes = interp_grid_bytes(c, 3);
    CHECK(bytes > 0 && bytes <= (4 * 3 + 64 + 1 + 3) * sizeof(uint32_t));
    interp_grid g;
    void *mem = malloc(bytes);
    CHECK(interp_grid_build(&g, c, 3, mem, bytes - 1) == LUX_ENOMEM);
    CHECK(interp_grid_build(&g, c, 3, mem, bytes) == LUX_OK);
    float up[3] = {0, 0, 1}, x[3] = {1000.005f, 1000, 1000};
    float one[3] = {1, 2, 3};
    double out;
    CHECK(interp_at(&g, x, up, one, 1, 1, &out) > 0);
    CHECK_NEAR(out, 2.0, 1e-12);
    CHECK_EQ_INT(interp_nearest(&g, x, NULL), 1);
    free(mem);

    /* Bad caches are refused. */
    lux_cache bad[2] = {mk(0, 0, 0, 0, 0, 1, 0.5f), mk(NAN, 0, 0, 0, 0, 1, 0.5f)};
    CHECK(interp_grid_bytes(bad, 2) == 0);
    uint32_t buf[256];
    CHECK(interp_grid_build(&g, bad, 2, buf, sizeof buf) == LUX_EINVAL);
    bad[1] = mk(1, 0, 0, 0, 0, 1, 0.0f);
    CHECK(interp_grid_build(&g, bad, 2, buf, sizeof buf) == LUX_EINVAL);
    /* No caches: a valid, empty grid. */
    CHECK(interp_grid_build(&g, bad, 0, buf, sizeof buf) == LUX_OK);
    CHECK(interp_at(&g, x, up, one, 1, 1, &out) == 0.0);
    CHECK(interp_nearest(&g, x, NULL) == UINT32_MAX);
}


/* The reach bytes of cache c against the wall x = xw (the plane, both ways along z up to
 * nothing else), from the geometry directly: the probe along u_k meets it at
 * (xw - c.x) / u_k.x when that is positive and below r. */
static void wall_reach(const lux_cache *c, double xw, uint8_t out[LUX_REACH_DIRS])
{
    double t1[3], t2[3];
    interp_reach_frame(c->n, t1, t2);
    for (int k = 0; k < LUX_REACH_DIRS; k++) {
        double f = 2 * M_PI * k / LUX_REACH_DIRS;
        double ux = cos(f) * t1[0] + sin(f) * t2[0];
        double t = ux > 1e-12 ? (xw - c->p[0]) / ux : INFINITY;
        out[k] = interp_reach_code(t > 0 ? t : INFINITY, c->r);
    }
}

/* Reach (issue 15): a wall x = 0.4 standing on a floor (normal +y) that runs on under it.
 * A cache at the origin keeps its full weight up to the wall, in every direction (the
 * polygon through the probes' hits is exact for a straight wall), loses it within
 * INTERP_REACH_SOFT r past it (monotonically), and keeps only the floor factor beyond;
 * a point on the far side takes the far cache's value alone, where without reach it
 * blended both; a point every cache is cut from still gets their plain blend. */
TEST(reach_stops_at_a_wall)
{
    const float r = 1.0f;
    lux_cache c[2] = {mk(0, 0, 0, 0, 1, 0, r), mk(0.9f, 0, 0, 0, 1, 0, r)};
    uint8_t reach[2 * LUX_REACH_DIRS];
    wall_reach(&c[0], 0.4, reach);
    for (int k = 0; k < LUX_REACH_DIRS; k++) /* the far cache faces the wall at -x */
        reach[LUX_REACH_DIRS + k] = 255;
    {
        double t1[3], t2[3];
        interp_reach_frame(c[1].n, t1, t2);
        for (int k = 0; k < LUX_REACH_DIRS; k++) {
            double f = 2 * M_PI * k / LUX_REACH_DIRS;
            double ux = cos(f) * t1[0] + sin(f) * t2[0];
            double t = ux < -1e-12 ? (0.4 - 0.9) / ux : INFINITY;
            reach[LUX_REACH_DIRS + k] = interp_reach_code(t, r);
        }
    }
    const double q = 0.5 / 255 * r; /* quantisation of a reach byte */
    int inside = 0, beyond = 0, mono = 1;
    for (int a = 0; a < 360; a += 3) {
        double ca = cos(a * M_PI / 180), sa = sin(a * M_PI / 180), last = 2;
        for (double d = 0.01; d < 0.99; d += 0.01) {
            float x[3] = {(float)(d * ca), 0, (float)(d * sa)};
            double f = interp_reach(&c[0], reach, x);
            CHECK(f >= INTERP_REACH_FLOOR && f <= 1.0);
            if (x[0] < 0.4 - q - 1e-6) {
                CHECK(f == 1.0);
                inside++;
            } else if (x[0] > 0.4 + INTERP_REACH_SOFT * r + q + 1e-6) {
                CHECK_NEAR(f, INTERP_REACH_FLOOR, 1e-12);
                beyond++;
            }
            mono &= f <= last + 1e-12;
            last = f;
        }
    }
    CHECK(inside > 1000 && beyond > 100);
    CHECK(mono);
    CHECK(interp_reach(&c[0], NULL, (float[3]){0.9f, 0, 0}) == 1.0);

    /* two caches, one each side, values 10 and 1: a point just past the wall */
    void *mem;
    interp_grid g;
    CHECK((mem = grid_for(&g, c, 2)) != NULL);
    float up[3] = {0, 1, 0}, vals[2] = {10, 1}, x[3] = {0.55f, 0, 0.05f};
    double out, plain;
    interp_at(&g, x, up, vals, 1, 1, &plain); /* no reach: both */
    CHECK(plain > 1.5);
    g.reach = reach;
    CHECK(interp_at(&g, x, up, vals, 1, 1, &out) > 0);
    CHECK_NEAR(out, 1.0, 1e-4);
    /* and the near side, farther than the falloff from the wall: its own cache alone */
    float y[3] = {0.25f, 0, 0.05f};
    g.reach = NULL;
    interp_at(&g, y, up, vals, 1, 1, &plain);
    CHECK(plain < 9.5);
    g.reach = reach;
    CHECK(interp_at(&g, y, up, vals, 1, 1, &out) > 0);
    CHECK_NEAR(out, 10.0, 1e-4);
    /* a hole: both caches cut off (the far one's reach shortened to nothing), the point
       still gets light: their plain blend */
    g.reach = reach;
    for (int k = 0; k < LUX_REACH_DIRS; k++)
        reach[LUX_REACH_DIRS + k] = 0;
    double w = interp_at(&g, x, up, vals, 1, 1, &out);
    g.reach = NULL;
    interp_at(&g, x, up, vals, 1, 1, &plain);
    CHECK(w > 0);
    CHECK_NEAR(out, plain, 1e-9);
    free(mem);
}

int main(void)
{
    RUN(weight_by_hand);
    RUN(grid_matches_brute_force);
    RUN(linear_field_on_plane);
    RUN(partition_of_unity_and_reach);
    RUN(seen_through_a_crack);
    RUN(grid_size_is_capped_and_errors);
    RUN(reach_stops_at_a_wall);
    return TEST_DONE();
}
