/* render --mode isolux: after the renderer has put the per-pixel illuminance in r->lum,
 * paint the false colour, iso-lines, the venue's grid points and the legend into r->rgb
 * (render/isolux.h). */
#ifndef LUX_LP_ISOLUX_H
#define LUX_LP_ISOLUX_H

#include <stdio.h>

#include "../render/isolux.h"
#include "../render/rnd.h"

/* gbuf: 2 * (v->ngpoints + 1) doubles of scratch. Prints the scale's key lines on info
 * (NULL: silent). */
void lp_isolux_paint(rnd_ctx *r, const view_cam *cam, const lux_venue *v,
                     const double *levels, double *gbuf, FILE *info);

#endif
