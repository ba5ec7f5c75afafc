/* Calculation grids for the bake (venue.ini [grid NAME], config/grid_ini.h): receiver
 * points that reflect nothing and cast no shadow (they are not in the ray-traced scene),
 * and their rows of S. For point i with unit normal n:
 *   direct   Gd(i, j) = sum over luminaire j's samples of the unoccluded illuminance
 *            lum_sample gives at (p_i, n), each sample's visibility traced through rt.h --
 *            the luminaire's own photometry at the point, not interpolated;
 *   bounced  Gb(i, j) = mean over cosine-distributed rays around n of rho_hit * E_j(hit),
 *            E_j(hit) the final cache light of column j of S interpolated at the hit with
 *            the thesis' weights (core/interp.h) -- the gather the bake does for caches.
 * Units: lux per luminaire at full output; layout as venue.h (rows c * ngpoints + i). */
#ifndef LUX_BAKE_GRIDS_H
#define LUX_BAKE_GRIDS_H

#include <stdint.h>

#include "../core/gridlux.h"
#include "../core/venue_spec.h"
#include "../core/lum.h"
#include "../core/status.h"
#include "../core/venue.h"
#include "caches.h"
#include "import.h"
#include "rt.h"
#include "../core/limits.h"

typedef struct grid_points {
    uint32_t ngrids;  lux_grid *grids;  /* (size ngrids) heap */
    uint32_t n;                         /* points of all grids */
    float *pos, *nrm;                   /* (size 3n) heap: position m, unit normal */
} grid_points;

/* Lay out the points of cfg's grids over mesh m (up axis up). Errors: LUX_EINVAL with the
 * grid's header line (a surface name that matches nothing, a facing point on the band's
 * axis, more than GRID_MAX_POINTS points), LUX_ENOMEM. */
lux_status grids_layout(const bake_mesh *m, const venue_cfg *cfg, grid_points *out,
                        lux_diag *d);
void grids_free(grid_points *g);

typedef struct grid_opts {
    int rays;          /* gather rays per point (>= 1) */
    int threads;       /* >= 1 */
    uint32_t seed;
    int area_samples;  /* samples per area luminaire (0: 256, as the cache bake) */
} grid_opts;

typedef struct grid_stats {
    uint64_t occlusion_rays, gather_rays, lost_hits;
    double seconds;
} grid_stats;

/* Gd and Gb (heap, each nch * gp->n * nlum floats) for the points gp, from the caches cs
 * and their final light S (venue layout, nch channels). Errors: LUX_ENOMEM, LUX_EINVAL. */
lux_status grids_bake(const bake_mesh *m, const lux_rt *rt, const cache_set *cs,
                      const float *S, uint32_t nch, const lum_model *lm,
                      const lux_luminaire *desc, uint32_t nlum, const grid_points *gp,
                      const grid_opts *o, float **Gd, float **Gb, grid_stats *st,
                      lux_diag *d);

#endif
