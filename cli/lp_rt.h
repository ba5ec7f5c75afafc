/* Start-up helpers shared by render, paint and measure: load a venue into an arena sized
 * from the .lpv header (checked against the venue's memory budget), print library errors
 * as "FILE:LINE: msg" / "FILE: section S: msg", parse vectors, and compute the light of a
 * look, E = S * levels. */
#ifndef LUX_LP_RT_H
#define LUX_LP_RT_H

#include <stddef.h>
#include <stdint.h>

#include "../core/arena.h"
#include "../core/lpv.h"
#include "../core/status.h"
#include "../core/venue.h"

typedef struct lprt {
    const char *path;
    lpv_info info;
    lux_venue v;
    lux_arena a;           /* the venue, then the command's own arrays and workspaces */
    void *block;           /* the one block under a */
    size_t budget;         /* venue memory budget, bytes (0: none) */
} lprt;

/* Print a library error about file and return the exit status for s. */
int lprt_fail(const char *file, const lux_diag *d, lux_status s);

/* Probe and load path into one arena with extra(info, u) more bytes for everything else
 * the command takes at start-up (checked against the venue's budget before loading).
 * extra may be NULL (no extra). Prints errors; returns an exit status (0 ok). */
int lprt_open(lprt *r, const char *path, size_t (*extra)(const lpv_info *info, void *u),
              void *u);

/* n bytes from the arena at start-up (a workspace sized once the venue is known; extra
 * must have counted it). Prints errors; returns an exit status, *out the block. */
int lprt_block(lprt *r, size_t n, void **out);

void lprt_close(lprt *r);

/* "X,Y,Z" into out. Returns 0 on success, -1 when malformed or not finite. */
int lprt_vec3(const char *s, float out[3]);

/* Levels from LOOK.ini (path NULL: every luminaire at `fallback`). Prints errors; returns
 * an exit status. levels has v->nlum entries. */
int lprt_levels(const lprt *r, const char *look, double fallback, double *levels);

/* E = S * levels (size nchannels*ncaches, rows as S). */
void lprt_light(const lux_venue *v, const double *levels, float *E);

/* The bounced part of E = S * levels: (S - S_direct) * levels, clamped at 0 (S itself when
 * the venue has no split). Both through core/sop.h, in either form of S. */
void lprt_light_bounced(const lux_venue *v, const double *levels, float *E);

/* 1 when the venue holds S as a direct and a bounced part (dense with S_direct, or the
 * low-rank form). */
int lprt_has_split(const lux_venue *v);

struct rnd_ctx;
struct rdir_ctx;
/* Arena bytes for per-pixel direct light at w x h: render/direct.h's fixed part and the
 * shadow maps, within the room the budget leaves after the venue (in->load_bytes) and
 * `used` bytes of the command's other start-up arrays. For an extra() of lprt_open, which
 * then hands the same figure to lprt_direct_open. */
size_t lprt_direct_bytes(const lpv_info *in, uint32_t w, uint32_t h, size_t used);

/* Attach per-pixel direct light for the luminaires lit at levels to R (rnd_set_venue
 * done): 0 when on; 1 when off, with the reason on stderr (no split in the venue, maps
 * that do not fit); the caller then shows the caches' light whole. */
int lprt_direct_open(lprt *r, struct rnd_ctx *R, const double *levels, size_t bytes,
                     struct rdir_ctx *D);

/* Photometric illuminance per cache from E (one channel: itself; three: Rec. 709 luma). */
void lprt_photometric(const lux_venue *v, const float *E, float *Ey);

#endif
