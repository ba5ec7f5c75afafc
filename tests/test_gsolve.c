/* core/gsolve and the grid targets of config/targets, on a venue built in memory
 * (tests/venue_fixture.h) with calculation grids whose rows are closed-form photometry:
 * G_direct = I cos(theta) / d^2 at each point, G_bounced a tenth of it. Every figure is
 * checked against the closed form recomputed here (not the venue's arrays), the
 * unconstrained solve against core/nnls (a second solver), and the constrained optimum
 * against its KKT conditions: the gradient must be a non-negative combination of the
 * active constraints' normals (found by core/nnls on those normals). */
#include "harness.h"

#include "../config/targets.h"
#include "../core/engine.h"
#include "../core/gsolve.h"
#include "../core/lpv.h"
#include "../core/nnls.h"
#include "venue_fixture.h"

#define NLUM 8
#define GW 5                       /* the work plane: GW x GW points */
#define NGP (GW * GW + 1)          /* plus one point "spot" */
#define IDX(j, ld, i) ((size_t)(j) * (size_t)(ld) + (size_t)(i)) /* column-major */
#define BOUNCE 0.1                 /* G_bounced = BOUNCE * G_direct */

static fx_venue F;
static lux_grid grids[2];
static float gp_pos[3 * NGP], gp_nrm[3 * NGP];
static float *Gd, *Gb;
static unsigned char block[16 << 20];
static lux_arena arena;
static tgt_set T;
static gsolve GS;
static nnls_workspace *NW;
static double A[3 * FX_MAX_CACHES * NLUM], b[3 * FX_MAX_CACHES], w[3 * FX_MAX_CACHES];
static double u[NLUM], x[NLUM], x2[NLUM];
static int M;

/* Closed-form photometric illuminance at grid point i, lux per unit level of luminaire j. */
static double g_closed(int i, int j)
{
    lux_cache c;
    memset(&c, 0, sizeof c);
    for (int k = 0; k < 3; k++)
        c.p[k] = gp_pos[3 * i + k], c.n[k] = gp_nrm[3 * i + k];
    return (1 + BOUNCE) * fx_direct(&F.lum[j], &c); /* colours have luminance 1 */
}

static double e_closed(int i, const double *lv)
{
    double e = 0;
    for (int j = 0; j < NLUM; j++)
        e += g_closed(i, j) * lv[j];
    return e;
}

static int setup(uint32_t ch)
{
    fx_free(&F); /* the previous test's S */
    fx_build(&F, 8, NLUM, ch);
    lux_venue *v = &F.v;
    /* "work": a plane 0.75 m above the floor; "spot": one point in the corner */
    for (int a = 0; a < GW; a++)
        for (int c = 0; c < GW; c++) {
            int i = a * GW + c;
            gp_pos[3 * i] = 0.4f + 0.8f * (float)a;
            gp_pos[3 * i + 1] = 0.4f + 0.8f * (float)c;
            gp_pos[3 * i + 2] = 0.75f;
            gp_nrm[3 * i] = gp_nrm[3 * i + 1] = 0, gp_nrm[3 * i + 2] = 1;
        }
    gp_pos[3 * (NGP - 1)] = 0.1f, gp_pos[3 * (NGP - 1) + 1] = 0.1f, gp_pos[3 * (NGP - 1) + 2] = 0;
    gp_nrm[3 * (NGP - 1) + 2] = 1;
    memset(grids, 0, sizeof grids);
    snprintf(grids[0].name, LUX_NAME_MAX, "work");
    grids[0].npoints = GW * GW;
    grids[0].spacing = 0.8f;
    snprintf(grids[1].name, LUX_NAME_MAX, "spot");
    grids[1].kind = LUX_GRID_SURFACE;
    grids[1].first = GW * GW;
    grids[1].npoints = 1;
    grids[1].spacing = 1;
    size_t mg = (size_t)ch * NGP;
    free(Gd), free(Gb);
    Gd = calloc(mg * NLUM, sizeof(float));
    Gb = calloc(mg * NLUM, sizeof(float));
    for (int j = 0; j < NLUM; j++)
        for (uint32_t k = 0; k < ch; k++)
            for (int i = 0; i < NGP; i++) {
                lux_cache c;
                memset(&c, 0, sizeof c);
                for (int q = 0; q < 3; q++)
                    c.p[q] = gp_pos[3 * i + q], c.n[q] = gp_nrm[3 * i + q];
                double e = fx_direct(&F.lum[j], &c) * (ch == 3 ? (double)F.lum[j].color[k] : 1);
                Gd[(size_t)j * mg + k * NGP + (size_t)i] = (float)e;
                Gb[(size_t)j * mg + k * NGP + (size_t)i] = (float)(BOUNCE * e);
            }
    v->ngrids = 2, v->grids = grids, v->ngpoints = NGP;
    v->gp_pos = gp_pos, v->gp_nrm = gp_nrm, v->G_direct = Gd, v->G_bounced = Gb;
    arena_init(&arena, block, sizeof block, 0);
    M = (int)(ch * v->ncaches);
    for (size_t i = 0; i < (size_t)M * NLUM; i++)
        A[i] = (double)F.S[i];
    for (int j = 0; j < NLUM; j++)
        u[j] = 1;
    if (tgt_set_init(&T, &arena, v->ncaches, ch) != LUX_OK ||
        gsolve_init(&GS, &arena, v) != LUX_OK ||
        nnls_workspace_init(&NW, &arena, M + (int)mg, NLUM) != LUX_OK)
        return 0;
    return 1;
}

