/* nnls_reweight's active-set steps in the Gram space (nnls.h): when a stroke changes the
 * free set, Lawson-Hanson / BVLS steps on the normal equations of the free columns,
 * G = At_Fᵀ At_F held as its Cholesky factor U (upper, in R). A column enters by a
 * bordered append (its Gram column from the kept formed columns: m |F| flops, no
 * reflections to apply) and leaves by Givens rotations of U (k² flops). Every outer step
 * starts from the residual and gradient recomputed from x through the operator (the
 * first may take the one fast_refine computed at this x: ws->g_have), so each
 * subproblem is a semi-normal correction x_F += G⁻¹ g_F of the true gradient; x stays in
 * the box throughout. With the operator's gradient hook (op->gradient) the steps take
 * that gradient instead (no pass over the operator's rows) until it says x is the optimum
 * or stays unsettled for HOOK_UNSETTLED steps; one exact pass then decides, and if it
 * refutes the hook, exact passes as without it for the rest. The answer is only accepted by the caller's exact test: every free
 * level strictly inside, every column meeting its KKT condition at nnls_solve's
 * tolerance, the polish judged as in nnls_solve; anything else gives up (0). */
#include <float.h>

#include "nnls_int.h"

enum { GRAM_OUTER = 24 };   /* gradient passes before giving up */
#define GRAM_GUARD 1e5      /* most ratio of U's diagonal (the Gram's condition >= its square) */

enum { HOOK_UNSETTLED = 3 }; /* outer steps the hook's gradient may stay unsettled */

/* U's diagonal within GRAM_GUARD of itself. */
static int guard_ok(const nnls_workspace *ws)
{
    double dmin = INFINITY, dmax = 0;
    for (int p = 0; p < ws->k; p++) {
        double d = rcol(ws, p)[p];
        dmin = d < dmin ? d : dmin;
        dmax = d > dmax ? d : dmax;
    }
    return ws->k == 0 || (dmin > 0 && dmax <= GRAM_GUARD * dmin);
}

/* Drop position q: UᵀU loses row and column q (columns shifted left, the subdiagonal
 * they bring rotated away; U stays upper with a non-negative diagonal). */
static void chol_delete(nnls_workspace *ws, int q)
{
    int k = ws->k;
    for (int p = q; p + 1 < k; p++) {
        memcpy(rcol(ws, p), rcol(ws, p + 1), (size_t)(p + 2) * sizeof(double));
        ws->perm[p] = ws->perm[p + 1];
    }
    k = --ws->k;
    for (int p = q; p < k; p++) {
        double *Rp = rcol(ws, p), a = Rp[p], b = Rp[p + 1], h = hypot(a, b);
        double c = h > 0 ? a / h : 1.0, s = h > 0 ? b / h : 0.0;
        Rp[p] = h;
        Rp[p + 1] = 0;
        for (int t = p + 1; t < k; t++) {
            double *Rt = rcol(ws, t), u = Rt[p], v = Rt[p + 1];
            Rt[p] = c * u + s * v;
            Rt[p + 1] = c * v - s * u;
        }
    }
}

/* Append column j at position k, gcol = (G_Fj, G_jj): s = U⁻ᵀ G_Fj, d = sqrt(G_jj - sᵀs).
 * 0 (nothing changed) below the dependence cut, past the guard or at the free bound. */
static int chol_append(nnls_workspace *ws, int j, const double *gcol)
{
    const int k = ws->k;
    if (k >= ws->kcap)
        return 0;
    double *Rk = rcol(ws, k);
    for (int p = 0; p < k; p++)
        Rk[p] = (gcol[p] - nnls_dot(rcol(ws, p), Rk, p)) / rcol(ws, p)[p];
    double d2 = gcol[k] - nnls_dot(Rk, Rk, k);
    double cut = NNLS_DEP_TOL * DBL_EPSILON * ws->cnorm[j];
    if (!(d2 > cut * cut) || !(d2 < INFINITY))
        return 0;
    Rk[k] = sqrt(d2);
    ws->k++;
    if (!guard_ok(ws)) {
        ws->k--;
        return 0;
    }
    ws->perm[k] = j;
    ws->state[j] = ST_FREE;
    return 1;
}

/* The c columns at a bound with the largest scaled violations (each over tau_j) into
 * ws->cand; returns c. */
