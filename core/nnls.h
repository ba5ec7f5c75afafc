/* Bounded, weighted, regularised non-negative least squares:
 *     minimise ||W (A x - b)||^2 + mu ||x||^2   subject to  0 <= x <= u
 * A is m x n, dense, double, column-major (lda >= m); W = diag(w), w >= 0 (NULL: all 1),
 * so a larger weight makes a row count more; u_j in [0, +inf] (NULL: all +inf; u_j = 0
 * fixes x_j = 0); mu >= 0 is absolute and handled as n appended rows sqrt(mu) I, so the
 * solver (and every KKT statement below) works on the stacked system
 *     At = [W A; sqrt(mu) I],  bt = [W b; 0].
 * Colour: a luminaire has one level and a fixed colour, so a c-channel problem is ONE
 * problem whose rows are the channels stacked (m = c * ncaches); the caller stacks them.
 *
 * Method: Lawson-Hanson active set with bounds as in Stark-Parker BVLS. The free columns
 * carry a Householder QR of At_F kept left-looking: a column entering the free set gets
 * the stored reflections (and the Givens rotations of earlier removals) applied and one
 * new reflection; a column leaving is deleted from R by Givens rotations. The QR is only
 * rebuilt from A when the stored history fills its buffer or, after much churn, holds
 * more than 2k + 32 entries for k free columns (8k + 32 for an operator, whose columns
 * cost a product each to form again). Several columns may enter at
 * once (the largest scaled gradients); a failed batch falls back to one column, which is
 * Lawson-Hanson's step with its monotone decrease. Never forms AᵀA.
 * The residual r = bt - At x and the gradient g = Atᵀ r are recomputed from x and A at
 * every step that picks entering columns, and for every figure reported; each subproblem
 * is solved as a correction z = x_F + R⁻¹ (Qᵀ r)_F, Qᵀ r being carried exactly through
 * the steps and rotations of one inner loop.
 *
 * Tolerances scale with the data: with g as above, the KKT conditions are
 *     g_j <= tau_j at x_j = 0,  g_j >= -tau_j at x_j = u_j,  |g_j| <= tau_j in between,
 *     tau_j = NNLS_KKT_TOL * eps * ||at_j|| * (||bt|| + ||At||_F * ||x||)
 * (at_j: column j of At; eps: DBL_EPSILON). tau_j is a bound on the rounding error of g_j
 * computed from r = bt - At x in double (r's entries carry errors of eps (|bt| + |At||x|)),
 * so it is what res->kkt_max measures and what the main pass enforces: a column enters
 * only if it violates its condition; a column whose new diagonal in R is below
 * NNLS_DEP_TOL * eps * ||at_j|| is numerically dependent on the free ones and does not
 * enter.
 *
 * The polish pass. tau_j is loose once the residual is small: near-identical columns (a
 * tight cluster of luminaires, b nearly reachable) have gradients g_j ~ ||q_j|| ||r|| with
 * q_j the part of at_j the free columns do not reach, far below tau_j although entering
 * them would take the residual from 1e-7 ||b|| to 1e-15 ||b||. Two things hide them, and
 * the pass removes both. (1) The rounding of r: in the pass r is computed compensated
 * (Dekker products and two-sums, Ogita-Rump-Oishi Dot2), accurate to eps |r_i| +
 * n^2 eps^2 (|b_i| + |A_i||x|), so g_j is good to about eps ||at_j|| ||rt||. (2) The error
 * in x_F: a residual off the free set's least-squares point by e moves g_j by up to
 * ||at_j|| ||e||, which for a nearly dependent column is far more than its true gradient.
 * So a column at a bound is judged by its projected gradient p_j = q_jᵀ r (from Qᵀ at_j
 * and Qᵀ r below row k), which no error in x_F changes, against
 *     tau'_j = NNLS_KKT_TOL * eps * ||at_j|| * (||rt|| + NNLS_KKT_TOL * eps * S),
 *     S = ||bt|| + ||At||_F ||x||
 * (the second term: the compensated residual's own rounding). The column with the largest
 * p_j / ||q_j|| (the square root of the decrease it alone would give) enters, one at a
 * time, Lawson-Hanson steps follow with compensated residuals, and a column that falls
 * straight back is not tried again until another one succeeds; at most 2n + 10 changes
 * (counted in res->iterations and against max_iter). The pass keeps its result only if
 * the objective has not grown. It runs after the main pass only when it can change
 * something: some column at a bound with g_j + ||at_j|| ||(Qᵀ r)[0:k]|| > -tau_j
 * (otherwise p_j <= 0 for all of them), so problems whose columns at a bound all point
 * firmly into it pay one k x k triangular solve, and problems with none at a bound nothing.
 * A column whose W part is exactly zero (W a_j = 0: a luminaire that lights no weighted
 * row; its norm computed as 0 where the column norms are, before sqrt(mu) is added) is
 * left out of that test at its lower bound: at_j = sqrt(mu) e_{m+j}, no free column has
 * an entry in row m + j, so q_j = at_j and p_j = at_jᵀ r = -mu x_j = 0, never above
 * tau'_j (exactly so in floating point while the QR's reflections pivot in rows below m,
 * as they do whenever k <= m), and the polish could pick nothing in it. With mu = 0 it
 * is a zero column, never judged. At its upper bound it is judged as any other (there
 * p_j = mu u_j).
 *
 * A as an operator (nnls_solve_op, nnls_problem.A NULL): the solver never holds A. Residuals and
 * gradients come from op->apply / op->apply_t; a column is formed (op->column) only to
 * enter the QR, to be judged by the polish, or for the polish's compensated residual
 * (each column with x_j != 0 formed in turn and summed in Dot2, as for a dense A); column
 * norms come from op->colnorms when it can, else from formed columns. Every statement
 * above then holds with A the operator's matrix (its columns as op->column forms them).
 *
 * A free-set bound (nnls_workspace_bytes_free): the QR of m x kmax doubles is the big
 * part of the workspace, so a workspace may be taken for at most kmax free columns. At
 * the bound no column enters: the solve stops with the best feasible x so far,
 * res->free_capped = 1, and LUX_ENOCONV when a column still violates its condition.
 *
 * No allocation: all workspace comes from the arena, sized by nnls_workspace_bytes. */
