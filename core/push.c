/* The push engine: see push.h. Invariants: e->ch is sorted by (unit, reg) with no two
 * equal, so a request is a run of consecutive channels; sent[i] only changes when the
 * slave confirmed a write of that register. */
#include "push.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dimmer.h"

void push_opts_default(push_opts *o)
{
    memset(o, 0, sizeof *o);
    o->tick_hz = 25.0;
    o->retries = 5;
    o->backoff_min_ms = 50;
    o->backoff_max_ms = 1000;
}

size_t push_bytes(uint32_t n)
{
    size_t m = n ? n : 1;
    return arena_need(m * sizeof(push_chan), 16) + 3 * arena_need(m * sizeof(uint16_t), 16) +
           arena_need(m * sizeof(double), 16) + 4 * arena_need(m, 16);
}

static int chan_less(const push_chan *a, const push_chan *b)
{
    return a->unit < b->unit || (a->unit == b->unit && a->reg < b->reg);
}

lux_status push_init(push_engine *e, lux_arena *a, const push_chan *ch, uint32_t n, lux_diag *d)
{
    memset(e, 0, sizeof *e);
    for (uint32_t i = 0; i < n; i++) {
        const push_chan *c = &ch[i];
        if (c->unit < 1 || c->unit > 247 || c->reg > 65535 || c->curve >= DIMMER_NCURVES ||
            c->scale < 1 || c->scale > 65535)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                                "luminaire %u: unit %u register %u curve %u scale %u out of range",
                                c->lum, c->unit, c->reg, c->curve, c->scale);
    }
    size_t m = n ? n : 1;
    lux_status s;
    void *p;
#define TAKE(field, count, size)                                                           \
    do {                                                                                   \
        if ((s = arena_array(a, (count), (size), &p)) != LUX_OK)                           \
            return s;                                                                      \
        e->field = p;                                                                      \
    } while (0)
    TAKE(ch, m, sizeof(push_chan));
    TAKE(target, m, sizeof(uint16_t));
    TAKE(frame, m, sizeof(uint16_t));
    TAKE(sent, m, sizeof(uint16_t));
    TAKE(from, m, sizeof(double));
    TAKE(have_sent, m, 1);
    TAKE(sent_run, m, 1);
    TAKE(refused, m, 1);
    TAKE(confirmed, m, 1);
#undef TAKE
    /* insertion sort: start-up only, and patches are usually nearly in order already */
    for (uint32_t i = 0; i < n; i++) {
        push_chan c = ch[i];
        uint32_t j = i;
        while (j > 0 && chan_less(&c, &e->ch[j - 1])) {
            e->ch[j] = e->ch[j - 1];
            j--;
        }
        e->ch[j] = c;
    }
    for (uint32_t i = 1; i < n; i++) {
        if (e->ch[i].unit == e->ch[i - 1].unit && e->ch[i].reg == e->ch[i - 1].reg)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                                "luminaires %u and %u share unit %u register %u",
                                e->ch[i - 1].lum, e->ch[i].lum, e->ch[i].unit, e->ch[i].reg);
    }
    e->n = n;
    return LUX_OK;
}

/* Length of the request starting at channel i: consecutive registers of one unit, none
 * refused, at most max. Skips nothing: the caller skips refused channels first. */
static uint32_t run_len(const push_engine *e, uint32_t i, uint32_t max)
{
    uint32_t k = 1;
    while (i + k < e->n && k < max && !e->refused[i + k] && e->ch[i + k].unit == e->ch[i].unit &&
           e->ch[i + k].reg == e->ch[i].reg + k)
        k++;
    return k;
}

static int permanent_exception(int x)
{
    return x == HAL_MB_EXC_ILLEGAL_ADDRESS || x == HAL_MB_EXC_ILLEGAL_VALUE ||
           x == HAL_MB_EXC_ILLEGAL_FUNCTION;
}

static void keep_error(push_result *r, const hal_mb *mb)
{
    snprintf(r->what, sizeof r->what, "%s", mb->what);
}

/* Write channels [i, i+k) of vals. A request the slave refuses as a whole is split in
 * halves until the refused registers are alone, and those are marked refused; that is not
 * an error of the frame. Any other failure is returned. Depth is bounded by log2(123). */
