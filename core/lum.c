/* Luminaire photometry: a local frame (axis, c0, c90 = c0 x axis, right-handed with C
 * angles counter-clockwise seen from behind the luminaire, as LM-63 type C) and, per type,
 * the intensity distribution, its peak and its flux. The spot profile is a super-Gaussian
 * in the off-axis angle, exp(-a theta^p), fitted so that it is exactly 0.5 at beam/2 and
 * 0.1 at field/2; it is cut to 0 beyond field/2 (the field edge, as DESIGN.md says). */
#include "lum.h"

#include <math.h>
#include <string.h>

#include "vec3.h"
#include "photo.h"

#define DEG (LUX_PI / 180.0)
#define SPOT_STEPS 2048 /* Simpson intervals for the spot's flux integral */
#define UP_MIN_SIN 0.01      /* aim within 0.57 deg of up/down counts as facing up/down */
#define ACROSS_MIN_SIN 1e-3  /* across within 0.06 deg of the aim counts as parallel */

/* Normalise v in place; 0 when it is too short (or not finite) to have a direction. */
static int normalize3(double v[3])
{
    double n = unit3(v);
    return n > 1e-9 && isfinite(n);
}

/* The component of v orthogonal to the unit axis, normalised; 0 when v is zero or within
 * asin(min_sin) of the axis (no usable direction across it). */
static int orthogonal_part(const double v[3], const double axis[3], double min_sin,
                           double out[3])
{
    double len = sqrt(dot3(v, v)), d = dot3(v, axis);
    if (!(len > 0) || !isfinite(len))
        return 0;
    for (int k = 0; k < 3; k++)
        out[k] = v[k] - d * axis[k];
    return sqrt(dot3(out, out)) > min_sin * len && normalize3(out);
}

void lum_default_across(const double axis[3], uint32_t up, double c0[3])
{
    double u[3] = {0, 0, 0}, h[3];
    u[up < 3 ? up : 1] = 1.0;
    if (orthogonal_part(u, axis, UP_MIN_SIN, h)) {
        cross3(axis, h, c0); /* then c90 = c0 x axis = h: height runs up the panel */
        return;
    }
    /* Facing up or down: width along the model's x axis (y when x is the up axis). */
    double x[3] = {up == 0 ? 0.0 : 1.0, up == 0 ? 1.0 : 0.0, 0.0};
    if (!orthogonal_part(x, axis, ACROSS_MIN_SIN, c0)) {
        double z[3] = {0, 0, 1};
        orthogonal_part(z, axis, ACROSS_MIN_SIN, c0);
    }
}

/* The spot profile: 1 on the axis, 0.5 at the beam half-angle hb, 0.1 at the field
 * half-angle hf, 0 beyond hf; theta in radians. */
static double spot_shape(const lum_model *m, double theta)
{
    if (theta > m->spot_tf + 1e-9) /* the tolerance keeps exactly field/2 inside */
        return 0.0;
    return exp(-log(2.0) * pow(theta / m->spot_tb, m->spot_p));
}

/* Solid-angle integral of the spot shape (sr): flux = peak * this. */
static double spot_solid_angle(const lum_model *m)
{
    double hf = m->spot_tf, h = hf / SPOT_STEPS, s = 0.0;
    for (int i = 0; i <= SPOT_STEPS; i++) {
        double t = i * h;
        double w = (i == 0 || i == SPOT_STEPS) ? 1.0 : (i % 2 ? 4.0 : 2.0);
        s += w * spot_shape(m, t) * sin(t);
    }
    return 2.0 * LUX_PI * s * h / 3.0;
}

static int finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

