/* measure --grid: the light of a look on calculation grids (core/gridlux.h). */
#include "lp_grid.h"

#include <errno.h>
#include <string.h>

#include "../core/afile.h"
#include "lp_util.h"

size_t lp_grid_extra(const lpv_info *in)
{
    return arena_need((size_t)in->nlum * sizeof(double) + 8, 16) +
           arena_need(3 * ((size_t)in->ngpoints + 1) * sizeof(double), 16);
}

/* measure --grid's blocks: the levels and three doubles per grid point. */
static int grid_reserve(const lpv_info *in, engine_resv *r, void *u)
{
    (void)u;
    r[0] = (engine_resv){"levels", ((size_t)in->nlum + 1) * sizeof(double), NULL};
    r[1] = (engine_resv){"grid light", 3 * ((size_t)in->ngpoints + 1) * sizeof(double), NULL};
    return 2;
}

void lp_grid_print(FILE *f, const char *name, const gridlux_stats *st)
{
    fprintf(f, "grid %s\npoints %u\nem_lux " LP_GRID_FMT "\nemin_lux " LP_GRID_FMT
               "\nemax_lux " LP_GRID_FMT "\nu0 " LP_GRID_FMT "\nud " LP_GRID_FMT "\n",
            name, st->points, st->em, st->emin, st->emax, st->u0, st->ud);
}

int lp_grid_csv(const char *path, const lux_venue *v, const lux_grid *g, const double *ed,
                const double *eb)
{
    char tmp[AFILE_TMP_MAX];
    FILE *f = afile_open(path, tmp);
    if (f == NULL) {
        fprintf(stderr, "%s: cannot create: %s\n", path, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    int ok = fprintf(f, "x,y,z,illuminance_lux,direct_lux,bounced_lux\n") > 0;
    for (uint32_t k = 0; k < g->npoints && ok; k++) {
        const float *p = &v->gp_pos[3 * ((size_t)g->first + k)];
        ok = fprintf(f, "%.6g,%.6g,%.6g," LP_GRID_FMT "," LP_GRID_FMT "," LP_GRID_FMT "\n",
                     (double)p[0], (double)p[1], (double)p[2], ed[k] + eb[k], ed[k],
                     eb[k]) > 0;
    }
    if (afile_commit(f, ok, tmp, path) != 0) {
        fprintf(stderr, "%s: write failed: %s\n", path, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    return 0;
}

int lp_measure_grids(const char *venue, const char *look, const char *name, const char *out)
{
    lux_engine en;
    engine_opts o = {.no_solver = 1, .reserve = grid_reserve};
    int rc = lp_start(&en, venue, &o);
    if (rc != 0)
        return rc;
    const lux_venue *v = &en.venue;
    double *levels = engine_block(&en, "levels", NULL), *ed = engine_block(&en, "grid light", NULL);
    size_t np = (size_t)v->ngpoints + 1;
    double *eb = ed + np, *e = eb + np;
    int one = -1;
    if (v->ngrids == 0) {
        fprintf(stderr, "%s: the venue has no [grid] sections (add one to venue.ini and "
                        "bake again)\n", venue);
        rc = LUX_EXIT_INPUT;
    } else if (name != NULL && (one = gridlux_find(v, name)) < 0) {
        fprintf(stderr, "%s: no grid named '%s' (grids:", venue, name);
        for (uint32_t k = 0; k < v->ngrids; k++)
            fprintf(stderr, " %s", v->grids[k].name);
        fprintf(stderr, ")\n");
        rc = LUX_EXIT_INPUT;
    } else if (out != NULL && name == NULL && v->ngrids > 1) {
        fprintf(stderr, "luxpaint measure: -o writes one grid: give --grid NAME (%u grids)\n",
                v->ngrids);
        rc = LUX_EXIT_USAGE;
    }
    if (rc == 0)
        rc = lp_levels(v, look, 0.0, levels);
    for (uint32_t k = 0; k < v->ngrids && rc == 0; k++) {
        if (one >= 0 && (uint32_t)one != k)
            continue;
        const lux_grid *g = &v->grids[k];
        gridlux_light(v, g, levels, ed, eb);
        for (uint32_t q = 0; q < g->npoints; q++)
            e[q] = ed[q] + eb[q];
        gridlux_stats st;
        gridlux_figures(e, g->npoints, &st);
        if (out != NULL)
            rc = lp_grid_csv(out, v, g, ed, eb);
        if (rc == 0)
            lp_grid_print(stdout, g->name, &st);
    }
    engine_stop(&en);
    return rc;
}
