/* Fixture selection on top of the bounded NNLS (core/nnls.h): at most K fixtures used,
 * and/or a cost lambda per used fixture, for choosing among thousands of candidates.
 *     minimise ||W(Ax - b)||^2 + mu ||x||^2 + lambda #{j : x_j > 0}
 *     subject to 0 <= x <= u and #{j : x_j > 0} <= K
 * is combinatorial; we use greedy backward elimination (an active-set cap): solve, then
 * repeatedly remove for good the used column whose removal raises the objective least and
 * re-solve warm from the previous levels, until at most K are used and (with a cost) no
 * removal raises the objective by less than lambda. Why this and not reweighted l1: NNLS
 * answers are already sparse, so few removals are needed, every step is an exact bounded
 * NNLS solve (KKT-checkable), the rise of each removal is measured rather than modelled
 * and is what the designer is told ("dropping FOH3 costs 2 % of the light quality"), and
 * there is no weight schedule to tune. Choosing the column: every used column is ranked
 * by the rise of simply switching it off (x_j^2 (||W a_j||^2 + mu) - 2 x_j g_j, g the
 * half gradient), and the best few of that ranking are re-fitted over the remaining used
 * columns; the least rise wins. Each reported rise is the difference of the objectives
 * of two consecutive full solves. A (column-major, lda) is permuted in place during the
 * call and restored before it returns, so no copy of A is needed. No allocation: the
 * workspace comes from the arena (fix_workspace_bytes). */
#ifndef LUX_FIXTURES_H
#define LUX_FIXTURES_H

#include <stddef.h>

#include "arena.h"
#include "nnls.h"
#include "status.h"

typedef struct fix_options {
    int max_fixtures;     /* K >= 1, or 0 for no cap */
    double cost;          /* lambda >= 0, in objective units per used fixture */
    int refit;            /* candidates re-fitted per removal (0: 6) */
    const nnls_options *nnls; /* iteration cap of each solve (x0 ignored), or NULL */
} fix_options;

typedef struct fix_result {
    nnls_result nnls;     /* of the final solve */
    double objective0;    /* ||W(Ax-b)||^2 + mu||x||^2 of the first (uncapped) solve */
    double objective;     /* the same for the returned x */
    int used0, used;      /* columns with x_j > 0 before and after selection */
    int nremoved;         /* entries filled in removed / increase */
    int solves;           /* NNLS solves made (full and trial) */
} fix_result;

typedef struct fix_workspace fix_workspace; /* opaque, in the arena */

/* Arena bytes for problems up to m x n, not counting the NNLS workspace (0 for bad sizes). */
size_t fix_workspace_bytes(int m, int n);

/* Take the workspace from the arena. nnls: a solver workspace for at least m x n to share
 * (the engine's), or NULL to take one here as well (nnls_workspace_bytes(m, n) more).
 * Errors: LUX_ENOMEM, LUX_EINVAL. */
lux_status fix_workspace_init(fix_workspace **ws, lux_arena *a, int m, int n,
                              nnls_workspace *nnls);

/* Select and solve. p->A is taken as mutable (cast away) for the column permutation and is
 * bit-identical on return. x (size n) receives the levels; removed (size n) the columns
 * removed, in order, and increase (size n) how much the objective rose with each (>= 0 up
 * to solver tolerance). Returns LUX_OK, LUX_ENOCONV (a solve hit its iteration cap: x is
 * still feasible and within the cap), LUX_EINVAL (bad sizes or options). */
lux_status fix_select(fix_workspace *ws, const nnls_problem *p, const fix_options *o,
                      double *x, int *removed, double *increase, fix_result *r);

#endif
