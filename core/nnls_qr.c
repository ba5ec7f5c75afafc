/* The QR of the free columns for core/nnls.c: dot products and norms, Householder
 * reflections and their stored history, the operator's formed (and kept) columns, and
 * adding and removing free columns (shared internals: core/nnls_int.h). */
#include "nnls_int.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

double nnls_norm2(const double *x, int len)
{
    v2d s0 = {0, 0}, s1 = {0, 0};
    int i = 0;
    for (; i + 4 <= len; i += 4) {
        v2d a = ld2(x + i), c = ld2(x + i + 2);
        s0 += a * a;
        s1 += c * c;
    }
    double ss = hsum(s0 + s1);
    for (; i < len; i++)
        ss += x[i] * x[i];
    if (ss > 1e-280 && ss < 1e280)
        return sqrt(ss);
    double big = 0;
    for (i = 0; i < len; i++) {
        double a = fabs(x[i]);
        big = a > big ? a : big;
    }
    if (big == 0 || !isfinite(big))
        return big;
    double sc = 1.0 / big, acc = 0;
    for (i = 0; i < len; i++)
        acc += (x[i] * sc) * (x[i] * sc);
    return big * sqrt(acc);
}

double nnls_dot(const double *restrict a, const double *restrict b, int len)
{
    v2d s0 = {0, 0}, s1 = {0, 0};
    int i = 0;
    for (; i + 4 <= len; i += 4) {
        s0 += ld2(a + i) * ld2(b + i);
        s1 += ld2(a + i + 2) * ld2(b + i + 2);
    }
    double s = hsum(s0 + s1);
    for (; i < len; i++)
        s += a[i] * b[i];
    return s;
}

/* Apply H = I - tau v vᵀ (v of length len) to nc columns of P (stride ldp). */
void nnls_hh_apply(const double *restrict v, int len, double tau, double *P, size_t ldp,
                     int nc)
{
    int c = 0;
    for (; c + 4 <= nc; c += 4) {
        double *restrict p0 = P + (size_t)c * ldp, *restrict p1 = p0 + ldp;
        double *restrict p2 = p1 + ldp, *restrict p3 = p2 + ldp;
        v2d a0 = {0, 0}, a1 = {0, 0}, a2 = {0, 0}, a3 = {0, 0};
        int i = 0;
        for (; i + 2 <= len; i += 2) {
            v2d vi = ld2(v + i);
            a0 += vi * ld2(p0 + i);
            a1 += vi * ld2(p1 + i);
            a2 += vi * ld2(p2 + i);
            a3 += vi * ld2(p3 + i);
        }
        double d0 = hsum(a0), d1 = hsum(a1), d2 = hsum(a2), d3 = hsum(a3);
        if (i < len) {
            d0 += v[i] * p0[i];
            d1 += v[i] * p1[i];
            d2 += v[i] * p2[i];
            d3 += v[i] * p3[i];
        }
        d0 *= tau;
        d1 *= tau;
        d2 *= tau;
        d3 *= tau;
        v2d e0 = {d0, d0}, e1 = {d1, d1}, e2 = {d2, d2}, e3 = {d3, d3};
        i = 0;
        for (; i + 2 <= len; i += 2) {
            v2d vi = ld2(v + i);
            st2(p0 + i, ld2(p0 + i) - e0 * vi);
            st2(p1 + i, ld2(p1 + i) - e1 * vi);
            st2(p2 + i, ld2(p2 + i) - e2 * vi);
            st2(p3 + i, ld2(p3 + i) - e3 * vi);
        }
        if (i < len) {
            p0[i] -= d0 * v[i];
            p1[i] -= d1 * v[i];
            p2[i] -= d2 * v[i];
            p3[i] -= d3 * v[i];
        }
    }
    for (; c < nc; c++) {
        double *restrict p0 = P + (size_t)c * ldp;
        double d = tau * nnls_dot(v, p0, len);
        v2d e = {d, d};
        int i = 0;
        for (; i + 2 <= len; i += 2)
            st2(p0 + i, ld2(p0 + i) - e * ld2(v + i));
        if (i < len)
            p0[i] -= d * v[i];
    }
}

