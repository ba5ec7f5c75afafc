/* Luminaire photometry for the bake: intensity in a direction and the direct illuminance
 * a luminaire sample gives at a surface point. Visibility is not handled here: the baker
 * asks lum_sample for each sample's position and unoccluded contribution, and traces the
 * occlusion ray itself. All quantities at full output, photometric: cd, lm, lux.
 * Types (DESIGN.md): isotropic (intensity or flux/4pi), lambertian (I0 cos), spot (beam =
 * full angle at 50 % of peak, field = full angle at 10 %, smooth fall-off between, zero
 * beyond; default field = 1.5 beam), area (rectangle of luminance L, Lambertian, one-sided,
 * facing aim; sampled), ies (LM-63 table, C0 along `across`, gamma from the aim axis). */
#ifndef LUX_LUM_H
#define LUX_LUM_H

#include "ies.h"
#include "status.h"
#include "venue.h"

typedef struct lum_model {
    lux_lum_type type;
    double pos[3];       /* m */
    double axis[3];      /* unit beam axis (aim direction) */
    double c0[3];        /* unit direction of C0 / panel width, orthogonal to axis */
    double c90[3];       /* axis x c0 */
    double intensity;    /* cd: isotropic, lambertian peak, spot peak */
    double beam_cos, field_cos; /* spot: cos of the half angles */
    double luminance;    /* area: cd/m^2 */
    double width, height;/* area: m (width along c0, height along c90) */
    const lux_ies *ies;  /* ies type only; not owned, must outlive the model */
} lum_model;

/* Build the model of a venue luminaire (l->type, pos, aim, across, peak/flux as given by
 * the venue file; for ies, the parsed table). Fills l->peak_cd and l->flux_lm with the
 * photometry summary. Errors: LUX_EINVAL (zero aim, beam >= field, negative values...). */
lux_status lum_model_init(lum_model *m, lux_luminaire *l, const lux_ies *ies);

/* Intensity (cd) leaving a point luminaire towards unit direction dir (world). For area
 * luminaires: L * width * height * max(0, cos) (the far-field intensity). */
double lum_intensity(const lum_model *m, const double dir[3]);

/* Number of samples the luminaire needs for accurate direct light: 1 for point types,
 * the requested count (rounded to a square) for area. */
int lum_sample_count(const lum_model *m, int requested);

/* Sample k of count (stratified for area) seen from surface point p with unit normal n:
 * the sample position (for the occlusion ray) and the illuminance (lux) it contributes
 * at p when unoccluded; the sum over k = 0..count-1 is the direct illuminance. */
void lum_sample(const lum_model *m, int k, int count, const double p[3], const double n[3],
                double from[3], double *lux);

#endif
