/* Connected parts: see parts.h. Corners are welded by sorting them by position (equal
 * positions get the lowest index among them); edges (welded corner pair, owner) are sorted
 * and the triangles of equal edges joined in a union-find whose roots are the lowest
 * triangle index, so the result depends on the geometry alone. Caches find their triangle
 * through the caches' uniform grid (interp_grid), triangle by triangle over the cells its
 * box (grown by the largest radius) overlaps. No heap: scratch is the caller's. */
#include "parts.h"

#include <math.h>
#include <string.h>

#include "interp.h"

/* Bottom-up merge sort of idx[0..n) by less(ctx, a, b), tmp of n entries. Stable. */
typedef int (*parts_less)(const void *ctx, uint32_t a, uint32_t b);
static void msort(uint32_t *idx, uint32_t *tmp, size_t n, parts_less less, const void *ctx)
{
    uint32_t *src = idx, *dst = tmp;
    for (size_t w = 1; w < n; w *= 2) {
        for (size_t lo = 0; lo < n; lo += 2 * w) {
            size_t mid = lo + w < n ? lo + w : n, hi = lo + 2 * w < n ? lo + 2 * w : n;
            size_t i = lo, j = mid, k = lo;
            while (i < mid && j < hi)
                dst[k++] = less(ctx, src[j], src[i]) ? src[j++] : src[i++];
            while (i < mid)
                dst[k++] = src[i++];
            while (j < hi)
                dst[k++] = src[j++];
        }
        uint32_t *t = src;
        src = dst;
        dst = t;
    }
    if (src != idx)
        memcpy(idx, src, n * sizeof *idx);
}

static int vert_less(const void *ctx, uint32_t a, uint32_t b)
{
    const float *v = ctx;
    for (int k = 0; k < 3; k++)
        if (v[3 * (size_t)a + (size_t)k] != v[3 * (size_t)b + (size_t)k])
            return v[3 * (size_t)a + (size_t)k] < v[3 * (size_t)b + (size_t)k];
    return 0;
}

/* Edge e of the edge table: (lo corner, hi corner, owner), 3 u32 each. */
static int edge_less(const void *ctx, uint32_t a, uint32_t b)
{
    const uint32_t *E = ctx;
    for (int k = 0; k < 3; k++)
        if (E[3 * (size_t)a + (size_t)k] != E[3 * (size_t)b + (size_t)k])
            return E[3 * (size_t)a + (size_t)k] < E[3 * (size_t)b + (size_t)k];
    return 0;
}

/* Boundary edges sorted by owner, then by the lowest x of their corners. */
typedef struct bnd_ctx {
    const uint32_t *E;
    const float *verts;
} bnd_ctx;

static double edge_lox(const bnd_ctx *c, uint32_t e)
{
    double a = c->verts[3 * (size_t)c->E[3 * (size_t)e]], b = c->verts[3 * (size_t)c->E[3 * (size_t)e + 1]];
    return a < b ? a : b;
}

static int bnd_less(const void *ctx, uint32_t a, uint32_t b)
{
    const bnd_ctx *c = ctx;
    if (c->E[3 * (size_t)a + 2] != c->E[3 * (size_t)b + 2])
        return c->E[3 * (size_t)a + 2] < c->E[3 * (size_t)b + 2];
    return edge_lox(c, a) < edge_lox(c, b);
}

/* 1 when edges a and b (rows of E) lie on one line and overlap over more than tol. */
static int collinear_overlap(const bnd_ctx *c, uint32_t a, uint32_t b)
{
    const float *P = c->verts + 3 * (size_t)c->E[3 * (size_t)a];
    const float *Q = c->verts + 3 * (size_t)c->E[3 * (size_t)a + 1];
    double d[3], L2 = 0, t[2];
    for (int k = 0; k < 3; k++) {
        d[k] = (double)Q[k] - P[k];
        L2 += d[k] * d[k];
    }
    const double L = sqrt(L2), tol = 1e-5 * (L > 1 ? L : 1);
    if (!(L > tol))
        return 0;
    for (int e = 0; e < 2; e++) {
        const float *R = c->verts + 3 * (size_t)c->E[3 * (size_t)b + (size_t)e];
        double r[3], tr = 0, off2 = 0;
        for (int k = 0; k < 3; k++) {
            r[k] = (double)R[k] - P[k];
            tr += r[k] * d[k];
        }
        tr /= L2;
        for (int k = 0; k < 3; k++)
            off2 += (r[k] - tr * d[k]) * (r[k] - tr * d[k]);
        if (off2 > tol * tol)
            return 0;
        t[e] = tr;
    }
    double lo = fmax(0.0, fmin(t[0], t[1])), hi = fmin(1.0, fmax(t[0], t[1]));
    return (hi - lo) * L > tol;
}

