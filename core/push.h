/* The push engine: sends a look's levels to dimmer racks as frames of register values.
 * A push fades from the rack's current levels (read back with function 3; the last values
 * this engine sent, or the target itself, when reading fails) to the target in light
 * output at a steady tick from the clock, the last frame being exactly the target. Each
 * frame goes out as function-16 writes grouped by unit id and contiguous registers (at
 * most 123 a request). On a link error the connection is closed (a late reply left in the
 * socket would poison every later call), reopened with bounded exponential back-off, and
 * the whole frame resent, within a retry budget per frame. A register the slave refuses
 * (illegal address / value) is isolated by splitting the request and left out.
 * Memory: everything is sized by push_bytes(n) and taken from the arena at push_init;
 * push_run allocates nothing. Library code: never prints. */
#ifndef LUX_PUSH_H
#define LUX_PUSH_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "clock_ops.h"
#include "mb_ops.h"
#include "arena.h"
#include "status.h"

typedef struct push_chan {  /* one patched luminaire */
    uint32_t lum;           /* index into the levels array (the venue's luminaire) */
    uint32_t unit;          /* Modbus unit id, 1..247 */
    uint32_t reg;           /* 0-based holding register, 0..65535 */
    uint32_t curve;         /* lux_curve */
    uint32_t scale;         /* register value at full output, 1..65535 */
} push_chan;

typedef struct push_opts {
    double fade_s;             /* fade time, s (0: one frame, the target) */
    double tick_hz;            /* frames per second while fading (default 25) */
    uint32_t retries;          /* reconnect-and-resend attempts allowed per frame */
    uint32_t backoff_min_ms;   /* first back-off (doubles each retry) */
    uint32_t backoff_max_ms;   /* cap of one back-off */
    int verify;                /* read every register back after the last frame */
    volatile sig_atomic_t *stop; /* when set: finish the frame in flight, then stop */
    /* appended: called after frame k of nf was confirmed (NULL: none), so other outputs
       (DMX) fade in step with this one */
    void (*on_frame)(void *ctx, uint32_t k, uint32_t nf);
    void *on_frame_ctx;
} push_opts;

/* Defaults: no fade, 25 Hz, 5 retries, back-off 50 ms .. 1 s, no verify, no stop flag. */
void push_opts_default(push_opts *o);

typedef struct push_result {
    lux_status status;        /* LUX_OK only when every register is confirmed */
    uint32_t frames_planned;  /* frames the fade needed */
    uint32_t frames_sent;     /* frames fully confirmed by the slave */
    uint32_t frames_skipped;  /* frames dropped to keep time after retries */
    uint32_t requests;        /* function-16 requests that succeeded */
    uint32_t retries;         /* frame resends after an error */
    uint32_t reconnects;      /* connections closed because of an error */
    uint32_t start_read;      /* registers whose fade start was read back from the rack */
    uint32_t refused;         /* registers the slave refused (illegal address / value) */
    uint32_t verified;        /* registers read back equal to the target (--verify) */
    uint32_t unconfirmed;     /* registers not confirmed at the target */
    int interrupted;          /* the stop flag ended the push early */
    char what[160];           /* the last link error, "" when none */
} push_result;

typedef struct push_engine {
    uint32_t n;               /* channels */
    push_chan *ch;            /* sorted by (unit, reg) (size n) */
    uint16_t *target;         /* register values of the look (size n) */
    uint16_t *frame;          /* the frame being sent (size n) */
    uint16_t *sent;           /* last value the slave confirmed (size n) */
    double *from;             /* fade start, light output (size n) */
    uint8_t *have_sent;       /* sent[] is valid from some run (size n) */
    uint8_t *sent_run;        /* confirmed at least once in this run (size n) */
    uint8_t *refused;         /* the slave refused this register in this run (size n) */
    uint8_t *confirmed;       /* result: at the target, confirmed (size n) */
    uint16_t buf[HAL_MB_MAX_READ];
    int connected;
} push_engine;

/* Arena bytes push_init needs for n channels. */
size_t push_bytes(uint32_t n);

/* Copy and sort n channels into e, buffers from a. Errors: LUX_EINVAL (a unit, register,
 * curve or scale out of range, or two channels on one unit + register; d names the
 * channels' lum indices), LUX_ENOMEM / LUX_ESEALED from the arena. */
lux_status push_init(push_engine *e, lux_arena *a, const push_chan *ch, uint32_t n, lux_diag *d);

/* The frames of a fade of fade_s seconds at tick_hz (default 25): ceil(fade_s * tick),
 * 1 for a cut, at most 10^6. The Modbus and the DMX push plan their fades alike. */
uint32_t push_fade_frames(double fade_s, double tick_hz);

/* Push levels (indexed by push_chan.lum, light output in [0, 1]) over link mb with clock
 * clk. Fills r; e->confirmed[i] tells which channels (in e->ch order) reached the target.
 * Returns r->status: LUX_OK, LUX_EINTR (stopped), or the link's LUX_EDEVICE/LUX_ETIMEOUT
 * (some registers unconfirmed: retry budget spent, or refused by the slave). The link is
 * left connected after success; the caller closes it. */
lux_status push_run(push_engine *e, const double *levels, hal_mb *mb, const hal_clock *clk,
                     const push_opts *o, push_result *r);

#endif
