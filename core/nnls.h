/* Bounded, weighted, regularised non-negative least squares:
 *     minimise ||W (A x - b)||^2 + mu ||x||^2   subject to  0 <= x <= u
 * A is m x n, dense, double, column-major (lda >= m); W = diag(w), w >= 0 (NULL: all 1);
 * u_j in (0, +inf] (NULL: all +inf); mu >= 0, handled as n appended rows sqrt(mu) I.
 * Method: Lawson-Hanson active set with an incrementally updated Householder QR of the
 * free columns, extended to upper bounds as in Stark-Parker BVLS. Works on A, never AᵀA.
 * Tolerances scale with the data. No allocation: all workspace comes from the caller,
 * sized by nnls_workspace_bytes(m, n). */
#ifndef LUX_NNLS_H
#define LUX_NNLS_H

#include <stddef.h>

#include "arena.h"
#include "status.h"

typedef struct nnls_problem {
    int m, n;            /* rows, columns */
    const double *A;     /* (size lda*n) column-major */
    int lda;             /* >= m */
    const double *b;     /* (size m) */
    const double *w;     /* (size m) row weights >= 0, or NULL */
    const double *u;     /* (size n) upper bounds > 0, may be +inf, or NULL */
    double mu;           /* Tikhonov weight >= 0 */
} nnls_problem;

typedef struct nnls_options {
    int max_iter;        /* cap on active-set changes; 0 = default (at least 10 n) */
    const double *x0;    /* (size n) warm start, or NULL (clipped into [0, u]) */
} nnls_options;

typedef struct nnls_result {
    int iterations;      /* active-set changes made */
    double objective;    /* ||W(Ax-b)||^2 + mu||x||^2, recomputed from x */
    double residual_norm;/* ||W(Ax-b)||, recomputed from x */
    double kkt_max;      /* worst KKT violation, relative to its scale-aware tolerance */
    int nfree;           /* columns strictly between their bounds */
    int nupper;          /* columns at their upper bound */
} nnls_result;

typedef struct nnls_workspace nnls_workspace; /* opaque, lives in the arena */

/* Bytes of arena the workspace for an m x n problem needs (alignment included). */
size_t nnls_workspace_bytes(int m, int n);

/* Take the workspace from the arena (at start-up). Errors: LUX_ENOMEM, LUX_EINVAL. */
lux_status nnls_workspace_init(nnls_workspace **ws, lux_arena *a, int m, int n);

/* Solve; x (size n) receives the solution. Returns LUX_OK, LUX_ENOCONV (iteration cap:
 * x is the best feasible iterate and res says how good it is), or LUX_EINVAL (bad sizes,
 * NaN/Inf, negative weights or bounds). Never allocates. */
lux_status nnls_solve(nnls_workspace *ws, const nnls_problem *p, const nnls_options *opt,
                      double *x, nnls_result *res);

/* Hager-Higham estimate of the 1-norm condition number of A (m x n, m >= n, full column
 * rank assumed; rank-deficient A gives +inf), using the workspace. */
lux_status nnls_condest(nnls_workspace *ws, const double *A, int m, int n, int lda,
                        double *cond);

#endif
