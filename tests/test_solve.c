/* The solve, end to end through the real file and start-up path: a venue written with
 * lpv_write (closed-form S), loaded by engine_start, targets read from TARGETS.ini text.
 * Truths: a known look is recovered from the light it gives (round trip); optimality by
 * the KKT conditions of the stacked system [W A; sqrt(mu) I]; the objective at the
 * optimum is no worse than at a known feasible point; monotonicity in importance and mu
 * (both follow from comparing the optimality of two solutions); the importance history
 * against an explicit importance; quantisation against the register grid.
 * `test_solve --fixture DIR` writes the venues and targets tests/it_solve.sh uses. */
#include "harness.h"
#include "venue_fixture.h"
#include "../config/targets.h"
#include "../core/engine.h"
#include "../core/lpv.h"

#define NLUM 6
static const double XSTAR[NLUM] = {0.3, 0.0, 1.0, 0.55, 0.8, 0.12};

static fx_venue F;
static lux_engine E;

static const char *write_venue(const char *path, uint32_t ch, uint64_t budget)
{
    fx_free(&F);
    fx_build(&F, 8, NLUM, ch);
    F.v.memory_budget = budget;
    lpv_write_opts o = {0, 24, 3};
    lux_diag d;
    memset(&d, 0, sizeof d);
    if (lpv_write(path, &F.v, &o, NULL, &d) != LUX_OK)
        fprintf(stderr, "lpv_write %s: %s\n", path, d.msg);
    return path;
}

static int start(uint32_t ch)
{
    const char *p = write_venue(fx_tmp(ch == 3 ? "s3.lpv" : "s1.lpv"), ch, 0);
    lux_diag d;
    memset(&d, 0, sizeof d);
    engine_opts o = {.fail_at = -1};
    if (engine_start(&E, p, &o, &d) != LUX_OK) {
        fprintf(stderr, "engine_start: %s\n", d.msg);
        return 0;
    }
    return 1;
}

/* Targets text into the engine's own buffer, parsed for its venue. */
static lux_status targets(const char *text)
{
    lux_diag d;
    memset(&d, 0, sizeof d);
    cfg_targets_result r;
    snprintf(E.text, E.text_cap, "%s", text);
    lux_status s = cfg_targets_parse(E.text, &E.venue, &E.targets, &r, NULL, &d);
    if (s != LUX_OK)
        fprintf(stderr, "targets: line %d: %s\n", d.line, d.msg);
    return s;
}

/* "[caches]" lines giving the light of levels x on caches of the selected surfaces
 * (mask bit s set; all surfaces when mask is 0). */
static char *caches_text(const double *x, unsigned mask, double importance)
{
    static char buf[1 << 16];
    static double e[4096];
    engine_light(&E, x, e);
    size_t n = (size_t)snprintf(buf, sizeof buf, "[caches]\n");
    for (uint32_t c = 0; c < E.venue.ncaches; c++)
        if (mask == 0 || (mask >> E.venue.caches[c].surface & 1u))
            n += (size_t)snprintf(buf + n, sizeof buf - n, "%u = %.17g, %g\n", c, e[c],
                                  importance);
    return buf;
}

/* Worst violation of the KKT conditions of min ||W(Ax-b)||^2 + mu||x||^2, 0 <= x <= 1,
 * relative to the gradient's scale: g = A'W^2(Ax-b) + mu x must be >= 0 at 0, <= 0 at 1,
 * and 0 between. */
static double kkt_violation(double mu)
{
    static double r[4096];
    size_t m = (size_t)E.m;
    engine_light(&E, E.x, r);
    double scale = 0;
    for (size_t i = 0; i < m; i++)
        r[i] = E.w[i] * E.w[i] * (r[i] - E.b[i]);
    double worst = 0;
    for (int j = 0; j < E.n; j++) {
        double g = mu * E.x[j], mag = fabs(mu * E.x[j]);
        for (size_t i = 0; i < m; i++) {
            g += E.A[(size_t)j * m + i] * r[i];
            mag += fabs(E.A[(size_t)j * m + i] * r[i]);
        }
        double v = E.x[j] <= 0 ? fmax(0, -g) : E.x[j] >= 1 ? fmax(0, g) : fabs(g);
        scale = fmax(scale, mag);
        worst = fmax(worst, v);
    }
    return scale > 0 ? worst / scale : worst;
}

