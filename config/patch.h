/* The patch: which dimmer drives each luminaire. It starts from the venue (.lpv carries
 * venue.ini's unit_id / register / curve / scale) and PATCH.ini may override it with
 * "[luminaire NAME]" sections holding any of those keys. unit_id = 0 means "not patched"
 * (candidate fixtures usually are not); a scale of 0 in the venue means the default 10000.
 * Two patched luminaires on one unit + register are refused, naming the line (or the
 * venue section) of each. DMX: universe, address (1..512) and address_fine keys; setting
 * them moves the luminaire off Modbus, and a section that sets both a register and an
 * address is refused naming the luminaire (two on one slot: patch_check). No allocation: the caller owns the arrays. */
#ifndef LUX_PATCH_H
#define LUX_PATCH_H

#include <stdint.h>

#include "../core/push.h"
#include "../core/push_dmx.h"
#include "../core/status.h"
#include "../core/venue.h"

typedef struct patch_slot {
    uint32_t unit_id;   /* 0: not patched, else 1..247 */
    uint32_t reg;       /* 0-based holding register */
    uint32_t curve;     /* lux_curve */
    uint32_t scale;     /* register value at full, 1..65535 */
    int line;           /* PATCH.ini line that last set unit_id or register; 0: the venue's */
    /* appended (issue 18): the DMX patch; a luminaire is on Modbus or on DMX, not both */
    uint32_t universe;  /* 0: not on DMX */
    uint32_t address;   /* 1..512 (coarse of a 16-bit pair) */
    uint32_t fine;      /* fine slot of a 16-bit pair, 0: 8-bit */
    int dmx_line;       /* PATCH.ini line that last set universe / address; 0: the venue's */
    int mb_set;         /* PATCH.ini set unit_id or register for it (while reading) */
} patch_slot;

/* p[i] (size v->nlum) from the venue's luminaires. */
void patch_init(const lux_venue *v, patch_slot *p);

/* Apply PATCH.ini at path over p. Errors: LUX_ENOENT; LUX_EFORMAT with d->line for an
 * unknown section, key or luminaire, or a value out of range. A later section for the
 * same luminaire overrides the earlier one. */
lux_status patch_read(const char *path, const lux_venue *v, patch_slot *p, lux_diag *d);

/* Refuse two patched luminaires on one unit + register, and out-of-range values left by
 * the venue. d->line > 0: the conflict is at that PATCH.ini line; else d->section names the
 * venue's luminaire. Error: LUX_EFORMAT. */
lux_status patch_check(const lux_venue *v, const patch_slot *p, lux_diag *d);

/* Fill ch (size v->nlum) with the patched luminaires; returns how many. */
uint32_t patch_channels(const lux_venue *v, const patch_slot *p, push_chan *ch);

/* Fill ch (size v->nlum) with the luminaires patched to DMX; returns how many. */
uint32_t patch_dmx_channels(const lux_venue *v, const patch_slot *p, push_dmx_chan *ch);

#endif
