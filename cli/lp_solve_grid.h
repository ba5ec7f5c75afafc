/* luxpaint solve's report of grid targets (core/gsolve): the constraint counts, how far
 * the look is from meeting them, and one `constraint_missed` line per constraint the
 * solver's levels miss. */
#ifndef LUX_LP_SOLVE_GRID_H
#define LUX_LP_SOLVE_GRID_H

#include "../core/engine.h"

#define LP_GRID_MISS_LINES 40 /* constraint_missed lines printed at most */

/* Print the key-value lines of a constrained solve (nothing when r->constrained is 0):
 *   constraints N, grid_level_rows N, lsi_iterations N, lsi_phase1_iterations N,
 *   constraints_met yes|no, constraints_missed N, constraint_worst_miss_lux X,
 *   constraint_relax_lux T, constraints_quantised_worst_miss_lux Y, [mu_floor F],
 *   constraint_missed TARGET point I min|max|uniformity BOUND got VALUE miss_lux M
 * (VALUE: lux for min/max, E_i/Em for uniformity; got is of the look written, the
 * quantised levels). */
void lp_solve_grid_print(const lux_engine *e, const engine_result *r);

#endif