static uint32_t find(uint32_t *par, uint32_t x)
{
    while (par[x] != x) {
        par[x] = par[par[x]];
        x = par[x];
    }
    return x;
}

size_t parts_scratch_bytes(uint32_t nverts, uint32_t ntris, uint32_t ncaches)
{
    /* weld: canon, order and tmp (each up to nverts + 3 ntris); edges: table 9 ntris and
       their order 3 ntris; caches: best distance (doubles) and the grid (at most 4 n + 65
       cells + n items) */
    double b = 4.0 * (3.0 * nverts + 18.0 * ntris) + 8.0 * ncaches +
               4.0 * (5.0 * ncaches + 65.0) + 64.0;
    return b < 9e15 ? (size_t)b : 0;
}

/* Carve n bytes (8-aligned) from the scratch cursor; NULL when it runs out. */
static void *carve(unsigned char **cur, unsigned char *end, size_t n)
{
    size_t pad = (size_t)(8 - ((uintptr_t)*cur & 7)) & 7;
    if ((size_t)(end - *cur) < pad + n)
        return NULL;
    void *p = *cur + pad;
    *cur += pad + n;
    return p;
}

/* The union-find over shared edges: tri_part[t] = lowest triangle of t's part. */
static lux_status tri_parts(const lux_venue *v, uint32_t *tri_part, unsigned char **cur,
                            unsigned char *end)
{
    const uint32_t nv = v->nverts, nt = v->ntris;
    uint32_t *canon = carve(cur, end, (size_t)nv * 4);
    uint32_t *ord = carve(cur, end, (size_t)(nv > 3 * nt ? nv : 3 * nt) * 4);
    uint32_t *tmp = carve(cur, end, (size_t)(nv > 3 * nt ? nv : 3 * nt) * 4);
    uint32_t *E = carve(cur, end, (size_t)nt * 36), *eo = carve(cur, end, (size_t)nt * 12);
    if ((nv && (!canon || !ord)) || (nt && (!E || !eo)) || ((nv || nt) && !tmp))
        return LUX_ENOMEM;
    for (uint32_t i = 0; i < nv; i++)
        ord[i] = i;
    msort(ord, tmp, nv, vert_less, v->verts);
    for (uint32_t i = 0; i < nv; i++) /* runs of equal positions share their first index */
        canon[ord[i]] = i > 0 && !vert_less(v->verts, ord[i - 1], ord[i]) ? canon[ord[i - 1]]
                                                                           : ord[i];
    for (uint32_t t = 0; t < nt; t++) {
        tri_part[t] = t;
        const uint32_t own = v->surfaces[v->tri_surface[t]].owner;
        for (uint32_t e = 0; e < 3; e++) {
            uint32_t a = canon[v->tris[3 * (size_t)t + e]],
                     b = canon[v->tris[3 * (size_t)t + (e + 1) % 3]];
            uint32_t *r = &E[9 * (size_t)t + 3 * e];
            r[0] = a < b ? a : b;
            r[1] = a < b ? b : a;
            r[2] = own;
            eo[3 * t + e] = 3 * t + e;
        }
    }
    msort(eo, tmp, 3 * (size_t)nt, edge_less, E);
    for (size_t i = 0; i < 3 * (size_t)nt;) {
        size_t j = i + 1; /* eo[i..j): one edge of one owner */
        while (j < 3 * (size_t)nt && !edge_less(E, eo[i], eo[j]))
            j++;
        /* join across an edge two triangles share (a manifold edge); where more meet, two
           objects touch along it (a desk and a cabinet of one height): they stay apart */
        if (j == i + 2 && E[3 * (size_t)eo[i]] != E[3 * (size_t)eo[i] + 1]) {
            uint32_t ra = find(tri_part, eo[i] / 3), rb = find(tri_part, eo[i + 1] / 3);
            if (ra != rb)
                tri_part[ra > rb ? ra : rb] = ra < rb ? ra : rb;
        }
        i = j;
    }
    /* Open surfaces that continue across a T-junction (stage panels of one floor, one
       panel's edge along two of the others'): join triangles of one owner whose boundary
       edges (used by one triangle only) overlap on one line. Closed objects have none, so
       boxes that touch stay apart. */
    uint32_t nb = 0, *bnd = tmp, *bt = ord; /* tmp is free after the edge sort */
    for (size_t i = 0; i < 3 * (size_t)nt;) {
        size_t j = i + 1;
        while (j < 3 * (size_t)nt && !edge_less(E, eo[i], eo[j]))
            j++;
        if (j == i + 1 && E[3 * (size_t)eo[i]] != E[3 * (size_t)eo[i] + 1])
            bnd[nb++] = eo[i];
        i = j;
    }
    bnd_ctx bc = {E, v->verts};
    msort(bnd, bt, nb, bnd_less, &bc); /* bt: nverts + 3 ntris entries, see parts_scratch */
    for (uint32_t i = 0; i < nb; i++) {
        const float *P = v->verts + 3 * (size_t)E[3 * (size_t)bnd[i]];
        const float *Q = v->verts + 3 * (size_t)E[3 * (size_t)bnd[i] + 1];
        double hix = P[0] > Q[0] ? P[0] : Q[0];
        for (uint32_t j = i + 1; j < nb && E[3 * (size_t)bnd[j] + 2] == E[3 * (size_t)bnd[i] + 2] &&
                                 edge_lox(&bc, bnd[j]) <= hix + 1e-5 * (1 + fabs(hix));
             j++) {
            if (!collinear_overlap(&bc, bnd[i], bnd[j]) && !collinear_overlap(&bc, bnd[j], bnd[i]))
                continue;
            uint32_t ra = find(tri_part, bnd[i] / 3), rb = find(tri_part, bnd[j] / 3);
            if (ra != rb)
                tri_part[ra > rb ? ra : rb] = ra < rb ? ra : rb;
        }
    }
    for (uint32_t t = 0; t < nt; t++)
        tri_part[t] = find(tri_part, t);
    return LUX_OK;
}

