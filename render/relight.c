/* Relighting cache for a fixed view; see relight.h. Pixel (x, y) is at index y * w + x
 * in GL rows (row 0 at the bottom), as the renderer's lum, mask and rgb. */
#define GL_GLEXT_PROTOTYPES 1
#include "relight.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "../core/arena.h"
#include "../core/interp.h"
#include "../core/parts.h"
#include "../core/tonemap.h"
#include "direct.h"
#include "rnd_int.h"

#define INV_PI 0.31830988618379067f
#define RLT_MAXE 1024u  /* caches in one renderer tile's list at most */
#define RLT_MAXTPX 4096u /* pixels of a renderer tile at most (64 x 64) */

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* fp16 (IEEE binary16) of f >= 0, rounded to nearest even; subnormals kept. */
static uint16_t to_half(float f)
{
    uint32_t x;
    memcpy(&x, &f, sizeof x);
    uint32_t sign = (x >> 16) & 0x8000u, m = x & 0x7fffffu;
    int32_t e = (int32_t)((x >> 23) & 0xffu) - 127 + 15;
    if (((x >> 23) & 0xffu) == 0xffu)
        return (uint16_t)(sign | 0x7c00u | (m ? 0x200u : 0u));
    if (e >= 31)
        return (uint16_t)(sign | 0x7c00u);
    if (e <= 0) {
        if (e < -10)
            return (uint16_t)sign;
        m |= 0x800000u;
        uint32_t shift = (uint32_t)(14 - e), h = m >> shift, rem = m & ((1u << shift) - 1u);
        uint32_t halfway = 1u << (shift - 1u);
        if (rem > halfway || (rem == halfway && (h & 1u)))
            h++;
        return (uint16_t)(sign | h);
    }
    uint32_t h = sign | ((uint32_t)e << 10) | (m >> 13), rem = m & 0x1fffu;
    if (rem > 0x1000u || (rem == 0x1000u && (h & 1u)))
        h++;
    return (uint16_t)h;
}

/* float of the fp16 h >= 0 (finite): its exponent and mantissa shifted into a float's
 * place and the bias moved by 2^112 (exact for normal and subnormal h alike); no table,
 * so the loops below vectorise. */
static inline float from_half(uint16_t h)
{
    uint32_t x = (uint32_t)h << 13;
    float f;
    memcpy(&f, &x, sizeof f);
    return f * 0x1p112f;
}

_Static_assert(sizeof(rlt_dblock) % 16 == 0, "blocks are carved 16-aligned back to back");

static size_t rtiles(uint32_t w, uint32_t h)
{
    return (size_t)((w + RND_TILE - 1) / RND_TILE) * ((h + RND_TILE - 1) / RND_TILE) + 1;
}

#define RLT_PIECES 9
static void pieces(uint32_t w, uint32_t h, uint32_t nlum, size_t sz[RLT_PIECES])
{
    size_t px = (size_t)w * h, t = rtiles(w, h);
    sz[0] = 3 * px * sizeof(float);
    sz[1] = 3 * px * sizeof(float);
    sz[2] = px;
    sz[3] = 4 * (size_t)w * RND_STRIP * sizeof(float);
    sz[4] = 3 * (size_t)RLT_MAXTPX * sizeof(float);
    sz[5] = 3 * (size_t)(nlum ? nlum : 1) * sizeof(float);
    sz[6] = t * sizeof(uint32_t);
    sz[7] = 2 * t * sizeof(uint32_t);
    sz[8] = (t + 1) * sizeof(uint32_t);
}

size_t rlt_fixed_bytes(uint32_t w, uint32_t h, uint32_t nlum)
{
    size_t sz[RLT_PIECES], b = 64;
    pieces(w, h, nlum, sz);
    for (int i = 0; i < RLT_PIECES; i++)
        b += arena_need(sz[i], 16);
    return b;
}

