/* core/engine: start-up sizes the arena from the header, refuses an over-budget venue
 * before reading anything past the header, survives every arena failure during start-up
 * (fail the k-th allocation, k = 1, 2, ... until start-up succeeds), seals the arena;
 * quantisation to dimmer registers against exact binary fractions; the L-curve knee on
 * a curve whose maximum curvature is known in closed form. */
#include "harness.h"
#include "venue_fixture.h"
#include "../core/dimmer.h"
#include "../core/engine.h"
#include "../core/lpv.h"

static fx_venue F;

/* Write the fixture (budget bytes, 0 = none) with S kept to 24 bits. */
static const char *write_fixture(const char *name, int g, int nlum, uint32_t ch,
                                 uint64_t budget, double *err)
{
    fx_free(&F);
    fx_build(&F, g, nlum, ch);
    F.v.memory_budget = budget;
    const char *p = fx_tmp(name);
    lpv_write_opts o = {0, 24, 3};
    lux_diag d;
    memset(&d, 0, sizeof d);
    double e = 0;
    if (lpv_write(p, &F.v, &o, &e, &d) != LUX_OK)
        fprintf(stderr, "lpv_write: %s\n", d.msg);
    if (err != NULL)
        *err = e;
    return p;
}

TEST(start_loads_converts_and_seals)
{
    double serr = 0;
    const char *p = write_fixture("e1.lpv", 6, 5, 1, 0, &serr);
    lux_engine e;
    lux_diag d;
    memset(&d, 0, sizeof d);
    engine_opts o = {.fail_at = -1};
    lux_status s = engine_start(&e, p, &o, &d);
    CHECK(s == LUX_OK);
    if (s != LUX_OK) {
        fprintf(stderr, "engine_start: %s\n", d.msg);
        return;
    }
    CHECK_EQ_INT(e.m, 51);
    CHECK_EQ_INT(e.n, 5);
    CHECK(e.budget == ENGINE_BUDGET_DEFAULT);
    uint64_t rest = e.need.solver + e.need.problem + e.need.targets + e.need.resv;
    CHECK(e.need.total == (e.info.persist_bytes + rest > e.need.load
                               ? e.info.persist_bytes + rest : e.need.load));
    CHECK(e.info.persist_bytes <= e.need.load);
    CHECK(e.arena.used <= e.arena.cap && e.arena.cap == e.need.total);
    /* A is the closed-form direct light, within the compression error the file records
     * (max over rows of sum_j |dS_ij| / sum_j S_ij, DESIGN.md) */
    CHECK(serr > 0 && serr < 1e-3);
    CHECK_NEAR(e.venue.bake.s_error, serr, 1e-7);
    double worst = 0;
    for (int i = 0; i < e.m; i++) {
        double err = 0, sum = 0;
        for (int j = 0; j < e.n; j++) {
            double truth = fx_direct(&F.lum[j], &F.caches[i]);
            err += fabs(e.A[(size_t)j * (size_t)e.m + (size_t)i] - truth);
            sum += truth;
        }
        if (sum > 0)
            worst = fmax(worst, err / sum);
    }
    CHECK(worst <= serr * (1 + 1e-3) + 1e-7);
    for (int j = 0; j < e.n; j++)
        CHECK(e.u[j] == 1.0);
    CHECK(e.text != NULL && e.text_cap == tgt_text_bytes(51));
    /* sealed: nothing more can be taken */
    void *q = NULL;
    CHECK(arena_alloc(&e.arena, 8, 0, &q) == LUX_ESEALED);
    CHECK(e.ws != NULL && e.need.solver == nnls_workspace_bytes(e.m, e.n));
    engine_stop(&e);
    CHECK(e.block == NULL);
    engine_stop(&e); /* twice is harmless */
}