/* Apply two reflections in turn, H2 H1 (v1 from row p1, v2 from row p2, absolute row
 * indices, rows below M), to nc columns of P (stride ldp) in one pass for the products and
 * one for the update: with c12 = v2ᵀv1, H2 H1 t = t - d1 v1 - d2 v2 where d1 = tau1 v1ᵀt
 * and d2 = tau2 (v2ᵀt - d1 c12). Halves the sweeps over the panel against two hh_apply. */
static void hh_apply2(const double *v1, int p1, double tau1, const double *v2, int p2,
                      double tau2, int M, double *P, size_t ldp, int nc)
{
    const int hi = p1 > p2 ? p1 : p2, len = M - hi;
    const double *w1 = v1 + hi, *w2 = v2 + hi;
    double c12 = nnls_dot(w1, w2, len);
    int c = 0;
    for (; c + 4 <= nc; c += 4) { /* four columns: 6 loads feed 8 products per row pair */
        double *t[4], a1[4], a2[4], d1[4], d2[4];
        for (int q = 0; q < 4; q++) {
            t[q] = P + (size_t)(c + q) * ldp;
            a1[q] = a2[q] = 0;
            for (int r = p1; r < hi; r++)
                a1[q] += v1[r] * t[q][r];
            for (int r = p2; r < hi; r++)
                a2[q] += v2[r] * t[q][r];
        }
        double *u0 = t[0] + hi, *u1 = t[1] + hi, *u2 = t[2] + hi, *u3 = t[3] + hi;
        v2d s10 = {0, 0}, s20 = {0, 0}, s11 = {0, 0}, s21 = {0, 0};
        v2d s12 = {0, 0}, s22 = {0, 0}, s13 = {0, 0}, s23 = {0, 0};
        int i = 0;
        for (; i + 2 <= len; i += 2) {
            v2d x1 = ld2(w1 + i), x2 = ld2(w2 + i), y;
            y = ld2(u0 + i);
            s10 += x1 * y;
            s20 += x2 * y;
            y = ld2(u1 + i);
            s11 += x1 * y;
            s21 += x2 * y;
            y = ld2(u2 + i);
            s12 += x1 * y;
            s22 += x2 * y;
            y = ld2(u3 + i);
            s13 += x1 * y;
            s23 += x2 * y;
        }
        a1[0] += hsum(s10);
        a2[0] += hsum(s20);
        a1[1] += hsum(s11);
        a2[1] += hsum(s21);
        a1[2] += hsum(s12);
        a2[2] += hsum(s22);
        a1[3] += hsum(s13);
        a2[3] += hsum(s23);
        for (int q = 0; q < 4; q++) {
            if (i < len) {
                a1[q] += w1[i] * t[q][hi + i];
                a2[q] += w2[i] * t[q][hi + i];
            }
            d1[q] = tau1 * a1[q];
            d2[q] = tau2 * (a2[q] - d1[q] * c12);
            for (int r = p1; r < hi; r++)
                t[q][r] -= d1[q] * v1[r];
            for (int r = p2; r < hi; r++)
                t[q][r] -= d2[q] * v2[r];
            if (i < len)
                t[q][hi + i] -= d1[q] * w1[i] + d2[q] * w2[i];
        }
        v2d e10 = {d1[0], d1[0]}, e20 = {d2[0], d2[0]}, e11 = {d1[1], d1[1]};
        v2d e21 = {d2[1], d2[1]}, e12 = {d1[2], d1[2]}, e22 = {d2[2], d2[2]};
        v2d e13 = {d1[3], d1[3]}, e23 = {d2[3], d2[3]};
        for (int r = 0; r + 2 <= len; r += 2) {
            v2d x1 = ld2(w1 + r), x2 = ld2(w2 + r);
            st2(u0 + r, ld2(u0 + r) - (e10 * x1 + e20 * x2));
            st2(u1 + r, ld2(u1 + r) - (e11 * x1 + e21 * x2));
            st2(u2 + r, ld2(u2 + r) - (e12 * x1 + e22 * x2));
            st2(u3 + r, ld2(u3 + r) - (e13 * x1 + e23 * x2));
        }
    }
    for (; c < nc; c += 2) {
        const int two = c + 1 < nc;
        double *t0 = P + (size_t)c * ldp, *t1 = two ? t0 + ldp : t0; /* t1 may alias t0 */
        double a10 = 0, a20 = 0, a11 = 0, a21 = 0;
        for (int i = p1; i < hi; i++) { /* rows only one vector reaches */
            a10 += v1[i] * t0[i];
            a11 += v1[i] * t1[i];
        }
        for (int i = p2; i < hi; i++) {
            a20 += v2[i] * t0[i];
            a21 += v2[i] * t1[i];
        }
        double *u0 = t0 + hi, *u1 = t1 + hi;
        v2d s10 = {0, 0}, s20 = {0, 0}, s11 = {0, 0}, s21 = {0, 0};
        int i = 0;
        for (; i + 2 <= len; i += 2) {
            v2d x1 = ld2(w1 + i), x2 = ld2(w2 + i), y0 = ld2(u0 + i), y1 = ld2(u1 + i);
            s10 += x1 * y0;
            s20 += x2 * y0;
            s11 += x1 * y1;
            s21 += x2 * y1;
        }
        a10 += hsum(s10);
        a20 += hsum(s20);
        a11 += hsum(s11);
        a21 += hsum(s21);
        if (i < len) {
            a10 += w1[i] * u0[i];
            a20 += w2[i] * u0[i];
            a11 += w1[i] * u1[i];
            a21 += w2[i] * u1[i];
        }
        double d10 = tau1 * a10, d20 = tau2 * (a20 - d10 * c12);
        double d11 = tau1 * a11, d21 = tau2 * (a21 - d11 * c12);
        if (!two)
            d11 = d21 = 0;
        for (int r = p1; r < hi; r++) {
            t0[r] -= d10 * v1[r];
            t1[r] -= d11 * v1[r];
        }
        for (int r = p2; r < hi; r++) {
            t0[r] -= d20 * v2[r];
            t1[r] -= d21 * v2[r];
        }
        v2d e10 = {d10, d10}, e20 = {d20, d20}, e11 = {d11, d11}, e21 = {d21, d21};
        i = 0;
        if (two) {
            for (; i + 2 <= len; i += 2) {
                v2d x1 = ld2(w1 + i), x2 = ld2(w2 + i);
                st2(u0 + i, ld2(u0 + i) - (e10 * x1 + e20 * x2));
                st2(u1 + i, ld2(u1 + i) - (e11 * x1 + e21 * x2));
            }
            if (i < len) {
                u0[i] -= d10 * w1[i] + d20 * w2[i];
                u1[i] -= d11 * w1[i] + d21 * w2[i];
            }
        } else {
            for (; i + 2 <= len; i += 2)
                st2(u0 + i, ld2(u0 + i) - (e10 * ld2(w1 + i) + e20 * ld2(w2 + i)));
            if (i < len)
                u0[i] -= d10 * w1[i] + d20 * w2[i];
        }
    }
}

