/* Tone mapping: Reinhard global (log-average key) or fixed exposure; see tonemap.h. */
#include "tonemap.h"
#include "photo.h"

#include <math.h>
#include <string.h>

double tm_luminance(const float rgb[3])
{
    return lux_luma_f(rgb);
}

/* The sum of ln(delta + L) as the log of their product, without a log per pixel: each
 * factor's binary exponent is summed as an integer and its mantissa in [1, 2) multiplied
 * in double, the product renormalised every 256 factors (it stays below 2^256). One
 * rounding of 2^-53 per factor: the mean of the logs is as exact as summing them. */
double tm_log_average(const float *L, size_t n, size_t stride, const uint8_t *mask)
{
    const uint64_t frac = 0x000fffffffffffffull, one = 0x3ff0000000000000ull;
    int64_t e = 0;
    double prod = 1.0;
    size_t count = 0;
    unsigned run = 0;
    int inf = 0;
    for (size_t i = 0; i < n; i++) {
        if (mask != NULL && mask[i] == 0)
            continue;
        double v = L[i * stride], x = TM_DELTA + (v > 0 ? v : 0);
        uint64_t b;
        memcpy(&b, &x, sizeof b);
        inf |= (b >> 52) == 0x7ffu;
        e += (int64_t)(b >> 52) - 1023;
        b = (b & frac) | one;
        memcpy(&x, &b, sizeof x);
        prod *= x;
        count++;
        if (++run == 256) {
            memcpy(&b, &prod, sizeof b);
            e += (int64_t)(b >> 52) - 1023;
            b = (b & frac) | one;
            memcpy(&prod, &b, sizeof prod);
            run = 0;
        }
    }
    if (inf)
        return INFINITY;
    return count ? exp((log(prod) + (double)e * 0.69314718055994530942) / (double)count)
                 : TM_DELTA;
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
 * step's start, and one compare with the next boundary finishes: the boundaries are at
 * least 1 / (255 * 12.92) = 3.0e-4 apart (sRGB's linear segment near black; they spread
 * wider above it), more than a step of 1 / 4096 = 2.4e-4, so a step holds at most one.
 * In float: a boundary rounds by 6e-8 relative, far inside the gap between codes. */
#define TM_BUCKETS 4096
typedef struct {
    float b[256];                  /* code boundaries, linear; b[255] = 2 (never reached) */
    uint8_t start[TM_BUCKETS + 1]; /* code of v = k / TM_BUCKETS */
} code_table;

static void code_table_init(code_table *t)
{
    for (int k = 0; k < 255; k++)
        t->b[k] = (float)tm_srgb_decode((k + 0.5) / 255.0);
    t->b[255] = 2.0f;
    int c = 0;
    for (int i = 0; i <= TM_BUCKETS; i++) {
        float v = (float)i / TM_BUCKETS;
        while (c < 255 && v >= t->b[c])
            c++;
        t->start[i] = (uint8_t)c;
    }
}

static inline uint8_t to8(float v, const code_table *t)
{
    v = v > 0.0f ? v : 0.0f; /* NaN too */
    v = v < 1.0f ? v : 1.0f;
    unsigned c = t->start[(int)(v * TM_BUCKETS)];
    return (uint8_t)(c + (v >= t->b[c]));
}

void tm_map(const tm_params *p, const float *rgb, size_t stride, const uint8_t *mask,
            size_t n, const uint8_t bg[3], uint8_t *out)
{
    code_table t;
    code_table_init(&t);
    /* the display ratio Ld / L per pixel: k / (1 + k L) for Reinhard (k = a / Lavg),
       min(k, 1 / L) for a fixed exposure (k = 1 / Lsat), 1 for identity */
    int op = p->op;
    float k = op == TM_FIXED ? (float)(1.0 / tm_ev_saturation(p->ev))
              : op == TM_REINHARD ? (float)((p->key > 0 ? p->key : TM_KEY) / p->log_avg)
                                  : 1.0f;
    const float lr = (float)LUX_LUMA_R, lg = (float)LUX_LUMA_G, lb = (float)LUX_LUMA_B;
    for (size_t i = 0; i < n; i++) {
        uint8_t *o = out + 3 * i;
        if (mask != NULL && mask[i] == 0) {
            o[0] = bg[0];
            o[1] = bg[1];
            o[2] = bg[2];
            continue;
        }
        const float *c = rgb + stride * i;
        float s = 1.0f;
        if (op != TM_IDENTITY) { /* scale colour by the luminance's display ratio */
            float L = lr * c[0] + lg * c[1] + lb * c[2];
            if (!(L > 0.0f))
                s = 0.0f;
            else if (op == TM_FIXED)
                s = L * k < 1.0f ? k : 1.0f / L;
            else
                s = k / (1.0f + k * L);
        }
        o[0] = to8(s * c[0], &t);
        o[1] = to8(s * c[1], &t);
        o[2] = to8(s * c[2], &t);
    }
}

double tm_grey_to_luminance(double ev, unsigned g)
{
    if (g > 255)
        g = 255;
    return tm_srgb_decode((double)g / 255.0) * tm_ev_saturation(ev);
}