static int pick_entering(nnls_workspace *ws, double sc, int most)
{
    int c = 0;
    for (; c < most; c++) {
        int best = -1;
        double bv = 1.0;
        for (int j = 0; j < ws->n; j++) {
            if (ws->state[j] == ST_FREE || ws->isnew[j])
                continue;
            double t = sc * ws->cnorm[j], v = nnls_violation(ws, j);
            if (v > t && v / t > bv)
                best = j, bv = v / t;
        }
        if (best < 0)
            break;
        ws->cand[c] = best;
        ws->isnew[best] = 1;
    }
    return c;
}

/* enter through the operator's gram_cols hook (nothing formed): G in vec, its scratch
 * the panel. -1: off, no hook or it cannot (nothing changed); else as enter. */
static int enter_factors(nnls_workspace *ws, int c)
{
    const int k0 = ws->k;
    const size_t ldg = (size_t)(k0 + c), vlen = (size_t)ws->mcap + (size_t)ws->ncap;
    const nnls_operator *op = ws->op;
    if (!ws->use_hook || op == NULL || op->gram_cols == NULL || (size_t)c * ldg > vlen)
        return -1;
    int *js = ws->tmpi;
    memcpy(js, ws->perm, (size_t)k0 * sizeof *js);
    memcpy(js + k0, ws->cand, (size_t)c * sizeof *js);
    double *G = ws->vec;
    size_t plen = ((size_t)ws->mcap + (size_t)ws->ncap) * (size_t)ws->blk;
    if (!op->gram_cols(op->ctx, ws->w, js, k0, c, G, ldg, ws->panel, plen, !ws->hook_kept))
        return -1;
    ws->hook_kept = 1; /* nothing else writes the panel until nnls_gram_active returns */
    for (int s = 0; s < c; s++) {
        double *gcol = G + (size_t)s * ldg;
        gcol[k0 + s] += ws->mu;
        if (!chol_append(ws, ws->cand[s], gcol))
            return 0;
    }
    return 1;
}

/* Columns cand[0..c) into the factor, their Gram columns G_pj = Σ w_i² a_ip a_ij (+ mu at
 * p = j) from the operator's hook (nnls_gram_from_factors), else from the kept columns of
 * the free set and the formed new ones (panel): 0 when a free column is not kept or one
 * is refused. */
static int enter(nnls_workspace *ws, int c)
{
    const int m = ws->m, k0 = ws->k;
    const size_t ld = (size_t)ws->M;
    int f = enter_factors(ws, c);
    if (f >= 0)
        return f;
    ws->hook_kept = 0; /* the panel is about to hold formed columns */
    for (int q = 0; q < k0; q++)
        if (ws->cslot[ws->perm[q]] < 0)
            return 0;
    for (int s = 0; s < c; s++) /* only kept columns: forming one costs what the QR does */
        if (ws->cslot[ws->cand[s]] < 0)
            return 0;
    nnls_op_columns(ws, ws->cand, c, ws->panel, ld);
    double *wa = ws->vec, *gcol = ws->vec + m; /* vec holds mcap + ncap doubles */
    for (int s = 0; s < c; s++) {
        const double *a = ws->panel + (size_t)s * ld;
        for (int i = 0; i < m; i++) {
            double wi = ws->w ? ws->w[i] : 1.0;
            wa[i] = wi * wi * a[i];
        }
        int k = ws->k;
        for (int p = 0; p < k; p++) {
            const double *ap = p < k0 ? vcol(ws, ws->cslot[ws->perm[p]])
                                      : ws->panel + (size_t)(p - k0) * ld;
            gcol[p] = nnls_dot(ap, wa, m);
        }
        gcol[k] = nnls_dot(a, wa, m) + ws->mu;
        if (!chol_append(ws, ws->cand[s], gcol))
            return 0;
    }
    return 1;
}

/* Lawson-Hanson steps on the normal equations from x with gF (positions) = At_Fᵀ r:
 * z = G⁻¹ gF, a step to the first bound that z crosses (those columns leave), gF carried
 * as gF - G dx, until a full step stays strictly inside. Returns 1 if a column marked new
 * left again. */