TEST(over_budget_refused_before_loading)
{
    const char *p = write_fixture("e2.lpv", 6, 5, 1, 4096, NULL);
    lux_engine e;
    lux_diag d;
    memset(&d, 0, sizeof d);
    engine_opts o = {.fail_at = -1};
    CHECK(engine_start(&e, p, &o, &d) == LUX_EBUDGET);
    CHECK(lux_exit_code(LUX_EBUDGET) == LUX_EXIT_BUDGET);
    CHECK(strstr(d.msg, "needs ") != NULL && strstr(d.msg, "MiB, budget is 0 MiB") == NULL);
    CHECK(strstr(d.msg, "budget is 0.") != NULL); /* 4096 B = 0.00390625 MiB */
    CHECK(e.block == NULL);
    /* "before loading": damage everything after the first 256 bytes; the budget check
     * still answers (it reads only the header), a real load would fail */
    FILE *fp = fopen(p, "r+b");
    CHECK(fp != NULL);
    if (fp != NULL) {
        fseek(fp, 0, SEEK_END);
        long size = ftell(fp);
        for (long off = size - 64; off < size; off++) {
            fseek(fp, off, SEEK_SET);
            fputc(0xA5, fp);
        }
        fclose(fp);
    }
    CHECK(engine_start(&e, p, &o, &d) == LUX_EBUDGET);
    /* with the budget raised, the damage is found: the file really was not read before */
    engine_opts big = {.budget = 64ull << 20, .fail_at = -1};
    lux_status s = engine_start(&e, p, &big, &d);
    CHECK(s != LUX_OK && s != LUX_EBUDGET);
    if (s == LUX_OK)
        engine_stop(&e);
}

TEST(memory_override_and_exact_budget)
{
    const char *p = write_fixture("e3.lpv", 6, 5, 1, 4096, NULL);
    lux_engine e;
    lux_diag d;
    engine_opts o = {.budget = 64ull << 20, .fail_at = -1};
    CHECK(engine_start(&e, p, &o, &d) == LUX_OK);
    uint64_t need = e.need.total;
    engine_stop(&e);
    /* exactly the need is enough; one byte less is not */
    o.budget = need;
    CHECK(engine_start(&e, p, &o, &d) == LUX_OK);
    engine_stop(&e);
    o.budget = need - 1;
    CHECK(engine_start(&e, p, &o, &d) == LUX_EBUDGET);
    /* the venue's own budget is used when no override is given */
    p = write_fixture("e4.lpv", 6, 5, 1, need, NULL);
    engine_opts none = {.fail_at = -1};
    CHECK(engine_start(&e, p, &none, &d) == LUX_OK);
    CHECK(e.budget == need);
    engine_stop(&e);
}

/* One block sized from the header (the way solve and serve reserve theirs). */
static int ask_extra(const lpv_info *info, engine_resv *r, void *u)
{
    (void)u;
    r[0] = (engine_resv){"command", (1u << 20) + info->ncaches, NULL}; /* decides the total */
    return 1;
}

TEST(extra_reservation_counts_in_the_budget)
{
    const char *p = write_fixture("e6.lpv", 6, 5, 1, 0, NULL);
    lux_engine e;
    lux_diag d;
    engine_opts o = {.fail_at = -1, .reserve = ask_extra};
    CHECK(engine_start(&e, p, &o, &d) == LUX_OK);
    size_t eb = 0;
    unsigned char *ex = engine_block(&e, "command", &eb);
    CHECK(ex != NULL && eb == (1u << 20) + 51);
    CHECK(ex + eb <= e.arena.base + e.arena.cap);
    uint64_t need = e.need.total;
    engine_stop(&e);
    engine_opts plain = {.fail_at = -1};
    CHECK(engine_start(&e, p, &plain, &d) == LUX_OK);
    CHECK(engine_block(&e, "command", NULL) == NULL && e.need.resv == 0 &&
          e.need.total < need);
    engine_stop(&e);
    o.budget = need - 1;
    CHECK(engine_start(&e, p, &o, &d) == LUX_EBUDGET);
}

/* Two named blocks sized from the header (the way a command lists its arrays). */
static int ask_blocks(const lpv_info *info, engine_resv *r, void *u)
{
    (void)u;
    r[0] = (engine_resv){"levels", info->nlum * sizeof(double), NULL};
    r[1] = (engine_resv){"renderer", 3u << 20, NULL};
    return 2;
}

