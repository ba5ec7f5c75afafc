/* Cache interpolation with the thesis' weights, and the uniform grid that finds the caches
 * able to reach a point. The squashed distance is never shorter than the Euclidean one, so
 * a cache reaches x only if |x - c| < r_c <= cell: the 3x3x3 cells around x hold them all.
 * Grid invariants: items[start[k] .. start[k+1]) are the caches of cell k (x fastest). */
#include "interp.h"

#include <math.h>
#include <stdint.h>

#include "photo.h"

double interp_weight(const lux_cache *c, const float x[3], const float nx[3])
{
    double nd = (double)c->n[0] * nx[0] + (double)c->n[1] * nx[1] + (double)c->n[2] * nx[2];
    if (!(nd > 0.0) || !(c->r > 0.0f))
        return 0.0;
    double d[3], dn = 0.0;
    for (int k = 0; k < 3; k++) {
        d[k] = (double)x[k] - (double)c->p[k];
        dn += d[k] * (double)c->n[k];
    }
    double s2 = 0.0;
    for (int k = 0; k < 3; k++) {
        double v = d[k] + INTERP_SIGMA * dn * (double)c->n[k];
        s2 += v * v;
    }
    double t = sqrt(s2) / (double)c->r;
    if (!(t < 1.0))
        return 0.0;
    double kern = (2.0 * t - 3.0) * t * t + 1.0;
    return kern * nd * nd;
}

double interp_weight_on(const lux_cache *c, uint32_t ckey, uint32_t key, const float x[3],
                        const float nx[3])
{
    return ckey == key ? interp_weight(c, x, nx) : 0.0;
}

void interp_reach_frame(const float n[3], double t1[3], double t2[3])
{
    double a[3] = {fabs(n[0]) < 0.9f ? 1.0 : 0.0, fabs(n[0]) < 0.9f ? 0.0 : 1.0, 0.0};
    t1[0] = (double)n[1] * a[2] - (double)n[2] * a[1];
    t1[1] = (double)n[2] * a[0] - (double)n[0] * a[2];
    t1[2] = (double)n[0] * a[1] - (double)n[1] * a[0];
    double l = sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
    for (int k = 0; k < 3; k++)
        t1[k] = l > 0.0 ? t1[k] / l : 0.0;
    t2[0] = (double)n[1] * t1[2] - (double)n[2] * t1[1];
    t2[1] = (double)n[2] * t1[0] - (double)n[0] * t1[2];
    t2[2] = (double)n[0] * t1[1] - (double)n[1] * t1[0];
}

uint8_t interp_reach_code(double t, double r)
{
    if (!(t < r) || !(r > 0.0))
        return (uint8_t)LUX_REACH_CLEAR;
    double b = floor((t > 0.0 ? t : 0.0) / r * 255.0);
    return (uint8_t)(b > 254.0 ? 254.0 : b);
}

/* 1 / reach of code b for radius r (0: clear). */
static double inv_reach(uint8_t b, double r)
{
    return b == LUX_REACH_CLEAR ? 0.0 : 255.0 / (((double)b + 0.5) * r);
}

/* cos and sin of the reach directions' angles, 2 pi k / 12, k = 0..12 */
static const double REACH_COS[LUX_REACH_DIRS + 1] = {
    1, 0.86602540378443865, 0.5, 0, -0.5, -0.86602540378443865, -1, -0.86602540378443865,
    -0.5, 0, 0.5, 0.86602540378443865, 1};
static const double REACH_SIN[LUX_REACH_DIRS + 1] = {
    0, 0.5, 0.86602540378443865, 1, 0.86602540378443865, 0.5, 0, -0.5,
    -0.86602540378443865, -1, -0.86602540378443865, -0.5, 0};
_Static_assert(LUX_REACH_DIRS == 12, "REACH_COS / REACH_SIN hold 12 directions");

