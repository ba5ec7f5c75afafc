/* Dimmer laws: see dimmer.h. The tables give light output at evenly spaced control knots;
 * the forward law (output -> control) inverts the piecewise-linear table segment by
 * segment, which is exact because each segment is strictly increasing. */
#include "dimmer.h"

#include <math.h>
#include <string.h>

/* Analogue-style S law: slow at both ends, fast in the middle (symmetric about 50 %). */
static const double scurve_tab[DIMMER_TABLE_KNOTS] = {
    0.0, 0.015, 0.05, 0.12, 0.25, 0.50, 0.75, 0.88, 0.95, 0.985, 1.0};

/* "Inverse square" law: output rises fast at low control (output ~ sqrt(control)),
 * tabulated at the knots as sqrt(k/10) to 4 decimals, the way consoles print it. */
static const double invsq_tab[DIMMER_TABLE_KNOTS] = {
    0.0, 0.3162, 0.4472, 0.5477, 0.6325, 0.7071, 0.7746, 0.8367, 0.8944, 0.9487, 1.0};

static const char *const names[DIMMER_NCURVES] = {"linear", "square", "scurve", "invsquare"};

static double clamp01(double x)
{
    if (!(x > 0.0)) /* also NaN */
        return 0.0;
    return x < 1.0 ? x : 1.0;
}

const double *dimmer_table(uint32_t curve)
{
    switch (curve) {
    case LUX_CURVE_SCURVE: return scurve_tab;
    case LUX_CURVE_INVSQUARE: return invsq_tab;
    default: return NULL;
    }
}

/* Output at control c from a table: linear between knots. */
static double table_output(const double *t, double c)
{
    double x = c * (DIMMER_TABLE_KNOTS - 1);
    int k = (int)floor(x);
    if (k >= DIMMER_TABLE_KNOTS - 1)
        return t[DIMMER_TABLE_KNOTS - 1];
    double f = x - (double)k;
    return t[k] + f * (t[k + 1] - t[k]);
}

/* Control for output o from a table: find the segment holding o, invert it linearly. */
static double table_control(const double *t, double o)
{
    int k = 0;
    while (k < DIMMER_TABLE_KNOTS - 2 && o > t[k + 1])
        k++;
    double f = (o - t[k]) / (t[k + 1] - t[k]);
    return ((double)k + f) / (DIMMER_TABLE_KNOTS - 1);
}

double dimmer_control(uint32_t curve, double out)
{
    double o = clamp01(out);
    const double *t = dimmer_table(curve);
    if (t != NULL)
        return clamp01(table_control(t, o));
    if (curve == LUX_CURVE_SQUARE)
        return sqrt(o);
    return o;
}

double dimmer_output(uint32_t curve, double c)
{
    double x = clamp01(c);
    const double *t = dimmer_table(curve);
    if (t != NULL)
        return clamp01(table_output(t, x));
    if (curve == LUX_CURVE_SQUARE)
        return x * x;
    return x;
}

uint16_t dimmer_register(uint32_t curve, uint32_t scale, double out)
{
    /* A decimal level such as 0.12345 is not exact in binary: 0.12345 * 10000 comes out
     * as 1234.4999999999998. Within 1e-9 of a half counts as the half, so half up means
     * what the designer wrote. */
    double v = floor(dimmer_control(curve, out) * (double)scale + 0.5 + 1e-9);
    if (v > (double)scale)
        v = (double)scale;
    if (v > 65535.0)
        v = 65535.0;
    return (uint16_t)v;
}

lux_status dimmer_curve_parse(const char *name, uint32_t *curve)
{
    for (uint32_t i = 0; i < DIMMER_NCURVES; i++) {
        if (strcmp(name, names[i]) == 0) {
            *curve = i;
            return LUX_OK;
        }
    }
    return LUX_EINVAL;
}

const char *dimmer_curve_name(uint32_t curve)
{
    return curve < DIMMER_NCURVES ? names[curve] : "?";
}
