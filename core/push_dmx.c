/* The DMX push engine: see push_dmx.h. Invariants: every channel's universe is one of
 * e->u (ch_u indexes it); no two channels share a slot of a universe; slots[] rows hold a
 * whole universe each, so a frame is nu sends of 512 bytes. */
#include "push_dmx.h"
#include "push.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dimmer.h"

void push_dmx_opts_default(push_dmx_opts *o)
{
    memset(o, 0, sizeof *o);
    o->tick_hz = 25.0;
    o->retries = 5;
    o->backoff_ms = 50;
}

size_t push_dmx_bytes(uint32_t n, uint32_t nu)
{
    size_t m = n ? n : 1, k = nu ? nu : 1;
    return arena_need(m * sizeof(push_dmx_chan), 16) + arena_need(k * sizeof(uint32_t), 16) +
           arena_need(m * sizeof(uint32_t), 16) + arena_need(k * HAL_DMX_SLOTS, 16) +
           2 * arena_need(k, 16) + arena_need(m * sizeof(double), 16) +
           arena_need(m * sizeof(uint16_t), 16);
}

uint16_t push_dmx_value(const push_dmx_chan *c, double level)
{
    return dimmer_register(c->curve, c->fine ? 65535u : 255u, level);
}

lux_status push_dmx_init(push_dmx_engine *e, lux_arena *a, const push_dmx_chan *ch,
                         uint32_t n, const uint32_t *u, uint32_t nu, lux_diag *d)
{
    memset(e, 0, sizeof *e);
    size_t m = n ? n : 1, k = nu ? nu : 1;
    lux_status s;
    void *p;
#define TAKE(field, count, size)                                                           \
    do {                                                                                   \
        if ((s = arena_array(a, (count), (size), &p)) != LUX_OK)                           \
            return s;                                                                      \
        e->field = p;                                                                      \
    } while (0)
    TAKE(ch, m, sizeof(push_dmx_chan));
    TAKE(u, k, sizeof(uint32_t));
    TAKE(ch_u, m, sizeof(uint32_t));
    TAKE(slots, k * HAL_DMX_SLOTS, 1);
    TAKE(usable, k, 1);
    TAKE(sent, k, 1);
    TAKE(from, m, sizeof(double));
    TAKE(target, m, sizeof(uint16_t));
#undef TAKE
    memcpy(e->u, u, nu * sizeof *u);
    for (uint32_t i = 0; i < n; i++) {
        const push_dmx_chan *c = &ch[i];
        uint32_t j = 0;
        while (j < nu && u[j] != c->universe)
            j++;
        if (j == nu)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "luminaire %u: universe %u is not one "
                                "of this output's", c->lum, c->universe);
        if (c->address < 1 || c->address > HAL_DMX_SLOTS || c->fine > HAL_DMX_SLOTS ||
            c->fine == c->address || c->curve >= DIMMER_NCURVES)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "luminaire %u: address %u fine %u "
                                "curve %u out of range", c->lum, c->address, c->fine, c->curve);
        for (uint32_t q = 0; q < i; q++) { /* start-up only: n is a rig, not a stadium */
            const push_dmx_chan *o = &ch[q];
            if (o->universe != c->universe)
                continue;
            uint32_t a1[2] = {c->address, c->fine}, a2[2] = {o->address, o->fine};
            for (int x = 0; x < 2; x++)
                for (int y = 0; y < 2; y++)
                    if (a1[x] != 0 && a1[x] == a2[y])
                        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "luminaires %u and %u share "
                                            "universe %u slot %u", o->lum, c->lum, c->universe,
                                            a1[x]);
        }
        e->ch[i] = *c;
        e->ch_u[i] = j;
    }
    e->n = n;
    e->nu = nu;
    return LUX_OK;
}

/* Write channel i's value v into its universe's row. */
static void put(push_dmx_engine *e, uint32_t i, uint16_t v)
{
    const push_dmx_chan *c = &e->ch[i];
    uint8_t *row = e->slots + (size_t)e->ch_u[i] * HAL_DMX_SLOTS;
    if (c->fine) {
        row[c->address - 1] = (uint8_t)(v >> 8);
        row[c->fine - 1] = (uint8_t)(v & 0xff);
    } else {
        row[c->address - 1] = (uint8_t)v;
    }
}