/* rho <= (al + be) max(1/reach), and al + be <= |q| / cos(15 deg) <= |x - c| / cos(15
 * deg) for q between two directions 30 degrees apart: rho <= 1 within the shortest reach
 * times cos(15 deg). */
double interp_reach_safe(const lux_cache *c, const uint8_t *reach)
{
    uint8_t bmin = (uint8_t)LUX_REACH_CLEAR;
    for (int k = 0; reach != NULL && k < LUX_REACH_DIRS; k++)
        bmin = reach[k] < bmin ? reach[k] : bmin;
    if (bmin == LUX_REACH_CLEAR)
        return INFINITY;
    return 0.96592582628906829 / inv_reach(bmin, (double)c->r);
}

void interp_reach_dir(const double t1[3], const double t2[3], int k, double dir[3])
{
    for (int q = 0; q < 3; q++)
        dir[q] = REACH_COS[k] * t1[q] + REACH_SIN[k] * t2[q];
}

double interp_reach(const lux_cache *c, const uint8_t *reach, const float x[3])
{
    if (reach == NULL)
        return 1.0;
    /* Fast paths: nothing in reach (most caches), or x nearer than every hit */
    double safe = interp_reach_safe(c, reach), r = (double)c->r, d2 = 0.0;
    if (safe == INFINITY)
        return 1.0;
    for (int k = 0; k < 3; k++)
        d2 += ((double)x[k] - (double)c->p[k]) * ((double)x[k] - (double)c->p[k]);
    if (d2 <= safe * safe)
        return 1.0;
    double t1[3], t2[3], a = 0.0, b = 0.0;
    interp_reach_frame(c->n, t1, t2);
    for (int k = 0; k < 3; k++) {
        double d = (double)x[k] - (double)c->p[k];
        a += d * t1[k];
        b += d * t2[k];
    }
    double len = sqrt(a * a + b * b);
    if (!(len > 1e-9 * r))
        return 1.0;
    const double step = 2.0 * LUX_PI / LUX_REACH_DIRS;
    double th = atan2(b, a);
    if (th < 0.0)
        th += 2.0 * LUX_PI;
    int k0 = (int)(th / step);
    k0 = k0 < 0 ? 0 : k0 >= LUX_REACH_DIRS ? LUX_REACH_DIRS - 1 : k0;
    int k1 = (k0 + 1) % LUX_REACH_DIRS;
    /* (a, b) = al u0 + be u1, u_k the unit direction at angle k step */
    double c0 = REACH_COS[k0], s0 = REACH_SIN[k0], c1 = REACH_COS[k0 + 1],
           s1 = REACH_SIN[k0 + 1], den = REACH_SIN[1];
    double al = (a * s1 - b * c1) / den, be = (b * c0 - a * s0) / den;
    al = al > 0.0 ? al : 0.0;
    be = be > 0.0 ? be : 0.0;
    double rho = al * inv_reach(reach[k0], r) + be * inv_reach(reach[k1], r);
    if (!(rho > 1.0))
        return 1.0;
    double e = len * (1.0 - 1.0 / rho) / (INTERP_REACH_SOFT * r);
    double g = e >= 1.0 ? 0.0 : 1.0 - (3.0 - 2.0 * e) * e * e;
    return INTERP_REACH_FLOOR + (1.0 - INTERP_REACH_FLOOR) * g;
}

double interp_weight_reach(const lux_cache *c, const uint8_t *reach, uint32_t ckey,
                           uint32_t key, const float x[3], const float nx[3])
{
    if (key != UINT32_MAX && ckey != key)
        return 0.0;
    double w = interp_weight(c, x, nx);
    return w > 0.0 ? w * interp_reach(c, reach, x) : 0.0;
}

/* Grid layout shared by interp_grid_bytes and interp_grid_build. */
typedef struct grid_layout {
    float lo[3];
    float cell;
    uint32_t dim[3];
    size_t ncells;
} grid_layout;

