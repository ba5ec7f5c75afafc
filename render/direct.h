/* Direct light per pixel (issue 16): each lit luminaire's illuminance evaluated exactly at
 * every surface point the G-buffer holds, with visibility from shadow maps, added to the
 * bounced light the caches give (rnd_frame.c passes 2-3): L = rho/pi (E_direct + E_bounced).
 *   set-up  (rdir_open, once) one distance map per luminaire that can be lit, rendered
 *           through the renderer's OSMesa context: a frustum along the beam for spots and
 *           ies tables whose light stays within 70 deg of the axis, six cube faces for the
 *           rest (isotropic, lambertian, area from its centre, wide ies). The maps share one
 *           side (RDIR_RES_MAX, halved until they fit the bytes given) and are read back
 *           into the arena so the CPU twin (rdir_point, for measure) sees the same maps.
 *   frame   (rdir_shade, from rnd_render in lit mode) the renderer's tiles are culled by
 *           each luminaire's cone, and one full-screen pass adds rho/pi E_direct.
 * Distributions: the spot profile and the lambertian / isotropic laws in the shader; ies
 * tables resampled with ies_candela (core/ies.c) on a 0.5 deg grid (exact wherever the
 * table's angles are multiples of 0.5 deg: bilinear within bilinear cells); area sources
 * sampled at the same 4 x 4 stratum centres as lum_sample. The CPU twin evaluates through
 * lum_model (core/lum.c) itself. Visibility: a point is lit when its distance to the
 * luminaire is within a slope-scaled bias of the map's. */
#ifndef LUX_DIRECT_H
#define LUX_DIRECT_H

#include <stddef.h>
#include <stdint.h>

#include "../core/lum.h"
#include "../core/status.h"
#include "../core/venue.h"

/* RDIR_RES_MAX, RDIR_RES_MIN, RDIR_MAX_LIT, RDIR_LIST_PER_TILE: core/limits.h */
#define RDIR_AREA_SIDE 4     /* area sources: RDIR_AREA_SIDE^2 samples */
#define RDIR_IES_STEP 0.5    /* degrees between resampled ies angles */
#define RDIR_IES_NG 361      /* gamma 0..180 */
#define RDIR_IES_NC 721      /* C 0..360 */
#define RDIR_IES_CUT 1e-3    /* ies light below this fraction of the table's peak, beyond
                                the angle from the axis where all of it is, is dropped */

struct rnd_ctx;

typedef struct rdir_ctx {
    const lux_venue *v;
    struct rnd_ctx *r;     /* the renderer whose context and geometry the maps use */
    uint32_t nlum, nlit;   /* luminaires; those with maps (slots) */
    lum_model *lm;         /* (size nlum) photometry of every luminaire */
    int32_t *slot;         /* (size nlum) slot of a luminaire with a map, else -1 */
    uint32_t *lum_of;      /* (size RDIR_MAX_LIT) luminaire of each slot */
    uint8_t *cube;         /* (size RDIR_MAX_LIT) 1: six faces, 0: one frustum */
    uint32_t *layer;       /* (size RDIR_MAX_LIT) first map layer of each slot */
    float *tanh_;          /* (size RDIR_MAX_LIT) tan of the map's half angle */
    float *reach;          /* (size RDIR_MAX_LIT) cone half angle (rad) light can leave
                              in (> pi: everywhere) */
    uint32_t nlayers, res; /* map layers and side */
    float near_, far_;     /* map depth range, m */
    float *depth;          /* (size nlayers*res*res) distances, m; row 0 at the bottom */
    float *ubo;            /* (size 24*RDIR_MAX_LIT) per-slot data for the shader */
    uint32_t *tiles;       /* (size 8*tiles_cap) per tile and group (spot, ies, point, area)
                              offset and count in list */
    uint32_t *list;        /* (size list_cap) indices into this frame's lit luminaires */
    uint32_t tiles_cap, list_cap, ntiles_used;
    float *ies_stage;      /* (size RDIR_IES_NG*RDIR_IES_NC) resampling of one table */
    unsigned tex_shadow, fbo, rb, prog_map, prog_shade, ubo_buf, tex_ies;
    unsigned buf_tiles, tex_tiles, buf_list, tex_list;
    int nch3;              /* venue has three channels: colours apply */
    double setup_ms;       /* wall clock of rdir_open: maps rendered and read back */
    uint64_t generation;   /* which set-up of the maps this is: a new value at each
                              rdir_open (never reused in the process), so that what was
                              built on one set of maps can tell it still holds them */
    size_t maps_bytes;     /* arena bytes of the map copies */
    uint64_t pairs_kept, pairs_total; /* last frame: tile-luminaire pairs after culling */
} rdir_ctx;

/* Map bytes the CLI sets aside for nlum luminaires: every luminaire with cube maps at
 * RDIR_RES_MAX / 2, capped at cap (the room the budget leaves; 0: 64 MiB). */
size_t rdir_maps_bytes(uint32_t nlum, size_t cap);

/* Bytes of the block rdir_open needs besides the maps: for nlum luminaires and nies
 * tables and a frame of w x h pixels. */
size_t rdir_fixed_bytes(uint32_t nlum, uint32_t w, uint32_t h);

/* Build maps for the luminaires with levels[j] > 0 (levels NULL: all, up to
 * RDIR_MAX_LIT) of r's venue (rnd_set_venue done), in mem[0..bytes) = rdir_fixed_bytes +
 * the map bytes. Errors: LUX_ENOMEM (maps do not fit at RDIR_RES_MIN), LUX_ERANGE (more
 * than RDIR_MAX_LIT lit), LUX_EINVAL (photometry refused), LUX_EDEVICE (GL). */
lux_status rdir_open(rdir_ctx *D, struct rnd_ctx *r, const double *levels, void *mem,
                     size_t bytes, lux_diag *d);

/* The additive pass for one frame (called by rnd_render in lit mode, after the caches'
 * pass): rho/pi E_direct into the output image. levels: this frame's levels; a luminaire
 * lit now but without a map is refused (LUX_EINVAL). */
lux_status rdir_shade(rdir_ctx *D, const double *levels, lux_diag *d);

/* For render/relight.c: luminaire lums[k]'s direct illuminance (lux, at level 1, white,
 * no reflectance) into channel k of the output image, k < n <= 3, written over it (the
 * other channels 0), with rdir_shade's culling on the renderer's last frame. Errors:
 * LUX_EINVAL (n > 3, a luminaire without a map), LUX_EDEVICE. */
lux_status rdir_shade_split(rdir_ctx *D, const uint32_t *lums, uint32_t n, lux_diag *d);

/* 1 when luminaire j's map sees point x (normal n) from the luminaire (no map: 1). */
int rdir_visible(const rdir_ctx *D, uint32_t j, const double x[3], const double n[3]);

/* Direct illuminance at x with unit normal n (lux per channel, rgb[0] only in a
 * one-channel venue), from lum_model photometry and rdir_visible, at levels. */
void rdir_point(const rdir_ctx *D, const double *levels, const double x[3], const double n[3],
                double rgb[3]);

void rdir_close(rdir_ctx *D);

#endif
