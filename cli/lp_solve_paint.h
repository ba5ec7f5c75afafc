/* Painting for luxpaint solve: [paint] sections in TARGETS.ini are relit through the
 * renderer's G-buffer (render/rpaint.h) and core/paint's stroke relighting, when this
 * build has the renderer. Memory: the renderer's workspace is the engine's render_ws;
 * the G-buffers, painter workspace, cache grid and painter state are one reservation in
 * the engine's arena (engine_opts.extra), sized from the header before loading. */
#ifndef LUX_LP_SOLVE_PAINT_H
#define LUX_LP_SOLVE_PAINT_H

#include "../config/targets.h"
#include "../core/engine.h"

typedef struct solve_paint solve_paint; /* opaque; lives in static storage */

/* Non-zero when this build can paint (render/ linked). */
int lp_solve_can_paint(void);

/* Does the targets file hold a [paint] section? (a plain scan before start-up) */
int lp_solve_targets_paint(const char *targets_path);

/* engine_opts.extra for painting (u unused). */
uint64_t lp_solve_paint_bytes(const lpv_info *info, void *u);

/* After engine_start with that reservation: open the renderer, build the grid and the
 * painter's state (current light: e->base when use_base, else dark). *hook gets the
 * cfg_paint_hook to hand to cfg_targets_read_paint. Prints errors; returns an exit
 * status (0 ok). */
int lp_solve_paint_open(solve_paint **sp, lux_engine *e, int use_base,
                        const char *targets_path, cfg_paint_hook *hook);

void lp_solve_paint_close(solve_paint *sp);

#endif
