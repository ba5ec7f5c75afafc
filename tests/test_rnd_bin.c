/* Tile binning without GL (render/rnd_bin.h), against brute force over every tile x every
 * cache. The scene is a floor and a back wall ray-cast on the CPU into a G-buffer (what
 * pass 1 draws), reduced to tile bounds the way fs_bounds does. Truth:
 *   - every pixel a cache gives weight to (interp_weight > 0, core/interp.h) lists that
 *     cache in its tile: the lists miss nothing the shading needs;
 *   - a listed cache can reach its tile: the tile has surface, its world box meets the
 *     cache's support sphere, and the tile meets the projection of the support box
 *     (sampled densely over its faces) within the pixel of margin;
 *   - the table is the prefix sum of the counts, the lists fit or refuse at exactly their
 *     length, and the entries in tile order hold each tile's caches in cache order with
 *     their values, part and reach (the radius negative exactly where the tile reaches
 *     beyond the cache's safe reach).
 * This file links render/rnd_bin.o and the runtime only: no GL. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "../core/interp.h"
#include "../core/view.h"
#include "../render/rnd_bin.h"
#include "harness.h"

#define W 100u /* not a multiple of the tile sides: partial tiles at the edges */
#define H 60u
#define NC 80u
#define NEAR 0.01
#define WALL_Y 4.0
#define MAXT ((size_t)((W + 7) / 8) * ((H + 7) / 8))
#define CAP 20000u

static view_cam cam;
static float gpos[W * H][3], gnrm[W * H][3];
static uint8_t ghit[W * H];
static lux_cache caches[NC];
static float bounds[12 * MAXT];
static uint32_t tab[2 * MAXT], list[CAP], ccount[NC];
static float entries[(size_t)CAP * RND_ENTRY_TEXELS * 4];

static uint32_t seed = 12345u;
static double rnd01(void)
{
    seed = seed * 1664525u + 1013904223u;
    return (double)(seed >> 8) / 16777216.0;
}

/* Pass 1 on the CPU: the floor z = 0 (y < WALL_Y) and the wall y = WALL_Y (0 <= z <= 3),
 * both |x| < 3, normals facing the eye. */
static void gbuffer(void)
{
    for (uint32_t j = 0; j < H; j++)
        for (uint32_t i = 0; i < W; i++) {
            double d[3], best = INFINITY;
            size_t px = (size_t)j * W + i;
            view_ray(&cam, i + 0.5, j + 0.5, d);
            ghit[px] = 0;
            for (int s = 0; s < 2; s++) {
                double t = s == 0 ? (d[2] < 0 ? -cam.eye[2] / d[2] : -1)
                                  : (d[1] > 0 ? (WALL_Y - cam.eye[1]) / d[1] : -1);
                if (!(t > 0) || t >= best)
                    continue;
                double p[3];
                for (int k = 0; k < 3; k++)
                    p[k] = cam.eye[k] + t * d[k];
                int in = fabs(p[0]) < 3 && (s == 0 ? p[1] < WALL_Y : p[2] >= 0 && p[2] <= 3);
                if (!in)
                    continue;
                best = t;
                ghit[px] = 1;
                for (int k = 0; k < 3; k++) {
                    gpos[px][k] = (float)p[k];
                    gnrm[px][k] = 0;
                }
                if (s == 0)
                    gpos[px][2] = 0, gnrm[px][2] = 1;
                else
                    gpos[px][1] = (float)WALL_Y, gnrm[px][1] = -1;
            }
        }
}

/* fs_bounds on the CPU for tiles of side ts. */
static void tile_bounds(uint32_t ts, uint32_t tx, uint32_t ty)
{
    size_t nt = (size_t)tx * ty;
    for (uint32_t b = 0; b < ty; b++)
        for (uint32_t a = 0; a < tx; a++) {
            size_t t = (size_t)b * tx + a;
            float *lo = bounds + 4 * t, *hi = bounds + 4 * (nt + t), *cone = bounds + 4 * (2 * nt + t);
            double ns[3] = {0, 0, 0}, k = 0;
            for (int c = 0; c < 3; c++)
                lo[c] = 3.0e38f, hi[c] = -3.0e38f;
            for (uint32_t y = b * ts; y < (b + 1) * ts && y < H; y++)
                for (uint32_t x = a * ts; x < (a + 1) * ts && x < W; x++) {
                    size_t p = (size_t)y * W + x;
                    if (!ghit[p])
                        continue;
                    k++;
                    for (int c = 0; c < 3; c++) {
                        lo[c] = fminf(lo[c], gpos[p][c]);
                        hi[c] = fmaxf(hi[c], gpos[p][c]);
                        ns[c] += gnrm[p][c];
                    }
                }
            double ln = sqrt(ns[0] * ns[0] + ns[1] * ns[1] + ns[2] * ns[2]), m = -1;
            double ax[3] = {0, 0, 0};
            if (k > 0 && ln > 1e-3 * k) {
                m = 1;
                for (int c = 0; c < 3; c++)
                    ax[c] = ns[c] / ln;
                for (uint32_t y = b * ts; y < (b + 1) * ts && y < H; y++)
                    for (uint32_t x = a * ts; x < (a + 1) * ts && x < W; x++) {
                        size_t p = (size_t)y * W + x;
                        if (ghit[p])
                            m = fmin(m, ax[0] * gnrm[p][0] + ax[1] * gnrm[p][1] +
                                            ax[2] * gnrm[p][2]);
                    }
            }
            lo[3] = (float)k;
            hi[3] = 0;
            for (int c = 0; c < 3; c++)
                cone[c] = (float)ax[c];
            cone[3] = (float)m;
        }
}

