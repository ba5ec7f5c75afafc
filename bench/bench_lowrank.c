/* The solve on a venue of either form of S (issue 17), as serve does it: engine_start, a
 * painted region, a cold solve, then one stroke and a warm re-solve from the last levels.
 * Usage: bench_lowrank VENUE.lpv. Prints key value lines: form, arena and S bytes, cold and
 * warm solve times, iterations, the luminaires used and the mean illuminance the solved
 * look gives on the painted region (to compare the forms). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/engine.h"
#include "../core/sop.h"
#include "../core/sopn.h"
#include "clock.h"

/* Paint caches whose normal points up (floors), every `step`th from the first `from`, at
 * lux, importance 1; returns how many. */
static uint32_t paint_up(lux_engine *e, uint32_t from, uint32_t count, uint32_t step,
                         double lux)
{
    tgt_set *t = &e->targets;
    const lux_venue *v = &e->venue;
    const uint32_t up = v->up;
    uint32_t seen = 0, done = 0;
    for (uint32_t c = 0; c < t->ncaches && done < count; c++) {
        if (!(v->caches[c].n[up] > 0.9f))
            continue;
        if (seen++ < from || (seen - from - 1) % step != 0)
            continue;
        t->npainted += !t->painted[c];
        t->painted[c] = 1;
        t->importance[c] = 1.0;
        for (uint32_t ch = 0; ch < t->nchannels; ch++)
            t->lux[(size_t)ch * t->ncaches + c] = lux;
        done++;
    }
    return done;
}

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static double mean_painted(const lux_engine *e)
{
    const tgt_set *t = &e->targets;
    double s = 0;
    uint32_t n = 0;
    for (uint32_t c = 0; c < t->ncaches; c++)
        if (t->painted[c]) {
            s += e->light[c]; /* channel 0 (the only one of a grey venue) */
            n++;
        }
    return n ? s / n : 0;
}

/* Every call the solver makes to the operator's hooks, timed (the wrappers call the
 * engine's own): where a solve's time goes, without timers in the solver. */
enum { H_APPLY, H_APPLY_T, H_COLUMN, H_COLNORMS, H_COLUMNS, H_ROWS, H_GRAM, H_GRAD, H_N };
static const char *const hook_name[H_N] = {"apply",   "apply_t", "column",    "colnorms",
                                           "columns", "rows",    "gram_cols", "gradient"};
static nnls_operator orig;
static double hook_ms[H_N];
static int hook_calls[H_N];
#define TIMED(h, call)                                                                     \
    do {                                                                                   \
        double t_ = 1e3 * now();                                                           \
        call;                                                                              \
        hook_ms[h] += 1e3 * now() - t_, hook_calls[h]++;                                   \
    } while (0)
static void w_apply(const void *c, const double *x, double *y)
{
    TIMED(H_APPLY, orig.apply(c, x, y));
}
static void w_apply_t(const void *c, const double *r, double *g)
{
    TIMED(H_APPLY_T, orig.apply_t(c, r, g));
}
static void w_column(const void *c, int j, double *col) { TIMED(H_COLUMN, orig.column(c, j, col)); }
static int w_colnorms(const void *c, const double *w, double *cn, double *s, size_t len)
{
    int r = 0;
    TIMED(H_COLNORMS, r = orig.colnorms(c, w, cn, s, len));
    return r;
}
static void w_columns(const void *c, const int *js, int n, double *cols, size_t ld)
{
    TIMED(H_COLUMNS, orig.columns(c, js, n, cols, ld));
}
static void w_rows(const void *c, const int *is, int n, double *rows, size_t ld)
{
    TIMED(H_ROWS, orig.rows(c, is, n, rows, ld));
}
static int w_gram(const void *c, const double *w, const int *js, int nf, int n, double *G,
                  size_t ldg, double *s, size_t len, int fresh)
{
    int r = 0;
    TIMED(H_GRAM, r = orig.gram_cols(c, w, js, nf, n, G, ldg, s, len, fresh));
    return r;
}
static int w_grad(const void *c, const double *w, const double *b, const double *x, double *g,
                  int fresh)
{
    int r = 0;
    TIMED(H_GRAD, r = orig.gradient(c, w, b, x, g, fresh));
    return r;
}

