/* Bounded weighted NNLS (see nnls.h): Lawson-Hanson / Stark-Parker BVLS on a left-looking
 * Householder QR of the free columns. The QR and its history are core/nnls_qr.c, the
 * polish pass core/nnls_polish.c, the condition estimate core/nnls_cond.c (shared
 * internals: core/nnls_int.h).
 * Invariants while solving: x is feasible (0 <= x <= u) after every step; the stored history (Householder reflections and Givens
 * chains, applied in order) is Qᵀ with Qᵀ At_F = [R; 0] for the free columns in position
 * order perm[0..k); the objective never increases. */
#include "nnls_int.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

/* ---------- sizing ---------- */

enum {
    F_SELF, F_VBUF, F_TAU, F_R, F_PANEL, F_GC, F_GS, F_OPS, F_R_, F_S, F_G, F_Z, F_CNORM,
    F_SCORE, F_VEC, F_XKEEP, F_STATE, F_PERM, F_CAND, F_TMPI, F_OUTL, F_BANNED, F_ISNEW,
    F_ACC, F_CSLOT, F_CCOL, F_WKEEP, F_C2KEEP, F_WZERO, F_COUNT
};

/* Panel width for a bound of kk free columns out of n: the plain workspace's NNLS_BLOCK,
 * narrower under a bound (the panel is blk columns of m + n doubles). */
static int ws_blk(int kk, int n)
{
    if (kk >= n)
        return NNLS_BLOCK;
    int b = kk / 8;
    return b < 4 ? 4 : (b > NNLS_BLOCK ? NNLS_BLOCK : b);
}

/* Sizes of each arena block for at most kmax free columns; 0 when m, n or kmax is
 * unusable. */
static int ws_sizes(int m, int n, int kmax, size_t sz[F_COUNT])
{
    if (m < 1 || n < 1 || kmax < 1 || m > (1 << 28) || n > (1 << 20))
        return 0;
    int kk = kmax < n ? kmax : n;
    size_t mm = (size_t)m, nn = (size_t)n, k2 = (size_t)kk, big = mm + nn, d = sizeof(double);
    size_t blk = (size_t)ws_blk(kk, n), slots = k2 + blk + k2 / 4 + 1;
    if (big > SIZE_MAX / d / slots || nn > SIZE_MAX / d / nn)
        return 0;
    size_t slots_max = 2 * k2 + 2 * blk, gcap = 64 * k2 + 64;
    sz[F_SELF] = sizeof(nnls_workspace);
    sz[F_VBUF] = big * slots * d;
    sz[F_TAU] = slots_max * d;
    sz[F_R] = k2 * k2 * d;
    sz[F_PANEL] = big * blk * d;
    sz[F_GC] = sz[F_GS] = gcap * d;
    sz[F_OPS] = (slots_max + gcap) * sizeof(nnls_op);
    sz[F_R_] = sz[F_VEC] = big * d;
    sz[F_S] = mm * d;
    sz[F_G] = sz[F_Z] = sz[F_CNORM] = sz[F_SCORE] = sz[F_XKEEP] = nn * d;
    sz[F_STATE] = sz[F_PERM] = sz[F_CAND] = sz[F_TMPI] = sz[F_OUTL] = nn * sizeof(int);
    sz[F_BANNED] = sz[F_ISNEW] = nn;
    sz[F_ACC] = NNLS_BLOCK;
    sz[F_CSLOT] = nn * sizeof(int);
    sz[F_CCOL] = slots_max * sizeof(int);
    sz[F_WKEEP] = mm * d;
    sz[F_C2KEEP] = nn * d;
    sz[F_WZERO] = nn;
    return 1;
}

size_t nnls_workspace_bytes_free(int m, int n, int kmax)
{
    size_t sz[F_COUNT];
    return ws_sizes(m, n, kmax, sz) ? arena_table_bytes(sz, F_COUNT, 64) : 0;
}

size_t nnls_workspace_bytes(int m, int n) { return nnls_workspace_bytes_free(m, n, n); }

lux_status nnls_workspace_init(nnls_workspace **out, lux_arena *a, int m, int n)
{
    return nnls_workspace_init_free(out, a, m, n, n);
}

lux_status nnls_workspace_init_free(nnls_workspace **out, lux_arena *a, int m, int n,
                                    int kmax)
{
    size_t sz[F_COUNT];
    *out = NULL;
    if (!ws_sizes(m, n, kmax, sz))
        return LUX_EINVAL;
    void *p[F_COUNT];
    lux_status st = arena_table_take(a, sz, F_COUNT, 64, p);
    if (st != LUX_OK)
        return st;
    nnls_workspace *ws = p[F_SELF];
    ws->mcap = m;
    ws->ncap = n;
    ws->kcap = kmax < n ? kmax : n;
    ws->blk = ws_blk(ws->kcap, n);
    ws->slots_max = 2 * ws->kcap + 2 * ws->blk;
    ws->gcap = 64 * ws->kcap + 64;
    ws->opcap = ws->slots_max + ws->gcap;
    ws->vlen = sz[F_VBUF] / sizeof(double);
    ws->vbuf = p[F_VBUF];
    ws->tau = p[F_TAU];
    ws->R = p[F_R];
    ws->panel = p[F_PANEL];
    ws->gc = p[F_GC];
    ws->gs = p[F_GS];
    ws->ops = p[F_OPS];
    ws->r = p[F_R_];
    ws->s = p[F_S];
    ws->g = p[F_G];
    ws->z = p[F_Z];
    ws->cnorm = p[F_CNORM];
    ws->score = p[F_SCORE];
    ws->vec = p[F_VEC];
    ws->xkeep = p[F_XKEEP];
    ws->state = p[F_STATE];
    ws->perm = p[F_PERM];
    ws->cand = p[F_CAND];
    ws->tmpi = p[F_TMPI];
    ws->outl = p[F_OUTL];
    ws->banned = p[F_BANNED];
    ws->isnew = p[F_ISNEW];
    ws->acc = p[F_ACC];
    ws->cslot = p[F_CSLOT];
    ws->ccol = p[F_CCOL];
    ws->wkeep = p[F_WKEEP];
    ws->c2keep = p[F_C2KEEP];
    ws->wzero = p[F_WZERO];
    ws->nslots = 0;
    ws->keep = 0;
    ws->use_hook = 1; /* nnls_gram_from_factors: on by default */
    ws->zero_rule_off = 0;
    nnls_cols_clear(ws);
    *out = ws;
    return LUX_OK;
}

