/* The condition estimate of nnls.h (nnls_condest): Hager-Higham on A⁺ from the
 * solver's Householder QR. */
#include "nnls_int.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* out (n) = A⁺ xm (xm of length m) = R⁻¹ (Qᵀ xm)[0:n]. */
static void pinv_apply(nnls_workspace *ws, const double *xm, double *out)
{
    double *y = ws->vec;
    memcpy(y, xm, (size_t)ws->M * sizeof(double));
    nnls_apply_history(ws, y, (size_t)ws->M, 1);
    for (int p = ws->k - 1; p >= 0; p--) {
        const double *Rp = rcol(ws, p);
        double d = y[p] / Rp[p];
        y[p] = d;
        for (int i = 0; i < p; i++)
            y[i] -= d * Rp[i];
    }
    memcpy(out, y, (size_t)ws->k * sizeof(double));
}

/* out (m) = A⁺ᵀ yn = Q [R⁻ᵀ yn; 0] (the history holds reflections only). */
static void pinv_apply_t(nnls_workspace *ws, const double *yn, double *out)
{
    const int k = ws->k, M = ws->M;
    memset(out, 0, (size_t)M * sizeof(double));
    for (int p = 0; p < k; p++) {
        const double *Rp = rcol(ws, p);
        double s = yn[p];
        for (int i = 0; i < p; i++)
            s -= Rp[i] * out[i];
        out[p] = s / Rp[p];
    }
    for (int o = ws->nops - 1; o >= 0; o--) {
        const nnls_op *op = &ws->ops[o];
        double tau = ws->tau[op->idx];
        if (tau != 0)
            nnls_hh_apply(vcol(ws, op->idx) + op->row, M - op->row, tau, out + op->row,
                     (size_t)M, 1);
    }
}

static double norm1(const double *v, int len)
{
    double s = 0;
    for (int i = 0; i < len; i++)
        s += fabs(v[i]);
    return s;
}

lux_status nnls_condest(nnls_workspace *ws, const double *A, int m, int n, int lda,
                        double *cond)
{
    if (!ws || !A || !cond || m < 1 || n < 1 || m > ws->mcap || n > ws->ncap || lda < m ||
        n > ws->kcap)
        return LUX_EINVAL;
    double anorm = 0;
    for (int j = 0; j < n; j++) {
        const double *a = A + (size_t)j * (size_t)lda;
        if (!nnls_finite_all(a, m))
            return LUX_EINVAL;
        double s = norm1(a, m);
        if (s > anorm)
            anorm = s;
    }
    *cond = INFINITY;
    if (m < n || anorm == 0)
        return LUX_OK;
    ws->A = A;
    ws->op = NULL;
    ws->b = NULL;
    ws->w = NULL;
    ws->u = NULL;
    ws->m = ws->M = m;
    ws->n = n;
    ws->lda = lda;
    ws->mu = ws->smu = 0;
    ws->k = ws->nops = ws->nslot_used = ws->ng = ws->refacts = 0;
    size_t ns = ws->vlen / (size_t)m;
    ws->nslots = ns > (size_t)ws->slots_max ? ws->slots_max : (int)ns;
    ws->resumable = 0;
    nnls_cols_clear(ws); /* the slots are this estimate's now */
    for (int j = 0; j < n; j++)
        ws->cnorm[j] = 1;
    for (int j = 0; j < n; j++)
        ws->tmpi[j] = j;
    for (int off = 0; off < n; off += ws->blk) {
        int c = n - off < ws->blk ? n - off : ws->blk;
        int cols[NNLS_BLOCK];
        memcpy(cols, ws->tmpi + off, (size_t)c * sizeof(int));
        if (nnls_add_columns(ws, cols, c, 0.0) != c)
            return LUX_OK; /* exactly dependent column */
    }
    double rmax = 0;
    for (int p = 0; p < n; p++)
        rmax = fmax(rmax, fabs(rcol(ws, p)[p]));
    for (int p = 0; p < n; p++)
        if (!(fabs(rcol(ws, p)[p]) > (double)n * DBL_EPSILON * rmax))
            return LUX_OK;

    /* Hager's method with Higham's refinements (LAPACK dlacn2), on B = A⁺ (n x m). */
    double *xm = ws->r, *yn = ws->z, *zm = ws->panel, *sg = ws->g;
    for (int i = 0; i < m; i++)
        xm[i] = 1.0 / m;
    pinv_apply(ws, xm, yn);
    double est = norm1(yn, n);
    if (m > 1) {
        for (int i = 0; i < n; i++)
            sg[i] = yn[i] >= 0 ? 1.0 : -1.0;
        pinv_apply_t(ws, sg, zm);
        int jmax = 0;
        for (int i = 1; i < m; i++)
            if (fabs(zm[i]) > fabs(zm[jmax]))
                jmax = i;
        for (int it = 0; it < 4; it++) {
            memset(xm, 0, (size_t)m * sizeof(double));
            xm[jmax] = 1.0;
            pinv_apply(ws, xm, yn);
            double e = norm1(yn, n);
            int same = 1;
            for (int i = 0; i < n; i++)
                if ((yn[i] >= 0 ? 1.0 : -1.0) != sg[i])
                    same = 0;
            if (e <= est || same) {
                est = fmax(est, e);
                break;
            }
            est = e;
            for (int i = 0; i < n; i++)
                sg[i] = yn[i] >= 0 ? 1.0 : -1.0;
            pinv_apply_t(ws, sg, zm);
            int jnew = 0;
            for (int i = 1; i < m; i++)
                if (fabs(zm[i]) > fabs(zm[jnew]))
                    jnew = i;
            if (fabs(zm[jnew]) == fabs(zm[jmax]))
                break;
            jmax = jnew;
        }
        double sgn = 1.0;
        for (int i = 0; i < m; i++) {
            xm[i] = sgn * (1.0 + (double)i / (double)(m - 1));
            sgn = -sgn;
        }
        pinv_apply(ws, xm, yn);
        double alt = 2.0 * norm1(yn, n) / (3.0 * m);
        if (alt > est)
            est = alt;
    }
    *cond = anorm * est;
    return LUX_OK;
}
