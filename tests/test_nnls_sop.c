/* The solver on factored S (nnls_solve_op over core/sopn.h) against the solver on the
 * same S expanded to a dense double A (columns formed once by sop_column, which
 * test_sop checks against the contract): the same active set, objectives within 1e-9
 * relative, and the KKT conditions of the operator's answer checked on the expansion in
 * long double. Families, in factored form (sparse direct part + rank-k U C): random with
 * a planted sparse solution, weights, bounds and mu; noisy targets (many columns at
 * zero); tight clusters (direct part of near-identical luminaires, conditions 1e5..1e10,
 * 2..50 luminaires) with a smooth low-rank bounce; and the free-set bound. */
#include "harness.h"
#include "sop_fixture.h"
#include "../core/nnls.h"
#include "../core/sop.h"
#include "../core/sopn.h"

#include <float.h>

static unsigned char *gblock;
static size_t gblock_size = 96u << 20;

/* KKT violation / tau_j of x on the dense A (as test_nnls's kkt_ratio, long double). */
static double kkt_ld(const nnls_problem *p, const double *x)
{
    int m = p->m, n = p->n;
    long double *r = calloc((size_t)m, sizeof *r), bn = 0, af = 0, xn = 0;
    long double *cn = calloc((size_t)n, sizeof *cn);
    for (int i = 0; i < m; i++) {
        long double wi = p->w ? p->w[i] : 1.0L, s = p->b[i];
        for (int j = 0; j < n; j++)
            s -= (long double)p->A[(size_t)i + (size_t)j * (size_t)m] * x[j];
        r[i] = wi * wi * s;
        bn += wi * wi * (long double)p->b[i] * p->b[i];
    }
    for (int j = 0; j < n; j++) {
        long double c = p->mu;
        for (int i = 0; i < m; i++) {
            long double wi = p->w ? p->w[i] : 1.0L, a = p->A[(size_t)i + (size_t)j * (size_t)m];
            c += wi * wi * a * a;
        }
        cn[j] = sqrtl(c);
        af += c;
        xn += (long double)x[j] * x[j];
    }
    long double scale = NNLS_KKT_TOL * DBL_EPSILON * (sqrtl(bn) + sqrtl(af) * sqrtl(xn));
    double worst = 0;
    for (int j = 0; j < n; j++) {
        long double g = -(long double)p->mu * x[j];
        for (int i = 0; i < m; i++)
            g += (long double)p->A[(size_t)i + (size_t)j * (size_t)m] * r[i];
        double uj = p->u ? p->u[j] : INFINITY;
        long double v = uj == 0 ? 0 : x[j] == 0 ? (g > 0 ? g : 0)
                                    : x[j] == uj ? (g < 0 ? -g : 0) : fabsl(g);
        double q = v == 0 ? 0.0 : (double)(v / (scale * cn[j]));
        worst = q > worst ? q : worst;
    }
    free(r);
    free(cn);
    return worst;
}

static int state_of(double xj, double uj) { return xj == 0 ? 0 : (xj == uj ? 2 : 1); }

typedef struct pair_out {
    nnls_result ro, rd;
    lux_status so, sd;
    double *xo, *xd;
} pair_out;

/* Solve venue v's problem (b, w, u, mu) on the operator and on its expansion; checks. */
static void solve_pair(const lux_venue *v, const double *b, const double *w, const double *u,
                       double mu, int kmax, pair_out *o)
{
    int m = (int)(v->nchannels * v->ncaches), n = (int)v->nlum;
    double *A = calloc((size_t)m * (size_t)n, sizeof *A);
    for (int j = 0; j < n; j++)
        sop_column(v, SOP_ALL, (uint32_t)j, A + (size_t)j * (size_t)m);
    o->xo = calloc((size_t)n, sizeof(double));
    o->xd = calloc((size_t)n, sizeof(double));
    lux_arena a;
    arena_init(&a, gblock, gblock_size, 0);
    nnls_workspace *wso, *wsd;
    CHECK_EQ_INT(nnls_workspace_init_free(&wso, &a, m, n, kmax), LUX_OK);
    CHECK_EQ_INT(nnls_workspace_init(&wsd, &a, m, n), LUX_OK);
    nnls_operator op;
    sopn_operator(v, &op);
    nnls_problem po = {m, n, NULL, m, b, w, u, mu}, pd = {m, n, A, m, b, w, u, mu};
    o->so = nnls_solve_op(wso, &po, &op, NULL, o->xo, &o->ro);
    o->sd = nnls_solve(wsd, &pd, NULL, o->xd, &o->rd);
    if (kmax >= n) {
        CHECK_EQ_INT(o->so, o->sd);
        /* 1e-9 relative, with a floor at the rounding level of a consistent problem's
         * zero objective: (NNLS_KKT_TOL eps ||W b||)^2 */
        double bb = 0;
        for (int i = 0; i < m; i++)
            bb += (w ? w[i] * w[i] : 1.0) * b[i] * b[i];
        double fl = NNLS_KKT_TOL * DBL_EPSILON;
        CHECK_NEAR(o->ro.objective, o->rd.objective, 1e-9 * o->rd.objective + fl * fl * bb);
        int diff = 0;
        for (int j = 0; j < n; j++)
            diff += state_of(o->xo[j], u ? u[j] : INFINITY) !=
                    state_of(o->xd[j], u ? u[j] : INFINITY);
        CHECK_EQ_INT(diff, 0);
        CHECK_EQ_INT(o->ro.nfree, o->rd.nfree);
        double k = kkt_ld(&pd, o->xo);
        if (!(k <= 1.0))
            fprintf(stderr, "  kkt %.3g (m %d n %d mu %g)\n", k, m, n, mu);
        CHECK(k <= 1.0);
        CHECK_EQ_INT(o->ro.free_capped, 0);
    }
    free(A);
}

static void pair_free(pair_out *o) { free(o->xo), free(o->xd); }