static void hooks_wrap(nnls_operator *op)
{
    orig = *op;
    op->apply = w_apply, op->apply_t = w_apply_t, op->column = w_column;
    op->colnorms = orig.colnorms ? w_colnorms : NULL;
    op->columns = orig.columns ? w_columns : NULL;
    op->rows = orig.rows ? w_rows : NULL;
    op->gram_cols = orig.gram_cols ? w_gram : NULL;
    op->gradient = orig.gradient ? w_grad : NULL;
}

/* "hooks_<solve> <name>:<calls>:<ms> ..." for the hooks called since the last report. */
static void hooks_report(const char *solve)
{
    printf("hooks_%s", solve);
    for (int h = 0; h < H_N; h++)
        if (hook_calls[h] > 0)
            printf(" %s:%d:%.1f", hook_name[h], hook_calls[h], hook_ms[h]);
    printf("\n");
    memset(hook_ms, 0, sizeof hook_ms);
    memset(hook_calls, 0, sizeof hook_calls);
}

/* The pieces of a warm re-solve on the factored Gram (core/sopn.h sopn_state), each timed
 * alone after the solves above: the 120 rows of a 40-cache stroke (sop_rows, for nnls's
 * column-norm update), the state brought to weights changed in those rows, the gradient
 * hook (kept Sᵀ W² b, and fresh), one exact residual + gradient pass through apply /
 * apply_t for comparison, and one batch of 64 entering columns' Gram (gram_cols); the
 * repeatable ones as the best of 5 (the machine is shared). */
