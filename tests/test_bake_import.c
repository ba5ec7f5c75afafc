/* Model import and the placement it feeds: unit scaling, material and group names kept,
 * Kd clamped with a warning naming the material, venue.ini overrides, caches on every
 * reachable surface with areas that add up, and bakes that do not depend on threads. */
#include "harness.h"

#include <unistd.h>

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */
#include "../config/venue_ini.h"

static char dir[512];

static void put(const char *name, const char *text) { th_put(dir, name, text); }

static char warned[2048];
static void on_warn(void *ctx, const char *msg)
{
    (void)ctx;
    size_t n = strlen(warned);
    snprintf(warned + n, sizeof warned - n, "%s\n", msg);
}

/* A 400 x 400 cm floor (group floor, material white Kd 1) and a 100 x 200 cm panel
 * (group panel, material red) standing on it, in centimetres. */
static const char *OBJ =
    "mtllib s.mtl\n"
    "v -200 0 -200\nv 200 0 -200\nv 200 0 200\nv -200 0 200\n"
    "v 0 0 -50\nv 0 0 50\nv 0 200 50\nv 0 200 -50\n"
    "g floor\nusemtl white\nf 1 3 2\nf 1 4 3\n"
    "g panel\nusemtl red\nf 5 6 7\nf 5 7 8\n";

TEST(units_names_and_reflectance)
{
    warned[0] = '\0';
    put("s.mtl", "newmtl white\nKd 1 1 1\nnewmtl red\nKd 0.7 0.1 0.1\n");
    put("s.obj", OBJ);
    char p[1024];
    snprintf(p, sizeof p, "%s/s.obj", dir);
    bake_mesh m;
    lux_diag d;
    CHECK_EQ_INT(import_model(p, 0.01, &m, &d), LUX_OK);
    CHECK_EQ_INT(m.ntris, 4);
    CHECK_EQ_INT(m.nsurfaces, 2);
    int fl = -1, pa = -1;
    for (uint32_t s = 0; s < m.nsurfaces; s++) {
        if (strcmp(m.surfaces[s].group, "floor") == 0 && strcmp(m.surfaces[s].material, "white") == 0)
            fl = (int)s;
        if (strcmp(m.surfaces[s].group, "panel") == 0 && strcmp(m.surfaces[s].material, "red") == 0)
            pa = (int)s;
    }
    CHECK(fl >= 0 && pa >= 0);
    if (fl < 0 || pa < 0) {
        import_free(&m);
        return;
    }
    CHECK_NEAR(m.surfaces[fl].area, 16.0, 1e-4); /* cm -> m */
    CHECK_NEAR(m.surfaces[pa].area, 2.0, 1e-5);
    CHECK_NEAR(m.hi[1], 2.0, 1e-6);
    /* overrides by name; the model's white (Kd 1) is clamped with a warning */
    venue_cfg cfg;
    vcfg_material mats[2];
    venue_cfg_init(&cfg, mats, 2, NULL, 0, NULL, 0);
    bake_log log = {on_warn, NULL};
    CHECK_EQ_INT(import_materials(&m, &cfg, &log, &d), LUX_OK);
    CHECK_NEAR(m.surfaces[fl].rho[0], 0.99, 1e-6);
    CHECK(strstr(warned, "material white") != NULL && strstr(warned, "0.99") != NULL);
    CHECK(strstr(warned, "red") == NULL);
    cfg.nmats = 1;
    snprintf(mats[0].name, sizeof mats[0].name, "red");
    mats[0].rho[0] = 0.2f; mats[0].rho[1] = 0.3f; mats[0].rho[2] = 0.4f;
    CHECK_EQ_INT(import_materials(&m, &cfg, &log, &d), LUX_OK);
    CHECK_NEAR(m.surfaces[pa].rho[2], 0.4, 1e-6);
    snprintf(mats[0].name, sizeof mats[0].name, "blue");
    mats[0].line = 9;
    CHECK_EQ_INT(import_materials(&m, &cfg, &log, &d), LUX_EINVAL);
    CHECK_EQ_INT(d.line, 9);
    import_free(&m);
}

/* Caches cover both sides of the panel (both lit) and the top of the floor only; cache
 * areas add up to the lit area; the symmetric distance keeps caches apart. */
TEST(placement_covers_reachable_sides)
{
    put("s.mtl", "newmtl white\nKd 0.5 0.5 0.5\nnewmtl red\nKd 0.5 0.5 0.5\n");
    put("s.obj", OBJ);
    put("p.ini", "[venue]\nmodel = s.obj\nunit = cm\n[bake]\nbounces = 0\n"
                 "[luminaire a]\ntype = isotropic\nposition = 1, 1, 0\nintensity = 10\n"
                 "[luminaire b]\ntype = isotropic\nposition = -1, 1, 0\nintensity = 10\n");
    char p[1024];
    snprintf(p, sizeof p, "%s/p.ini", dir);
    bake_params bp;
    memset(&bp, 0, sizeof bp);
    bp.spacing = 0.3;
    bp.bounces = -2;
    bp.threads = 2;
    bake_result r;
    lux_diag d;
    CHECK_EQ_INT(bake_venue(p, &bp, &r, &d), LUX_OK);
    double a_floor_up = 0, a_floor_down = 0, a_px = 0, a_mx = 0;
    double mind = INFINITY;
    for (uint32_t i = 0; i < r.cs.n; i++) {
        const lux_cache *c = &r.cs.c[i];
        if (c->n[1] > 0.99f) a_floor_up += r.cs.area[i];
        if (c->n[1] < -0.99f) a_floor_down += r.cs.area[i];
        if (c->n[0] > 0.99f) a_px += r.cs.area[i];
        if (c->n[0] < -0.99f) a_mx += r.cs.area[i];
        for (uint32_t j = 0; j < i; j++)
            if (c->surface == r.cs.c[j].surface)
                mind = fmin(mind, cache_sym_dist(c->p, c->n, r.cs.c[j].p, r.cs.c[j].n));
    }
    /* candidates stand for 20 m^2 / ceil(8 * 20 / 0.3^2) each, so sides split the total
     * to within about one candidate's area (0.011 m^2) */
    const double tol = 2.0 * 20.0 / ceil(8.0 * 20.0 / 0.09);
    CHECK_NEAR(a_floor_up, 16.0, tol);
    CHECK_NEAR(a_floor_down, 0.0, 0); /* nothing below the floor: no light reaches it */
    CHECK_NEAR(a_px, 2.0, tol);
    CHECK_NEAR(a_mx, 2.0, tol);
    CHECK_NEAR(a_floor_up + a_px + a_mx, 20.0, 1e-3);
    CHECK(mind >= 0.3 - 1e-6);
    CHECK(r.cs.n > 16.0 / (0.3 * 0.3) * 0.3); /* dense enough: well over a third packed */
    bake_result_free(&r);
}