/* rms miss (lux) over rows of caches on surface s, of the light in E.light */
static double surface_rms(uint32_t s)
{
    double sum = 0;
    int n = 0;
    for (uint32_t k = 0; k < E.venue.nchannels; k++)
        for (uint32_t c = 0; c < E.venue.ncaches; c++)
            if (E.venue.caches[c].surface == s) {
                size_t i = (size_t)k * E.venue.ncaches + c;
                double dl = 0;
                for (int j = 0; j < E.n; j++)
                    dl += E.A[(size_t)j * (size_t)E.m + i] * E.x[j];
                sum += (dl - E.b[i]) * (dl - E.b[i]);
                n++;
            }
    return sqrt(sum / n);
}

TEST(round_trip_recovers_the_look)
{
    if (!start(1)) {
        CHECK(0);
        return;
    }
    CHECK(targets(caches_text(XSTAR, 0, 1)) == LUX_OK);
    engine_result r;
    CHECK(engine_solve(&E, 0, 0, 0, 0, &r) == LUX_OK);
    for (int j = 0; j < NLUM; j++) {
        CHECK_NEAR(E.x[j], XSTAR[j], 1e-6);
        /* the dimmer's level is the nearest register step: within half a step of
         * control, i.e. 0.5e-4 (linear) or 2 sqrt(x) 0.5e-4 (square law) */
        CHECK_NEAR(E.xq[j], XSTAR[j], 1.01e-4);
    }
    CHECK(r.q_exact.worst_miss <= 1e-6 * 1000);
    CHECK(r.q.snr_rows == E.venue.ncaches - 0); /* every row has importance 1 */
    CHECK(r.q.e_snr > 1000);                    /* quantisation error only */
    CHECK_EQ_INT(r.used, 5);                    /* one luminaire is off */
    engine_stop(&E);
}

TEST(round_trip_three_channels)
{
    if (!start(3)) {
        CHECK(0);
        return;
    }
    static double e[4096];
    engine_light(&E, XSTAR, e);
    uint32_t nc = E.venue.ncaches;
    tgt_set_clear(&E.targets, TGT_V_DEFAULT);
    for (uint32_t c = 0; c < nc; c++) {
        double rgb[3] = {e[c], e[nc + c], e[2 * nc + c]};
        double y = tgt_luminance(rgb);
        if (y > 0)
            CHECK(tgt_set_cache(&E.targets, c, y, rgb, 1) == LUX_OK);
    }
    engine_result r;
    CHECK(engine_solve(&E, 0, 0, 0, 0, &r) == LUX_OK);
    for (int j = 0; j < NLUM; j++)
        CHECK_NEAR(E.x[j], XSTAR[j], 1e-6);
    engine_stop(&E);
}

TEST(importance_on_some_surfaces)
{
    if (!start(1)) {
        CHECK(0);
        return;
    }
    /* the look's light asked for on the stage floor and the cyc only */
    CHECK(targets(caches_text(XSTAR, 1u << 0 | 1u << 2, 1)) == LUX_OK);
    engine_result r;
    CHECK(engine_solve(&E, 0, 0, 0, 0, &r) == LUX_OK);
    CHECK(kkt_violation(0) <= 1e-8);
    /* x* itself is feasible: it misses only the unnamed caches (target 0, weight v) */
    static double e[4096];
    engine_light(&E, XSTAR, e);
    double f_star = 0;
    for (uint32_t c = 0; c < E.venue.ncaches; c++)
        if (!E.targets.painted[c])
            f_star += TGT_V_DEFAULT * TGT_V_DEFAULT * e[c] * e[c];
    CHECK(r.nn.objective <= f_star * (1 + 1e-9));
    /* and the painted rows are met to within what that objective allows */
    CHECK(r.q_exact.worst_miss <= sqrt(f_star) * (1 + 1e-9));
    /* with the look's light as the base for unnamed caches, every row is consistent and
     * the look comes back exactly */
    engine_light(&E, XSTAR, E.base);
    CHECK(engine_solve(&E, 0, 0, 1, 0, &r) == LUX_OK);
    for (int j = 0; j < NLUM; j++)
        CHECK_NEAR(E.x[j], XSTAR[j], 1e-6);
    engine_stop(&E);
}

