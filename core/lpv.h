/* The venue file (.lpv): versioned little-endian binary written by luxbake and loaded by
 * the runtime. A fixed header states every section's stored and loaded size, so the
 * runtime knows the arena bytes it needs before it reads anything else; each section has
 * a CRC-32. The loader validates magic, version, sizes against the file size, CRCs, and
 * every count and index before use: a corrupt or hostile file is LUX_EFORMAT/LUX_ECRC/
 * LUX_ERANGE with the section named in the diag, never a crash or an out-of-bounds read.
 * S is stored compressed (drop negligible entries, per-column quantisation, zstd); the
 * worst-case relative error is recorded in lux_bake_info.s_error. */
#ifndef LUX_LPV_H
#define LUX_LPV_H

#include <stddef.h>
#include <stdint.h>

#include "arena.h"
#include "status.h"
#include "venue.h"

/* 2: the grids section and its two header counts; import hygiene counts in the meta
 * record; S split into its bounced (section S) and direct (S_direct) parts; LM-63 tables;
 * DMX patch and photometry source in the luminaire record. */
/* 3: S in low-rank form (issue 17): sections S_direct_sparse and S_lowrank. */
/* 4: section reach (issue 15), LUX_REACH_DIRS bytes a cache (core/interp.h; empty: a venue
 * without reach). Older files are refused with a message to bake the venue again: their
 * caches would blend across walls. */
#define LPV_VERSION 4

typedef struct lpv_info {       /* what the header says, before loading */
    uint32_t version;
    uint32_t nsurfaces, ncaches, nlum, nviews, nverts, ntris, nchannels;
    uint64_t memory_budget;     /* from venue.ini, bytes; 0 = none given */
    uint64_t file_bytes;        /* size of the file on disk */
    uint64_t persist_bytes;     /* arena bytes the loaded venue keeps */
    uint64_t load_bytes;        /* arena bytes lpv_load needs: persist + its largest
                                   scratch, given back before it returns */
    uint64_t s_stored_bytes;    /* compressed S section as stored */
    uint32_t view_w, view_h;    /* the largest image side of any view (view_size), read
                                   from the views section; 0 when there are no views */
    uint32_t ngrids, ngpoints;  /* calculation grids and their points (0 when none); the
                                   engine sizes the grid solve (core/gsolve) from ngpoints
                                   before loading */
    uint32_t s_form;            /* appended (issue 17): lux_s_form of the S sections, so
                                   the engine sizes its solver before loading (lpv_probe
                                   fills it; 0 = dense) */
    uint32_t s_rank;            /* appended: the low-rank form's k (0 when dense), so the
                                   engine sizes the Gram of U before loading */
} lpv_info;

/* Read and check the header, and the views section for their image sizes (so that a
 * caller can size a renderer before loading). Errors: LUX_ENOENT, LUX_EIO, LUX_EFORMAT,
 * LUX_ECRC (with diag). */
lux_status lpv_probe(const char *path, lpv_info *info, lux_diag *d);

/* Load the whole venue into the arena (at most info.load_bytes). v's pointers point into
 * the arena. Errors as lpv_probe plus LUX_ECRC, LUX_ERANGE, LUX_ENOMEM. */
lux_status lpv_load(const char *path, lux_arena *a, lux_venue *v, lux_diag *d);

typedef struct lpv_write_opts {
    double drop;       /* drop S_ij below drop * max_i S_ij of its column (0: keep all) */
    int quant_bits;    /* bits per kept entry, 8..24 (0: default 16) */
    int zstd_level;    /* 1..19 (0: default 9) */
} lpv_write_opts;

/* Write v to path atomically (temporary name, then rename); never leaves a partial file.
 * The compression error actually achieved is what the file records as bake.s_error, and
 * is returned in *out_error (may be NULL). Host side only: uses malloc. */
lux_status lpv_write(const char *path, const lux_venue *v, const lpv_write_opts *opt,
                     double *out_error, lux_diag *d);

/* lpv_write in the layout of an older version: 2 (dense venues only), for the tests that
 * old files still load; LPV_VERSION is lpv_write. */
lux_status lpv_write_version(const char *path, const lux_venue *v, const lpv_write_opts *opt,
                             int version, double *out_error, lux_diag *d);

#endif