TEST(zero_options_and_named_reservations)
{
    const char *p = write_fixture("e7.lpv", 6, 5, 1, 0, NULL);
    lux_engine e;
    lux_diag d;
    engine_opts zero; /* all zero: the default budget, the solver, no fault, nothing more */
    memset(&zero, 0, sizeof zero);
    CHECK(engine_start(&e, p, &zero, &d) == LUX_OK);
    CHECK(e.ws != NULL && e.nresv == 0 && e.arena.sealed);
    uint64_t plain = e.need.total;
    engine_stop(&e);
    CHECK(engine_start(&e, p, NULL, &d) == LUX_OK && e.need.total == plain);
    engine_stop(&e);
    /* reservations: each block inside the arena, apart, counted in the total */
    engine_opts o = {.reserve = ask_blocks};
    CHECK(engine_start(&e, p, &o, &d) == LUX_OK);
    unsigned char *lv = engine_block(&e, "levels", NULL), *rw = engine_block(&e, "renderer", NULL);
    CHECK(lv != NULL && rw != NULL && engine_block(&e, "none", NULL) == NULL);
    CHECK(e.need.resv >= 5 * sizeof(double) + (3u << 20) && e.need.total >= plain + e.need.resv);
    CHECK(lv + 5 * sizeof(double) <= rw || rw + (3u << 20) <= lv);
    CHECK(rw + (3u << 20) <= e.arena.base + e.arena.cap && lv >= e.arena.base);
    CHECK(((uintptr_t)rw & 15u) == 0);
    uint64_t with = e.need.total;
    engine_stop(&e);
    /* without the solver: the venue and the blocks only, no solver parts */
    o.no_solver = 1;
    CHECK(engine_start(&e, p, &o, &d) == LUX_OK);
    CHECK(e.ws == NULL && e.A == NULL && e.need.solver == 0 && e.need.total < with);
    CHECK(engine_block(&e, "renderer", NULL) != NULL && e.arena.sealed);
    uint64_t light = e.need.total;
    engine_stop(&e);
    /* the budget message names every part */
    o.budget = light - 1;
    CHECK(engine_start(&e, p, &o, &d) == LUX_EBUDGET && e.block == NULL);
    CHECK(strstr(d.msg, "needs ") && strstr(d.msg, "venue ") && strstr(d.msg, "levels ") &&
          strstr(d.msg, "renderer 3.0 MiB") && strstr(d.msg, "solver") == NULL);
}

TEST(arena_failure_sweep_over_start_up)
{
    const char *p = write_fixture("e5.lpv", 6, 5, 3, 0, NULL);
    lux_engine e;
    lux_diag d;
    long k = 0;
    lux_status s = LUX_ENOMEM;
    for (; k < 10000; k++) {
        engine_opts o = {.fail_at = k + 1, .reserve = ask_extra}; /* 1-based */
        memset(&d, 0, sizeof d);
        s = engine_start(&e, p, &o, &d);
        if (s == LUX_OK)
            break;
        if (s != LUX_ENOMEM) {
            fprintf(stderr, "fail_at %ld: status %d (%s)\n", k, (int)s, d.msg);
            CHECK(0);
            break;
        }
        CHECK(e.block == NULL); /* nothing left allocated */
    }
    CHECK(s == LUX_OK);
    /* success only once k passes every allocation start-up makes */
    CHECK(k > 0 && (size_t)k == e.arena.count);
    engine_stop(&e);
}

