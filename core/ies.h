/* IES LM-63 photometric files (1995, 2002, 2019; the 1986 form without a version line and
 * the "IESNA95" spelling are accepted as read-compatible), photometric type C, TILT=NONE.
 * Anything else (type A/B, TILT=INCLUDE or a TILT file, malformed tables, non-increasing
 * angles, trailing data, NaN) is refused with the line and the reason in the diag.
 * Candela values are stored multiplied by the candela multiplier and ballast factors. */
#ifndef LUX_IES_H
#define LUX_IES_H

#include <stddef.h>

#include "status.h"

#define IES_MAX_ANGLES 721

typedef struct lux_ies {
    int nv, nh;                    /* vertical (gamma) and horizontal (C) angle counts */
    double v[IES_MAX_ANGLES];      /* gamma angles, degrees from nadir, increasing */
    double h[IES_MAX_ANGLES];      /* C-plane angles, degrees, increasing */
    double *cd;                    /* (size nv*nh) candela, cd[ih*nv + iv]; caller-owned */
    size_t cd_cap;                 /* capacity of cd in doubles */
    double lumens_lamp;            /* lamps x lumens per lamp, or -1 for absolute photometry */
    double watts;                  /* input watts from the file, 0 if absent */
    double width, length, height;  /* luminous opening, metres */
} lux_ies;

/* Parse text[0..len). ies->cd/cd_cap must be set by the caller. Errors: LUX_EFORMAT
 * (diag.line set), LUX_ERANGE (table larger than cd_cap or IES_MAX_ANGLES). */
lux_status ies_parse(const char *text, size_t len, lux_ies *ies, lux_diag *d);

/* Read and parse a file (host side; allocates ies->cd with malloc, free with ies_free). */
lux_status ies_load(const char *path, lux_ies *ies, lux_diag *d);
void ies_free(lux_ies *ies);

/* Intensity in cd at gamma (degrees from nadir, 0..180) and C-plane angle (degrees,
 * any value), bilinear in the table, with the file's symmetry applied (one plane: axial;
 * 0-90: quadrant; 0-180: bilateral; 0-360: full). 0 outside the tabulated gamma range. */
double ies_candela(const lux_ies *ies, double gamma_deg, double c_deg);

/* Peak intensity (cd) and total flux (lm, IES zonal-constant rule over the table). */
double ies_peak(const lux_ies *ies);
double ies_flux(const lux_ies *ies);

#endif