static int inner(nnls_workspace *ws, double *x, double *gF, int *changes)
{
    double *z = ws->z, *t = ws->vec;
    int left_new = 0;
    for (int it = 0; ws->k > 0 && it <= ws->n; it++) {
        const int k = ws->k;
        memcpy(z, gF, (size_t)k * sizeof *z);
        nnls_gram_solve(ws, z);
        double alpha = 1.0;
        for (int q = 0; q < k; q++) {
            int j = ws->perm[q];
            double a = nnls_step_ratio(x[j], x[j] + z[q], upper(ws, j));
            alpha = a < alpha ? a : alpha;
        }
        if (alpha >= 1.0) {
            for (int q = 0; q < k; q++)
                x[ws->perm[q]] += z[q];
            return left_new;
        }
        for (int q = 0; q < k; q++) { /* gF -= alpha G z = alpha Uᵀ (U z) */
            t[q] = 0;
            for (int p = q; p < k; p++)
                t[q] += rcol(ws, p)[q] * z[p];
        }
        for (int q = k - 1; q >= 0; q--)
            gF[q] -= alpha * nnls_dot(rcol(ws, q), t, q + 1);
        for (int q = k - 1; q >= 0; q--) {
            int j = ws->perm[q];
            double uj = upper(ws, j), xo = x[j], to = xo + z[q];
            double ratio = nnls_step_ratio(xo, to, uj);
            x[j] = xo + alpha * z[q];
            if (ratio > alpha && x[j] >= 0 && x[j] <= uj) /* an entering one may sit at 0 */
                continue;
            int up = ratio <= alpha ? to >= uj : x[j] >= uj; /* the bound it reached */
            ws->state[j] = up ? ST_UPPER : ST_LOWER;
            x[j] = up ? uj : 0.0;
            left_new |= ws->isnew[j];
            (*changes)++;
            chol_delete(ws, q);
            memmove(gF + q, gF + q + 1, (size_t)(k - 1 - q) * sizeof *gF);
        }
    }
    return left_new;
}

int nnls_gram_active(nnls_workspace *ws, double *x, double bnorm, nnls_result *res)
{
    int most = ws->blk, changes = 0;
    memset(ws->isnew, 0, (size_t)ws->n);
    /* R holds U, the history no longer matches it: its slots may keep formed columns */
    ws->nops = ws->nslot_used = ws->ng = 0;
    ws->hook_kept = 0;
    for (int outer = 0, unsettled = 0; outer < GRAM_OUTER; outer++) {
        int hook = ws->g_have == 1; /* fast_refine's gradient of this x, when it kept it */
        if (!ws->g_have && !(hook = nnls_hook_gradient(ws, x)))
            nnls_exact_pass(ws, x);
        ws->g_have = 0;
        double sc = nnls_kkt_scale(ws, bnorm, ws->afro);
        int settled = nnls_free_settled(ws, sc);
        unsettled = settled ? 0 : unsettled + 1;
        if (hook && ((settled && nnls_kkt_holds(ws, sc)) || unsettled > HOOK_UNSETTLED)) {
            /* the hook says optimal (or does not settle): the exact pass decides, and if it
             * refutes that, exact passes from here on, as without the hook */
            nnls_exact_pass(ws, x);
            ws->hook_grad = hook = 0;
            settled = nnls_free_settled(ws, sc);
        }
        if (!hook && settled && nnls_finish(ws, x, bnorm, changes, res) <= 1)
            return nnls_polish_worthwhile(ws, bnorm, ws->afro) ? 2 : 1;
        int c = 0;
        if (settled) {
            c = pick_entering(ws, sc, ws->kcap - ws->k < most ? ws->kcap - ws->k : most);
            if (c == 0 || !enter(ws, c))
                return 0;
            changes += c;
        }
        double *gF = ws->score;
        for (int q = 0; q < ws->k; q++)
            gF[q] = ws->g[ws->perm[q]];
        /* a batch one of whose columns fell straight back: half as many next (down to one
         * at a time while they keep falling back), a whole block again after one that held */
        most = inner(ws, x, gF, &changes) ? (c / 2 > 1 ? c / 2 : 1) : ws->blk;
        memset(ws->isnew, 0, (size_t)ws->n);
    }
    return 0;
}

void nnls_gram_from_factors(nnls_workspace *ws, int on) { ws->use_hook = on != 0; }
