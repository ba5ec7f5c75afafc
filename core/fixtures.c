/* Greedy backward elimination over bounded NNLS: see fixtures.h. Invariant: position q of
 * the permuted A holds original column col[q]; positions [0, na) are the columns still
 * allowed, [na, n) the removed ones; during a removal step the used columns occupy
 * [0, k). Every swap moves A's column, u and x together, so the solve sees a consistent
 * problem, and undo() puts A back in the caller's order. */
#include "fixtures.h"

#include <math.h>
#include <string.h>

#define REFIT_DEFAULT 6

struct fix_workspace {
    int mcap, ncap;
    nnls_workspace *nnls;
    double *u;        /* (ncap) bounds by position */
    double *x;        /* (ncap) levels by position */
    double *xt;       /* (ncap) trial levels */
    double *x0;       /* (ncap) warm start */
    double *res;      /* (mcap) W (A x - b) */
    double *score;    /* (ncap) rise of switching a used column off */
    int *col;         /* (ncap) original column at each position */
    int *pick;        /* (ncap) used positions by score */
};

static size_t arr(size_t n, size_t elem) { return arena_need((n ? n : 1) * elem, 64); }

size_t fix_workspace_bytes(int m, int n)
{
    if (m < 1 || n < 1)
        return 0;
    size_t nn = (size_t)n, mm = (size_t)m;
    return arena_need(sizeof(fix_workspace), 64) +
           5 * arr(nn, sizeof(double)) + arr(mm, sizeof(double)) + 2 * arr(nn, sizeof(int));
}

lux_status fix_workspace_init(fix_workspace **out, lux_arena *a, int m, int n,
                              nnls_workspace *nnls)
{
    *out = NULL;
    if (m < 1 || n < 1)
        return LUX_EINVAL;
    fix_workspace *ws;
    lux_status s = arena_alloc(a, sizeof *ws, 64, (void **)&ws);
    if (s != LUX_OK)
        return s;
    memset(ws, 0, sizeof *ws);
    ws->mcap = m;
    ws->ncap = n;
    size_t nn = (size_t)n;
    double **dv[5] = {&ws->u, &ws->x, &ws->xt, &ws->x0, &ws->score};
    for (int i = 0; i < 5 && s == LUX_OK; i++)
        s = arena_alloc(a, nn * sizeof(double), 64, (void **)dv[i]);
    if (s == LUX_OK)
        s = arena_alloc(a, (size_t)m * sizeof(double), 64, (void **)&ws->res);
    if (s == LUX_OK)
        s = arena_alloc(a, nn * sizeof(int), 64, (void **)&ws->col);
    if (s == LUX_OK)
        s = arena_alloc(a, nn * sizeof(int), 64, (void **)&ws->pick);
    ws->nnls = nnls;
    if (s == LUX_OK && nnls == NULL)
        s = nnls_workspace_init(&ws->nnls, a, m, n);
    if (s == LUX_OK)
        *out = ws;
    return s;
}

typedef struct ctx {
    fix_workspace *ws;
    double *A;
    int m, lda;
    nnls_problem q;   /* the permuted problem; q.n set per solve */
    nnls_options opt;
    int solves;
    lux_status worst; /* LUX_ENOCONV once any solve hit its cap */
} ctx;

static void swap_pos(ctx *c, int i, int j)
{
    if (i == j)
        return;
    fix_workspace *ws = c->ws;
    double *ai = c->A + (size_t)i * (size_t)c->lda, *aj = c->A + (size_t)j * (size_t)c->lda;
    for (int r = 0; r < c->m; r++) {
        double t = ai[r];
        ai[r] = aj[r];
        aj[r] = t;
    }
    double t = ws->u[i]; ws->u[i] = ws->u[j]; ws->u[j] = t;
    t = ws->x[i]; ws->x[i] = ws->x[j]; ws->x[j] = t;
    int k = ws->col[i]; ws->col[i] = ws->col[j]; ws->col[j] = k;
}