static lux_status parse(const char *text, lux_diag *d)
{
    cfg_targets_result res;
    memset(d, 0, sizeof *d);
    return cfg_targets_parse(text, &F.v, &T, &res, NULL, d);
}

static lux_status run(double mu, gsolve_result *r)
{
    tgt_build_rows(&T, NULL, NULL, b, w);
    return gsolve_run(&GS, &F.v, &T, A, M, b, w, u, mu, x, r);
}

/* The caches-only solve by core/nnls (no grid rows, no constraints). */
static void nnls_unconstrained(double mu, double *out)
{
    tgt_build_rows(&T, NULL, NULL, b, w);
    nnls_problem p = {M, NLUM, A, M, b, w, u, mu};
    nnls_solve(NW, &p, NULL, out, NULL);
}

static double darkest(const double *lv, int *where)
{
    double e = INFINITY;
    for (int i = 0; i < GW * GW; i++)
        if (e_closed(i, lv) < e) {
            e = e_closed(i, lv);
            if (where)
                *where = i;
        }
    return e;
}

static double floor_text_level(double level, char *buf, size_t cap, const char *extra)
{
    snprintf(buf, cap, "[target floor]\nsurface = floor\nilluminance = %.9g\n%s", level, extra);
    return level;
}

/* KKT of the constrained problem with the work plane's min (closed form rows): the
 * gradient of F at x is a non-negative combination of the active constraints' normals
 * (points at the min, levels at 0 or 1). Returns ||grad - N l|| / ||grad||. */
static double kkt_min(double mu, double emin)
{
    double g[NLUM], N[NLUM * (GW * GW + 2 * NLUM)], lam[GW * GW + 2 * NLUM], gn = 0;
    for (int j = 0; j < NLUM; j++) {
        long double s = 2.0L * mu * x[j];
        for (int i = 0; i < M; i++) {
            long double r = -(long double)b[i];
            for (int k = 0; k < NLUM; k++)
                r += (long double)A[IDX(k, M, i)] * x[k];
            s += 2.0L * w[i] * w[i] * A[IDX(j, M, i)] * r;
        }
        g[j] = (double)s;
        gn += g[j] * g[j];
    }
    int na = 0;
    for (int i = 0; i < GW * GW; i++)
        if (e_closed(i, x) <= emin * (1 + 1e-7)) {
            for (int j = 0; j < NLUM; j++)
                N[IDX(na, NLUM, j)] = g_closed(i, j);
            na++;
        }
    for (int j = 0; j < NLUM; j++) {
        if (x[j] <= 1e-12 || x[j] >= 1 - 1e-12) {
            for (int k = 0; k < NLUM; k++)
                N[IDX(na, NLUM, k)] = k == j ? (x[j] <= 1e-12 ? 1.0 : -1.0) : 0.0;
            na++;
        }
    }
    if (na == 0)
        return sqrt(gn) / (sqrt(gn) + 1e-300);
    nnls_problem p = {NLUM, na, N, NLUM, g, NULL, NULL, 0};
    nnls_result nr;
    static unsigned char blk2[4 << 20];
    lux_arena a2;
    arena_init(&a2, blk2, sizeof blk2, 0);
    nnls_workspace *w2;
    if (nnls_workspace_init(&w2, &a2, NLUM, GW * GW + 2 * NLUM) != LUX_OK)
        return INFINITY;
    nnls_solve(w2, &p, NULL, lam, &nr);
    return nr.residual_norm / sqrt(gn);
}