#ifndef LUX_NNLS_H
#define LUX_NNLS_H

#include <stddef.h>

#include "arena.h"
#include "status.h"

#define NNLS_KKT_TOL 1000.0 /* tau_j in units of eps * ||at_j|| * (||bt|| + ||At|| ||x||) */
#define NNLS_DEP_TOL 64.0   /* dependence cut, in units of eps * ||at_j|| */
#define NNLS_BLOCK 64       /* most columns entering the free set in one step */

/* A given by its products (see above). ctx is the caller's; none of them may allocate.
 * colnorms (may be NULL): c_j = ||W a_j|| (w NULL: all 1) using scratch (len doubles);
 * returns 0 when scratch is too small (the solver then forms the columns). */
typedef struct nnls_operator {
    const void *ctx;
    void (*apply)(const void *ctx, const double *x, double *y);   /* y (m) = A x */
    void (*apply_t)(const void *ctx, const double *r, double *g); /* g (n) = Aᵀ r */
    void (*column)(const void *ctx, int j, double *col);          /* col (m) = A e_j */
    int (*colnorms)(const void *ctx, const double *w, double *c, double *scratch,
                    size_t len);
    /* (may be NULL) cols + s * ld = A e_{js[s]} for s < c: what c calls of column give,
     * for an operator that forms several columns for the price of one pass */
    void (*columns)(const void *ctx, const int *js, int c, double *cols, size_t ld);
    /* (may be NULL) rows + s * ld (n each) = row is[s] of A for s < c: with
     * nnls_keep_columns, the column norms of a solve whose weights differ from the last
     * one's in a few rows are updated from those rows instead of computed again */
    void (*rows)(const void *ctx, const int *is, int c, double *rows, size_t ld);
    /* (may be NULL) Gram columns of c entering columns without forming them (nnls_reweight's
     * steps): js[0..nf) the free columns, js[nf..nf+c) the entering ones; G + s * ldg holds
     * at [t], t <= nf + s, a_{js[t]}ᵀ W² a_{js[nf+s]} (W = diag(w), w NULL: 1; no mu), with
     * scratch of len doubles; fresh 0: scratch is as the last call (same w, len) left it,
     * what it kept for w may serve again. Returns 0 when it cannot (scratch or form): G is
     * then unused. */
    int (*gram_cols)(const void *ctx, const double *w, const int *js, int nf, int c, double *G,
                     size_t ldg, double *scratch, size_t len, int fresh);
    /* (may be NULL) g (n) = Aᵀ W² (b - A x) for every column (W = diag(w), w NULL: 1; no
     * mu), from state the operator keeps for w (in its ctx), without a pass over A's rows:
     * nnls_reweight's steps propose with it. fresh 0: w and b are those of the last call.
     * Returns 0 when it cannot (g unused). Its rounding is not apply / apply_t's, so no answer
     * is accepted on it: the exact test recomputes the residual and gradient through them. */
    int (*gradient)(const void *ctx, const double *w, const double *b, const double *x,
                    double *g, int fresh);
} nnls_operator;

