/* Targets and importance: what light the designer asked for at each cache, and how much
 * each cache counts. Rows are laid out as S's: row = channel * ncaches + cache.
 * Units: target illuminance in lux per channel (a luminance target L on a surface of
 * reflectance rho is the illuminance E = pi L / rho); importance is dimensionless.
 * Importance multiplies rows, W = diag(w) (DESIGN.md; not the thesis' 1/w^2). Caches no
 * target names keep the thesis' low importance v = 0.05, so the solve may light them
 * freely. Importance history (thesis 3.4.5): each stroke sets the caches it paints to 1
 * and fades every other cache towards v by w := (1 - delta) v + delta w, delta = 0.9.
 * No allocation here: every array comes from the caller's arena at start-up. */
#ifndef LUX_TARGETS_H
#define LUX_TARGETS_H

#include <stddef.h>
#include <stdint.h>

#include "arena.h"
#include "status.h"
#include "venue.h"

/* The thesis' importance settings, the one place they live (the painter's defaults,
 * paint_default_opts, the solve's history and serve use these): section 3.4.5 defines v
 * and delta, table 5.1 ("the global settings used for all the test scenes") gives
 * "not painted importance v 0.05" and "importance history delta 0.9". */
#define TGT_V_DEFAULT 0.05     /* importance of caches no target names (thesis table 5.1) */
#define TGT_DELTA_DEFAULT 0.9  /* importance history fade per stroke (thesis table 5.1) */
#define TGT_SNR_MIN_IMPORTANCE 0.5 /* E_SNR counts rows above this importance (thesis 5.1) */
#define TGT_SNR_CAP 1e6        /* per-row signal-to-noise cap, so an exact row stays finite */

#define TGT_GRID_REQ_MAX 32   /* [target] sections naming a grid, per targets file */

/* A target on a calculation grid ([target NAME] grid = G): a level for the least squares
 * and/or hard ranges on every point's photometric illuminance (core/gsolve.h). */
typedef struct tgt_grid_req {
    char name[LUX_NAME_MAX];   /* the target's name, for reports */
    uint32_t grid;             /* index into the venue's grids */
    int has_level;             /* illuminance = (lux): rows of the least squares */
    double level, importance;  /* lux; weight of those rows (>= 0) */
    int has_min, has_max;      /* min = / max = (lux): E_i >= min, E_i <= max */
    double min, max;
    int has_uniformity;        /* uniformity = U0: E_i >= U0 * mean(E) for every point */
    double uniformity;         /* in (0, 1] */
    int line;                  /* line of the section header */
} tgt_grid_req;

typedef struct tgt_set {
    uint32_t ncaches, nchannels;
    double *lux;          /* (size nchannels*ncaches) target per row, lux */
    double *importance;   /* (size ncaches) importance the targets file gives, >= 0 */
    uint8_t *painted;     /* (size ncaches) 1 when a target names the cache */
    uint8_t *selected;    /* (size ncaches) the targets parser's scratch: the caches the
                             [target] being read names (config/targets.c), so a target
                             may name any number of surfaces */
    uint32_t npainted;    /* caches with painted = 1 */
    double v;             /* importance of caches no target names */
    uint32_t ngrid;       /* grid targets in grid[] */
    tgt_grid_req grid[TGT_GRID_REQ_MAX];
} tgt_set;

/* Importance history kept between solves (the state file). h[c] in [v, 1]: 1 for caches
 * painted by the latest stroke, fading towards v for older strokes. last_* remember the
 * targets of the previous solve, so that a solve on unchanged targets is no new stroke. */
typedef struct tgt_history {
    uint32_t ncaches, nchannels;
    uint32_t strokes;     /* strokes recorded so far */
    float *h;             /* (size ncaches) history importance */
    float *last_imp;      /* (size ncaches) importance last seen, -1 when not painted */
    float *last_lux;      /* (size nchannels*ncaches) targets last seen */
} tgt_history;

/* Bytes of text buffer a TARGETS.ini for ncaches caches may need: a [caches] line per
 * cache (32 bytes each) plus 64 KiB of sections. config/targets refuses larger files. */
size_t tgt_text_bytes(uint32_t ncaches);

/* Arena bytes tgt_set_init / tgt_history_init need (alignment included). */
size_t tgt_set_bytes(uint32_t ncaches, uint32_t nchannels);
size_t tgt_history_bytes(uint32_t ncaches, uint32_t nchannels);