TEST(quantise_round_half_up)
{
    lux_luminaire l;
    memset(&l, 0, sizeof l);
    l.scale = 4; /* register steps of 1/4: every case below is exact in binary */
    l.curve = LUX_CURVE_LINEAR;
    uint32_t reg = 99;
    CHECK(engine_quantise(&l, 0.125, &reg) == 0.25 && reg == 1);   /* 0.5 -> 1 */
    CHECK(engine_quantise(&l, 0.375, &reg) == 0.5 && reg == 2);    /* 1.5 -> 2 */
    CHECK(engine_quantise(&l, 0.124, &reg) == 0 && reg == 0);
    CHECK(engine_quantise(&l, 1.0, &reg) == 1.0 && reg == 4);
    CHECK(engine_quantise(&l, -0.1, &reg) == 0 && reg == 0);
    l.curve = LUX_CURVE_SQUARE; /* output = control^2 */
    CHECK(engine_quantise(&l, 0.25, &reg) == 0.25 && reg == 2);    /* control 0.5 */
    CHECK(engine_quantise(&l, 0.140625, &reg) == 0.25 && reg == 2); /* control 0.375 -> 1.5 */
    l.scale = 0; /* unset: the venue default 10000 */
    l.curve = LUX_CURVE_LINEAR;
    CHECK_NEAR(engine_quantise(&l, 0.12345, &reg), 0.1235, 1e-15);
    CHECK(reg == 1235);
    /* every law: the quantised level is a fixed point (it maps back to its register),
     * and no level is further than half a register step of control from it */
    for (uint32_t curve = 0; curve < DIMMER_NCURVES; curve++) {
        l.curve = curve;
        l.scale = 1000;
        for (int k = 0; k <= 200; k++) {
            double level = k / 200.0, q = engine_quantise(&l, level, &reg);
            uint32_t again;
            CHECK(engine_quantise(&l, q, &again) == q && again == reg);
            CHECK(fabs(dimmer_control(curve, level) - reg / 1000.0) <= 0.5e-3 + 1e-12);
        }
    }
}

TEST(lcurve_knee_of_a_hyperbola)
{
    /* (rho, eta) = (e^s, e^-s): in log-log a straight line, no knee */
    double rho[41], eta[41];
    for (int i = 0; i < 41; i++) {
        double s = -2 + 0.1 * i;
        rho[i] = exp(s);
        eta[i] = exp(-s);
    }
    CHECK(engine_lcurve_knee(rho, eta, 41) == -1);
    /* log rho = s, log eta = 1/s-like corner: log eta = log(1 + e^-4s), log rho =
     * log(1 + e^4s); in log space (x, y) = (log(1+e^4s), log(1+e^-4s)) is symmetric
     * under s -> -s with x <-> y, so the maximum curvature is at s = 0 (i = 20) */
    for (int i = 0; i < 41; i++) {
        double s = -2 + 0.1 * i;
        rho[i] = exp(log1p(exp(4 * s)));
        eta[i] = exp(log1p(exp(-4 * s)));
    }
    CHECK_EQ_INT(engine_lcurve_knee(rho, eta, 41), 20);
    CHECK(engine_lcurve_knee(rho, eta, 2) == -1);
    /* a flat start where nothing moves but rounding (tiny mu) does not steal the knee */
    double r2[46], e2[46];
    for (int i = 0; i < 5; i++) {
        double jitter = 1 + 1e-13 * (i % 2 ? -i : i);
        r2[i] = rho[0] * jitter;
        e2[i] = eta[0] / jitter;
    }
    memcpy(r2 + 5, rho, sizeof rho);
    memcpy(e2 + 5, eta, sizeof eta);
    CHECK_EQ_INT(engine_lcurve_knee(r2, e2, 46), 25);
}

TEST(mib_format)
{
    char b[32];
    engine_fmt_mib(32ull << 20, b, sizeof b);
    CHECK(strcmp(b, "32") == 0);
    engine_fmt_mib((uint64_t)(37.2 * 1048576), b, sizeof b);
    CHECK(strcmp(b, "37.2") == 0);
    engine_fmt_mib(3ull << 19, b, sizeof b);
    CHECK(strcmp(b, "1.5") == 0);
}

int main(void)
{
    RUN(start_loads_converts_and_seals);
    RUN(zero_options_and_named_reservations);
    RUN(over_budget_refused_before_loading);
    RUN(memory_override_and_exact_budget);
    RUN(extra_reservation_counts_in_the_budget);
    RUN(arena_failure_sweep_over_start_up);
    RUN(quantise_round_half_up);
    RUN(lcurve_knee_of_a_hyperbola);
    RUN(mib_format);
    fx_free(&F);
    return TEST_DONE();
}