static lux_status write_range(push_engine *e, hal_mb *mb, push_result *r, const uint16_t *vals,
                              uint32_t i, uint32_t k)
{
    const push_chan *c = &e->ch[i];
    lux_status s = hal_mb_write(mb, (int)c->unit, (int)c->reg, (int)k, vals + i);
    if (s == LUX_OK) {
        r->requests++;
        for (uint32_t j = i; j < i + k; j++) {
            e->sent[j] = vals[j];
            e->have_sent[j] = 1;
            e->sent_run[j] = 1;
        }
        return LUX_OK;
    }
    keep_error(r, mb);
    if (!permanent_exception(mb->exception))
        return s;
    if (k == 1) {
        e->refused[i] = 1;
        return LUX_OK;
    }
    uint32_t h = k / 2;
    if ((s = write_range(e, mb, r, vals, i, h)) != LUX_OK)
        return s;
    return write_range(e, mb, r, vals, i + h, k - h);
}

static lux_status write_frame_once(push_engine *e, hal_mb *mb, push_result *r,
                                   const uint16_t *vals)
{
    for (uint32_t i = 0; i < e->n;) {
        if (e->refused[i]) {
            i++;
            continue;
        }
        uint32_t k = run_len(e, i, HAL_MB_MAX_WRITE);
        lux_status s = write_range(e, mb, r, vals, i, k);
        if (s != LUX_OK)
            return s;
        i += k;
    }
    return LUX_OK;
}

static uint32_t backoff_ms(const push_opts *o, uint32_t attempt)
{
    uint64_t b = o->backoff_min_ms;
    for (uint32_t i = 0; i < attempt && b < o->backoff_max_ms; i++)
        b *= 2;
    return (uint32_t)(b < o->backoff_max_ms ? b : o->backoff_max_ms);
}

/* After a failed call: close unless the slave answered properly (an exception). */
static void drop_link(push_engine *e, hal_mb *mb, push_result *r)
{
    if (mb->exception == 0 && e->connected) {
        hal_mb_close(mb);
        e->connected = 0;
        r->reconnects++;
    } else if (mb->exception == 0) {
        hal_mb_close(mb);
    }
}

static lux_status ensure_connected(push_engine *e, hal_mb *mb, push_result *r)
{
    if (e->connected)
        return LUX_OK;
    lux_status s = hal_mb_connect(mb);
    if (s != LUX_OK) {
        keep_error(r, mb);
        return s;
    }
    e->connected = 1;
    return LUX_OK;
}

/* Send one frame, reconnecting and resending the whole frame on errors, at most
 * o->retries times after the first attempt. */
static lux_status send_frame(push_engine *e, hal_mb *mb, const hal_clock *clk,
                             const push_opts *o, push_result *r, const uint16_t *vals)
{
    for (uint32_t attempt = 0;; attempt++) {
        lux_status s = ensure_connected(e, mb, r);
        if (s == LUX_OK)
            s = write_frame_once(e, mb, r, vals);
        if (s == LUX_OK)
            return LUX_OK;
        drop_link(e, mb, r);
        if (attempt >= o->retries)
            return s;
        r->retries++;
        hal_clock_sleep_ms(clk, backoff_ms(o, attempt));
    }
}

/* Fade start: read the rack's registers; fall back per request to what was last sent,
 * else to the target (a cut for those). One attempt: a failure only costs the fade. */
static void read_start(push_engine *e, hal_mb *mb, push_result *r, const double *levels)
{
    int link_ok = ensure_connected(e, mb, r) == LUX_OK;
    for (uint32_t i = 0; i < e->n;) {
        uint32_t k = run_len(e, i, HAL_MB_MAX_READ);
        const push_chan *c = &e->ch[i];
        int got = 0;
        if (link_ok) {
            if (hal_mb_read(mb, (int)c->unit, (int)c->reg, (int)k, e->buf) == LUX_OK) {
                got = 1;
            } else {
                keep_error(r, mb);
                if (mb->exception == 0) {
                    drop_link(e, mb, r);
                    link_ok = 0;
                }
            }
        }
        for (uint32_t j = 0; j < k; j++) {
            const push_chan *cj = &e->ch[i + j];
            if (got) {
                uint32_t raw = e->buf[j] < cj->scale ? e->buf[j] : cj->scale;
                e->from[i + j] = dimmer_output(cj->curve, (double)raw / (double)cj->scale);
                r->start_read++;
            } else if (e->have_sent[i + j]) {
                e->from[i + j] =
                    dimmer_output(cj->curve, (double)e->sent[i + j] / (double)cj->scale);
            } else {
                e->from[i + j] = levels[cj->lum];
            }
        }
        i += k;
    }
}

/* Frame k of nf: output moves linearly from 'from' to the level; the last is the target. */
static void make_frame(push_engine *e, const double *levels, uint32_t k, uint32_t nf)
{
    if (k >= nf) {
        memcpy(e->frame, e->target, e->n * sizeof *e->frame);
        return;
    }
    double f = (double)k / (double)nf;
    for (uint32_t i = 0; i < e->n; i++) {
        const push_chan *c = &e->ch[i];
        double a = e->from[i], b = levels[c->lum];
        e->frame[i] = dimmer_register(c->curve, c->scale, a + (b - a) * f);
    }
}