lux_status rlt_open(rlt_ctx *L, struct rnd_ctx *r, struct rdir_ctx *D, void *mem,
                    size_t bytes, lux_diag *d)
{
    memset(L, 0, sizeof *L);
    if (r->venue == NULL || D == NULL || r->direct != D)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "relight: renderer without venue or maps");
    L->r = r;
    L->D = D;
    L->cap_w = r->cap_w;
    L->cap_h = r->cap_h;
    L->nlum = D->nlum;
    lux_arena a;
    arena_init(&a, mem, bytes, 0);
    size_t sz[RLT_PIECES];
    void *p[RLT_PIECES];
    pieces(L->cap_w, L->cap_h, L->nlum, sz);
    for (int i = 0; i < RLT_PIECES; i++)
        if (arena_alloc(&a, sz[i], 16, &p[i]) != LUX_OK)
            return lux_diag_set(d, LUX_ENOMEM, 0, NULL,
                                "relight cache: needs %zu bytes besides its pool, has %zu",
                                rlt_fixed_bytes(L->cap_w, L->cap_h, L->nlum), bytes);
    L->rho = p[0], L->lin = p[1], L->mask = p[2], L->nrm = p[3], L->acc = p[4];
    L->lc = p[5], L->cursor = p[6], L->btab = p[7], L->bstart = p[8];
    L->pool = (unsigned char *)mem + a.used;
    L->pool = (unsigned char *)(((uintptr_t)L->pool + 15u) & ~(uintptr_t)15u);
    size_t off = (size_t)(L->pool - (unsigned char *)mem);
    L->pool_bytes = bytes > off ? bytes - off : 0;
    r->relight = L;
    return LUX_OK;
}

void rlt_invalidate(rlt_ctx *L)
{
    L->valid = 0;
    L->failed = 0;
}

const char *rlt_fallback(rlt_ctx *L)
{
    if (!L->why_new)
        return NULL;
    L->why_new = 0;
    return L->why;
}

void rlt_close(rlt_ctx *L)
{
    if (L->r != NULL && L->r->relight == L) {
        L->r->relight = NULL;
        L->r->relit = 0;
    }
    memset(L, 0, sizeof *L);
}

/* Carve n bytes of the pool (16-aligned); NULL when they do not fit. The need is counted
 * on (view_bytes) either way, so a view that does not fit still learns what it needs. */
static void *take(rlt_ctx *L, size_t n)
{
    size_t at = (L->view_bytes + 15u) & ~(size_t)15u;
    L->view_bytes = at + n;
    if (at + n > L->pool_bytes)
        return NULL;
    L->pool_used = at + n;
    return L->pool + at;
}

static void fail(rlt_ctx *L, const char *why)
{
    if (!L->failed || strcmp(L->why, why) != 0)
        L->why_new = 1;
    snprintf(L->why, sizeof L->why, "%s", why);
    L->failed = 1;
}

static void read_rows(GLuint fbo, int att, uint32_t w, uint32_t y0, uint32_t n, float *dst)
{
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    glReadBuffer((GLenum)(GL_COLOR_ATTACHMENT0 + att));
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, (GLint)y0, (GLsizei)w, (GLsizei)n, GL_RGBA, GL_FLOAT, dst);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
}

/* Each renderer tile's caches, in cache order (the order write_entries gives the
 * shader), from the renderer's binning (cache-major list and counts). */
static int tile_caches(rlt_ctx *L)
{
    const rnd_ctx *r = L->r;
    size_t nt = (size_t)L->tx * L->ty, k = 0;
    L->bidx = take(L, (size_t)r->list_used * sizeof(uint32_t) + 4);
    if (L->bidx == NULL)
        return 0;
    for (size_t t = 0; t < nt; t++) {
        L->btab[2 * t] = r->tile_tab[2 * t];
        L->btab[2 * t + 1] = r->tile_tab[2 * t + 1];
        L->cursor[t] = 0;
    }
    for (uint32_t c = 0; c < r->ncaches; c++)
        for (uint32_t j = 0; j < r->ccount[c]; j++) {
            uint32_t t = r->list[k++];
            L->bidx[L->btab[2 * t] + L->cursor[t]++] = c;
        }
    return 1;
}

/* The tiled shader's weights at one pixel (position x, eye-facing normal and part key nw)
 * for the n caches idx, into w: fs_tiled's rule (interp_at_seen's, with the caches'
 * reach), normalised over the
 * caches of the pixel's part and side; else of any part on that side; else (a pixel seeing
 * into a closed pocket through a crack) those in reach facing the eye, by their cosine to it. */
