/* The plan-view PNG of luxpaint plan: the venue seen from straight above through the
 * preview renderer (render/rnd.h), lit by the look, with everything wholly above a cut
 * height left out (an architectural plan cut just under the lowest fixture used, so the
 * ceiling does not hide the room). Markers sit where the fixtures hang in plan (projected
 * at the cut height, so heights add no parallax). Unused candidate positions are small
 * grey dots; each
 * used fixture a disc coloured by its level, labelled with its row number in the plan
 * (1 = the first CSV row). Memory: one block sized before the venue's arrays are used. */
#ifndef LUX_LP_PLAN_PNG_H
#define LUX_LP_PLAN_PNG_H

#include <stddef.h>
#include <stdint.h>

#include "../core/venue.h"
#include "../core/limits.h"

/* Bytes the plan view needs for a venue of these counts (the .lpv header's): renderer
 * workspace, the look's light and the cut geometry. */
size_t lp_plan_png_bytes(uint32_t nchannels, uint32_t ncaches, uint32_t ntris);

/* Render and write path (atomically). order (size used) lists the used fixtures in plan
 * order. mem (size bytes) from lp_plan_png_bytes. Prints `png_width`, `png_height` and one
 * `marker ROW NAME PX PY` line per used fixture; errors on stderr. Returns an exit
 * status. */
int lp_plan_png(const lux_venue *v, const double *levels, const uint32_t *order,
                uint32_t used, const char *path, void *mem, size_t bytes);

#endif
