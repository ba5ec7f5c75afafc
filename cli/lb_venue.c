/* venue.ini -> bake (lb_venue.h). */
#include "lb_venue.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../config/candidates.h"
#include "../config/grid_ini.h"
#include "../config/venue_ini.h"

lux_status bake_venue(const char *ini_path, const bake_params *p, bake_result *r, lux_diag *d)
{
    memset(r, 0, sizeof *r);
    snprintf(r->errfile, sizeof r->errfile, "%s", ini_path);
    venue_cfg cfg;
    vcfg_material *mats = calloc(BAKE_MAX_MATS, sizeof *mats);
    vcfg_luminaire *lums = calloc(BAKE_MAX_LUMS, sizeof *lums);
    lux_view *views = calloc(BAKE_MAX_VIEWS, sizeof *views);
    vcfg_candidates *sets = calloc(BAKE_MAX_SETS, sizeof *sets);
    vcfg_grid *grids = calloc(BAKE_MAX_GRIDS, sizeof *grids);
    if (mats == NULL || lums == NULL || views == NULL || sets == NULL || grids == NULL) {
        free(mats); free(lums); free(views); free(sets); free(grids);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    }
    venue_cfg_init(&cfg, mats, BAKE_MAX_MATS, lums, BAKE_MAX_LUMS, views, BAKE_MAX_VIEWS);
    venue_cfg_set_candidates(&cfg, sets, BAKE_MAX_SETS);
    venue_cfg_set_grids(&cfg, grids, BAKE_MAX_GRIDS);
    lux_status s = venue_ini_load(ini_path, &cfg, d);
    if (s == LUX_OK)
        s = bake_spec(ini_path, &cfg, p, r, d); /* r takes views */
    else
        r->v.views = views;
    free(mats);
    free(lums);
    free(sets);
    free(grids);
    return s;
}