/* Caches on the floor and the wall, some facing away from their surface, some in the air,
 * behind the eye, off to the side, and one whose support holds the eye's feet (its box
 * crosses the near plane). */
static void make_caches(void)
{
    for (uint32_t i = 0; i < NC; i++) {
        lux_cache *c = &caches[i];
        memset(c, 0, sizeof *c);
        c->r = (float)(0.15 + 0.55 * rnd01());
        double x = -3 + 6 * rnd01(), y = -1 + 5 * rnd01(), z = 3 * rnd01();
        if (i < 40) { /* floor */
            c->p[0] = (float)x, c->p[1] = (float)y, c->n[2] = 1;
        } else if (i < 60) { /* wall */
            c->p[0] = (float)x, c->p[1] = (float)WALL_Y, c->p[2] = (float)z, c->n[1] = -1;
        } else if (i < 68) { /* floor, facing down: no pixel of the floor takes it */
            c->p[0] = (float)x, c->p[1] = (float)y, c->n[2] = -1;
        } else if (i < 74) { /* in the air, any direction */
            double n[3] = {rnd01() - 0.5, rnd01() - 0.5, rnd01() - 0.5};
            double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            c->p[0] = (float)x, c->p[1] = (float)y, c->p[2] = (float)(0.2 + z);
            for (int k = 0; k < 3; k++)
                c->n[k] = (float)(n[k] / l);
        } else if (i < 77) { /* behind the eye */
            c->p[0] = (float)x, c->p[1] = (float)(cam.eye[1] - 1.5 - rnd01()), c->n[2] = 1;
        } else if (i < 79) { /* off to the side */
            c->p[0] = i == 77 ? -9.0f : 9.0f, c->p[1] = 1, c->n[2] = 1;
        } else { /* at the eye's feet, reaching past the eye */
            c->p[0] = (float)cam.eye[0], c->p[1] = (float)(cam.eye[1] + 0.3);
            c->n[2] = 1, c->r = 2.5f;
        }
    }
}

static int listed(uint32_t i, size_t t)
{
    size_t k = 0;
    for (uint32_t c = 0; c < i; c++)
        k += ccount[c];
    for (uint32_t j = 0; j < ccount[i]; j++)
        if (list[k + j] == t)
            return 1;
    return 0;
}

/* The support box of c sampled over its faces (17 x 17 a face), projected: the pixel box
 * of the samples in front of the near plane. Returns 0 when some sample is behind it (the
 * box crosses the plane: the whole image may be listed) or none is in front. */
static int sampled_rect(const lux_cache *c, double rect[4])
{
    double n[3] = {c->n[0], c->n[1], c->n[2]}, a[3] = {0, 0, 0}, t1[3], t2[3];
    a[fabs(n[0]) < 0.9 ? 0 : 1] = 1;
    t1[0] = n[1] * a[2] - n[2] * a[1], t1[1] = n[2] * a[0] - n[0] * a[2];
    t1[2] = n[0] * a[1] - n[1] * a[0];
    double l = sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
    for (int k = 0; k < 3; k++)
        t1[k] /= l;
    t2[0] = n[1] * t1[2] - n[2] * t1[1], t2[1] = n[2] * t1[0] - n[0] * t1[2];
    t2[2] = n[0] * t1[1] - n[1] * t1[0];
    double e[3] = {1.01 * c->r, 1.01 * c->r, 1.01 * c->r / (1.0 + INTERP_SIGMA)};
    rect[0] = rect[1] = INFINITY, rect[2] = rect[3] = -INFINITY;
    for (int f = 0; f < 6; f++)
        for (int u = 0; u <= 16; u++)
            for (int v = 0; v <= 16; v++) {
                double s[3];
                s[f / 2] = f % 2 ? 1 : -1;
                s[(f / 2 + 1) % 3] = u / 8.0 - 1, s[(f / 2 + 2) % 3] = v / 8.0 - 1;
                double q[3], px, py, z;
                for (int k = 0; k < 3; k++)
                    q[k] = c->p[k] + e[0] * s[0] * t1[k] + e[1] * s[1] * t2[k] + e[2] * s[2] * n[k];
                if (!view_project(&cam, q, &px, &py, &z) || z < NEAR)
                    return 0;
                rect[0] = fmin(rect[0], px), rect[1] = fmin(rect[1], py);
                rect[2] = fmax(rect[2], px), rect[3] = fmax(rect[3], py);
            }
    return 1;
}

