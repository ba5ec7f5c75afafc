/* The DMX push engine: sends a look's levels to DMX universes over a DMX link (hal/dmx.h,
 * OLA). Every frame carries each universe whole (512 slots); slots no luminaire is patched
 * to keep the values the universe held when the push started. An 8-bit slot gets
 * round(255 c), a 16-bit pair round(65535 c) split coarse (high byte) / fine (low byte), c
 * the dimmer curve's control value for the level (core/dimmer.h, round half up). A fade
 * runs from the universe's current values (read back; the target itself when that fails)
 * to the target in light output, frame k of nf at t0 + k T, T = fade / nf, nf =
 * ceil(fade x tick); the last frame is exactly the target, and it is then resent at the
 * tick for hold_s seconds so receivers that time out (E1.31 after 2.5 s) keep the look.
 * A universe without an output port in olad is not sent (reported), the others are; a
 * link error closes, reopens and resends the frame within a retry budget per frame.
 * Memory: sized by push_dmx_bytes and taken from the arena at push_dmx_init; push_dmx_run
 * allocates nothing of its own (the OLA client allocates inside its library). */
#ifndef LUX_PUSH_DMX_H
#define LUX_PUSH_DMX_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "clock_ops.h"
#include "dmx_ops.h"
#include "arena.h"
#include "status.h"

typedef struct push_dmx_chan { /* one patched luminaire */
    uint32_t lum;              /* index into the levels array */
    uint32_t universe;         /* DMX universe */
    uint32_t address;          /* slot 1..512 (coarse of a 16-bit pair) */
    uint32_t fine;             /* fine slot 1..512 of a 16-bit pair, 0: 8-bit */
    uint32_t curve;            /* lux_curve */
} push_dmx_chan;

typedef struct push_dmx_opts {
    double fade_s;             /* fade time, s (0: one frame, the target) */
    double tick_hz;            /* frames per second (default 25: DMX receivers expect >= 1) */
    double hold_s;             /* resend the final frame for this long after the fade */
    uint32_t retries;          /* reconnect-and-resend attempts per frame (default 5) */
    uint32_t backoff_ms;       /* first back-off, doubling (default 50, cap 1 s) */
    volatile sig_atomic_t *stop; /* when set: finish the frame in flight, then stop */
} push_dmx_opts;

void push_dmx_opts_default(push_dmx_opts *o);

typedef struct push_dmx_result {
    lux_status status;         /* LUX_OK when every universe got every frame */
    uint32_t frames_planned;   /* fade frames */
    uint32_t frames_sent;      /* fade frames every usable universe got */
    uint32_t frames_held;      /* final frames resent while holding */
    uint32_t frames_skipped;   /* frames dropped to keep time after retries */
    uint32_t retries;
    uint32_t start_read;       /* universes whose fade start was read back */
    uint32_t unsent;           /* universes not sent (no output port, or the link failed) */
    int no_olad;               /* olad could not be reached at all */
    int interrupted;
    char what[160];            /* the last link error, "" when none */
    uint32_t last_k;           /* the last frame sent (frames_planned: the target) */
} push_dmx_result;

typedef struct push_dmx_engine {
    uint32_t n;                /* channels */
    push_dmx_chan *ch;         /* (size n) */
    uint32_t nu;               /* universes of the output */
    uint32_t *u;               /* (size nu) universe numbers, as the output lists them */
    uint32_t *ch_u;            /* (size n) index into u of each channel's universe */
    uint8_t *slots;            /* (size nu * 512) the frame being sent */
    uint8_t *usable;           /* (size nu) has an output port: sent every frame */
    uint8_t *sent;             /* (size nu) result: got the final frame */
    double *from;              /* (size n) fade start, light output */
    uint16_t *target;          /* (size n) value at the target: 0..255, or 0..65535 */
    int connected;
} push_dmx_engine;

/* Arena bytes push_dmx_init needs for n channels on nu universes. */
size_t push_dmx_bytes(uint32_t n, uint32_t nu);

/* Copy n channels for the output's universes u[0..nu) into e. Errors: LUX_EINVAL (a
 * channel on a universe the output does not list, an address out of 1..512, two channels
 * on one slot: d names the lum indices), LUX_ENOMEM from the arena. */
lux_status push_dmx_init(push_dmx_engine *e, lux_arena *a, const push_dmx_chan *ch,
                         uint32_t n, const uint32_t *u, uint32_t nu, lux_diag *d);

/* The value of channel c at light output `level` (8-bit 0..255, 16-bit 0..65535). */
uint16_t push_dmx_value(const push_dmx_chan *c, double level);

/* Push levels (indexed by push_dmx_chan.lum, in [0, 1]) over link x with clock clk.
 * Returns r->status: LUX_OK; LUX_EDEVICE / LUX_ETIMEOUT (olad missing, universes without
 * an output port, a link that failed: e->sent tells which universes got the look);
 * LUX_EINTR (stopped: every universe holds the last frame sent). */
lux_status push_dmx_run(push_dmx_engine *e, const double *levels, hal_dmx *x,
                        const hal_clock *clk, const push_dmx_opts *o, push_dmx_result *r);

/* Frames a fade takes: ceil(fade_s x tick), at least 1 (the same count as core/push.c). */
uint32_t push_dmx_frames(const push_dmx_opts *o);

/* push_dmx_run in steps, for fading in step with another output's frame loop (the Modbus
 * engine's on_frame): start (the universes' ports and current values; r reset, nf the
 * frames planned), frame k of nf (k = nf: the target), finish (the target if frame nf was
 * not sent, then the hold; r->status). levels must stay the same throughout. */
lux_status push_dmx_start(push_dmx_engine *e, const double *levels, hal_dmx *x,
                          const push_dmx_opts *o, uint32_t nf, push_dmx_result *r);
lux_status push_dmx_frame(push_dmx_engine *e, const double *levels, hal_dmx *x,
                          const hal_clock *clk, const push_dmx_opts *o, uint32_t k, uint32_t nf,
                          push_dmx_result *r);
lux_status push_dmx_finish(push_dmx_engine *e, const double *levels, hal_dmx *x,
                           const hal_clock *clk, const push_dmx_opts *o, push_dmx_result *r);

#endif
