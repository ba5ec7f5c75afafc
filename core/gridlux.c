/* Grid light and figures: see gridlux.h. */
#include "gridlux.h"
#include "photo.h"

#include <string.h>

int gridlux_find(const lux_venue *v, const char *name)
{
    for (uint32_t k = 0; k < v->ngrids; k++)
        if (strcmp(v->grids[k].name, name) == 0)
            return (int)k;
    return -1;
}

void gridlux_light(const lux_venue *v, const lux_grid *g, const double *levels, double *ed,
                   double *eb)
{
    static const double luma[3] = {LUX_LUMA_R, LUX_LUMA_G, LUX_LUMA_B};
    const uint32_t nch = v->nchannels, np = v->ngpoints;
    const size_t mg = (size_t)nch * np;
    for (uint32_t k = 0; k < g->npoints; k++)
        ed[k] = eb[k] = 0;
    for (uint32_t j = 0; j < v->nlum; j++) {
        const double lv = levels[j];
        if (lv == 0)
            continue;
        for (uint32_t c = 0; c < nch; c++) {
            const double w = nch == 1 ? lv : lv * luma[c];
            const float *gd = &v->G_direct[j * mg + (size_t)c * np + g->first];
            const float *gb = &v->G_bounced[j * mg + (size_t)c * np + g->first];
            for (uint32_t k = 0; k < g->npoints; k++) {
                ed[k] += w * gd[k];
                eb[k] += w * gb[k];
            }
        }
    }
}

void gridlux_figures(const double *e, uint32_t n, gridlux_stats *st)
{
    memset(st, 0, sizeof *st);
    st->points = n;
    if (n == 0)
        return;
    double sum = 0, lo = e[0], hi = e[0];
    for (uint32_t k = 0; k < n; k++) {
        sum += e[k];
        if (e[k] < lo)
            lo = e[k];
        if (e[k] > hi)
            hi = e[k];
    }
    st->em = sum / n;
    st->emin = lo;
    st->emax = hi;
    st->u0 = st->em > 0 ? lo / st->em : 0;
    st->ud = hi > 0 ? lo / hi : 0;
}
