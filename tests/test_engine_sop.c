/* The engine on a low-rank venue against the engine on its dense expansion
 * (engine_start_venue over tests/sop_fixture.h, with factors on a dyadic grid so that
 * the float expansion is exact and both engines see one matrix): the same levels, light,
 * quantised looks and solver report, cold and warm after a stroke; the sizes of a venue
 * of the issue's size (27,000 caches x 3 channels, 2,000 luminaires) computed, not
 * allocated, against the 1.5 bytes per S entry of issue 17; and no heap call after
 * start-up while solving on the factors (this binary counts malloc/calloc/realloc/free
 * as test_noalloc does; skipped under ASan, which owns malloc). */
#include "harness.h"
#include "sop_fixture.h"
#include "../core/engine.h"
#include "../core/sop.h"

#if defined(__SANITIZE_ADDRESS__)
#define NOALLOC_SKIP 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NOALLOC_SKIP 1
#endif
#endif

#ifndef NOALLOC_SKIP
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *p, size_t n);
extern void __libc_free(void *p);
static volatile int counting;
static volatile long calls;
void *malloc(size_t n)
{
    calls += counting;
    return __libc_malloc(n);
}
void *calloc(size_t n, size_t size)
{
    calls += counting;
    return __libc_calloc(n, size);
}
void *realloc(void *p, size_t n)
{
    calls += counting;
    return __libc_realloc(p, n);
}
void free(void *p)
{
    calls += counting && p != NULL;
    __libc_free(p);
}
#endif

/* A factored venue whose entries are exact in float: U on 1/16, C on 1/64, direct lux
 * whole, colours on 1/4. */
static void dyadic_venue(sopf *f, uint32_t nc, uint32_t n, uint32_t k, uint64_t seed)
{
    sopf_make(f, nc, 3, n, k, 0.15, seed);
    lux_venue *v = &f->lo;
    size_t m = (size_t)nc * 3;
    for (size_t i = 0; i < m * k; i++)
        v->sb_U[i] = (float)(floor(16.0 * (double)v->sb_U[i]) / 16.0);
    for (size_t i = 0; i < (size_t)k * n; i++)
        v->sb_C[i] = (float)(floor(64.0 * (double)v->sb_C[i]) / 64.0);
    for (uint32_t p = 0; p < v->sd_ptr[n]; p++)
        v->sd_val[p] = (float)floor((double)v->sd_val[p]);
    for (uint32_t j = 0; j < n; j++) {
        snprintf(v->lum[j].name, LUX_NAME_MAX, "L%u", j);
        for (int c = 0; c < 3; c++)
            v->lum[j].color[c] = (float)(floor(4.0 * (double)v->lum[j].color[c]) / 4.0);
    }
    v->caches = calloc(nc, sizeof *v->caches);
    v->memory_budget = 64u << 20;
    sopf_expand(f);
    f->de.caches = v->caches;
}

/* Paint caches [c0, c0 + cnt) at lux (all channels), importance 1. */
static void paint(lux_engine *e, uint32_t c0, uint32_t cnt, double lux)
{
    tgt_set *t = &e->targets;
    for (uint32_t c = c0; c < c0 + cnt; c++) {
        t->npainted += !t->painted[c];
        t->painted[c] = 1;
        t->importance[c] = 1.0;
        for (uint32_t ch = 0; ch < t->nchannels; ch++)
            t->lux[(size_t)ch * t->ncaches + c] = lux;
    }
}

static void compare(const lux_engine *a, const lux_engine *b, const engine_result *ra,
                    const engine_result *rb)
{
    double emax = 0, de = 0, dxm = 0;
    for (int i = 0; i < a->m; i++) {
        emax = fmax(emax, fabs(b->light[i]));
        de = fmax(de, fabs(a->light[i] - b->light[i]));
    }
    int dq = 0;
    for (int j = 0; j < a->n; j++) {
        dxm = fmax(dxm, fabs(a->x[j] - b->x[j]));
        dq += fabs(a->xq[j] - b->xq[j]) > 1.0 / 10000 + 1e-12; /* one register step */
    }
    CHECK(dxm <= 1e-9);
    CHECK(de <= 1e-9 * emax);
    CHECK_EQ_INT(dq, 0);
    CHECK_EQ_INT(ra->nn.nfree, rb->nn.nfree);
    CHECK_EQ_INT(ra->nn.nupper, rb->nn.nupper);
    CHECK_REL(ra->nn.objective, rb->nn.objective, 1e-9);
    CHECK(ra->nn.kkt_max <= 1.0 && rb->nn.kkt_max <= 1.0);
    CHECK_EQ_INT(ra->used, rb->used);
}