/* Planted problem on a random factored venue: b = S x* (+ noise), x* sparse in (0, 1). */
static void random_family(uint32_t nch, uint32_t k, double fill, int kind, uint64_t seed)
{
    sopf f;
    sopf_make(&f, 60, nch, 24, k, fill, seed);
    lux_venue *v = &f.lo;
    int m = (int)(nch * 60), n = 24;
    double *x = calloc((size_t)n, sizeof *x), *b = calloc((size_t)m, sizeof *b);
    double *w = calloc((size_t)m, sizeof *w), u[24];
    for (int j = 0; j < n; j++) {
        x[j] = sopf_u01(&f.rng) < 0.4 ? 0.1 + 0.8 * sopf_u01(&f.rng) : 0.0;
        u[j] = kind & 1 ? 0.6 : 1.0;
    }
    sop_light(v, SOP_ALL, x, b);
    for (int i = 0; i < m; i++) {
        if (kind & 2) /* noisy: many columns pushed to zero */
            b[i] *= 0.5 + sopf_u01(&f.rng);
        w[i] = 0.2 + sopf_u01(&f.rng);
    }
    double mu = kind & 4 ? 0.05 : 0.0;
    pair_out o;
    solve_pair(v, b, (kind & 2) ? w : NULL, (kind & 1) ? u : NULL, mu, n, &o);
    pair_free(&o);
    free(x), free(b), free(w);
    sopf_free(&f);
}

TEST(factored_random_families)
{
    for (int kind = 0; kind < 8; kind++) {
        random_family(3, 4, 0.3, kind, 10 + (uint64_t)kind);
        random_family(1, 2, 0.6, kind, 20 + (uint64_t)kind);
    }
}

/* A tight cluster: n luminaires at spacing s over a line of m caches lighting it directly
 * (h / (h^2 + d^2)^1.5, kept where >= 1e-4 of the column's peak: the sparse part), plus a
 * smooth rank-2 bounce. Returns the condition of the expansion. */
static double cluster_family(int m, int n, double s, uint64_t seed, int bounded)
{
    sopf f;
    sopf_make(&f, (uint32_t)m, 1, (uint32_t)n, 2, 0.0, seed);
    lux_venue *v = &f.lo;
    double h = n > 10 ? 30.0 / n : 3.0;
    uint32_t nz = 0;
    for (int j = 0; j < n; j++) {
        v->sd_ptr[j] = nz;
        for (int i = 0; i < m; i++) {
            double d = -4.0 + 8.0 * i / (m - 1) - s * (j - 0.5 * (n - 1));
            double e = h / pow(h * h + d * d, 1.5), peak = 1.0 / (h * h);
            if (e >= 1e-4 * peak) {
                v->sd_idx[nz] = (uint32_t)i;
                v->sd_val[nz++] = (float)e;
            }
        }
    }
    v->sd_ptr[n] = nz;
    for (int i = 0; i < m; i++) { /* smooth bounce shapes, small */
        v->sb_U[i] = (float)(0.01 * (1.0 + 0.5 * cos(3.0 * i / m)));
        v->sb_U[m + i] = (float)(0.01 * (1.0 + 0.5 * sin(2.0 * i / m)));
    }
    double *x = calloc((size_t)n, sizeof *x), *b = calloc((size_t)m, sizeof *b);
    double *u = calloc((size_t)n, sizeof *u), *A = calloc((size_t)m * (size_t)n, sizeof *A);
    for (int j = 0; j < n; j++) {
        x[j] = 0.5 + sopf_u01(&f.rng);
        u[j] = 1.2;
        sop_column(v, SOP_ALL, (uint32_t)j, A + (size_t)j * (size_t)m);
    }
    sop_light(v, SOP_ALL, x, b);
    lux_arena a;
    arena_init(&a, gblock, gblock_size, 0);
    nnls_workspace *ws;
    double cond = 0;
    CHECK_EQ_INT(nnls_workspace_init(&ws, &a, m, n), LUX_OK);
    CHECK_EQ_INT(nnls_condest(ws, A, m, n, m, &cond), LUX_OK);
    pair_out o;
    solve_pair(v, b, NULL, bounded ? u : NULL, 0.0, n, &o);
    if (!bounded) /* consistent, every column free at the optimum (test_nnls's family) */
        CHECK_EQ_INT(o.ro.nfree, n);
    pair_free(&o);
    free(x), free(b), free(u), free(A);
    sopf_free(&f);
    return cond;
}

TEST(factored_clusters)
{
    const int ns[] = {2, 5, 10, 20, 50};
    const double sp[] = {3e-2, 3e-3, 1e-3};
    double lo = INFINITY, hi = 0;
    for (int a = 0; a < 5; a++)
        for (int t = 0; t < 3; t++) {
            int n = ns[a], m = n * 6 < 60 ? 60 : 4 * n;
            double s = sp[t] * (n > 10 ? 10.0 / n : 1.0);
            double c = cluster_family(m, n, s, 100 + (uint64_t)(a * 3 + t), t == 1);
            lo = c < lo ? c : lo;
            hi = c > hi ? c : hi;
        }
    printf("# cluster conditions %.3g .. %.3g\n", lo, hi);
    CHECK(lo < 1e6 && hi > 1e9); /* the family spans the range */
}

/* Rank-deficient S in factored form: luminaire 1 an exact copy of luminaire 0 (same direct
 * part, same C column), luminaire 3 luminaire 2 with its bounce scaled by 1 + 1e-9. The
 * answer is not unique, so only the objective (1e-9) and the KKT conditions on the
 * expansion are compared, not which twin carries the light. */
