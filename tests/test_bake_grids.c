/* Calculation grids (bake/grids.h, core/gridlux.h, the .lpv grids section) against
 * closed-form photometry. Scenes are written by the test and baked through bake_venue;
 * the expected point positions are laid out here from the [grid] definition (cell
 * centres), independently of the code under test. */
#include "harness.h"

#include <stdint.h>
#include <unistd.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */

static char dir[512]; /* the scratch folder (bake_fixture.h) */

#include "bake_fixture.h"
#include "../config/grid_ini.h"
#include "../core/arena.h"
#include "../core/gridlux.h"
#include "../core/lpv.h"

/* Illuminance of every point of grid k at full output of every luminaire. */
static void grid_total(const lux_venue *v, uint32_t k, double *e, double *ed, double *eb)
{
    double lv[16];
    for (uint32_t j = 0; j < v->nlum && j < 16; j++)
        lv[j] = 1.0;
    gridlux_light(v, &v->grids[k], lv, ed, eb);
    for (uint32_t q = 0; q < v->grids[k].npoints; q++)
        e[q] = ed[q] + eb[q];
}

/* An isotropic 1000 cd source 3 m up in a black 12 x 4 x 12 m room, over a 4 x 3 m work
 * plane 0.75 m above the floor at 0.5 m spacing: E = I cos(theta) / d^2 = I h / d^3 at
 * each cell centre, and Em, Emin, U0 of those closed-form values. */
