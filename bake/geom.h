/* Small geometry shared by placement and transfer: a triangle's unit normal and area, an
 * orthonormal frame around a normal, and cosine-distributed directions in it. */
#ifndef LUX_GEOM_H
#define LUX_GEOM_H

#include <math.h>
#include <stdint.h>

#include "../core/vec3.h"

/* Unit normal (right-handed winding) of triangle a, b, c into n; returns its area. A
 * degenerate triangle gives n = 0 and area 0. */
static inline double geom_tri_normal(const float *a, const float *b, const float *c,
                                     double n[3])
{
    double e1[3], e2[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = (double)b[k] - a[k];
        e2[k] = (double)c[k] - a[k];
    }
    cross3(e1, e2, n);
    double len = unit3(n);
    if (!(len > 0 && isfinite(len)))
        n[0] = n[1] = n[2] = 0, len = 0;
    return 0.5 * len;
}

/* Orthonormal t, b with t x b = n for unit n (Duff et al. 2017, no branches on axes). */
static inline void geom_basis(const double n[3], double t[3], double b[3])
{
    double s = n[2] >= 0 ? 1.0 : -1.0;
    double a = -1.0 / (s + n[2]), bb = n[0] * n[1] * a;
    t[0] = 1 + s * n[0] * n[0] * a; t[1] = s * bb; t[2] = -s * n[0];
    b[0] = bb; b[1] = s + n[1] * n[1] * a; b[2] = -n[1];
}

/* The cosine-distributed direction for (u1, u2) in [0,1)^2 around n with frame t, b. */
static inline void geom_cosine_dir(const double n[3], const double t[3], const double b[3],
                                   double u1, double u2, float dir[3])
{
    double r = sqrt(u1), ph = 6.283185307179586 * u2, z = sqrt(1 - u1);
    double x = r * cos(ph), y = r * sin(ph);
    for (int k = 0; k < 3; k++)
        dir[k] = (float)(x * t[k] + y * b[k] + z * n[k]);
}

#endif