static void bins_for(rnd_bins *b, uint32_t ts, uint32_t cap)
{
    memset(b, 0, sizeof *b);
    b->cam = &cam, b->near = NEAR, b->ts = ts, b->bounds = bounds, b->caches = caches;
    b->ncaches = NC, b->cap = cap, b->tab = tab, b->list = list, b->ccount = ccount;
}

static void setup(void)
{
    const float eye[3] = {0.3f, -1.5f, 1.6f}, target[3] = {0.0f, 3.0f, 0.4f};
    CHECK_EQ_INT(view_setup(&cam, eye, target, 60.0f, 2, W, H, NULL), LUX_OK);
    gbuffer();
    make_caches();
}

/* Every tile x every cache, for tiles of 8, 16 and 32 pixels (the sides the renderer bins
 * with). */
TEST(lists_hold_every_weighted_pixel_and_only_reachable_tiles)
{
    setup();
    for (uint32_t ts = 8; ts <= 32; ts *= 2) {
        uint32_t tx = (W + ts - 1) / ts, ty = (H + ts - 1) / ts;
        size_t nt = (size_t)tx * ty;
        tile_bounds(ts, tx, ty);
        rnd_bins b;
        bins_for(&b, ts, CAP);
        CHECK_EQ_INT(rnd_bin_lists(&b), 1);
        CHECK_EQ_INT(b.tx, tx);
        CHECK_EQ_INT(b.ty, ty);
        size_t need = 0, missed = 0, unreachable = 0, outside = 0, kept = 0;
        for (uint32_t i = 0; i < NC; i++) {
            const lux_cache *c = &caches[i];
            double sr[4];
            int in_front = sampled_rect(c, sr);
            for (size_t t = 0; t < nt; t++) {
                uint32_t a = (uint32_t)(t % tx), bb = (uint32_t)(t / tx);
                int weighted = 0;
                for (uint32_t y = bb * ts; y < (bb + 1) * ts && y < H; y++)
                    for (uint32_t x = a * ts; x < (a + 1) * ts && x < W; x++) {
                        size_t p = (size_t)y * W + x;
                        weighted |= ghit[p] && interp_weight(c, gpos[p], gnrm[p]) > 0;
                    }
                int l = listed(i, t);
                need += (size_t)weighted;
                missed += (size_t)(weighted && !l);
                if (!l)
                    continue;
                kept++;
                const float *lo = bounds + 4 * t, *hi = bounds + 4 * (nt + t);
                double d2 = 0;
                for (int k = 0; k < 3; k++) {
                    double e = fmax(0.0, fmax(lo[k] - c->p[k], c->p[k] - hi[k]));
                    d2 += e * e;
                }
                double rr = 1.001 * c->r + 1e-6;
                unreachable += (size_t)(!(lo[3] > 0) || d2 >= rr * rr);
                if (in_front) /* the tile's pixels meet the projected box, a pixel of margin */
                    outside += (size_t)(sr[2] + 1.0 < a * ts || sr[0] - 1.0 >= (a + 1) * ts ||
                                        sr[3] + 1.0 < bb * ts || sr[1] - 1.0 >= (bb + 1) * ts);
            }
        }
        fprintf(stderr, "tiles of %u px: %zu tile x cache pairs weighted, %zu listed (%u "
                "before culling)\n", ts, need, kept, b.raw);
        CHECK(need > 50); /* the scene exercises the lists */
        CHECK_EQ_INT(missed, 0);
        CHECK_EQ_INT(unreachable, 0);
        CHECK_EQ_INT(outside, 0);
        CHECK_EQ_INT(kept, b.used);
        CHECK(b.used < b.raw); /* the tile bounds cull: the facing-down caches at least */
        for (uint32_t i = 74; i < 79; i++) /* behind the eye, off to the side */
            CHECK_EQ_INT(ccount[i], 0);
        CHECK(ccount[79] > 0);
    }
}

