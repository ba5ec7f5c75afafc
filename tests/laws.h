/* Test truth for dimmer laws, written afresh from their definitions: the forward law
 * (control fraction -> light output) and the register value found by brute-force search,
 * so tests never reuse the inversion they check (core/dimmer.c). */
#ifndef LUX_TEST_LAWS_H
#define LUX_TEST_LAWS_H

#include "../core/venue.h"

static const double S_KNOTS[11] = {0, .015, .05, .12, .25, .5, .75, .88, .95, .985, 1};
static const double INV_KNOTS[11] = {0, .3162, .4472, .5477, .6325, .7071,
                                     .7746, .8367, .8944, .9487, 1};

static inline double law_out(unsigned curve, double c)
{
    if (c <= 0)
        return 0;
    if (c >= 1)
        return 1;
    if (curve == LUX_CURVE_LINEAR)
        return c;
    if (curve == LUX_CURVE_SQUARE)
        return c * c;
    const double *t = curve == LUX_CURVE_SCURVE ? S_KNOTS : INV_KNOTS;
    int k = (int)(c * 10);
    double f = c * 10 - k;
    return t[k] + f * (t[k + 1] - t[k]);
}

/* Round half up of control * scale, by search: the largest register r whose lower half-way
 * point (r - 1/2) / scale gives no more light than out (bisection on a monotonic law). */
static inline long brute_register(unsigned curve, unsigned scale, double out)
{
    long lo = 0, hi = (long)scale; /* invariant: lo satisfies (or is 0), hi+1 does not */
    if (law_out(curve, ((double)hi - 0.5) / scale) <= out)
        return hi;
    while (hi - lo > 1) {
        long mid = (lo + hi) / 2;
        if (law_out(curve, ((double)mid - 0.5) / scale) <= out)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

#endif
