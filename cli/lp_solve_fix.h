/* Fixture selection for luxpaint solve ([solve] max_fixtures = K, fixture_cost = lambda):
 * core/fixtures' greedy cap over the engine's problem, then one more engine_solve with
 * the removed fixtures held at 0 (upper bound 0), so the look, its quantisation and every
 * quality figure printed are those of the capped rig. Memory: the engine's block
 * LP_SOLVE_FIX_BLOCK, sized from the header before loading (lp_solve_fix_resv); the
 * solver workspace is the engine's. */
#ifndef LUX_LP_SOLVE_FIX_H
#define LUX_LP_SOLVE_FIX_H

#include "../core/engine.h"

#define LP_SOLVE_FIX_BLOCK "fixtures"

/* The named block fixture selection needs, from the header (for engine_opts.reserve). */
engine_resv lp_solve_fix_resv(const lpv_info *info);

/* After engine_solve(e, mu, ...) filled r: cap at max_fixtures (0: none) with cost per
 * fixture (0: none), re-solve, print `fixtures_used`, `fixtures_cap`, `fixture_cost`,
 * `fixtures_uncapped`, `objective_uncapped` and one `removed NAME objective_increase`
 * line per removed fixture. r is refilled. Returns the engine_solve status (LUX_ENOCONV
 * passes through). Without a cap or cost it only prints fixtures_used. */
lux_status lp_solve_fix_apply(lux_engine *e, double mu,
                              int use_history, int use_base, long max_fixtures, double cost,
                              engine_result *r);

#endif