lux_status parts_build(const lux_venue *v, uint32_t *tri_part, uint32_t *cache_part, void *mem,
                       size_t bytes)
{
    if (v == NULL || (v->ntris && tri_part == NULL) || (v->ncaches && cache_part == NULL) ||
        mem == NULL)
        return LUX_EINVAL;
    unsigned char *cur = mem, *end = (unsigned char *)mem + bytes;
    lux_status s = tri_parts(v, tri_part, &cur, end);
    if (s != LUX_OK || v->ncaches == 0)
        return s;
    const uint32_t nc = v->ncaches;
    double *best = carve(&cur, end, (size_t)nc * sizeof *best);
    size_t gb = interp_grid_bytes(v->caches, nc);
    void *gm = gb ? carve(&cur, end, gb) : NULL;
    if (best == NULL || gm == NULL)
        return gb ? LUX_ENOMEM : LUX_EINVAL;
    interp_grid g;
    if ((s = interp_grid_build(&g, v->caches, nc, gm, gb)) != LUX_OK)
        return s;
    double rmax = 0;
    for (uint32_t i = 0; i < nc; i++) {
        best[i] = INFINITY;
        cache_part[i] = v->surfaces[v->caches[i].surface].owner; /* until a triangle holds it */
        rmax = fmax(rmax, (double)v->caches[i].r);
    }
    for (uint32_t t = 0; t < v->ntris; t++) {
        const float *q[3];
        double lo[3], hi[3], nn[3];
        for (int k = 0; k < 3; k++)
            q[k] = v->verts + 3 * (size_t)v->tris[3 * (size_t)t + (size_t)k];
        uint32_t c0[3], c1[3];
        int empty = 0;
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(q[0][k], fmin(q[1][k], q[2][k])) - rmax;
            hi[k] = fmax(q[0][k], fmax(q[1][k], q[2][k])) + rmax;
            double a = floor((lo[k] - g.lo[k]) / g.cell), b = floor((hi[k] - g.lo[k]) / g.cell);
            a = a < 0 ? 0 : a;
            b = b > g.dim[k] - 1.0 ? g.dim[k] - 1.0 : b;
            empty |= !(a <= b);
            c0[k] = empty ? 0 : (uint32_t)a;
            c1[k] = empty ? 0 : (uint32_t)b;
        }
        if (empty)
            continue;
        const uint32_t own = v->surfaces[v->tri_surface[t]].owner;
        for (uint32_t z = c0[2]; z <= c1[2]; z++)
            for (uint32_t y = c0[1]; y <= c1[1]; y++) {
                uint32_t row = (z * g.dim[1] + y) * g.dim[0];
                for (uint32_t j = g.start[row + c0[0]]; j < g.start[row + c1[0] + 1]; j++) {
                    uint32_t i = g.items[j];
                    const lux_cache *c = &v->caches[i];
                    if (v->surfaces[c->surface].owner != own)
                        continue;
                    double d = sqrt(interp_tri_dist2(c->p, q[0], q[1], q[2], nn));
                    if (d <= (double)c->r && d < best[i] - 1e-9) {
                        best[i] = d;
                        cache_part[i] = tri_part[t];
                    }
                }
            }
    }
    return LUX_OK;
}