typedef struct nnls_problem {
    int m, n;            /* rows, columns (1 <= m, n; within the workspace's sizes) */
    const double *A;     /* (size lda*n) column-major */
    int lda;             /* >= m */
    const double *b;     /* (size m) */
    const double *w;     /* (size m) row weights >= 0, or NULL */
    const double *u;     /* (size n) upper bounds >= 0, may be +inf, or NULL */
    double mu;           /* Tikhonov weight >= 0 */
} nnls_problem;

typedef struct nnls_options {
    int max_iter;        /* cap on active-set changes; 0 = default 10 n + 10 */
    const double *x0;    /* (size n) warm start, or NULL (clipped into [0, u]) */
} nnls_options;

typedef struct nnls_result {
    int iterations;      /* active-set changes made (columns entering plus leaving) */
    int refactorizations;/* times the QR was rebuilt because its history buffer was full */
    double objective;    /* ||W(Ax-b)||^2 + mu||x||^2, recomputed from x */
    double residual_norm;/* ||W(Ax-b)||, recomputed from x */
    double kkt_max;      /* worst KKT violation / tau_j (<= 1: optimal to tolerance) */
    int nfree;           /* columns strictly between their bounds */
    int nupper;          /* columns at their upper bound (u_j > 0) */
    int free_capped;     /* 1: the workspace's free-set bound stopped a column entering */
    int fast;            /* 1: nnls_reweight's fast path gave x (no QR, no active-set step);
                            2: it gave the main pass's x, the polish ran on a QR rebuilt from
                            the kept columns; -1: its Cholesky or guard refused (nothing else
                            set); 3: its active-set steps in the Gram space gave x (the
                            free set changed; no QR); 4: they gave the main pass's x, the
                            polish ran on a QR rebuilt from the kept columns; 0: nnls_solve_op's
                            path */
    int exact_passes;    /* gradient passes of all n columns through apply_t (or A), each
                            after a residual through apply, this call made */
    int hook_passes;     /* gradients from op->gradient this call used (nnls_reweight) */
} nnls_result;

typedef struct nnls_workspace nnls_workspace; /* opaque, lives in the arena */

/* Bytes of arena the workspace for problems up to m x n needs (alignment included). */
size_t nnls_workspace_bytes(int m, int n);

/* Take the workspace for problems up to m x n from the arena (at start-up).
 * Errors: LUX_ENOMEM (arena too small or test-mode failure), LUX_EINVAL (m, n < 1). */