static lux_status layout(const lux_cache *caches, uint32_t n, grid_layout *L)
{
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, rmax = 0.0;
    for (uint32_t i = 0; i < n; i++) {
        const lux_cache *c = &caches[i];
        if (!isfinite(c->r) || !(c->r > 0.0f))
            return LUX_EINVAL;
        for (int k = 0; k < 3; k++) {
            double p = c->p[k];
            if (!isfinite(p))
                return LUX_EINVAL;
            if (i == 0 || p < lo[k])
                lo[k] = p;
            if (i == 0 || p > hi[k])
                hi[k] = p;
        }
        if (c->r > rmax)
            rmax = c->r;
    }
    if (n == 0)
        rmax = 1.0;
    if (n > (UINT32_MAX - 64u) / 4u)
        return LUX_EINVAL;
    /* Cap the cell count at 4 n + 64 (scattered caches with tiny radii would otherwise ask
     * for a huge grid): enlarge the cell until the product fits. Each pass shrinks every
     * dimension that is above 1, and all-ones fits, so the loop ends. */
    const double cap = 4.0 * (double)n + 64.0;
    double cell = rmax, dims[3], prod = 0.0;
    for (int pass = 0; pass < 200; pass++) {
        prod = 1.0;
        for (int k = 0; k < 3; k++) {
            dims[k] = floor((hi[k] - lo[k]) / cell) + 1.0;
            prod *= dims[k];
        }
        if (prod <= cap)
            break;
        double grow = cbrt(prod / cap);
        cell *= grow > 1.1 ? grow : 1.1;
    }
    if (!(prod <= cap) || !isfinite(cell))
        return LUX_EINVAL;
    for (int k = 0; k < 3; k++) {
        L->lo[k] = (float)lo[k];
        L->dim[k] = (uint32_t)dims[k];
    }
    /* Keep the float cell no smaller than any radius (rounding to float could shave it). */
    L->cell = (float)cell;
    if ((double)L->cell < cell)
        L->cell = nextafterf(L->cell, INFINITY);
    L->ncells = (size_t)L->dim[0] * L->dim[1] * L->dim[2];
    return LUX_OK;
}

size_t interp_grid_bytes(const lux_cache *caches, uint32_t ncaches)
{
    grid_layout L;
    if (layout(caches, ncaches, &L) != LUX_OK)
        return 0;
    return (L.ncells + 1 + (size_t)ncaches) * sizeof(uint32_t);
}

/* Cell coordinate of x along axis k as a double (may be outside [0, dim)). */
static double cell_coord(const interp_grid *g, const float x[3], int k)
{
    return floor(((double)x[k] - (double)g->lo[k]) / (double)g->cell);
}

static uint32_t cell_of(const interp_grid *g, const float p[3])
{
    uint32_t idx[3];
    for (int k = 0; k < 3; k++) {
        double f = cell_coord(g, p, k);
        if (f < 0.0)
            f = 0.0;
        if (f > (double)(g->dim[k] - 1))
            f = (double)(g->dim[k] - 1);
        idx[k] = (uint32_t)f;
    }
    return (idx[2] * g->dim[1] + idx[1]) * g->dim[0] + idx[0];
}

