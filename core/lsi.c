/* Least squares with inequalities (see lsi.h): a blocked Householder reduction of the
 * stacked objective to R, then Goldfarb-Idnani's dual active-set method on J = R^-1.
 * Invariants while solving: J J^T = H^-1 (H = R^T R, plus the phase 1 weight on t);
 * J^T N_A = [Rg; 0] for the active normals N_A in position order act[0..q); every active
 * multiplier ua[l] >= 0; the objective never decreases (dual method). */
#include "lsi.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#define IX(i, j, ld) ((size_t)(i) + (size_t)(j) * (size_t)(ld)) /* column-major index */
#define PX(p, j, ld) ((p) + (size_t)(j) * (size_t)(ld))          /* column j of p */

enum {
    F_SELF, F_J0, F_J, F_RG, F_T, F_CH, F_RHS, F_IDX, F_C, F_X, F_X0, F_Z, F_D, F_R, F_UA,
    F_NP, F_ACT, F_S, F_ON, F_CN, F_COUNT
};

struct lsi_workspace {
    int ncap, nccap, cb;   /* largest n, nc; rows per chunk */
    double *J0;            /* (ncap*ncap) R^-1, column-major, ld n of the solve */
    double *J;             /* (N*N) current J, ld N (N = n or n+1) */
    double *Rg;            /* (N*N) triangle of the active normals, ld N */
    double *T;             /* (ncap*ncap) R being reduced, ld n */
    double *ch;            /* (cb*ncap) rows being folded in, ld cb */
    double *rhs;           /* (ncap+cb) Q^T f: c, then the chunk's part */
    int *idx;              /* (cb) rows of the block in the chunk */
    double *c;             /* (ncap) first n entries of Q^T f */
    double *x, *x0, *z, *dv, *r, *ua, *np; /* (ncap+1) */
    int *act;              /* (ncap+1) constraint at each active position */
    double *s;             /* (nccap+2*ncap+1) constraint values C x - d */
    unsigned char *on;     /* (nccap+2*ncap+1) 1 when active */
    double *cn;            /* (nccap) ||c_i|| */
    /* per solve */
    const lsi_problem *p;
    int n, N, nrows, ncons, phase1, q;
    double f2;             /* part of ||f||^2 outside the range of R */
    double dshift;         /* general constraints use d_i - dshift */
    double tdiag;          /* phase 1: J's entry for t, 1/sqrt(K) */
};

/* ---------- sizing ---------- */

static int ws_sizes(int n, int nc, size_t sz[F_COUNT])
{
    if (n < 1 || nc < 0 || n > (1 << 16) || nc > (1 << 26))
        return 0;
    size_t nn = (size_t)n, N = nn + 1, d = sizeof(double);
    size_t cb = 2 * nn < 16 ? 16 : 2 * nn, ncons = (size_t)nc + 2 * nn + 1;
    sz[F_SELF] = sizeof(lsi_workspace);
    sz[F_J0] = sz[F_T] = nn * nn * d;
    sz[F_J] = sz[F_RG] = N * N * d;
    sz[F_CH] = cb * nn * d;
    sz[F_RHS] = (nn + cb) * d;
    sz[F_IDX] = cb * sizeof(int);
    sz[F_C] = nn * d;
    sz[F_X] = sz[F_X0] = sz[F_Z] = sz[F_D] = sz[F_R] = sz[F_UA] = sz[F_NP] = N * d;
    sz[F_ACT] = N * sizeof(int);
    sz[F_S] = ncons * d;
    sz[F_ON] = ncons;
    sz[F_CN] = ((size_t)nc + 1) * d;
    return 1;
}

size_t lsi_workspace_bytes(int n, int nc)
{
    size_t sz[F_COUNT];
    return ws_sizes(n, nc, sz) ? arena_table_bytes(sz, F_COUNT, 64) : 0;
}

