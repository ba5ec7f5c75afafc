/* Iso-lux pictures: see isolux.h. The font is the classic 5x7 column font (bit 0 at the
 * top, bit 7 for descenders) for ASCII 32..126. */
#include "isolux.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../core/gridlux.h"

static const uint8_t font5x8[95][5] = {
    {0x00,0x00,0x00,0x00,0x00},{0x00,0x00,0x5F,0x00,0x00},{0x00,0x07,0x00,0x07,0x00},
    {0x14,0x7F,0x14,0x7F,0x14},{0x24,0x2A,0x7F,0x2A,0x12},{0x23,0x13,0x08,0x64,0x62},
    {0x36,0x49,0x56,0x20,0x50},{0x00,0x08,0x07,0x03,0x00},{0x00,0x1C,0x22,0x41,0x00},
    {0x00,0x41,0x22,0x1C,0x00},{0x2A,0x1C,0x7F,0x1C,0x2A},{0x08,0x08,0x3E,0x08,0x08},
    {0x00,0x80,0x70,0x30,0x00},{0x08,0x08,0x08,0x08,0x08},{0x00,0x00,0x60,0x60,0x00},
    {0x20,0x10,0x08,0x04,0x02},{0x3E,0x51,0x49,0x45,0x3E},{0x00,0x42,0x7F,0x40,0x00},
    {0x72,0x49,0x49,0x49,0x46},{0x21,0x41,0x49,0x4D,0x33},{0x18,0x14,0x12,0x7F,0x10},
    {0x27,0x45,0x45,0x45,0x39},{0x3C,0x4A,0x49,0x49,0x31},{0x41,0x21,0x11,0x09,0x07},
    {0x36,0x49,0x49,0x49,0x36},{0x46,0x49,0x49,0x29,0x1E},{0x00,0x00,0x14,0x00,0x00},
    {0x00,0x40,0x34,0x00,0x00},{0x00,0x08,0x14,0x22,0x41},{0x14,0x14,0x14,0x14,0x14},
    {0x00,0x41,0x22,0x14,0x08},{0x02,0x01,0x59,0x09,0x06},{0x3E,0x41,0x5D,0x59,0x4E},
    {0x7C,0x12,0x11,0x12,0x7C},{0x7F,0x49,0x49,0x49,0x36},{0x3E,0x41,0x41,0x41,0x22},
    {0x7F,0x41,0x41,0x41,0x3E},{0x7F,0x49,0x49,0x49,0x41},{0x7F,0x09,0x09,0x09,0x01},
    {0x3E,0x41,0x41,0x51,0x73},{0x7F,0x08,0x08,0x08,0x7F},{0x00,0x41,0x7F,0x41,0x00},
    {0x20,0x40,0x41,0x3F,0x01},{0x7F,0x08,0x14,0x22,0x41},{0x7F,0x40,0x40,0x40,0x40},
    {0x7F,0x02,0x1C,0x02,0x7F},{0x7F,0x04,0x08,0x10,0x7F},{0x3E,0x41,0x41,0x41,0x3E},
    {0x7F,0x09,0x09,0x09,0x06},{0x3E,0x41,0x51,0x21,0x5E},{0x7F,0x09,0x19,0x29,0x46},
    {0x26,0x49,0x49,0x49,0x32},{0x03,0x01,0x7F,0x01,0x03},{0x3F,0x40,0x40,0x40,0x3F},
    {0x1F,0x20,0x40,0x20,0x1F},{0x3F,0x40,0x38,0x40,0x3F},{0x63,0x14,0x08,0x14,0x63},
    {0x03,0x04,0x78,0x04,0x03},{0x61,0x59,0x49,0x4D,0x43},{0x00,0x7F,0x41,0x41,0x41},
    {0x02,0x04,0x08,0x10,0x20},{0x00,0x41,0x41,0x41,0x7F},{0x04,0x02,0x01,0x02,0x04},
    {0x40,0x40,0x40,0x40,0x40},{0x00,0x03,0x07,0x08,0x00},{0x20,0x54,0x54,0x78,0x40},
    {0x7F,0x28,0x44,0x44,0x38},{0x38,0x44,0x44,0x44,0x28},{0x38,0x44,0x44,0x28,0x7F},
    {0x38,0x54,0x54,0x54,0x18},{0x00,0x08,0x7E,0x09,0x02},{0x18,0xA4,0xA4,0x9C,0x78},
    {0x7F,0x08,0x04,0x04,0x78},{0x00,0x44,0x7D,0x40,0x00},{0x20,0x40,0x40,0x3D,0x00},
    {0x7F,0x10,0x28,0x44,0x00},{0x00,0x41,0x7F,0x40,0x00},{0x7C,0x04,0x78,0x04,0x78},
    {0x7C,0x08,0x04,0x04,0x78},{0x38,0x44,0x44,0x44,0x38},{0xFC,0x18,0x24,0x24,0x18},
    {0x18,0x24,0x24,0x18,0xFC},{0x7C,0x08,0x04,0x04,0x08},{0x48,0x54,0x54,0x54,0x24},
    {0x04,0x04,0x3F,0x44,0x24},{0x3C,0x40,0x40,0x20,0x7C},{0x1C,0x20,0x40,0x20,0x1C},
    {0x3C,0x40,0x30,0x40,0x3C},{0x44,0x28,0x10,0x28,0x44},{0x4C,0x90,0x90,0x90,0x7C},
    {0x44,0x64,0x54,0x4C,0x44},{0x00,0x08,0x36,0x41,0x00},{0x00,0x00,0x77,0x00,0x00},
    {0x00,0x41,0x36,0x08,0x00},{0x02,0x01,0x02,0x04,0x02}};