/* Put every column back at its original position. */
static void undo(ctx *c, int n)
{
    for (int i = 0; i < n; i++)
        while (c->ws->col[i] != i)
            swap_pos(c, i, c->ws->col[i]);
}

/* Solve over positions [0, n) starting from x0 into xs. */
static lux_status solve(ctx *c, int n, const double *x0, double *xs, nnls_result *res)
{
    c->q.n = n;
    c->q.u = c->ws->u;
    c->opt.x0 = x0;
    c->solves++;
    lux_status s = nnls_solve(c->ws->nnls, &c->q, &c->opt, xs, res);
    if (s == LUX_ENOCONV)
        c->worst = LUX_ENOCONV;
    return s == LUX_ENOCONV ? LUX_OK : s;
}

static double used_tol(const double *x, int n)
{
    double mx = 0;
    for (int j = 0; j < n; j++)
        mx = fmax(mx, x[j]);
    return 1e-9 * fmax(1.0, mx);
}

/* Bring the used positions of [0, na) to the front; returns their count. */
static int gather_used(ctx *c, int na)
{
    const double tol = used_tol(c->ws->x, na);
    int k = 0;
    for (int j = 0; j < na; j++)
        if (c->ws->x[j] > tol)
            swap_pos(c, j, k++);
    return k;
}

/* Rise of switching used position j off without re-fitting:
 * ||W(r - x_j a_j)||^2 - ||W r||^2 - mu x_j^2 = x_j^2 (||W a_j||^2 - mu) - 2 x_j (W a_j).(W r)
 * (the mu term: the x_j^2 mu it held is gone), with res = W(Ax - b). */
static double switch_off_rise(const ctx *c, int j)
{
    const double *a = c->A + (size_t)j * (size_t)c->lda, *w = c->q.w, *res = c->ws->res;
    double aa = 0, ar = 0, xj = c->ws->x[j];
    for (int i = 0; i < c->m; i++) {
        double wa = (w ? w[i] : 1.0) * a[i];
        aa += wa * wa;
        ar += wa * res[i];
    }
    return xj * xj * (aa - c->q.mu) - 2 * xj * ar;
}

/* The objective with every level 0: ||W b||^2. */
static double dark(const nnls_problem *p)
{
    double f = 0;
    for (int i = 0; i < p->m; i++) {
        double v = (p->w ? p->w[i] : 1.0) * p->b[i];
        f += v * v;
    }
    return f;
}

static void residual(ctx *c, int n)
{
    const double *w = c->q.w, *b = c->q.b;
    double *res = c->ws->res;
    for (int i = 0; i < c->m; i++)
        res[i] = -b[i];
    for (int j = 0; j < n; j++) {
        double xj = c->ws->x[j];
        if (xj == 0)
            continue;
        const double *a = c->A + (size_t)j * (size_t)c->lda;
        for (int i = 0; i < c->m; i++)
            res[i] += xj * a[i];
    }
    if (w)
        for (int i = 0; i < c->m; i++)
            res[i] *= w[i];
}

/* The used position (of [0, k)) whose removal raises the objective least after re-fitting
 * over the other used columns, and that rise; the best `refit` by switch-off rise are
 * tried. */
static lux_status best_removal(ctx *c, int k, int na, int refit, int *best, double *rise,
                               double f)
{
    fix_workspace *ws = c->ws;
    residual(c, na);
    for (int j = 0; j < k; j++) {
        ws->score[j] = switch_off_rise(c, j);
        ws->pick[j] = j;
    }
    int t = refit < k ? refit : k;
    for (int a = 0; a < t; a++) { /* partial selection sort: the t lowest scores first */
        int lo = a;
        for (int b = a + 1; b < k; b++)
            if (ws->score[ws->pick[b]] < ws->score[ws->pick[lo]])
                lo = b;
        int tmp = ws->pick[a]; ws->pick[a] = ws->pick[lo]; ws->pick[lo] = tmp;
    }
    *best = -1;
    *rise = INFINITY;
    for (int a = 0; a < t; a++) {
        int j = ws->pick[a];
        double fj;
        if (k == 1) { /* nothing left to re-fit: all off */
            fj = dark(&c->q);
        } else {
            swap_pos(c, j, k - 1); /* j out of the first k-1 positions */
            for (int q = 0; q < k - 1; q++)
                ws->x0[q] = ws->x[q];
            nnls_result tr;
            lux_status s = solve(c, k - 1, ws->x0, ws->xt, &tr);
            swap_pos(c, j, k - 1);
            if (s != LUX_OK)
                return s;
            fj = tr.objective;
        }
        if (fj - f < *rise) {
            *rise = fj - f;
            *best = j;
        }
    }
    return LUX_OK;
}