lux_status lsi_workspace_init(lsi_workspace **out, lux_arena *a, int n, int nc)
{
    size_t sz[F_COUNT];
    *out = NULL;
    if (!ws_sizes(n, nc, sz))
        return LUX_EINVAL;
    void *p[F_COUNT];
    lux_status st = arena_table_take(a, sz, F_COUNT, 64, p);
    if (st != LUX_OK)
        return st;
    lsi_workspace *ws = p[F_SELF];
    memset(ws, 0, sizeof *ws);
    ws->ncap = n;
    ws->nccap = nc;
    ws->cb = (int)(sz[F_IDX] / sizeof(int));
    ws->J0 = p[F_J0];
    ws->J = p[F_J];
    ws->Rg = p[F_RG];
    ws->T = p[F_T];
    ws->ch = p[F_CH];
    ws->rhs = p[F_RHS];
    ws->idx = p[F_IDX];
    ws->c = p[F_C];
    ws->x = p[F_X];
    ws->x0 = p[F_X0];
    ws->z = p[F_Z];
    ws->dv = p[F_D];
    ws->r = p[F_R];
    ws->ua = p[F_UA];
    ws->np = p[F_NP];
    ws->act = p[F_ACT];
    ws->s = p[F_S];
    ws->on = p[F_ON];
    ws->cn = p[F_CN];
    *out = ws;
    return LUX_OK;
}

/* ---------- the reduction E = Q R, f -> (c, f2) ---------- */

/* Apply I - tau [1; v][1; v]^T to the column (*top; c[0..m)). */
static void reflect(double *restrict c, const double *restrict v, int m, double tau,
                    double *top)
{
    double sum = *top;
    for (int i = 0; i < m; i++)
        sum += v[i] * c[i];
    sum *= tau;
    *top -= sum;
    for (int i = 0; i < m; i++)
        c[i] -= sum * v[i];
}

/* Fold the chunk's rows into T by one Householder reflection per column; each
 * reflection touches row k of T and the chunk only (T is already triangular). */
static void fold(lsi_workspace *ws)
{
    int n = ws->n, cb = ws->cb, m = ws->nrows;
    double *T = ws->T, *ch = ws->ch, *rhs = ws->rhs, *f = rhs + n;
    for (int k = 0; k < n && m > 0; k++) {
        double *v = PX(ch, k, cb);
        double sigma = 0;
        for (int i = 0; i < m; i++)
            sigma += v[i] * v[i];
        if (sigma == 0)
            continue;
        double alpha = T[IX(k, k, n)];
        double nrm = sqrt(alpha * alpha + sigma), beta = alpha > 0 ? -nrm : nrm;
        double sc = 1.0 / (alpha - beta), tau = (beta - alpha) / beta;
        for (int i = 0; i < m; i++)
            v[i] *= sc;
        T[IX(k, k, n)] = beta;
        for (int j = k + 1; j < n; j++) /* the reduction's hot loop */
            reflect(PX(ch, j, cb), v, m, tau, &T[IX(k, j, n)]);
        reflect(f, v, m, tau, &rhs[k]);
    }
    for (int i = 0; i < m; i++)
        ws->f2 += f[i] * f[i];
    ws->nrows = 0;
}

/* Rows of one block with weight > 0, a chunk at a time, read column by column. */
static void fold_block(lsi_workspace *ws, const lsi_block *bk)
{
    int n = ws->n, cb = ws->cb;
    int i = 0;
    while (i < bk->m) {
        int k = 0;
        for (; i < bk->m && k < cb; i++)
            if (bk->w == NULL || bk->w[i] > 0)
                ws->idx[k++] = i;
        for (int j = 0; j < n; j++) {
            const double *aj = bk->A + (size_t)j * (size_t)bk->lda;
            double *cj = PX(ws->ch, j, cb);
            for (int r = 0; r < k; r++) {
                int row = ws->idx[r];
                cj[r] = (bk->w != NULL ? bk->w[row] : 1.0) * aj[row];
            }
        }
        for (int r = 0; r < k; r++) {
            int row = ws->idx[r];
            ws->rhs[n + r] = (bk->w != NULL ? bk->w[row] : 1.0) * bk->b[row];
        }
        ws->nrows = k;
        fold(ws);
    }
}

/* Rows sqrt(mu) e_j with right-hand side 0. */
static void fold_ridge(lsi_workspace *ws, double mu)
{
    int n = ws->n, cb = ws->cb;
    double sm = sqrt(mu);
    for (int j0 = 0; j0 < n; j0 += cb) {
        int k = n - j0 < cb ? n - j0 : cb;
        for (int j = 0; j < n; j++)
            for (int r = 0; r < k; r++)
                ws->ch[IX(r, j, cb)] = j == j0 + r ? sm : 0.0;
        for (int r = 0; r < k; r++)
            ws->rhs[n + r] = 0;
        ws->nrows = k;
        fold(ws);
    }
}