lux_status lum_model_init_up(lum_model *m, lux_luminaire *l, const lux_ies *ies, uint32_t up)
{
    if (m == NULL || l == NULL)
        return LUX_EINVAL;
    memset(m, 0, sizeof *m);
    if (l->type > LUX_LUM_IES || !finite3(l->pos) || !finite3(l->aim) ||
        !finite3(l->across) || !isfinite(l->peak_cd) || !isfinite(l->flux_lm) ||
        l->peak_cd < 0 || l->flux_lm < 0)
        return LUX_EINVAL;
    m->type = (lux_lum_type)l->type;
    double across[3];
    for (int k = 0; k < 3; k++) {
        m->pos[k] = l->pos[k];
        m->axis[k] = l->aim[k];
        across[k] = l->across[k];
    }
    if (!normalize3(m->axis))
        return LUX_EINVAL;
    if (!orthogonal_part(across, m->axis, ACROSS_MIN_SIN, m->c0))
        lum_default_across(m->axis, up, m->c0);
    cross3(m->c0, m->axis, m->c90);

    double peak = l->peak_cd, flux = l->flux_lm;
    switch (m->type) {
    case LUX_LUM_ISOTROPIC:
        if (peak <= 0)
            peak = flux / (4.0 * LUX_PI);
        flux = 4.0 * LUX_PI * peak;
        break;
    case LUX_LUM_LAMBERTIAN:
        if (peak <= 0)
            peak = flux / LUX_PI;
        flux = LUX_PI * peak;
        break;
    case LUX_LUM_SPOT: {
        double beam = l->beam_deg, field = l->field_deg > 0 ? l->field_deg : 1.5 * beam;
        if (!isfinite(beam) || !isfinite(field) || !(beam > 0) || !(field > beam) ||
            field > 360.0)
            return LUX_EINVAL;
        m->spot_tb = 0.5 * beam * DEG;
        m->spot_tf = 0.5 * field * DEG;
        m->spot_p = log(log(10.0) / log(2.0)) / log(m->spot_tf / m->spot_tb);
        m->beam_cos = cos(m->spot_tb);
        m->field_cos = cos(m->spot_tf);
        double sr = spot_solid_angle(m);
        if (peak <= 0)
            peak = flux / sr;
        flux = peak * sr;
        l->field_deg = (float)field;
        break;
    }
    case LUX_LUM_AREA: {
        double w = l->size[0], h = l->size[1];
        if (!isfinite(w) || !isfinite(h) || !(w > 0) || !(h > 0))
            return LUX_EINVAL;
        m->width = w;
        m->height = h;
        /* peak_cd carries the far-field peak L*A; flux = pi L A */
        m->luminance = peak > 0 ? peak / (w * h) : flux / (LUX_PI * w * h);
        peak = m->luminance * w * h;
        flux = LUX_PI * peak;
        break;
    }
    case LUX_LUM_IES:
        if (ies == NULL || ies->cd == NULL || ies->nv < 2 || ies->nh < 1)
            return LUX_EINVAL;
        m->ies = ies;
        peak = ies_peak(ies);
        flux = ies_flux(ies);
        break;
    }
    if (!(peak > 0) || !isfinite(peak) || !isfinite(flux))
        return LUX_EINVAL;
    m->intensity = peak;
    l->peak_cd = (float)peak;
    l->flux_lm = (float)flux;
    for (int k = 0; k < 3; k++) {
        l->aim[k] = (float)m->axis[k];
        l->across[k] = (float)m->c0[k];
    }
    return LUX_OK;
}

lux_status lum_model_init(lum_model *m, lux_luminaire *l, const lux_ies *ies)
{
    return lum_model_init_up(m, l, ies, 1);
}

double lum_intensity(const lum_model *m, const double dir[3])
{
    double c = dot3(dir, m->axis);
    switch (m->type) {
    case LUX_LUM_ISOTROPIC:
        return m->intensity;
    case LUX_LUM_LAMBERTIAN:
        return c > 0 ? m->intensity * c : 0.0;
    case LUX_LUM_SPOT:
        if (c < m->field_cos - 1e-12)
            return 0.0;
        return m->intensity * spot_shape(m, acos(c > 1.0 ? 1.0 : c));
    case LUX_LUM_AREA:
        return c > 0 ? m->luminance * m->width * m->height * c : 0.0;
    case LUX_LUM_IES: {
        double gamma = acos(c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c)) / DEG;
        double cang = atan2(dot3(dir, m->c90), dot3(dir, m->c0)) / DEG;
        return ies_candela(m->ies, gamma, cang);
    }
    }
    return 0.0;
}

#define AREA_MAX_SIDE 256

int lum_sample_count(const lum_model *m, int requested)
{
    if (m->type != LUX_LUM_AREA)
        return 1;
    int s = (int)lround(sqrt(requested > 1 ? (double)requested : 1.0));
    if (s < 1)
        s = 1;
    if (s > AREA_MAX_SIDE)
        s = AREA_MAX_SIDE;
    return s * s;
}

void lum_sample(const lum_model *m, int k, int count, const double p[3], const double n[3],
                double from[3], double *lux)
{
    *lux = 0.0;
    if (m->type != LUX_LUM_AREA) {
        double d[3];
        for (int i = 0; i < 3; i++) {
            from[i] = m->pos[i];
            d[i] = p[i] - m->pos[i];
        }
        double r2 = dot3(d, d);
        if (!(r2 > 1e-12))
            return;
        double r = sqrt(r2), cr = -dot3(d, n) / r;
        if (cr <= 0)
            return;
        for (int i = 0; i < 3; i++)
            d[i] /= r;
        *lux = lum_intensity(m, d) * cr / r2;
        return;
    }
    /* Area: a grid of nu x nv strata (square when count came from lum_sample_count),
     * one sample at each stratum's centre, each carrying A / count. */
    if (count < 1)
        count = 1;
    if (k < 0 || k >= count) {
        for (int i = 0; i < 3; i++)
            from[i] = m->pos[i];
        return;
    }
    int nu = (int)lround(sqrt((double)count)), nvv;
    if (nu * nu == count) {
        nvv = nu;
    } else {
        nu = count;
        nvv = 1;
    }
    double u = ((double)(k % nu) + 0.5) / nu - 0.5, v = ((double)(k / nu) + 0.5) / nvv - 0.5;
    double d[3];
    for (int i = 0; i < 3; i++) {
        from[i] = m->pos[i] + u * m->width * m->c0[i] + v * m->height * m->c90[i];
        d[i] = p[i] - from[i];
    }
    double r2 = dot3(d, d);
    if (!(r2 > 1e-12))
        return;
    double r = sqrt(r2), cs = dot3(d, m->axis) / r, cr = -dot3(d, n) / r;
    if (cs <= 0 || cr <= 0)
        return;
    double dA = m->width * m->height / count;
    *lux = m->luminance * cs * cr * dA / r2;
}
