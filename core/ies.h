/* IES LM-63 photometric files (1995, 2002, 2019; the 1986 form without a version line and
 * the "IESNA95" spelling are accepted as read-compatible), photometric type C, TILT=NONE.
 * Anything else (type A/B, TILT=INCLUDE or a TILT file, malformed tables, non-increasing
 * angles, trailing data, NaN) is refused with the line and the reason in the diag.
 * Candela values are stored multiplied by the candela multiplier, the ballast factor and
 * the ballast-lamp factor (in LM-63-2019 that field is the file generation type and is not
 * applied). Tokens are separated by blanks, commas or line ends (CRLF or LF) and may wrap
 * anywhere; header lines before TILT= (keywords, [MORE], free text) are skipped. Valid C
 * ranges: one plane at 0, 0-90, 0-180, 90-270, 0-360, 0-x with 180 < x < 360 (wrapping
 * linearly back to plane 0); gamma within 0-180; candela finite and >= 0. */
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

/* Parse text[0..len) (need not be NUL-terminated). ies->cd/cd_cap must be set by the
 * caller; on error *ies may be partly written. Errors: LUX_EFORMAT (diag.line set),
 * LUX_ERANGE (table larger than cd_cap or IES_MAX_ANGLES). Dimensions are converted to
 * metres (units type 1 = feet). */
lux_status ies_parse(const char *text, size_t len, lux_ies *ies, lux_diag *d);

/* The number of candela values (nv * nh) the file's header declares, for sizing cd
 * before ies_parse; the same errors as ies_parse for everything up to the counts. */
lux_status ies_table_size(const char *text, size_t len, size_t *ncd, lux_diag *d);

/* Read and parse a file (host side; allocates ies->cd with malloc, free with ies_free;
 * on error nothing stays allocated). Errors as ies_parse, plus LUX_ENOENT / LUX_EIO
 * (diag.line 0). */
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
