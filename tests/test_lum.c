/* core/lum: direct illuminance and intensity of each luminaire type against closed forms:
 * point Lambertian E = I0 h^2 / d^4, isotropic E = I cos / d^2, the spot's 50 % / 10 %
 * points, an area source against pi L F (F: point-to-parallel-rectangle form factor by
 * corner decomposition), each flux against pi I0, 4 pi I, pi L A by integrating
 * lum_intensity over the sphere, and the LM-63 orientation of an IES table (gamma 0 on the
 * aim, C90 counter-clockwise from C0 seen from above a downlight). */
#include "harness.h"
#include "../core/lum.h"

#define PI 3.14159265358979323846

static lux_luminaire lum(uint32_t type, double px, double py, double pz, double ax, double ay,
                         double az)
{
    lux_luminaire l;
    memset(&l, 0, sizeof l);
    l.type = type;
    l.pos[0] = (float)px; l.pos[1] = (float)py; l.pos[2] = (float)pz;
    l.aim[0] = (float)ax; l.aim[1] = (float)ay; l.aim[2] = (float)az;
    return l;
}

/* Sum of lum_sample over all samples at point p with normal n. */
static double illum(const lum_model *m, int requested, const double p[3], const double n[3])
{
    int count = lum_sample_count(m, requested);
    double sum = 0, from[3], e;
    for (int k = 0; k < count; k++) {
        lum_sample(m, k, count, p, n, from, &e);
        sum += e;
    }
    return sum;
}

/* Integral of lum_intensity over the sphere (midpoint rule in world polar angles about z),
 * i.e. the flux in lm. */
static double sphere_flux(const lum_model *m, int nt, int np)
{
    double s = 0, dt = PI / nt, dp = 2 * PI / np;
    for (int i = 0; i < nt; i++) {
        double t = (i + 0.5) * dt, st = sin(t), ct = cos(t);
        double ring = 0;
        for (int j = 0; j < np; j++) {
            double ph = (j + 0.5) * dp;
            double d[3] = {st * cos(ph), st * sin(ph), ct};
            ring += lum_intensity(m, d);
        }
        s += ring * st;
    }
    return s * dt * dp;
}

TEST(lambertian_point_over_plane)
{
    lux_luminaire l = lum(LUX_LUM_LAMBERTIAN, 0, 0, 3, 0, 0, -1);
    l.peak_cd = 1000;
    lum_model m;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_OK);
    CHECK_EQ_INT(lum_sample_count(&m, 64), 1);
    CHECK_REL(l.flux_lm, PI * 1000, 1e-6);
    double n[3] = {0, 0, 1}, h = 3;
    double pts[][2] = {{0, 0}, {1, 0}, {0.5, -1.5}, {2, 2}, {-1.8, 0.3}};
    for (int i = 0; i < 5; i++) {
        double p[3] = {pts[i][0], pts[i][1], 0};
        double d2 = p[0] * p[0] + p[1] * p[1] + h * h;
        CHECK_REL(illum(&m, 1, p, n), 1000 * h * h / (d2 * d2), 1e-9);
    }
    /* Behind the luminaire: nothing. */
    double above[3] = {0, 0, 5}, down[3] = {0, 0, -1};
    CHECK(illum(&m, 1, above, down) == 0.0);
    /* Given by flux instead: I0 = flux / pi. */
    lux_luminaire l2 = lum(LUX_LUM_LAMBERTIAN, 0, 0, 3, 0, 0, -2);
    l2.flux_lm = 3141.5926f;
    CHECK(lum_model_init(&m, &l2, NULL) == LUX_OK);
    CHECK_REL(l2.peak_cd, 1000, 1e-6);
    CHECK_NEAR(l2.aim[2], -1.0, 1e-7); /* normalised */
}