TEST(engine_factored_equals_dense)
{
    sopf f;
    dyadic_venue(&f, 400, 40, 5, 31);
    lux_engine lo, de;
    lux_diag d = {0};
    CHECK_EQ_INT(engine_start_venue(&lo, &f.lo, NULL, &d), LUX_OK);
    CHECK_EQ_INT(engine_start_venue(&de, &f.de, NULL, &d), LUX_OK);
    CHECK(lo.lowrank && !de.lowrank && lo.A == NULL && de.A != NULL);
    CHECK_EQ_INT(lo.need.nfree_max, 40);
    /* the same light from both forms for one look */
    for (int j = 0; j < 40; j++)
        lo.x0[j] = (j % 4) * 0.25;
    engine_light(&lo, lo.x0, lo.light);
    engine_light(&de, lo.x0, de.light);
    for (int i = 0; i < lo.m; i++)
        CHECK_NEAR(lo.light[i], de.light[i], 1e-12 * fabs(de.light[i]) + 1e-12);
    lux_engine *es[2] = {&lo, &de};
    engine_result r[2];
    for (int t = 0; t < 2; t++) {
        paint(es[t], 10, 60, 300.0);
        paint(es[t], 200, 40, 120.0);
    }
    CHECK_REL(engine_mu_scale(&lo, 0), engine_mu_scale(&de, 0), 1e-12);
    for (int t = 0; t < 2; t++)
        CHECK_EQ_INT(engine_solve(es[t], 1e-3, 0, 0, 0, &r[t]), LUX_OK);
    compare(&lo, &de, &r[0], &r[1]);
    CHECK(r[0].nn.nfree > 3); /* a look of several luminaires, not a trivial one */
    /* a stroke: a few rows' targets change; warm re-solve from the last levels */
    for (int t = 0; t < 2; t++) {
        memcpy(es[t]->x0, es[t]->x, (size_t)es[t]->n * sizeof(double));
        paint(es[t], 20, 5, 450.0);
        CHECK_EQ_INT(engine_solve(es[t], 1e-3, 0, 0, 1, &r[t]), LUX_OK);
    }
    compare(&lo, &de, &r[0], &r[1]);
    /* a stroke on caches not painted before: new weights, so the low-rank engine starts
     * from its guess seeded with the last levels (engine.c guess), not from its QR */
    for (int t = 0; t < 2; t++) {
        memcpy(es[t]->x0, es[t]->x, (size_t)es[t]->n * sizeof(double));
        paint(es[t], 300, 30, 200.0);
        CHECK_EQ_INT(engine_solve(es[t], 1e-3, 0, 0, 1, &r[t]), LUX_OK);
    }
    compare(&lo, &de, &r[0], &r[1]);
    engine_stop(&lo);
    engine_stop(&de);
    free(f.lo.caches);
    sopf_free(&f);
}

/* One step of the stroke sequence below on engine e. */
static void stroke(lux_engine *e, int step)
{
    tgt_set *t = &e->targets;
    switch (step) {
    case 0: /* the first look */
        paint(e, 10, 60, 300.0);
        break;
    case 1: /* caches not painted before: their weights go up */
        paint(e, 300, 30, 200.0);
        break;
    case 2: /* importance down on some painted caches, up on others */
        for (uint32_t c = 10; c < 30; c++)
            t->importance[c] = 0.3;
        for (uint32_t c = 40; c < 50; c++)
            t->importance[c] = 3.0;
        break;
    case 3: /* caches unpainted */
        for (uint32_t c = 60; c < 66; c++) {
            t->npainted -= t->painted[c];
            t->painted[c] = 0;
        }
        break;
    case 4: /* painted caches retargeted (their importance back to 1) */
        paint(e, 20, 6, 450.0);
        break;
    case 5: /* only targets change (the QR is stale after the Gram-space steps) */
        paint(e, 300, 10, 260.0);
        break;
    case 6: /* importance a little up on a few painted caches: the same active set */
        for (uint32_t c = 40; c < 44; c++)
            t->importance[c] = 3.002;
        break;
    case 7: /* then only targets (a little): the QR is stale, the reweighted Gram serves */
        for (uint32_t ch = 0; ch < t->nchannels; ch++)
            t->lux[(size_t)ch * t->ncaches + 305] = 260.5;
        break;
    case 8: /* caches not painted before, again: the active set changes */
        paint(e, 120, 30, 350.0);
        break;
    case 9: /* a dark patch: levels go to zero, the active set changes */
        paint(e, 150, 40, 5.0);
        break;
    default: /* much brighter: levels reach full, others enter */
        paint(e, 200, 60, 2000.0);
        break;
    }
}

