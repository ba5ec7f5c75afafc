/* The light of a look, for the commands that show, measure and report it: E = S x in
 * float per row (the form the renderer and reports take; core/sop.h is the one product,
 * in either form of S, and engine_light its double twin), the bounced part of E, and the
 * photometric illuminance per cache. */
#ifndef LUX_LOOKS_H
#define LUX_LOOKS_H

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

#endif