TEST(isotropic_cosine_law)
{
    lux_luminaire l = lum(LUX_LUM_ISOTROPIC, 1, 2, 3, 0, 0, -1);
    l.flux_lm = 10000;
    lum_model m;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_OK);
    double I = 10000 / (4 * PI);
    CHECK_REL(l.peak_cd, I, 1e-6);
    /* A tilted receiver: E = I cos(angle between n and the direction to the source) / d^2 */
    double p[3] = {2.5, 0, 1}, n[3] = {0.6, 0, 0.8};
    double d[3] = {1 - p[0], 2 - p[1], 3 - p[2]}, d2 = 0, dn = 0;
    for (int k = 0; k < 3; k++) {
        d2 += d[k] * d[k];
        dn += d[k] * n[k];
    }
    CHECK_REL(illum(&m, 1, p, n), I * (dn / sqrt(d2)) / d2, 1e-6);
    double up[3] = {0, 0, 1}, below[3] = {1, 2, 0};
    CHECK_REL(illum(&m, 1, below, up), I / 9.0, 1e-6);
}

/* Direction at angle theta off the model's axis, towards c0. */
static void off_axis(const lum_model *m, double theta, double d[3])
{
    for (int k = 0; k < 3; k++)
        d[k] = cos(theta) * m->axis[k] + sin(theta) * m->c0[k];
}

TEST(spot_profile)
{
    double beams[][2] = {{26, 0}, {36, 50}, {10, 12}, {50, 120}};
    for (int b = 0; b < 4; b++) {
        lux_luminaire l = lum(LUX_LUM_SPOT, 0, 6, 8, 0.1, -0.6, -0.8);
        l.peak_cd = 20000;
        l.beam_deg = (float)beams[b][0];
        l.field_deg = (float)beams[b][1];
        lum_model m;
        CHECK(lum_model_init(&m, &l, NULL) == LUX_OK);
        double beam = beams[b][0], field = beams[b][1] > 0 ? beams[b][1] : 1.5 * beam;
        CHECK_NEAR(l.field_deg, field, 1e-5);
        double d[3];
        off_axis(&m, 0, d);
        CHECK_REL(lum_intensity(&m, d), 20000, 1e-12);
        off_axis(&m, 0.5 * beam * PI / 180, d);
        CHECK_REL(lum_intensity(&m, d), 0.5 * 20000, 1e-7);
        off_axis(&m, 0.5 * field * PI / 180, d);
        CHECK_REL(lum_intensity(&m, d), 0.1 * 20000, 1e-7);
        off_axis(&m, 0.5 * field * PI / 180 + 1e-6, d);
        CHECK(lum_intensity(&m, d) == 0.0);
        off_axis(&m, PI * 0.9, d);
        CHECK(lum_intensity(&m, d) == 0.0);
        /* Monotone non-increasing from the axis out, in every direction around it. */
        for (int az = 0; az < 4; az++) {
            double prev = INFINITY;
            int mono = 1;
            for (int i = 0; i <= 3000; i++) {
                double t = i * (PI / 2) / 3000, ca = cos(az * 1.3), sa = sin(az * 1.3);
                for (int k = 0; k < 3; k++)
                    d[k] = cos(t) * m.axis[k] + sin(t) * (ca * m.c0[k] + sa * m.c90[k]);
                double I = lum_intensity(&m, d);
                mono &= I <= prev * (1 + 1e-12);
                prev = I;
            }
            CHECK(mono);
        }
        /* Flux: its own integral against the whole sphere in world angles. */
        CHECK_REL(sphere_flux(&m, 1200, 1200), l.flux_lm, 5e-4);
        /* The same spot given by flux reproduces the peak. */
        lux_luminaire l2 = l;
        l2.peak_cd = 0;
        CHECK(lum_model_init(&m, &l2, NULL) == LUX_OK);
        CHECK_REL(l2.peak_cd, 20000, 1e-5);
    }
}

/* Point-to-parallel-rectangle form factor for a point under one corner of an a x b
 * rectangle at height h (signed sides give signed factors). */
static double corner_ff(double a, double b, double h)
{
    double x = a / h, y = b / h;
    double sx = sqrt(1 + x * x), sy = sqrt(1 + y * y);
    return (x / sx * atan(y / sx) + y / sy * atan(x / sy)) / (2 * PI);
}