/* Householder reflection for x (len), given xn = ||x[1:]||: v[0] = 1 and
 * (I - tau v vᵀ) x = beta e1. */
static double hh_make(const double *x, int len, double xn, double *v, double *tau)
{
    double alpha = x[0]; /* xn = ||x[1:len]|| */
    v[0] = 1.0;
    if (xn == 0) {
        *tau = 0;
        for (int i = 1; i < len; i++)
            v[i] = 0;
        return alpha;
    }
    double beta = -copysign(hypot(alpha, xn), alpha);
    *tau = (beta - alpha) / beta;
    double sc = 1.0 / (alpha - beta);
    for (int i = 1; i < len; i++)
        v[i] = x[i] * sc;
    return beta;
}

/* ---------- the stored history (Qᵀ) ---------- */

/* P <- Qᵀ P for nc columns of length M (stride ldp). */
void nnls_apply_history(const nnls_workspace *ws, double *P, size_t ldp, int nc)
{
    const int M = ws->M;
    for (int c0 = 0; c0 < nc; c0 += GROUP) {
        int cn = nc - c0 < GROUP ? nc - c0 : GROUP;
        double *Pc = P + (size_t)c0 * ldp;
        for (int o = 0; o < ws->nops; o++) {
            const nnls_op *op = &ws->ops[o];
            if (op->kind == OP_HH) {
                double tau = ws->tau[op->idx];
                const nnls_op *nx = o + 1 < ws->nops ? op + 1 : NULL;
                if (cn > 1 && nx && nx->kind == OP_HH && tau != 0 && ws->tau[nx->idx] != 0) {
                    hh_apply2(vcol(ws, op->idx), op->row, tau, vcol(ws, nx->idx), nx->row,
                              ws->tau[nx->idx], M, Pc, ldp, cn);
                    o++;
                } else if (tau != 0) {
                    nnls_hh_apply(vcol(ws, op->idx) + op->row, M - op->row, tau, Pc + op->row,
                             ldp, cn);
                }
                continue;
            }
            const double *gc = ws->gc + op->idx, *gs = ws->gs + op->idx;
            for (int c = 0; c < cn; c++) {
                double *col = Pc + (size_t)c * ldp + op->row;
                for (int t = 0; t < op->count; t++) {
                    double a = col[t], b = col[t + 1];
                    col[t] = gc[t] * a + gs[t] * b;
                    col[t + 1] = gc[t] * b - gs[t] * a;
                }
            }
        }
    }
}