TEST(factored_duplicates)
{
    for (int t = 0; t < 4; t++) {
        sopf f;
        sopf_make(&f, 50, 3, 12, 3, 0.0, 300 + (uint64_t)t);
        lux_venue *v = &f.lo;
        uint32_t nz = 0, k = v->s_rank;
        for (uint32_t j = 0; j < 12; j++) { /* direct parts: j and its twin alike */
            v->sd_ptr[j] = nz;
            uint32_t src = j == 1 ? 0 : (j == 3 ? 2 : j);
            for (uint32_t i = 0; i < 50; i++)
                if ((i * 7 + src * 13) % 5 == 0) {
                    v->sd_idx[nz] = i;
                    v->sd_val[nz++] = (float)(20.0 + (double)((i + 3 * src) % 11));
                }
        }
        v->sd_ptr[12] = nz;
        v->lum[1] = v->lum[0], v->lum[3] = v->lum[2];
        for (uint32_t q = 0; q < k; q++) {
            v->sb_C[1 * k + q] = v->sb_C[q];
            v->sb_C[3 * k + q] = (float)((double)v->sb_C[2 * k + q] * (1.0 + 1e-9));
        }
        double x[12], b[150], w[150];
        for (int j = 0; j < 12; j++)
            x[j] = j % 2 ? 0.0 : 0.3 + 0.05 * j;
        sop_light(v, SOP_ALL, x, b);
        for (int i = 0; i < 150; i++)
            b[i] *= t & 1 ? 1.0 + 0.2 * sopf_u01(&f.rng) : 1.0, w[i] = 1.0 + (i % 3);
        int m = 150, n = 12;
        double *A = calloc((size_t)m * (size_t)n, sizeof *A);
        for (int j = 0; j < n; j++)
            sop_column(v, SOP_ALL, (uint32_t)j, A + (size_t)j * (size_t)m);
        double xo[12], xd[12], u[12];
        for (int j = 0; j < n; j++)
            u[j] = 0.8;
        lux_arena a;
        arena_init(&a, gblock, gblock_size, 0);
        nnls_workspace *wso, *wsd;
        CHECK_EQ_INT(nnls_workspace_init(&wso, &a, m, n), LUX_OK);
        CHECK_EQ_INT(nnls_workspace_init(&wsd, &a, m, n), LUX_OK);
        nnls_operator op;
        sopn_operator(v, &op);
        nnls_problem po = {m, n, NULL, m, b, t & 2 ? w : NULL, u, 0.0};
        nnls_problem pd = {m, n, A, m, b, t & 2 ? w : NULL, u, 0.0};
        nnls_result ro, rd;
        CHECK_EQ_INT(nnls_solve_op(wso, &po, &op, NULL, xo, &ro), LUX_OK);
        CHECK_EQ_INT(nnls_solve(wsd, &pd, NULL, xd, &rd), LUX_OK);
        double bb = 0, fl = NNLS_KKT_TOL * DBL_EPSILON;
        for (int i = 0; i < m; i++)
            bb += (t & 2 ? w[i] * w[i] : 1.0) * b[i] * b[i];
        CHECK_NEAR(ro.objective, rd.objective, 1e-9 * rd.objective + fl * fl * bb);
        CHECK(kkt_ld(&pd, xo) <= 1.0);
        free(A);
        sopf_free(&f);
    }
}

/* The free-set bound: a problem whose optimum has more free columns than kmax stops at
 * the bound, feasible, flagged, no worse than x = 0, and LUX_ENOCONV. */
TEST(free_set_bound)
{
    sopf f;
    sopf_make(&f, 80, 3, 30, 5, 0.5, 77);
    int m = 240, n = 30;
    double x[30], *b = calloc((size_t)m, sizeof *b);
    for (int j = 0; j < n; j++)
        x[j] = 0.2 + 0.5 * sopf_u01(&f.rng);
    sop_light(&f.lo, SOP_ALL, x, b);
    pair_out o;
    solve_pair(&f.lo, b, NULL, NULL, 0.0, 8, &o);
    CHECK_EQ_INT(o.ro.free_capped, 1);
    CHECK_EQ_INT(o.so, LUX_ENOCONV);
    CHECK(o.ro.nfree <= 8);
    double bb = 0;
    for (int i = 0; i < m; i++)
        bb += b[i] * b[i];
    CHECK(o.ro.objective < bb);
    for (int j = 0; j < n; j++)
        CHECK(o.xo[j] >= 0);
    CHECK_EQ_INT(o.rd.free_capped, 0);
    CHECK_EQ_INT(o.rd.nfree, n);
    CHECK(nnls_workspace_bytes_free(m, n, 8) < nnls_workspace_bytes(m, n));
    pair_free(&o);
    free(b);
    sopf_free(&f);
}

/* nnls_resolve after a few rows' targets change: the same answer as a fresh solve of
 * the new problem (active set, objective, KKT on the expansion); refused when the
 * weights are not the last solve's. */
TEST(resolve_after_retargeting)
{
    sopf f;
    sopf_make(&f, 120, 3, 30, 4, 0.3, 9);
    lux_venue *v = &f.lo;
    int m = 360, n = 30;
    double x0[30], *b = calloc((size_t)m, sizeof *b), *w = calloc((size_t)m, sizeof *w);
    double u[30], *xr = calloc((size_t)n, sizeof *xr), *xf = calloc((size_t)n, sizeof *xf);
    for (int j = 0; j < n; j++)
        x0[j] = j % 3 == 0 ? 0.5 * sopf_u01(&f.rng) : 0.0, u[j] = 1.0;
    sop_light(v, SOP_ALL, x0, b);
    for (int i = 0; i < m; i++)
        w[i] = i < 90 ? 1.0 : 0.05, b[i] = i < 90 ? 1.3 * b[i] : b[i];
    lux_arena a;
    arena_init(&a, gblock, gblock_size, 0);
    nnls_workspace *ws1, *ws2;
    CHECK_EQ_INT(nnls_workspace_init(&ws1, &a, m, n), LUX_OK);
    CHECK_EQ_INT(nnls_workspace_init(&ws2, &a, m, n), LUX_OK);
    nnls_operator op;
    sopn_operator(v, &op);
    nnls_problem p = {m, n, NULL, m, b, w, u, 1e-4};
    nnls_result r1, r2;
    CHECK_EQ_INT(nnls_solve_op(ws1, &p, &op, NULL, xr, &r1), LUX_OK);
    for (int round = 0; round < 3; round++) {
        for (int i = 10 + 7 * round; i < 20 + 7 * round; i++)
            b[i] *= round == 1 ? 0.3 : 1.8; /* a stroke: rows retargeted, weights kept */
        CHECK_EQ_INT(nnls_resolve(ws1, &p, &op, NULL, xr, &r1), LUX_OK);
        CHECK_EQ_INT(nnls_solve_op(ws2, &p, &op, NULL, xf, &r2), LUX_OK);
        int diff = 0;
        for (int j = 0; j < n; j++)
            diff += state_of(xr[j], 1.0) != state_of(xf[j], 1.0);
        CHECK_EQ_INT(diff, 0);
        CHECK_REL(r1.objective, r2.objective, 1e-9);
        CHECK(r1.kkt_max <= 1.0);
    }
    nnls_problem q = p;
    q.w = NULL; /* other weights: the QR is not theirs */
    CHECK_EQ_INT(nnls_resolve(ws1, &q, &op, NULL, xr, &r1), LUX_EINVAL);
    CHECK_EQ_INT(nnls_resolve(ws1, &p, &op, NULL, xf, &r1), LUX_EINVAL); /* another x */
    free(b), free(w), free(xr), free(xf);
    sopf_free(&f);
}

