/* Light transport for the bake: direct illuminance S0 from every luminaire at every cache
 * (occlusion rays through rt.h), the cache-to-cache bounce operator T by gathering
 * cosine-weighted rays and interpolating the caches around each hit (interp.h weights),
 * and S = S0 + T S0 + T^2 S0 + ... Units: S in lux per luminaire at full.
 * Derivation of T: a diffuse point with irradiance E leaves radiance L = rho E / pi. The
 * irradiance at cache i is E_i = integral L cos dw = pi * mean(L_hit) over cosine-
 * distributed directions, so E_i = mean(rho_hit * E_hit); with E_hit = sum_c w_norm(hit, c)
 * E_c the interpolated irradiance, T_ic = mean over rays of rho_hit * w_norm(hit, c), with
 * rho_hit the reflectance of the surface the ray hit (per channel).
 * Work is spread over threads by cache; results do not depend on the thread count. */
#ifndef LUX_TRANSFER_H
#define LUX_TRANSFER_H

#include <stdint.h>

#include "../core/lum.h"
#include "../core/status.h"
#include "../core/venue.h"
#include "caches.h"
#include "import.h"
#include "lowrank.h"
#include "rt.h"

/* The low-rank form (issue 17, lowrank.h): the direct part sparse and single-channel, the
 * bounced part U C. */
typedef struct xfer_lowrank {
    double target;           /* in: relative error target of the bounced part (0: 0.05) */
    uint32_t *sd_ptr;        /* out (heap): (size nlum+1) */
    uint32_t *sd_idx;        /* out (heap): cache of each entry, ascending per column */
    float *sd_val;           /* out (heap): lux at level 1, before colour */
    lr_result r;             /* out: U, C (heap; NULL when k = 0), rank, error, bounces */
} xfer_lowrank;

typedef struct xfer_opts {
    int rays;              /* gather rays per cache (>= 1) */
    int bounces;           /* -1 auto (stop below 0.1 % of the total), else a count */
    int threads;           /* worker threads (>= 1) */
    uint32_t seed;
    int area_samples;      /* samples requested per area luminaire (0: 256) */
    const bake_log *log;   /* warnings (may be NULL) */
    /* progress from the calling thread about every 0.1 s: stage name, done of total */
    void (*progress)(void *ctx, const char *stage, uint64_t done, uint64_t total);
    void *progress_ctx;
    float **S_direct;      /* not NULL: receives the direct part S0 (heap, laid out as S;
                              entries zeroed where S's are, so S - S0 >= 0) */
    xfer_lowrank *lowrank; /* not NULL: bake the low-rank form into it; S is then NULL and
                              S_direct is not filled */
} xfer_opts;

typedef struct xfer_stats {
    uint64_t occlusion_rays;     /* direct-light visibility rays traced */
    uint64_t gather_rays;        /* bounce gather rays traced */
    uint64_t lost_hits;          /* gather hits no cache could interpolate */
    uint64_t t_nnz;              /* stored entries of T */
    double direct_s, gather_s, bounce_s; /* wall-clock seconds per stage */
    double direct_cpu, gather_cpu, bounce_cpu; /* CPU seconds per stage, all threads */
    int visibility;              /* 1 when occlusion rays were traced */
} xfer_stats;

/* Compute S (heap, column-major, nchannels*ncaches rows, nlum columns: see venue.h) for the
 * caches cs of mesh m, luminaires lm[0..nlum) described by desc (names, colours). Fills
 * info->channels, bounces, last_bounce_energy, reasons. With o->lowrank, *S is NULL and
 * the form is in *o->lowrank (the caller frees its arrays).
 * Errors: LUX_ENOMEM, LUX_EINVAL. */
lux_status transfer_bake(const bake_mesh *m, const lux_rt *rt, const cache_set *cs,
                         const lum_model *lm, const lux_luminaire *desc, uint32_t nlum,
                         const xfer_opts *o, float **S, uint32_t *nchannels,
                         lux_bake_info *info, xfer_stats *st, lux_diag *d);

#endif