/* ---------- kept columns of an operator ---------- */

void nnls_cols_clear(nnls_workspace *ws)
{
    for (int j = 0; j < ws->ncap; j++)
        ws->cslot[j] = -1;
    for (int s = 0; s < ws->slots_max; s++)
        ws->ccol[s] = -1;
    ws->ctop = ws->nslots;
    ws->cM = 0;
    ws->cop = NULL;
    ws->cctx = NULL;
    ws->nvalid = 0;
}

void nnls_keep_columns(nnls_workspace *ws, int on)
{
    ws->keep = on != 0;
    if (!ws->keep)
        nnls_cols_clear(ws);
}

/* The next reflection's slot: evict the kept columns up to it. */
static int claim_slot(nnls_workspace *ws)
{
    int slot = ws->nslot_used++;
    for (; ws->ctop <= slot && ws->ctop < ws->nslots; ws->ctop++) {
        int j = ws->ccol[ws->ctop];
        if (j >= 0)
            ws->cslot[j] = -1;
        ws->ccol[ws->ctop] = -1;
    }
    if (ws->ctop <= slot)
        ws->ctop = slot + 1;
    return slot;
}

/* Keep column j (m doubles at col) in the slot below the kept ones, if that leaves room
 * for `reserve` more reflections. */
static void keep_column(nnls_workspace *ws, int j, const double *col, int reserve)
{
    int slot = ws->ctop - 1;
    if (ws->cslot[j] >= 0 || slot < ws->nslot_used + reserve)
        return;
    memcpy(vcol(ws, slot), col, (size_t)ws->m * sizeof(double));
    ws->ccol[slot] = j;
    ws->cslot[j] = slot;
    ws->ctop = slot;
}

