/* Import hygiene as the runtime reports it (luxpaint info) and luxbake prints it after a
 * bake: what the bake dropped and decided (lux_bake_info's counts), the model's extent
 * with a warning outside what a venue can be, and the area per material. Formats text
 * into the caller's buffer; prints nothing. */
#ifndef LUX_HYGIENE_H
#define LUX_HYGIENE_H

#include <stddef.h>
#include <stdint.h>

#include "venue.h"

#define LUX_EXTENT_MIN 1.0    /* m: smaller, and `unit =` is the likely mistake */
#define LUX_EXTENT_MAX 2000.0 /* m: larger, likewise (mm read as m) */

/* The largest side of the bounding box of verts (size 3*n), m (0 when n is 0); the three
 * sides into side when not NULL. */
double lux_extent(const float *verts, uint32_t n, double side[3]);

/* Key value lines (degenerate_dropped, duplicates_dropped, coplanar_overlaps,
 * covered_dropped, faces_flipped, faces_two_sided, extent_m, area_m2 MATERIAL A per
 * material) and "# ..." lines for an implausible extent or faces lit against their
 * winding (only when comments: luxbake keeps its stdout to key value lines and warns on
 * stderr), into buf (NUL-terminated, cut at cap). Returns the length it needed. */
size_t lux_hygiene_text(const lux_venue *v, int comments, char *buf, size_t cap);

#endif
