/* The caches' spatial hash and the distance D between two oriented points (eq. 2.19):
 * see caches.h. Kept apart from the placement in caches.c, which uses both. */
#include "caches.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../core/interp.h"

lux_status cache_hash_init(cache_hash *h, float cell, uint32_t cap)
{
    memset(h, 0, sizeof *h);
    uint32_t nb = 1024;
    while (nb < 2 * cap && nb < (1u << 26))
        nb *= 2;
    h->cell = cell;
    h->mask = nb - 1;
    h->cap = cap;
    h->head = malloc((size_t)nb * sizeof *h->head);
    h->next = malloc((size_t)(cap ? cap : 1) * sizeof *h->next);
    if (h->head == NULL || h->next == NULL) {
        cache_hash_free(h);
        return LUX_ENOMEM;
    }
    memset(h->head, 0xff, (size_t)nb * sizeof *h->head);
    return LUX_OK;
}

void cache_hash_free(cache_hash *h)
{
    free(h->head);
    free(h->next);
    memset(h, 0, sizeof *h);
}

void cache_hash_cell(const cache_hash *h, const float p[3], int32_t c[3])
{
    for (int k = 0; k < 3; k++)
        c[k] = (int32_t)floorf(p[k] / h->cell);
}

static uint32_t bucket(const cache_hash *h, const int32_t c[3])
{
    uint32_t x = (uint32_t)c[0] * 73856093u ^ (uint32_t)c[1] * 19349663u ^
                 (uint32_t)c[2] * 83492791u;
    return x & h->mask;
}

void cache_hash_insert(cache_hash *h, uint32_t i, const float p[3])
{
    int32_t c[3];
    cache_hash_cell(h, p, c);
    uint32_t b = bucket(h, c);
    h->next[i] = h->head[b];
    h->head[b] = (int32_t)i;
}

int32_t cache_hash_first(const cache_hash *h, const int32_t c[3])
{
    return h->head[bucket(h, c)];
}

/* dist(x, c) of eq. 2.18 with the squash factor of interp.h. */
static double squash_dist(const float x[3], const float c[3], const float nc[3])
{
    double v[3] = {(double)x[0] - c[0], (double)x[1] - c[1], (double)x[2] - c[2]};
    double dn = v[0] * nc[0] + v[1] * nc[1] + v[2] * nc[2];
    double s = 0;
    for (int k = 0; k < 3; k++) {
        double w = v[k] + INTERP_SIGMA * dn * nc[k];
        s += w * w;
    }
    return sqrt(s);
}

double cache_sym_dist(const float p[3], const float np[3], const float q[3],
                      const float nq[3])
{
    double cs = (double)np[0] * nq[0] + (double)np[1] * nq[1] + (double)np[2] * nq[2];
    if (!(cs > 0))
        return INFINITY;
    double a = squash_dist(p, q, nq), b = squash_dist(q, p, np);
    return (a < b ? a : b) / (cs * cs);
}
