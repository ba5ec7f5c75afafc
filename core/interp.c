/* Cache interpolation with the thesis' weights, and the uniform grid that finds the caches
 * able to reach a point. The squashed distance is never shorter than the Euclidean one, so
 * a cache reaches x only if |x - c| < r_c <= cell: the 3x3x3 cells around x hold them all.
 * Grid invariants: items[start[k] .. start[k+1]) are the caches of cell k (x fastest). */
#include "interp.h"

#include <math.h>
#include <stdint.h>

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
double interp_at(const interp_grid *g, const float x[3], const float nx[3],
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
                double w = interp_weight(&g->caches[i], x, nx);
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
                double wt = interp_weight(&g->caches[g->items[j]], x, nx);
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
