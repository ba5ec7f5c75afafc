/* Tone mapping: Reinhard global (log-average key) or fixed exposure; see tonemap.h. */
#include "tonemap.h"
#include "photo.h"

#include <math.h>

double tm_luminance(const float rgb[3])
{
    return lux_luma_f(rgb);
}

double tm_log_average(const float *L, size_t n, size_t stride, const uint8_t *mask)
{
    double sum = 0;
    size_t count = 0;
    for (size_t i = 0; i < n; i++) {
        if (mask != NULL && mask[i] == 0)
            continue;
        double v = L[i * stride];
        sum += log(TM_DELTA + (v > 0 ? v : 0));
        count++;
    }
    return count ? exp(sum / (double)count) : TM_DELTA;
}

double tm_ev_saturation(double ev)
{
    return 1.2 * pow(2.0, ev);
}

double tm_display(const tm_params *p, double L)
{
    if (!(L > 0))
        return 0;
    if (p->op == TM_IDENTITY)
        return L < 1 ? L : 1;
    if (p->op == TM_FIXED) {
        double v = L / tm_ev_saturation(p->ev);
        return v < 1 ? v : 1;
    }
    double a = p->key > 0 ? p->key : TM_KEY;
    double ls = a * L / p->log_avg;
    return ls / (1 + ls);
}

double tm_srgb_encode(double v)
{
    if (v <= 0)
        return 0;
    if (v >= 1)
        return 1;
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1 / 2.4) - 0.055;
}

double tm_srgb_decode(double v)
{
    if (v <= 0)
        return 0;
    if (v >= 1)
        return 1;
    return v <= 0.04045 ? v / 12.92 : pow((v + 0.055) / 1.055, 2.4);
}

/* 8-bit sRGB code of linear v: the number of code boundaries at or below v, where code k
 * and k + 1 meet at the linear value whose encoding is (k + 0.5) / 255 (round to nearest).
 * No pow per channel: a table over TM_BUCKETS equal steps of v holds the code at each
 * step's start, and a short walk up the boundaries finishes (a step spans under one code
 * near black, where sRGB is steepest, so the walk is one or two compares). */
#define TM_BUCKETS 4096
typedef struct {
    double b[255];                /* code boundaries, linear */
    uint8_t start[TM_BUCKETS + 1]; /* code of v = k / TM_BUCKETS */
} code_table;

static void code_table_init(code_table *t)
{
    for (int k = 0; k < 255; k++)
        t->b[k] = tm_srgb_decode((k + 0.5) / 255.0);
    int c = 0;
    for (int i = 0; i <= TM_BUCKETS; i++) {
        double v = (double)i / TM_BUCKETS;
        while (c < 255 && v >= t->b[c])
            c++;
        t->start[i] = (uint8_t)c;
    }
}

static uint8_t to8(double v, const code_table *t)
{
    if (!(v > 0))
        return 0;
    if (v >= 1)
        v = 1;
    int c = t->start[(int)(v * TM_BUCKETS)];
    while (c < 255 && v >= t->b[c])
        c++;
    return (uint8_t)c;
}

void tm_map(const tm_params *p, const float *rgb, size_t stride, const uint8_t *mask,
            size_t n, const uint8_t bg[3], uint8_t *out)
{
    code_table t;
    code_table_init(&t);
    for (size_t i = 0; i < n; i++) {
        uint8_t *o = out + 3 * i;
        if (mask != NULL && mask[i] == 0) {
            o[0] = bg[0];
            o[1] = bg[1];
            o[2] = bg[2];
            continue;
        }
        const float *c = rgb + stride * i;
        double s = 1;
        if (p->op != TM_IDENTITY) { /* scale colour by the luminance's display ratio */
            double L = tm_luminance(c);
            s = L > 0 ? tm_display(p, L) / L : 0;
        }
        for (int k = 0; k < 3; k++)
            o[k] = to8(s * c[k], &t);
    }
}

double tm_grey_to_luminance(double ev, unsigned g)
{
    if (g > 255)
        g = 255;
    return tm_srgb_decode((double)g / 255.0) * tm_ev_saturation(ev);
}