/* Point at (px, py) under the rectangle [x1, x2] x [y1, y2] at height h. */
static double rect_ff(double px, double py, double x1, double x2, double y1, double y2,
                      double h)
{
    return corner_ff(x2 - px, y2 - py, h) - corner_ff(x1 - px, y2 - py, h) -
           corner_ff(x2 - px, y1 - py, h) + corner_ff(x1 - px, y1 - py, h);
}

TEST(area_source_form_factor)
{
    lux_luminaire l = lum(LUX_LUM_AREA, 0, 0, 3, 0, 0, -1);
    l.size[0] = 1;
    l.size[1] = 1;
    l.peak_cd = 1000; /* L A, L = 1000 cd/m^2 */
    lum_model m;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_OK);
    CHECK_NEAR(m.luminance, 1000, 1e-9);
    CHECK_REL(l.flux_lm, PI * 1000, 1e-6);
    CHECK_EQ_INT(lum_sample_count(&m, 1000), 1024);
    double n[3] = {0, 0, 1};
    double pts[][2] = {{0, 0}, {0.4, 0.3}, {1.5, -0.7}, {2, 2}, {-0.5, 0.5}};
    for (int i = 0; i < 5; i++) {
        double p[3] = {pts[i][0], pts[i][1], 0};
        double want = PI * 1000 * rect_ff(p[0], p[1], -0.5, 0.5, -0.5, 0.5, 3);
        CHECK_REL(illum(&m, 1024, p, n), want, 5e-3);
        CHECK_REL(illum(&m, 16384, p, n), want, 1e-4); /* and it converges */
    }
    /* The closed form itself: under the centre of a 1x1 at 3 m, F = 4 corner terms. */
    CHECK_NEAR(rect_ff(0, 0, -0.5, 0.5, -0.5, 0.5, 3), 4 * corner_ff(0.5, 0.5, 3), 1e-15);
    /* Close to the panel (0.5 m) with many samples. */
    lux_luminaire lc = lum(LUX_LUM_AREA, 0, 0, 0.5, 0, 0, -1);
    lc.size[0] = 1;
    lc.size[1] = 1;
    lc.peak_cd = 1000;
    CHECK(lum_model_init(&m, &lc, NULL) == LUX_OK);
    double p0[3] = {0.2, 0.1, 0};
    CHECK_REL(illum(&m, 4096, p0, n), PI * 1000 * rect_ff(0.2, 0.1, -0.5, 0.5, -0.5, 0.5, 0.5),
              5e-3);
    /* One-sided: nothing above the panel. */
    double q[3] = {0, 0, 1}, nd[3] = {0, 0, -1};
    CHECK(illum(&m, 64, q, nd) == 0.0);
}

TEST(flux_closed_forms_by_sphere_integration)
{
    lum_model m;
    lux_luminaire li = lum(LUX_LUM_ISOTROPIC, 0, 0, 0, 1, 1, 1);
    li.peak_cd = 500;
    CHECK(lum_model_init(&m, &li, NULL) == LUX_OK);
    CHECK_REL(sphere_flux(&m, 400, 400), 4 * PI * 500, 1e-5);
    CHECK_REL(li.flux_lm, 4 * PI * 500, 1e-6);

    lux_luminaire ll = lum(LUX_LUM_LAMBERTIAN, 0, 0, 0, 0.3, -0.5, 0.2);
    ll.peak_cd = 800;
    CHECK(lum_model_init(&m, &ll, NULL) == LUX_OK);
    CHECK_REL(sphere_flux(&m, 1000, 1000), PI * 800, 1e-3);

    lux_luminaire la = lum(LUX_LUM_AREA, 0, 0, 0, -0.2, 0.9, 0.1);
    la.size[0] = 1.2f;
    la.size[1] = 0.6f;
    la.flux_lm = 1000; /* L = 1000 / (pi A) */
    CHECK(lum_model_init(&m, &la, NULL) == LUX_OK);
    CHECK_REL(m.luminance, 1000 / (PI * 1.2 * 0.6), 1e-6);
    CHECK_REL(sphere_flux(&m, 1000, 1000), PI * m.luminance * 1.2f * 0.6f, 1e-3);
}