static void pixel_weights(const lux_venue *v, const double eye[3], const float x[4],
                          const float nw[4], const uint32_t *idx, uint32_t n, float *w)
{
    float sum[3] = {0, 0, 0};
    uint8_t set[RLT_MAXE];
    const float sg = (float)INTERP_SIGMA;
    float ve[3] = {(float)eye[0] - x[0], (float)eye[1] - x[1], (float)eye[2] - x[2]};
    float vl = sqrtf(ve[0] * ve[0] + ve[1] * ve[1] + ve[2] * ve[2]);
    for (int k = 0; k < 3; k++)
        ve[k] = vl > 0.0f ? ve[k] / vl : 0.0f;
    for (uint32_t e = 0; e < n; e++) {
        const lux_cache *c = &v->caches[idx[e]];
        w[e] = 0;
        set[e] = 3;
        float cs = c->n[0] * nw[0] + c->n[1] * nw[1] + c->n[2] * nw[2];
        float ce = c->n[0] * ve[0] + c->n[1] * ve[1] + c->n[2] * ve[2];
        if (x[3] == 0.0f || (cs <= 0.0f && ce <= 0.0f))
            continue;
        float dd[3] = {x[0] - c->p[0], x[1] - c->p[1], x[2] - c->p[2]};
        float dn = dd[0] * c->n[0] + dd[1] * c->n[1] + dd[2] * c->n[2], q2 = 0;
        for (int k = 0; k < 3; k++) {
            float q = dd[k] + sg * dn * c->n[k];
            q2 += q * q;
        }
        float tt = sqrtf(q2) / c->r;
        if (tt >= 1.0f)
            continue;
        float kk = 2.0f * tt * tt * tt - 3.0f * tt * tt + 1.0f;
        kk = kk > 0.0f ? kk : 0.0f; /* rounding near tt = 1; from_half takes values >= 0 */
        /* the reach rule (interp_reach, which fs_tiled mirrors) */
        kk *= (float)interp_reach(c, v->cache_reach ? v->cache_reach + (size_t)idx[e] * LUX_REACH_DIRS
                                                    : NULL, x);
        if (cs <= 0.0f) {
            set[e] = 2;
            w[e] = kk * ce * ce;
        } else {
            set[e] = (float)parts_cache_key(v, idx[e]) == nw[3] ? 0 : 1;
            w[e] = kk * cs * cs;
        }
        sum[set[e]] += w[e];
    }
    int use = sum[0] > 0.0f ? 0 : sum[1] > 0.0f ? 1 : 2;
    for (uint32_t e = 0; e < n; e++)
        w[e] = set[e] == use && sum[use] > 0.0f ? w[e] / sum[use] : 0.0f;
}

/* Where pixel (px, py) of a renderer tile of side ts sits in its accumulators and weights:
 * the tile's 8 x 8 subtiles one after another, each row-major. */
static size_t sub_index(uint32_t ts, uint32_t px, uint32_t py)
{
    uint32_t ns = ts / RLT_TILE;
    return ((size_t)(py / RLT_TILE) * ns + px / RLT_TILE) * RLT_TILE * RLT_TILE +
           (py % RLT_TILE) * RLT_TILE + px % RLT_TILE;
}

/* Blend weights per renderer tile and pixel, rho/pi and the mask, from the G-buffer read
 * back strip by strip (positions into the renderer's strip, normals into ours). */