lux_status interp_grid_build(interp_grid *g, const lux_cache *caches, uint32_t ncaches,
                             void *mem, size_t bytes)
{
    if (g == NULL || (ncaches > 0 && caches == NULL) || mem == NULL ||
        ((uintptr_t)mem % sizeof(uint32_t)) != 0)
        return LUX_EINVAL;
    grid_layout L;
    lux_status s = layout(caches, ncaches, &L);
    if (s != LUX_OK)
        return s;
    size_t need = (L.ncells + 1 + (size_t)ncaches) * sizeof(uint32_t);
    if (bytes < need)
        return LUX_ENOMEM;
    for (int k = 0; k < 3; k++) {
        g->lo[k] = L.lo[k];
        g->dim[k] = L.dim[k];
    }
    g->cell = L.cell;
    g->start = (uint32_t *)mem;
    g->items = g->start + L.ncells + 1;
    g->caches = caches;
    g->ncaches = ncaches;
    g->surfaces = NULL;
    g->cache_part = NULL;
    g->reach = NULL;

    /* Counting sort by cell: counts, exclusive prefix, scatter (start[k] ends up at the
     * end of cell k), then shift right by one so start[k] is its beginning again. */
    uint32_t *start = g->start;
    for (size_t k = 0; k <= L.ncells; k++)
        start[k] = 0;
    for (uint32_t i = 0; i < ncaches; i++)
        start[cell_of(g, caches[i].p)]++;
    uint32_t run = 0;
    for (size_t k = 0; k < L.ncells; k++) {
        uint32_t c = start[k];
        start[k] = run;
        run += c;
    }
    for (uint32_t i = 0; i < ncaches; i++)
        g->items[start[cell_of(g, caches[i].p)]++] = i;
    for (size_t k = L.ncells; k > 0; k--)
        start[k] = start[k - 1];
    start[0] = 0;
    return LUX_OK;
}

/* The range of cells [lo, hi] along each axis within one cell of x; 0 when empty. */
static int neighbourhood(const interp_grid *g, const float x[3], uint32_t lo[3],
                         uint32_t hi[3])
{
    if (g->ncaches == 0)
        return 0;
    for (int k = 0; k < 3; k++) {
        double f = cell_coord(g, x, k);
        if (!isfinite(f))
            return 0;
        double a = f - 1.0, b = f + 1.0, top = (double)(g->dim[k] - 1);
        if (a < 0.0)
            a = 0.0;
        if (b > top)
            b = top;
        if (a > b)
            return 0;
        lo[k] = (uint32_t)a;
        hi[k] = (uint32_t)b;
    }
    return 1;
}

static double dist2(const float a[3], const float b[3])
{
    double s = 0.0;
    for (int k = 0; k < 3; k++) {
        double e = (double)a[k] - (double)b[k];
        s += e * e;
    }
    return s;
}

/* Cells along x are consecutive in the index, so one row of the neighbourhood is one run
 * of items: items[start[row + lo[0]] .. start[row + hi[0] + 1]). */
/* interp_at and interp_at_on in one walk: key UINT32_MAX takes every cache of the side nx
 * names. */
static double at(const interp_grid *g, uint32_t key, const float x[3], const float nx[3],
                 const float *values, int stride, int nvals, double *out)
{
    for (int k = 0; k < nvals; k++)
        out[k] = 0.0;
    uint32_t lo[3], hi[3];
    if (!neighbourhood(g, x, lo, hi))
        return 0.0;
    double wsum = 0.0;
    for (uint32_t iz = lo[2]; iz <= hi[2]; iz++)
        for (uint32_t iy = lo[1]; iy <= hi[1]; iy++) {
            uint32_t row = (iz * g->dim[1] + iy) * g->dim[0];
            for (uint32_t j = g->start[row + lo[0]]; j < g->start[row + hi[0] + 1]; j++) {
                uint32_t i = g->items[j];
                double w = interp_weight_reach(&g->caches[i], interp_cache_reach(g, i),
                                               interp_cache_key(g, i), key, x, nx);
                if (w <= 0.0)
                    continue;
                wsum += w;
                const float *v = values + (size_t)i * (size_t)stride;
                for (int k = 0; k < nvals; k++)
                    out[k] += w * (double)v[k];
            }
        }
    if (wsum > 0.0)
        for (int k = 0; k < nvals; k++)
            out[k] /= wsum;
    return wsum;
}

lux_status interp_grid_owners(interp_grid *g, const lux_venue *v)
{
    g->surfaces = v->surfaces;
    g->cache_part = v->cache_part;
    g->reach = v->cache_reach;
    return LUX_OK;
}

