/* Candidate sets and emissive materials through the real bake (bake_venue, as luxbake).
 * Truth: brute-force pairwise distances for the Poisson-disk spacing, the room's own
 * geometry for heights and bounds, E = I0 cos^2 / d^2 for a candidate's direct light on
 * the black floor, pi L A for the emitted flux of a Lambertian panel, and a numerical
 * quadrature of L cos cos / d^2 over the panel for the light it throws on the floor. */
#include "harness.h"

#include <unistd.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */
#include "../bake/candidates.h"

static char dir[512];

static void scratch(void) { th_scratch(dir, sizeof dir, "bakecand"); }

static void put(const char *name, const char *text) { th_put(dir, name, text); }

static double cache_spacing = 0.5;

static lux_status bake(const char *ini, bake_result *r, lux_diag *d, int quiet)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", dir, ini);
    bake_params bp;
    memset(&bp, 0, sizeof bp);
    bp.spacing = cache_spacing;
    bp.rays = 16;
    bp.bounces = 0;
    bp.threads = 2;
    bp.seed = 3;
    memset(d, 0, sizeof *d);
    lux_status s = bake_venue(p, &bp, r, d);
    if (s != LUX_OK && !quiet)
        fprintf(stderr, "bake %s: %s:%d: %s\n", ini, r->errfile, d->line, d->msg);
    return s;
}

/* A black room 6 x 3 x 4 m (x in [0, 6], y up in [0, 3], z in [0, 4]) seen from inside:
 * floor, walls and a ceiling, each its own material. */
static const char *room_obj =
    "mtllib room.mtl\n"
    "v 0 0 0\nv 6 0 0\nv 6 0 4\nv 0 0 4\nv 0 3 0\nv 6 3 0\nv 6 3 4\nv 0 3 4\n"
    "usemtl floor\nf 1 3 2\nf 1 4 3\n"
    "usemtl ceiling\nf 5 6 7\nf 5 7 8\n"
    "usemtl wall\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";

static void room(const char *extra_mtl)
{
    char mtl[1024];
    snprintf(mtl, sizeof mtl, "newmtl floor\nKd 0 0 0\nnewmtl ceiling\nKd 0 0 0\n"
                              "newmtl wall\nKd 0 0 0\n%s", extra_mtl);
    put("room.mtl", mtl);
}