/* ---------- kernels ---------- */

/* 2-norm of x (len): one pass of squares, redone with scaling only when the sum could
 * have overflowed or underflowed. */
void nnls_residual(nnls_workspace *ws, const double *x)
{
    const int m = ws->m, n = ws->n;
    if (ws->precise) {
        nnls_residual_acc(ws, x);
        return;
    }
    double *r = ws->r;
    if (ws->op) {
        ws->op->apply(ws->op->ctx, x, r);
        for (int i = 0; i < m; i++)
            r[i] = ws->b[i] - r[i];
    } else {
        memcpy(r, ws->b, (size_t)m * sizeof(double));
    }
    int nz[4], cnt = 0;
    for (int j = 0; j <= n && !ws->op; j++) {
        if (j < n && x[j] != 0)
            nz[cnt++] = j;
        if (cnt == 4 || (j == n && cnt > 0)) {
            const double *a[4];
            double xv[4] = {0, 0, 0, 0};
            for (int t = 0; t < 4; t++) {
                a[t] = ws->A + (size_t)nz[t < cnt ? t : 0] * (size_t)ws->lda;
                xv[t] = t < cnt ? x[nz[t]] : 0.0;
            }
            v2d x0 = {xv[0], xv[0]}, x1 = {xv[1], xv[1]}, x2 = {xv[2], xv[2]},
                x3 = {xv[3], xv[3]};
            int i = 0;
            for (; i + 2 <= m; i += 2)
                st2(r + i, ld2(r + i) - (x0 * ld2(a[0] + i) + x1 * ld2(a[1] + i)) -
                               (x2 * ld2(a[2] + i) + x3 * ld2(a[3] + i)));
            for (; i < m; i++)
                r[i] -= (xv[0] * a[0][i] + xv[1] * a[1][i]) + (xv[2] * a[2][i] + xv[3] * a[3][i]);
            cnt = 0;
        }
    }
    if (ws->w)
        for (int i = 0; i < m; i++)
            r[i] *= ws->w[i];
    if (ws->M > m)
        for (int j = 0; j < n; j++)
            r[m + j] = -ws->smu * x[j];
}

/* g = Atᵀ r = Aᵀ (W r_data) - mu x, from the residual just computed. */
void nnls_gradient(nnls_workspace *ws, const double *x)
{
    const int m = ws->m;
    const double *s = ws->r;
    if (ws->w) {
        for (int i = 0; i < m; i++)
            ws->s[i] = ws->w[i] * ws->r[i];
        s = ws->s;
    }
    ws->npass++;
    if (ws->op) {
        ws->op->apply_t(ws->op->ctx, s, ws->g);
        for (int j = 0; j < ws->n; j++)
            ws->g[j] -= ws->mu * x[j];
        return;
    }
    int j = 0;
    for (; j + 4 <= ws->n; j += 4) {
        const double *a0 = ws->A + (size_t)j * (size_t)ws->lda, *a1 = a0 + ws->lda;
        const double *a2 = a1 + ws->lda, *a3 = a2 + ws->lda;
        v2d s0 = {0, 0}, s1 = {0, 0}, s2 = {0, 0}, s3 = {0, 0};
        int i = 0;
        for (; i + 2 <= m; i += 2) {
            v2d si = ld2(s + i);
            s0 += si * ld2(a0 + i);
            s1 += si * ld2(a1 + i);
            s2 += si * ld2(a2 + i);
            s3 += si * ld2(a3 + i);
        }
        double d[4] = {hsum(s0), hsum(s1), hsum(s2), hsum(s3)};
        if (i < m) {
            d[0] += s[i] * a0[i];
            d[1] += s[i] * a1[i];
            d[2] += s[i] * a2[i];
            d[3] += s[i] * a3[i];
        }
        for (int t = 0; t < 4; t++)
            ws->g[j + t] = d[t] - ws->mu * x[j + t];
    }
    for (; j < ws->n; j++)
        ws->g[j] = nnls_dot(ws->A + (size_t)j * (size_t)ws->lda, s, m) - ws->mu * x[j];
}

/* y (M) = Qᵀ r with r = bt - At x recomputed from x and A (have_r: ws->r already is). */
static void fresh_qtr(nnls_workspace *ws, const double *x, double *y, int have_r)
{
    if (!have_r)
        nnls_residual(ws, x);
    memcpy(y, ws->r, (size_t)ws->M * sizeof(double));
    nnls_apply_history(ws, y, (size_t)ws->M, 1);
}

/* z (by position) = argmin ||At_F z - (bt - At_U u_U)|| = x_F + R⁻¹ y[0:k], y = Qᵀ r. */
static void solve_free(nnls_workspace *ws, const double *x, const double *y)
{
    const int k = ws->k;
    double *z = ws->z;
    memcpy(z, y, (size_t)k * sizeof(double));
    for (int p = k - 1; p >= 0; p--) {
        const double *Rp = rcol(ws, p);
        double d = z[p] / Rp[p];
        z[p] = d;
        for (int i = 0; i < p; i++)
            z[i] -= d * Rp[i];
    }
    for (int p = 0; p < k; p++)
        z[p] += x[ws->perm[p]];
}

/* Move free column j to a bound and out of the QR; y (= Qᵀ r) follows the rotations.
 * Returns 0 if the QR was rebuilt instead (y must then be recomputed). */
