/* The light of a look; see looks.h. */
#include "looks.h"

#include "photo.h"
#include "sop.h"

void looks_light(const lux_venue *v, const double *levels, float *E)
{
    sop_light_f(v, SOP_ALL, levels, E);
}

void looks_light_bounced(const lux_venue *v, const double *levels, float *E)
{
    size_t m = (size_t)v->nchannels * v->ncaches;
    sop_light_f(v, looks_has_split(v) ? SOP_BOUNCED : SOP_ALL, levels, E);
    for (size_t i = 0; i < m; i++)
        E[i] = E[i] > 0 ? E[i] : 0.0f;
}

int looks_has_split(const lux_venue *v)
{
    return v->s_form == LUX_S_LOWRANK || v->S_direct != NULL;
}

void looks_photometric(const lux_venue *v, const float *E, float *Ey)
{
    uint32_t n = v->ncaches;
    for (uint32_t i = 0; i < n; i++)
        Ey[i] = v->nchannels == 3 ? (float)(LUX_LUMA_R * E[i] + LUX_LUMA_G * E[n + i] +
                                            LUX_LUMA_B * E[2 * (size_t)n + i])
                                  : E[i];
}
