/* luxpaint solve: the grid-target report (see lp_solve_grid.h). */
#include "lp_solve_grid.h"

#include <stdio.h>

void lp_solve_grid_print(const lux_engine *e, const engine_result *r)
{
    if (!r->constrained)
        return;
    const lsi_result *l = &r->gs.lsi;
    static const char *kinds[3] = {"min", "max", "uniformity"};
    printf("constraints %d\n", r->gs.nconstraints);
    printf("grid_level_rows %d\n", r->gs.ngrid_rows);
    printf("lsi_iterations %d\n", l->iterations);
    printf("lsi_phase1_iterations %d\n", l->phase1_iterations);
    /* the solver's levels decide what is missed; the quantised look is reported beside */
    gsolve_miss miss[LP_GRID_MISS_LINES];
    double worst = 0, worst_q = 0;
    double tol = 0;
    for (int c = 0; c < e->grid.nc; c++) { /* the solver's own tolerance, in lux */
        double b = e->grid.c_kind[c] == GS_UNIFORMITY ? 0 : e->grid.c_bound[c];
        double t = LSI_FEAS_TOL * 10 * (b + 1);
        tol = t > tol ? t : tol;
    }
    int nmiss = gsolve_misses(&e->grid, &e->venue, e->x, tol, NULL, 0, &worst);
    printf("constraints_met %s\n", nmiss == 0 ? "yes" : "no");
    printf("constraints_missed %d\n", nmiss);
    printf("constraint_worst_miss_lux %.6g\n", worst);
    printf("constraint_relax_lux %.6g\n", l->relax);
    gsolve_misses(&e->grid, &e->venue, e->xq, 0, NULL, 0, &worst_q);
    printf("constraints_quantised_worst_miss_lux %.6g\n", worst_q);
    if (l->mu_floor > 0)
        printf("mu_floor %.6g\n", l->mu_floor);
    if (nmiss == 0)
        return;
    /* which constraints, with the light of the look written */
    int k = gsolve_misses(&e->grid, &e->venue, e->x, tol, miss, LP_GRID_MISS_LINES, NULL);
    int shown = k < LP_GRID_MISS_LINES ? k : LP_GRID_MISS_LINES;
    gsolve_light(&e->grid, e->xq, e->grid.E);
    for (int i = 0; i < shown; i++) {
        const gsolve_miss *m = &miss[i];
        const tgt_grid_req *rq = &e->targets.grid[m->req];
        const lux_grid *gr = &e->venue.grids[rq->grid];
        double got = e->grid.E[gr->first + m->point];
        if (m->kind == GS_UNIFORMITY) {
            double mean = 0;
            for (uint32_t p = 0; p < gr->npoints; p++)
                mean += e->grid.E[gr->first + p];
            mean /= gr->npoints;
            got = mean > 0 ? got / mean : 1;
        }
        printf("constraint_missed %s point %u %s %.6g got %.6g miss_lux %.6g\n", rq->name,
               m->point, kinds[m->kind], m->bound, got, m->miss_lux);
    }
    if (k > shown)
        printf("# ... and %d more constraints missed\n", k - shown);
}
