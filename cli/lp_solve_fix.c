/* luxpaint solve's fixture cap and cost: see lp_solve_fix.h. */
#include "lp_solve_fix.h"

#include <stdio.h>
#include <string.h>

#include "../core/fixtures.h"

engine_resv lp_solve_fix_resv(const lpv_info *info)
{
    uint64_t m = (uint64_t)info->nchannels * info->ncaches, n = info->nlum, bytes = 0;
    if (m >= 1 && n >= 1 && m < (1u << 30) && n < (1u << 30))
        bytes = fix_workspace_bytes((int)m, (int)n) + arena_need(n * sizeof(double), 16) +
                arena_need(n * sizeof(int), 16) + 64;
    return (engine_resv){LP_SOLVE_FIX_BLOCK, bytes, NULL};
}

lux_status lp_solve_fix_apply(lux_engine *e, double mu,
                              int use_history, int use_base, long max_fixtures, double cost,
                              engine_result *r)
{
    if (max_fixtures <= 0 && !(cost > 0)) {
        printf("fixtures_used %u\n", r->used);
        return LUX_OK;
    }
    size_t bytes;
    void *blk = engine_block(e, LP_SOLVE_FIX_BLOCK, &bytes);
    if (blk == NULL || bytes < 64) {
        fprintf(stderr, "luxpaint solve: no room was reserved for fixture selection\n");
        return LUX_EINVAL;
    }
    if (e->A == NULL) { /* core/fixtures works on a dense A */
        fprintf(stderr, "luxpaint solve: fixture selection needs S in the dense form "
                        "(bake with [bake] transfer = dense)\n");
        return LUX_EINVAL;
    }
    lux_arena a;
    arena_init(&a, blk, bytes, 0);
    fix_workspace *ws;
    double *x, *inc;
    int *removed;
    const int m = e->m, n = e->n;
    lux_status s = fix_workspace_init(&ws, &a, m, n, e->ws);
    if (s == LUX_OK)
        s = arena_array(&a, (size_t)n, sizeof *inc, (void **)&inc);
    if (s == LUX_OK)
        s = arena_array(&a, (size_t)n, sizeof *removed, (void **)&removed);
    x = e->x0; /* the levels are the warm start of the final solve */
    if (s != LUX_OK) {
        fprintf(stderr, "luxpaint solve: fixture selection workspace: %s\n", lux_strerror(s));
        return s;
    }
    nnls_problem p = {m, n, e->A, m, e->b, e->w, e->u, mu};
    fix_options o = {max_fixtures > 0 ? (int)max_fixtures : 0, cost > 0 ? cost : 0, 0, NULL};
    fix_result fr;
    s = fix_select(ws, &p, &o, x, removed, inc, &fr);
    if (s != LUX_OK && s != LUX_ENOCONV)
        return s;
    /* the report, before engine_solve reuses its buffers */
    if (max_fixtures > 0)
        printf("fixtures_cap %ld\n", max_fixtures);
    else
        printf("fixtures_cap none\n");
    printf("fixture_cost %.9g\n", cost > 0 ? cost : 0.0);
    printf("fixtures_uncapped %d\n", fr.used0);
    printf("objective_uncapped %.9g\n", fr.objective0);
    printf("objective_capped %.9g\n", fr.objective);
    for (int k = 0; k < fr.nremoved; k++)
        printf("removed %s %.9g\n", e->venue.lum[removed[k]].name, inc[k]);
    for (int k = 0; k < fr.nremoved; k++)
        e->u[removed[k]] = 0; /* held off in the final solve */
    /* grid ranges (core/gsolve) could switch on a fixture the selection left dark: the
     * cap holds, so every fixture outside the selection stays off */
    if (e->targets.ngrid > 0 && max_fixtures > 0)
        for (int j = 0; j < n; j++)
            if (x[j] == 0)
                e->u[j] = 0;
    lux_status s2 = engine_solve(e, mu, use_history, use_base, 1, r);
    printf("fixtures_used %u\n", r->used);
    return s2 != LUX_OK ? s2 : s;
}
