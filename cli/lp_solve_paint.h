/* Painting for luxpaint solve: [paint] sections in TARGETS.ini are relit through the
 * renderer's G-buffer (render/rpaint.h) and the engine's painter (core/engine.h
 * engine_paint), when this build has the renderer (every luxpaint build does). Memory:
 * the engine's painter block (engine_opts.painter: the grid, workspace, state and the
 * parsed sections) and, here, the G-buffer renderer and the rows of G-buffer the widest
 * stroke spans (the whole view for a painted PNG), one named block in the engine's arena
 * (LP_SOLVE_PAINT_BLOCK), sized from the header and the parser's scan of the targets file
 * (cfg_targets_scan) before anything is loaded. Views are painted up to ENGINE_RENDER_W x ENGINE_RENDER_H. */
#ifndef LUX_LP_SOLVE_PAINT_H
#define LUX_LP_SOLVE_PAINT_H

#include "../config/targets.h"
#include "../core/engine.h"

typedef struct solve_paint solve_paint; /* opaque; lives in the engine's arena */

/* Non-zero when this build can paint (render/ linked). */
int lp_solve_can_paint(void);

typedef struct lp_paint_scan {
    int sections;        /* [paint] sections */
    double max_radius;   /* widest stroke, pixels */
    int image;           /* some section paints a PNG */
} lp_paint_scan;

/* What the targets file will paint, to size the painter before start-up: the targets
 * parser's scan (cfg_targets_scan, [paint] sections only, no venue); the parse after
 * start-up checks everything and reports errors. Returns sc->sections. */
int lp_solve_targets_paint(const char *targets_path, lp_paint_scan *sc);

#define LP_SOLVE_PAINT_BLOCK "paint renderer"

/* The named block painting needs (for engine_opts.reserve), from the header and the scan. */
engine_resv lp_solve_paint_resv(const lpv_info *info, const lp_paint_scan *sc);

/* After engine_start with that reservation: open the renderer, build the grid, the
 * painter's state (current light: e->base when use_base, else dark) and the arrays the
 * targets parser keeps [paint] sections in: *list, to hand to cfg_targets_read_paint.
 * Prints errors; returns an exit status (0 ok). */
int lp_solve_paint_open(solve_paint **sp, lux_engine *e, const lp_paint_scan *sc,
                        int use_base, const char *targets_path, paint_list **list);

/* After the parse: the painter (core/engine.h engine_paint) relights the kept sections
 * and adds their caches to e->targets. Prints errors as FILE:LINE: ...; returns an exit
 * status (0 ok, also when sp is NULL or nothing was painted). */
int lp_solve_paint_run(solve_paint *sp, lux_engine *e, const char *targets_path);

void lp_solve_paint_close(solve_paint *sp);

#endif
