/* TARGETS.ini: what the designer asks for.
 *   [target NAME]   surface = names (materials or groups, comma-separated, any number;
 *                   the key may repeat); illuminance = lux | luminance = cd/m^2; importance = w
 *                   (default 1); color = r, g, b (optional, linear RGB)
 *   [target NAME]   grid = NAME (a calculation grid of the venue) with illuminance = lux
 *                   (least-squares rows, importance = w), min = / max = lux (every
 *                   point's photometric illuminance) and uniformity = U0 (every point at
 *                   least U0 times the grid's mean): hard constraints of the solve
 *   [caches]        INDEX = lux [, importance]   (0-based cache index; the painting front
 *                   ends write this form)
 *   [solve]         mu = X; max_fixtures = N (parsed and stored)
 *   [paint NAME]    view = NAME; stroke = X, Y, R, L (repeatable) | strokes = X,Y,R,L; ...
 *                   | png = FILE; exposure = EV (optional); kept as plain data in the
 *                   caller's paint_list (core/stroke.h), refused when the caller has none
 *   [meta]          venue = NAME (checked against the venue)
 * This parser knows nothing of painting: it checks a [paint] section's syntax and keeps
 * it; the caller then hands the list to the painter (core/engine.h engine_paint), which
 * relights the caches under the strokes and makes them targets. Later sections override
 * earlier ones on the caches they share (the list's later[] marks the caches a [target]
 * or [caches] line set after the last [paint] section); [caches] lines override [target]
 * sections. Every error names the line: unknown sections, keys or surface names,
 * negative, NaN or Inf values, a target with no value or no surface, an empty target set.
 * Values of any length up to INI_LONG_MAX (64 KiB), on one line or continued on
 * indented lines (config/ini_long.h, as venue.ini): a list of surfaces breaks at commas
 * and at line breaks, strokes at ';' and line breaks; a longer value is refused at its
 * key's line. A [target] names any number of surfaces (the caches they select are marked
 * in the set's selected[]).
 * No allocation: the file is read into a caller-owned buffer (arena at start-up) and
 * parsed through inih's stack-buffer reader over ini_long (its value buffer on the
 * stack too). */
#ifndef LUX_CFG_TARGETS_H
#define LUX_CFG_TARGETS_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"
#include "../core/stroke.h"
#include "../core/targets.h"
#include "../core/venue.h"
#include "../core/limits.h"

typedef struct cfg_solve {
    int has_mu;
    double mu;             /* [solve] mu = (>= 0) */
    int has_max_fixtures;
    long max_fixtures;     /* [solve] max_fixtures = (>= 1): at most this many used */
    int has_fixture_cost;
    double fixture_cost;   /* [solve] fixture_cost = (>= 0), objective units per fixture */
} cfg_solve;

typedef struct cfg_targets_result {
    cfg_solve solve;
    uint32_t ntargets;     /* [target] sections applied */
    uint32_t ncache_lines; /* [caches] lines applied */
    uint32_t npaint;       /* [paint] sections kept (paint->nsec) */
} cfg_targets_result;

/* Read path and apply it to t (cleared first) for venue v. buf (size cap, from
 * tgt_text_bytes) holds the file text; a larger file is LUX_ERANGE. [paint] sections are
 * refused. Errors: LUX_ENOENT, LUX_EIO, LUX_EFORMAT / LUX_EINVAL / LUX_ERANGE with the
 * line in d. */
lux_status cfg_targets_read(const char *path, const lux_venue *v, tgt_set *t,
                            cfg_targets_result *res, char *buf, size_t cap, lux_diag *d);

/* The same, keeping [paint] sections in paint (emptied first; NULL: refused). More
 * sections or strokes than its arrays hold is LUX_ERANGE at the line that overflows. */
lux_status cfg_targets_read_paint(const char *path, const lux_venue *v, tgt_set *t,
                                  cfg_targets_result *res, char *buf, size_t cap,
                                  paint_list *paint, lux_diag *d);

/* Before start-up, to size the painter: the same parser over the file at path without a
 * venue, checking [paint] sections only (the rest is checked by the parse with the venue)
 * and counting them into paint, whose arrays it does not use (sec is set NULL): nsec
 * (from each header on, so a count up to an error), max_radius, nimages.
 * Errors: LUX_ENOENT, LUX_EIO, and the parser's for bad [paint] input or lines. */
lux_status cfg_targets_scan(const char *path, paint_list *paint, lux_diag *d);

/* The same on text already in memory. */
lux_status cfg_targets_parse(const char *text, const lux_venue *v, tgt_set *t,
                             cfg_targets_result *res, paint_list *paint, lux_diag *d);

#endif
