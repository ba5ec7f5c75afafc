/* The bounced part of S on a low-rank basis (issue 17; core/sop.h holds the form).
 *
 * With S0 the direct part (m x n, m = nch * ncaches, column j = colour_j (x) s0_j, s0_j
 * sparse) and T the bounce operator of transfer.h, the dense bake computes
 * S = S0 + T S0 + T^2 S0 + ..., so the bounced part is Sb = sum_{b>=0} T^b B1 with the first
 * bounce B1 = T S0. Here:
 *  1. a randomised range finder on B1: Y = T (S0 D Omega) for a Gaussian Omega (n x l) and
 *     D = diag(1 / flux column j reflects) (so a dim column counts as much as a bright one
 *     in the relative error per column it is judged by),
 *     Q = orth(Y), grown by blocks until the first-bounce error ||B1_j - Q Q^T B1_j|| /
 *     ||B1_j|| is below the target / 1.5 (the recorded error's margin, step 4) on a random
 *     sample of columns (or k reaches n or the cap); B1 is never formed column by column;
 *  2. C = Q^T B1 = (T^T Q)^T S0 (k x n);
 *  3. U = sum_{b>=0} T^b Q, the series run on k columns instead of n, with the same stopping
 *     rule as the dense bake (bounces = auto: the bounce adds < 0.1 % of the area-weighted
 *     total in every channel, the totals of all luminaires at full taken as U C 1);
 *  4. Sb ~= U C, the recorded error max_j ||Sb_j - U C_j|| / ||Sb_j|| over columns bounced
 *     explicitly alongside U: half drawn at random, half the suspects (the smallest
 *     ||C_j|| for the flux they reflect: the basis holds least of them); all of them when
 *     n is small. The recorded error is that maximum, times a margin of 1.5 for the
 *     columns not checked when there are more than 64.
 * Host side (luxbake); allocates with malloc. */
#ifndef LUX_LOWRANK_H
#define LUX_LOWRANK_H

#include <stdint.h>

#include "../core/status.h"
#include "../core/venue.h"

/* The operator the series needs, given by transfer.c: out = T in (transpose 0) or T^T in
 * (transpose 1) on m x stride row-major blocks (row r = ch * nc + i, stride a multiple
 * of 8; per channel, as the bake's T). */
/* LOWRANK_KMAX, the rank's cap: core/limits.h */

typedef struct lr_ops {
    void *ctx;
    void (*apply)(void *ctx, const float *in, float *out, uint32_t stride, int transpose);
    uint32_t nc, nch, nlum;
    const float *area;              /* (size nc) cache areas, m^2: the energy weights */
    const lux_cache *caches;        /* (size nc) their reflectance: reflected flux per column */
    const lux_luminaire *desc;      /* colours */
    uint32_t seed;
    int bounces;                    /* -1 auto, else a count >= 1 */
    double target;                  /* relative error target for the bounced part */
    double total[3];                /* area-weighted direct totals per channel */
    /* progress (may be NULL): "rank" with k so far, "bounce" with the count (total 0) */
    void (*progress)(void *ctx, const char *stage, uint64_t done, uint64_t total);
    void *progress_ctx;
    /* a parallel for over [0, n) on `threads` threads: fn(arg, tid, begin, end) */
    int threads;
    void (*par)(void *ctx, uint32_t n, void (*fn)(void *arg, int tid, uint32_t b, uint32_t e),
                void *arg);
} lr_ops;

typedef struct lr_result {
    float *U;             /* (size m*k) column-major, heap */
    float *C;             /* (size k*nlum) column-major, heap */
    uint32_t k;
    float err;            /* recorded relative error: measured, times 1.5 when some
                             columns were not checked (a margin for those) */
    float measured;       /* max over the checked columns of the bounced part's error */
    float range_err;      /* first-bounce error of the range finder on its sample */
    uint32_t checked;     /* columns bounced explicitly for err */
    int bounces;
    double last;          /* fraction of the total the last bounce added */
    int capped;           /* auto reached the cap: tail extrapolated */
    double qmax;          /* the ratio used for that tail */
    double range_s, series_s; /* wall-clock seconds of steps 1-2 and 3-4 */
    double range_cpu, series_cpu; /* their CPU seconds, all threads */
} lr_result;

/* Steps 1-4 for the direct part given as sparse columns (sd_ptr/sd_idx/sd_val, cache
 * index and lux at level 1 before colour). Errors: LUX_ENOMEM. */
lux_status lowrank_bounced(const lr_ops *o, const uint32_t *sd_ptr, const uint32_t *sd_idx,
                           const float *sd_val, lr_result *r, lux_diag *d);

/* Column j of S = Sd + U C of a low-rank venue into col (size nch * ncaches). */
void lowrank_column(const lux_venue *v, uint32_t j, float *col);

#endif
