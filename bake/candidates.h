/* Candidate luminaires made at bake time, before any ray is traced:
 *  - [candidates NAME] sets (config/candidates.h): on surfaces by an area-proportional
 *    Poisson-disk placement at the set's spacing (dart throwing over random points, so
 *    no two candidates are closer than the spacing), lifted off the surface along the side
 *    the aim rule faces; along a line at the spacing (centred between its ends); or at the
 *    given points. Named SET.000, SET.001, ... in generation order, candidate_set = the
 *    set's index, aim resolved (down, the side's normal, or towards a point).
 *  - emissive fixtures ([venue] emissive = per_object | per_material, bake/emit.h): the
 *    emitting triangles grouped into fixtures, each split into small Lambertian patches
 *    on its open side, one per patch of about the bake's cache spacing, each carrying
 *    I0 = L * a for its share a of the area, so the flux sum is pi L A exactly. Patches
 *    are named FIXTURE.pN with fix = their fixture; the bake sums a fixture's patch
 *    columns of S into one luminaire named after the fixture (emit.light1), candidate_set
 *    -1 (preset lights, like hung ones).
 *  - a [candidates] set on emissive surfaces only: one candidate per fixture of those
 *    surfaces (per_object grouping), at its centroid on its open side.
 * Also the memory check a bake makes before tracing: S takes channels x caches x
 * luminaires x 4 bytes of the venue's `memory =` budget. */
#ifndef LUX_BAKE_CANDIDATES_H
#define LUX_BAKE_CANDIDATES_H

#include <stdint.h>

#include "../core/venue_spec.h"
#include "../core/status.h"
#include "../core/venue.h"
#include "emit.h"
#include "import.h"
#include "../core/limits.h"

typedef struct cand_gen {
    uint32_t n;
    lux_luminaire *lum;   /* (size n) heap; photometry as the set's prototype */
    int32_t *set;         /* (size n) index of the candidate set, -1 for emitters */
    uint32_t *fix;        /* (size n) emitter patches: index into emit.fx; else UINT32_MAX */
    emit_set emit;        /* the emissive fixtures */
} cand_gen;

/* Generate every set of cfg and, when cfg->emissive, the emitters of m (rt: the scene,
 * for the open side of emitters and emissive candidates; NULL: the winding). cache_spacing is
 * the bake's (for emitter patches); seed makes placement reproducible; first_reg numbers
 * the (unused) patch registers after the hung luminaires. Errors (LUX_EINVAL, with the
 * set's header line): a surface name the model does not have, a set that makes no
 * candidate, more than the set's max or than CAND_MAX_TOTAL, an aim point on a
 * candidate; LUX_ENOMEM. */
lux_status cand_generate(const bake_mesh *m, const lux_rt *rt, const venue_cfg *cfg,
                         double cache_spacing, uint32_t seed, uint32_t first_reg, cand_gen *g,
                         lux_diag *d);
void cand_gen_free(cand_gen *g);

/* Caches a placement at spacing gives over mesh m before it runs (no rays): the one-sided
 * area over the area a Poisson-disk packing gives each cache (about 1.2 spacing^2 for
 * dart throwing under the normal-aware distance, measured on the shipped venues). */
uint32_t cand_estimate_caches(const bake_mesh *m, double spacing);

/* Channels the bake will simulate: 3 when a surface or a luminaire is coloured. */
uint32_t cand_channels(const bake_mesh *m, const lux_luminaire *lum, uint32_t nlum);

/* S bytes = channels x ncaches x nlum x 4 against budget (bytes): LUX_EINVAL (exit 2)
 * with "S needs N MiB ..., budget is M MiB" when over, naming what makes it large. */
lux_status cand_check_budget(uint32_t channels, uint32_t ncaches, uint32_t nlum,
                             uint32_t ncand, uint64_t budget, int estimated, lux_diag *d);

#endif