/* A gradient hook for an engine's operator (nnls_operator.gradient) written here: g = Aᵀ
 * W² (b - A x) through the operator's own apply / apply_t (g_hop, its copy without the
 * hook), in the exact pass's arithmetic, so it says what an exact pass would. */
static nnls_operator g_hop;
static int g_hop_m;
static double *g_hr;
static int test_gradient(const void *ctx, const double *w, const double *b, const double *x,
                         double *g, int fresh)
{
    (void)fresh;
    g_hop.apply(ctx, x, g_hr);
    for (int i = 0; i < g_hop_m; i++) {
        double wi = w ? w[i] : 1.0;
        g_hr[i] = wi * (wi * (b[i] - g_hr[i]));
    }
    g_hop.apply_t(ctx, g_hr, g);
    return 1;
}

/* A sequence of strokes solved warm on one low-rank engine (each from the last levels,
 * the solver's kept columns and free set) equals each state of the targets solved cold
 * on a second engine: the same state of every luminaire, objective within 1e-9
 * relative, KKT within tolerance, the same levels and looks; and so does a third engine
 * whose operator has a gradient hook (written here, through its own apply / apply_t),
 * taking the same path at every stroke with one exact pass per reweight, fewer in all
 * than the engine without it. */
TEST(warm_strokes_equal_cold)
{
    sopf f;
    dyadic_venue(&f, 400, 40, 5, 37);
    lux_engine wa, co, wh;
    lux_diag d = {0};
    CHECK_EQ_INT(engine_start_venue(&wa, &f.lo, NULL, &d), LUX_OK);
    CHECK_EQ_INT(engine_start_venue(&co, &f.lo, NULL, &d), LUX_OK);
    CHECK_EQ_INT(engine_start_venue(&wh, &f.lo, NULL, &d), LUX_OK);
    wa.op.gradient = NULL; /* its passes through apply / apply_t */
    g_hop = wh.op; /* wh: the same strokes proposing with the hook above */
    g_hop.gradient = NULL;
    g_hop_m = wh.m;
    g_hr = calloc((size_t)wh.m, sizeof *g_hr);
    wh.op.gradient = test_gradient;
    int exact_wa = 0, exact_wh = 0, hook_wh = 0;
    /* (the default: nnls_gram_from_factors on, a column never formed may enter the Gram
     * steps through the operator's gram_cols hook) */
    engine_result rw, rc;
    for (int step = 0; step < 11; step++) {
        stroke(&wa, step);
        stroke(&co, step);
        memcpy(wa.x0, wa.x, (size_t)wa.n * sizeof(double));
        CHECK_EQ_INT(engine_solve(&wa, 1e-3, 0, 0, step > 0, &rw), LUX_OK);
        CHECK_EQ_INT(engine_solve(&co, 1e-3, 0, 0, 0, &rc), LUX_OK);
        int diff = 0;
        for (int j = 0; j < wa.n; j++)
            diff += (wa.x[j] == 0) != (co.x[j] == 0) || (wa.x[j] == 1) != (co.x[j] == 1);
        CHECK_EQ_INT(diff, 0);
        compare(&wa, &co, &rw, &rc);
        CHECK(rw.nn.nfree > 3);
        /* the path each stroke takes: the reweighted Gram's fast path where the active set
         * stays (6, 7); its steps in the Gram space where it changes (1-5, 8, 9: they change
         * it, iterations > 0; 1 needs columns never formed, their Gram columns come from the
         * factors, see below); today's path where more rows changed than the column-norm
         * update takes (10: 180 of 1,200) */
        static const int path[11] = {0, 3, 3, 3, 3, 3, 1, 1, 3, 3, 0};
        CHECK_EQ_INT(rw.nn.fast, path[step]);
        if (path[step] == 3)
            CHECK(rw.nn.iterations > 0);
        engine_result rh;
        stroke(&wh, step);
        memcpy(wh.x0, wh.x, (size_t)wh.n * sizeof(double));
        CHECK_EQ_INT(engine_solve(&wh, 1e-3, 0, 0, step > 0, &rh), LUX_OK);
        compare(&wh, &co, &rh, &rc);
        CHECK_EQ_INT(rh.nn.fast, path[step]);
        if (path[step] > 0) { /* the reweight's own passes (a fallback counts its solve's) */
            exact_wa += rw.nn.exact_passes;
            exact_wh += rh.nn.exact_passes;
            hook_wh += rh.nn.hook_passes;
            CHECK_EQ_INT(rw.nn.hook_passes, 0);
            CHECK(rh.nn.exact_passes >= 1); /* every answer through the exact test */
        }
    }
    printf("# warm strokes: %d exact passes through the operator; with a gradient hook %d "
           "(and %d hook calls)\n", exact_wa, exact_wh, hook_wh);
    CHECK(exact_wh < exact_wa && hook_wh > 0);
    engine_stop(&wh);
    free(g_hr);
    /* stroke 1 without the Gram columns from the factors (switched off): a column never
     * formed must enter, the steps give up (forming it would cost what the QR does) */
    lux_engine nh;
    CHECK_EQ_INT(engine_start_venue(&nh, &f.lo, NULL, &d), LUX_OK);
    nnls_gram_from_factors(nh.ws, 0);
    for (int step = 0; step < 2; step++) {
        stroke(&nh, step);
        memcpy(nh.x0, nh.x, (size_t)nh.n * sizeof(double));
        CHECK_EQ_INT(engine_solve(&nh, 1e-3, 0, 0, step > 0, &rw), LUX_OK);
        CHECK_EQ_INT(rw.nn.fast, 0);
    }
    engine_stop(&nh);
    engine_stop(&wa);
    engine_stop(&co);
    free(f.lo.caches);
    sopf_free(&f);
}