TEST(default_across)
{
    lum_model m;
    /* Panel facing down, z up: width along x. */
    lux_luminaire l = lum(LUX_LUM_AREA, 0, 0, 3, 0, 0, -1);
    l.size[0] = 2;
    l.size[1] = 0.5f;
    l.peak_cd = 100;
    CHECK(lum_model_init_up(&m, &l, NULL, 2) == LUX_OK);
    CHECK_NEAR(fabs(m.c0[0]), 1, 1e-12);
    CHECK_NEAR(l.across[0] * l.across[0], 1, 1e-6);
    /* Facing down with y up: width along x too. */
    lux_luminaire ly = lum(LUX_LUM_AREA, 0, 3, 0, 0, -1, 0);
    ly.size[0] = 2;
    ly.size[1] = 0.5f;
    ly.peak_cd = 100;
    CHECK(lum_model_init(&m, &ly, NULL) == LUX_OK);
    CHECK_NEAR(fabs(m.c0[0]), 1, 1e-12);
    /* Facing sideways (+x) with z up: height along z, so the samples span z in
     * [-0.25, 0.25] and the width (2 m) along y. */
    lux_luminaire ls = lum(LUX_LUM_AREA, 0, 0, 1, 1, 0, 0);
    ls.size[0] = 2;
    ls.size[1] = 0.5f;
    ls.peak_cd = 100;
    CHECK(lum_model_init_up(&m, &ls, NULL, 2) == LUX_OK);
    CHECK_NEAR(fabs(m.c90[2]), 1, 1e-12);
    double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
    double p[3] = {3, 0, 1}, n[3] = {-1, 0, 0}, from[3], e;
    int count = lum_sample_count(&m, 100);
    for (int k = 0; k < count; k++) {
        lum_sample(&m, k, count, p, n, from, &e);
        for (int i = 0; i < 3; i++) {
            lo[i] = fmin(lo[i], from[i]);
            hi[i] = fmax(hi[i], from[i]);
        }
    }
    CHECK_NEAR(hi[0] - lo[0], 0, 1e-12);
    CHECK_NEAR(hi[1] - lo[1], 2 * 0.9, 1e-9); /* 10x10 strata: centres span 9/10 */
    CHECK_NEAR(hi[2] - lo[2], 0.5 * 0.9, 1e-9);
    CHECK_NEAR(0.5 * (hi[2] + lo[2]), 1, 1e-9);
    /* An across parallel to the aim falls back to the default. */
    ls.across[0] = 3;
    CHECK(lum_model_init_up(&m, &ls, NULL, 2) == LUX_OK);
    CHECK_NEAR(fabs(m.c90[2]), 1, 1e-12);
    /* A given across is made orthogonal to the aim. */
    ls.across[0] = 1;
    ls.across[1] = 0;
    ls.across[2] = 1;
    CHECK(lum_model_init_up(&m, &ls, NULL, 2) == LUX_OK);
    CHECK_NEAR(m.c0[2], 1, 1e-12);
}