/* T, c, f2 from the problem's rows; the floor when T is singular; J0 = T^-1. */
static void factor(lsi_workspace *ws, const lsi_problem *p, double *mu_floor)
{
    int n = ws->n;
    memset(ws->T, 0, (size_t)n * (size_t)n * sizeof(double));
    memset(ws->rhs, 0, (size_t)n * sizeof(double));
    ws->f2 = 0;
    for (int b = 0; b < p->nblocks; b++)
        fold_block(ws, &p->blocks[b]);
    if (p->mu > 0)
        fold_ridge(ws, p->mu);
    double dmax = 0, dmin = INFINITY;
    for (int k = 0; k < n; k++) {
        double t = fabs(ws->T[IX(k, k, n)]);
        dmax = t > dmax ? t : dmax;
        dmin = t < dmin ? t : dmin;
    }
    *mu_floor = 0;
    if (!(dmin > LSI_RANK_TOL * dmax)) {
        *mu_floor = dmax > 0 ? (LSI_MU_FLOOR * dmax) * (LSI_MU_FLOOR * dmax) : 1.0;
        fold_ridge(ws, *mu_floor);
    }
    memcpy(ws->c, ws->rhs, (size_t)n * sizeof(double));
    /* J0 = T^-1, column by column (upper triangular) */
    const double *T = ws->T;
    double *J0 = ws->J0;
    memset(J0, 0, (size_t)n * (size_t)n * sizeof(double));
    for (int j = 0; j < n; j++) {
        double *col = PX(J0, j, n);
        col[j] = 1.0 / T[IX(j, j, n)];
        for (int i = j - 1; i >= 0; i--) {
            double sum = 0;
            for (int k = i + 1; k <= j; k++)
                sum += T[IX(i, k, n)] * col[k];
            col[i] = -sum / T[IX(i, i, n)];
        }
    }
    for (int i = 0; i < n; i++) { /* x0 = J0 c */
        double sum = 0;
        for (int k = i; k < n; k++)
            sum += J0[IX(i, k, n)] * ws->c[k];
        ws->x0[i] = sum;
    }
}

/* ---------- constraints: general rows, x >= 0, -x >= -u, (phase 1) t >= 0 ---------- */

static double upper(const lsi_problem *p, int j) { return p->u != NULL ? p->u[j] : INFINITY; }

static double rhs_of(const lsi_workspace *ws, int i)
{
    const lsi_problem *p = ws->p;
    int n = ws->n, nc = p->nc;
    if (i < nc)
        return p->d[i] - ws->dshift;
    if (i < nc + n)
        return 0;
    if (i < nc + 2 * n)
        return -upper(p, i - nc - n);
    return 0;
}

static double norm_of(const lsi_workspace *ws, int i)
{
    if (i < ws->p->nc)
        return ws->phase1 ? sqrt(ws->cn[i] * ws->cn[i] + 1) : ws->cn[i];
    return 1;
}

/* Dense normal of constraint i (size N) into np. */
static void normal_of(lsi_workspace *ws, int i, double *np)
{
    const lsi_problem *p = ws->p;
    int n = ws->n, nc = p->nc;
    memset(np, 0, (size_t)ws->N * sizeof(double));
    if (i < nc) {
        for (int j = 0; j < n; j++)
            np[j] = p->C[(size_t)i + (size_t)j * (size_t)p->ldc];
        if (ws->phase1)
            np[n] = 1;
    } else if (i < nc + n) {
        np[i - nc] = 1;
    } else if (i < nc + 2 * n) {
        np[i - nc - n] = -1;
    } else {
        np[n] = 1;
    }
}