TEST(ceiling_grid)
{
    room("");
    put("room.obj", room_obj);
    put("grid.ini", "[venue]\nmodel = room.obj\n"
                    "[candidates grid]\nsurface = ceiling\nspacing = 1\ntype = lambertian\n"
                    "intensity = 500\naim = down\nwatts = 20\n"
                    "[candidates bar]\nline = 1,2.5,2  5,2.5,2\nspacing = 0.75\n"
                    "type = isotropic\nflux = 1000\n");
    bake_result r;
    lux_diag d;
    if (bake("grid.ini", &r, &d, 0) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    const lux_venue *v = &r.v;
    uint32_t ng = 0, nb = 0;
    for (uint32_t j = 0; j < v->nlum; j++) {
        const lux_luminaire *l = &v->lum[j];
        char want[LUX_NAME_MAX];
        if (l->candidate_set == 0) {
            snprintf(want, sizeof want, "grid.%03u", ng++);
            CHECK(strcmp(l->name, want) == 0);
            CHECK_NEAR(l->pos[1], 3.0 - 0.02, 1e-5); /* just below the ceiling */
            CHECK(l->pos[0] >= 0 && l->pos[0] <= 6 && l->pos[2] >= 0 && l->pos[2] <= 4);
            CHECK_NEAR(l->aim[1], -1.0, 1e-6);
            CHECK_NEAR(l->watts, 20.0, 1e-6);
            CHECK_NEAR(l->flux_lm, M_PI * 500, 1e-2);
        } else if (l->candidate_set == 1) {
            snprintf(want, sizeof want, "bar.%03u", nb++);
            CHECK(strcmp(l->name, want) == 0);
        }
    }
    /* a Poisson-disk set over 24 m^2 at 1 m: between half and all of a hex packing */
    CHECK(ng >= 14 && ng <= 32);
    CHECK_EQ_INT(ng + nb, v->nlum);
    for (uint32_t a = 0; a < ng; a++)
        for (uint32_t b = a + 1; b < ng; b++) {
            double d2 = 0;
            for (int k = 0; k < 3; k++)
                d2 += ((double)v->lum[a].pos[k] - v->lum[b].pos[k]) *
                      ((double)v->lum[a].pos[k] - v->lum[b].pos[k]);
            CHECK(d2 >= 1.0 - 1e-9);
        }
    /* the bar: 4 m at 0.75 m gives 6 points, centred (0.125 m in from each end) */
    CHECK_EQ_INT(nb, 6);
    CHECK_NEAR(v->lum[ng].pos[0], 1.125, 1e-5);
    CHECK_NEAR(v->lum[ng + 5].pos[0], 4.875, 1e-5);
    /* a candidate's column: the direct light of a Lambertian downlight on the black floor */
    int checked = 0;
    for (uint32_t i = 0; i < v->ncaches && checked < 20; i++) {
        const lux_cache *c = &v->caches[i];
        if (c->n[1] < 0.99)
            continue;
        for (uint32_t j = 0; j < 3; j++) {
            const lux_luminaire *l = &v->lum[j];
            double dx = c->p[0] - l->pos[0], dy = c->p[1] - l->pos[1], dz = c->p[2] - l->pos[2];
            double d2 = dx * dx + dy * dy + dz * dz, cs = -dy / sqrt(d2);
            double e = 500.0 * cs * cs / d2;
            CHECK_REL(v->S[(size_t)j * v->nchannels * v->ncaches + i], e, 0.01);
        }
        checked++;
    }
    CHECK(checked > 0);
    /* the pre-trace estimate of the cache count is in the right range */
    uint32_t est = cand_estimate_caches(&r.mesh, 0.5);
    CHECK(est > v->ncaches / 2 && est < 2 * v->ncaches);
    bake_result_free(&r);

    /* max = 5 refuses the set */
    put("max.ini", "[venue]\nmodel = room.obj\n"
                   "[candidates grid]\nsurface = ceiling\nspacing = 1\ntype = lambertian\n"
                   "intensity = 500\nmax = 5\n");
    CHECK_EQ_INT(bake("max.ini", &r, &d, 1), LUX_EINVAL);
    CHECK_EQ_INT(d.line, 3);
    CHECK(strstr(d.msg, "more than max = 5") != NULL);
    bake_result_free(&r);
}

/* IES candidates share one table: an isotropic 100 cd LM-63 file at two points. */
TEST(ies_points)
{
    room("");
    put("room.obj", room_obj);
    put("iso.ies", "IESNA:LM-63-2002\n[TEST] isotropic\nTILT=NONE\n"
                   "1 -1 1 3 1 1 2 0 0 0\n1 1 0\n0 90 180\n0\n100 100 100\n");
    put("ies.ini", "[venue]\nmodel = room.obj\n"
                   "[candidates p]\npoints = 1.5,2.5,1; 4.5,2.5,3\ntype = ies\nies = iso.ies\n");
    bake_result r;
    lux_diag d;
    if (bake("ies.ini", &r, &d, 0) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    const lux_venue *v = &r.v;
    CHECK_EQ_INT(v->nlum, 2);
    for (uint32_t j = 0; j < v->nlum && j < 2; j++)
        CHECK_REL(v->lum[j].flux_lm, 4 * M_PI * 100, 1e-3);
    int checked = 0;
    for (uint32_t i = 0; i < v->ncaches; i++) {
        const lux_cache *c = &v->caches[i];
        if (c->n[1] < 0.99)
            continue;
        for (uint32_t j = 0; j < 2; j++) {
            const lux_luminaire *l = &v->lum[j];
            double dx = c->p[0] - l->pos[0], dy = c->p[1] - l->pos[1], dz = c->p[2] - l->pos[2];
            double d2 = dx * dx + dy * dy + dz * dz;
            CHECK_REL(v->S[(size_t)j * v->nchannels * v->ncaches + i],
                      100.0 * (-dy / sqrt(d2)) / d2, 0.01); /* E = I cos / d^2 */
        }
        checked++;
    }
    CHECK(checked > 10);
    bake_result_free(&r);
}

/* Illuminance at floor point (px, 0, pz) from a downward Lambertian square of luminance L
 * at height h spanning [x0, x1] x [z0, z1]: the integral of L cos_e cos_r / d^2 dA by the
 * midpoint rule on a 400 x 400 grid. */
static double panel_lux(double L, double h, double x0, double x1, double z0, double z1,
                        double px, double pz)
{
    const int n = 400;
    double hx = (x1 - x0) / n, hz = (z1 - z0) / n, e = 0;
    for (int a = 0; a < n; a++)
        for (int b = 0; b < n; b++) {
            double dx = x0 + (a + 0.5) * hx - px, dz = z0 + (b + 0.5) * hz - pz;
            double d2 = dx * dx + dz * dz + h * h;
            e += L * (h * h / d2) / d2 * hx * hz;
        }
    return e;
}

TEST(emissive_panel)
{
    room("newmtl panel\nKd 0 0 0\nKe 50 50 50\n");
    /* a 1 x 1 m panel 1 cm under the ceiling, wound to face down */
    char obj[2048];
    snprintf(obj, sizeof obj, "%s"
             "v 2.5 2.99 1.5\nv 3.5 2.99 1.5\nv 3.5 2.99 2.5\nv 2.5 2.99 2.5\n"
             "usemtl panel\nf 9 10 11\nf 9 11 12\n", room_obj);
    put("panel.obj", obj);
    put("emit.ini", "[venue]\nmodel = panel.obj\nemissive = luminaires\n");
    put("noemit.ini", "[venue]\nmodel = panel.obj\n");
    bake_result r;
    lux_diag d;
    cache_spacing = 0.25; /* emitters are split at the cache spacing */
    lux_status st = bake("emit.ini", &r, &d, 0);
    cache_spacing = 0.5;
    if (st != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    const lux_venue *v = &r.v;
    /* one fixture: one luminaire named after it, with the panel's whole flux */
    CHECK_EQ_INT(v->nlum, 1);
    const lux_luminaire *l = &v->lum[0];
    fprintf(stderr, "emissive panel: %s, flux %.2f lm\n", l->name, (double)l->flux_lm);
    CHECK(strncmp(l->name, "emit.", 5) == 0);
    CHECK_EQ_INT(l->type, LUX_LUM_LAMBERTIAN);
    CHECK_EQ_INT(l->candidate_set, -1);
    CHECK_NEAR(l->aim[1], -1.0, 1e-6);
    CHECK_NEAR(l->pos[0], 3.0, 1e-4);
    CHECK_NEAR(l->pos[2], 2.0, 1e-4);
    CHECK_REL(l->flux_lm, M_PI * 50.0 * 1.0, 1e-4);
    /* the emitters together light the floor as the panel does */
    int checked = 0;
    for (uint32_t i = 0; i < v->ncaches; i++) {
        const lux_cache *c = &v->caches[i];
        if (c->n[1] < 0.99 || c->p[1] > 0.01)
            continue;
        double e = 0;
        for (uint32_t j = 0; j < v->nlum; j++)
            e += v->S[(size_t)j * v->nchannels * v->ncaches + i];
        CHECK_REL(e, panel_lux(50.0, 2.99 - c->p[1], 2.5, 3.5, 1.5, 2.5, c->p[0], c->p[2]),
                  0.02);
        checked++;
    }
    CHECK(checked > 10);
    bake_result_free(&r);
    /* off unless asked for: then the venue has nothing to bake */
    CHECK_EQ_INT(bake("noemit.ini", &r, &d, 1), LUX_EINVAL);
    CHECK(strstr(d.msg, "nothing to bake") != NULL);
    bake_result_free(&r);
}

/* Append to buf a w x h m panel at height y (x from x0, z from z0) of nx x nz quads, two
 * triangles each, every other triangle wound the other way (as exports mix them); vertex
 * numbering continues from *nv. */
static void panel_obj(char *buf, size_t cap, int *nv, double x0, double z0, double w,
                      double h, double y, int nx, int nz)
{
    size_t len = strlen(buf);
    for (int j = 0; j <= nz; j++)
        for (int i = 0; i <= nx; i++)
            len += (size_t)snprintf(buf + len, cap - len, "v %g %g %g\n", x0 + w * i / nx, y,
                                    z0 + h * j / nz);
    int t = 0;
    for (int j = 0; j < nz; j++)
        for (int i = 0; i < nx; i++) {
            int a = *nv + j * (nx + 1) + i + 1, b = a + 1, c = a + nx + 1, d = c + 1;
            if (t++ % 2)
                len += (size_t)snprintf(buf + len, cap - len, "f %d %d %d\nf %d %d %d\n", a, b, d,
                                        a, d, c);
            else
                len += (size_t)snprintf(buf + len, cap - len, "f %d %d %d\nf %d %d %d\n", a, d, b,
                                        a, c, d);
        }
    *nv += (nx + 1) * (nz + 1);
}

/* Truth: pi L A per fixture (the area-weighted flux), panel_lux on the floor per column. */
TEST(emissive_fixtures_one_luminaire_each)
{
    room("newmtl tube\nKd 0 0 0\nKe 40 40 40\n");
    static char obj[16384];
    int nv = 8;
    snprintf(obj, sizeof obj, "%sg lightA\nusemtl tube\n", room_obj);
    panel_obj(obj, sizeof obj, &nv, 1.0, 1.0, 1.0, 0.5, 2.99, 4, 2);
    size_t len = strlen(obj);
    snprintf(obj + len, sizeof obj - len, "g lightB\nusemtl tube\n");
    panel_obj(obj, sizeof obj, &nv, 4.0, 2.0, 0.6, 0.6, 2.99, 3, 3);
    put("fix.obj", obj);
    put("fix.ini", "[venue]\nmodel = fix.obj\nemissive = per_object\n");
    put("fixm.ini", "[venue]\nmodel = fix.obj\nemissive = per_material\n");
    put("fixc.ini", "[venue]\nmodel = fix.obj\n[candidates tubes]\nsurface = tube\n"
                    "spacing = 0.5\ntype = lambertian\nintensity = 100\naim = down\n");
    static const double pan[2][4] = {{1.0, 2.0, 1.0, 1.5}, {4.0, 4.6, 2.0, 2.6}};
    bake_result r;
    lux_diag d;
    cache_spacing = 0.25;
    lux_status st = bake("fix.ini", &r, &d, 0);
    CHECK_EQ_INT(st, LUX_OK);
    if (st == LUX_OK) {
        const lux_venue *v = &r.v;
        CHECK_EQ_INT(v->nlum, 2);
        for (uint32_t j = 0; j < v->nlum && j < 2; j++) {
            const lux_luminaire *l = &v->lum[j];
            const double *q = pan[j], area = (q[1] - q[0]) * (q[3] - q[2]);
            fprintf(stderr, "fixture %s: flux %.3f lm (pi L A %.3f), aim %.3f %.3f %.3f\n",
                    l->name, (double)l->flux_lm, M_PI * 40 * area, (double)l->aim[0],
                    (double)l->aim[1], (double)l->aim[2]);
            CHECK(strcmp(l->name, j == 0 ? "emit.lightA" : "emit.lightB") == 0);
            CHECK_REL(l->flux_lm, M_PI * 40.0 * area, 1e-4);
            CHECK_NEAR(l->aim[1], -1.0, 1e-6); /* down, whatever the windings */
            int checked = 0;
            for (uint32_t i = 0; i < v->ncaches; i++) {
                const lux_cache *c = &v->caches[i];
                if (c->n[1] < 0.99 || c->p[1] > 0.01)
                    continue;
                double e = v->S[(size_t)j * v->nchannels * v->ncaches + i];
                CHECK_REL(e, panel_lux(40.0, 2.99 - c->p[1], q[0], q[1], q[2], q[3], c->p[0],
                                       c->p[2]), 0.02);
                checked++;
            }
            CHECK(checked > 10);
        }
    }
    bake_result_free(&r);
    /* per_material: the two fixtures of one material as one luminaire */
    st = bake("fixm.ini", &r, &d, 0);
    CHECK_EQ_INT(st, LUX_OK);
    if (st == LUX_OK) {
        CHECK_EQ_INT(r.v.nlum, 1);
        CHECK(strcmp(r.v.lum[0].name, "emit.tube") == 0);
        CHECK_REL(r.v.lum[0].flux_lm, M_PI * 40.0 * (0.5 + 0.36), 1e-4);
    }
    bake_result_free(&r);
    /* a candidate set on the emissive material: one candidate per fixture, at its centre */
    st = bake("fixc.ini", &r, &d, 0);
    CHECK_EQ_INT(st, LUX_OK);
    if (st == LUX_OK) {
        CHECK_EQ_INT(r.v.nlum, 2);
        for (uint32_t j = 0; j < r.v.nlum && j < 2; j++) {
            CHECK_NEAR(r.v.lum[j].pos[0], 0.5 * (pan[j][0] + pan[j][1]), 1e-4);
            CHECK_NEAR(r.v.lum[j].pos[2], 0.5 * (pan[j][2] + pan[j][3]), 1e-4);
            CHECK(r.v.lum[j].pos[1] < 2.99f);
        }
    }
    bake_result_free(&r);
    cache_spacing = 0.5;
}

TEST(bad_sets_refused_before_tracing)
{
    room("");
    put("room.obj", room_obj);
    static const struct {
        const char *set;
        int line;
        const char *msg;
    } cases[] = {
        {"surface = ceiling, skylight\nspacing = 1\n", 3, "no material or group named 'skylight'"},
        {"surface = ceiling\nspacing = 0\n", 6, "spacing: must be positive"},
        {"surface = ceiling\nspacing = -0.5\n", 6, "spacing: must be positive"},
        {"surface = ceiling\n", 3, "spacing = is required"},
        {"points = 1,2,2; 3,2,2\naim = 3,2,2\n", 3, "aim point equals point 2"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char ini[512];
        snprintf(ini, sizeof ini, "[venue]\nmodel = room.obj\n[candidates c]\ntype = "
                                  "isotropic\n%sintensity = 10\n", cases[k].set);
        put("bad.ini", ini);
        bake_result r;
        lux_diag d;
        lux_status s = bake("bad.ini", &r, &d, 1);
        CHECK(s == LUX_EINVAL && lux_exit_code(s) == 2);
        CHECK_EQ_INT(d.line, cases[k].line);
        if (strstr(d.msg, cases[k].msg) == NULL) {
            fprintf(stderr, "case %zu: '%s' lacks '%s'\n", k, d.msg, cases[k].msg);
            CHECK(0);
        }
        CHECK(r.cs.n == 0 && r.v.S == NULL); /* no cache placed, nothing traced */
        bake_result_free(&r);
    }
    /* over budget: about 360 caches x ~280 candidates x 4 bytes > 256 KiB */
    put("big.ini", "[venue]\nmodel = room.obj\nmemory = 256K\n"
                   "[candidates c]\nsurface = ceiling\nspacing = 0.25\ntype = isotropic\n"
                   "intensity = 10\n");
    bake_result r;
    lux_diag d;
    lux_status s = bake("big.ini", &r, &d, 1);
    CHECK(s == LUX_EINVAL && lux_exit_code(s) == 2);
    CHECK(strstr(d.msg, "budget is 0.2 MiB") != NULL);
    if (s != LUX_EINVAL)
        fprintf(stderr, "big.ini: %s\n", d.msg);
    CHECK(r.cs.n == 0 && r.v.S == NULL);
    bake_result_free(&r);
}

int main(void)
{
    scratch();
    RUN(ceiling_grid);
    RUN(emissive_panel);
    RUN(emissive_fixtures_one_luminaire_each);
    RUN(ies_points);
    RUN(bad_sets_refused_before_tracing);
    return TEST_DONE();
}
