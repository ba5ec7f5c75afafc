/* Fixture selection for luxpaint solve ([solve] max_fixtures = K, fixture_cost = lambda):
 * core/fixtures' greedy cap over the engine's problem, then one more engine_solve with
 * the removed fixtures held at 0 (upper bound 0), so the look, its quantisation and every
 * quality figure printed are those of the capped rig. Memory: a small reservation at the
 * end of the engine's extra block (chained after any other user's, e.g. painting), sized
 * from the header before loading; the solver workspace is the engine's. */
#ifndef LUX_LP_SOLVE_FIX_H
#define LUX_LP_SOLVE_FIX_H

#include "../core/engine.h"

/* The chained reservation (caller-owned, alive while the engine is): the previous user's
 * bytes first, ours after them. */
typedef struct lp_solve_fix_res {
    uint64_t (*prev)(const lpv_info *info, void *u);
    void *prev_u;
    uint64_t offset; /* where our part starts in e->extra */
    uint64_t bytes;  /* our part */
} lp_solve_fix_res;

/* Chain the reservation into opt (call after any other use of opt->extra). */
void lp_solve_fix_reserve(engine_opts *opt, lp_solve_fix_res *res);

/* After engine_solve(e, mu, ...) filled r: cap at max_fixtures (0: none) with cost per
 * fixture (0: none), re-solve, print `fixtures_used`, `fixtures_cap`, `fixture_cost`,
 * `fixtures_uncapped`, `objective_uncapped` and one `removed NAME objective_increase`
 * line per removed fixture. r is refilled. Returns the engine_solve status (LUX_ENOCONV
 * passes through). Without a cap or cost it only prints fixtures_used. */
lux_status lp_solve_fix_apply(const lp_solve_fix_res *res, lux_engine *e, double mu,
                              int use_history, int use_base, long max_fixtures, double cost,
                              engine_result *r);

#endif
