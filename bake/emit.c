/* Emissive fixtures: see emit.h. Connectivity by union-find over triangles, joined through
 * an open-addressing hash of quantised corner positions (exports often repeat a corner per
 * face or per material, so indices do not show it). */
#include "emit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/vec3.h"
#include "geom.h"
#include "rng.h"

#define SIDE_RAYS 12

static uint32_t find(uint32_t *up, uint32_t a)
{
    while (up[a] != a) {
        up[a] = up[up[a]];
        a = up[a];
    }
    return a;
}

static void unite(uint32_t *up, uint32_t a, uint32_t b)
{
    a = find(up, a);
    b = find(up, b);
    if (a != b)
        up[a < b ? b : a] = a < b ? a : b; /* the lower index leads: stable numbering */
}

/* Mean free path of SIDE_RAYS cosine rays from the centroid of t on side sg (misses count
 * as cap). */
static double free_path(const bake_mesh *m, const lux_rt *rt, uint32_t t, double sg,
                        double eps, double cap, bake_rng *r)
{
    const uint32_t *ix = &m->tris[3 * (size_t)t];
    const float *a = &m->verts[3 * (size_t)ix[0]], *b = &m->verts[3 * (size_t)ix[1]],
                *c = &m->verts[3 * (size_t)ix[2]];
    double n[3], tx[3], bx[3];
    geom_tri_normal(a, b, c, n);
    for (int k = 0; k < 3; k++)
        n[k] *= sg;
    geom_basis(n, tx, bx);
    float org[3];
    for (int k = 0; k < 3; k++)
        org[k] = (float)((a[k] + b[k] + c[k]) / 3.0 + eps * n[k]);
    double sum = 0;
    for (int q = 0; q < SIDE_RAYS; q++) {
        float dir[3], th;
        uint32_t hit;
        geom_cosine_dir(n, tx, bx, (q + rng_uniform(r)) / SIDE_RAYS, rng_uniform(r), dir);
        sum += rt_intersect(rt, org, dir, (float)cap, &th, &hit) ? th : cap;
    }
    return sum / SIDE_RAYS;
}

void emit_free(emit_set *e)
{
    free(e->fx);
    free(e->tri_fix);
    free(e->tri_side);
    memset(e, 0, sizeof *e);
}

/* Join triangles of one group (per_object) that share a corner position. */
static lux_status join_corners(const bake_mesh *m, const uint8_t *is, uint32_t *up)
{
    uint32_t cap = 1;
    while (cap < 8 * m->ntris)
        cap *= 2;
    uint32_t *slot = malloc((size_t)cap * sizeof *slot); /* a corner's first triangle */
    if (slot == NULL)
        return LUX_ENOMEM;
    memset(slot, 0xff, (size_t)cap * sizeof *slot);
    double diag = 0;
    for (int k = 0; k < 3; k++)
        diag += ((double)m->hi[k] - m->lo[k]) * ((double)m->hi[k] - m->lo[k]);
    const double q = fmax(1e-6, 1e-7 * sqrt(diag));
    for (uint32_t t = 0; t < m->ntris; t++) {
        if (!is[t])
            continue;
        for (int i = 0; i < 3; i++) {
            const float *v = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + (size_t)i]];
            int64_t c[3];
            uint64_t h = 1469598103934665603ull;
            for (int k = 0; k < 3; k++) {
                c[k] = (int64_t)llround((double)v[k] / q);
                h = (h ^ (uint64_t)c[k]) * 1099511628211ull;
            }
            for (uint32_t s = (uint32_t)(h ^ (h >> 31)) & (cap - 1);; s = (s + 1) & (cap - 1)) {
                if (slot[s] == UINT32_MAX) {
                    slot[s] = t;
                    break;
                }
                uint32_t o = slot[s];
                const float *w = NULL;
                int same = 0;
                for (int j = 0; j < 3 && !same; j++) {
                    w = &m->verts[3 * (size_t)m->tris[3 * (size_t)o + (size_t)j]];
                    same = llround((double)w[0] / q) == c[0] && llround((double)w[1] / q) == c[1] &&
                           llround((double)w[2] / q) == c[2];
                }
                if (same && strcmp(m->surfaces[m->tri_surface[o]].group,
                                   m->surfaces[m->tri_surface[t]].group) == 0) {
                    unite(up, o, t);
                    break;
                }
            }
        }
    }
    free(slot);
    return LUX_OK;
}

/* Name fixture root r: emit.GROUP or emit.MATERIAL, with .K when the key holds several. */
static void name_fixture(const bake_mesh *m, const emit_set *e, uint32_t f, int mode,
                         const uint32_t *first_tri)
{
    const lux_surface *su = &m->surfaces[m->tri_surface[first_tri[f]]];
    const char *key = mode == EMIT_PER_MATERIAL || su->group[0] == '\0' ? su->material
                                                                         : su->group;
    uint32_t k = 0, of = 0;
    for (uint32_t g = 0; g < e->n; g++) {
        const lux_surface *sg = &m->surfaces[m->tri_surface[first_tri[g]]];
        const char *kg = mode == EMIT_PER_MATERIAL || sg->group[0] == '\0' ? sg->material
                                                                            : sg->group;
        if (strcmp(kg, key) == 0) {
            of++;
            k += g < f;
        }
    }
    char *out = e->fx[f].name;
    int w = of > 1 ? snprintf(out, LUX_NAME_MAX, "emit.%s.%u", key, k + 1)
                   : snprintf(out, LUX_NAME_MAX, "emit.%s", key);
    if (w < 0 || w >= LUX_NAME_MAX)
        snprintf(out, LUX_NAME_MAX, "emit.%u", f);
}