/* The room of the issue: the caches-only solve leaves the darkest work-plane point at
 * 250 lx; min = 300 must bind there, and the look is the constrained optimum. */
TEST(min_300_binds)
{
    if (!setup(1))
        FAIL("arena");
    char text[512];
    lux_diag d;
    double level = 100;
    for (int it = 0; it < 8; it++) { /* scale the floor target until the darkest is 250 */
        floor_text_level(level, text, sizeof text, "");
        CHECK(parse(text, &d) == LUX_OK);
        nnls_unconstrained(0, x2);
        level *= 250 / darkest(x2, NULL);
    }
    floor_text_level(level, text, sizeof text, "");
    parse(text, &d);
    nnls_unconstrained(0, x2);
    CHECK_NEAR(darkest(x2, NULL), 250, 0.01);
    /* the same targets through the grid solve with a level-free grid target: equal */
    floor_text_level(level, text, sizeof text, "[target work]\ngrid = work\nmin = 100\n");
    CHECK(parse(text, &d) == LUX_OK);
    gsolve_result r;
    CHECK(run(0, &r) == LUX_OK); /* min 100 holds anyway: the caches-only optimum */
    for (int j = 0; j < NLUM; j++)
        CHECK_NEAR(x[j], x2[j], 1e-7);
    CHECK_EQ_INT(r.nconstraints, GW * GW);
    /* min = 300 */
    floor_text_level(level, text, sizeof text, "[target work]\ngrid = work\nmin = 300\n");
    CHECK(parse(text, &d) == LUX_OK);
    CHECK(run(0, &r) == LUX_OK);
    CHECK(r.lsi.feasible == 1);
    CHECK_NEAR(darkest(x, NULL), 300, 1e-5);
    for (int i = 0; i < GW * GW; i++)
        CHECK(e_closed(i, x) >= 300 * (1 - 1e-8));
    double k = kkt_min(0, 300);
    CHECK(k <= 1e-7);
    /* costs fit to the floor: the objective is no lower than without the constraint */
    tgt_build_rows(&T, NULL, NULL, b, w);
    double f1 = 0, f0 = 0;
    for (int i = 0; i < M; i++) {
        double e1 = -b[i], e0 = -b[i];
        for (int j = 0; j < NLUM; j++)
            e1 += A[IDX(j, M, i)] * x[j], e0 += A[IDX(j, M, i)] * x2[j];
        f1 += w[i] * w[i] * e1 * e1, f0 += w[i] * w[i] * e0 * e0;
    }
    CHECK(f1 >= f0 * (1 - 1e-12));
    CHECK_REL(r.lsi.objective, f1, 1e-9);
    /* and with mu > 0 */
    CHECK(run(0.5, &r) == LUX_OK);
    CHECK_NEAR(darkest(x, NULL), 300, 1e-5);
    CHECK(kkt_min(0.5, 300) <= 1e-7);
    gsolve_miss ms[4];
    double worst;
    CHECK_EQ_INT(gsolve_misses(&GS, &F.v, x, 1e-6, ms, 4, &worst), 0);
}

TEST(max_binds)
{
    if (!setup(1))
        FAIL("arena");
    char text[512];
    lux_diag d;
    floor_text_level(300, text, sizeof text, "");
    CHECK(parse(text, &d) == LUX_OK);
    nnls_unconstrained(0, x2);
    double emax = 0;
    for (int i = 0; i < GW * GW; i++)
        emax = fmax(emax, e_closed(i, x2));
    double cap = 0.8 * emax;
    char extra[128];
    snprintf(extra, sizeof extra, "[target work]\ngrid = work\nmax = %.9g\n", cap);
    floor_text_level(300, text, sizeof text, extra);
    CHECK(parse(text, &d) == LUX_OK);
    gsolve_result r;
    CHECK(run(0, &r) == LUX_OK);
    double e1 = 0;
    for (int i = 0; i < GW * GW; i++)
        e1 = fmax(e1, e_closed(i, x));
    CHECK_NEAR(e1, cap, 1e-6 * cap);
}