/* An operator over sopn's that counts the columns it forms. */
typedef struct counting_op {
    nnls_operator in;
    long formed;
} counting_op;
static counting_op *g_count;
static void cnt_apply(const void *ctx, const double *x, double *y)
{
    g_count->in.apply(ctx, x, y);
}
static void cnt_apply_t(const void *ctx, const double *r, double *g)
{
    g_count->in.apply_t(ctx, r, g);
}
static void cnt_column(const void *ctx, int j, double *col)
{
    g_count->formed++;
    g_count->in.column(ctx, j, col);
}
static void cnt_columns(const void *ctx, const int *js, int c, double *cols, size_t ld)
{
    g_count->formed += c;
    g_count->in.columns(ctx, js, c, cols, ld);
}
static void cnt_rows(const void *ctx, const int *is, int c, double *rows, size_t ld)
{
    g_count->in.rows(ctx, is, c, rows, ld);
}

/* nnls_keep_columns: a sequence of solves on one workspace (targets and weights changing,
 * weights up and down, a row's weight to 0; the history capped so that the QR's
 * reflections evict kept columns and the QR is rebuilt) gives bit for bit the levels
 * of each problem solved on a fresh workspace, while forming fewer columns. */
TEST(kept_columns_across_solves)
{
    sopf f;
    sopf_make(&f, 150, 3, 40, 5, 0.3, 13);
    lux_venue *v = &f.lo;
    int m = 450, n = 40;
    double x0[40], u[40], *b = calloc((size_t)m, sizeof *b), *w = calloc((size_t)m, sizeof *w);
    double *xk = calloc((size_t)n, sizeof *xk), *xf = calloc((size_t)n, sizeof *xf);
    for (int j = 0; j < n; j++)
        x0[j] = j % 2 == 0 ? 0.6 * sopf_u01(&f.rng) : 0.0, u[j] = 1.0;
    sop_light(v, SOP_ALL, x0, b);
    for (int i = 0; i < m; i++)
        w[i] = i < 120 ? 1.0 : 0.05;
    counting_op ck, cf;
    sopn_operator(v, &ck.in);
    sopn_operator(v, &cf.in);
    nnls_operator opk = {ck.in.ctx, cnt_apply, cnt_apply_t, cnt_column, ck.in.colnorms,
                         cnt_columns, cnt_rows, NULL, NULL};
    nnls_operator opf = opk;
    ck.formed = cf.formed = 0;
    long fresh_total = 0;
    lux_arena a;
    arena_init(&a, gblock, gblock_size, 0);
    nnls_workspace *wk, *wf;
    CHECK_EQ_INT(nnls_workspace_init(&wk, &a, m, n), LUX_OK);
    nnls_keep_columns(wk, 1);
    for (int round = 0; round < 5; round++) {
        for (int i = 30 * round; i < 30 * round + 25; i++) /* a stroke */
            b[i] *= round % 2 ? 0.4 : 1.7, w[i] = round == 2 ? 0.01 : 1.0 + 0.5 * round;
        w[200 + round] = 0.0; /* a row that no longer counts */
        w[300 + round] = 3.0; /* and one that counts more */
        nnls_problem p = {m, n, NULL, m, b, w, u, round == 3 ? 0.0 : 1e-5};
        nnls_result rk, rf;
        nnls_debug_limit_history(wk, n + 3 + round, 0);
        g_count = &ck;
        CHECK_EQ_INT(nnls_solve_op(wk, &p, &opk, NULL, xk, &rk), LUX_OK);
        arena_init(&a, gblock + (16u << 20), gblock_size - (16u << 20), 0);
        CHECK_EQ_INT(nnls_workspace_init(&wf, &a, m, n), LUX_OK);
        nnls_debug_limit_history(wf, n + 3 + round, 0);
        g_count = &cf;
        cf.formed = 0;
        CHECK_EQ_INT(nnls_solve_op(wf, &p, &opf, NULL, xf, &rf), LUX_OK);
        fresh_total += cf.formed;
        CHECK(memcmp(xk, xf, (size_t)n * sizeof *xk) == 0);
        CHECK_EQ_INT(rk.iterations, rf.iterations);
        CHECK(rk.nfree > 3);
        CHECK(rk.kkt_max <= 1.0);
    }
    printf("# columns formed: %ld kept across solves, %ld on fresh workspaces\n", ck.formed, fresh_total);
    CHECK(ck.formed < fresh_total);
    free(b), free(w), free(xk), free(xf);
    sopf_free(&f);
}

/* Two workspaces for m x n from gblock: ws keeping its columns (for nnls_reweight), wf
 * plain (the cold solve to compare with). */
static void reweight_pair(int m, int n, nnls_workspace **ws, nnls_workspace **wf)
{
    lux_arena a;
    arena_init(&a, gblock, gblock_size, 0);
    CHECK_EQ_INT(nnls_workspace_init(ws, &a, m, n), LUX_OK);
    CHECK_EQ_INT(nnls_workspace_init(wf, &a, m, n), LUX_OK);
    nnls_keep_columns(*ws, 1);
}

/* nnls_reweight after a few rows' weights change a little: on a well-conditioned free set
 * the fast path (the reweighted Gram) gives what a fresh workspace gives (the same states,
 * objective 1e-9 relative, KKT); on a consistent b (every column at a bound has gradient
 * ~0, so the polish might enter one) it goes on with the polish on a rebuilt QR, the same
 * answer; with two near-twin free columns (the Gram's condition about 1e12) its guard
 * refuses, x stays as it was, and nnls_solve_op then solves it; a dark patch on 15 rows
 * that count 30 times more changes the free set (11 -> 5 free), which the steps in the
 * Gram space reach from the kept columns (fast = 3), the same answer again; and with two
 * luminaires lighting nothing (zero columns, mu > 0) the fast path still serves (fast = 1)
 * where, with the polish pre-check's zero-column rule off, it goes on to the polish on a
 * rebuilt QR (fast = 2) for the same answer. */
