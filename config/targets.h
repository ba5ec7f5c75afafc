/* TARGETS.ini: what the designer asks for.
 *   [target NAME]   surface = names (materials or groups, comma-separated; the key may
 *                   repeat); illuminance = lux | luminance = cd/m^2; importance = w
 *                   (default 1); color = r, g, b (optional, linear RGB)
 *   [target NAME]   grid = NAME (a calculation grid of the venue) with illuminance = lux
 *                   (least-squares rows, importance = w), min = / max = lux (every
 *                   point's photometric illuminance) and uniformity = U0 (every point at
 *                   least U0 times the grid's mean): hard constraints of the solve
 *   [caches]        INDEX = lux [, importance]   (0-based cache index; the painting front
 *                   ends write this form)
 *   [solve]         mu = X; max_fixtures = N (parsed and stored)
 *   [paint NAME]    view = NAME; stroke = X, Y, R, L (repeatable) | strokes = X,Y,R,L; ...
 *                   | png = FILE; exposure = EV (optional); handed to the caller's paint
 *                   hook (cfg_paint_hook), refused when the caller has none
 *   [meta]          venue = NAME (checked against the venue)
 * Painting lives in render/ and core/paint (the G-buffer needs the renderer), which this
 * parser must not depend on; the command that links them passes a hook that turns one
 * parsed section into cache targets (paint_apply of core/paint.h, importance 1 for the
 * painted caches). Without a hook, [paint] is refused as not supported in this build.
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
#include "../core/limits.h"

typedef struct cfg_solve {
    int has_mu;
    double mu;             /* [solve] mu = (>= 0) */
    int has_max_fixtures;
    long max_fixtures;     /* [solve] max_fixtures = (>= 1): at most this many used */
    int has_fixture_cost;
    double fixture_cost;   /* [solve] fixture_cost = (>= 0), objective units per fixture */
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
    char png[LUX_TEXT_MAX];              /* "" when strokes are given (as written) */
    int has_exposure;                    /* exposure = EV given in the section */
    double exposure_ev;
    uint32_t nstrokes;
    cfg_stroke strokes[CFG_PAINT_STROKES_MAX];
} cfg_paint;

/* Turns one [paint] section into targets in t (tgt_set_cache*): caches under the strokes
 * get the painted illuminance and their importance. d->line may be left 0 (the section's
 * header line is used). */
typedef lux_status (*cfg_paint_fn)(void *ctx, const lux_venue *v, const cfg_paint *p,
                                   tgt_set *t, lux_diag *d);

typedef struct cfg_paint_hook {
    cfg_paint_fn apply;
    void *ctx;
} cfg_paint_hook;

/* The glue to core/paint (render/ owns it): ctx of cfg_paint_env_apply. state holds the
 * painter's running light (photometric lux), importance and painted flags per cache; the
 * caller fills it with the current light, importance v and nothing painted, once per
 * targets file, and env (render/rpaint.h's rpaint_env) reads G-buffers and PNGs. */
struct paint_env;
struct paint_state;
typedef struct cfg_paint_glue {
    const struct paint_env *env;
    struct paint_state *state;
    const char *dir;      /* where relative png = paths start ("" or NULL: as given) */
} cfg_paint_glue;

/* A cfg_paint_fn over paint_apply: the section's strokes (then its PNG) relight the
 * caches under them in state; every painted cache becomes a (white) target of its new
 * illuminance with its importance from state. In builds without core/paint.h:
 * LUX_EINVAL "not supported in this build". */
lux_status cfg_paint_env_apply(void *ctx, const lux_venue *v, const cfg_paint *p, tgt_set *t,
                               lux_diag *d);

typedef struct cfg_targets_result {
    cfg_solve solve;
    uint32_t ntargets;     /* [target] sections applied */
    uint32_t ncache_lines; /* [caches] lines applied */
    uint32_t npaint;       /* [paint] sections applied */
} cfg_targets_result;

/* Read path and apply it to t (cleared first) for venue v. buf (size cap, from
 * tgt_text_bytes) holds the file text; a larger file is LUX_ERANGE. [paint] sections are
 * refused. Errors: LUX_ENOENT, LUX_EIO, LUX_EFORMAT / LUX_EINVAL / LUX_ERANGE with the
 * line in d. */
lux_status cfg_targets_read(const char *path, const lux_venue *v, tgt_set *t,
                            cfg_targets_result *res, char *buf, size_t cap, lux_diag *d);

/* The same, handing [paint] sections to paint (NULL: refused). */
lux_status cfg_targets_read_paint(const char *path, const lux_venue *v, tgt_set *t,
                                  cfg_targets_result *res, char *buf, size_t cap,
                                  const cfg_paint_hook *paint, lux_diag *d);

/* The same on text already in memory. */
lux_status cfg_targets_parse(const char *text, const lux_venue *v, tgt_set *t,
                             cfg_targets_result *res, const cfg_paint_hook *paint,
                             lux_diag *d);

#endif