TEST(uniformity_binds)
{
    if (!setup(1))
        FAIL("arena");
    char text[512];
    lux_diag d;
    /* light only the stage half: the work plane is uneven */
    snprintf(text, sizeof text, "[target s]\nsurface = stage_floor\nilluminance = 400\n");
    CHECK(parse(text, &d) == LUX_OK);
    nnls_unconstrained(0, x2);
    double mean = 0;
    for (int i = 0; i < GW * GW; i++)
        mean += e_closed(i, x2) / (GW * GW);
    double u0 = darkest(x2, NULL) / mean;
    CHECK(u0 < 0.8);
    snprintf(text, sizeof text, "[target s]\nsurface = stage_floor\nilluminance = 400\n"
                                "[target even]\ngrid = work\nuniformity = 0.8\n");
    CHECK(parse(text, &d) == LUX_OK);
    gsolve_result r;
    CHECK(run(0, &r) == LUX_OK);
    mean = 0;
    for (int i = 0; i < GW * GW; i++)
        mean += e_closed(i, x) / (GW * GW);
    CHECK_NEAR(darkest(x, NULL) / mean, 0.8, 1e-7);
}

/* One point that no look can bring to 1e6 lx: the least miss is every luminaire at full,
 * E = sum_j g_j (closed form), reported as one missed constraint of target "dark". */
TEST(infeasible_reports_least_miss)
{
    if (!setup(1))
        FAIL("arena");
    lux_diag d;
    CHECK(parse("[target floor]\nsurface = floor\nilluminance = 50\n"
                "[target dark]\ngrid = spot\nmin = 1000000\n", &d) == LUX_OK);
    gsolve_result r;
    CHECK(run(0, &r) == LUX_EINFEAS);
    double full[NLUM];
    for (int j = 0; j < NLUM; j++)
        full[j] = 1;
    double ef = e_closed(NGP - 1, full);
    CHECK_NEAR(e_closed(NGP - 1, x), ef, 1e-9 * 1e6); /* only x = 1 gives ef */
    CHECK_NEAR(r.lsi.max_miss, 1e6 - ef, 1e-9 * 1e6);
    gsolve_miss ms[4];
    double worst;
    CHECK_EQ_INT(gsolve_misses(&GS, &F.v, x, 1e-3, ms, 4, &worst), 1);
    CHECK_EQ_INT(ms[0].req, 0); /* the first (only) grid target */
    CHECK_EQ_INT(ms[0].point, 0);
    CHECK_EQ_INT(ms[0].kind, GS_MIN);
    CHECK_NEAR(ms[0].got, ef, 1e-9 * 1e6);
    CHECK_NEAR(ms[0].miss_lux, 1e6 - ef, 1e-9 * 1e6);
    CHECK(strcmp(T.grid[ms[0].req].name, "dark") == 0);
}

/* min and max that cannot both hold on the work plane: the uniform relaxation t* splits
 * the gap, so the worst miss of min and of max are equal. */
TEST(infeasible_min_and_max)
{
    if (!setup(1))
        FAIL("arena");
    lux_diag d;
    CHECK(parse("[target floor]\nsurface = floor\nilluminance = 200\n"
                "[target lo]\ngrid = work\nmin = 400\n"
                "[target hi]\ngrid = work\nmax = 300\n", &d) == LUX_OK);
    gsolve_result r;
    CHECK(run(0, &r) == LUX_EINFEAS);
    double lo = INFINITY, hi = 0;
    for (int i = 0; i < GW * GW; i++) {
        lo = fmin(lo, e_closed(i, x));
        hi = fmax(hi, e_closed(i, x));
    }
    CHECK_NEAR(400 - lo, r.lsi.relax, 1e-4);
    CHECK(hi - 300 <= r.lsi.relax + 1e-4);
    CHECK(r.lsi.relax >= 50 - 1e-4); /* 400 - 300 cannot be split in less than 50 each */
}

