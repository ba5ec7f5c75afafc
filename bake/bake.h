/* The whole bake as one call: a parsed venue.ini (core/venue_spec.h) -> import -> caches -> S0, T, S -> a lux_venue in
 * heap memory, ready for lpv_write. Errors name the file they come from (the venue file,
 * the model or an IES file) in bake_result.errfile, with the line in the diag. */
#ifndef LUX_BAKE_H
#define LUX_BAKE_H

#include <stdint.h>

#include "../core/venue_spec.h"
#include "../core/lum.h"
#include "../core/status.h"
#include "../core/venue.h"
#include "caches.h"
#include "grids.h"
#include "import.h"
#include "transfer.h"

typedef struct bake_params {
    double spacing;        /* m; <= 0: venue.ini [bake] spacing */
    int rays;              /* <= 0: venue.ini [bake] rays */
    int bounces;           /* -1 auto, >= 0 a count, -2: venue.ini [bake] bounces */
    int threads;           /* <= 0: 2 */
    uint32_t seed;
    const bake_log *log;
    void (*progress)(void *ctx, const char *stage, uint64_t done, uint64_t total);
    void *progress_ctx;
    /* appended (issue 17): 0 venue.ini [bake] transfer, else VCFG_XFER_DENSE / _LOWRANK */
    int transfer;
    double rank_error;     /* relative error target of the low-rank bounced part (0: venue.ini
                              [bake] rank_error) */
} bake_params;

typedef struct bake_result {
    lux_venue v;           /* every array heap-owned by the result */
    cache_set cs;          /* v.caches points into cs.c; cs.area per cache */
    bake_mesh mesh;        /* v.verts/tris/tri_surface/surfaces point into it */
    lum_model *lm;         /* (size v.nlum) */
    lux_ies *ies;          /* (size v.nlum) tables of ies luminaires */
    xfer_stats st;
    double seconds;        /* wall clock of the whole bake */
    double import_s, place_s; /* wall clock of import (+ scene build) and cache placement */
    char errfile[1024];    /* the file an error is about */
    /* appended: calculation grids; v.grids, gp_pos, gp_nrm point into gp, v.G_direct and
       v.G_bounced are heap-owned by the result */
    grid_points gp;
    grid_stats gst;
    int extent_warned;     /* 1: the model's extent is implausible for a venue (unit =?) */
    /* appended (issue 17): the low-rank form when v.s_form is LUX_S_LOWRANK (v.sd_*, v.sb_*
       point into it, heap-owned by the result) */
    xfer_lowrank lr;
    double cpu, place_cpu;  /* appended: CPU seconds (all threads) of the bake, placement */
} bake_result;

/* The transfer form bake_spec picks for `[bake] transfer = auto`: low-rank from this
 * many luminaires (candidates included) on, when the venue has no emissive fixtures. */
#define BAKE_LOWRANK_FROM 200

/* Bake the venue cfg read from ini_path (config/venue_ini.h reads it; bake_venue in
 * cli/lb_venue.h does both). Paths in cfg (model, ies) are relative to ini_path, and
 * errors name it. r takes cfg->views, which must be heap memory (bake_result_free frees
 * it); the other arrays stay the caller's. r is filled (and must be freed) even on error. */
lux_status bake_spec(const char *ini_path, const venue_cfg *cfg, const bake_params *p,
                     bake_result *r, lux_diag *d);
void bake_result_free(bake_result *r);

#endif