/* The issue's venue, sized (not allocated): direct part on 2 % of the caches per
 * luminaire, rank 64, the venue's other arrays counted in persist_bytes. */
TEST(memory_of_the_issue_venue)
{
    const uint64_t nc = 27000, ch = 3, n = 2000, k = 64, m = nc * ch;
    uint64_t nnz = n * (nc / 50);
    uint64_t s_bytes = (n + 1) * 4 + nnz * 8 + (m * k + k * n) * 4;
    lpv_info in = {0};
    in.ncaches = (uint32_t)nc, in.nchannels = (uint32_t)ch, in.nlum = (uint32_t)n;
    in.s_form = LUX_S_LOWRANK;
    in.s_rank = (uint32_t)k; /* sizes the Gram of U and the cold guess */
    in.persist_bytes = s_bytes + nc * sizeof(lux_cache) + n * sizeof(lux_luminaire);
    in.load_bytes = in.persist_bytes + s_bytes; /* a loader's scratch, given back */
    in.memory_budget = 256ull << 20;
    engine_sizes sz;
    CHECK_EQ_INT(engine_sizes_with(&in, 0, 0, &sz), LUX_OK);
    double per = (double)(s_bytes + sz.solver + sz.problem) / (double)(m * n);
    printf("# issue venue: S %.1f MiB, solver %.1f MiB (nfree <= %u), problem %.1f MiB, "
           "targets %.1f MiB, total %.1f MiB; %.3f bytes per S entry\n",
           (double)s_bytes / 1048576.0, (double)sz.solver / 1048576.0, sz.nfree_max,
           (double)sz.problem / 1048576.0, (double)sz.targets / 1048576.0,
           (double)sz.total / 1048576.0, per);
    CHECK(per <= 1.5);
    CHECK(sz.total <= in.memory_budget);
    CHECK_EQ_INT(sz.nfree_max, ENGINE_FREE_MAX);
    /* the dense form of the same venue: S float + A double, 12 bytes an entry and more */
    in.s_form = LUX_S_DENSE;
    engine_sizes dz;
    CHECK_EQ_INT(engine_sizes_with(&in, 0, 0, &dz), LUX_OK);
    CHECK((double)(dz.solver + dz.problem + 4 * m * n) / (double)(m * n) > 12.0);
    CHECK(dz.total > in.memory_budget);
    /* a budget too small for ENGINE_FREE_MIN free columns: over budget, at the floor */
    in.s_form = LUX_S_LOWRANK;
    in.memory_budget = 40ull << 20;
    CHECK_EQ_INT(engine_sizes_with(&in, 0, 0, &sz), LUX_OK);
    CHECK_EQ_INT(sz.nfree_max, ENGINE_FREE_MIN);
    CHECK(sz.total > in.memory_budget);
}