TEST(three_channels_photometric)
{
    if (!setup(3))
        FAIL("arena");
    lux_diag d;
    CHECK(parse("[target floor]\nsurface = floor\nilluminance = 150\n"
                "[target work]\ngrid = work\nmin = 280\n", &d) == LUX_OK);
    gsolve_result r;
    CHECK(run(0, &r) == LUX_OK);
    CHECK_NEAR(darkest(x, NULL), 280, 1e-5);
    double e[NGP];
    gsolve_light(&GS, x, e);
    for (int i = 0; i < NGP; i++)
        CHECK_NEAR(e[i], e_closed(i, x), 1e-4 * (1 + e[i]));
}

/* A level on the grid: the same least squares as core/nnls on the rows stacked here. */
TEST(level_target_is_least_squares)
{
    if (!setup(1))
        FAIL("arena");
    lux_diag d;
    CHECK(parse("[target floor]\nsurface = floor\nilluminance = 120\nimportance = 0.5\n"
                "[target work]\ngrid = work\nilluminance = 260\nimportance = 2\n", &d) == LUX_OK);
    gsolve_result r;
    CHECK(run(0.01, &r) == LUX_OK);
    CHECK_EQ_INT(r.ngrid_rows, GW * GW);
    static double As[(FX_MAX_CACHES + NGP) * NLUM], bs[FX_MAX_CACHES + NGP],
        ws[FX_MAX_CACHES + NGP];
    int ms = M + GW * GW;
    tgt_build_rows(&T, NULL, NULL, b, w);
    for (int j = 0; j < NLUM; j++) {
        for (int i = 0; i < M; i++)
            As[IDX(j, ms, i)] = A[IDX(j, M, i)];
        for (int i = 0; i < GW * GW; i++)
            As[IDX(j, ms, M + i)] = g_closed(i, j);
    }
    for (int i = 0; i < M; i++)
        bs[i] = b[i], ws[i] = w[i];
    for (int i = 0; i < GW * GW; i++)
        bs[M + i] = 260, ws[M + i] = 2;
    nnls_problem p = {ms, NLUM, As, ms, bs, ws, u, 0.01};
    CHECK(nnls_solve(NW, &p, NULL, x2, NULL) == LUX_OK);
    for (int j = 0; j < NLUM; j++)
        CHECK_NEAR(x[j], x2[j], 1e-5); /* float G rows against the closed form */
}

static void bad(const char *text, int line, const char *what)
{
    lux_diag d;
    lux_status s = parse(text, &d);
    CHECK(s != LUX_OK);
    CHECK_EQ_INT(d.line, line);
    if (strstr(d.msg, what) == NULL) {
        th_failed_checks++;
        fprintf(stderr, "%s: message '%s' lacks '%s'\n", th_name, d.msg, what);
    }
}

TEST(parse_grid_targets)
{
    if (!setup(1))
        FAIL("arena");
    lux_diag d;
    CHECK(parse("[target a]\ngrid = work\nmin = 300\nmax = 500\nuniformity = 0.6\n"
                "[target b]\ngrid = spot\nilluminance = 80\nimportance = 3\n", &d) == LUX_OK);
    CHECK_EQ_INT(T.ngrid, 2);
    CHECK_EQ_INT(T.npainted, 0);
    CHECK(T.grid[0].has_min && T.grid[0].min == 300 && T.grid[0].has_max &&
          T.grid[0].max == 500 && T.grid[0].has_uniformity && T.grid[0].uniformity == 0.6 &&
          !T.grid[0].has_level && T.grid[0].grid == 0);
    CHECK(T.grid[1].has_level && T.grid[1].level == 80 && T.grid[1].importance == 3 &&
          T.grid[1].grid == 1);
    bad("[target a]\ngrid = nowhere\nmin = 3\n", 2, "unknown grid 'nowhere'");
    bad("[target a]\ngrid = work\nmin = 500\nmax = 300\n", 1, "above max");
    bad("[target a]\ngrid = work\nluminance = 30\n", 3, "illuminance");
    bad("[target a]\nsurface = floor\ngrid = work\nmin = 3\n", 1, "not both");
    bad("[target a]\nsurface = floor\nmin = 3\n", 1, "grid = NAME");
    bad("[target a]\ngrid = work\nuniformity = 1.5\n", 3, "(0, 1]");
    bad("[target a]\ngrid = work\nmin = -1\n", 3, "lux");
    bad("[target a]\ngrid = work\nimportance = 2\n", 1, "needs illuminance");
    bad("[target a]\ngrid = work\ncolor = 1, 0, 0\nmin = 3\n", 1, "photometric");
}