TEST(reweight_fast_path_and_guard)
{
    for (int kind = 0; kind < 5; kind++) {
        int twin = kind == 2, dark = kind == 3, zero = kind == 4;
        sopf f;
        sopf_make(&f, 50, 3, 12, 3, 0.0, 500);
        lux_venue *v = &f.lo;
        uint32_t nz = 0, k = v->s_rank;
        for (uint32_t j = 0; j < 12; j++) { /* twin: column 3 is column 2 but for 1e-6 of S_b */
            v->sd_ptr[j] = nz;
            uint32_t src = twin && j == 3 ? 2 : j;
            for (uint32_t i = 0; i < 50 && !(zero && j >= 10); i++)
                if ((i * 7 + src * 13) % 5 == 0) {
                    v->sd_idx[nz] = i;
                    v->sd_val[nz++] = (float)(20.0 + (double)((i + 3 * src) % 11));
                }
        }
        v->sd_ptr[12] = nz;
        if (twin) {
            v->lum[3] = v->lum[2];
            for (uint32_t q = 0; q < k; q++)
                v->sb_C[3 * k + q] = v->sb_C[2 * k + q] * (float)(1.0 + 1.0 / 1024 / 1024);
        }
        for (uint32_t q = 0; zero && q < 2 * k; q++) /* 10 and 11 light nothing */
            v->sb_C[10 * k + q] = 0.0f;
        int m = 150, n = 12;
        double x0[12], u[12], b[150], w[150], x[12], xf[12], xs[12];
        for (int j = 0; j < n; j++)
            x0[j] = j % 3 == 1 ? 0.0 : 0.2 + 0.03 * j, u[j] = 1.0;
        sop_light(v, SOP_ALL, x0, b);
        for (int i = 0; i < m; i++)
            b[i] *= 1.0 + (kind % 4 ? 0.0 : 0.01 * sopf_u01(&f.rng)), w[i] = 1.0 + (i % 3);
        nnls_workspace *ws, *wf;
        reweight_pair(m, n, &ws, &wf);
        nnls_operator op;
        sopn_operator(v, &op);
        nnls_problem p = {m, n, NULL, m, b, w, u, kind % 4 ? 0.0 : 1e-6};
        nnls_result r, rf, rz;
        CHECK_EQ_INT(nnls_solve_op(ws, &p, &op, NULL, x, &r), LUX_OK);
        CHECK(r.nfree > 3 && r.fast == 0);
        double xz[12];
        if (zero) { /* the same on a workspace without the rule */
            nnls_debug_zero_rule(wf, 0);
            nnls_keep_columns(wf, 1);
            CHECK_EQ_INT(nnls_solve_op(wf, &p, &op, NULL, xz, &rz), LUX_OK);
            CHECK(x[10] == 0 && x[11] == 0);
        }
        CHECK(!twin || (x[2] > 0 && x[3] > 0)); /* both twins free */
        for (int i = 40; i < 44; i++) /* a stroke: four rows count a little more */
            w[i] *= 1.001;
        for (int i = 30; dark && i < 45; i++) /* or a dark patch that counts much more */
            b[i] = 0.0, w[i] *= 30.0;
        memcpy(xs, x, sizeof x);
        lux_status st = nnls_reweight(ws, &p, &op, NULL, x, &r);
        if (zero) {
            CHECK_EQ_INT(nnls_reweight(wf, &p, &op, NULL, xz, &rz), LUX_OK);
            CHECK_EQ_INT(rz.fast, 2); /* without the rule the polish looks worthwhile */
            for (int j = 0; j < n; j++)
                CHECK_EQ_INT(state_of(xz[j], u[j]), state_of(x[j], u[j]));
            CHECK_REL(rz.objective, r.objective, 1e-12);
            nnls_debug_zero_rule(wf, 1);
            nnls_keep_columns(wf, 0);
        }
        CHECK_EQ_INT(nnls_solve_op(wf, &p, &op, NULL, xf, &rf), LUX_OK);
        if (twin) {
            CHECK_EQ_INT(st, LUX_EINVAL);
            CHECK_EQ_INT(r.fast, -1); /* the guard, not the checks, refused */
            CHECK(memcmp(x, xs, sizeof x) == 0);
            CHECK_EQ_INT(nnls_reweight(ws, &p, &op, NULL, x, &r), LUX_EINVAL); /* R spent */
            CHECK_EQ_INT(nnls_solve_op(ws, &p, &op, NULL, x, &r), LUX_OK);
            CHECK_EQ_INT(r.fast, 0);
        } else {
            CHECK_EQ_INT(st, LUX_OK);
            CHECK_EQ_INT(r.fast, kind % 4 == 0 ? 1 : (kind == 1 ? 2 : 3));
            CHECK(!dark || r.iterations > 0); /* the dark patch: levels leave the free set */
        }
        for (int j = 0; j < n; j++)
            CHECK_EQ_INT(state_of(x[j], u[j]), state_of(xf[j], u[j]));
        double bb = 0, fl = NNLS_KKT_TOL * DBL_EPSILON; /* consistent b: rounding's floor */
        for (int i = 0; i < m; i++)
            bb += w[i] * w[i] * b[i] * b[i];
        CHECK_NEAR(r.objective, rf.objective, 1e-9 * rf.objective + fl * fl * bb);
        double *A = calloc((size_t)m * (size_t)n, sizeof *A);
        for (int j = 0; j < n; j++)
            sop_column(v, SOP_ALL, (uint32_t)j, A + (size_t)j * (size_t)m);
        nnls_problem pd = p;
        pd.A = A;
        CHECK(r.kkt_max <= 1.0 && kkt_ld(&pd, x) <= 1.0);
        free(A);
        sopf_free(&f);
    }
}

/* sopn_gram_reweight: the Gram of some columns for one set of weights, updated by the rows
 * whose weight changed (up, down, to 0), equals the Gram computed for the new weights;
 * and sopn_gram_cols going on from it with new columns equals it too. */