/* The free-set bound at the engine: the smallest budget a low-rank venue starts in gives
 * nfree_max = ENGINE_FREE_MIN; a look whose optimum frees every luminaire then stops at
 * the bound: LUX_ENOCONV (levels still filled), free_capped, levels within [0, 1], and
 * the weighted residual below the dark look's. The dense engine frees all. */
TEST(engine_at_the_free_set_bound)
{
    sopf f;
    dyadic_venue(&f, 300, 60, 4, 51);
    lux_engine e, de;
    lux_diag d = {0};
    engine_opts o = {0};
    lux_status st = LUX_EBUDGET;
    for (o.budget = 64u << 10; st == LUX_EBUDGET && o.budget < (64u << 20); o.budget += 8u << 10)
        st = engine_start_venue(&e, &f.lo, &o, &d);
    CHECK_EQ_INT(st, LUX_OK);
    CHECK_EQ_INT(e.need.nfree_max, ENGINE_FREE_MIN);
    CHECK_EQ_INT(engine_start_venue(&de, &f.de, NULL, &d), LUX_OK);
    for (int j = 0; j < 60; j++)
        e.x0[j] = 0.3 + 0.01 * j;
    double *look = calloc((size_t)e.m, sizeof *look);
    engine_light(&e, e.x0, look);
    lux_engine *es[2] = {&e, &de};
    engine_result r[2];
    for (int t = 0; t < 2; t++) {
        for (uint32_t c = 0; c < 300; c++) { /* every cache painted with the look's light */
            es[t]->targets.painted[c] = 1;
            es[t]->targets.importance[c] = 1.0;
            for (uint32_t ch = 0; ch < 3; ch++)
                es[t]->targets.lux[ch * 300 + c] = look[ch * 300 + c];
        }
        es[t]->targets.npainted = 300;
        st = engine_solve(es[t], 0.0, 0, 0, 0, &r[t]);
        CHECK(engine_filled(st));
    }
    CHECK_EQ_INT(engine_solve(&e, 0.0, 0, 0, 0, &r[0]), LUX_ENOCONV);
    CHECK_EQ_INT(r[0].nn.free_capped, 1);
    CHECK(r[0].nn.nfree <= (int)ENGINE_FREE_MIN);
    CHECK_EQ_INT(r[1].nn.nfree, 60);
    double dark = 0;
    for (int i = 0; i < e.m; i++)
        dark += look[i] * look[i];
    CHECK(r[0].q_exact.residual_weighted < sqrt(dark));
    for (int j = 0; j < 60; j++)
        CHECK(e.x[j] >= 0 && e.x[j] <= 1);
    free(look);
    engine_stop(&e);
    engine_stop(&de);
    free(f.lo.caches);
    sopf_free(&f);
}

TEST(no_heap_after_start_up)
{
#ifdef NOALLOC_SKIP
    SKIP("ASan owns malloc: the heap counter runs in the native and aarch64 builds");
#else
    sopf f;
    dyadic_venue(&f, 300, 30, 4, 41);
    lux_engine e;
    lux_diag d = {0};
    CHECK_EQ_INT(engine_start_venue(&e, &f.lo, NULL, &d), LUX_OK);
    paint(&e, 0, 50, 200.0);
    engine_result r;
    counting = 1;
    calls = 0;
    lux_status s1 = engine_solve(&e, 1e-3, 0, 0, 0, &r);
    double mu = engine_mu_scale(&e, 0);
    memcpy(e.x0, e.x, (size_t)e.n * sizeof(double));
    paint(&e, 5, 3, 350.0);
    lux_status s2 = engine_solve(&e, mu * 1e-6, 0, 0, 1, &r);
    engine_light(&e, e.x, e.light);
    counting = 0;
    CHECK_EQ_INT(s1, LUX_OK);
    CHECK_EQ_INT(s2, LUX_OK);
    CHECK_EQ_INT(calls, 0);
    engine_stop(&e);
    free(f.lo.caches);
    sopf_free(&f);
#endif
}

int main(void)
{
    RUN(engine_factored_equals_dense);
    RUN(warm_strokes_equal_cold);
    RUN(memory_of_the_issue_venue);
    RUN(engine_at_the_free_set_bound);
    RUN(no_heap_after_start_up);
    return TEST_DONE();
}