TEST(bytes_cover_init)
{
    if (!setup(3))
        FAIL("arena");
    size_t need = gsolve_bytes(3, NGP, NLUM);
    lux_arena a;
    static unsigned char blk[8 << 20];
    arena_init(&a, blk, sizeof blk, 0);
    gsolve g;
    CHECK(gsolve_init(&g, &a, &F.v) == LUX_OK);
    CHECK(a.used <= need);
    CHECK(gsolve_bytes(1, 0, NLUM) == 0);
    for (long k = 0; k < 40; k++) { /* every allocation's failure is reported */
        arena_init(&a, blk, sizeof blk, 0);
        arena_fail_at(&a, k);
        lux_status s = gsolve_init(&g, &a, &F.v);
        if (s == LUX_OK)
            break;
        CHECK(s == LUX_ENOMEM);
    }
}

/* The same through the runtime: the venue (grids included) written to a .lpv, loaded by
 * engine_start (the grid solve sized from the header, inside the budget), solved by
 * engine_solve: the quantised look's darkest desk point within its quantisation of 300,
 * the infeasible case LUX_EINFEAS with every level filled. */
TEST(engine_solve_with_grid_targets)
{
    if (!setup(1))
        FAIL("arena");
    const char *path = fx_tmp("gs.lpv");
    lux_diag d;
    memset(&d, 0, sizeof d);
    lpv_write_opts wo = {0, 24, 3};
    CHECK(lpv_write(path, &F.v, &wo, NULL, &d) == LUX_OK);
    lux_engine e;
    engine_opts o = {.fail_at = -1};
    CHECK(engine_start(&e, path, &o, &d) == LUX_OK);
    CHECK(e.has_grid == 1);
    CHECK(e.need.grid == gsolve_bytes(1, NGP, NLUM) && e.need.grid > 0);
    cfg_targets_result tr;
    CHECK(cfg_targets_parse("[target floor]\nsurface = floor\nilluminance = 150\n"
                            "[target desk]\ngrid = work\nmin = 300\n",
                            &e.venue, &e.targets, &tr, NULL, &d) == LUX_OK);
    engine_result r;
    CHECK(engine_solve(&e, 0, 0, 0, 0, &r) == LUX_OK);
    CHECK(r.constrained == 1 && isnan(r.nn.kkt_max));
    CHECK_EQ_INT(r.gs.nconstraints, GW * GW);
    CHECK_NEAR(darkest(e.x, NULL), 300, 1e-3); /* S stored at 24 bits: ~1e-7 relative */
    CHECK(fabs(darkest(e.xq, NULL) - 300) <= 300 * 1e-3);
    CHECK(cfg_targets_parse("[target floor]\nsurface = floor\nilluminance = 150\n"
                            "[target desk]\ngrid = spot\nmin = 1e6\n",
                            &e.venue, &e.targets, &tr, NULL, &d) == LUX_OK);
    CHECK(engine_solve(&e, 0, 0, 0, 0, &r) == LUX_EINFEAS);
    for (int j = 0; j < NLUM; j++)
        CHECK_NEAR(e.xq[j], 1, 1e-9);
    CHECK(r.gs.lsi.max_miss > 1e6 - 1000);
    /* the grid solve counts in the budget: just below the need is refused up front */
    engine_opts tight = {.fail_at = -1, .budget = e.need.total - 1};
    uint64_t grid = e.need.grid;
    engine_stop(&e);
    CHECK(engine_start(&e, path, &tight, &d) == LUX_EBUDGET);
    CHECK(strstr(d.msg, "needs") != NULL);
    CHECK(grid > 0);
    remove(path);
}

int main(void)
{
    RUN(min_300_binds);
    RUN(max_binds);
    RUN(uniformity_binds);
    RUN(infeasible_reports_least_miss);
    RUN(infeasible_min_and_max);
    RUN(three_channels_photometric);
    RUN(level_target_is_least_squares);
    RUN(parse_grid_targets);
    RUN(bytes_cover_init);
    RUN(engine_solve_with_grid_targets);
    fx_free(&F);
    free(Gd), free(Gb);
    return TEST_DONE();
}