static int to_bound(nnls_workspace *ws, int j, int st, double *y)
{
    int refacts = ws->refacts, nops = ws->nops;
    for (int p = 0; p < ws->k; p++) {
        if (ws->perm[p] == j) {
            nnls_remove_position(ws, p);
            break;
        }
    }
    ws->state[j] = st;
    ws->x[j] = st == ST_UPPER ? upper(ws, j) : 0.0;
    if (ws->refacts != refacts)
        return 0;
    if (ws->nops > nops) {
        const nnls_op *op = &ws->ops[ws->nops - 1];
        const double *gc = ws->gc + op->idx, *gs = ws->gs + op->idx;
        double *col = y + op->row;
        for (int t = 0; t < op->count; t++) {
            double a = col[t], b = col[t + 1];
            col[t] = gc[t] * a + gs[t] * b;
            col[t + 1] = gc[t] * b - gs[t] * a;
        }
    }
    return 1;
}

/* Step ratio towards z for a free column: how far x_j may move before a bound, or 2 if z_j
 * is strictly inside. */
double nnls_step_ratio(double xj, double zj, double uj)
{
    if (zj <= 0)
        return xj - zj > 0 ? xj / (xj - zj) : 0.0;
    if (zj >= uj)
        return zj - xj > 0 ? (uj - xj) / (zj - xj) : 0.0;
    return 2.0;
}

/* Lawson-Hanson inner loop: step from x towards the subproblem solution, moving columns
 * that reach a bound out, until the solution is strictly feasible. Qᵀ r is recomputed
 * from x on entry and then carried along exactly (the step changes its top k rows by
 * -R dx, a removal rotates it). Returns 1 if stopped by the iteration cap (x feasible). */
int nnls_inner_loop(nnls_workspace *ws, int cap, int *iter, int have_r)
{
    double *x = ws->x, *y = ws->vec, *dx = ws->g;
    int fresh = 1;
    for (;;) {
        const int k = ws->k;
        if (k == 0)
            return 0;
        if (fresh)
            fresh_qtr(ws, x, y, have_r);
        fresh = have_r = 0;
        solve_free(ws, x, y);
        double alpha = 1.0;
        int qmin = -1;
        for (int p = 0; p < k; p++) {
            int j = ws->perm[p];
            double a = nnls_step_ratio(x[j], ws->z[p], upper(ws, j));
            if (a <= 1.0 && (qmin < 0 || a < alpha)) {
                alpha = a;
                qmin = p;
            }
        }
        if (qmin < 0) {
            for (int p = 0; p < k; p++)
                x[ws->perm[p]] = ws->z[p];
            return 0;
        }
        /* Columns whose step ratio ties the minimum leave together, exactly at the bound. */
        int nout = 0;
        for (int p = 0; p < k; p++) {
            int j = ws->perm[p];
            double zj = ws->z[p], xj = x[j], uj = upper(ws, j);
            double xn = xj + alpha * (zj - xj);
            xn = xn < 0 ? 0 : (xn > uj ? uj : xn);
            if (p == qmin || nnls_step_ratio(xj, zj, uj) <= alpha) {
                ws->outl[nout++] = zj <= 0 ? j : -1 - j;
                xn = zj <= 0 ? 0.0 : uj;
            }
            dx[p] = xn - xj;
            x[j] = xn;
        }
        for (int p = 0; p < k; p++) { /* y[0:k] -= R dx */
            const double *Rp = rcol(ws, p);
            double d = dx[p];
            if (d != 0)
                for (int i = 0; i <= p; i++)
                    y[i] -= d * Rp[i];
        }
        for (int t = 0; t < nout; t++) {
            int code = ws->outl[t];
            int still = code >= 0 ? to_bound(ws, code, ST_LOWER, y)
                                  : to_bound(ws, -1 - code, ST_UPPER, y);
            if (!still)
                fresh = 1;
            (*iter)++;
        }
        if (*iter >= cap)
            return 1;
    }
}

/* ---------- the solver ---------- */