/* FNV-1a of the levels' bytes: the same answer bit for bit across builds */
static uint64_t x_hash(const double *x, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    const unsigned char *p = (const unsigned char *)x;
    for (size_t i = 0; i < n * sizeof *x; i++)
        h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

static void phases(lux_engine *e)
{
    const lux_venue *v = &e->venue;
    size_t m = (size_t)e->m, n = (size_t)e->n;
    enum { NR = 120, NE = 64 };
    uint32_t rows[NR];
    uint32_t nr = 0;
    for (size_t i = 0; i < m && nr < NR; i++) /* painted rows first, then any */
        if (e->w[i] != e->gst.wg[i] || e->targets.painted[i % v->ncaches])
            rows[nr++] = (uint32_t)i;
    for (size_t i = 0; nr < NR && i < m; i++)
        rows[nr++] = (uint32_t)i;
    double *R = malloc(NR * n * sizeof *R), *g = malloc(n * sizeof *g);
    double *G = malloc((n + NE) * NE * sizeof *G), *scr = malloc((m + n) * sizeof *scr);
    double t0, t_rows = 1e30;
    for (int rep = 0; rep < 5; rep++) { /* the best of 5: the machine is shared */
        t0 = 1e3 * now();
        sop_rows(v, rows, nr, R, n);
        double t = 1e3 * now() - t0;
        t_rows = t < t_rows ? t : t_rows;
    }
    double t_cols[2] = {1e30, 1e30}; /* 8 and 64 columns formed (the QR's panels) */
    double *F = malloc(64 * m * sizeof *F);
    for (int rep = 0; rep < 6; rep++) {
        uint32_t cj[64], cnt = rep % 2 ? 64 : 8;
        for (uint32_t s = 0; s < cnt; s++)
            cj[s] = (uint32_t)((s * 31 + (uint32_t)rep) % n);
        t0 = 1e3 * now();
        sop_columns(v, SOP_ALL, cj, cnt, F, m);
        double t = 1e3 * now() - t0;
        t_cols[rep % 2] = t < t_cols[rep % 2] ? t : t_cols[rep % 2];
    }
    free(F);
    printf("phase_columns_ms %.2f (8) %.2f (64)\n", t_cols[0], t_cols[1]);
    sopn_state_update(&e->gst, v, e->gu, e->w);
    for (uint32_t r = 0; r < nr; r++) /* a stroke's weights */
        e->w[rows[r]] *= 1.25;
    unsigned long upd = e->gst.update_count;
    double t_upd = 1e30;
    for (int rep = 0; rep < 5; rep++) { /* the stroke's rows up, down, up, ... */
        for (uint32_t r = 0; rep > 0 && r < nr; r++)
            e->w[rows[r]] *= rep % 2 ? 0.8 : 1.25;
        t0 = 1e3 * now();
        sopn_state_update(&e->gst, v, e->gu, e->w);
        double t = 1e3 * now() - t0;
        t_upd = t < t_upd ? t : t_upd;
    }
    t0 = 1e3 * now();
    sopn_state_gradient(&e->gst, v, e->gu, e->w, e->b, e->x, g, 1);
    double t_gfresh = 1e3 * now() - t0;
    double t_grad = 1e30;
    for (int rep = 0; rep < 5; rep++) {
        t0 = 1e3 * now();
        sopn_state_gradient(&e->gst, v, e->gu, e->w, e->b, e->x, g, 0);
        double t = 1e3 * now() - t0;
        t_grad = t < t_grad ? t : t_grad;
    }
    t0 = 1e3 * now();
    sop_light(v, SOP_ALL, e->x, scr);
    for (size_t i = 0; i < m; i++)
        scr[i] = e->w[i] * e->w[i] * (e->b[i] - scr[i]);
    sop_light_t(v, SOP_ALL, scr, g);
    double t_pass = 1e3 * now() - t0;
    int js[512], nf = 0;
    for (size_t j = 0; j < n && nf < 448; j++)
        if (e->x[j] > 0)
            js[nf++] = (int)j;
    int c = 0;
    for (size_t j = 0; j < n && c < NE; j++)
        if (e->x[j] == 0)
            js[nf + c++] = (int)j;
    double t_gram = 1e30;
    int ok = 0;
    for (int rep = 0; rep < 5; rep++) {
        t0 = 1e3 * now();
        ok = e->op.gram_cols(e->op.ctx, e->w, js, nf, c, G, (size_t)(nf + c), scr, m, 0);
        double t = 1e3 * now() - t0;
        t_gram = t < t_gram ? t : t_gram;
    }
    printf("phase_rows_ms %.2f (%u rows)\nphase_state_update_ms %.2f (by rows: %d of 5)\n"
           "phase_gradient_fresh_ms %.2f\nphase_gradient_ms %.2f\nphase_exact_pass_ms %.2f\n"
           "phase_gram_cols_ms %.2f (%d free, %d entering, ok %d)\n",
           t_rows, nr, t_upd, (int)(e->gst.update_count - upd), t_gfresh, t_grad, t_pass,
           t_gram, nf, c, ok);
    size_t nzb = 0;
    for (size_t i = 0; i < m; i++)
        nzb += e->w[i] * e->b[i] != 0;
    printf("state_fresh %lu\nstate_updates %lu\nrows_wb_nonzero %zu of %zu\n",
           e->gst.fresh_count, e->gst.update_count, nzb, m);
    printf("atb_fresh %lu\natb_updates %lu\n", e->gst.atb_fresh_count,
           e->gst.atb_update_count);
    free(R), free(g), free(G), free(scr);
}

int main(int argc, char **argv)
{
    /* the Gram columns from S's factors are the solver's default; no-gram-cols measures
     * the steps without them (only columns formed before may enter) */
    int off = argc == 3 && strcmp(argv[2], "no-gram-cols") == 0;
    if (argc != 2 && !off) {
        fprintf(stderr, "usage: bench_lowrank VENUE.lpv [no-gram-cols]\n");
        return 2;
    }
    lux_engine e;
    lux_diag d;
    memset(&d, 0, sizeof d);
    double t0 = (1e3 * now());
    lux_status s = engine_start(&e, argv[1], NULL, &d);
    if (s != LUX_OK) {
        fprintf(stderr, "%s: %s: %s\n", argv[1], d.section, d.msg);
        return 1;
    }
    double t_start = (1e3 * now()) - t0;
    if (off)
        nnls_gram_from_factors(e.ws, 0);
    hooks_wrap(&e.op);
    const lux_venue *v = &e.venue;
    printf("form %s\nrank %u\nrank_error %.3g\n", v->s_form == LUX_S_LOWRANK ? "lowrank" : "dense",
           v->s_rank, (double)v->s_rank_error);
    printf("caches %u\nchannels %u\nluminaires %u\n", v->ncaches, v->nchannels, v->nlum);
    printf("s_bytes %zu\narena_bytes %llu\nbudget_bytes %llu\nstart_ms %.1f\n", sop_bytes(v),
           (unsigned long long)e.need.total, (unsigned long long)e.budget, t_start);
    uint32_t np = paint_up(&e, 0, 4000, 3, 300.0);
    double mu = 1e-6 * engine_mu_scale(&e, 0);
    engine_result r;
    t0 = (1e3 * now());
    double c0 = cpu_ms();
    s = engine_solve(&e, mu, 0, 0, 0, &r);
    double cold = (1e3 * now()) - t0, cold_cpu = cpu_ms() - c0;
    printf("painted %u\ncold_status %d\ncold_ms %.1f\ncold_iterations %d\ncold_used %u\n"
           "cold_mean_lux %.6g\n", np, (int)s, cold, r.nn.iterations, r.used, mean_painted(&e));
    printf("cold_free %d\ncold_refactorizations %d\ncold_cpu_ms %.1f\n", r.nn.nfree,
           r.nn.refactorizations, cold_cpu);
    hooks_report("cold");
    /* one stroke: a small patch of the painted floor asks for more */
    memcpy(e.x0, e.x, (size_t)e.n * sizeof(double));
    uint32_t ns = paint_up(&e, 3 * np / 2, 40, 1, 450.0);
    t0 = (1e3 * now());
    c0 = cpu_ms();
    s = engine_solve(&e, mu, 0, 0, 1, &r);
    double warm = (1e3 * now()) - t0, warm_cpu = cpu_ms() - c0;
    printf("stroke %u\nwarm_status %d\nwarm_ms %.1f\nwarm_iterations %d\nwarm_used %u\n"
           "warm_mean_lux %.6g\nwarm_cpu_ms %.1f\nwarm_fast %d\nwarm_kkt %.3g\n", ns, (int)s,
           warm, r.nn.iterations, r.used, mean_painted(&e), warm_cpu, r.nn.fast, r.nn.kkt_max);
    printf("warm_exact_passes %d\nwarm_hook_passes %d\n", r.nn.exact_passes, r.nn.hook_passes);
    printf("warm_x_hash %016llx\n", (unsigned long long)x_hash(e.x, (size_t)e.n));
    /* the post-solve light of x came from the solver's last apply (sopn_state_light) */
    printf("warm_light_kept %d\n",
           e.gst_mem != NULL && sopn_state_light(&e.gst, v, e.x, e.scr));
    hooks_report("warm");
    /* a gentler stroke: the importance of those 40 caches a little up (the same lit set
     * as a rule: nnls_reweight's fast path, warm_fast 1 above says whether it served) */
    memcpy(e.x0, e.x, (size_t)e.n * sizeof(double));
    uint32_t nn = paint_up(&e, 3 * np / 2, 40, 1, 450.0);
    for (uint32_t c = 0, seen = 0, done = 0; c < e.targets.ncaches && done < nn; c++)
        if (e.venue.caches[c].n[e.venue.up] > 0.9f && seen++ >= 3 * np / 2)
            e.targets.importance[c] = 1.001, done++;
    t0 = (1e3 * now());
    c0 = cpu_ms();
    s = engine_solve(&e, mu, 0, 0, 1, &r);
    double nudge = (1e3 * now()) - t0, nudge_cpu = cpu_ms() - c0;
    printf("nudge_status %d\nnudge_ms %.1f\nnudge_cpu_ms %.1f\nnudge_fast %d\nnudge_kkt %.3g\n"
           "nudge_iterations %d\n", (int)s, nudge, nudge_cpu, r.nn.fast, r.nn.kkt_max,
           r.nn.iterations);
    printf("nudge_exact_passes %d\nnudge_hook_passes %d\n", r.nn.exact_passes, r.nn.hook_passes);
    hooks_report("nudge");
    if (e.gst_mem != NULL)
        phases(&e);
    engine_stop(&e);
    return 0;
}