/* Band colours, dark blue through green and yellow to red and white: each distinct. */
static const uint8_t palette[ISO_MAX_BANDS][3] = {
    {30, 40, 140},  {40, 90, 200},  {40, 160, 220}, {40, 190, 160}, {70, 180, 70},
    {150, 200, 50}, {230, 220, 50}, {245, 170, 40}, {235, 110, 40}, {210, 50, 50},
    {200, 60, 160}, {245, 235, 245}};

static const uint8_t line_rgb[3] = {12, 12, 12};

void iso_scale_auto(iso_scale *s, double emax)
{
    static const double mult[4] = {1, 2, 2.5, 5};
    s->step = 1;
    s->nbands = 2;
    if (!(emax > 0) || !isfinite(emax))
        return;
    double p = pow(10.0, floor(log10(emax / 10.0)));
    for (int guard = 0; guard < 8; guard++, p *= 10)
        for (int k = 0; k < 4; k++) {
            double st = mult[k] * p;
            if (emax / st <= 10.0) {
                s->step = st;
                s->nbands = (int)ceil(emax / st - 1e-9); /* the open top band holds emax */
                if (s->nbands < 2)
                    s->nbands = 2;
                if (s->nbands > ISO_MAX_BANDS)
                    s->nbands = ISO_MAX_BANDS;
                return;
            }
        }
}

int iso_band(const iso_scale *s, double e)
{
    if (!(e > 0))
        return 0;
    double k = floor(e / s->step);
    return k >= s->nbands - 1 ? s->nbands - 1 : (int)k;
}

/* Band k of n picks palette entries spread over the whole palette. */
static int pal_index(int k, int n)
{
    if (n <= 1)
        return 0;
    return (int)lround((double)k * (ISO_MAX_BANDS - 1) / (double)(n - 1));
}

void iso_band_rgb(int k, int n, uint8_t rgb[3])
{
    memcpy(rgb, palette[pal_index(k, n)], 3);
}

int iso_rgb_band(const uint8_t rgb[3], int n)
{
    for (int k = 0; k < n; k++)
        if (memcmp(rgb, palette[pal_index(k, n)], 3) == 0)
            return k;
    return -1;
}

void iso_paint(uint8_t *rgb, uint32_t w, uint32_t h, const float *lux, const uint8_t *mask,
               const iso_scale *s)
{
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            size_t i = (size_t)y * w + x;
            if (!mask[i])
                continue;
            int b = iso_band(s, lux[i]);
            int edge = (x + 1 < w && mask[i + 1] && iso_band(s, lux[i + 1]) != b) ||
                       (y + 1 < h && mask[i + w] && iso_band(s, lux[i + w]) != b);
            if (edge)
                memcpy(rgb + 3 * i, line_rgb, 3);
            else
                iso_band_rgb(b, s->nbands, rgb + 3 * i);
        }
}

static void fill(uint8_t *rgb, uint32_t w, uint32_t h, int x0, int y0, int x1, int y1,
                 const uint8_t col[3])
{
    for (int y = y0 < 0 ? 0 : y0; y < y1 && y < (int)h; y++)
        for (int x = x0 < 0 ? 0 : x0; x < x1 && x < (int)w; x++)
            memcpy(rgb + 3 * ((size_t)y * w + (size_t)x), col, 3);
}

int iso_text_width(const char *text, int zoom)
{
    return (int)strlen(text) * 6 * zoom;
}

