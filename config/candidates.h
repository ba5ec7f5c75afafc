/* [candidates NAME] in venue.ini: where fixtures MAY go (DESIGN.md "File contracts").
 * A set is a place rule (surface = materials/groups, points = x,y,z; x,y,z, or line = two
 * points), a spacing (m, > 0; required for surface and line), an aim rule (normal, down or
 * a point), a luminaire type with that type's photometry keys (as [luminaire]: intensity,
 * flux, beam, field, ies, size, luminance, across, color, watts = electrical power at
 * full) and an optional max count. venue_ini.c routes the set's keys here first
 * (cand_key) and gives the photometry keys to its own luminaire parser on `proto`; after
 * the file, cand_finish checks the whole section. Positions and names are made at bake
 * time (bake/candidates.h). The caller owns the array of sets (venue_cfg_set_candidates). */
#ifndef LUX_CANDIDATES_H
#define LUX_CANDIDATES_H

#include "../core/limits.h"
#include "../core/venue_spec.h" /* vcfg_candidates, CAND_MAX_POINTS */
#include "venue_ini.h"

/* Give cfg room for cap [candidates] sections (after venue_cfg_init). Without it a
 * [candidates] section is LUX_ERANGE ("too many"). */
void venue_cfg_set_candidates(venue_cfg *cfg, vcfg_candidates *sets, int cap);

/* One key of a [candidates] section. Returns 1 when the key is a set key and was taken,
 * 0 when it is not a set key (a photometry key for proto), -1 when it is bad: then why
 * (size cap) says what is wrong. */
int cand_key(vcfg_candidates *c, const char *key, const char *val, char *why, size_t cap);

/* Whole-section checks after the luminaire parser has finished proto: a place rule is
 * given (exactly one), spacing where needed, the aim point differs from every point.
 * LUX_EINVAL with the header line in the diag. */
lux_status cand_finish(vcfg_candidates *c, lux_diag *d);

#endif
