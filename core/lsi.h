/* Least squares with linear inequality constraints (LSI), bounded and regularised:
 *     minimise F(x) = sum_b ||W_b (A_b x - b_b)||^2 + mu ||x||^2
 *     subject to   C x >= d   and   0 <= x <= u
 * The objective rows come in blocks (the engine's caches and its grid points), each dense,
 * double, column-major, with row weights w >= 0 (NULL: all 1); rows of weight 0 are skipped.
 * C is nc x n, column-major (ldc >= nc); u_j in [0, +inf] (NULL: all +inf).
 * The constraints are hard: a solution either meets every one (to tolerance) or the solve
 * says it cannot, and by how much.
 *
 * Method: the stacked system E = [W A; sqrt(mu) I] is reduced to its triangle R (E = QR,
 * Householder reflections over blocks of rows, so only an n x n triangle and a 2n x n
 * chunk are held: A^T A is never formed); then the Goldfarb-Idnani dual active-set
 * method for min 1/2 ||R x - c||^2 (H = R^T R, J = R^-1 updated by Givens rotations,
 * the active normals' triangle kept alongside). It starts from the unconstrained
 * minimiser and adds the most violated constraint (scaled by its norm) until none is
 * violated; every step keeps the multipliers of the active set >= 0, so the end point
 * satisfies the KKT conditions of the constrained problem:
 *     grad F(x) = C^T l + l_lo - l_up,  l >= 0,  l_i (C x - d)_i = 0 (and the same for
 *     the bounds), C x >= d, 0 <= x <= u.
 * A violated constraint that no step can reach (its normal in the span of the active ones
 * with no multiplier left to give) proves the set infeasible (Farkas). Then phase 1 finds
 * the smallest uniform relaxation t* >= 0 with C x >= d - t* feasible (the same method on
 * [x; t] with the weight LSI_PHASE1_WEIGHT on t^2, so t* is minimal to ~1e-11 relative),
 * and phase 2 solves the problem with d - t*: the look that misses its worst constraint by
 * the least (t*, in the units of d: lux for grid constraints), and among those the best
 * fit. When R is numerically singular (mu = 0 and luminaires that light no weighted row,
 * or more luminaires than rows) a floor mu_floor = (LSI_MU_FLOOR max|R_jj|)^2 is added to
 * mu and reported.
 *
 * Tolerances: constraint i counts as met when (C x - d)_i >= -tol_i,
 *     tol_i = LSI_FEAS_TOL (|d_i| + ||c_i|| ||x||)   (c_i: its row; bounds: ||c_i|| = 1);
 * a normal is in the span of the active ones when the part of J^T c_i outside it is below
 * LSI_DEP_TOL of the whole.
 * No allocation: the workspace comes from the arena, sized by lsi_workspace_bytes. */
#ifndef LUX_LSI_H
#define LUX_LSI_H

#include <stddef.h>

#include "arena.h"
#include "limits.h"
#include "status.h"

#define LSI_FEAS_TOL 1e-9        /* relative constraint tolerance */
#define LSI_DEP_TOL 1e-11        /* relative size of a step direction counted as zero */
#define LSI_RANK_TOL 1e-9        /* |R_jj| below this times max|R_jj|: singular */
#define LSI_MU_FLOOR 1e-8        /* floor regularisation, relative to max|R_jj| */
#define LSI_PHASE1_WEIGHT 1e12   /* phase 1 weight on t^2, in units of ||f||^2 / max|d|^2 */
/* LSI_BLOCKS_MAX (objective row blocks): limits.h */

typedef struct lsi_block {
    int m;               /* rows (>= 0) */
    const double *A;     /* (size lda*n) column-major */
    int lda;             /* >= m */
    const double *b;     /* (size m) */
    const double *w;     /* (size m) row weights >= 0, or NULL */
} lsi_block;

typedef struct lsi_problem {
    int n;                     /* unknowns, 1 <= n <= the workspace's */
    int nblocks;               /* 0..LSI_BLOCKS_MAX */
    const lsi_block *blocks;   /* (size nblocks) */
    double mu;                 /* Tikhonov weight >= 0 (absolute) */
    const double *u;           /* (size n) upper bounds in [0, +inf], or NULL */
    int nc;                    /* general constraints, 0 <= nc <= the workspace's */
    const double *C;           /* (size ldc*n) column-major */
    int ldc;                   /* >= nc */
    const double *d;           /* (size nc) */
} lsi_problem;

typedef struct lsi_options {
    int max_iter;              /* cap on active-set changes per phase; 0: 20 (n + nc) + 200 */
    double *lambda;            /* (size nc + 2n) or NULL: multipliers of F (not 1/2 F) for
                                  C x >= d, x >= 0, x <= u in that order, of the problem
                                  solved last (the relaxed one when infeasible) */
} lsi_options;

typedef struct lsi_result {
    int iterations;            /* active-set changes of the last phase run */
    int phase1_iterations;     /* 0 when feasible */
    int feasible;              /* 1: every constraint met to tolerance */
    double relax;              /* t*: the uniform relaxation phase 1 found (0 if feasible) */
    double max_miss;           /* max_i (d - C x)_i^+ of the returned x */
    int worst;                 /* its constraint index (-1: none missed) */
    int nactive;               /* active general constraints at the end */
    double objective;          /* F(x), recomputed from the blocks (mu_floor not included) */
    double mu_floor;           /* regularisation added for a singular R (0: none) */
} lsi_result;

typedef struct lsi_workspace lsi_workspace; /* opaque, lives in the arena */

/* Bytes of arena a workspace for up to n unknowns and nc general constraints needs. */
size_t lsi_workspace_bytes(int n, int nc);

/* Take the workspace from the arena (at start-up). Errors: LUX_ENOMEM, LUX_EINVAL
 * (n < 1, nc < 0, or sizes that overflow). */
lux_status lsi_workspace_init(lsi_workspace **ws, lux_arena *a, int n, int nc);

/* Solve; x (size n) receives the solution, inside [0, u]. Returns LUX_OK (every
 * constraint met), LUX_EINFEAS (the constraints cannot all hold: x is phase 2's look,
 * res->relax and res->max_miss say by how much it misses), LUX_ENOCONV (iteration cap: x
 * is the last iterate, projected into the box), LUX_EINVAL (bad sizes, NaN/Inf in the
 * data, negative weights or bounds, bad mu). res may be NULL. Never allocates. */
lux_status lsi_solve(lsi_workspace *ws, const lsi_problem *p, const lsi_options *opt,
                     double *x, lsi_result *res);

#endif
