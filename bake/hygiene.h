/* Import hygiene: what real exports carry and the bake must not trust. Copies of a
 * triangle (same corners, either winding: a face duplicated back to back) are dropped and
 * counted; the model's extent is checked against what a venue can be (1 m .. 2 km: outside
 * it, `unit =` is the likely cause). Counts of degenerate triangles come from the import,
 * of coplanar overlaps and of faces lit against their winding from cache placement. */
#ifndef LUX_BAKE_HYGIENE_H
#define LUX_BAKE_HYGIENE_H

#include <stdint.h>

#include "../core/status.h"
#include "import.h"

#include "../core/hygiene.h"

/* Drop every triangle whose three corners (quantised to 1e-7 of the model's diagonal, at
 * least 1 um) equal those of an earlier one, in any order; its area leaves its surface's.
 * Adds the count to m->n_duplicate. Errors: LUX_ENOMEM. */
lux_status hyg_drop_duplicates(bake_mesh *m, lux_diag *d);

/* The largest side of the model's bounding box, m. */
double hyg_extent(const bake_mesh *m);

/* Warn (through log) when the extent is under LUX_EXTENT_MIN or over LUX_EXTENT_MAX,
 * naming the unit the venue file gave (unit_name, e.g. "mm"). Returns 1 when it warned. */
int hyg_check_extent(const bake_mesh *m, const char *unit_name, const bake_log *log);

#endif