static int blend_weights(rlt_ctx *L)
{
    rnd_ctx *r = L->r;
    const lux_venue *v = r->venue;
    uint32_t ts = L->ts, w = L->w, h = L->h;
    size_t tpx = (size_t)ts * ts;
    L->bw = take(L, (size_t)r->list_used * tpx * sizeof(uint16_t) + 16);
    if (L->bw == NULL)
        return 0;
    float wt[RLT_MAXE];
    uint32_t rows = h < RND_STRIP ? h : RND_STRIP; /* a multiple of ts when h >= 64 */
    for (uint32_t y0 = 0; y0 < h; y0 += rows) {
        uint32_t k = h - y0 < rows ? h - y0 : rows;
        read_rows(r->fbo_g, 0, w, y0, k, r->strip);
        read_rows(r->fbo_g, 1, w, y0, k, L->nrm);
        for (uint32_t ty = y0 / ts; ty * ts < y0 + k; ty++)
            for (uint32_t tx = 0; tx < L->tx; tx++) {
                size_t t = (size_t)ty * L->tx + tx;
                uint32_t off = L->btab[2 * t], n = L->btab[2 * t + 1];
                for (uint32_t py = 0; py < ts; py++)
                    for (uint32_t px = 0; px < ts; px++) {
                        uint32_t x = tx * ts + px, y = ty * ts + py;
                        int in = x < w && y >= y0 && y < y0 + k;
                        size_t i = (size_t)(y - y0) * w + x;
                        if (in)
                            pixel_weights(v, L->cam.eye, r->strip + 4 * i, L->nrm + 4 * i, L->bidx + off,
                                          n, wt);
                        size_t sub = sub_index(ts, px, py);
                        for (uint32_t e = 0; e < n; e++)
                            L->bw[(size_t)(off + e) * tpx + sub] = in ? to_half(wt[e]) : 0;
                    }
            }
        for (uint32_t i = 0; i < k * w; i++)
            L->mask[(size_t)y0 * w + i] = r->strip[4 * (size_t)i + 3] != 0.0f;
        read_rows(r->fbo_g, 2, w, y0, k, r->strip);
        for (uint32_t i = 0; i < k * w; i++)
            for (int c = 0; c < 3; c++)
                L->rho[3 * ((size_t)y0 * w + i) + (size_t)c] =
                    L->mask[(size_t)y0 * w + i] ? r->strip[4 * (size_t)i + (size_t)c] * INV_PI
                                                : 0.0f;
    }
    return 1;
}

/* The blocks of one split pass (lums[k] in channel k) from the output image. */
static void keep_blocks(rlt_ctx *L, const uint32_t *lums, uint32_t n, size_t *missing)
{
    rnd_ctx *r = L->r;
    uint32_t w = L->w, h = L->h, bx = (w + RLT_TILE - 1) / RLT_TILE;
    uint32_t rows = h < RND_STRIP ? h : RND_STRIP;
    for (uint32_t y0 = 0; y0 < h; y0 += rows) {
        uint32_t k = h - y0 < rows ? h - y0 : rows;
        read_rows(r->fbo_out, 0, w, y0, k, r->strip);
        for (uint32_t ty = y0 / RLT_TILE; ty * RLT_TILE < y0 + k; ty++)
            for (uint32_t tx = 0; tx < bx; tx++)
                for (uint32_t c = 0; c < n; c++) {
                    float mx = 0;
                    for (uint32_t py = 0; py < RLT_TILE; py++)
                        for (uint32_t px = 0; px < RLT_TILE; px++) {
                            uint32_t x = tx * RLT_TILE + px, y = ty * RLT_TILE + py;
                            if (x >= w || y >= y0 + k)
                                continue;
                            float f = r->strip[4 * ((size_t)(y - y0) * w + x) + c];
                            mx = f > mx ? f : mx;
                        }
                    if (!(mx > 0))
                        continue;
                    rlt_dblock *b = take(L, sizeof *b);
                    if (b == NULL) {
                        ++*missing;
                        continue;
                    }
                    if (L->nblk == 0)
                        L->blk = b;
                    L->nblk++;
                    b->tile = ty * bx + tx;
                    b->lum = (uint16_t)lums[c];
                    b->pad = 0;
                    b->pad2 = 0;
                    b->scale = mx;
                    for (uint32_t py = 0; py < RLT_TILE; py++)
                        for (uint32_t px = 0; px < RLT_TILE; px++) {
                            uint32_t x = tx * RLT_TILE + px, y = ty * RLT_TILE + py;
                            float f = x < w && y < y0 + k
                                          ? r->strip[4 * ((size_t)(y - y0) * w + x) + c] : 0.0f;
                            b->v[py * RLT_TILE + px] = to_half(f / mx);
                        }
                }
    }
}