void iso_text(uint8_t *rgb, uint32_t w, uint32_t h, int x, int y, const char *text,
              const uint8_t col[3], int zoom)
{
    for (const char *c = text; *c; c++, x += 6 * zoom) {
        int ch = (unsigned char)*c;
        if (ch < 32 || ch > 126)
            ch = '?';
        const uint8_t *g = font5x8[ch - 32];
        for (int cx = 0; cx < 5; cx++)
            for (int cy = 0; cy < 8; cy++)
                if (g[cx] >> cy & 1)
                    fill(rgb, w, h, x + cx * zoom, y + cy * zoom, x + (cx + 1) * zoom,
                         y + (cy + 1) * zoom, col);
    }
}

/* "%g" trimmed for labels. */
static void fmt_lux(char *out, size_t cap, double v)
{
    snprintf(out, cap, "%g", v);
}

void iso_legend(uint8_t *rgb, uint32_t w, uint32_t h, const iso_scale *s, const char *title)
{
    static const uint8_t bg[3] = {250, 250, 250}, fg[3] = {20, 20, 20};
    const int z = w >= 900 ? 2 : 1, row = 11 * z, sw = 16 * z, pad = 6 * z;
    char lab[ISO_MAX_BANDS][64];
    int tw = iso_text_width(title, z);
    for (int k = 0; k < s->nbands; k++) {
        char a[24], b[24];
        fmt_lux(a, sizeof a, k * s->step);
        fmt_lux(b, sizeof b, (k + 1) * s->step);
        if (k == s->nbands - 1)
            snprintf(lab[k], sizeof lab[k], "> %s lx", a);
        else
            snprintf(lab[k], sizeof lab[k], "%s - %s lx", a, b);
        int lw = sw + pad + iso_text_width(lab[k], z);
        tw = lw > tw ? lw : tw;
    }
    char st[64];
    snprintf(st, sizeof st, "step %g lx", s->step);
    tw = iso_text_width(st, z) > tw ? iso_text_width(st, z) : tw;
    int bw = tw + 2 * pad, bh = (s->nbands + 2) * row + 2 * pad;
    int x0 = (int)w - bw - pad, y0 = (int)h - bh - pad;
    fill(rgb, w, h, x0 - 1, y0 - 1, x0 + bw + 1, y0 + bh + 1, fg);
    fill(rgb, w, h, x0, y0, x0 + bw, y0 + bh, bg);
    iso_text(rgb, w, h, x0 + pad, y0 + pad, title, fg, z);
    for (int k = s->nbands - 1, r = 1; k >= 0; k--, r++) {
        uint8_t c[3];
        iso_band_rgb(k, s->nbands, c);
        int y = y0 + pad + r * row;
        fill(rgb, w, h, x0 + pad, y, x0 + pad + sw, y + row - 2 * z, c);
        iso_text(rgb, w, h, x0 + pad + sw + pad, y + z, lab[k], fg, z);
    }
    iso_text(rgb, w, h, x0 + pad, y0 + pad + (s->nbands + 1) * row, st, fg, z);
}

static void dot(uint8_t *rgb, uint32_t w, uint32_t h, int cx, int cy, int r,
                const uint8_t col[3])
{
    for (int y = cy - r - 1; y <= cy + r + 1; y++)
        for (int x = cx - r - 1; x <= cx + r + 1; x++) {
            if (x < 0 || y < 0 || x >= (int)w || y >= (int)h)
                continue;
            int d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
            if (d2 <= r * r)
                memcpy(rgb + 3 * ((size_t)y * w + (size_t)x), col, 3);
            else if (d2 <= (r + 1) * (r + 1))
                memcpy(rgb + 3 * ((size_t)y * w + (size_t)x), line_rgb, 3);
        }
}

uint32_t iso_points(uint8_t *rgb, const view_cam *cam, const lux_venue *v, const lux_grid *g,
                    const double *e, const iso_scale *s,
                    int (*visible)(void *ctx, double px, double py, double depth), void *ctx)
{
    uint32_t n = 0;
    const int r = cam->w >= 900 ? 4 : 2;
    for (uint32_t k = 0; k < g->npoints; k++) {
        const float *pf = &v->gp_pos[3 * ((size_t)g->first + k)];
        double p[3] = {pf[0], pf[1], pf[2]}, px, py, z;
        if (!view_project(cam, p, &px, &py, &z) || px < 0 || py < 0 || px >= cam->w ||
            py >= cam->h)
            continue;
        double dd = sqrt((p[0] - cam->eye[0]) * (p[0] - cam->eye[0]) +
                         (p[1] - cam->eye[1]) * (p[1] - cam->eye[1]) +
                         (p[2] - cam->eye[2]) * (p[2] - cam->eye[2]));
        if (visible != NULL && !visible(ctx, px, py, dd))
            continue;
        uint8_t c[3];
        iso_band_rgb(iso_band(s, e[k]), s->nbands, c);
        dot(rgb, cam->w, cam->h, (int)px, (int)py, r, c);
        n++;
    }
    return n;
}