double interp_at(const interp_grid *g, const float x[3], const float nx[3],
                 const float *values, int stride, int nvals, double *out)
{
    return at(g, UINT32_MAX, x, nx, values, stride, nvals, out);
}

double interp_at_on(const interp_grid *g, uint32_t key, const float x[3],
                    const float nx[3], const float *values, int stride, int nvals,
                    double *out)
{
    double w = at(g, key, x, nx, values, stride, nvals, out);
    return w > 0.0 ? w : at(g, UINT32_MAX, x, nx, values, stride, nvals, out);
}

double interp_at_seen(const interp_grid *g, uint32_t key, const float x[3],
                      const float nx[3], const float eye[3], const float *values, int stride,
                      int nvals, double *out)
{
    double w = interp_at_on(g, key, x, nx, values, stride, nvals, out);
    if (w > 0.0)
        return w;
    float ve[3];
    double l = sqrt(dist2(eye, x));
    if (!(l > 0.0))
        return 0.0;
    for (int k = 0; k < 3; k++)
        ve[k] = (float)(((double)eye[k] - (double)x[k]) / l);
    /* interp_weight with ve for the normal: K(t) (n_c . ve)^2 over the caches facing the
       eye; those facing nx were all out of reach, so this counts only the others */
    return at(g, UINT32_MAX, x, ve, values, stride, nvals, out);
}

/* Squared distance from p to triangle a, b, c (Ericson, Real-Time Collision Detection
 * 5.1.5, by Voronoi regions); the triangle's unit normal into n (0 when degenerate). */
double interp_tri_dist2(const float p[3], const float *a, const float *b, const float *c,
                        double n[3])
{
    double ab[3], ac[3], ap[3], bp[3], cp[3];
    for (int k = 0; k < 3; k++) {
        ab[k] = (double)b[k] - a[k], ac[k] = (double)c[k] - a[k];
        ap[k] = (double)p[k] - a[k], bp[k] = (double)p[k] - b[k], cp[k] = (double)p[k] - c[k];
    }
    n[0] = ab[1] * ac[2] - ab[2] * ac[1];
    n[1] = ab[2] * ac[0] - ab[0] * ac[2];
    n[2] = ab[0] * ac[1] - ab[1] * ac[0];
    double ln = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; k++)
        n[k] = ln > 0 ? n[k] / ln : 0.0;
    double d1 = ab[0] * ap[0] + ab[1] * ap[1] + ab[2] * ap[2];
    double d2 = ac[0] * ap[0] + ac[1] * ap[1] + ac[2] * ap[2];
    double q[3];
    if (d1 <= 0 && d2 <= 0)
        return dist2(p, a);
    double d3 = ab[0] * bp[0] + ab[1] * bp[1] + ab[2] * bp[2];
    double d4 = ac[0] * bp[0] + ac[1] * bp[1] + ac[2] * bp[2];
    if (d3 >= 0 && d4 <= d3)
        return dist2(p, b);
    double vc = d1 * d4 - d3 * d2, s = 0, t = 0;
    double d5 = ab[0] * cp[0] + ab[1] * cp[1] + ab[2] * cp[2];
    double d6 = ac[0] * cp[0] + ac[1] * cp[1] + ac[2] * cp[2];
    double vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        s = d1 / (d1 - d3);
    } else if (d6 >= 0 && d5 <= d6) {
        return dist2(p, c);
    } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        t = d2 / (d2 - d6);
    } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        s = 1 - (d4 - d3) / ((d4 - d3) + (d5 - d6)), t = 1 - s;
    } else {
        double den = 1.0 / (va + vb + vc);
        s = vb * den, t = vc * den;
    }
    for (int k = 0; k < 3; k++)
        q[k] = a[k] + s * ab[k] + t * ac[k] - p[k];
    return q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
}

uint32_t interp_surface_at(const lux_venue *v, const float x[3], const float nx[3],
                           double *dist)
{
    uint32_t t = interp_tri_at(v, x, nx, dist);
    return t == UINT32_MAX ? UINT32_MAX : v->tri_surface[t];
}