lux_status nnls_workspace_init(nnls_workspace **ws, lux_arena *a, int m, int n);

/* The same for at most kmax free columns (1 <= kmax; kmax >= n is the plain workspace):
 * the QR history holds about 1.25 kmax + a panel of columns of length m + n. */
size_t nnls_workspace_bytes_free(int m, int n, int kmax);
lux_status nnls_workspace_init_free(nnls_workspace **ws, lux_arena *a, int m, int n,
                                    int kmax);

/* Solve; x (size n) receives the solution. Returns LUX_OK, LUX_ENOCONV (iteration cap:
 * x is the best feasible iterate and res says how good it is), or LUX_EINVAL (bad sizes,
 * NaN/Inf in A, b or x0, negative or non-finite weights, negative or NaN bounds, bad mu).
 * LUX_OK with res->kkt_max > 1 means the columns still violating their condition are
 * numerically dependent on the free ones (they cannot enter). Settling a warm start's
 * free set does not count against the cap. res may be NULL. Never allocates. */
lux_status nnls_solve(nnls_workspace *ws, const nnls_problem *p, const nnls_options *opt,
                      double *x, nnls_result *res);

/* The same with A given by op (p->A must be NULL, p->lda is ignored). */
lux_status nnls_solve_op(nnls_workspace *ws, const nnls_problem *p, const nnls_operator *op,
                         const nnls_options *opt, double *x, nnls_result *res);

/* Re-solve after only b changed (a stroke that retargets rows without changing their
 * weights): the last nnls_solve / nnls_solve_op / nnls_resolve on ws had the same A (the
 * same pointer and contents) or op, w, u and mu, and x is the same array, still holding
 * its answer. Starts from that free set and its QR instead of rebuilding them: no column
 * is formed unless one enters. opt->x0 is ignored. Returns as nnls_solve, and LUX_EINVAL
 * when ws holds no such solve (then call nnls_solve_op). */
lux_status nnls_resolve(nnls_workspace *ws, const nnls_problem *p, const nnls_operator *op,
                        const nnls_options *opt, double *x, nnls_result *res);

/* Re-solve after the weights and/or b changed in a few rows (a stroke), everything else as
 * in the last solve on ws (the same op, kept columns with nnls_keep_columns, u, mu, x the
 * same array holding its answer), trying the free set of that solve first: its Gram
 * At_Fᵀ At_F (from R, RᵀR) updated by the changed rows, (w'_i² - w_i²) a_i a_iᵀ (rows from
 * op->rows), is factored by Cholesky and x_F corrected from the residual by semi-normal
 * refinement (x_F += G⁻¹ At_Fᵀ r with r recomputed from x). x is kept only when every
 * free level is strictly inside its bounds, every column meets its KKT condition (the
 * gradient of all n columns recomputed from x, tolerances as nnls_solve's) and the polish
 * pass could change nothing: the optimum nnls_solve would give (res->fast = 1). When only
 * the polish could still change it, the free set's QR is rebuilt from the kept columns and
 * the solve goes on as nnls_solve_op's from its main pass (res->fast = 2). When the free
 * set must change, Lawson-Hanson / BVLS steps on the normal equations follow from the last
 * x (core/nnls_gram.c). The corrections stop as soon as a gradient shows that they cannot
 * succeed, before computing another: when the next correction would take a free level to
 * or past a bound, or a column at a bound violates by more than cnorm_j ||U⁻ᵀ g_F|| + tau_j
 * (2 tau_j on the hook's gradient), the most any correction of x_F can move its gradient
 * (U the Cholesky factor); the steps then start from that x with that gradient instead
 * of recomputing it. The steps: the Cholesky factor of the free set's Gram gains a column by a
 * bordered append (its Gram column from kept formed columns: only columns formed before
 * may enter, forming one would cost what the QR does) and loses one by Givens rotations;
 * each step is a correction x_F += G⁻¹ g_F of the gradient recomputed from x through the
 * operator, at most 24 such passes; the same exact test then accepts x (res->fast = 3, or
 * 4 when the polish could still change it, as for 2). When the operator has a gradient
 * hook (op->gradient), the corrections of both, their entering picks and their "settled"
 * test take its gradient (minus mu x; fresh 1 at the reweight's first call) instead of a
 * pass through apply / apply_t; only when it says every free gradient is within tau and
 * every column meets its KKT condition (or it does not settle) does one exact pass
 * (residual and gradient through apply / apply_t) go to the exact test above. If the
 * exact test refutes it, the rest of the reweight makes exact passes as without the hook.
 * res->exact_passes and res->hook_passes count both kinds. Else
 * (also: Cholesky fails, its diagonal's ratio exceeds 1e5 or a pivot falls below the
 * dependence cut, more rows changed than the column-norm update takes) it returns
 * LUX_EINVAL with x unchanged and the QR no longer resumable: call nnls_solve_op. Never
 * allocates. The QR it leaves stale is rebuilt by the next nnls_solve_op; a further
 * nnls_reweight may start from its factor. */