/* s_i = c_i^T x - d_i for every constraint (+inf for an infinite upper bound). */
static void values(lsi_workspace *ws, const double *x)
{
    const lsi_problem *p = ws->p;
    int n = ws->n, nc = p->nc;
    double *restrict s = ws->s;
    double t = ws->phase1 ? x[n] : 0;
    for (int i = 0; i < nc; i++)
        s[i] = t - (p->d[i] - ws->dshift);
    /* C x four columns at a time: this is the solver's hottest loop */
    int j = 0;
    for (; j + 4 <= n; j += 4) {
        const double *restrict c0 = PX(p->C, j, p->ldc), *restrict c1 = PX(p->C, j + 1, p->ldc);
        const double *restrict c2 = PX(p->C, j + 2, p->ldc), *restrict c3 = PX(p->C, j + 3, p->ldc);
        double x0 = x[j], x1 = x[j + 1], x2 = x[j + 2], x3 = x[j + 3];
        if (x0 == 0 && x1 == 0 && x2 == 0 && x3 == 0)
            continue;
        for (int i = 0; i < nc; i++)
            s[i] += c0[i] * x0 + c1[i] * x1 + c2[i] * x2 + c3[i] * x3;
    }
    for (; j < n; j++) {
        const double *restrict cj = PX(p->C, j, p->ldc);
        double xj = x[j];
        if (xj != 0)
            for (int i = 0; i < nc; i++)
                s[i] += cj[i] * xj;
    }
    for (int k = 0; k < n; k++) {
        s[nc + k] = x[k];
        double u = upper(p, k);
        s[nc + n + k] = isinf(u) ? INFINITY : u - x[k];
    }
    if (ws->phase1)
        s[nc + 2 * n] = x[n];
}

static double vnorm(const double *v, int n)
{
    double s = 0;
    for (int i = 0; i < n; i++)
        s += v[i] * v[i];
    return sqrt(s);
}

static double tol_of(const lsi_workspace *ws, int i, double xn)
{
    return LSI_FEAS_TOL * (fabs(rhs_of(ws, i)) + norm_of(ws, i) * xn);
}

/* ---------- Goldfarb-Idnani ---------- */

static void rot(double *a, double *b, double c, double s)
{
    double ta = *a, tb = *b;
    *a = c * ta + s * tb;
    *b = -s * ta + c * tb;
}

/* Append constraint p (dv = J^T np): rotate dv[q+1..N) into dv[q], J's columns along. */
static void add_active(lsi_workspace *ws, int p, double up)
{
    int N = ws->N, q = ws->q;
    double *J = ws->J, *dv = ws->dv;
    for (int k = N - 1; k > q; k--) {
        if (dv[k] == 0)
            continue;
        double h = hypot(dv[k - 1], dv[k]), c = dv[k - 1] / h, s = dv[k] / h;
        dv[k - 1] = h;
        dv[k] = 0;
        double *ja = PX(J, (k - 1), N), *jb = PX(J, k, N);
        for (int i = 0; i < N; i++)
            rot(&ja[i], &jb[i], c, s);
    }
    for (int i = 0; i <= q; i++)
        ws->Rg[IX(i, q, N)] = dv[i];
    ws->act[q] = p;
    ws->ua[q] = up;
    ws->on[p] = 1;
    ws->q = q + 1;
}

/* Remove the constraint at active position l; restore Rg's triangle by rotations. */
static void drop_active(lsi_workspace *ws, int l)
{
    int N = ws->N, q = ws->q;
    double *Rg = ws->Rg, *J = ws->J;
    ws->on[ws->act[l]] = 0;
    for (int j = l; j < q - 1; j++) {
        memcpy(PX(Rg, j, N), PX(Rg, (j + 1), N), (size_t)(j + 2) * sizeof(double));
        ws->act[j] = ws->act[j + 1];
        ws->ua[j] = ws->ua[j + 1];
    }
    for (int j = l; j < q - 1; j++) {
        double a = Rg[IX(j, j, N)], b = Rg[IX(j + 1, j, N)];
        if (b == 0)
            continue;
        double h = hypot(a, b), c = a / h, s = b / h;
        Rg[IX(j, j, N)] = h;
        Rg[IX(j + 1, j, N)] = 0;
        for (int k = j + 1; k < q - 1; k++)
            rot(&Rg[IX(j, k, N)], &Rg[IX(j + 1, k, N)], c, s);
        double *ja = PX(J, j, N), *jb = PX(J, (j + 1), N);
        for (int i = 0; i < N; i++)
            rot(&ja[i], &jb[i], c, s);
    }
    ws->q = q - 1;
}

/* dv = J^T np, z = J[:, q:] dv[q:], r = Rg^-1 dv[0:q] for constraint p (np its normal);
 * returns ||dv[q:]||^2. A bound's normal is +-e_j: dv is then +-row j of J. */
