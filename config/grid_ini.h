/* [grid NAME] in venue.ini: a calculation grid of receiver points (DESIGN.md "Round 2
 * contracts"). One of
 *   plane = X0,Y0 X1,Y1      a horizontal rectangle; height = H above the floor (the lowest
 *                            level of the model along up) or `height = H absolute`
 *   surface = NAME[, NAME]   points on surfaces (materials or groups), their normal
 *   vertical = X0,Y0 X1,Y1   a vertical band over that line; height = Z0..Z1 (above the
 *                            floor, or `absolute`); facing = X,Y,Z (receivers turn
 *                            horizontally towards that point) | normal (the side up x
 *                            (P1 - P0))
 * with spacing = M (default: EN 12464-1's 0.2 * 5^log10(d), d the longer side, m).
 * Plan coordinates X,Y are the two axes other than up, in order: up = y -> (x, z), up = z
 * -> (x, y), up = x -> (y, z). venue_ini.c routes the section's keys here (grid_key) and
 * calls grid_finish after the file. Points are made at bake time (bake/grids.h). */
#ifndef LUX_GRID_INI_H
#define LUX_GRID_INI_H

#include <stddef.h>

#include "../core/gridlux.h"
#include "../core/limits.h"
#include "../core/venue_spec.h" /* vcfg_grid */
#include "venue_ini.h"

/* Give cfg room for cap [grid] sections (after venue_cfg_init). Without it a [grid]
 * section is refused. */
void venue_cfg_set_grids(venue_cfg *cfg, vcfg_grid *grids, int cap);

/* One key of a [grid] section: 1 taken, -1 bad (why, size cap, says what is wrong). */
int grid_key(vcfg_grid *g, const char *key, const char *val, char *why, size_t cap);

/* Whole-section checks: exactly one place key, the keys it needs (height for plane and
 * vertical, facing for vertical), none that do not apply. LUX_EINVAL with the header line. */
lux_status grid_finish(vcfg_grid *g, lux_diag *d);

#endif
