/* Calculation grids at the command line: `measure --grid` (DESIGN.md "Round 2 contracts")
 * and the pieces `report` shares with it, so that both print the same numbers. */
#ifndef LUX_LP_GRID_H
#define LUX_LP_GRID_H

#include <stdio.h>

#include "../core/gridlux.h"
#include "../core/lpv.h"

/* luxpaint measure VENUE.lpv --look LOOK.ini [--grid NAME] [-o GRID.csv]: the figures of
 * one grid, or of every grid when name is NULL; the CSV of its points when out is given
 * (then name is required unless the venue has exactly one grid). Returns an exit status. */
int lp_measure_grids(const char *venue, const char *look, const char *name, const char *out);

/* Arena bytes lp_grid_eval's arrays take for this venue (three doubles per grid point and
 * the levels). */
size_t lp_grid_extra(const lpv_info *in);

/* The one way grid numbers are written, in measure's lines and in the report: %.6g. */
#define LP_GRID_FMT "%.6g"

/* "grid NAME\npoints N\nem_lux ...\nemin_lux ...\nemax_lux ...\nu0 ...\nud ...\n" */
void lp_grid_print(FILE *f, const char *name, const gridlux_stats *st);

/* GRID.csv of grid g (header x,y,z,illuminance_lux,direct_lux,bounced_lux), atomically.
 * Prints errors; returns an exit status. */
int lp_grid_csv(const char *path, const lux_venue *v, const lux_grid *g, const double *ed,
                const double *eb);

#endif