static double directions(lsi_workspace *ws, int p, double *dn2)
{
    int N = ws->N, q = ws->q, nc = ws->p->nc, n = ws->n;
    const double *J = ws->J, *Rg = ws->Rg;
    double *dv = ws->dv, *z = ws->z, *r = ws->r, *np = ws->np;
    *dn2 = 0;
    int row = p < nc ? -1 : p < nc + n ? p - nc : p < nc + 2 * n ? p - nc - n : n;
    double sign = p >= nc + n && p < nc + 2 * n ? -1.0 : 1.0;
    for (int k = 0; k < N; k++) {
        const double *jk = PX(J, k, N);
        double sum = 0;
        if (row >= 0) {
            sum = sign * jk[row];
        } else {
            for (int i = 0; i < N; i++)
                sum += jk[i] * np[i];
        }
        dv[k] = sum;
        *dn2 += sum * sum;
    }
    double zz = 0;
    for (int i = 0; i < N; i++)
        z[i] = 0;
    for (int k = q; k < N; k++) {
        zz += dv[k] * dv[k];
        const double *jk = PX(J, k, N);
        for (int i = 0; i < N; i++)
            z[i] += jk[i] * dv[k];
    }
    for (int i = q - 1; i >= 0; i--) {
        double sum = dv[i];
        for (int k = i + 1; k < q; k++)
            sum -= Rg[IX(i, k, N)] * r[k];
        r[i] = sum / Rg[IX(i, i, N)];
    }
    return zz;
}

enum { GI_OPTIMAL = 0, GI_INFEASIBLE = 1, GI_CAP = 2 };

/* Start a phase at x0 (and t = 0) with J = J0 (and tdiag), nothing active. */
static void gi_start(lsi_workspace *ws, int phase1, double dshift)
{
    int n = ws->n;
    ws->phase1 = phase1;
    ws->N = n + (phase1 ? 1 : 0);
    ws->ncons = ws->p->nc + 2 * n + (phase1 ? 1 : 0);
    ws->dshift = dshift;
    ws->q = 0;
    int N = ws->N;
    memset(ws->J, 0, (size_t)N * (size_t)N * sizeof(double));
    for (int k = 0; k < n; k++)
        memcpy(PX(ws->J, k, N), PX(ws->J0, k, n), (size_t)n * sizeof(double));
    memcpy(ws->x, ws->x0, (size_t)n * sizeof(double));
    if (phase1) {
        ws->J[IX(n, n, N)] = ws->tdiag;
        ws->x[n] = 0;
    }
    memset(ws->on, 0, (size_t)ws->ncons);
}

/* The most violated inactive constraint (scaled by its norm), or -1. */
static int most_violated(lsi_workspace *ws)
{
    values(ws, ws->x);
    double xn = vnorm(ws->x, ws->N), worst = 0;
    int p = -1;
    for (int i = 0; i < ws->ncons; i++) {
        double si = ws->s[i];
        if (!(si < 0) || ws->on[i] || !(si < -tol_of(ws, i, xn)))
            continue;
        double sc = si / norm_of(ws, i);
        if (sc < worst) {
            worst = sc;
            p = i;
        }
    }
    return p;
}

static int gi_run(lsi_workspace *ws, int max_iter, int *iters)
{
    int N = ws->N;
    *iters = 0;
    for (;;) {
        int p = most_violated(ws);
        if (p < 0)
            return GI_OPTIMAL;
        normal_of(ws, p, ws->np);
        double up = 0;
        for (;;) {
            if (++*iters > max_iter)
                return GI_CAP;
            double dn2, zz = directions(ws, p, &dn2);
            int kdrop = -1;
            double t1 = INFINITY;
            for (int l = 0; l < ws->q; l++)
                if (ws->r[l] > 0 && ws->ua[l] / ws->r[l] < t1) {
                    t1 = ws->ua[l] / ws->r[l];
                    kdrop = l;
                }
            if (zz <= LSI_DEP_TOL * LSI_DEP_TOL * dn2) {
                if (kdrop < 0)
                    return GI_INFEASIBLE; /* Farkas: no step reaches constraint p */
                for (int l = 0; l < ws->q; l++)
                    ws->ua[l] -= t1 * ws->r[l];
                up += t1;
                drop_active(ws, kdrop);
                continue;
            }
            double sp = -rhs_of(ws, p);
            for (int i = 0; i < N; i++)
                sp += ws->np[i] * ws->x[i];
            double t2 = sp < 0 ? -sp / zz : 0, t = t2 < t1 ? t2 : t1;
            for (int i = 0; i < N; i++)
                ws->x[i] += t * ws->z[i];
            for (int l = 0; l < ws->q; l++)
                ws->ua[l] -= t * ws->r[l];
            up += t;
            if (t2 <= t1) {
                add_active(ws, p, up);
                break;
            }
            drop_active(ws, kdrop);
        }
    }
}

