/* Tile binning without GL; see rnd_bin.h. */
#include "rnd_bin.h"

#include <math.h>
#include <string.h>

#include "../core/interp.h"
#include "../core/parts.h"
#include "../core/vec3.h"

void rnd_reach_pack(const uint8_t *b, float o[4])
{
    int clear = 1; /* a cache nothing stops reads as one without reach: no work per pixel */
    for (int k = 0; b != NULL && k < LUX_REACH_DIRS; k++)
        clear &= b[k] == LUX_REACH_CLEAR;
    for (int j = 0; j < 4; j++)
        o[j] = clear ? -1.0f
                     : (float)((uint32_t)b[3 * j] | (uint32_t)b[3 * j + 1] << 8 |
                               (uint32_t)b[3 * j + 2] << 16);
}

int rnd_bin_rect(const view_cam *cam, double near, uint32_t ts, const lux_cache *c,
                 int32_t rect[4])
{
    double n[3] = {c->n[0], c->n[1], c->n[2]}, a[3], t1[3], t2[3];
    if (fabs(n[0]) < 0.9) {
        a[0] = 1, a[1] = 0, a[2] = 0;
    } else {
        a[0] = 0, a[1] = 1, a[2] = 0;
    }
    cross3(n, a, t1); /* the tangents the splat shader uses */
    unit3(t1);
    cross3(n, t1, t2);
    double rr = 1.01 * c->r, rn = rr / (1.0 + INTERP_SIGMA);
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    /* Only the part of the box in front of the near plane can be seen: project its corners
       there and the points where its edges cross the plane z = zn. */
    double q[8][3], z[8], zn = near;
    for (int i = 0; i < 8; i++) {
        double sa = (i & 1) ? 1 : -1, sb = (i & 2) ? 1 : -1, sc = (i & 4) ? 1 : -1;
        z[i] = 0;
        for (int k = 0; k < 3; k++) {
            q[i][k] = c->p[k] + rr * (sa * t1[k] + sb * t2[k]) + rn * sc * n[k];
            z[i] += (q[i][k] - cam->eye[k]) * cam->fwd[k];
        }
    }
    int seen = 0;
    for (int i = 0; i < 8; i++) {
        double px, py, zz;
        if (z[i] >= zn && view_project(cam, q[i], &px, &py, &zz)) {
            x0 = fmin(x0, px), x1 = fmax(x1, px), y0 = fmin(y0, py), y1 = fmax(y1, py);
            seen = 1;
        }
        for (int b = 1; b < 8; b <<= 1) { /* edges i -> i ^ b, each once */
            int j = i ^ b;
            if (j < i || (z[i] >= zn) == (z[j] >= zn))
                continue;
            double t = (zn - z[i]) / (z[j] - z[i]), e[3];
            for (int k = 0; k < 3; k++)
                e[k] = q[i][k] + t * (q[j][k] - q[i][k]);
            if (view_project(cam, e, &px, &py, &zz)) {
                x0 = fmin(x0, px), x1 = fmax(x1, px), y0 = fmin(y0, py), y1 = fmax(y1, py);
                seen = 1;
            }
        }
    }
    if (!seen)
        return 0; /* wholly behind the near plane */
    int full = !(isfinite(x0) && isfinite(x1) && isfinite(y0) && isfinite(y1));
    double W = cam->w, H = cam->h;
    if (full) {
        x0 = 0, y0 = 0, x1 = W - 1, y1 = H - 1;
    } else {
        x0 -= 1, y0 -= 1, x1 += 1, y1 += 1; /* a pixel of margin for rounding */
        if (x1 < 0 || y1 < 0 || x0 >= W || y0 >= H)
            return 0;
        x0 = fmax(x0, 0), y0 = fmax(y0, 0), x1 = fmin(x1, W - 1), y1 = fmin(y1, H - 1);
    }
    rect[0] = (int32_t)x0 / (int32_t)ts;
    rect[1] = (int32_t)y0 / (int32_t)ts;
    rect[2] = (int32_t)x1 / (int32_t)ts;
    rect[3] = (int32_t)y1 / (int32_t)ts;
    return 1;
}