/* 2D layout coordinates of grid point q (see iso_plan). */
static void plan_uv(const lux_venue *v, const lux_grid *g, const unsigned ax[3], uint32_t q,
                    double uv[2])
{
    const float *p = &v->gp_pos[3 * ((size_t)g->first + q)];
    if (g->kind == LUX_GRID_VERTICAL) {
        const float *a = &v->gp_pos[3 * (size_t)g->first];
        const float *b = &v->gp_pos[3 * ((size_t)g->first + g->npoints - 1)];
        double d0 = b[ax[0]] - a[ax[0]], d1 = b[ax[1]] - a[ax[1]], l = sqrt(d0 * d0 + d1 * d1);
        if (!(l > 0))
            d0 = 1, d1 = 0, l = 1;
        uv[0] = ((p[ax[0]] - a[ax[0]]) * d0 + (p[ax[1]] - a[ax[1]]) * d1) / l;
        uv[1] = -(double)p[ax[2]];
    } else {
        uv[0] = p[ax[0]];
        uv[1] = ax[1] == ax[2] ? -(double)p[ax[1]] : p[ax[1]]; /* up is drawn upwards */
    }
}

/* Points per row of a lattice grid (plane, vertical), 0 when it is not one. */
static uint32_t lattice_row(const lux_venue *v, const lux_grid *g, const unsigned ax[3])
{
    if (g->kind == LUX_GRID_SURFACE)
        return 0;
    unsigned rowax = g->kind == LUX_GRID_PLANE ? ax[1] : ax[2];
    const float *p0 = &v->gp_pos[3 * (size_t)g->first];
    uint32_t n0 = 0;
    while (n0 < g->npoints && v->gp_pos[3 * ((size_t)g->first + n0) + rowax] == p0[rowax])
        n0++;
    return n0 > 0 && g->npoints % n0 == 0 ? n0 : 0;
}