/* Read every register back and compare with the target. One retry budget for the whole
 * pass: once it is spent, the registers not yet read stay unverified. */
static void verify(push_engine *e, hal_mb *mb, const hal_clock *clk, const push_opts *o,
                   push_result *r)
{
    uint32_t attempt = 0;
    int gave_up = 0;
    for (uint32_t i = 0; i < e->n;) {
        uint32_t k = run_len(e, i, HAL_MB_MAX_READ);
        const push_chan *c = &e->ch[i];
        int got = 0;
        while (!got && !gave_up) {
            lux_status s = ensure_connected(e, mb, r);
            if (s == LUX_OK)
                s = hal_mb_read(mb, (int)c->unit, (int)c->reg, (int)k, e->buf);
            if (s == LUX_OK) {
                got = 1;
                break;
            }
            keep_error(r, mb);
            drop_link(e, mb, r);
            if (permanent_exception(mb->exception))
                break;
            if (attempt >= o->retries) {
                gave_up = 1;
                break;
            }
            r->retries++;
            hal_clock_sleep_ms(clk, backoff_ms(o, attempt++));
        }
        for (uint32_t j = 0; j < k; j++) {
            if (got && e->buf[j] == e->target[i + j])
                r->verified++;
            else
                e->confirmed[i + j] = 0;
        }
        i += k;
    }
}

uint32_t push_fade_frames(double fade_s, double tick_hz)
{
    double tick = tick_hz > 0 ? tick_hz : 25.0;
    double nfd = fade_s > 0 ? ceil(fade_s * tick - 1e-9) : 1.0;
    return nfd < 1 ? 1u : (nfd > 1e6 ? 1000000u : (uint32_t)nfd);
}

lux_status push_run(push_engine *e, const double *levels, hal_mb *mb, const hal_clock *clk,
                     const push_opts *o, push_result *r)
{
    memset(r, 0, sizeof *r);
    memset(e->sent_run, 0, e->n ? e->n : 1);
    memset(e->refused, 0, e->n ? e->n : 1);
    memset(e->confirmed, 0, e->n ? e->n : 1);
    for (uint32_t i = 0; i < e->n; i++) {
        const push_chan *c = &e->ch[i];
        e->target[i] = dimmer_register(c->curve, c->scale, levels[c->lum]);
    }
    uint32_t nf = push_fade_frames(o->fade_s, o->tick_hz);
    r->frames_planned = nf;
    int64_t period = (int64_t)(o->fade_s > 0 ? o->fade_s * 1e9 / (double)nf : 0);

    lux_status s = LUX_OK;
    if (nf > 1)
        read_start(e, mb, r, levels);
    int64_t t0 = hal_clock_now(clk);
    for (uint32_t k = 1; k <= nf;) {
        make_frame(e, levels, k, nf);
        s = send_frame(e, mb, clk, o, r, e->frame);
        if (s != LUX_OK)
            break;
        r->frames_sent++;
        if (o->on_frame != NULL)
            o->on_frame(o->on_frame_ctx, k, nf);
        if (k == nf)
            break;
        if (o->stop != NULL && *o->stop) {
            r->interrupted = 1;
            break;
        }
        /* next frame: the one due now, if retries made us late */
        uint32_t next = k + 1;
        int64_t now = hal_clock_now(clk);
        if (period > 0 && now > t0) {
            int64_t due = (now - t0) / period;
            if (due > (int64_t)nf)
                due = nf;
            if (due > (int64_t)next) {
                r->frames_skipped += (uint32_t)due - next;
                next = (uint32_t)due;
            }
        }
        while (hal_clock_sleep_until(clk, t0 + (int64_t)next * period) != 0)
            if (o->stop != NULL && *o->stop)
                break;
        if (o->stop != NULL && *o->stop) {
            r->interrupted = 1;
            break;
        }
        k = next;
    }

    for (uint32_t i = 0; i < e->n; i++) {
        e->confirmed[i] = e->sent_run[i] && !e->refused[i] && e->sent[i] == e->target[i];
        r->refused += e->refused[i];
    }
    if (o->verify && s == LUX_OK && !r->interrupted)
        verify(e, mb, clk, o, r);
    for (uint32_t i = 0; i < e->n; i++)
        r->unconfirmed += !e->confirmed[i];
    if (s == LUX_OK && r->interrupted)
        s = LUX_EINTR;
    else if (s == LUX_OK && r->unconfirmed > 0)
        s = LUX_EDEVICE;
    r->status = s;
    return s;
}