TEST(ies_orientation)
{
    /* A 0-360 table, gamma 0..90 by 10, C 0..360 by 30: cd = (100 - gamma) * (2 + C/360)
     * plus a plane-dependent bump; bilinear tables reproduce it at the nodes. */
    static double cd[13 * 10];
    lux_ies t;
    memset(&t, 0, sizeof t);
    t.nv = 10;
    t.nh = 13;
    for (int i = 0; i < 10; i++)
        t.v[i] = 10.0 * i;
    for (int j = 0; j < 13; j++) {
        t.h[j] = 30.0 * j;
        for (int i = 0; i < 10; i++)
            cd[j * 10 + i] = (100 - t.v[i]) * (2 + sin(t.h[j] * PI / 180) +
                                                0.5 * cos(t.h[j] * PI / 180));
    }
    t.cd = cd;
    t.cd_cap = 130;
    /* A downlight, z up, across = +x: C0 is +x and C90 is +y (counter-clockwise seen
     * from above, LM-63 type C); gamma 0 is straight down. */
    lux_luminaire l = lum(LUX_LUM_IES, 0, 0, 4, 0, 0, -1);
    l.across[0] = 1;
    lum_model m;
    CHECK(lum_model_init_up(&m, &l, &t, 2) == LUX_OK);
    CHECK_REL(l.peak_cd, 100 * (2 + sin(PI / 3) + 0.5 * cos(PI / 3)), 1e-6);
    double s = sin(30 * PI / 180), c = cos(30 * PI / 180);
    double down[3] = {0, 0, -1};
    CHECK_REL(lum_intensity(&m, down), cd[0], 1e-9);
    double dir0[3] = {s, 0, -c}, dir90[3] = {0, s, -c}, dir180[3] = {-s, 0, -c},
           dir270[3] = {0, -s, -c};
    CHECK_REL(lum_intensity(&m, dir0), (100 - 30) * 2.5, 1e-9);
    CHECK_REL(lum_intensity(&m, dir90), (100 - 30) * 3.0, 1e-9);
    CHECK_REL(lum_intensity(&m, dir180), (100 - 30) * 1.5, 1e-9);
    CHECK_REL(lum_intensity(&m, dir270), (100 - 30) * 1.0, 1e-9);
    double upw[3] = {0, 0, 1};
    CHECK(lum_intensity(&m, upw) == 0.0); /* beyond gamma 90 */
    /* Flux: the zonal rule against the sphere integral of the interpolant (10 deg zones
     * of a smooth table: they agree to a few tenths of a percent). */
    CHECK_REL(sphere_flux(&m, 900, 720), l.flux_lm, 5e-3);
    /* The same table on a luminaire aimed sideways keeps gamma 0 on the aim. */
    lux_luminaire l2 = lum(LUX_LUM_IES, 0, 0, 4, 0, 1, 0);
    CHECK(lum_model_init_up(&m, &l2, &t, 2) == LUX_OK);
    double along[3] = {0, 1, 0};
    CHECK_REL(lum_intensity(&m, along), cd[0], 1e-9);
}

TEST(bad_values)
{
    lum_model m;
    lux_luminaire l = lum(LUX_LUM_SPOT, 0, 0, 3, 0, 0, 0);
    l.peak_cd = 100;
    l.beam_deg = 20;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_EINVAL); /* zero aim */
    l.aim[2] = -1;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_OK);
    l.field_deg = 20;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_EINVAL); /* beam >= field */
    l.field_deg = 10;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_EINVAL);
    l.field_deg = 0;
    l.beam_deg = 0;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_EINVAL);
    l.beam_deg = 20;
    l.peak_cd = -5;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_EINVAL);
    l.peak_cd = 0;
    l.flux_lm = 0;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_EINVAL); /* no output given */
    l.peak_cd = NAN;
    CHECK(lum_model_init(&m, &l, NULL) == LUX_EINVAL);
    lux_luminaire a = lum(LUX_LUM_AREA, 0, 0, 3, 0, 0, -1);
    a.peak_cd = 100;
    CHECK(lum_model_init(&m, &a, NULL) == LUX_EINVAL); /* no size */
    lux_luminaire i = lum(LUX_LUM_IES, 0, 0, 3, 0, 0, -1);
    CHECK(lum_model_init(&m, &i, NULL) == LUX_EINVAL); /* no table */
    lux_luminaire u = lum(9, 0, 0, 3, 0, 0, -1);
    u.peak_cd = 1;
    CHECK(lum_model_init(&m, &u, NULL) == LUX_EINVAL);
}

int main(void)
{
    RUN(lambertian_point_over_plane);
    RUN(isotropic_cosine_law);
    RUN(spot_profile);
    RUN(area_source_form_factor);
    RUN(flux_closed_forms_by_sphere_integration);
    RUN(default_across);
    RUN(ies_orientation);
    RUN(bad_values);
    return TEST_DONE();
}