TEST(raising_importance_lowers_that_surfaces_error)
{
    if (!start(1)) {
        CHECK(0);
        return;
    }
    /* conflicting asks: a bright stage and a dim house floor next to it */
    const char *fmt = "[target stage]\nsurface = stage_floor\nilluminance = 300\n"
                      "[target house]\nsurface = house_floor\nilluminance = 20\n"
                      "importance = %g\n";
    double prev_house = INFINITY, prev_stage = 0;
    const double imps[] = {0.2, 1, 5};
    for (int k = 0; k < 3; k++) {
        char text[512];
        snprintf(text, sizeof text, fmt, imps[k]);
        CHECK(targets(text) == LUX_OK);
        engine_result r;
        CHECK(engine_solve(&E, 0, 0, 0, 0, &r) == LUX_OK);
        CHECK(kkt_violation(0) <= 1e-8);
        double house = surface_rms(1), stage = surface_rms(0);
        if (k > 0) {
            CHECK(house < prev_house * 0.99); /* strictly better where it now matters */
            CHECK(stage >= prev_stage * (1 - 1e-9)); /* paid for on the other surface */
        }
        prev_house = house;
        prev_stage = stage;
    }
    engine_stop(&E);
}

TEST(raising_mu_lowers_the_solution_norm)
{
    if (!start(1)) {
        CHECK(0);
        return;
    }
    CHECK(targets("[target stage]\nsurface = stage_floor\nilluminance = 300\n"
                  "[target cyc]\nsurface = cyc\nilluminance = 100\n") == LUX_OK);
    double s = engine_mu_scale(&E, 0);
    CHECK(s > 0);
    const double mus[] = {0, s * 1e-4, s * 1e-2, s * 1e-1, s};
    double prev_norm = INFINITY, prev_res = 0, norm0 = 0;
    for (int k = 0; k < 5; k++) {
        engine_result r;
        CHECK(engine_solve(&E, mus[k], 0, 0, 0, &r) == LUX_OK);
        CHECK(kkt_violation(mus[k]) <= 1e-8);
        double nx = 0;
        for (int j = 0; j < E.n; j++)
            nx += E.x[j] * E.x[j];
        nx = sqrt(nx);
        if (k == 0)
            norm0 = nx;
        CHECK(nx <= prev_norm * (1 + 1e-9));
        CHECK(r.q_exact.residual_weighted >= prev_res * (1 - 1e-9));
        prev_norm = nx;
        prev_res = r.q_exact.residual_weighted;
    }
    CHECK(prev_norm < 0.9 * norm0);
    /* the sweep: rising mu, falling norm, rising residual, knee inside */
    engine_sweep_row rows[21];
    int knee = -2;
    lux_status st = engine_mu_sweep(&E, s * 1e-9, s * 10, 21, 0, 0, rows, &knee);
    CHECK(st == LUX_OK);
    for (int i = 1; i < 21; i++) {
        CHECK(rows[i].mu > rows[i - 1].mu);
        CHECK(rows[i].solution_norm <= rows[i - 1].solution_norm * (1 + 1e-6));
        CHECK(rows[i].residual_weighted >= rows[i - 1].residual_weighted * (1 - 1e-6));
    }
    CHECK(knee >= -1 && knee < 20 && knee != 0);
    engine_stop(&E);
}