TEST(gram_reweight_equals_fresh)
{
    sopf f;
    sopf_make(&f, 60, 3, 14, 4, 0.4, 21);
    const lux_venue *v = &f.lo;
    int m = 180, js[10] = {0, 3, 4, 7, 8, 9, 11, 12, 13, 2}, rows[9];
    double w0[180], w1[180], K0[16], K1[16], G0[100], G1[100], s0[80], s1[80], kscr[64];
    for (int i = 0; i < m; i++)
        w0[i] = w1[i] = 0.1 + sopf_u01(&f.rng);
    for (int r = 0; r < 9; r++) {
        rows[r] = 7 + 19 * r;
        w1[rows[r]] = r % 3 == 0 ? 0.0 : (r % 3 == 1 ? 3.0 * w0[rows[r]] : 0.5 * w0[rows[r]]);
    }
    sopn_weighted_gram(v, NULL, w0, K0, kscr, 64);
    sopn_mirror(K0, 4);
    sopn_weighted_gram(v, NULL, w1, K1, kscr, 64);
    sopn_mirror(K1, 4);
    CHECK_EQ_INT(sopn_gram_cols(v, K0, w0, js, 6, 0, G0, 10, s0, 80), 1);
    CHECK_EQ_INT(sopn_gram_reweight(v, w1, w0, rows, 9, js, 6, G0, 10, s0, 80), 1);
    CHECK_EQ_INT(sopn_gram_cols(v, K1, w1, js, 10, 6, G0, 10, s0, 80), 1); /* 4 more */
    CHECK_EQ_INT(sopn_gram_cols(v, K1, w1, js, 10, 0, G1, 10, s1, 80), 1);
    double gmax = 0;
    for (int t = 0; t < 100; t++)
        gmax = fmax(gmax, fabs(G1[t]));
    for (int b = 0; b < 10; b++)
        for (int a = 0; a < 10; a++)
            CHECK_NEAR(G0[b * 10 + a], G1[b * 10 + a], 1e-12 * gmax);
    CHECK_EQ_INT(sopn_gram_reweight(&f.de, w1, w0, rows, 9, js, 6, G0, 10, s0, 80), 0);
    sopf_free(&f);
}

/* Column norms from the factors (Gram of U) equal the formed columns' norms. */
TEST(colnorms_from_factors)
{
    sopf f;
    sopf_make(&f, 50, 3, 12, 4, 0.4, 5);
    double w[150], c[12], col[150], scratch[16];
    for (int i = 0; i < 150; i++)
        w[i] = 0.1 + sopf_u01(&f.rng);
    CHECK_EQ_INT(sopn_colnorms(&f.lo, w, c, scratch, 16), 1);
    for (uint32_t j = 0; j < 12; j++) {
        sop_column(&f.lo, SOP_ALL, j, col);
        double s = 0;
        for (int i = 0; i < 150; i++)
            s += w[i] * w[i] * col[i] * col[i];
        CHECK_REL(c[j], sqrt(s), 1e-12);
    }
    CHECK_EQ_INT(sopn_colnorms(&f.lo, w, c, scratch, 15), 0); /* k^2 = 16 needed */
    CHECK_EQ_INT(sopn_colnorms(&f.de, w, c, scratch, 16), 0); /* dense: formed instead */
    sopf_free(&f);
}

/* The operator's Gram-column hook (sopn_gram_border through sopn_operator_gram): on a
 * factored venue with a direct part and weights off the common one in some rows, its
 * columns a_tᵀ W² a_j equal those of the formed columns (1e-12 relative), with Uᵀ U kept
 * (sopn_gram) and with none, and again for other columns with the last call's K (fresh
 * 0); it refuses a dense venue and a scratch too small. */
TEST(gram_hook_equals_formed)
{
    sopf f;
    sopf_make(&f, 60, 3, 14, 4, 0.4, 33);
    const lux_venue *v = &f.lo;
    enum { M = 180, NF = 5, C = 4, NN = NF + C };
    int js[NN] = {1, 4, 6, 9, 12, 0, 3, 13, 7};
    double w[M], gu[16], gs[16], G[C * NN], cols[NN * M], scratch[128];
    for (int i = 0; i < M; i++)
        w[i] = i % 7 == 3 ? 0.1 + 3.0 * sopf_u01(&f.rng) : 1.5; /* painted rows off 1.5 */
    sopn_gram(v, gu, gs, 16);
    for (int t = 0; t < NN; t++)
        sop_column(v, SOP_ALL, (uint32_t)js[t], cols + (size_t)t * M);
    sopn_ctx ctx;
    nnls_operator op;
    sopn_operator_gram(&ctx, v, gu, &op);
    for (int call = 0; call < 3; call++) { /* Uᵀ U kept; none; K of the last call again */
        ctx.gu = call == 0 ? gu : NULL;
        if (call == 2) /* other columns in other places, fresh 0: K is the last call's */
            for (int t = 0; t < NN; t++) {
                js[t] = (js[t] + 5) % 14;
                sop_column(v, SOP_ALL, (uint32_t)js[t], cols + (size_t)t * M);
            }
        memset(G, 0, sizeof G);
        CHECK_EQ_INT(op.gram_cols(op.ctx, w, js, NF, C, G, NN, scratch, 128, call < 2), 1);
        for (int s = 0; s < C; s++)
            for (int t = 0; t <= NF + s; t++) {
                double g = 0, ga = 0;
                for (int i = 0; i < M; i++) {
                    const double *at = cols + (size_t)t * M, *aj = cols + (size_t)(NF + s) * M;
                    double e = w[i] * w[i] * at[i] * aj[i];
                    g += e, ga += fabs(e);
                }
                CHECK_NEAR(G[s * NN + t], g, 1e-12 * ga);
            }
    }
    CHECK_EQ_INT(op.gram_cols(op.ctx, w, js, NF, C, G, NN, scratch, 16 + 4 * 10 - 1, 1), 0);
    CHECK_EQ_INT(sopn_gram_border(&f.de, gu, w, js, NF, C, G, NN, scratch, 128, 1), 0);
    nnls_operator plain;
    sopn_operator(v, &plain);
    CHECK(plain.gram_cols == NULL);
    sopf_free(&f);
}

/* A dense operator (columns of a matrix held here) with a gradient hook: g = Ah_ᵀ W² (b -
 * Ah x) from Ah, the matrix itself (exact) or a copy with relative 1e-9 noise in every
 * entry (a hook whose state is slightly off: its own optimum is not the problem's). */