TEST(table_is_the_prefix_sum_and_the_lists_fit_exactly)
{
    setup();
    uint32_t ts = 8, tx = (W + ts - 1) / ts, ty = (H + ts - 1) / ts;
    size_t nt = (size_t)tx * ty;
    tile_bounds(ts, tx, ty);
    rnd_bins b;
    bins_for(&b, ts, CAP);
    CHECK_EQ_INT(rnd_bin_lists(&b), 1);
    uint32_t run = 0, sum = 0;
    for (size_t t = 0; t < nt; t++) {
        CHECK_EQ_INT(tab[2 * t], run);
        uint32_t n = 0; /* brute count: the caches whose list holds t */
        for (uint32_t i = 0; i < NC; i++)
            n += (uint32_t)listed(i, t);
        CHECK_EQ_INT(tab[2 * t + 1], n);
        run += tab[2 * t + 1];
    }
    for (uint32_t i = 0; i < NC; i++)
        sum += ccount[i];
    CHECK_EQ_INT(run, b.used);
    CHECK_EQ_INT(sum, b.used);
    uint32_t used = b.used;
    bins_for(&b, ts, used);
    CHECK_EQ_INT(rnd_bin_lists(&b), 1);
    CHECK_EQ_INT(b.used, used);
    bins_for(&b, ts, used - 1);
    CHECK_EQ_INT(rnd_bin_lists(&b), 0);
}

TEST(entries_hold_each_tiles_caches_in_order_with_values_part_and_reach)
{
    setup();
    static uint32_t part[NC];
    static uint8_t reach[NC * LUX_REACH_DIRS];
    static float vals[4 * NC];
    static double safe[NC];
    for (uint32_t i = 0; i < NC; i++) {
        part[i] = i % 5;
        memset(reach + (size_t)i * LUX_REACH_DIRS, i % 3 == 0 ? 100 : LUX_REACH_CLEAR,
               LUX_REACH_DIRS);
        for (int k = 0; k < 4; k++)
            vals[4 * i + (uint32_t)k] = (float)(10 * i + (uint32_t)k);
        safe[i] = (0.2 + rnd01()) * caches[i].r;
    }
    lux_venue v;
    memset(&v, 0, sizeof v);
    v.caches = caches, v.ncaches = NC, v.cache_part = part, v.cache_reach = reach;
    uint32_t ts = 16, tx = (W + ts - 1) / ts, ty = (H + ts - 1) / ts;
    size_t nt = (size_t)tx * ty;
    tile_bounds(ts, tx, ty);
    rnd_bins b;
    bins_for(&b, ts, CAP);
    CHECK_EQ_INT(rnd_bin_lists(&b), 1);
    static uint32_t before[2 * MAXT];
    memcpy(before, tab, 2 * nt * sizeof(uint32_t));
    rnd_bin_entries(&b, &v, vals, safe, entries);
    CHECK(memcmp(before, tab, 2 * nt * sizeof(uint32_t)) == 0);
    const float packed = 100.0f + 100.0f * 256.0f + 100.0f * 65536.0f;
    size_t wrong = 0, ruled = 0;
    for (size_t t = 0; t < nt; t++) {
        uint32_t e = tab[2 * t];
        for (uint32_t i = 0; i < NC; i++) {
            if (!listed(i, t))
                continue;
            const float *o = entries + (size_t)e++ * RND_ENTRY_TEXELS * 4;
            const lux_cache *c = &caches[i];
            const float *lo = bounds + 4 * t, *hi = bounds + 4 * (nt + t);
            double far2 = 0; /* the tile box's farthest corner */
            for (int q = 0; q < 8; q++) {
                double s = 0;
                for (int k = 0; k < 3; k++) {
                    double cv = (q >> k & 1) ? hi[k] : lo[k];
                    s += (cv - c->p[k]) * (cv - c->p[k]);
                }
                far2 = fmax(far2, s);
            }
            int rule = i % 3 == 0 && far2 > safe[i] * safe[i];
            ruled += (size_t)rule;
            int ok = o[0] == c->p[0] && o[1] == c->p[1] && o[2] == c->p[2] &&
                     o[3] == (rule ? -c->r : c->r) && o[4] == c->n[0] && o[5] == c->n[1] &&
                     o[6] == c->n[2] && o[7] == vals[4 * i] && o[8] == vals[4 * i + 1] &&
                     o[9] == vals[4 * i + 2] && o[10] == vals[4 * i + 3] &&
                     o[11] == (float)part[i];
            for (int k = 12; k < 16; k++)
                ok = ok && o[k] == (rule ? packed : -1.0f);
            wrong += (size_t)!ok;
        }
        CHECK_EQ_INT(e, tab[2 * t] + tab[2 * t + 1]);
    }
    fprintf(stderr, "%u entries, %zu with the reach rule\n", b.used, ruled);
    CHECK(ruled > 0 && ruled < b.used);
    CHECK_EQ_INT(wrong, 0);
}

int main(void)
{
    RUN(lists_hold_every_weighted_pixel_and_only_reachable_tiles);
    RUN(table_is_the_prefix_sum_and_the_lists_fit_exactly);
    RUN(entries_hold_each_tiles_caches_in_order_with_values_part_and_reach);
    return TEST_DONE();
}
