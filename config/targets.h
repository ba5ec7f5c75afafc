/* TARGETS.ini: what the designer asks for.
 *   [target NAME]   surface = names (materials or groups, comma-separated; the key may
 *                   repeat); illuminance = lux | luminance = cd/m^2; importance = w
 *                   (default 1); color = r, g, b (optional, linear RGB)
 *   [caches]        INDEX = lux [, importance]   (0-based cache index; the painting front
 *                   ends write this form)
 *   [solve]         mu = X; max_fixtures = N (parsed and stored)
 *   [paint NAME]    view = NAME; stroke = X, Y, R, L (repeatable) | strokes = X,Y,R,L; ...
 *                   | png = FILE; handed to paint_apply (core/paint.h) when the build has
 *                   it, refused otherwise
 *   [meta]          venue = NAME (checked against the venue)
 * The painting hook (owned by render/): when core/paint.h exists it must declare
 *     lux_status paint_apply(const lux_venue *v, const struct cfg_paint *p, tgt_set *t,
 *                            lux_diag *d);
 * which back-projects the section's strokes or PNG through view p->view and sets the
 * painted caches' targets in t (tgt_set_cache*). Without it, [paint] is refused.
 * Later sections override earlier ones on the caches they share; [caches] lines override
 * [target] sections. Every error names the line: unknown sections, keys or surface names,
 * negative, NaN or Inf values, a target with no value or no surface, an empty target set.
 * No allocation: the file is read into a caller-owned buffer (arena at start-up) and
 * parsed with inih's stack-buffer reader (lines up to inih's INI_MAX_LINE, 200 bytes:
 * long lists go on repeated keys). */
#ifndef LUX_CFG_TARGETS_H
#define LUX_CFG_TARGETS_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"
#include "../core/targets.h"
#include "../core/venue.h"

#define CFG_PAINT_STROKES_MAX 64  /* strokes per [paint] section */

typedef struct cfg_solve {
    int has_mu;
    double mu;             /* [solve] mu = (>= 0) */
    int has_max_fixtures;
    long max_fixtures;     /* [solve] max_fixtures = (>= 1); applied by a later issue */
} cfg_solve;

typedef struct cfg_stroke {
    double x, y;           /* pixel centre (origin top-left, y down) */
    double r;              /* radius, pixels */
    double l;              /* painted luminance, cd/m^2 */
} cfg_stroke;

typedef struct cfg_paint { /* one [paint NAME] section */
    char name[LUX_NAME_MAX];
    int line;                            /* line of the section header */
    char view[LUX_NAME_MAX];
    char png[LUX_TEXT_MAX];              /* "" when strokes are given */
    uint32_t nstrokes;
    cfg_stroke strokes[CFG_PAINT_STROKES_MAX];
} cfg_paint;

typedef struct cfg_targets_result {
    cfg_solve solve;
    uint32_t ntargets;     /* [target] sections applied */
    uint32_t ncache_lines; /* [caches] lines applied */
    uint32_t npaint;       /* [paint] sections applied */
} cfg_targets_result;

/* Read path and apply it to t (cleared first) for venue v. buf (size cap, from
 * tgt_text_bytes) holds the file text; a larger file is LUX_ERANGE. Errors: LUX_ENOENT,
 * LUX_EIO, LUX_EFORMAT / LUX_EINVAL / LUX_ERANGE with the line in d. */
lux_status cfg_targets_read(const char *path, const lux_venue *v, tgt_set *t,
                            cfg_targets_result *res, char *buf, size_t cap, lux_diag *d);

/* The same on text already in memory. */
lux_status cfg_targets_parse(const char *text, const lux_venue *v, tgt_set *t,
                             cfg_targets_result *res, lux_diag *d);

#endif