/* f_j of every luminaire with a map, three a pass. */
static lux_status direct_blocks(rlt_ctx *L, int *room, lux_diag *d)
{
    const rdir_ctx *D = L->D;
    uint32_t lums[3], n = 0;
    L->nblk = 0;
    L->blk = NULL;
    L->passes = 0;
    size_t missing = 0;
    for (uint32_t j = 0; j <= D->nlum; j++) {
        if (j < D->nlum && D->slot[j] >= 0)
            lums[n++] = j;
        if (n == 3 || (j == D->nlum && n > 0)) {
            lux_status st = rdir_shade_split(L->D, lums, n, d);
            if (st != LUX_OK)
                return st;
            L->passes++;
            keep_blocks(L, lums, n, &missing);
            n = 0;
        }
    }
    if (missing > 0)
        *room = 0;
    return LUX_OK;
}

/* The blocks in order of their tile: bstart[t] .. bstart[t + 1] in bord. 0: no room. */
static int sort_blocks(rlt_ctx *L)
{
    uint32_t bx = (L->w + RLT_TILE - 1) / RLT_TILE, by = (L->h + RLT_TILE - 1) / RLT_TILE;
    size_t nt = (size_t)bx * by;
    L->bord = take(L, (size_t)L->nblk * sizeof(uint32_t) + 4);
    if (L->bord == NULL)
        return 0;
    memset(L->bstart, 0, (nt + 1) * sizeof(uint32_t));
    for (uint32_t b = 0; b < L->nblk; b++)
        L->bstart[L->blk[b].tile + 1]++;
    for (size_t t = 0; t < nt; t++) {
        L->bstart[t + 1] += L->bstart[t];
        L->cursor[t] = L->bstart[t];
    }
    for (uint32_t b = 0; b < L->nblk; b++)
        L->bord[L->cursor[L->blk[b].tile]++] = b;
    return 1;
}

static lux_status build(rlt_ctx *L, const view_cam *cam, const rnd_frame *f, lux_diag *d)
{
    rnd_ctx *r = L->r;
    double t0 = now_ms();
    L->builds++;
    L->valid = 0;
    L->failed = 0;
    L->pool_used = 0;
    L->view_bytes = 0;
    L->cam = *cam;
    L->venue = r->venue;
    L->maps_gen = L->D->generation;
    /* the cache-only frame: G-buffer, tile bounds and lists for this view */
    rnd_frame fc = *f;
    fc.direct_levels = NULL;
    fc.levels = NULL;
    L->building = 1;
    lux_status st = rnd_render(r, cam, &fc, d);
    L->building = 0;
    if (st != LUX_OK)
        return st;
    if (!r->last_tiled) {
        fail(L, "relight: the view's caches do not bin into tiles; full per-pixel path");
        return LUX_OK;
    }
    L->w = r->w, L->h = r->h, L->ts = r->frame_tile, L->tx = r->tiles_x, L->ty = r->tiles_y;
    int longest = 0;
    for (size_t t = 0; t < (size_t)L->tx * L->ty; t++)
        longest = r->tile_tab[2 * t + 1] > RLT_MAXE ? 1 : longest;
    if (longest || (size_t)L->ts * L->ts > RLT_MAXTPX) {
        fail(L, "relight: a tile blends more caches than the cache holds; full per-pixel path");
        return LUX_OK;
    }
    int room = tile_caches(L);
    room = room ? blend_weights(L) : (take(L, (size_t)r->list_used * L->ts * L->ts * 2 + 16), 0);
    st = direct_blocks(L, &room, d); /* when out of room: only counting what it needs */
    if (st != LUX_OK)
        return st;
    room = room && sort_blocks(L);
    st = rnd_gl_check("relight cache build", d);
    if (st != LUX_OK)
        return st;
    L->build_ms = now_ms() - t0;
    if (!room) {
        char why[200];
        snprintf(why, sizeof why,
                 "relight cache: this view needs %.1f MiB, the block holds %.1f MiB; "
                 "full per-pixel path", (double)L->view_bytes / 1048576.0,
                 (double)L->pool_bytes / 1048576.0);
        fail(L, why);
        return LUX_OK;
    }
    L->valid = 1;
    return LUX_OK;
}

