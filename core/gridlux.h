/* The light of a look on the calculation grids (venue.h: G_direct, G_bounced) and the
 * figures a designer signs off. Photometric illuminance per point: one channel as is,
 * three channels by Rec. 709 luma (as measure does for caches). No allocation: callers
 * hand in the arrays. */
#ifndef LUX_GRIDLUX_H
#define LUX_GRIDLUX_H

#include <stdint.h>

#include "venue.h"

typedef struct gridlux_stats {
    uint32_t points;
    double em, emin, emax;     /* lux: mean, minimum, maximum over the points */
    double u0, ud;             /* Emin / Em and Emin / Emax (0 when the divisor is 0) */
} gridlux_stats;

/* Index of the grid named name, or -1. */
int gridlux_find(const lux_venue *v, const char *name);

/* Direct and bounced photometric illuminance (lux) of grid g's points for levels (size
 * v->nlum): ed[k], eb[k] for point g->first + k, k < g->npoints. */
void gridlux_light(const lux_venue *v, const lux_grid *g, const double *levels, double *ed,
                   double *eb);

/* Figures of e[0..n) (the total illuminance of each point). */
void gridlux_figures(const double *e, uint32_t n, gridlux_stats *st);

/* The two plan axes for up (0 x, 1 y, 2 z): ax[0], ax[1]. */
static inline void grid_plan_axes(unsigned up, unsigned ax[2])
{
    ax[0] = up == 0 ? 1u : 0u;
    ax[1] = up == 2 ? 1u : 2u;
}

#endif
