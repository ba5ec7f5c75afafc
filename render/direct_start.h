/* Per-pixel direct light at a command's start-up: the arena bytes to reserve for it (sized
 * from the .lpv header before loading, within the room the budget leaves) and attaching it
 * to a renderer in the reserved block. */
#ifndef LUX_DIRECT_START_H
#define LUX_DIRECT_START_H

#include <stddef.h>
#include <stdint.h>

#include "../core/lpv.h"
#include "direct.h"

/* Bytes for per-pixel direct light at w x h: rdir_fixed_bytes and the shadow maps, within
 * the room the budget (engine_budget_of) leaves after the venue
 * (in->load_bytes) and `used` bytes of the command's other start-up blocks. */
size_t rdir_start_bytes(const lpv_info *in, uint32_t w, uint32_t h, size_t used);

/* Attach per-pixel direct light for the luminaires lit at levels to R (rnd_set_venue done)
 * in mem[0..bytes): 0 when on; 1 when off, with the reason on stderr naming path (no split
 * in the venue, maps that do not fit); the caller then shows the caches' light whole. */
int rdir_start(rdir_ctx *D, struct rnd_ctx *R, const lux_venue *v, const char *path,
               const double *levels, void *mem, size_t bytes);

#endif