/* A margin keeps float rounding on the safe side. */
int rnd_bin_keeps(const float *b, size_t nt, size_t t, const lux_cache *c)
{
    const float *lo = b + 4 * t, *hi = b + 4 * (nt + t), *cone = b + 4 * (2 * nt + t);
    if (!(lo[3] > 0))
        return 0; /* no surface in the tile */
    double rr = 1.001 * c->r + 1e-6, rn = rr / (1.0 + INTERP_SIGMA), d2 = 0, pc = 0, ext = 0;
    for (int k = 0; k < 3; k++) {
        double p = c->p[k], e = p < lo[k] ? lo[k] - p : p > hi[k] ? p - hi[k] : 0;
        d2 += e * e;
        pc += ((double)lo[k] + hi[k]) * 0.5 * c->n[k] - p * c->n[k];
        ext += ((double)hi[k] - lo[k]) * 0.5 * fabs((double)c->n[k]);
    }
    if (d2 >= rr * rr || fabs(pc) - ext >= rn)
        return 0;
    double m = cone[3];
    if (m > 0) { /* every normal within acos(m) of the axis: cull when none faces c */
        double dot = c->n[0] * cone[0] + c->n[1] * cone[1] + c->n[2] * cone[2];
        if (dot < -sqrt(1 - m * m) - 1e-3)
            return 0;
    }
    return 1;
}

int rnd_bin_lists(rnd_bins *b)
{
    uint32_t ts = b->ts;
    uint32_t tx = (b->cam->w + ts - 1) / ts, ty = (b->cam->h + ts - 1) / ts;
    size_t ntiles = (size_t)tx * ty, total = 0, raw = 0;
    uint32_t *tab = b->tab;
    const lux_cache *cs = b->caches;
    memset(tab, 0, 2 * ntiles * sizeof(uint32_t));
    for (uint32_t i = 0; i < b->ncaches; i++) {
        int32_t q[4];
        b->ccount[i] = 0;
        if (!rnd_bin_rect(b->cam, b->near, ts, &cs[i], q))
            continue;
        raw += (size_t)(q[2] - q[0] + 1) * (size_t)(q[3] - q[1] + 1);
        for (int32_t y = q[1]; y <= q[3]; y++)
            for (int32_t x = q[0]; x <= q[2]; x++) {
                size_t t = (size_t)y * tx + (size_t)x;
                if (!rnd_bin_keeps(b->bounds, ntiles, t, &cs[i]))
                    continue;
                if (total == b->cap)
                    return 0;
                b->list[total++] = (uint32_t)t;
                b->ccount[i]++;
                tab[2 * t + 1]++;
            }
    }
    uint32_t run = 0;
    for (size_t t = 0; t < ntiles; t++) {
        tab[2 * t] = run;
        run += tab[2 * t + 1];
    }
    b->tx = tx;
    b->ty = ty;
    b->used = run;
    b->raw = (uint32_t)raw;
    return 1;
}

double rnd_bin_far2(const float *b, size_t nt, size_t t, const float p[3])
{
    const float *lo = b + 4 * t, *hi = b + 4 * (nt + t);
    double s = 0;
    for (int k = 0; k < 3; k++) {
        double e = fmax(fabs((double)lo[k] - p[k]), fabs((double)hi[k] - p[k]));
        s += e * e;
    }
    return s;
}

void rnd_bin_entries(const rnd_bins *b, const lux_venue *v, const float *vals,
                     const double *safe, float *out)
{
    /* each tile's count serves as its fill cursor, back to the count when done; within a
       tile, entries keep cache order */
    uint32_t *tab = b->tab;
    size_t ntiles = (size_t)b->tx * b->ty, k = 0;
    for (size_t t = 0; t < ntiles; t++)
        tab[2 * t + 1] = 0;
    const lux_cache *cs = v->caches;
    for (uint32_t c = 0; c < b->ncaches; c++) {
        const float *val = vals + 4 * (size_t)c;
        for (uint32_t j = 0; j < b->ccount[c]; j++) {
            uint32_t *e = tab + 2 * (size_t)b->list[k++];
            float *o = out + (size_t)(e[0] + e[1]++) * RND_ENTRY_TEXELS * 4;
            o[0] = cs[c].p[0], o[1] = cs[c].p[1], o[2] = cs[c].p[2], o[3] = cs[c].r;
            o[4] = cs[c].n[0], o[5] = cs[c].n[1], o[6] = cs[c].n[2], o[7] = val[0];
            o[8] = val[1], o[9] = val[2], o[10] = val[3];
            o[11] = (float)parts_cache_key(v, c);
            /* a tile wholly within the cache's safe reach needs no rule (factor 1) */
            const uint8_t *rb = v->cache_reach;
            rb = rb ? rb + (size_t)c * LUX_REACH_DIRS : NULL;
            if (rb != NULL && rnd_bin_far2(b->bounds, ntiles, b->list[k - 1], cs[c].p) <=
                                  safe[c] * safe[c])
                rb = NULL;
            rnd_reach_pack(rb, o + 12);
            if (rb != NULL && o[12] >= 0.0f)
                o[3] = -o[3]; /* the radius' sign: this entry needs the rule (4th texel) */
        }
    }
}