/* The same seed gives bit-identical S with one thread or two. */
TEST(threads_do_not_change_results)
{
    put("s.mtl", "newmtl white\nKd 0.6 0.6 0.6\nnewmtl red\nKd 0.7 0.1 0.1\n");
    put("s.obj", OBJ);
    put("t.ini", "[venue]\nmodel = s.obj\nunit = cm\n"
                 "[luminaire a]\ntype = spot\nposition = 1, 1.5, 0\naim = 0, 1, 0\n"
                 "intensity = 100\nbeam = 60\n");
    char p[1024];
    snprintf(p, sizeof p, "%s/t.ini", dir);
    bake_result r1, r2;
    lux_diag d;
    bake_params bp;
    memset(&bp, 0, sizeof bp);
    bp.spacing = 0.4;
    bp.rays = 64;
    bp.bounces = -1;
    bp.seed = 5;
    bp.threads = 1;
    CHECK_EQ_INT(bake_venue(p, &bp, &r1, &d), LUX_OK);
    bp.threads = 2;
    CHECK_EQ_INT(bake_venue(p, &bp, &r2, &d), LUX_OK);
    CHECK_EQ_INT(r1.v.ncaches, r2.v.ncaches);
    CHECK_EQ_INT(r1.v.nchannels, 3);
    if (r1.v.ncaches == r2.v.ncaches)
        CHECK(memcmp(r1.v.S, r2.v.S, (size_t)3 * r1.v.ncaches * sizeof(float)) == 0);
    CHECK(r1.v.bake.bounces >= 1);
    bake_result_free(&r1);
    bake_result_free(&r2);
}

/* Other formats arrive through the same importer: an ASCII STL cube (no materials: the
 * importer's default one, named by assimp's AI_DEFAULT_MATERIAL_NAME). */
TEST(stl_cube)
{
    static const float v[8][3] = {{-2, 0, -2}, {2, 0, -2}, {2, 0, 2}, {-2, 0, 2},
                                  {-2, 4, -2}, {2, 4, -2}, {2, 4, 2}, {-2, 4, 2}};
    static const int f[12][3] = {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}, {4, 7, 6}, {0, 4, 5}, {0, 5, 1},
                                 {1, 5, 6}, {1, 6, 2}, {2, 6, 7}, {2, 7, 3}, {3, 7, 4}, {3, 4, 0}};
    char text[8192];
    size_t n = (size_t)snprintf(text, sizeof text, "solid box\n");
    for (int t = 0; t < 12; t++) {
        n += (size_t)snprintf(text + n, sizeof text - n, "facet normal 0 0 0\nouter loop\n");
        for (int k = 0; k < 3; k++)
            n += (size_t)snprintf(text + n, sizeof text - n, "vertex %g %g %g\n",
                                  (double)v[f[t][k]][0], (double)v[f[t][k]][1],
                                  (double)v[f[t][k]][2]);
        n += (size_t)snprintf(text + n, sizeof text - n, "endloop\nendfacet\n");
    }
    snprintf(text + n, sizeof text - n, "endsolid box\n");
    put("box.stl", text);
    char p[1024];
    snprintf(p, sizeof p, "%s/box.stl", dir);
    bake_mesh m;
    lux_diag d;
    CHECK_EQ_INT(import_model(p, 1.0, &m, &d), LUX_OK);
    CHECK_EQ_INT(m.ntris, 12);
    CHECK_EQ_INT(m.nverts >= 8, 1);
    double area = 0;
    for (uint32_t s = 0; s < m.nsurfaces; s++)
        area += m.surfaces[s].area;
    CHECK_NEAR(area, 96.0, 1e-4);
    CHECK(m.nsurfaces == 1 && strcmp(m.surfaces[0].material, "DefaultMaterial") == 0);
    import_free(&m);
}

int main(void)
{
    const char *t = getenv("LUX_TMP");
    snprintf(dir, sizeof dir, "%s/bimpXXXXXX", t ? t : "/tmp");
    if (mkdtemp(dir) == NULL)
        snprintf(dir, sizeof dir, "/tmp");
    RUN(units_names_and_reflectance);
    RUN(placement_covers_reachable_sides);
    RUN(threads_do_not_change_results);
    RUN(stl_cube);
    return TEST_DONE();
}