/* ---------- the solve ---------- */

static lux_status check(const lsi_workspace *ws, const lsi_problem *p)
{
    if (p->n < 1 || p->n > ws->ncap || p->nc < 0 || p->nc > ws->nccap || p->nblocks < 0 ||
        p->nblocks > LSI_BLOCKS_MAX || (p->nblocks > 0 && p->blocks == NULL) ||
        !isfinite(p->mu) || p->mu < 0 || (p->nc > 0 && (p->C == NULL || p->d == NULL)) ||
        p->ldc < p->nc)
        return LUX_EINVAL;
    for (int b = 0; b < p->nblocks; b++) {
        const lsi_block *bk = &p->blocks[b];
        if (bk->m < 0 || bk->lda < bk->m || (bk->m > 0 && (bk->A == NULL || bk->b == NULL)))
            return LUX_EINVAL;
        for (int i = 0; i < bk->m; i++) {
            if (!isfinite(bk->b[i]) || (bk->w != NULL && !(isfinite(bk->w[i]) && bk->w[i] >= 0)))
                return LUX_EINVAL;
            for (int j = 0; j < p->n; j++)
                if (!isfinite(bk->A[(size_t)i + (size_t)j * (size_t)bk->lda]))
                    return LUX_EINVAL;
        }
    }
    for (int j = 0; j < p->n; j++)
        if (p->u != NULL && (isnan(p->u[j]) || p->u[j] < 0))
            return LUX_EINVAL;
    for (int i = 0; i < p->nc; i++) {
        if (!isfinite(p->d[i]))
            return LUX_EINVAL;
        for (int j = 0; j < p->n; j++)
            if (!isfinite(p->C[(size_t)i + (size_t)j * (size_t)p->ldc]))
                return LUX_EINVAL;
    }
    return LUX_OK;
}

static double objective(const lsi_problem *p, const double *x)
{
    double f = 0;
    for (int b = 0; b < p->nblocks; b++) {
        const lsi_block *bk = &p->blocks[b];
        for (int i = 0; i < bk->m; i++) {
            double wi = bk->w != NULL ? bk->w[i] : 1.0;
            if (wi == 0)
                continue;
            double r = -bk->b[i];
            for (int j = 0; j < p->n; j++)
                r += bk->A[(size_t)i + (size_t)j * (size_t)bk->lda] * x[j];
            f += wi * wi * r * r;
        }
    }
    for (int j = 0; j < p->n; j++)
        f += p->mu * x[j] * x[j];
    return f;
}

/* x from the workspace's iterate, projected into [0, u], active bounds exactly on. */
static void take_x(lsi_workspace *ws, double *x)
{
    int n = ws->n, nc = ws->p->nc;
    for (int j = 0; j < n; j++) {
        double v = ws->x[j], u = upper(ws->p, j);
        x[j] = v < 0 ? 0 : v > u ? u : v;
    }
    for (int l = 0; l < ws->q; l++) {
        int k = ws->act[l];
        if (k >= nc && k < nc + n)
            x[k - nc] = 0;
        else if (k >= nc + n && k < nc + 2 * n)
            x[k - nc - n] = upper(ws->p, k - nc - n);
    }
}

/* Misses of x against the original constraints: the worst, its index; returns 1 when
 * every general constraint is met to tolerance. */