/* a += s x f over 64 pixels, f the fp16 values h >= 0 (from_half's shift, whole arrays at
 * a time and a fixed count: the loops vectorise). */
static inline void axpy64(float *restrict a0, float *restrict a1, float *restrict a2,
                          const uint16_t *restrict h, float s0, float s1, float s2)
{
    uint32_t u[RLT_TILE * RLT_TILE];
    float f[RLT_TILE * RLT_TILE];
    for (uint32_t i = 0; i < RLT_TILE * RLT_TILE; i++)
        u[i] = (uint32_t)h[i] << 13;
    memcpy(f, u, sizeof f);
    for (uint32_t i = 0; i < RLT_TILE * RLT_TILE; i++) {
        float x = f[i] * 0x1p112f;
        a0[i] += x * s0;
        a1[i] += x * s1;
        a2[i] += x * s2;
    }
}

/* One renderer tile (TX, TY) of the frame: the caches' blend of E and each lit
 * luminaire's blocks into planar accumulators, then x rho/pi into lin, with the mask and
 * luminance of its pixels. acc: 3 x RLT_MAXTPX floats. */
static void shade_tile(rlt_ctx *L, const float *E, uint32_t nch, uint32_t ncaches,
                       uint32_t TX, uint32_t TY, float *acc)
{
    rnd_ctx *r = L->r;
    uint32_t ts = L->ts, ns = ts / RLT_TILE, w = L->w, h = L->h;
    uint32_t bx = (w + RLT_TILE - 1) / RLT_TILE, by = (h + RLT_TILE - 1) / RLT_TILE;
    size_t tpx = (size_t)ts * ts, t = (size_t)TY * L->tx + TX;
    float *a0 = acc, *a1 = acc + tpx, *a2 = acc + 2 * tpx;
    memset(acc, 0, 3 * tpx * sizeof(float));
    uint32_t off = L->btab[2 * t], n = L->btab[2 * t + 1];
    for (uint32_t e = 0; e < n; e++) {
        uint32_t c = L->bidx[off + e];
        float v0 = E[c], v1 = nch == 3 ? E[ncaches + c] : v0;
        float v2 = nch == 3 ? E[2 * (size_t)ncaches + c] : v0;
        const uint16_t *wp = L->bw + (size_t)(off + e) * tpx;
        for (size_t k = 0; k < tpx; k += RLT_TILE * RLT_TILE)
            axpy64(a0 + k, a1 + k, a2 + k, wp + k, v0, v1, v2);
    }
    for (uint32_t sy = 0; sy < ns; sy++)
        for (uint32_t sx = 0; sx < ns; sx++) {
            uint32_t X8 = TX * ns + sx, Y8 = TY * ns + sy;
            if (X8 >= bx || Y8 >= by)
                continue;
            size_t t8 = (size_t)Y8 * bx + X8, k = ((size_t)sy * ns + sx) * RLT_TILE * RLT_TILE;
            for (uint32_t q = L->bstart[t8]; q < L->bstart[t8 + 1]; q++) {
                const rlt_dblock *b = &L->blk[L->bord[q]];
                const float *lc = L->lc + 3 * (size_t)b->lum;
                if (lc[0] == 0.0f && lc[1] == 0.0f && lc[2] == 0.0f)
                    continue;
                axpy64(a0 + k, a1 + k, a2 + k, b->v, lc[0] * b->scale, lc[1] * b->scale,
                       lc[2] * b->scale);
            }
        }
    for (uint32_t py = 0; py < ts && TY * ts + py < h; py++)
        for (uint32_t px = 0; px < ts && TX * ts + px < w; px++) {
            size_t i = (size_t)(TY * ts + py) * w + TX * ts + px, k = sub_index(ts, px, py);
            float *o = L->lin + 3 * i;
            const float *q = L->rho + 3 * i;
            o[0] = a0[k] * q[0], o[1] = a1[k] * q[1], o[2] = a2[k] * q[2];
            r->mask[i] = L->mask[i];
            r->lum[i] = L->mask[i] ? (float)tm_luminance(o) : 0.0f;
        }
}