/* Take the arrays from the arena; the set starts cleared (tgt_set_clear, v default).
 * Errors: LUX_ENOMEM, LUX_ESEALED, LUX_EINVAL (zero counts). */
lux_status tgt_set_init(tgt_set *t, lux_arena *a, uint32_t ncaches, uint32_t nchannels);
lux_status tgt_history_init(tgt_history *h, lux_arena *a, uint32_t ncaches,
                            uint32_t nchannels);

/* Forget every target: rows 0 lux, importance v, nothing painted. */
void tgt_set_clear(tgt_set *t, double v);

/* Append a grid target. Errors: LUX_ERANGE (TGT_GRID_REQ_MAX reached), LUX_EINVAL
 * (values negative or not finite, min > max, uniformity outside (0, 1], nothing asked). */
lux_status tgt_set_grid(tgt_set *t, const tgt_grid_req *r);

/* Set cache c's target: illuminance e (lux, photometric) with linear RGB colour col
 * (normalised here to luminance 1; NULL = white) and importance imp. In a one-channel
 * venue the row is e itself. Errors: LUX_ERANGE (c out of range), LUX_EINVAL (e or imp
 * negative or not finite, colour negative or of zero luminance). */
lux_status tgt_set_cache(tgt_set *t, uint32_t c, double e, const double col[3], double imp);

/* The same target given as luminance L (cd/m^2) on cache c of venue v: per channel
 * E = pi L col / rho. Errors as tgt_set_cache, and LUX_EINVAL when L > 0 on a channel
 * whose reflectance is 0 (no illuminance can make a black surface bright). */
lux_status tgt_set_cache_luminance(tgt_set *t, const lux_venue *v, uint32_t c, double l,
                                   const double col[3], double imp);

/* Luminance (Rec. 709 weights) of linear RGB. */
double tgt_luminance(const double rgb[3]);

/* Advance the history by one stroke: caches with painted[c] get 1, the others fade:
 * h := (1 - delta) v + delta h. */
void tgt_history_stroke(tgt_history *h, const uint8_t *painted, double v, double delta);

/* Start a history at v everywhere, nothing seen. */
void tgt_history_reset(tgt_history *h, double v);

/* Compare t with what h last saw; if any painted cache is new or changed, that is a new
 * stroke: advance the history (painting the changed caches) and remember t. Returns 1
 * when a stroke was recorded, 0 when t equals what the history last saw. */
int tgt_history_update(tgt_history *h, const tgt_set *t, double delta);

/* State file: a small binary file (magic, version, counts, venue name, arrays, CRC-32),
 * written atomically. Read errors: LUX_ENOENT (none yet), LUX_EIO, LUX_EFORMAT/LUX_ECRC
 * (with diag) for a corrupt file or one made for another venue or size. */
lux_status tgt_history_read(const char *path, const char *venue_name, tgt_history *h,
                            lux_diag *d);
lux_status tgt_history_write(const char *path, const char *venue_name,
                             const tgt_history *h, lux_diag *d);

/* The weighted problem's right-hand side and row weights (size nchannels*ncaches):
 * b = target, or base (size m, the light of the current look) for caches no target
 * names when base is not NULL; w = importance * history for painted caches (h may be
 * NULL: history 1), v for the others. */
void tgt_build_rows(const tgt_set *t, const tgt_history *h, const double *base,
                    double *b, double *w);

/* Quality of a solution given the light it gives, e = A x (size m), against b and w.
 * The worst miss is over rows of painted caches only (unweighted, lux). */
typedef struct tgt_quality {
    double residual_weighted;   /* ||W (e - b)|| */
    double residual_unweighted; /* ||e - b|| */
    double e_snr;               /* thesis 5.1: mean |b_i| / |w_i r_i| over rows with w_i > 0.5
                                   and b_i != 0 (each capped at TGT_SNR_CAP); NAN if none */
    uint32_t snr_rows;          /* rows E_SNR averaged over */
    double worst_miss;          /* max |e_i - b_i| over painted rows, lux (0 if none) */
    uint32_t worst_row;         /* its row (channel * ncaches + cache) */
} tgt_quality;

void tgt_quality_eval(const tgt_set *t, const double *e, const double *b, const double *w,
                      tgt_quality *q);

#endif
