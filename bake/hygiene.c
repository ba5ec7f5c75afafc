/* Import hygiene: see hygiene.h. Duplicates are found with an open-addressing hash over
 * each triangle's sorted, quantised corners; the first of a set of copies is kept. */
#include "hygiene.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "geom.h"

typedef struct tri_key {
    int64_t q[9]; /* the three corners, quantised, sorted lexicographically */
} tri_key;

/* 1 when corner a sorts after b (x, then y, then z). */
static int corner_after(const int64_t a[3], const int64_t b[3])
{
    for (int k = 0; k < 3; k++)
        if (a[k] != b[k])
            return a[k] > b[k];
    return 0;
}

static void key_of(const bake_mesh *m, uint32_t t, double quantum, tri_key *k)
{
    int64_t c[3][3];
    for (int i = 0; i < 3; i++) {
        const float *v = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + (size_t)i]];
        for (int j = 0; j < 3; j++)
            c[i][j] = (int64_t)llround((double)v[j] / quantum);
    }
    for (int a = 0; a < 2; a++) /* sort the three corners */
        for (int b = 0; b < 2 - a; b++)
            if (corner_after(c[b], c[b + 1])) {
                int64_t t3[3];
                memcpy(t3, c[b], sizeof t3);
                memcpy(c[b], c[b + 1], sizeof t3);
                memcpy(c[b + 1], t3, sizeof t3);
            }
    memcpy(k->q, c, sizeof k->q);
}

static lux_status drop_duplicates(bake_mesh *m, lux_diag *d);

static uint64_t key_hash(const tri_key *k)
{
    uint64_t h = 1469598103934665603ull;
    for (int i = 0; i < 9; i++) {
        h ^= (uint64_t)k->q[i];
        h *= 1099511628211ull;
        h ^= h >> 29;
    }
    return h;
}

double hyg_extent(const bake_mesh *m)
{
    float box[6] = {m->lo[0], m->lo[1], m->lo[2], m->hi[0], m->hi[1], m->hi[2]};
    return lux_extent(box, 2, NULL);
}

lux_status hyg_drop_duplicates(bake_mesh *m, lux_diag *d)
{
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    lux_status s = drop_duplicates(m, d);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    m->hygiene_s += (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    return s;
}

static lux_status drop_duplicates(bake_mesh *m, lux_diag *d)
{
    if (m->ntris == 0)
        return LUX_OK;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t t = 0; t < 3 * m->ntris; t++)
        for (int k = 0; k < 3; k++) {
            double v = m->verts[3 * (size_t)m->tris[t] + (size_t)k];
            lo[k] = fmin(lo[k], v);
            hi[k] = fmax(hi[k], v);
        }
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]));
    const double quantum = fmax(1e-6, 1e-7 * diag);
    uint32_t cap = 1;
    while (cap < 2 * m->ntris)
        cap *= 2;
    uint32_t *slot = malloc((size_t)cap * sizeof *slot);
    tri_key *keys = malloc((size_t)m->ntris * sizeof *keys);
    if (slot == NULL || keys == NULL) {
        free(slot);
        free(keys);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    }
    memset(slot, 0xff, (size_t)cap * sizeof *slot);
    uint32_t kept = 0;
    for (uint32_t t = 0; t < m->ntris; t++) {
        tri_key k;
        key_of(m, t, quantum, &k);
        uint32_t h = (uint32_t)(key_hash(&k) & (cap - 1)), dup = 0;
        while (slot[h] != UINT32_MAX) {
            if (memcmp(keys[slot[h]].q, k.q, sizeof k.q) == 0) {
                dup = 1;
                break;
            }
            h = (h + 1) & (cap - 1);
        }
        if (dup) {
            const float *v0 = &m->verts[3 * (size_t)m->tris[3 * (size_t)t]];
            const float *v1 = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 1]];
            const float *v2 = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 2]];
            double n[3];
            m->surfaces[m->tri_surface[t]].area -= (float)geom_tri_normal(v0, v1, v2, n);
            m->n_duplicate++;
            continue;
        }
        keys[kept] = k;
        slot[h] = kept;
        memmove(&m->tris[3 * (size_t)kept], &m->tris[3 * (size_t)t], 3 * sizeof *m->tris);
        m->tri_surface[kept] = m->tri_surface[t];
        kept++;
    }
    m->ntris = kept;
    free(slot);
    free(keys);
    return LUX_OK;
}

int hyg_check_extent(const bake_mesh *m, const char *unit_name, const bake_log *log)
{
    double e = hyg_extent(m);
    if (e >= LUX_EXTENT_MIN && e <= LUX_EXTENT_MAX)
        return 0;
    bake_warn(log, "the model is %.4g m across (%.4g x %.4g x %.4g m): %s for a venue; check "
                   "unit = (now %s) in [venue]",
              e, (double)m->hi[0] - m->lo[0], (double)m->hi[1] - m->lo[1],
              (double)m->hi[2] - m->lo[2], e < LUX_EXTENT_MIN ? "too small" : "too large",
              unit_name && unit_name[0] ? unit_name : "m");
    return 1;
}
