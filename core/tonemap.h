/* Tone mapping of linear luminance (cd/m^2) to display values, and back.
 * Two operators: Reinhard's global operator with a log-average key,
 *     Ls = a L / Lavg,  Ld = Ls / (1 + Ls),  Lavg = exp(mean ln(delta + L)),
 * over the pixels that show a surface (a = 0.18, delta = 1e-4 cd/m^2), and a fixed
 * exposure EV (ISO 100, saturation-based): Ld = min(1, L / Lsat), Lsat = 1.2 * 2^EV cd/m^2.
 * Display values are then sRGB-encoded to 8 bits. Colour keeps its chromaticity: each RGB
 * channel is scaled by Ld / L of the pixel's luminance. No allocation. */
#ifndef LUX_TONEMAP_H
#define LUX_TONEMAP_H

#include <stddef.h>
#include <stdint.h>

#define TM_KEY 0.18
#define TM_DELTA 1e-4

typedef enum tm_op {
    TM_REINHARD = 0,    /* Reinhard global operator, log-average key */
    TM_FIXED = 1,       /* fixed exposure ev */
    TM_IDENTITY = 2     /* values already display-linear in [0, 1] (clamped) */
} tm_op;

typedef struct tm_params {
    int op;             /* tm_op */
    double ev;          /* exposure value (fixed) */
    double key;         /* Reinhard key a (0: TM_KEY) */
    double log_avg;     /* Reinhard: the log-average luminance used (filled by tm_prepare) */
} tm_params;

/* Luminance of linear RGB (Rec. 709 / sRGB primaries). */
double tm_luminance(const float rgb[3]);

/* Log-average luminance exp(mean ln(TM_DELTA + L_i)) over i with mask[i] != 0 (mask may be
 * NULL: all). L has stride floats between pixels. Returns TM_DELTA when no pixel counts. */
double tm_log_average(const float *L, size_t n, size_t stride, const uint8_t *mask);

/* The display value in [0, 1] of luminance L under p (p->log_avg set for Reinhard). */
double tm_display(const tm_params *p, double L);

/* Saturation luminance of a fixed exposure: 1.2 * 2^ev cd/m^2. */
double tm_ev_saturation(double ev);

/* sRGB transfer: linear [0,1] -> encoded [0,1], and its inverse. */
double tm_srgb_encode(double v);
double tm_srgb_decode(double v);

/* Map n pixels of linear RGB luminance (pixel i at rgb[stride*i..+2]) to 8-bit sRGB
 * out[3*i..]; pixels with mask[i] == 0 (mask may be NULL) get bg[0..2]. */
void tm_map(const tm_params *p, const float *rgb, size_t stride, const uint8_t *mask,
            size_t n, const uint8_t bg[3], uint8_t *out);

/* Luminance that a grey level g (0..255, sRGB-encoded) stands for under a fixed exposure ev:
 * the inverse of the fixed operator (g = 255 means Lsat or more; taken as Lsat). */
double tm_grey_to_luminance(double ev, unsigned g);

#endif
