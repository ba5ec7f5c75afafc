/* Overlays drawn on a frame's 8-bit image, shared by the renderer's luminaire markers and
 * the plan view (cli/lp_plan_png.c): discs, outlined or not, and numbers. */
#include "rnd_int.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* 3 x 5 digits, one row of three bits per entry, top row first. */
static const uint8_t digit[10][5] = {
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
    {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7}};

static void put(rnd_ctx *r, int x, int y, const uint8_t c[3])
{
    if (x < 0 || y < 0 || x >= (int)r->w || y >= (int)r->h)
        return;
    memcpy(r->rgb + 3 * ((size_t)y * r->w + (size_t)x), c, 3);
}

void rnd_disc(rnd_ctx *r, double cx, double cy, int rad, const uint8_t c[3], int outline)
{
    int x0 = (int)floor(cx), y0 = (int)floor(cy);
    static const uint8_t black[3] = {0, 0, 0};
    for (int dy = -rad - 1; dy <= rad + 1; dy++)
        for (int dx = -rad - 1; dx <= rad + 1; dx++) {
            double dd = sqrt((double)(dx * dx + dy * dy));
            if (dd <= rad)
                put(r, x0 + dx, y0 + dy, c);
            else if (outline && dd <= rad + 1)
                put(r, x0 + dx, y0 + dy, black);
        }
}

void rnd_label(rnd_ctx *r, int x, int y, unsigned n)
{
    char s[16];
    int len = snprintf(s, sizeof s, "%u", n);
    static const uint8_t white[3] = {255, 255, 255}, black[3] = {0, 0, 0};
    for (int yy = -1; yy < 11; yy++)
        for (int xx = -1; xx < 8 * len; xx++)
            put(r, x + xx, y + yy, black);
    for (int k = 0; k < len; k++)
        for (int row = 0; row < 5; row++)
            for (int col = 0; col < 3; col++)
                if (digit[s[k] - '0'][row] & (4 >> col))
                    for (int q = 0; q < 4; q++)
                        put(r, x + 8 * k + 2 * col + (q & 1), y + 2 * row + (q >> 1), white);
}

/* A luminaire's marker: a disc of radius 5 px coloured by its level, outlined in black. */
static void marker(rnd_ctx *r, double cx, double cy, double level)
{
    double t = level < 0 ? 0 : level > 1 ? 1 : level;
    uint8_t col[3] = {(uint8_t)(60 + 195 * t), (uint8_t)(60 + 170 * t), (uint8_t)(160 - 120 * t)};
    rnd_disc(r, cx, cy, 5, col, 1);
}

/* Each luminaire's marker coloured by its level (f->levels NULL: none). */
void rnd_markers(rnd_ctx *r, const view_cam *cam, const rnd_frame *f)
{
    const lux_venue *v = r->venue;
    if (f->levels == NULL)
        return;
    for (uint32_t j = 0; j < v->nlum; j++) {
        double p[3] = {v->lum[j].pos[0], v->lum[j].pos[1], v->lum[j].pos[2]}, px, py, z;
        if (view_project(cam, p, &px, &py, &z))
            marker(r, px, py, f->levels[j]);
    }
}