lux_status nnls_reweight(nnls_workspace *ws, const nnls_problem *p, const nnls_operator *op,
                         const nnls_options *opt, double *x, nnls_result *res);

/* on = 1: the operator of every nnls_solve_op / nnls_resolve on ws is the same matrix (the
 * same op and ctx, whose columns do not change) until this is called with 0. The columns
 * a solve forms are then kept for the next solves in the spare room of the QR's history
 * (no more memory), so a re-solve after a stroke forms only columns it has not formed
 * before. Within one solve they are always kept. The answer is the same either way. */
void nnls_keep_columns(nnls_workspace *ws, int on);

/* on = 1: nnls_reweight's steps in the Gram space take an entering column's Gram column
 * from the operator's gram_cols hook (when it has one) instead of kept formed columns, so a
 * column never formed may enter too (without the hook such a stroke gives up, LUX_EINVAL).
 * On by default (a new workspace), whenever the operator provides the hook; 0 takes the
 * entering columns' Gram columns from kept formed columns only (the comparison the bench
 * and tests make). The answer is the same either way (the same exact test). */
void nnls_gram_from_factors(nnls_workspace *ws, int on);

/* Test-only fault injection: cap the stored history at `slots` reflections (at least
 * n + 1) and `rotations` Givens rotations (0 = the normal capacity), so tests
 * can force the QR to be rebuilt. */
void nnls_debug_limit_history(nnls_workspace *ws, int slots, int rotations);

/* Test-only: on = 0 switches the polish pre-check's zero-column rule off (a column whose W
 * part is exactly zero, at its lower bound, is then judged like any other); 1 (the
 * default) back on. */
void nnls_debug_zero_rule(nnls_workspace *ws, int on);

/* Test-only: on = 0 switches nnls_reweight's early exit from its corrections off (when a
 * column at a bound violates by more than any correction of x_F can move it, or the free
 * set's optimum leaves the box, it goes to the Gram steps at once with the gradient it
 * has); 1 (the default) back on. */
void nnls_debug_early_exit(nnls_workspace *ws, int on);

/* Test-only: the polish pre-check (could the polish change anything?) evaluated on the
 * state the last nnls_solve_op / nnls_resolve on ws left, right after it returned LUX_OK:
 * its x, free set and QR, residual and gradient. */
int nnls_debug_polish_check(nnls_workspace *ws);

/* Hager-Higham estimate of the 1-norm condition number ||A||_1 ||A⁺||_1 of A (m x n,
 * m >= n, within the workspace's sizes), with A⁺ = R⁻¹Qᵀ from a Householder QR in the
 * workspace. A with a zero (or, relative to the largest, below n eps) diagonal in R, or
 * m < n, gives +inf. Errors: LUX_EINVAL (bad sizes, NaN/Inf). */
lux_status nnls_condest(nnls_workspace *ws, const double *A, int m, int n, int lda,
                        double *cond);

#endif