TEST(history_equals_explicit_importance)
{
    if (!start(1)) {
        CHECK(0);
        return;
    }
    const char *two = "[target stage]\nsurface = stage_floor\nilluminance = 300\n"
                      "[target cyc]\nsurface = cyc\nilluminance = 100\n";
    tgt_history_reset(&E.history, TGT_V_DEFAULT);
    CHECK(targets("[target stage]\nsurface = stage_floor\nilluminance = 300\n") == LUX_OK);
    CHECK(tgt_history_update(&E.history, &E.targets, TGT_DELTA_DEFAULT) == 1);
    CHECK(targets(two) == LUX_OK);
    CHECK(tgt_history_update(&E.history, &E.targets, TGT_DELTA_DEFAULT) == 1);
    engine_result r1, r2;
    CHECK(engine_solve(&E, 0, 1, 0, 0, &r1) == LUX_OK);
    static double x1[NLUM];
    memcpy(x1, E.x, sizeof x1);
    /* the same weights given by hand: the stage faded once */
    char text[512];
    snprintf(text, sizeof text,
             "[target stage]\nsurface = stage_floor\nilluminance = 300\nimportance = %.17g\n"
             "[target cyc]\nsurface = cyc\nilluminance = 100\n",
             (double)(float)((1 - TGT_DELTA_DEFAULT) * TGT_V_DEFAULT + TGT_DELTA_DEFAULT));
    CHECK(targets(text) == LUX_OK);
    CHECK(engine_solve(&E, 0, 0, 0, 0, &r2) == LUX_OK);
    for (int j = 0; j < NLUM; j++)
        CHECK_NEAR(E.x[j], x1[j], 1e-9);
    engine_stop(&E);
}

TEST(quantisation_report)
{
    if (!start(1)) {
        CHECK(0);
        return;
    }
    CHECK(targets("[target stage]\nsurface = stage_floor\nilluminance = 123.4\n") == LUX_OK);
    engine_result r;
    CHECK(engine_solve(&E, 0, 0, 0, 0, &r) == LUX_OK);
    double qmax = 0;
    size_t m = (size_t)E.m;
    for (size_t i = 0; i < m; i++) {
        double dl = 0;
        for (int j = 0; j < E.n; j++)
            dl += E.A[(size_t)j * m + i] * (E.xq[j] - E.x[j]);
        qmax = fmax(qmax, fabs(dl));
    }
    CHECK_NEAR(r.quant_max_lux, qmax, 1e-9 * (1 + qmax));
    uint32_t used = 0;
    for (int j = 0; j < E.n; j++) {
        const lux_luminaire *l = &E.venue.lum[j];
        double control = l->curve == LUX_CURVE_SQUARE ? sqrt(E.xq[j]) : E.xq[j];
        double steps = control * l->scale;
        CHECK_NEAR(steps, floor(steps + 0.5), 1e-6); /* on the register grid */
        CHECK(fabs(control - (l->curve == LUX_CURVE_SQUARE ? sqrt(E.x[j]) : E.x[j])) <=
              0.5 / l->scale + 1e-12);
        used += steps > 0.5;
    }
    CHECK_EQ_INT(r.used, used);
    engine_stop(&E);
}

/* Files for tests/it_solve.sh. */
static int write_fixture_dir(const char *dir)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/venue.lpv", dir);
    write_venue(p, 1, 0);
    snprintf(p, sizeof p, "%s/venue3.lpv", dir);
    write_venue(p, 3, 0);
    snprintf(p, sizeof p, "%s/small_budget.lpv", dir);
    write_venue(p, 1, 4096);
    /* the round trip: the light of XSTAR on every cache */
    snprintf(p, sizeof p, "%s/venue.lpv", dir);
    lux_diag d;
    engine_opts o = {.fail_at = -1};
    if (engine_start(&E, p, &o, &d) != LUX_OK)
        return 1;
    snprintf(p, sizeof p, "%s/roundtrip.ini", dir);
    int rc = fx_write_text(p, caches_text(XSTAR, 0, 1));
    snprintf(p, sizeof p, "%s/truth.txt", dir);
    FILE *f = fopen(p, "w");
    for (int j = 0; f != NULL && j < NLUM; j++)
        fprintf(f, "%s %.17g\n", E.venue.lum[j].name, XSTAR[j]);
    if (f == NULL || fclose(f) != 0)
        rc = 1;
    engine_stop(&E);
    fx_free(&F);
    return rc != 0;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "--fixture") == 0)
        return write_fixture_dir(argv[2]);
    RUN(round_trip_recovers_the_look);
    RUN(round_trip_three_channels);
    RUN(importance_on_some_surfaces);
    RUN(raising_importance_lowers_that_surfaces_error);
    RUN(raising_mu_lowers_the_solution_norm);
    RUN(history_equals_explicit_importance);
    RUN(quantisation_report);
    fx_free(&F);
    return TEST_DONE();
}