/* The value channel i holds in its row now, as light output. */
static double held_output(const push_dmx_engine *e, uint32_t i)
{
    const push_dmx_chan *c = &e->ch[i];
    const uint8_t *row = e->slots + (size_t)e->ch_u[i] * HAL_DMX_SLOTS;
    double v = c->fine ? (row[c->address - 1] * 256.0 + row[c->fine - 1]) / 65535.0
                       : row[c->address - 1] / 255.0;
    return dimmer_output(c->curve, v);
}

/* Which universes have an output port; the start of the fade from what they hold. */
static lux_status probe(push_dmx_engine *e, hal_dmx *x, const double *levels, int fade,
                        push_dmx_result *r)
{
    memset(e->slots, 0, (size_t)(e->nu ? e->nu : 1) * HAL_DMX_SLOTS);
    for (uint32_t j = 0; j < e->nu; j++) {
        int yes = 0;
        lux_status s = hal_dmx_has_output(x, e->u[j], &yes);
        if (s != LUX_OK) {
            snprintf(r->what, sizeof r->what, "%s", x->what);
            r->no_olad = 1;
            return s;
        }
        e->usable[j] = (uint8_t)yes;
        uint8_t *row = e->slots + (size_t)j * HAL_DMX_SLOTS;
        if (yes && hal_dmx_read(x, e->u[j], row) == LUX_OK)
            r->start_read++;
        else
            memset(row, 0, HAL_DMX_SLOTS);
    }
    for (uint32_t i = 0; i < e->n; i++) {
        e->target[i] = push_dmx_value(&e->ch[i], levels[e->ch[i].lum]);
        e->from[i] = fade ? held_output(e, i) : levels[e->ch[i].lum];
    }
    return LUX_OK;
}

/* Send the current rows to every usable universe, reconnecting within the retry budget. */
static lux_status send_frame(push_dmx_engine *e, hal_dmx *x, const hal_clock *clk,
                             const push_dmx_opts *o, push_dmx_result *r)
{
    uint32_t attempt = 0, backoff = o->backoff_ms ? o->backoff_ms : 50;
    for (uint32_t j = 0; j < e->nu;) {
        if (!e->usable[j]) {
            j++;
            continue;
        }
        lux_status s = hal_dmx_send(x, e->u[j], e->slots + (size_t)j * HAL_DMX_SLOTS);
        if (s == LUX_OK) {
            j++;
            continue;
        }
        snprintf(r->what, sizeof r->what, "%s", x->what);
        hal_dmx_close(x);
        if (attempt++ >= o->retries)
            return s;
        r->retries++;
        hal_clock_sleep_ms(clk, backoff);
        backoff = backoff < 500 ? 2 * backoff : 1000;
        j = 0; /* the whole frame again */
    }
    return LUX_OK;
}

static void make_frame(push_dmx_engine *e, const double *levels, uint32_t k, uint32_t nf)
{
    for (uint32_t i = 0; i < e->n; i++) {
        double a = e->from[i], b = levels[e->ch[i].lum], f = (double)k / (double)nf;
        put(e, i, k >= nf ? e->target[i] : push_dmx_value(&e->ch[i], a + (b - a) * f));
    }
}

static int stopped(const push_dmx_opts *o) { return o->stop != NULL && *o->stop; }


/* Sleep until t, waking for the stop flag; 1 when stopped. */
static int wait_until(const hal_clock *clk, int64_t t, const push_dmx_opts *o)
{
    while (hal_clock_sleep_until(clk, t) != 0)
        if (stopped(o))
            return 1;
    return stopped(o);
}

uint32_t push_dmx_frames(const push_dmx_opts *o) { return push_fade_frames(o->fade_s, o->tick_hz); }

