/* venue.ini -> bake: read the file with config/ into a spec (core/venue_spec.h), within
 * the baker's section caps (core/limits.h BAKE_MAX_*), and bake it with bake/. The glue
 * lives here, above both folders, so that bake/ never includes config/. */
#ifndef LUX_LB_VENUE_H
#define LUX_LB_VENUE_H

#include "../bake/bake.h"

/* Bake the venue file at ini_path. r is filled (and must be freed) even on error. */
lux_status bake_venue(const char *ini_path, const bake_params *p, bake_result *r, lux_diag *d);

#endif