lux_status fix_select(fix_workspace *ws, const nnls_problem *p, const fix_options *o,
                      double *x, int *removed, double *increase, fix_result *r)
{
    memset(r, 0, sizeof *r);
    if (ws == NULL || p == NULL || o == NULL || x == NULL || removed == NULL ||
        increase == NULL || p->A == NULL || p->n < 1 || p->n > ws->ncap || p->m < 1 ||
        p->m > ws->mcap || o->max_fixtures < 0 || !(o->cost >= 0) || !isfinite(o->cost))
        return LUX_EINVAL;
    const int n = p->n;
    ctx c;
    memset(&c, 0, sizeof c);
    c.ws = ws;
    c.A = (double *)(size_t)p->A; /* documented: the caller's A is writable */
    c.m = p->m;
    c.lda = p->lda;
    c.q = *p;
    if (o->nnls)
        c.opt = *o->nnls;
    for (int j = 0; j < n; j++) {
        ws->col[j] = j;
        ws->u[j] = p->u ? p->u[j] : INFINITY;
    }
    const int refit = o->refit > 0 ? o->refit : REFIT_DEFAULT;
    const int K = o->max_fixtures;

    nnls_result res;
    lux_status s = solve(&c, n, NULL, ws->x, &res);
    if (s != LUX_OK)
        return s;
    r->objective0 = res.objective;
    double f = res.objective;
    int na = n;
    int k = gather_used(&c, na);
    r->used0 = k;
    for (int step = 0; step < n && s == LUX_OK && k > 0; step++) {
        if (K > 0 ? k <= K && !(o->cost > 0) : !(o->cost > 0))
            break;
        int j;
        double rise;
        s = best_removal(&c, k, na, refit, &j, &rise, f);
        if (s != LUX_OK || j < 0)
            break;
        if ((K == 0 || k <= K) && !(rise < o->cost))
            break; /* within the cap and every removal costs more than a fixture */
        /* remove j for good: to the end of the allowed block, then re-solve warm */
        swap_pos(&c, j, k - 1);
        swap_pos(&c, k - 1, na - 1);
        removed[r->nremoved] = ws->col[na - 1];
        ws->x[na - 1] = 0;
        na--;
        if (na == 0) { /* every column removed: the dark answer */
            res.objective = dark(p);
            res.residual_norm = sqrt(res.objective);
            res.nfree = res.nupper = 0;
            increase[r->nremoved++] = res.objective - f;
            f = res.objective;
            k = 0;
            break;
        }
        for (int q = 0; q < na; q++)
            ws->x0[q] = ws->x[q];
        s = solve(&c, na, ws->x0, ws->x, &res);
        if (s != LUX_OK)
            break;
        increase[r->nremoved++] = res.objective - f;
        f = res.objective;
        k = gather_used(&c, na);
    }
    /* the answer in the caller's order; A restored */
    for (int q = na; q < n; q++)
        ws->x[q] = 0;
    undo(&c, n);
    for (int j = 0; j < n; j++)
        x[j] = ws->x[j];
    if (s != LUX_OK)
        return s;
    r->nnls = res;
    r->objective = f;
    r->used = k;
    r->solves = c.solves;
    return c.worst;
}