typedef struct dense_op {
    int m, n;
    const double *A, *Ah;
} dense_op;
static void dop_apply(const void *ctx, const double *x, double *y)
{
    const dense_op *d = ctx;
    for (int i = 0; i < d->m; i++)
        y[i] = 0;
    for (int j = 0; j < d->n; j++)
        for (int i = 0; i < d->m; i++)
            y[i] += d->A[(size_t)j * (size_t)d->m + (size_t)i] * x[j];
}
static void dop_apply_t(const void *ctx, const double *r, double *g)
{
    const dense_op *d = ctx;
    for (int j = 0; j < d->n; j++) {
        g[j] = 0;
        for (int i = 0; i < d->m; i++)
            g[j] += d->A[(size_t)j * (size_t)d->m + (size_t)i] * r[i];
    }
}
static void dop_column(const void *ctx, int j, double *col)
{
    const dense_op *d = ctx;
    memcpy(col, d->A + (size_t)j * (size_t)d->m, (size_t)d->m * sizeof *col);
}
static void dop_rows(const void *ctx, const int *is, int c, double *rows, size_t ld)
{
    const dense_op *d = ctx;
    for (int s = 0; s < c; s++)
        for (int j = 0; j < d->n; j++)
            rows[(size_t)s * ld + (size_t)j] = d->A[(size_t)j * (size_t)d->m + (size_t)is[s]];
}
static int g_hook_calls, g_hook_refuse;
static int dop_gradient(const void *ctx, const double *w, const double *b, const double *x,
                        double *g, int fresh)
{
    const dense_op *d = ctx;
    static double r[512];
    (void)fresh;
    if (g_hook_refuse)
        return 0; /* a hook that cannot (its state not there): the solver goes on without */
    g_hook_calls++;
    for (int i = 0; i < d->m; i++) {
        double s = b[i], wi = w ? w[i] : 1.0;
        for (int j = 0; j < d->n; j++)
            s -= d->Ah[(size_t)j * (size_t)d->m + (size_t)i] * x[j];
        r[i] = wi * wi * s;
    }
    for (int j = 0; j < d->n; j++) {
        g[j] = 0;
        for (int i = 0; i < d->m; i++)
            g[j] += d->Ah[(size_t)j * (size_t)d->m + (size_t)i] * r[i];
    }
    return 1;
}

enum { HM = 150, HN = 12 }; /* the dense hook problems' sizes */

/* The dense hook problem of f: A's columns (HM x HN, allocated), An (if not NULL) A with
 * relative 1e-9 noise, u, b0 (x0's light with 1% noise) and w0. Returns A. */
static double *hook_problem(sopf *f, double *An, double *u, double *b0, double *w0)
{
    double *A = calloc((size_t)HM * HN, sizeof *A), x0[HN];
    for (int j = 0; j < HN; j++)
        sop_column(&f->lo, SOP_ALL, (uint32_t)j, A + (size_t)j * HM);
    for (size_t t = 0; An && t < (size_t)HM * HN; t++)
        An[t] = A[t] * (1.0 + 1e-9 * (2.0 * sopf_u01(&f->rng) - 1.0));
    for (int j = 0; j < HN; j++)
        x0[j] = j % 3 == 1 ? 0.0 : 0.2 + 0.03 * j, u[j] = 1.0;
    sop_light(&f->lo, SOP_ALL, x0, b0);
    for (int i = 0; i < HM; i++)
        b0[i] *= 1.0 + 0.01 * sopf_u01(&f->rng), w0[i] = 1.0 + (i % 3);
    return A;
}

/* Solve the hook problem on the operator over A (its gradient hook over Ah when hook),
 * a stroke (four rows count a little more; dark 1: a patch of 15 rows goes dark and counts
 * 30 times more; 2: the last 30 rows are asked for 1), nnls_reweight into x, r, checked
 * against the cold solve on a fresh workspace without the hook: the same states,
 * objective 1e-9 relative, KKT (also in long double on A). refuse: the hook refuses;
 * early: nnls_debug_early_exit. */
static void hook_reweight(const double *A, const double *Ah, const double *b0,
                          const double *w0, const double *u, int dark, int hook, int refuse,
                          int early, double *x, nnls_result *r)
{
    double b[HM], w[HM], xc[HN];
    memcpy(b, b0, sizeof b), memcpy(w, w0, sizeof w);
    dense_op d = {HM, HN, A, Ah};
    nnls_operator op = {&d, dop_apply, dop_apply_t, dop_column, NULL, NULL, dop_rows,
                        NULL, hook ? dop_gradient : NULL};
    nnls_operator plain = op;
    plain.gradient = NULL;
    nnls_workspace *ws, *wc;
    reweight_pair(HM, HN, &ws, &wc);
    nnls_debug_early_exit(ws, early);
    nnls_problem p = {HM, HN, NULL, HM, b, w, u, 1e-6};
    nnls_result rc;
    CHECK_EQ_INT(nnls_solve_op(ws, &p, &op, NULL, x, r), LUX_OK);
    CHECK(r->nfree > 3 && r->hook_passes == 0);
    for (int i = 40; i < 44; i++) /* a stroke: four rows count a little more */
        w[i] *= 1.001;
    for (int i = 30; dark == 1 && i < 45; i++) /* or a dark patch that counts much more */
        b[i] = 0.0, w[i] *= 30.0;
    for (int i = 120; dark == 2 && i < HM; i++) /* or a bright patch on the last 30 rows */
        b[i] = 1.0;
    g_hook_calls = 0;
    g_hook_refuse = refuse;
    CHECK_EQ_INT(nnls_reweight(ws, &p, &op, NULL, x, r), LUX_OK);
    g_hook_refuse = 0;
    CHECK_EQ_INT(nnls_solve_op(wc, &p, &plain, NULL, xc, &rc), LUX_OK);
    CHECK_EQ_INT(r->hook_passes, g_hook_calls);
    for (int j = 0; j < HN; j++)
        CHECK_EQ_INT(state_of(x[j], u[j]), state_of(xc[j], u[j]));
    CHECK_REL(r->objective, rc.objective, 1e-9);
    nnls_problem pd = p;
    pd.A = A;
    CHECK(r->kkt_max <= 1.0 && kkt_ld(&pd, x) <= 1.0);
}

/* nnls_reweight proposing with the operator's gradient hook (nnls.h): for a stroke the
 * free set survives (fast = 1) and one that changes it (a dark patch, fast = 3), on a dense
 * operator without the hook, with an exact hook and with a perturbed one, the answer is
 * the cold solve's (fresh workspace, no hook): the same states, objective 1e-9 relative,
 * KKT (also in long double on the matrix). The exact hook takes one exact pass (the
 * acceptance) where the operator alone takes more; the perturbed hook is refuted by the
 * exact test and more exact passes follow, with the same path and answer; a hook that
 * refuses leaves the operator's passes as they are without one. */
