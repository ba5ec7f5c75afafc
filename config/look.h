/* LOOK.ini: "[look]" then one "NAME = LEVEL" per luminaire, LEVEL in [0, 1] (light-output
 * fraction); an optional "[meta] venue = NAME" is checked against the venue.
 * Reading matches names against the venue's luminaires: an unknown name, a level outside
 * [0, 1], NaN, a duplicate, or a venue mismatch is LUX_EFORMAT with the line in the diag.
 * Luminaires the look does not name get level 0. No heap allocation and no file-level
 * state (reading streams the file through a buffer on the stack, writing goes through
 * core/afile's stream-free path), so commands may read and write looks after start-up. */
#ifndef LUX_LOOK_H
#define LUX_LOOK_H

#include "../core/status.h"
#include "../core/venue.h"

/* Read path into levels (size v->nlum). Errors: LUX_ENOENT, LUX_EFORMAT (diag.line set). */
lux_status look_read(const char *path, const lux_venue *v, double *levels, lux_diag *d);

/* Write levels (size v->nlum) to path atomically (temporary name, then rename), with
 * "[meta] venue = v->name". Levels are written with enough digits to round-trip. */
lux_status look_write(const char *path, const lux_venue *v, const double *levels,
                      lux_diag *d);

#endif