static int misses(lsi_workspace *ws, const double *x, double *max_miss, int *worst)
{
    ws->phase1 = 0;
    ws->dshift = 0;
    values(ws, x);
    double xn = vnorm(x, ws->n);
    int ok = 1;
    *max_miss = 0;
    *worst = -1;
    for (int i = 0; i < ws->p->nc; i++) {
        if (ws->s[i] < -tol_of(ws, i, xn))
            ok = 0;
        if (-ws->s[i] > *max_miss) {
            *max_miss = -ws->s[i];
            *worst = i;
        }
    }
    return ok;
}

/* Phase 1's weight: t^2 counts LSI_PHASE1_WEIGHT times the objective's scale per unit of
 * the constraints' scale. */
static double phase1_tdiag(const lsi_workspace *ws)
{
    const lsi_problem *p = ws->p;
    int n = ws->n;
    double fs = ws->f2, dmax = 0, rmax = 0;
    for (int k = 0; k < n; k++) {
        fs += ws->c[k] * ws->c[k];
        double t = fabs(ws->T[IX(k, k, n)]);
        rmax = t > rmax ? t : rmax;
    }
    fs += rmax * rmax;
    double xn = vnorm(ws->x0, n);
    for (int i = 0; i < p->nc; i++) {
        double a = fabs(p->d[i]), b = ws->cn[i] * xn;
        dmax = a > dmax ? a : dmax;
        dmax = b > dmax ? b : dmax;
    }
    if (!(dmax > 0))
        dmax = 1;
    return dmax / sqrt(LSI_PHASE1_WEIGHT * fs);
}

lux_status lsi_solve(lsi_workspace *ws, const lsi_problem *p, const lsi_options *opt,
                     double *x, lsi_result *res)
{
    lsi_result rr;
    memset(&rr, 0, sizeof rr);
    rr.worst = -1;
    if (res != NULL)
        *res = rr;
    if (ws == NULL || p == NULL || x == NULL)
        return LUX_EINVAL;
    lux_status st = check(ws, p);
    if (st != LUX_OK)
        return st;
    ws->p = p;
    ws->n = p->n;
    int n = p->n, nc = p->nc;
    for (int i = 0; i < nc; i++) {
        double s = 0;
        for (int j = 0; j < n; j++) {
            double cij = p->C[(size_t)i + (size_t)j * (size_t)p->ldc];
            s += cij * cij;
        }
        ws->cn[i] = sqrt(s);
    }
    factor(ws, p, &rr.mu_floor);
    int max_iter = opt != NULL && opt->max_iter > 0 ? opt->max_iter : 20 * (n + nc) + 200;
    gi_start(ws, 0, 0);
    int g = gi_run(ws, max_iter, &rr.iterations);
    int lam_ok = g == GI_OPTIMAL; /* the active set is an optimum of the original or
                                     of the relaxed problem */
    if (g == GI_INFEASIBLE) {
        /* phase 1: the least uniform relaxation t of the general constraints */
        ws->tdiag = phase1_tdiag(ws);
        gi_start(ws, 1, 0);
        g = gi_run(ws, max_iter, &rr.phase1_iterations);
        take_x(ws, x);
        int w;
        misses(ws, x, &rr.relax, &w);
        if (g == GI_OPTIMAL) {
            /* phase 2: the best fit among looks missing by no more than t */
            double shift = rr.relax; /* phase 1's look meets d - shift exactly */
            gi_start(ws, 0, shift);
            int g2 = gi_run(ws, max_iter, &rr.iterations);
            lam_ok = g2 == GI_OPTIMAL;
            if (lam_ok)
                take_x(ws, x);
            /* else phase 1's look stands: it misses by t and no more */
        }
    } else {
        take_x(ws, x);
    }
    rr.feasible = misses(ws, x, &rr.max_miss, &rr.worst);
    rr.objective = objective(p, x);
    int na = 0;
    for (int l = 0; l < ws->q; l++)
        na += ws->act[l] < nc;
    rr.nactive = na;
    if (opt != NULL && opt->lambda != NULL) {
        memset(opt->lambda, 0, (size_t)(nc + 2 * n) * sizeof(double));
        if (lam_ok)
            for (int l = 0; l < ws->q; l++)
                if (ws->act[l] < nc + 2 * n)
                    opt->lambda[ws->act[l]] = 2 * ws->ua[l];
    }
    if (res != NULL)
        *res = rr;
    if (g == GI_CAP)
        return LUX_ENOCONV;
    return rr.feasible ? LUX_OK : LUX_EINFEAS;
}