TEST(reweight_gradient_hook)
{
    for (int dark = 0; dark < 2; dark++) {
        sopf f;
        sopf_make(&f, 50, 3, 12, 3, 0.3, 700);
        double *An = calloc((size_t)HM * HN, sizeof *An), u[HN], b0[HM], w0[HM];
        double *A = hook_problem(&f, An, u, b0, w0);
        int passes[4], hooks[4], fast[4];
        for (int kind = 0; kind < 4; kind++) { /* no hook, exact, perturbed, refusing */
            double x[HN];
            nnls_result r;
            hook_reweight(A, kind == 2 ? An : A, b0, w0, u, dark, kind != 0, kind == 3, 1, x,
                          &r);
            passes[kind] = r.exact_passes, hooks[kind] = r.hook_passes, fast[kind] = r.fast;
        }
        printf("# gradient hook, %s stroke: exact passes %d / %d / %d (hook calls %d / %d), "
               "fast %d / %d / %d (no hook / exact hook / perturbed)\n",
               dark ? "dark" : "mild", passes[0], passes[1], passes[2], hooks[1], hooks[2],
               fast[0], fast[1], fast[2]);
        CHECK_EQ_INT(fast[0], dark ? 3 : 1);
        CHECK_EQ_INT(fast[1], fast[0]);
        CHECK_EQ_INT(fast[2], fast[0]);
        CHECK_EQ_INT(fast[3], fast[0]);
        CHECK_EQ_INT(passes[3], passes[0]); /* refused: exactly the path without a hook */
        CHECK_EQ_INT(hooks[3], 0);
        CHECK_EQ_INT(hooks[0], 0);
        CHECK(hooks[1] > 0 && hooks[2] > 0);
        CHECK_EQ_INT(passes[1], 1);
        CHECK(passes[0] > passes[1]);
        CHECK(passes[2] > passes[1]);
        free(A), free(An);
        sopf_free(&f);
    }
}

/* nnls_reweight's early exit from its corrections (nnls.h, nnls_debug_early_exit): when
 * the stroke changes the free set (a dark patch), the corrections stop at the first
 * gradient that shows it (the free set's optimum leaves the box, or a column at a bound
 * violates by more than any correction can move it) and the Gram steps start from that
 * x and its gradient: fewer passes (exact + hook) than with the exit off, on the operator
 * alone and with an exact gradient hook, and the same answer as the cold solve and as
 * with the exit off (states, objective 1e-9 relative, KKT, also in long double). For a
 * mild stroke (the free set stays) the exit is not taken: the corrections run as with it
 * off, the same passes and bit for bit the same levels. */
TEST(reweight_early_exit)
{
    for (int dark = 0; dark < 2; dark++) {
        sopf f;
        sopf_make(&f, 50, 3, 12, 3, 0.3, 700);
        double u[HN], b0[HM], w0[HM], *A = hook_problem(&f, NULL, u, b0, w0);
        for (int hook = 0; hook < 2; hook++) {
            int total[2], fast[2];
            double xs[2][HN];
            for (int on = 0; on < 2; on++) {
                nnls_result r;
                hook_reweight(A, A, b0, w0, u, dark, hook, 0, on, xs[on], &r);
                total[on] = r.exact_passes + r.hook_passes, fast[on] = r.fast;
            }
            printf("# early exit, %s stroke, %s: passes %d (exit off) -> %d, fast %d\n",
                   dark ? "dark" : "mild", hook ? "exact hook" : "no hook", total[0], total[1],
                   fast[1]);
            CHECK_EQ_INT(fast[0], dark ? 3 : 1);
            CHECK_EQ_INT(fast[1], fast[0]);
            if (dark) {
                CHECK(total[1] < total[0]);
            } else {
                CHECK_EQ_INT(total[1], total[0]);
                CHECK(total[1] > 1); /* the corrections ran: more than the acceptance pass */
                CHECK(memcmp(xs[0], xs[1], sizeof xs[0]) == 0);
            }
        }
        free(A);
        sopf_free(&f);
    }
}

/* The other early exit: columns 10 and 11 light only the last 30 rows, which no free column
 * reaches, and sit at 0 (those rows ask for -0.1); a stroke asks those rows for 1 while four
 * others count a little more. The free set's gradients move a little (||U⁻ᵀ g_F|| small)
 * while columns 10 and 11 violate by far more than any correction of x_F can change: the
 * corrections stop at the first gradient (not one correction later, when x_F settles).
 * The cold solve's answer; fewer passes than with the exit off, without the hook and with
 * an exact one. */
TEST(reweight_early_exit_bound)
{
    double *A = calloc((size_t)HM * HN, sizeof *A), u[HN], x0[HN], b0[HM], w0[HM];
    uint64_t st = 99;
    for (int j = 0; j < HN; j++) {
        for (int i = j < 10 ? 0 : 120; i < (j < 10 ? 120 : HM); i++) {
            st = st * 6364136223846793005ull + 1442695040888963407ull;
            A[(size_t)j * HM + (size_t)i] = 0.1 + (double)(st >> 40) / (double)(1u << 24);
        }
        x0[j] = j < 10 ? 0.2 + 0.05 * j : 0.0, u[j] = 1.0;
    }
    for (int i = 0; i < HM; i++) {
        b0[i] = i < 120 ? 0.0 : -0.1, w0[i] = 1.0 + (i % 3);
        for (int j = 0; j < 10; j++)
            b0[i] += A[(size_t)j * HM + (size_t)i] * x0[j] * (1.0 + 0.01 * ((i * 7 + j) % 5));
    }
    for (int hook = 0; hook < 2; hook++) {
        int total[2], fast[2];
        for (int on = 0; on < 2; on++) {
            double x[HN];
            nnls_result r;
            hook_reweight(A, A, b0, w0, u, 2, hook, 0, on, x, &r);
            total[on] = r.exact_passes + r.hook_passes, fast[on] = r.fast;
            CHECK(x[10] > 0 && x[11] > 0); /* they entered */
        }
        printf("# early exit (bound column), %s: passes %d (exit off) -> %d, fast %d / %d\n",
               hook ? "exact hook" : "no hook", total[0], total[1], fast[0], fast[1]);
        CHECK_EQ_INT(fast[1], fast[0]);
        CHECK(fast[1] == 3 || fast[1] == 4);
        CHECK(total[1] < total[0]);
    }
    free(A);
}

int main(void)
{
    gblock = malloc(gblock_size);
    RUN(colnorms_from_factors);
    RUN(factored_random_families);
    RUN(factored_clusters);
    RUN(factored_duplicates);
    RUN(free_set_bound);
    RUN(resolve_after_retargeting);
    RUN(kept_columns_across_solves);
    RUN(reweight_fast_path_and_guard);
    RUN(gram_reweight_equals_fresh);
    RUN(gram_hook_equals_formed);
    RUN(reweight_gradient_hook);
    RUN(reweight_early_exit);
    RUN(reweight_early_exit_bound);
    free(gblock);
    return TEST_DONE();
}