TEST(isotropic_over_black_work_plane)
{
    char obj[2048];
    put("scene.mtl", "newmtl black\nKd 0 0 0\n");
    box_obj(obj, sizeof obj, 6, 4, 6, "black");
    put("black.obj", obj);
    put("black.ini", "[venue]\nmodel = black.obj\n[luminaire L]\ntype = isotropic\n"
                     "position = 0.3, 3, -0.2\nintensity = 1000\n"
                     "[grid desk]\nplane = -2,-1.5 2,1.5\nheight = 0.75\nspacing = 0.5\n");
    bake_result r;
    if (bake("black.ini", 0.5, 64, &r, NULL) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    CHECK_EQ_INT(r.v.ngrids, 1);
    CHECK_EQ_INT(r.v.ngpoints, 8 * 6);
    CHECK_EQ_INT(r.v.grids[0].npoints, 48);
    double e[48], ed[48], eb[48], want[48], sum = 0, lo = INFINITY, worst = 0;
    grid_total(&r.v, 0, e, ed, eb);
    for (int j = 0; j < 6; j++)
        for (int i = 0; i < 8; i++) {
            int q = j * 8 + i;
            double x = -2 + (i + 0.5) * 0.5, z = -1.5 + (j + 0.5) * 0.5, y = 0.75;
            CHECK_NEAR(r.v.gp_pos[3 * q], x, 1e-5);
            CHECK_NEAR(r.v.gp_pos[3 * q + 1], y, 1e-5);
            CHECK_NEAR(r.v.gp_pos[3 * q + 2], z, 1e-5);
            CHECK_NEAR(r.v.gp_nrm[3 * q + 1], 1.0, 1e-6);
            double dx = 0.3 - x, dy = 3 - y, dz = -0.2 - z, d = sqrt(dx * dx + dy * dy + dz * dz);
            want[q] = 1000.0 * dy / (d * d * d);
            sum += want[q];
            lo = fmin(lo, want[q]);
            worst = fmax(worst, fabs(e[q] - want[q]) / want[q]);
            CHECK(eb[q] == 0); /* a black room bounces nothing */
        }
    CHECK(worst <= 0.005);
    gridlux_stats st;
    gridlux_figures(e, 48, &st);
    CHECK_REL(st.em, sum / 48, 0.005);
    CHECK_REL(st.emin, lo, 0.005);
    CHECK_REL(st.u0, lo / (sum / 48), 0.005);

    /* receivers cast no shadow and reflect nothing: the caches' S is the same without them */
    put("nogrid.ini", "[venue]\nmodel = black.obj\n[luminaire L]\ntype = isotropic\n"
                      "position = 0.3, 3, -0.2\nintensity = 1000\n");
    bake_result r2;
    if (bake("nogrid.ini", 0.5, 64, &r2, NULL) == LUX_OK && r2.v.ncaches == r.v.ncaches) {
        CHECK_EQ_INT(r2.v.ngrids, 0);
        CHECK(memcmp(r2.v.S, r.v.S, (size_t)r.v.ncaches * sizeof(float)) == 0);
    } else {
        CHECK(0);
    }
    bake_result_free(&r2);
    bake_result_free(&r);
}

/* CIE 171 test case: isotropic 10 000 lm at the centre of a closed 4 m cube, reflectance
 * 0.5; a floor-level grid's mean is the floor's area-mean illuminance Phi / A + rho Phi /
 * (A (1 - rho)) = 208.33 lx (every face alike by symmetry). Also the .lpv round trip of
 * the grids section: what loads is what the bake computed. */
TEST(cie171_cube_floor_grid)
{
    char obj[2048];
    put("scene.mtl", "newmtl grey\nKd 0.8 0.8 0.8\n");
    box_obj(obj, sizeof obj, 2, 4, 2, "grey");
    put("cube.obj", obj);
    put("cube.ini", "[venue]\nmodel = cube.obj\n[material grey]\nreflectance = 0.5\n"
                    "[luminaire bulb]\ntype = isotropic\nposition = 0, 2, 0\nflux = 10000\n"
                    "[grid floor]\nplane = -2,-2 2,2\nheight = 0\nspacing = 0.2\n");
    bake_result r;
    if (bake("cube.ini", 0.4, 256, &r, NULL) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    CHECK_EQ_INT(r.v.ngpoints, 400);
    static double e[400], ed[400], eb[400];
    grid_total(&r.v, 0, e, ed, eb);
    gridlux_stats st;
    gridlux_figures(e, 400, &st);
    CHECK_REL(st.em, 10000.0 / 96 + 0.5 * 10000.0 / (96 * 0.5), 0.01);
    /* the direct part alone is I h / d^3 at each point (I = Phi / 4 pi, h = 2 m) */
    double worst = 0;
    for (int q = 0; q < 400; q++) {
        const float *p = &r.v.gp_pos[3 * q];
        double d = sqrt((double)p[0] * p[0] + 4.0 + (double)p[2] * p[2]);
        double want = 10000.0 / (4 * M_PI) * 2.0 / (d * d * d);
        worst = fmax(worst, fabs(ed[q] - want) / want);
    }
    CHECK(worst <= 0.005);

    char path[600];
    snprintf(path, sizeof path, "%s/cube.lpv", dir);
    lux_diag d = {0};
    CHECK(lpv_write(path, &r.v, NULL, NULL, &d) == LUX_OK);
    lpv_info info;
    CHECK(lpv_probe(path, &info, &d) == LUX_OK);
    CHECK_EQ_INT(info.ngrids, 1);
    CHECK_EQ_INT(info.ngpoints, 400);
    void *blk = malloc((size_t)info.load_bytes);
    lux_arena a;
    arena_init(&a, blk, (size_t)info.load_bytes, 0);
    lux_venue w;
    CHECK(lpv_load(path, &a, &w, &d) == LUX_OK);
    if (w.ngrids == 1) {
        CHECK(strcmp(w.grids[0].name, "floor") == 0);
        CHECK_EQ_INT(w.grids[0].kind, LUX_GRID_PLANE);
        CHECK_NEAR(w.grids[0].spacing, 0.2, 1e-6);
        CHECK(memcmp(w.gp_pos, r.v.gp_pos, 400 * 3 * sizeof(float)) == 0);
        CHECK(memcmp(w.G_direct, r.v.G_direct, 400 * sizeof(float)) == 0);
        CHECK(memcmp(w.G_bounced, r.v.G_bounced, 400 * sizeof(float)) == 0);
    } else {
        CHECK(0);
    }
    free(blk);
    unlink(path);
    bake_result_free(&r);
}

/* The spot fall-off of DESIGN.md, written out here: I = peak exp(-ln2 (t/tb)^p) inside
 * the field, p = ln(ln10/ln2) / ln(tf/tb), tb and tf the half angles. */
static double spot_I(double peak, double beam, double field, double t)
{
    double tb = 0.5 * beam * M_PI / 180, tf = 0.5 * field * M_PI / 180;
    if (t > tf)
        return 0;
    double p = log(log(10.0) / log(2.0)) / log(tf / tb);
    return peak * exp(-log(2.0) * pow(t / tb, p));
}

/* A vertical performer grid facing a spot in a black room: each point's illuminance is
 * I(theta) cos(angle between the receiver normal and the way to the spot) / d^2, with
 * receivers turned horizontally towards `facing`. A second band faces `normal` (up x
 * (P1 - P0)). Bad [grid] sections are exit-2 input with their line. */
TEST(vertical_grid_facing_a_spot)
{
    char obj[2048];
    put("scene.mtl", "newmtl black\nKd 0 0 0\n");
    box_obj(obj, sizeof obj, 8, 6, 8, "black");
    put("stage.obj", obj);
    put("stage.ini", "[venue]\nmodel = stage.obj\n[luminaire FOH]\ntype = spot\n"
                     "position = 0.5, 4, 6\naim = 0, 1.5, 0\nintensity = 20000\nbeam = 30\n"
                     "field = 50\n"
                     "[grid faces]\nvertical = -2,0 2,0\nheight = 1..2\nfacing = 0, 1.7, 9\n"
                     "spacing = 0.5\n"
                     "[grid band]\nvertical = 2,0.5 -2,0.5\nheight = 1..2 absolute\n"
                     "facing = normal\nspacing = 1\n");
    bake_result r;
    if (bake("stage.ini", 0.5, 32, &r, NULL) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    CHECK_EQ_INT(r.v.ngrids, 2);
    CHECK_EQ_INT(r.v.grids[0].npoints, 8 * 2);
    CHECK_EQ_INT(r.v.grids[1].npoints, 4 * 1);
    double ax[3] = {-0.5, 1.5 - 4, -6}, al = sqrt(0.25 + 6.25 + 36);
    for (int k = 0; k < 3; k++)
        ax[k] /= al;
    double worst = 0;
    int lit = 0;
    for (uint32_t g = 0; g < 2; g++) {
        double e[16], ed[16], eb[16];
        grid_total(&r.v, g, e, ed, eb);
        for (uint32_t q = 0; q < r.v.grids[g].npoints; q++) {
            const float *p = &r.v.gp_pos[3 * (size_t)(r.v.grids[g].first + q)];
            double n[3];
            if (g == 0) { /* horizontal, towards (0, ., 9) */
                double nx = 0 - p[0], nz = 9 - p[2], l = sqrt(nx * nx + nz * nz);
                n[0] = nx / l, n[1] = 0, n[2] = nz / l;
            } else { /* up x (P1 - P0) = y x (-x) = +z */
                n[0] = 0, n[1] = 0, n[2] = 1;
            }
            for (int k = 0; k < 3; k++)
                CHECK_NEAR(r.v.gp_nrm[3 * (size_t)(r.v.grids[g].first + q) + (size_t)k], n[k], 1e-5);
            double v[3] = {0.5 - p[0], 4 - p[1], 6 - p[2]};
            double d = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            double t = acos(fmin(1.0, -(v[0] * ax[0] + v[1] * ax[1] + v[2] * ax[2]) / d));
            double c = (v[0] * n[0] + v[1] * n[1] + v[2] * n[2]) / d;
            double want = spot_I(20000, 30, 50, t) * fmax(c, 0) / (d * d);
            if (want > 1) {
                lit++;
                worst = fmax(worst, fabs(e[q] - want) / want);
            } else {
                CHECK(e[q] <= 1.0);
            }
        }
    }
    CHECK(lit >= 16);
    CHECK(worst <= 0.005);
    bake_result_free(&r);

}

/* Bad [grid] sections: LUX_EINVAL with the line of the offending key (or of the section,
 * for what only the whole section shows) and what is wrong. */
TEST(bad_grids_name_their_line)
{
    static const struct { const char *ini; int line; const char *msg; } bad[] = {
        {"plane = 0,0 0,2\nheight = 1\n", 8, "no area"},
        {"plane = 0,0 2,2\n", 7, "height = is required"},
        {"vertical = 0,0 2,0\nheight = 1\nfacing = normal\n", 7, "Z0..Z1"},
        {"vertical = 0,0 2,0\nheight = 2..1\n", 9, "above Z0"},
        {"surface = black\nspacing = -1\n", 9, "positive"},
        {"plane = 0,0 2,2\nheight = 1\nfacing = up\n", 10, "facing"},
        {"plane = 0,0 2,2\nheight = 1\ncolour = red\n", 10, "unknown key"},
        {"plane = 0,0 2,2\nsurface = black\n", 9, "only one of"},
        {"surface = nosuch\n", 7, "neither a material"},
        {"vertical = 0.5,0 1.5,0\nheight = 1..2\nfacing = 1, 5, 0\nspacing = 1\n", 7,
         "straight above"},
        {"[material black]\nreflectance = 0\n", 7, "without keys"},
        {"plane = 1,1 2,2\nheight = 1\n[grid g]\nplane = 1,1 2,2\nheight = 1\n", 10,
         "given twice"},
    };
    char obj[2048];
    put("scene.mtl", "newmtl black\nKd 0 0 0\n");
    box_obj(obj, sizeof obj, 8, 6, 8, "black");
    put("bad.obj", obj);
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char ini[512], path[600];
        snprintf(ini, sizeof ini, "[venue]\nmodel = bad.obj\n[luminaire L]\n"
                                  "type = isotropic\nposition = 0, 3, 0\nintensity = 10\n"
                                  "[grid g]\n%s", bad[k].ini);
        put("bad.ini", ini);
        snprintf(path, sizeof path, "%s/bad.ini", dir);
        bake_params bp;
        memset(&bp, 0, sizeof bp);
        bp.bounces = -2;
        bp.threads = 1;
        bake_result r;
        lux_diag d;
        memset(&d, 0, sizeof d);
        lux_status st = bake_venue(path, &bp, &r, &d);
        CHECK(st == LUX_EINVAL);
        CHECK_EQ_INT(d.line, bad[k].line);
        CHECK(strstr(d.msg, bad[k].msg) != NULL);
        CHECK(strstr(r.errfile, "bad.ini") != NULL);
        if (strstr(d.msg, bad[k].msg) == NULL)
            fprintf(stderr, "case %zu: '%s'\n", k, d.msg);
        bake_result_free(&r);
    }
}

int main(void)
{
    th_scratch(dir, sizeof dir, "grids");
    RUN(isotropic_over_black_work_plane);
    RUN(cie171_cube_floor_grid);
    RUN(vertical_grid_facing_a_spot);
    RUN(bad_grids_name_their_line);
    return TEST_DONE();
}
