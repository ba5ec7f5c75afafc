/* Photometric files: IES LM-63 (1986 without a version line, 1991, 1995, 2002, 2019, and
 * spellings such as "IESNA95"; photometric types C, B and A; TILT=NONE or TILT=INCLUDE with
 * its tilt table, read and not applied: the lamp burns as it was tested) and EULUMDAT
 * (core/ldt.h), told apart by content (ies_load). A TILT file, malformed tables,
 * non-increasing angles, NaN, and more than one number after the table (the header's
 * counts do not match the data) are refused with the line and the reason in the diag;
 * one stray token or text lines after the table, or a DOS end-of-file mark (^Z, which
 * ends the file), are accepted with a warning in ies->warning.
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
#include "limits.h"

typedef struct lux_ies {
    int nv, nh;                    /* vertical (gamma) and horizontal (C) angle counts */
    double v[IES_MAX_ANGLES];      /* gamma angles, degrees from nadir, increasing */
    double h[IES_MAX_ANGLES];      /* C-plane angles, degrees, increasing */
    double *cd;                    /* (size nv*nh) candela, cd[ih*nv + iv]; caller-owned */
    size_t cd_cap;                 /* capacity of cd in doubles */
    double lumens_lamp;            /* lamps x lumens per lamp, or -1 for absolute photometry */
    double watts;                  /* input watts from the file, 0 if absent */
    double width, length, height;  /* luminous opening, metres */
    /* appended: format, photometric type, what the file states, warnings */
    int format;                    /* IES_FORMAT_LM63 or IES_FORMAT_LDT */
    int ptype;                     /* IES_TYPE_C, _B or _A: how v/h are read (below) */
    int tilt_n;                    /* TILT=INCLUDE: pairs in the tilt table (0: none) */
    double stated_lm;              /* the luminaire flux the file states: LM-63 relative
                                      lamps x lumens (that is, lamp flux: LM-63 states no
                                      LOR), EULUMDAT lamp flux x LORL; -1 when none */
    double lor, dff;               /* EULUMDAT light output ratio and downward flux
                                      fraction, fractions (0..1); -1 for LM-63 */
    int nlampsets;                 /* EULUMDAT standard lamp sets (LM-63: 1) */
    char warning[256];             /* "" or what was accepted with a warning */
    int warning_line;              /* its line */
} lux_ies;

#define IES_FORMAT_LM63 1
#define IES_FORMAT_LDT 2
/* Photometric types as LM-63 numbers them. C: v = gamma from the beam axis (0..180), h =
 * C-plane. B (floodlights): the polar axis is the luminaire's C0 (`across`) direction, v
 * = the angle of the plane through it, tilting the beam towards C90 (-90..90), h = the
 * angle inside that plane from the beam axis towards the pole (-90..90; 0..90 mirrors).
 * A: the polar axis is C90, v = elevation towards C90 (-90..90), h = the angle about it
 * towards C0 (-180..180; 0..x mirrors). */
#define IES_TYPE_C 1
#define IES_TYPE_B 2
#define IES_TYPE_A 3

/* Format name for messages and `luxpaint info`: "LM-63", "EULUMDAT". */
const char *ies_format_name(int format);

/* Parse text[0..len) (need not be NUL-terminated). ies->cd/cd_cap must be set by the
 * caller; on error *ies may be partly written. Errors: LUX_EFORMAT (diag.line set),
 * LUX_ERANGE (table larger than cd_cap or IES_MAX_ANGLES). Dimensions are converted to
 * metres (units type 1 = feet). */
lux_status ies_parse(const char *text, size_t len, lux_ies *ies, lux_diag *d);

/* The next number of a photometric file's table: its value and the line it is on. */
typedef lux_status (*ies_next_fn)(void *cur, double *v, const char *what, int *line,
                                  lux_diag *d);

/* Read the n values of the candela table into ies->cd, each times scale, through next
 * (LM-63 and EULUMDAT alike); a negative one is LUX_EFORMAT naming "NOUN i of n" and its
 * line. */
lux_status ies_read_candela(lux_ies *ies, size_t n, double scale, const char *noun,
                            ies_next_fn next, void *cur, lux_diag *d);

/* The number of candela values (nv * nh) the file's header declares, for sizing cd
 * before ies_parse; the same errors as ies_parse for everything up to the counts. */
lux_status ies_table_size(const char *text, size_t len, size_t *ncd, lux_diag *d);

/* Read and parse a file, LM-63 or EULUMDAT by content (host side; allocates ies->cd with
 * malloc, free with ies_free; on error nothing stays allocated). Errors as ies_parse /
 * ldt_parse, plus LUX_ENOENT / LUX_EIO (diag.line 0), and LUX_EFORMAT for a file that is
 * neither format. */
lux_status ies_load(const char *path, lux_ies *ies, lux_diag *d);
void ies_free(lux_ies *ies);

/* Intensity in cd at gamma (degrees from nadir, 0..180) and C-plane angle (degrees,
 * any value), bilinear in the table, with the file's symmetry applied (one plane: axial;
 * 0-90: quadrant; 0-180: bilateral; 0-360: full). 0 outside the tabulated gamma range.
 * Type B and A tables are looked up at the (v, h) of that direction (see IES_TYPE_B). */
double ies_candela(const lux_ies *ies, double gamma_deg, double c_deg);

/* Peak intensity (cd) and total flux (lm, IES zonal-constant rule over the table; for
 * types B and A the zones are in the angle from the polar plane, sin in place of cos). */
double ies_peak(const lux_ies *ies);
double ies_flux(const lux_ies *ies);

#endif