lux_status push_dmx_start(push_dmx_engine *e, const double *levels, hal_dmx *x,
                          const push_dmx_opts *o, uint32_t nf, push_dmx_result *r)
{
    memset(r, 0, sizeof *r);
    memset(e->sent, 0, e->nu ? e->nu : 1);
    r->frames_planned = nf;
    r->status = probe(e, x, levels, o->fade_s > 0, r);
    if (r->status != LUX_OK)
        r->unsent = e->nu;
    return r->status;
}

lux_status push_dmx_frame(push_dmx_engine *e, const double *levels, hal_dmx *x,
                          const hal_clock *clk, const push_dmx_opts *o, uint32_t k, uint32_t nf,
                          push_dmx_result *r)
{
    if (r->status != LUX_OK)
        return r->status; /* a failed start or frame: nothing more goes out */
    make_frame(e, levels, k, nf);
    r->status = send_frame(e, x, clk, o, r);
    if (r->status == LUX_OK) {
        r->frames_sent++;
        r->last_k = k;
    }
    return r->status;
}

lux_status push_dmx_finish(push_dmx_engine *e, const double *levels, hal_dmx *x,
                           const hal_clock *clk, const push_dmx_opts *o, push_dmx_result *r)
{
    lux_status s = r->status;
    uint32_t nf = r->frames_planned;
    if (s == LUX_OK && !r->interrupted && r->last_k != nf && !stopped(o))
        s = push_dmx_frame(e, levels, x, clk, o, nf, nf, r); /* the other output gave up */
    if (s == LUX_OK && stopped(o) && r->last_k != nf)
        r->interrupted = 1;
    /* hold: the final frame again at the tick, so receivers do not time out */
    double tick = o->tick_hz > 0 ? o->tick_hz : 25.0;
    int64_t period = (int64_t)(1e9 / tick);
    uint32_t nh = s == LUX_OK && !r->interrupted ? (uint32_t)floor(o->hold_s * tick) : 0;
    int64_t th = hal_clock_now(clk);
    for (uint32_t h = 1; h <= nh && s == LUX_OK; h++) {
        if (wait_until(clk, th + (int64_t)h * period, o)) {
            r->interrupted = 1;
            break;
        }
        if ((s = send_frame(e, x, clk, o, r)) == LUX_OK)
            r->frames_held++;
    }
    for (uint32_t j = 0; j < e->nu; j++) {
        e->sent[j] = (uint8_t)(e->usable[j] && s == LUX_OK && r->last_k == nf);
        r->unsent += !e->sent[j] && !(r->interrupted && e->usable[j] && s == LUX_OK);
    }
    if (s == LUX_OK && r->interrupted)
        s = LUX_EINTR;
    else if (s == LUX_OK && r->unsent > 0)
        s = LUX_EDEVICE;
    r->status = s;
    return s;
}

lux_status push_dmx_run(push_dmx_engine *e, const double *levels, hal_dmx *x,
                        const hal_clock *clk, const push_dmx_opts *o, push_dmx_result *r)
{
    uint32_t nf = push_dmx_frames(o);
    if (push_dmx_start(e, levels, x, o, nf, r) != LUX_OK)
        return r->status;
    int64_t period = (int64_t)(1e9 / (o->tick_hz > 0 ? o->tick_hz : 25.0));
    int64_t t0 = hal_clock_now(clk);
    for (uint32_t k = 1; k <= nf; k++) {
        if (push_dmx_frame(e, levels, x, clk, o, k, nf, r) != LUX_OK || k == nf)
            break;
        uint32_t next = k + 1; /* the frame due now, if retries made us late */
        int64_t due = (hal_clock_now(clk) - t0) / period;
        if (due > (int64_t)next) {
            due = due > (int64_t)nf ? nf : due;
            r->frames_skipped += (uint32_t)due - next;
            next = (uint32_t)due;
        }
        if (wait_until(clk, t0 + (int64_t)(next - 1) * period, o)) {
            r->interrupted = 1;
            break;
        }
        k = next - 1;
    }
    return push_dmx_finish(e, levels, x, clk, o, r);
}