/* The frame from the cache: light, reflectance, luminance, tone mapping. */
static lux_status composite(rlt_ctx *L, const rnd_frame *f, lux_diag *d)
{
    rnd_ctx *r = L->r;
    const rdir_ctx *D = L->D;
    const lux_venue *v = r->venue;
    for (uint32_t j = 0; j < L->nlum; j++) {
        double lv = f->direct_levels[j];
        float *lc = L->lc + 3 * (size_t)j;
        lc[0] = lc[1] = lc[2] = 0;
        if (!(lv > 0))
            continue;
        if (D->slot[j] < 0)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                                "luminaire %s is lit but has no shadow map", v->lum[j].name);
        for (int c = 0; c < 3; c++)
            lc[c] = (float)lv * (D->nch3 ? v->lum[j].color[c] : 1.0f);
    }
    size_t n = (size_t)L->w * L->h;
    double t0 = now_ms();
    for (uint32_t ty = 0; ty < L->ty; ty++)
        for (uint32_t tx = 0; tx < L->tx; tx++)
            shade_tile(L, f->E, v->nchannels, v->ncaches, tx, ty, L->acc);
    r->w = L->w;
    r->h = L->h;
    double t1 = now_ms();
    r->tm.log_avg = tm_log_average(r->lum, n, 1, r->mask);
    double t2 = now_ms();
    static const uint8_t bg[3] = {20, 20, 24};
    tm_map(&r->tm, L->lin, 3, r->mask, n, bg, r->rgb);
    double t3 = now_ms();
    L->ms_sum = t1 - t0, L->ms_logavg = t2 - t1, L->ms_map = t3 - t2;
    return LUX_OK;
}

int rlt_holds(const rlt_ctx *L, const view_cam *cam)
{
    return L->valid && memcmp(&L->cam, cam, sizeof *cam) == 0 &&
           L->venue == (const void *)L->r->venue && L->maps_gen == L->D->generation;
}

uint32_t rlt_weights_at(const rlt_ctx *L, uint32_t x, uint32_t y, uint32_t max, uint32_t *idx,
                        double *w)
{
    uint32_t ts = L->ts, k = 0;
    size_t tpx = (size_t)ts * ts, t = (size_t)(y / ts) * L->tx + x / ts;
    size_t sub = sub_index(ts, x % ts, y % ts);
    uint32_t off = L->btab[2 * t], n = L->btab[2 * t + 1];
    for (uint32_t e = 0; e < n; e++) {
        uint16_t h = L->bw[(size_t)(off + e) * tpx + sub];
        if (h == 0)
            continue;
        if (k == max)
            return max + 1;
        idx[k] = L->bidx[off + e];
        w[k] = (double)from_half(h);
        k++;
    }
    return k;
}

lux_status rlt_frame(rlt_ctx *L, const view_cam *cam, const rnd_frame *f, int *done,
                     lux_diag *d)
{
    *done = 0;
    if (L->building)
        return LUX_OK;
    int same = (L->valid || L->failed) && memcmp(&L->cam, cam, sizeof *cam) == 0 &&
               L->venue == (const void *)L->r->venue && L->maps_gen == L->D->generation;
    if (!same) {
        lux_status st = build(L, cam, f, d);
        if (st != LUX_OK)
            return st;
    }
    if (!L->valid)
        return LUX_OK;
    double t0 = now_ms();
    lux_status st = composite(L, f, d);
    if (st != LUX_OK)
        return st;
    L->r->ms_gbuffer = 0;
    L->r->ms_shade = L->ms_sum; /* the sums; post: the tone mapping */
    L->r->ms_post = now_ms() - t0 - L->ms_sum;
    L->r->relit = 1;
    *done = 1;
    return LUX_OK;
}

int rlt_pixel(const rlt_ctx *L, uint32_t x, uint32_t y, float rgba[4])
{
    if (x >= L->w || y >= L->h)
        return 0;
    size_t i = (size_t)y * L->w + x;
    for (int c = 0; c < 3; c++)
        rgba[c] = L->lin[3 * i + (size_t)c];
    rgba[3] = L->mask[i] ? 1.0f : 0.0f;
    return L->mask[i];
}
