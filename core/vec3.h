/* Small 3-vector helpers (double), shared by the camera, luminaire and candidate code. */
#ifndef LUX_VEC3_H
#define LUX_VEC3_H

#include <math.h>

static inline double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void cross3(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* Scale v to unit length when its length is positive and finite; returns that length
 * (0, or not finite, when v has no direction; v is then left as it was). */
static inline double unit3(double v[3])
{
    double l = sqrt(dot3(v, v));
    if (l > 0 && isfinite(l))
        for (int k = 0; k < 3; k++)
            v[k] /= l;
    return l;
}

#endif
