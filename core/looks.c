/* The light of a look; see looks.h. */
#include "looks.h"

#include "parts.h"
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

lux_status looks_at(const lux_venue *v, const interp_grid *g, const float *E, float *vals,
                    const float x[3], const float nrm[3], const double Ed[3], looks_point *out,
                    lux_diag *d)
{
    uint32_t nc = v->ncaches, ch = v->nchannels;
    /* per cache: E of each channel, then reflectance of each channel */
    for (uint32_t i = 0; i < nc; i++) {
        float *o = vals + (size_t)i * 2 * ch;
        for (uint32_t c = 0; c < ch; c++) {
            o[c] = E[(size_t)c * nc + i];
            o[ch + c] = ch == 3 ? v->caches[i].rho[c] : (float)lux_luma_f(v->caches[i].rho);
        }
    }
    if (!interp_covered(g, x))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "point %g,%g,%g is farther than one "
                            "cache radius from every cache", (double)x[0], (double)x[1],
                            (double)x[2]);
    double in[6] = {0};
    /* the surface under the point, lit from the side the normal names (interp.h's rule) */
    uint32_t tri = interp_tri_at(v, x, nrm, NULL);
    double ws = interp_at_on(g, tri == UINT32_MAX ? UINT32_MAX : parts_tri_key(v, tri), x, nrm,
                             vals, (int)(2 * ch), (int)(2 * ch), in);
    if (!(ws > 0))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "no cache near %g,%g,%g faces the normal "
                            "%g,%g,%g", (double)x[0], (double)x[1], (double)x[2],
                            (double)nrm[0], (double)nrm[1], (double)nrm[2]);
    static const double luma[3] = {LUX_LUMA_R, LUX_LUMA_G, LUX_LUMA_B};
    *out = (looks_point){0};
    if (ch == 3) {
        for (int c = 0; c < 3; c++) {
            out->rgb[c] = in[c] + Ed[c];
            out->illuminance += luma[c] * out->rgb[c];
            out->bounced += luma[c] * in[c];
            out->direct += luma[c] * Ed[c];
            out->luminance += luma[c] * in[3 + c] * out->rgb[c] / LUX_PI;
        }
    } else {
        out->rgb[0] = in[0] + Ed[0];
        out->illuminance = out->rgb[0];
        out->bounced = in[0];
        out->direct = Ed[0];
        out->luminance = in[1] * out->rgb[0] / LUX_PI;
    }
    return LUX_OK;
}