int nnls_finite_all(const double *v, int len)
{
    for (int i = 0; i < len; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

static lux_status check_problem(const nnls_workspace *ws, const nnls_problem *p,
                                const nnls_operator *op, const nnls_options *opt,
                                const double *x)
{
    if (!ws || !p || !x || !(p->A || op) || (p->A && op) || !p->b || p->m < 1 ||
        p->n < 1 || p->m > ws->mcap || p->n > ws->ncap || (p->A && p->lda < p->m) ||
        !isfinite(p->mu) || p->mu < 0)
        return LUX_EINVAL;
    if (op && !(op->apply && op->apply_t && op->column))
        return LUX_EINVAL;
    for (int j = 0; j < p->n && p->A; j++) /* an operator's columns: checked by norm */
        if (!nnls_finite_all(p->A + (size_t)j * (size_t)p->lda, p->m))
            return LUX_EINVAL;
    if (!nnls_finite_all(p->b, p->m))
        return LUX_EINVAL;
    if (p->w)
        for (int i = 0; i < p->m; i++)
            if (!isfinite(p->w[i]) || p->w[i] < 0)
                return LUX_EINVAL;
    if (p->u)
        for (int j = 0; j < p->n; j++)
            if (!(p->u[j] >= 0))
                return LUX_EINVAL;
    if (opt && opt->x0 && !nnls_finite_all(opt->x0, p->n))
        return LUX_EINVAL;
    if (opt && opt->max_iter < 0)
        return LUX_EINVAL;
    return LUX_OK;
}

/* Scale of the KKT tolerance: eps * (||bt|| + ||At||_F ||x||); tau_j = TOL * this * cnorm_j */
double nnls_kkt_scale(const nnls_workspace *ws, double bnorm, double afro)
{
    double xn = nnls_norm2(ws->x, ws->n);
    return NNLS_KKT_TOL * DBL_EPSILON * (bnorm + afro * xn);
}

/* KKT violation of column j given the gradient. */
double nnls_violation(const nnls_workspace *ws, int j)
{
    double g = ws->g[j];
    switch (ws->state[j]) {
    case ST_FREE: return fabs(g);
    case ST_UPPER: return g < 0 ? -g : 0;
    default: return (g > 0 && upper(ws, j) > 0) ? g : 0;
    }
}

/* Active-set steps from the current x until no column at a bound violates its condition
 * (the main pass). Returns 1 if stopped by the iteration cap; on 0, ws->r and ws->g are
 * those of x. */
static int active_set(nnls_workspace *ws, double bnorm, double afro, int cap, int *iter)
{
    const int n = ws->n;
    const double dep = NNLS_DEP_TOL * DBL_EPSILON;
    int batch = 1, refined = 0, current = 0;
    for (;;) {
        if (!current) {
            nnls_residual(ws, ws->x);
            nnls_gradient(ws, ws->x);
        }
        current = 0;
        double sc = nnls_kkt_scale(ws, bnorm, afro);
        int ncand = 0, loose = 0;
        for (int j = 0; j < n; j++) {
            if (ws->state[j] == ST_FREE) {
                loose |= nnls_violation(ws, j) > sc * ws->cnorm[j];
                continue;
            }
            if (ws->banned[j] || ws->cnorm[j] == 0)
                continue;
            double v = nnls_violation(ws, j);
            if (v > sc * ws->cnorm[j]) {
                ws->cand[ncand] = j;
                ws->score[ncand++] = v / ws->cnorm[j];
            }
        }
        if (loose && !refined) {
            /* The free part is off its least-squares point by more than rounding: one more
             * correction from a freshly computed Qᵀ r (once per step, so it cannot spin). */
            refined = 1;
            if (nnls_inner_loop(ws, cap, iter, 1))
                return 1;
            continue;
        }
        refined = 0;
        if (ncand == 0)
            return 0;
        if (*iter >= cap)
            return 1;
        int c = batch;
        if (c > ncand)
            c = ncand;
        if (c > cap - *iter)
            c = cap - *iter;
        if (c > ws->nslots - ws->k) /* a rebuild leaves nslots - k free slots */
            c = ws->nslots - ws->k;
        if (c > ws->kcap - ws->k)
            c = ws->kcap - ws->k;
        if (c <= 0) { /* the free-set bound: no column can enter */
            ws->free_capped = 1;
            return 1;
        }
        for (int t = 0; t < c; t++) { /* partial selection of the c largest scores */
            int best = t;
            for (int i = t + 1; i < ncand; i++)
                if (ws->score[i] > ws->score[best])
                    best = i;
            double ts = ws->score[t];
            int tj = ws->cand[t];
            ws->score[t] = ws->score[best];
            ws->cand[t] = ws->cand[best];
            ws->score[best] = ts;
            ws->cand[best] = tj;
        }
        int refacts = ws->refacts; /* a rebuild may zero a dependent column's x */
        int nacc = nnls_add_columns(ws, ws->cand, c, dep);
        *iter += nacc;
        for (int s = 0; s < c; s++) {
            int j = ws->cand[s];
            if (ws->acc[s])
                ws->isnew[j] = 1;
            else
                ws->banned[j] = 1; /* dependent on the free columns */
        }
        if (nacc == 0) { /* x unchanged: the same r and g serve the next choice */
            current = 1;
            continue;
        }
        if (nnls_inner_loop(ws, cap, iter, ws->refacts == refacts))
            return 1;
        int surv = 0;
        for (int s = 0; s < c; s++) {
            int j = ws->cand[s];
            if (ws->isnew[j] && ws->state[j] == ST_FREE)
                surv++;
            ws->isnew[j] = 0;
        }
        if (surv == 0) {
            if (c > 1)
                batch = 1; /* fall back to the single-column Lawson-Hanson step */
            else
                ws->banned[ws->cand[0]] = 1; /* numerically no descent */
        } else {
            memset(ws->banned, 0, (size_t)n);
            if (surv == nacc)
                batch = batch * 2 > ws->blk ? ws->blk : batch * 2;
            else if (2 * surv < nacc)
                batch = batch / 2 > 1 ? batch / 2 : 1;
        }
    }
}

lux_status nnls_solve(nnls_workspace *ws, const nnls_problem *p, const nnls_options *opt,
                      double *x, nnls_result *res)
{
    return nnls_solve_op(ws, p, NULL, opt, x, res);
}

/* The previous solve left a free set and QR a re-solve of p may start from. */
static int can_resume(const nnls_workspace *ws, const nnls_problem *p,
                      const nnls_operator *op, const double *x)
{
    return ws->resumable && ws->m == p->m && ws->n == p->n && ws->A == p->A &&
           ws->op == op && ws->w == p->w && ws->u == p->u && ws->mu == p->mu && ws->x == x;
}

static lux_status solve_main(nnls_workspace *ws, const nnls_problem *p,
                             const nnls_operator *op, const nnls_options *opt, double *x,
                             nnls_result *res, int resume);

lux_status nnls_solve_op(nnls_workspace *ws, const nnls_problem *p, const nnls_operator *op,
                         const nnls_options *opt, double *x, nnls_result *res)
{
    return solve_main(ws, p, op, opt, x, res, 0);
}

lux_status nnls_resolve(nnls_workspace *ws, const nnls_problem *p, const nnls_operator *op,
                        const nnls_options *opt, double *x, nnls_result *res)
{
    lux_status st = check_problem(ws, p, op, opt, x);
    if (st != LUX_OK)
        return st;
    if (!can_resume(ws, p, op, x))
        return LUX_EINVAL;
    return solve_main(ws, p, op, opt, x, res, 1);
}

/* With kept columns: the squared norms ||W a_j||² of the last solve (for weights wkeep)
 * updated by the rows whose weight changed, d_i = w_i² - wkeep_i² times a_ij², the rows
 * from the operator a panel at a time. 0 (nothing changed) when there are no kept
 * norms, too many rows changed (more than NORM_ROWS_MAX, or an eighth of them: forming
 * them costs more than the norms), after NORM_UPDATES_MAX updates (rounding adds up), or
 * when a norm loses most of itself (cancellation). */
static int update_norms(nnls_workspace *ws)
{
    enum { NORM_ROWS_MAX = 1024, NORM_UPDATES_MAX = 32 };
    const int m = ws->m, n = ws->n;
    if (!ws->keep || !ws->nvalid || !ws->op->rows || ws->nupd >= NORM_UPDATES_MAX)
        return 0;
    int nch = 0;
    for (int i = 0; i < m && nch <= NORM_ROWS_MAX; i++)
        nch += (ws->w ? ws->w[i] : 1.0) != ws->wkeep[i];
    if (nch > NORM_ROWS_MAX || nch > m / 8)
        return 0;
    double *c2 = ws->score; /* the new norms, into c2keep once all are good */
    memcpy(c2, ws->c2keep, (size_t)n * sizeof *c2);
    int per = (int)((size_t)ws->M * (size_t)ws->blk / (size_t)n), is[64], cnt = 0;
    per = per > 64 ? 64 : per;
    if (per < 1)
        return 0;
    for (int i = 0; i <= m; i++) {
        if (i < m && (ws->w ? ws->w[i] : 1.0) != ws->wkeep[i])
            is[cnt++] = i;
        if (cnt == per || (i == m && cnt > 0)) {
            ws->op->rows(ws->op->ctx, is, cnt, ws->panel, (size_t)n);
            for (int s = 0; s < cnt; s++) {
                double wn = ws->w ? ws->w[is[s]] : 1.0, wo = ws->wkeep[is[s]];
                double d = (wn - wo) * (wn + wo);
                const double *row = ws->panel + (size_t)s * (size_t)n;
                for (int j = 0; j < n; j++)
                    c2[j] += d * row[j] * row[j];
                for (int q = 0; ws->gram_upd && q < ws->k; q++) { /* G += d a_F a_Fᵀ */
                    double *Rq = rcol(ws, q), aq = d * row[ws->perm[q]];
                    for (int t = 0; t <= q; t++)
                        Rq[t] += aq * row[ws->perm[t]];
                }
            }
            cnt = 0;
        }
    }
    for (int j = 0; j < n; j++)
        if (!(c2[j] >= 1e-3 * ws->c2keep[j]) || !(c2[j] < INFINITY))
            return 0; /* most of the norm cancelled, or NaN/Inf: compute it afresh */
    memcpy(ws->c2keep, c2, (size_t)n * sizeof *c2);
    ws->nupd++;
    return 1;
}

/* Column norms of At and ||At||_F (ws->afro); LUX_EINVAL on NaN or Inf. */
static lux_status column_norms(nnls_workspace *ws)
{
    double afro2 = 0;
    size_t plen = (size_t)ws->M * (size_t)ws->blk;
    int upd = ws->op && update_norms(ws);
    int have = upd || (ws->op && ws->op->colnorms &&
                       ws->op->colnorms(ws->op->ctx, ws->w, ws->cnorm, ws->panel, plen));
    for (int j = 0; j < ws->n; j++) {
        if (upd) {
            ws->cnorm[j] = sqrt(ws->c2keep[j]);
        } else if (!have) {
            nnls_stacked_column(ws, j, ws->vec);
            ws->cnorm[j] = nnls_norm2(ws->vec, ws->m);
        }
        if (ws->keep && !upd)
            ws->c2keep[j] = ws->cnorm[j] * ws->cnorm[j];
        ws->wzero[j] = ws->cnorm[j] == 0; /* W a_j = 0: the polish pre-check's rule */
        ws->cnorm[j] = hypot(ws->cnorm[j], ws->smu);
        afro2 += ws->cnorm[j] * ws->cnorm[j];
    }
    ws->afro = sqrt(afro2);
    if (ws->keep && ws->op) { /* the norms' weights, for the next solve's update */
        for (int i = 0; i < ws->m; i++)
            ws->wkeep[i] = ws->w ? ws->w[i] : 1.0;
        ws->nvalid = ws->afro < INFINITY;
        ws->nupd = upd ? ws->nupd : 0;
    }
    return ws->afro < INFINITY ? LUX_OK : LUX_EINVAL; /* NaN or Inf in an operator's columns */
}

/* Start: x0 clipped into the box (free where strictly inside), or 0; the free ones
 * added and settled. Returns 1 if the settling hit the cap. */
static int warm_start(nnls_workspace *ws, const nnls_options *opt, double *x, int cap)
{
    int nf = 0, iter = 0;
    for (int j = 0; j < ws->n; j++) {
        double uj = upper(ws, j), v = (opt && opt->x0) ? opt->x0[j] : 0.0;
        if (v <= 0 || uj == 0) {
            x[j] = 0;
            ws->state[j] = ST_LOWER;
        } else if (v >= uj) {
            x[j] = uj;
            ws->state[j] = ST_UPPER;
        } else {
            x[j] = v;
            ws->state[j] = ST_LOWER; /* until added */
            ws->cand[nf++] = j;
        }
    }
    const double dep = NNLS_DEP_TOL * DBL_EPSILON;
    for (int off = 0; off < nf; off += ws->blk) {
        int c = nf - off < ws->blk ? nf - off : ws->blk;
        nnls_add_columns(ws, ws->cand + off, c, dep);
        for (int s = 0; s < c; s++)
            if (!ws->acc[s])
                x[ws->cand[off + s]] = 0;
    }
    return ws->k > 0 ? nnls_inner_loop(ws, cap + ws->k, &iter, 0) : 0;
}

/* The per-solve fields of ws for p (resume: the free set, its QR and x carry over). */
static void prepare(nnls_workspace *ws, const nnls_problem *p, const nnls_operator *op,
                    double *x, int resume)
{
    const int n = p->n;
    ws->resumable = ws->gram = 0;
    ws->A = p->A;
    ws->op = op;
    ws->free_capped = 0;
    ws->b = p->b;
    ws->w = p->w;
    ws->u = p->u;
    ws->m = p->m;
    ws->n = n;
    ws->lda = p->lda;
    ws->mu = p->mu;
    ws->smu = sqrt(p->mu);
    ws->M = p->m + (p->mu > 0 ? n : 0);
    size_t ns = ws->vlen / (size_t)ws->M;
    ws->nslots = ns > (size_t)ws->slots_max ? ws->slots_max : (int)ns;
    if (ws->slots_limit > 0 && ws->slots_limit < ws->nslots)
        ws->nslots = ws->slots_limit < n + 1 ? n + 1 : ws->slots_limit;
    ws->gcap = 64 * ws->kcap + 64;
    if (ws->gcap_limit > 0 && ws->gcap_limit < ws->gcap)
        ws->gcap = ws->gcap_limit;
    ws->refacts = ws->precise = 0;
    ws->npass = ws->nhook = ws->hook_grad = 0;
    if (!resume)
        ws->k = ws->nops = ws->nslot_used = ws->ng = 0;
    if (!op || ws->cM != ws->M || ws->cop != op || ws->cctx != op->ctx ||
        (!ws->keep && !resume) || ws->ctop > ws->nslots) {
        nnls_cols_clear(ws); /* no kept columns, or not of this operator's matrix */
        ws->cM = ws->M;
        ws->cop = op;
        ws->cctx = op ? op->ctx : NULL;
    }
    ws->x = x;
}

/* ||W b|| (ws->vec receives W b). */
static double weighted_bnorm(nnls_workspace *ws)
{
    if (ws->w) {
        for (int i = 0; i < ws->m; i++)
            ws->vec[i] = ws->w[i] * ws->b[i];
    } else {
        memcpy(ws->vec, ws->b, (size_t)ws->m * sizeof(double));
    }
    return nnls_norm2(ws->vec, ws->m);
}

/* The final figures of x from ws->r and ws->g (those of x) into res; the worst KKT
 * violation / tau_j is returned. */
double nnls_finish(nnls_workspace *ws, const double *x, double bnorm, int iter,
                   nnls_result *res)
{
    const int n = ws->n;
    double sc = nnls_kkt_scale(ws, bnorm, ws->afro), kmax = 0;
    int nfree = 0, nup = 0;
    for (int j = 0; j < n; j++) {
        double v = nnls_violation(ws, j), t = sc * ws->cnorm[j];
        double rel = v == 0 ? 0 : (t > 0 ? v / t : INFINITY);
        if (rel > kmax)
            kmax = rel;
        nfree += ws->state[j] == ST_FREE;
        nup += ws->state[j] == ST_UPPER && upper(ws, j) > 0;
    }
    double rn = nnls_norm2(ws->r, ws->m), xn = nnls_norm2(x, n);
    if (res) {
        res->iterations = iter;
        res->refactorizations = ws->refacts;
        res->residual_norm = rn;
        res->objective = rn * rn + ws->mu * xn * xn;
        res->kkt_max = kmax;
        res->nfree = nfree;
        res->nupper = nup;
        res->free_capped = ws->free_capped;
        res->fast = 0;
        res->exact_passes = ws->npass;
        res->hook_passes = ws->nhook;
    }
    return kmax;
}

static lux_status main_and_polish(nnls_workspace *ws, double *x, double bnorm, int cap,
                                  int iter, int capped, nnls_result *res);

static lux_status solve_main(nnls_workspace *ws, const nnls_problem *p,
                             const nnls_operator *op, const nnls_options *opt, double *x,
                             nnls_result *res, int resume)
{
    lux_status st = check_problem(ws, p, op, opt, x);
    if (st != LUX_OK)
        return st;
    const int n = p->n;
    prepare(ws, p, op, x, resume);
    int cap = (opt && opt->max_iter > 0) ? opt->max_iter : 10 * n + 10;
    if (!resume && (st = column_norms(ws)) != LUX_OK)
        return st;
    double bnorm = weighted_bnorm(ws);
    memset(ws->banned, 0, (size_t)n);
    memset(ws->isnew, 0, (size_t)n);
    int iter = 0; /* a warm start's settling does not count against the cap */
    int capped = resume ? 0 : warm_start(ws, opt, x, cap);
    return main_and_polish(ws, x, bnorm, cap, iter, capped, res);
}

/* From the free set and QR in ws: the main pass (unless capped), the polish, the final
 * figures. */
static lux_status main_and_polish(nnls_workspace *ws, double *x, double bnorm, int cap,
                                  int iter, int capped, nnls_result *res)
{
    const nnls_operator *op = ws->op;
    double afro = ws->afro;
    int fresh = 0; /* ws->r and ws->g belong to the final x */
    if (!capped) {
        capped = active_set(ws, bnorm, afro, cap, &iter);
        fresh = !capped;
    }
    ws->resumable = 1; /* states match the QR at any stop; the polish clears it if it
                          puts x back */
    if (!capped && nnls_polish_worthwhile(ws, bnorm, afro)) {
        capped = nnls_polish(ws, bnorm, afro, cap, &iter);
        fresh = !capped;
    }
    /* R is the free set's: RᵀR its Gram for these weights (nnls_reweight's start) */
    ws->gram = ws->resumable && ws->keep && op != NULL;

    /* Final figures, from r and g recomputed from x. */
    if (!fresh) {
        nnls_residual(ws, x);
        nnls_gradient(ws, x);
    }
    double kmax = nnls_finish(ws, x, bnorm, iter, res);
    if (capped && kmax > 1)
        return LUX_ENOCONV;
    return LUX_OK;
}

/* In place: the upper triangle T in R (positions [0, k)) becomes G = TᵀT, column by column
 * from the last (G_qp needs T's columns q <= p and rows <= q only, not yet overwritten). */
static void gram_from_r(nnls_workspace *ws)
{
    for (int p = ws->k - 1; p >= 0; p--) {
        double *Rp = rcol(ws, p);
        for (int q = p; q >= 0; q--)
            Rp[q] = nnls_dot(rcol(ws, q), Rp, q + 1);
    }
}

/* In place: G (upper, in R) = UᵀU, U upper with a positive diagonal. 0 when a pivot is
 * not positive, below the dependence cut, or the diagonal's ratio exceeds 1e5 (the
 * Gram's condition then at least 1e10: the semi-normal equations lose too much). */
static int gram_cholesky(nnls_workspace *ws)
{
    double dmin = INFINITY, dmax = 0;
    for (int p = 0; p < ws->k; p++) {
        double *Rp = rcol(ws, p);
        for (int q = 0; q < p; q++)
            Rp[q] = (Rp[q] - nnls_dot(rcol(ws, q), Rp, q)) / rcol(ws, q)[q];
        double d2 = Rp[p] - nnls_dot(Rp, Rp, p);
        double cut = NNLS_DEP_TOL * DBL_EPSILON * ws->cnorm[ws->perm[p]];
        if (!(d2 > cut * cut) || !(d2 < INFINITY))
            return 0;
        Rp[p] = sqrt(d2);
        dmin = Rp[p] < dmin ? Rp[p] : dmin;
        dmax = Rp[p] > dmax ? Rp[p] : dmax;
    }
    return ws->k == 0 || dmax <= 1e5 * dmin;
}

/* z (positions) = (UᵀU)⁻¹ z in place, U upper in R. */
void nnls_gram_solve(const nnls_workspace *ws, double *z)
{
    const int k = ws->k;
    for (int p = 0; p < k; p++) { /* Uᵀ y = z */
        const double *Rp = rcol(ws, p);
        z[p] = (z[p] - nnls_dot(Rp, z, p)) / Rp[p];
    }
    for (int p = k - 1; p >= 0; p--) { /* U z = y */
        const double *Rp = rcol(ws, p);
        z[p] /= Rp[p];
        for (int q = 0; q < p; q++)
            z[q] -= Rp[q] * z[p];
    }
}

double nnls_free_top(const nnls_workspace *ws, double *t)
{
    for (int p = 0; p < ws->k; p++) {
        const double *Rp = rcol(ws, p);
        t[p] = (ws->g[ws->perm[p]] - nnls_dot(Rp, t, p)) / Rp[p];
    }
    return nnls_norm2(t, ws->k);
}

int nnls_bound_stuck(nnls_workspace *ws, double sc, double margin)
{
    double top = -1;
    for (int j = 0; j < ws->n; j++) {
        double v = ws->state[j] == ST_FREE ? 0 : nnls_violation(ws, j);
        if (!(v > margin * sc * ws->cnorm[j]))
            continue; /* not even violating by the margin: no correction needed to keep it */
        if (top < 0)
            top = nnls_free_top(ws, ws->z);
        if (v - ws->cnorm[j] * top > margin * sc * ws->cnorm[j])
            return 1;
    }
    return 0;
}

/* The states match x and the bounds u of p: 0 at ST_LOWER, u_j at ST_UPPER, strictly
 * inside at ST_FREE (at the positions perm). */
static int states_match(const nnls_workspace *ws, const nnls_problem *p, const double *x)
{
    int nf = 0;
    for (int j = 0; j < p->n; j++) {
        double uj = p->u ? p->u[j] : INFINITY;
        switch (ws->state[j]) {
        case ST_FREE:
            nf++;
            if (!(x[j] > 0 && x[j] < uj))
                return 0;
            break;
        case ST_UPPER:
            if (x[j] != uj)
                return 0;
            break;
        default:
            if (x[j] != 0)
                return 0;
        }
    }
    for (int q = 0; q < ws->k; q++)
        if (ws->state[ws->perm[q]] != ST_FREE)
            return 0;
    return nf == ws->k;
}

int nnls_hook_gradient(nnls_workspace *ws, const double *x)
{
    const nnls_operator *op = ws->op;
    if (!ws->hook_grad || op == NULL || op->gradient == NULL)
        return 0;
    if (!op->gradient(op->ctx, ws->w, ws->b, x, ws->g, ws->hook_fresh)) {
        ws->hook_grad = 0;
        return 0;
    }
    ws->hook_fresh = 0;
    ws->nhook++;
    for (int j = 0; j < ws->n; j++)
        ws->g[j] -= ws->mu * x[j];
    return 1;
}

void nnls_exact_pass(nnls_workspace *ws, const double *x)
{
    nnls_residual(ws, x);
    nnls_gradient(ws, x);
}

int nnls_free_settled(const nnls_workspace *ws, double sc)
{
    for (int q = 0; q < ws->k; q++)
        if (!(fabs(ws->g[ws->perm[q]]) <= sc * ws->cnorm[ws->perm[q]]))
            return 0;
    return 1;
}

int nnls_kkt_holds(const nnls_workspace *ws, double sc)
{
    for (int j = 0; j < ws->n; j++)
        if (nnls_violation(ws, j) > sc * ws->cnorm[j])
            return 0;
    return 1;
}

enum { FAST_STEPS = 3 }; /* corrections before the fast path gives up */

/* The fast path's corrections and checks: 1 when x is the optimum, 2 when it is the main
 * pass's but the polish pass could still change it, 0 when neither. With the operator's
 * gradient hook the corrections and the "settled" test use its gradient; when it says x
 * is the optimum one exact pass decides, and if that refutes it the hook is off for the
 * rest of the reweight and the corrections go on from the exact gradient, as without it. */
static int fast_refine(nnls_workspace *ws, double *x, double bnorm, nnls_result *res)
{
    const int k = ws->k;
    for (int step = 0;; step++) {
        int hook = nnls_hook_gradient(ws, x);
        if (!hook)
            nnls_exact_pass(ws, x);
        double sc = nnls_kkt_scale(ws, bnorm, ws->afro);
        int inside = 1, settled = nnls_free_settled(ws, sc); /* x_F in the box */
        for (int q = 0; q < k; q++)
            inside = inside && x[ws->perm[q]] > 0 && x[ws->perm[q]] < upper(ws, ws->perm[q]);
        if (hook && ((inside && nnls_kkt_holds(ws, sc)) || step == FAST_STEPS)) {
            nnls_exact_pass(ws, x); /* the hook says optimal (or is not converging) */
            ws->hook_grad = hook = 0;
            step = 0; /* the exact corrections get today's budget */
            settled = nnls_free_settled(ws, sc);
        }
        if (!hook && inside && nnls_finish(ws, x, bnorm, 0, res) <= 1)
            return nnls_polish_worthwhile(ws, bnorm, ws->afro) ? 2 : 1;
        /* giving up with x in the box, the Gram steps start from it and its gradient
         * (hook's or exact, with r) instead of recomputing them (nnls_debug_early_exit) */
        int keep = inside && !ws->early_off;
        if ((keep && nnls_bound_stuck(ws, sc, hook ? 2.0 : 1.0)) || step == FAST_STEPS ||
            settled) { /* no correction of x_F fixes a bound column, not converging, or x_F
                          is the free set's optimum: the set changes */
            ws->g_have = keep ? (hook ? 1 : 2) : 0;
            return 0;
        }
        for (int q = 0; q < k; q++)
            ws->z[q] = ws->g[ws->perm[q]];
        nnls_gram_solve(ws, ws->z);
        int out = 0;
        for (int q = 0; q < k && !out; q++) {
            int j = ws->perm[q];
            out = nnls_step_ratio(x[j], x[j] + ws->z[q], upper(ws, j)) <= 1.0;
        }
        if (out && keep) { /* x_F's optimum leaves the box: a free column must go to a bound */
            ws->g_have = hook ? 1 : 2;
            return 0;
        }
        for (int q = 0; q < k; q++)
            x[ws->perm[q]] += ws->z[q];
    }
}

lux_status nnls_reweight(nnls_workspace *ws, const nnls_problem *p, const nnls_operator *op,
                         const nnls_options *opt, double *x, nnls_result *res)
{
    lux_status st = check_problem(ws, p, op, opt, x);
    if (st != LUX_OK)
        return st;
    if (!ws->gram || !op || !op->rows || ws->op != op || ws->cop != op ||
        ws->cctx != op->ctx || !ws->keep || !ws->nvalid || ws->m != p->m ||
        ws->n != p->n || ws->mu != p->mu || ws->x != x || !states_match(ws, p, x))
        return LUX_EINVAL;
    memcpy(ws->xkeep, x, (size_t)p->n * sizeof *x);
    gram_from_r(ws);
    prepare(ws, p, op, x, 1);
    ws->gram_upd = 1;
    int upd = update_norms(ws);
    ws->gram_upd = 0;
    if (!upd) /* the Gram was not updated: nnls_solve_op computes the norms afresh */
        return LUX_EINVAL;
    double afro2 = 0;
    for (int j = 0; j < ws->n; j++) {
        ws->wzero[j] = ws->c2keep[j] == 0;
        ws->cnorm[j] = hypot(sqrt(ws->c2keep[j]), ws->smu);
        afro2 += ws->cnorm[j] * ws->cnorm[j];
    }
    ws->afro = sqrt(afro2);
    for (int i = 0; i < ws->m; i++)
        ws->wkeep[i] = ws->w ? ws->w[i] : 1.0;
    if (!(ws->afro < INFINITY))
        return LUX_EINVAL;
    double bnorm = weighted_bnorm(ws);
    ws->hook_grad = ws->hook_fresh = 1; /* propose with op->gradient when it has one */
    ws->g_have = 0;
    int chol = gram_cholesky(ws), fr = chol ? fast_refine(ws, x, bnorm, res) : 0, act = 0;
    if (!chol && res)
        res->fast = -1; /* the Cholesky or its conditioning guard refused */
    if (chol && !fr) { /* the free set changes: steps in the Gram space from the last x
                          (fast_refine's own when it kept its gradient, else the start) */
        if (!ws->g_have)
            memcpy(x, ws->xkeep, (size_t)p->n * sizeof *x);
        fr = nnls_gram_active(ws, x, bnorm, res);
        act = fr != 0;
    }
    if (!fr) {
        memcpy(x, ws->xkeep, (size_t)p->n * sizeof *x);
        return LUX_EINVAL;
    }
    if (fr == 2) { /* the polish needs the QR: rebuilt from the kept columns, then as
                      nnls_solve_op from its main pass on */
        int cap = (opt && opt->max_iter > 0) ? opt->max_iter : 10 * p->n + 10;
        memset(ws->banned, 0, (size_t)p->n);
        memset(ws->isnew, 0, (size_t)p->n);
        nnls_refactorize(ws);
        st = main_and_polish(ws, x, bnorm, cap, 0, 0, res);
        if (res)
            res->fast = act ? 4 : 2;
        return st;
    }
    ws->gram = 1; /* R = U, UᵀU the Gram for these weights; the history is stale */
    if (res)
        res->fast = act ? 3 : 1;
    return LUX_OK;
}

void nnls_debug_limit_history(nnls_workspace *ws, int slots, int rotations)
{
    ws->slots_limit = slots;
    ws->gcap_limit = rotations;
}

void nnls_debug_zero_rule(nnls_workspace *ws, int on) { ws->zero_rule_off = on == 0; }

void nnls_debug_early_exit(nnls_workspace *ws, int on) { ws->early_off = on == 0; }

int nnls_debug_polish_check(nnls_workspace *ws)
{
    double bnorm = weighted_bnorm(ws);
    return nnls_polish_worthwhile(ws, bnorm, ws->afro);
}
