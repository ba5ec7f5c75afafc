/* Luminaire photometry for the bake: intensity in a direction and the direct illuminance
 * a luminaire sample gives at a surface point. Visibility is not handled here: the baker
 * asks lum_sample for each sample's position and unoccluded contribution, and traces the
 * occlusion ray itself. All quantities at full output, photometric: cd, lm, lux.
 * Types (DESIGN.md): isotropic (intensity or flux/4pi), lambertian (I0 cos), spot (beam =
 * full angle at 50 % of peak, field = full angle at 10 %, smooth fall-off between, zero
 * beyond; default field = 1.5 beam; the fall-off is I = peak exp(-ln2 (t/tb)^p) in the
 * off-axis angle t, p = ln(ln10/ln2) / ln(tf/tb), tb and tf the half angles), area
 * (rectangle of luminance L, Lambertian, one-sided, facing aim; sampled), ies (LM-63
 * table, C0 along `across`, gamma from the aim axis). */
#ifndef LUX_LUM_H
#define LUX_LUM_H

#include <stdint.h>

#include "ies.h"
#include "status.h"
#include "venue.h"

typedef struct lum_model {
    lux_lum_type type;
    double pos[3];       /* m */
    double axis[3];      /* unit beam axis (aim direction) */
    double c0[3];        /* unit direction of C0 / panel width, orthogonal to axis */
    double c90[3];       /* c0 x axis: C90, counter-clockwise from C0 seen from behind
                          * the luminaire looking along the beam (LM-63 type C) */
    double intensity;    /* cd: isotropic, lambertian peak, spot peak */
    double beam_cos, field_cos; /* spot: cos of the half angles */
    double luminance;    /* area: cd/m^2 */
    double width, height;/* area: m (width along c0, height along c90) */
    const lux_ies *ies;  /* ies type only; not owned, must outlive the model */
    double spot_tb, spot_tf, spot_p; /* spot: half angles (rad) and fall-off exponent */
} lum_model;

/* Build the model of a venue luminaire (l->type, pos, aim, across, peak/flux as given by
 * the venue file; for ies, the parsed table). Fills l->peak_cd and l->flux_lm with the
 * photometry summary. Errors: LUX_EINVAL (zero aim, beam >= field, negative values...).
 * What the venue values mean per type: a positive peak_cd wins over flux_lm (so a model
 * re-built from its own summary is unchanged); isotropic and lambertian: peak_cd = I or I0,
 * else flux_lm = 4 pi I or pi I0; spot: peak_cd, else flux_lm, beam_deg, field_deg (0:
 * 1.5 beam, written back); area: size = width, height and peak_cd = L * width * height
 * (the far-field peak: the venue parser multiplies `luminance` by the area), else flux_lm =
 * pi L A; ies: the table gives both. The aim is normalised and across is replaced by the
 * C0 / width direction actually used (written back to l->aim and l->across).
 * When across is zero or within 0.06 deg of the aim, C0 comes from lum_default_across with
 * up = y (1); lum_model_init_up takes the venue's up axis (lux_venue.up). */
lux_status lum_model_init(lum_model *m, lux_luminaire *l, const lux_ies *ies);
lux_status lum_model_init_up(lum_model *m, lux_luminaire *l, const lux_ies *ies, uint32_t up);

/* DESIGN.md's default across for a luminaire aimed along the unit axis with vertical axis
 * up (0 x, 1 y, 2 z): height (C90) runs along up projected on the panel, so c0 = axis x
 * up'; for an aim within 0.57 deg of straight up or down, width (C0) runs along the
 * model's x axis (y when x is up). c0 is unit and orthogonal to axis. */
void lum_default_across(const double axis[3], uint32_t up, double c0[3]);

/* Intensity (cd) leaving a point luminaire towards unit direction dir (world). For area
 * luminaires: L * width * height * max(0, cos) (the far-field intensity). */
double lum_intensity(const lum_model *m, const double dir[3]);

/* Number of samples the luminaire needs for accurate direct light: 1 for point types,
 * the requested count (rounded to a square) for area. */
int lum_sample_count(const lum_model *m, int requested);

/* Sample k of count (for area: the centre of stratum k of a sqrt(count)^2 grid over the
 * rectangle, or of count strips when count is not a square) seen from surface point p with unit normal n:
 * the sample position (for the occlusion ray) and the illuminance (lux) it contributes
 * at p when unoccluded; the sum over k = 0..count-1 is the direct illuminance. */
void lum_sample(const lum_model *m, int k, int count, const double p[3], const double n[3],
                double from[3], double *lux);

#endif
