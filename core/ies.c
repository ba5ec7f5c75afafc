/* IES LM-63 photometry: evaluation of a parsed type C table (symmetry expansion, bilinear
 * interpolation, peak, zonal-constant flux) and the parser. Invariants of a parsed table:
 * 2 <= nv, 1 <= nh, angles strictly increasing, gamma in [0, 180], and the C range is one
 * of: one plane at 0, 0-90, 0-180, 90-270, 0-360, or 0-x with 180 < x < 360 (wrapping
 * linearly back to plane 0 at 360); cd[] holds nv*nh finite values >= 0, scaled. */
#include "ies.h"

#include <math.h>

#define PI 3.14159265358979323846

/* Index i with a[i] <= x <= a[i+1] (n >= 2, a increasing, a[0] <= x <= a[n-1]). */
static int bracket(const double *a, int n, double x)
{
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (a[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* Intensity along the tabulated gamma at plane ih. */
static double along_gamma(const lux_ies *ies, int ih, double gamma)
{
    const double *row = ies->cd + (size_t)ih * (size_t)ies->nv;
    int i = bracket(ies->v, ies->nv, gamma);
    double t = (gamma - ies->v[i]) / (ies->v[i + 1] - ies->v[i]);
    return row[i] + t * (row[i + 1] - row[i]);
}

/* Map any C angle into the tabulated range by the table's symmetry; returns it in
 * [h[0], h[nh-1]] or, for a 0-x table, possibly in (x, 360) (the wrapping segment). */
static double fold_c(const lux_ies *ies, double c)
{
    c = fmod(c, 360.0);
    if (c < 0.0)
        c += 360.0;
    double first = ies->h[0], last = ies->h[ies->nh - 1];
    if (ies->nh == 1)
        return first;
    if (first == 90.0) { /* 90-270: mirror about the 90-270 plane, C -> 180 - C */
        if (c < 90.0)
            c = 180.0 - c;
        else if (c > 270.0)
            c = 540.0 - c;
        return c;
    }
    if (last == 90.0) { /* quadrant */
        if (c > 270.0)
            c = 360.0 - c;
        else if (c > 180.0)
            c = c - 180.0;
        else if (c > 90.0)
            c = 180.0 - c;
        return c;
    }
    if (last == 180.0) /* bilateral about the 0-180 plane */
        return c > 180.0 ? 360.0 - c : c;
    return c; /* 0-360, or 0-x with wrap */
}

double ies_candela(const lux_ies *ies, double gamma_deg, double c_deg)
{
    if (ies == NULL || ies->nv < 2 || ies->nh < 1 || ies->cd == NULL)
        return 0.0;
    if (!(gamma_deg >= ies->v[0] && gamma_deg <= ies->v[ies->nv - 1]) || !isfinite(c_deg))
        return 0.0;
    if (ies->nh == 1)
        return along_gamma(ies, 0, gamma_deg);
    double c = fold_c(ies, c_deg);
    int nh = ies->nh;
    double last = ies->h[nh - 1];
    if (c > last) { /* 0-x table: between plane x and plane 0 (= 360) */
        double t = (c - last) / (360.0 - last);
        double a = along_gamma(ies, nh - 1, gamma_deg), b = along_gamma(ies, 0, gamma_deg);
        return a + t * (b - a);
    }
    if (c < ies->h[0])
        c = ies->h[0];
    int j = bracket(ies->h, nh, c);
    double t = (c - ies->h[j]) / (ies->h[j + 1] - ies->h[j]);
    double a = along_gamma(ies, j, gamma_deg), b = along_gamma(ies, j + 1, gamma_deg);
    return a + t * (b - a);
}

double ies_peak(const lux_ies *ies)
{
    double peak = 0.0;
    size_t n = (size_t)ies->nv * (size_t)ies->nh;
    for (size_t i = 0; i < n; i++)
        if (ies->cd[i] > peak)
            peak = ies->cd[i];
    return peak;
}

/* Integral over the whole circle of C of the intensity at gamma row iv (cd rad), by the
 * trapezoid rule over the tabulated planes and the symmetry's multiple. */
static double ring(const lux_ies *ies, int iv)
{
    int nv = ies->nv, nh = ies->nh;
    const double *cd = ies->cd;
    if (nh == 1)
        return 2.0 * PI * cd[iv];
    double s = 0.0;
    for (int j = 0; j + 1 < nh; j++)
        s += 0.5 * (cd[(size_t)j * (size_t)nv + (size_t)iv] +
                    cd[(size_t)(j + 1) * (size_t)nv + (size_t)iv]) *
             (ies->h[j + 1] - ies->h[j]);
    double first = ies->h[0], last = ies->h[nh - 1];
    if (first == 90.0 || last == 180.0)
        s *= 2.0;
    else if (last == 90.0)
        s *= 4.0;
    else if (last < 360.0) /* 0-x: the wrapping segment back to plane 0 */
        s += 0.5 * (cd[(size_t)(nh - 1) * (size_t)nv + (size_t)iv] + cd[iv]) * (360.0 - last);
    return s * PI / 180.0;
}

double ies_flux(const lux_ies *ies)
{
    double flux = 0.0, prev = ring(ies, 0);
    for (int i = 0; i + 1 < ies->nv; i++) {
        double next = ring(ies, i + 1);
        double zone = cos(ies->v[i] * PI / 180.0) - cos(ies->v[i + 1] * PI / 180.0);
        flux += zone * 0.5 * (prev + next);
        prev = next;
    }
    return flux;
}
