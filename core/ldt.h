/* EULUMDAT (.ldt) photometric files into the same table LM-63 fills (core/ies.h), so the
 * bake, flux and lookups do not care which format a luminaire came in. Fields read: the
 * type indicator Ityp (0-3), the symmetry indicator Isym (0 none: Mc planes 0..360-Dc,
 * wrapping; 1 axial: one plane; 2 about C0-C180: planes 0..180; 3 about C90-C270: planes
 * 90..270; 4 about both: planes 0..90), Mc / Dc, Ng / Dg, the luminaire's dimensions (mm),
 * DFF and LORL (percent), the intensity conversion factor, the standard lamp sets (count,
 * type, flux, colour, CRI, watts each), the ten direct ratios, the C and gamma angles and
 * the intensities in cd per 1000 lamp lumens. Candela = value x (lamp set 1 flux / 1000) x
 * the conversion factor; the stated luminaire flux is lamp set 1 flux x LORL. Header fields
 * are one per line (text lines may be empty; numbers may use a decimal comma); the angle and
 * intensity lists may wrap freely. Errors name the line: LUX_EFORMAT, LUX_ERANGE. */
#ifndef LUX_LDT_H
#define LUX_LDT_H

#include <stddef.h>

#include "ies.h"
#include "status.h"

/* Does text look like EULUMDAT (no TILT= line; lines 2 and 3 are Ityp 0-3 and Isym 0-4)? */
int ldt_sniff(const char *text, size_t len);

/* Values (stored planes x Ng) the file holds, for sizing ies->cd. */
lux_status ldt_table_size(const char *text, size_t len, size_t *ncd, lux_diag *d);

/* Parse into ies (cd/cd_cap set by the caller), format IES_FORMAT_LDT, type C. */
lux_status ldt_parse(const char *text, size_t len, lux_ies *ies, lux_diag *d);

#endif