void nnls_op_columns(nnls_workspace *ws, const int *cols, int c, double *P, size_t ldp)
{
    const size_t mb = (size_t)ws->m * sizeof(double);
    for (int c0 = 0; c0 < c; c0 += NNLS_BLOCK) {
        int cn = c - c0 < NNLS_BLOCK ? c - c0 : NNLS_BLOCK, form[NNLS_BLOCK], nf = 0;
        const int *js = cols + c0;
        double *Pc = P + (size_t)c0 * ldp;
        for (int s = 0; s < cn; s++)
            if (ws->cslot[js[s]] < 0)
                form[nf++] = js[s];
        /* the columns to form, packed at the front, then moved to their places (from
         * the back: a packed column never lies beyond its place) */
        if (nf > 0 && ws->op->columns) {
            ws->op->columns(ws->op->ctx, form, nf, Pc, ldp);
        } else {
            for (int t = 0; t < nf; t++)
                ws->op->column(ws->op->ctx, form[t], Pc + (size_t)t * ldp);
        }
        for (int s = cn - 1, t = nf - 1; s >= 0; s--) {
            int slot = ws->cslot[js[s]];
            double *dst = Pc + (size_t)s * ldp;
            if (slot < 0) {
                if (t != s)
                    memmove(dst, Pc + (size_t)t * ldp, mb);
                t--;
            }
        }
        for (int s = 0; s < cn; s++) {
            int slot = ws->cslot[js[s]];
            double *dst = Pc + (size_t)s * ldp;
            if (slot >= 0)
                memcpy(dst, vcol(ws, slot), mb);
            else
                keep_column(ws, js[s], dst, c);
        }
    }
}

/* Columns cols[0..c) of At into P (stride ldp): the operator's (kept or formed), else
 * nnls_stacked_column each. */
void nnls_stacked_columns(nnls_workspace *ws, const int *cols, int c, double *P, size_t ldp)
{
    if (!ws->op) {
        for (int s = 0; s < c; s++)
            nnls_stacked_column(ws, cols[s], P + (size_t)s * ldp);
        return;
    }
    nnls_op_columns(ws, cols, c, P, ldp);
    for (int s = 0; s < c; s++) {
        double *out = P + (size_t)s * ldp;
        if (ws->w)
            for (int i = 0; i < ws->m; i++)
                out[i] *= ws->w[i];
        if (ws->M > ws->m) {
            memset(out + ws->m, 0, (size_t)ws->n * sizeof(double));
            out[ws->m + cols[s]] = ws->smu;
        }
    }
}

/* out (M) = column j of At = [W A; sqrt(mu) I]. */
void nnls_stacked_column(nnls_workspace *ws, int j, double *out)
{
    if (ws->op) {
        nnls_stacked_columns(ws, &j, 1, out, (size_t)ws->M);
        return;
    }
    const double *a = ws->A + (size_t)j * (size_t)ws->lda;
    if (ws->w) {
        for (int i = 0; i < ws->m; i++)
            out[i] = ws->w[i] * a[i];
    } else {
        memcpy(out, a, (size_t)ws->m * sizeof(double));
    }
    if (ws->M > ws->m) {
        memset(out + ws->m, 0, (size_t)ws->n * sizeof(double));
        out[ws->m + j] = ws->smu;
    }
}



/* Append columns cols[0..c) to the free set (positions k, k+1, ...). A column whose new
 * diagonal would be <= dep * ||at_j|| is not added (acc[s] = 0). Returns how many were. */