lux_status emit_find(const bake_mesh *m, const lux_rt *rt, const uint8_t *sel, int mode,
                     emit_set *out, lux_diag *d)
{
    memset(out, 0, sizeof *out);
    const uint32_t nt = m->ntris ? m->ntris : 1;
    uint8_t *is = calloc(nt, 1);
    uint32_t *up = malloc((size_t)nt * sizeof *up), *root_fix = malloc((size_t)nt * sizeof *up);
    uint32_t *first_tri = malloc((size_t)nt * sizeof *up);
    out->tri_fix = malloc((size_t)nt * sizeof *out->tri_fix);
    out->tri_side = malloc(nt);
    out->fx = calloc(nt, sizeof *out->fx);
    lux_status s = LUX_OK;
    if (is == NULL || up == NULL || root_fix == NULL || first_tri == NULL ||
        out->tri_fix == NULL || out->tri_side == NULL || out->fx == NULL)
        s = LUX_ENOMEM;
    for (uint32_t t = 0; t < m->ntris && s == LUX_OK; t++) {
        uint32_t su = m->tri_surface[t];
        is[t] = sel ? sel[su] : m->surfaces[su].emit > 0;
        up[t] = t;
        out->tri_fix[t] = UINT32_MAX;
        out->tri_side[t] = 1;
    }
    if (s == LUX_OK && mode == EMIT_PER_MATERIAL) { /* one fixture per material name */
        for (uint32_t t = 0; t < m->ntris; t++)
            for (uint32_t o = 0; o < t && is[t]; o++)
                if (is[o] && find(up, o) == o &&
                    strcmp(m->surfaces[m->tri_surface[o]].material,
                           m->surfaces[m->tri_surface[t]].material) == 0) {
                    unite(up, o, t);
                    break;
                }
    } else if (s == LUX_OK) {
        s = join_corners(m, is, up);
    }
    double diag = 0;
    for (int k = 0; k < 3; k++)
        diag += ((double)m->hi[k] - m->lo[k]) * ((double)m->hi[k] - m->lo[k]);
    const double eps = fmax(1e-5, 1e-4 * sqrt(diag)), cap = fmax(1.0, sqrt(diag));
    bake_rng rng = rng_stream(0xE417u, 7);
    for (uint32_t t = 0; t < m->ntris && s == LUX_OK; t++) {
        if (!is[t])
            continue;
        uint32_t r = find(up, t);
        if (r == t) {
            root_fix[t] = out->n;
            first_tri[out->n++] = t;
        }
        uint32_t f = root_fix[r];
        out->tri_fix[t] = f;
        if (rt != NULL && free_path(m, rt, t, -1, eps, cap, &rng) >
                              free_path(m, rt, t, 1, eps, cap, &rng) * 1.05)
            out->tri_side[t] = -1;
        const uint32_t *ix = &m->tris[3 * (size_t)t];
        double n[3];
        double a = geom_tri_normal(&m->verts[3 * (size_t)ix[0]], &m->verts[3 * (size_t)ix[1]],
                                   &m->verts[3 * (size_t)ix[2]], n);
        emit_fixture *fx = &out->fx[f];
        fx->ntris++;
        fx->area += a;
        for (int k = 0; k < 3; k++) {
            double c = (m->verts[3 * (size_t)ix[0] + (size_t)k] + m->verts[3 * (size_t)ix[1] + (size_t)k] +
                        m->verts[3 * (size_t)ix[2] + (size_t)k]) / 3.0;
            fx->centre[k] += a * c;
            fx->normal[k] += a * out->tri_side[t] * n[k];
        }
    }
    for (uint32_t f = 0; f < out->n && s == LUX_OK; f++) {
        emit_fixture *fx = &out->fx[f];
        for (int k = 0; k < 3; k++)
            fx->centre[k] /= fx->area > 0 ? fx->area : 1;
        if (!(unit3(fx->normal) > 0))
            fx->normal[0] = fx->normal[1] = 0, fx->normal[2] = 1; /* cancelled: a box */
        name_fixture(m, out, f, mode, first_tri);
    }
    free(is);
    free(up);
    free(root_fix);
    free(first_tri);
    if (s != LUX_OK) {
        emit_free(out);
        return lux_diag_set(d, s, 0, NULL, "out of memory");
    }
    return LUX_OK;
}

void emit_merge(float *S, size_t rows, uint32_t first, const uint32_t *patch_fix,
                uint32_t npatch)
{
    uint32_t p = 0;
    while (p < npatch) {
        uint32_t f = patch_fix[p], e = p;
        while (e < npatch && patch_fix[e] == f)
            e++;
        float *dst = S + (size_t)(first + f) * rows;
        for (size_t i = 0; i < rows; i++) { /* every source read before dst is written */
            double sum = 0;
            for (uint32_t q = p; q < e; q++)
                sum += S[(size_t)(first + q) * rows + i];
            dst[i] = (float)sum;
        }
        p = e;
    }
}
