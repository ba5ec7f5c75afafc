/* The polish pass of the NNLS solver (nnls.h, "The polish pass"): residuals in
 * compensated arithmetic, bound columns judged by their projected gradients, one column
 * entering at a time. */
#include "nnls_int.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* One step of the compensated residual on two rows: r - a x = s + (e - pe) exactly, with
 * a x = p + pe (Dekker's split of a and x; no FMA, and -std=c11 contracts none) and
 * r - p = s + e (Knuth's two-sum). */
static inline void acc_step(v2d a, double xv, double xh, double xl, v2d *r, v2d *c)
{
    const v2d split = {134217729.0, 134217729.0}; /* 2^27 + 1 */
    v2d vx = {xv, xv}, vh = {xh, xh}, vl = {xl, xl};
    v2d t = split * a, ah = t - (t - a), al = a - ah, p = a * vx;
    v2d pe = ((ah * vh - p) + ah * vl + al * vh) + al * vl;
    v2d s = *r - p, bb = s - *r, e = (*r - (s - bb)) - (p + bb);
    *r = s;
    *c += e - pe;
}

/* r = bt - At x as nnls_residual(), but as if summed in twice the precision (Ogita, Rump and
 * Oishi's Dot2): |error| <= eps |r_i| + n^2 eps^2 (|b_i| + |A_i| |x|). For the polish. */
void nnls_residual_acc(nnls_workspace *ws, const double *x)
{
    const int m = ws->m, n = ws->n;
    double *r = ws->r, *c = ws->s;
    memcpy(r, ws->b, (size_t)m * sizeof(double));
    memset(c, 0, (size_t)m * sizeof(double));
    int *nz = ws->tmpi, cnt = 0, at = 0; /* an operator's columns: a panel at a time */
    for (int j = 0; j < n; j++) {
        if (x[j] == 0)
            continue;
        const double *a = ws->A ? ws->A + (size_t)j * (size_t)ws->lda : NULL;
        if (ws->op) { /* the formed column (the panel is free between additions) */
            if (at == cnt) {
                cnt = at = 0;
                for (int t = j; t < n && cnt < ws->blk; t++)
                    if (x[t] != 0)
                        nz[cnt++] = t;
                nnls_op_columns(ws, nz, cnt, ws->panel, (size_t)ws->M);
            }
            a = ws->panel + (size_t)at++ * (size_t)ws->M;
        }
        double t = 134217729.0 * x[j], xh = t - (t - x[j]), xl = x[j] - xh;
        int i = 0;
        for (; i + 2 <= m; i += 2) {
            v2d ri = ld2(r + i), ci = ld2(c + i);
            acc_step(ld2(a + i), x[j], xh, xl, &ri, &ci);
            st2(r + i, ri);
            st2(c + i, ci);
        }
        if (i < m) {
            v2d ai = {a[i], 0}, ri = {r[i], 0}, ci = {c[i], 0};
            acc_step(ai, x[j], xh, xl, &ri, &ci);
            r[i] = ri[0];
            c[i] = ci[0];
        }
    }
    for (int i = 0; i < m; i++)
        r[i] = ws->w ? ws->w[i] * (r[i] + c[i]) : r[i] + c[i];
    if (ws->M > m)
        for (int j = 0; j < n; j++)
            r[m + j] = -ws->smu * x[j];
}

/* Signed violation of column j at a bound for a gradient gj: > 0 means moving off the
 * bound lowers the objective. -INF for columns that cannot move. */
static double off_bound(const nnls_workspace *ws, int j, double gj)
{
    if (ws->cnorm[j] == 0 || ws->state[j] == ST_FREE)
        return -INFINITY;
    if (ws->state[j] == ST_UPPER)
        return -gj;
    return upper(ws, j) > 0 ? gj : -INFINITY;
}

/* y (= Qᵀ r, in ws->vec) from the current r; returns ||y[0:k]||, how far r is from the
 * free set's least-squares residual. */
static double qtr_top(nnls_workspace *ws)
{
    double *y = ws->vec;
    memcpy(y, ws->r, (size_t)ws->M * sizeof(double));
    nnls_apply_history(ws, y, (size_t)ws->M, 1);
    return nnls_norm2(y, ws->k);
}

/* After the main pass (r, g plain and current): can the polish change anything? A column
 * at a bound is out of it only if g_j + ||at_j|| ||y_top|| <= -tau_j: its gradient, moved
 * by all that an error in x_F can move it and by its own rounding, still points into the
 * bound, so its projected gradient (see polish) cannot violate. y_top = Q_Fᵀ r = R⁻ᵀ g_F
 * (At_F = Q [R; 0]) costs k^2 / 2 here; rounding can only make it larger, never skip. */
int nnls_polish_worthwhile(nnls_workspace *ws, double bnorm, double afro)
{
    /* A column whose W part is exactly zero, at its lower bound, is out of it too: at_j =
     * sqrt(mu) e_{m+j}, and the free columns' span has no entry in row m + j (j is not
     * among them), so q_j = at_j and p_j = at_jᵀ r = -mu x_j = 0, never > tau'_j. In
     * floating point too when the QR's reflections touch no row m + j (their support is
     * rows [0, m) and m + F while every pivot row is below m); else its p_j is rounding
     * of zero. Such columns are luminaires that light no weighted row. */
    double sc = nnls_kkt_scale(ws, bnorm, afro), top = -1;
    for (int j = 0; j < ws->n; j++) {
        double v = off_bound(ws, j, ws->g[j]);
        if (v == -INFINITY || (ws->wzero[j] && ws->state[j] == ST_LOWER && !ws->zero_rule_off))
            continue; /* a zero W part at 0: p_j = -mu x_j = 0 (nnls.h) */
        if (top < 0)
            top = nnls_free_top(ws, ws->z);
        if (!(v + ws->cnorm[j] * top <= -sc * ws->cnorm[j]))
            return 1;
    }
    return 0;
}

/* Best column to enter by its projected gradient p_j = q_jᵀ y_tail (q_j: Qᵀ at_j below row
 * k, the part of the column the free ones do not reach), against tau'_j; -1 if none. */
static int polish_pick(nnls_workspace *ws, double tol)
{
    const int M = ws->M, k = ws->k;
    const double *y = ws->vec, dep = NNLS_DEP_TOL * DBL_EPSILON;
    double top = nnls_norm2(y, k), best = 0;
    int nc = 0, pick = -1;
    for (int j = 0; j < ws->n && k < M; j++)
        if (!ws->banned[j] &&
            off_bound(ws, j, ws->g[j]) + ws->cnorm[j] * top > -tol * ws->cnorm[j])
            ws->cand[nc++] = j;
    for (int off = 0; off < nc; off += ws->blk) {
        int c = nc - off < ws->blk ? nc - off : ws->blk;
        nnls_stacked_columns(ws, ws->cand + off, c, ws->panel, (size_t)M);
        nnls_apply_history(ws, ws->panel, (size_t)M, c);
        for (int s = 0; s < c; s++) {
            const double *q = ws->panel + (size_t)s * (size_t)M + k;
            int j = ws->cand[off + s];
            double d = nnls_norm2(q, M - k), pj = off_bound(ws, j, nnls_dot(q, y + k, M - k));
            if (pj > tol * ws->cnorm[j] && d > dep * ws->cnorm[j] && pj / d > best) {
                best = pj / d; /* the square root of the decrease j alone would give */
                pick = j;
            }
        }
    }
    return pick;
}

/* The polish pass (nnls.h): residuals compensated, one column at a time entering by its
 * projected gradient, at most 2n + 10 changes; kept only if the objective has not grown
 * (else x is put back). Returns 1 if stopped by the cap; on 0, ws->r and ws->g are those
 * of x. */
int nnls_polish(nnls_workspace *ws, double bnorm, double afro, int cap, int *iter)
{
    const int n = ws->n, pcap = cap - *iter > 2 * n + 10 ? *iter + 2 * n + 10 : cap;
    double *x = ws->x, f0 = -1, f = 0;
    int capped = 0;
    ws->precise = 1;
    memcpy(ws->xkeep, x, (size_t)n * sizeof(double));
    memset(ws->banned, 0, (size_t)n);
    for (;;) {
        nnls_residual(ws, x);
        nnls_gradient(ws, x);
        qtr_top(ws);
        f = nnls_norm2(ws->r, ws->M);
        if (f0 < 0)
            f0 = f;
        if (!(f < INFINITY)) /* the split overflowed (|a x| near DBL_MAX / 2^27): stop */
            break;
        double tol = NNLS_KKT_TOL * DBL_EPSILON * (f + nnls_kkt_scale(ws, bnorm, afro));
        int j = polish_pick(ws, tol);
        if (j < 0)
            break;
        if (*iter >= pcap) {
            capped = 1;
            break;
        }
        if (ws->k >= ws->kcap) { /* the free-set bound: keep what the pass reached */
            ws->free_capped = 1;
            break;
        }
        int refacts = ws->refacts;
        nnls_add_columns(ws, &j, 1, 0.0);
        (*iter)++;
        if (nnls_inner_loop(ws, pcap, iter, ws->refacts == refacts)) {
            capped = 1;
            break;
        }
        if (ws->state[j] == ST_FREE)
            memset(ws->banned, 0, (size_t)n);
        else
            ws->banned[j] = 1; /* numerically no descent */
    }
    ws->precise = 0;
    if (capped) {
        nnls_residual(ws, x);
        f = nnls_norm2(ws->r, ws->M);
    }
    int undo = !(f <= f0 && f < INFINITY);
    if (undo) { /* rounding made it worse, or no figure: undo */
        memcpy(x, ws->xkeep, (size_t)n * sizeof(double));
        ws->resumable = 0; /* the states below no longer match the QR */
        for (int j = 0; j < n; j++)
            ws->state[j] = x[j] == 0 ? ST_LOWER : (x[j] == upper(ws, j) ? ST_UPPER : ST_FREE);
        nnls_residual(ws, x);
        capped = 0;
    }
    if (capped || undo)
        nnls_gradient(ws, x);
    return capped && *iter >= cap; /* the pass's own budget is no failure */
}