void iso_plan(uint8_t *rgb, uint32_t w, uint32_t h, float *lux, uint8_t *mask,
              const lux_venue *v, const lux_grid *g, const double *e, const iso_scale *s,
              const char *title)
{
    static const uint8_t fg[3] = {20, 20, 20};
    memset(rgb, 255, 3 * (size_t)w * h);
    memset(mask, 0, (size_t)w * h);
    if (g->npoints == 0)
        return;
    unsigned ax[3];
    grid_plan_axes(v->up, ax);
    ax[2] = v->up;
    if (g->kind == LUX_GRID_SURFACE) { /* drop the mean normal's largest axis */
        double n[3] = {0, 0, 0};
        for (uint32_t q = 0; q < g->npoints; q++)
            for (int k = 0; k < 3; k++)
                n[k] += v->gp_nrm[3 * ((size_t)g->first + q) + (size_t)k];
        unsigned big = fabs(n[0]) >= fabs(n[1]) && fabs(n[0]) >= fabs(n[2]) ? 0u
                       : fabs(n[1]) >= fabs(n[2])                         ? 1u : 2u;
        if (big != v->up) {
            ax[0] = 3u - big - v->up; /* a wall: along it, and up (drawn upwards) */
            ax[1] = v->up;
        }
    }
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (uint32_t q = 0; q < g->npoints; q++) {
        double uv[2];
        plan_uv(v, g, ax, q, uv);
        for (int k = 0; k < 2; k++) {
            lo[k] = fmin(lo[k], uv[k]);
            hi[k] = fmax(hi[k], uv[k]);
        }
    }
    const double half = 0.5 * g->spacing;
    lo[0] -= half, lo[1] -= half, hi[0] += half, hi[1] += half;
    const int top = 28, m = 12, right = (int)w / 3 > 200 ? (int)w / 3 : 200;
    double aw = (double)w - right - 2 * m, ah = (double)h - top - m;
    if (aw < 10 || ah < 10)
        return;
    double sc = fmin(aw / (hi[0] - lo[0]), ah / (hi[1] - lo[1]));
    int px0 = m, py0 = top, pw = (int)((hi[0] - lo[0]) * sc), ph = (int)((hi[1] - lo[1]) * sc);
    uint32_t n0 = lattice_row(v, g, ax), n1 = n0 ? g->npoints / n0 : 0;
    double uv0[2], uvx[2], uvy[2];
    plan_uv(v, g, ax, 0, uv0);
    plan_uv(v, g, ax, n0 > 1 ? 1 : 0, uvx);
    plan_uv(v, g, ax, n1 > 1 ? n0 : 0, uvy);
    double du = n0 > 1 ? uvx[0] - uv0[0] : 1, dv = n1 > 1 ? uvy[1] - uv0[1] : 1;
    if (n0 > 0) { /* bilinear between the lattice points */
        for (int y = 0; y < ph; y++)
            for (int x = 0; x < pw; x++) {
                double u = lo[0] + (x + 0.5) / sc, vv = lo[1] + (y + 0.5) / sc;
                double a = (u - uv0[0]) / du, b = (vv - uv0[1]) / dv;
                a = fmin(fmax(a, 0), n0 - 1.0);
                b = fmin(fmax(b, 0), n1 - 1.0);
                uint32_t i0 = (uint32_t)a, j0 = (uint32_t)b;
                uint32_t i1 = i0 + 1 < n0 ? i0 + 1 : i0, j1 = j0 + 1 < n1 ? j0 + 1 : j0;
                double fa = a - i0, fb = b - j0;
                double val = (1 - fb) * ((1 - fa) * e[j0 * n0 + i0] + fa * e[j0 * n0 + i1]) +
                             fb * ((1 - fa) * e[j1 * n0 + i0] + fa * e[j1 * n0 + i1]);
                size_t i = (size_t)(py0 + y) * w + (size_t)(px0 + x);
                lux[i] = (float)val;
                mask[i] = 1;
            }
    } else { /* a cell of the spacing around each point */
        int r = (int)ceil(half * sc);
        for (uint32_t q = 0; q < g->npoints; q++) {
            double uv[2];
            plan_uv(v, g, ax, q, uv);
            int cx = px0 + (int)((uv[0] - lo[0]) * sc), cy = py0 + (int)((uv[1] - lo[1]) * sc);
            for (int y = cy - r; y < cy + r; y++)
                for (int x = cx - r; x < cx + r; x++)
                    if (x >= 0 && y >= 0 && x < (int)w && y < (int)h) {
                        lux[(size_t)y * w + (size_t)x] = (float)e[q];
                        mask[(size_t)y * w + (size_t)x] = 1;
                    }
        }
    }
    iso_paint(rgb, w, h, lux, mask, s);
    for (uint32_t q = 0; q < g->npoints && n0 > 0; q++) { /* the points themselves */
        double uv[2];
        plan_uv(v, g, ax, q, uv);
        int cx = px0 + (int)((uv[0] - lo[0]) * sc), cy = py0 + (int)((uv[1] - lo[1]) * sc);
        if (cx >= 0 && cy >= 0 && cx < (int)w && cy < (int)h)
            memcpy(rgb + 3 * ((size_t)cy * w + (size_t)cx), line_rgb, 3);
    }
    iso_text(rgb, w, h, m, 8, title, fg, 1);
    /* a scale bar of a round length and the axes, under the plan */
    double bar = pow(10.0, floor(log10(0.25 * (hi[0] - lo[0]))));
    if (bar * 5 <= 0.25 * (hi[0] - lo[0]))
        bar *= 5;
    else if (bar * 2 <= 0.25 * (hi[0] - lo[0]))
        bar *= 2;
    int by = py0 + ph + 8, bl = (int)(bar * sc);
    if (by + 12 < (int)h && bl > 2) {
        fill(rgb, w, h, px0, by, px0 + bl, by + 3, fg);
        fill(rgb, w, h, px0, by - 3, px0 + 1, by + 6, fg);
        fill(rgb, w, h, px0 + bl - 1, by - 3, px0 + bl, by + 6, fg);
        char lab[96];
        static const char axn[3] = {'x', 'y', 'z'};
        if (g->kind == LUX_GRID_VERTICAL)
            snprintf(lab, sizeof lab, "%g m   (along the band, %c up)", bar, axn[ax[2]]);
        else if (ax[1] == ax[2])
            snprintf(lab, sizeof lab, "%g m   (%c right, %c up)", bar, axn[ax[0]], axn[ax[1]]);
        else
            snprintf(lab, sizeof lab, "%g m   (%c right, %c down)", bar, axn[ax[0]], axn[ax[1]]);
        iso_text(rgb, w, h, px0 + bl + 8, by - 2, lab, fg, 1);
    }
    iso_legend(rgb, w, h, s, "illuminance, lx");
}
