/* venue.ini (DESIGN.md "File contracts"): the venue, bake parameters, material overrides,
 * luminaires with their patch, the default output and views. Parsed with inih; every value
 * strictly (config/parse.h). Unknown sections or keys, duplicates, missing required keys and
 * out-of-range values are errors with the line in the diag. [candidates NAME] sets are
 * parsed by config/candidates.h (refused unless the caller gave room for them, so a bake
 * never silently drops fixtures).
 * The caller owns all storage: the section arrays and their capacities are handed in. */
#ifndef LUX_VENUE_INI_H
#define LUX_VENUE_INI_H

#include <stdint.h>

#include "../core/status.h"
#include "../core/venue.h"
#include "../core/venue_spec.h" /* venue_cfg and its sections */

/* Point cfg at the caller's arrays and zero the counts. */
void venue_cfg_init(venue_cfg *cfg, vcfg_material *mats, int mats_cap, vcfg_luminaire *lums,
                    int lums_cap, lux_view *views, int views_cap);

/* Parse path into cfg. Errors: LUX_ENOENT / LUX_EIO (cannot open or read), LUX_EINVAL /
 * LUX_EFORMAT (bad content; diag.line is the line), LUX_ERANGE (more sections than the
 * capacities). Never prints. */
lux_status venue_ini_load(const char *path, venue_cfg *cfg, lux_diag *d);

/* The same, from text in memory (tests, patch files). */
lux_status venue_ini_parse(const char *text, venue_cfg *cfg, lux_diag *d);

#endif