int nnls_add_columns(nnls_workspace *ws, const int *cols, int c, double dep)
{
    const int M = ws->M;
    const size_t ldp = (size_t)M;
    /* Rebuild when the buffer is full, or when churn has left the history holding far more
     * reflections than free columns (every later column and residual pays for its length).
     * An operator's rebuild forms every free column again (m k each for a low-rank S, where
     * a dense A copies them), so it tolerates four times the churn. */
    if (ws->nslot_used + c > ws->nslots || ws->nops + c > ws->opcap ||
        (ws->k > 0 && ws->nops > (ws->op ? 8 : 2) * ws->k + 32))
        nnls_refactorize(ws);
    nnls_stacked_columns(ws, cols, c, ws->panel, ldp);
    nnls_apply_history(ws, ws->panel, ldp, c);
    int nacc = 0;
    for (int s = 0; s < c; s++) {
        double *P = ws->panel + (size_t)s * ldp;
        int j = cols[s], p = ws->k;
        ws->acc[s] = 0;
        if (p >= M)
            continue; /* no rows left: dependent on the free columns */
        if (p >= ws->kcap) {
            ws->free_capped = 1; /* the workspace's free-set bound */
            continue;
        }
        double tail = p + 1 < M ? nnls_norm2(P + p + 1, M - p - 1) : 0.0;
        double nrm = hypot(P[p], tail);
        if (!(nrm > dep * ws->cnorm[j]) || nrm == 0)
            continue;
        int slot = claim_slot(ws);
        double *v = vcol(ws, slot), tau;
        double beta = hh_make(P + p, M - p, tail, v + p, &tau);
        ws->tau[slot] = tau;
        double *Rp = rcol(ws, p);
        memcpy(Rp, P, (size_t)p * sizeof(double));
        Rp[p] = beta;
        ws->ops[ws->nops++] = (nnls_op){OP_HH, p, 0, slot};
        if (tau != 0 && s + 1 < c)
            nnls_hh_apply(v + p, M - p, tau, P + ldp + p, ldp, c - s - 1);
        ws->perm[p] = j;
        ws->state[j] = ST_FREE;
        ws->k++;
        ws->acc[s] = 1;
        nacc++;
    }
    return nacc;
}

/* Rebuild the QR of the free columns from A (the history buffer is full). */
void nnls_refactorize(nnls_workspace *ws)
{
    int k = ws->k;
    memcpy(ws->tmpi, ws->perm, (size_t)k * sizeof(int));
    ws->nops = ws->nslot_used = ws->ng = ws->k = 0;
    ws->refacts++;
    for (int off = 0; off < k; off += ws->blk) {
        int c = k - off < ws->blk ? k - off : ws->blk;
        nnls_add_columns(ws, ws->tmpi + off, c, 0.0);
        for (int s = 0; s < c; s++) {
            if (!ws->acc[s]) { /* exactly dependent now: leave at the lower bound */
                ws->state[ws->tmpi[off + s]] = ST_LOWER;
                ws->x[ws->tmpi[off + s]] = 0;
            }
        }
    }
}

/* Delete free position q: shift R left, restore triangular form by Givens rotations
 * (column by column, so each column's rows stay contiguous) and record the chain. */
void nnls_remove_position(nnls_workspace *ws, int q)
{
    int k = ws->k;
    for (int p = q; p + 1 < k; p++) {
        memcpy(rcol(ws, p), rcol(ws, p + 1), (size_t)(p + 2) * sizeof(double));
        ws->perm[p] = ws->perm[p + 1];
    }
    k = --ws->k;
    int cnt = k - q;
    if (cnt <= 0)
        return;
    if (ws->ng + cnt > ws->gcap || ws->nops >= ws->opcap) {
        nnls_refactorize(ws);
        return;
    }
    double *gc = ws->gc + ws->ng, *gs = ws->gs + ws->ng;
    for (int p = q; p < k; p++) {
        double *Rp = rcol(ws, p);
        for (int t = 0; t < p - q; t++) { /* rotations q .. p-1 */
            int i = q + t;
            double a = Rp[i], b = Rp[i + 1];
            Rp[i] = gc[t] * a + gs[t] * b;
            Rp[i + 1] = gc[t] * b - gs[t] * a;
        }
        double a = Rp[p], b = Rp[p + 1], h = hypot(a, b);
        double c = h > 0 ? a / h : 1.0, s = h > 0 ? b / h : 0.0;
        Rp[p] = h;
        Rp[p + 1] = 0;
        gc[p - q] = c;
        gs[p - q] = s;
    }
    ws->ops[ws->nops++] = (nnls_op){OP_GV, q, cnt, ws->ng};
    ws->ng += cnt;
}

/* ---------- residual, gradient, subproblem ---------- */

/* r = bt - At x (stacked, length M), recomputed from x and A. */