uint32_t interp_tri_at(const lux_venue *v, const float x[3], const float nx[3], double *dist)
{
    double best = INFINITY, bestf = -1;
    uint32_t bs = UINT32_MAX;
    for (uint32_t t = 0; t < v->ntris; t++) {
        const uint32_t *q = v->tris + 3 * (size_t)t;
        double n[3];
        double d2 = interp_tri_dist2(x, v->verts + 3 * (size_t)q[0], v->verts + 3 * (size_t)q[1],
                              v->verts + 3 * (size_t)q[2], n);
        double d = sqrt(d2), f = fabs(n[0] * nx[0] + n[1] * nx[1] + n[2] * nx[2]);
        if (d < best - 1e-6 || (d <= best + 1e-6 && f > bestf)) {
            if (d < best)
                best = d;
            bestf = f;
            bs = t;
        }
    }
    if (dist != NULL)
        *dist = best;
    return bs;
}

uint32_t interp_nearest(const interp_grid *g, const float x[3], double *dist)
{
    uint32_t best = UINT32_MAX;
    /* Only caches within one cell edge count, so the answer does not depend on where the
     * cell boundaries fall. */
    double best2 = (double)g->cell * (double)g->cell;
    uint32_t lo[3], hi[3];
    if (neighbourhood(g, x, lo, hi)) {
        for (uint32_t iz = lo[2]; iz <= hi[2]; iz++)
            for (uint32_t iy = lo[1]; iy <= hi[1]; iy++) {
                uint32_t row = (iz * g->dim[1] + iy) * g->dim[0];
                for (uint32_t j = g->start[row + lo[0]]; j < g->start[row + hi[0] + 1]; j++) {
                    uint32_t i = g->items[j];
                    double d2 = dist2(x, g->caches[i].p);
                    if (d2 < best2 || (d2 == best2 && i < best)) {
                        best2 = d2;
                        best = i;
                    }
                }
            }
    }
    if (dist != NULL)
        *dist = best == UINT32_MAX ? INFINITY : sqrt(best2);
    return best;
}

int interp_covered(const interp_grid *g, const float x[3])
{
    uint32_t lo[3], hi[3];
    if (!neighbourhood(g, x, lo, hi))
        return 0;
    for (uint32_t iz = lo[2]; iz <= hi[2]; iz++)
        for (uint32_t iy = lo[1]; iy <= hi[1]; iy++) {
            uint32_t row = (iz * g->dim[1] + iy) * g->dim[0];
            for (uint32_t j = g->start[row + lo[0]]; j < g->start[row + hi[0] + 1]; j++) {
                const lux_cache *c = &g->caches[g->items[j]];
                if (dist2(x, c->p) <= (double)c->r * (double)c->r)
                    return 1;
            }
        }
    return 0;
}

uint32_t interp_weights(const interp_grid *g, const float x[3], const float nx[3],
                        uint32_t *idx, double *w, uint32_t cap, double *wsum)
{
    uint32_t lo[3], hi[3], n = 0;
    *wsum = 0.0;
    if (!neighbourhood(g, x, lo, hi))
        return 0;
    for (uint32_t iz = lo[2]; iz <= hi[2]; iz++)
        for (uint32_t iy = lo[1]; iy <= hi[1]; iy++) {
            uint32_t row = (iz * g->dim[1] + iy) * g->dim[0];
            for (uint32_t j = g->start[row + lo[0]]; j < g->start[row + hi[0] + 1]; j++) {
                uint32_t i = g->items[j];
                double wt = interp_weight_reach(&g->caches[i], interp_cache_reach(g, i), 0, UINT32_MAX,
                                                x, nx);
                if (wt <= 0.0)
                    continue;
                if (n < cap) {
                    idx[n] = g->items[j];
                    w[n] = wt;
                    *wsum += wt;
                }
                n++;
            }
        }
    return n;
}
