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

void looks_error_map(const lux_venue *v, const float *E, const double *b, const double *w,
                     float *err, float *imp)
{
    static const double luma[3] = {LUX_LUMA_R, LUX_LUMA_G, LUX_LUMA_B};
    uint32_t n = v->ncaches;
    for (uint32_t c = 0; c < n; c++) {
        double e = 0, rho = lux_luma_f(v->caches[c].rho);
        for (uint32_t k = 0; k < v->nchannels; k++) {
            size_t row = (size_t)k * n + c;
            double miss = w[row] * ((double)E[row] - b[row]);
            e += (v->nchannels == 3 ? luma[k] : 1.0) * miss;
        }
        err[c] = (float)(e < 0 ? -e : e) * (float)(rho / LUX_PI);
        imp[c] = (float)w[c];
    }
}
