/* The light of a look, for the commands that show, measure and report it: E = S x in
 * float per row (the form the renderer and reports take; core/sop.h is the one product,
 * in either form of S, and engine_light its double twin), the bounced part of E, and the
 * photometric illuminance per cache. */
#ifndef LUX_LOOKS_H
#define LUX_LOOKS_H

#include "interp.h"
#include "status.h"
#include "venue.h"

/* E (size nchannels*ncaches, rows as S) = S * levels. */
void looks_light(const lux_venue *v, const double *levels, float *E);

/* The bounced part of E = S * levels: (S - S_direct) * levels, clamped at 0 (S itself when
 * the venue has no split). */
void looks_light_bounced(const lux_venue *v, const double *levels, float *E);

/* 1 when the venue holds S as a direct and a bounced part (dense with S_direct, or the
 * low-rank form). */
int looks_has_split(const lux_venue *v);

/* Photometric illuminance per cache from E (one channel: itself; three: Rec. 709 luma). */
void looks_photometric(const lux_venue *v, const float *E, float *Ey);

/* The error and importance maps of a look against solve's rows b and w (core/targets.h
 * tgt_build_rows): per cache, err = |sum over channels of luma_k w (E - b)| rho / pi (the
 * weighted miss as luminance, cd/m2; one channel: weight 1) and imp = w of its first row. */
void looks_error_map(const lux_venue *v, const float *E, const double *b, const double *w,
                     float *err, float *imp);

/* The light of a look at a surface point x with unit normal nrm, interpolated from the
 * caches' E (rows as S) with the thesis' weights on the surface under the point
 * (core/interp.h, as the preview shows it), plus the direct part Ed (per channel, 0 when
 * the caches hold all the light). */
typedef struct looks_point {
    double illuminance;    /* photometric, lux (bounced + direct) */
    double luminance;      /* rho E / pi with the interpolated reflectance, cd/m2 */
    double rgb[3];         /* illuminance per channel (three-channel venues) */
    double direct, bounced; /* photometric parts, lux */
} looks_point;

/* g: the caches' grid (interp_grid_build, interp_grid_owners done); vals (size
 * 2 * nchannels * ncaches) scratch. LUX_EINVAL with the reason in d when no cache is
 * within one radius of x, or none near it faces nrm. */
lux_status looks_at(const lux_venue *v, const interp_grid *g, const float *E, float *vals,
                    const float x[3], const float nrm[3], const double Ed[3], looks_point *out,
                    lux_diag *d);

#endif
