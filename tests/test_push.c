/* The push engine (core/push.c) over the real libmodbus link to the simulated rack on
 * 127.0.0.1. Truth: registers read back by a separate libmodbus client and compared with
 * values computed by brute force from each law's definition (tests/laws.h); the rack's
 * own log of register changes for the frames of a fade; the faults the rack injects. */
#include "harness.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "../core/dimmer.h"
#include "../core/push.h"
#include "../hal/clock.h"
#include "laws.h"
#include "rack_fixture.h"

#define NCH 260
#define REQS_PER_FRAME 33 /* unit 1: 200 in a row = 123 + 77; unit 2: 30 in a row + 30 single */

static push_chan chans[NCH];
static double lev_a[NCH], lev_b[NCH];
static unsigned char block[1 << 20];

static const uint32_t scales[4] = {10000, 255, 1000, 65535};

/* Channels in reverse order (the engine sorts), every law and several scales. */
static void make_patch(void)
{
    for (uint32_t i = 0; i < NCH; i++) {
        push_chan c;
        c.lum = i;
        if (i < 200) {
            c.unit = 1;
            c.reg = i;
        } else if (i < 230) {
            c.unit = 2;
            c.reg = 10 + (i - 200);
        } else {
            c.unit = 2;
            c.reg = 100 + 3 * (i - 230);
        }
        c.curve = i % DIMMER_NCURVES;
        c.scale = scales[(i / 4) % 4];
        chans[NCH - 1 - i] = c;
    }
    unsigned seed = 99;
    for (int i = 0; i < NCH; i++) {
        seed = seed * 1103515245u + 12345u;
        lev_a[i] = (double)(seed >> 8) / (double)(1u << 24);
        seed = seed * 1103515245u + 12345u;
        lev_b[i] = (double)(seed >> 8) / (double)(1u << 24);
    }
    lev_a[0] = 0.0;
    lev_b[0] = 1.0; /* full on */
    lev_a[1] = 1.0;
    lev_b[1] = 0.0; /* to black */
    lev_b[2] = lev_a[2]; /* unchanged */
}

typedef struct session {
    lux_arena arena;
    push_engine e;
    hal_mb lm, fm, *link;
    hal_mb_lm st;
    hal_mb_fault fault;
    push_opts o;
    push_result r;
} session;

/* An engine over a libmodbus link to port (with the fault wrapper in front when wrap). */
static int session_open(session *s, int port, uint32_t timeout_ms, int wrap)
{
    memset(s, 0, sizeof *s);
    arena_init(&s->arena, block, sizeof block, 0);
    lux_diag d;
    if (push_init(&s->e, &s->arena, chans, NCH, &d) != LUX_OK) {
        fprintf(stderr, "push_init: %s\n", d.msg);
        return -1;
    }
    CHECK(s->arena.used <= push_bytes(NCH));
    arena_seal(&s->arena);
    char addr[64];
    snprintf(addr, sizeof addr, "tcp://127.0.0.1:%d", port);
    hal_mb_addr a;
    hal_mb_parse_addr(addr, &a, NULL);
    hal_mb_timeouts t = {timeout_ms, 0};
    if (hal_mb_open(&s->lm, &s->st, &a, &t, &d) != LUX_OK)
        return -1;
    s->link = &s->lm;
    if (wrap) {
        hal_mb_fault_wrap(&s->fm, &s->fault, &s->lm);
        s->link = &s->fm;
    }
    push_opts_default(&s->o);
    s->o.backoff_min_ms = 20;
    s->o.backoff_max_ms = 200;
    return 0;
}

static lux_status session_push(session *s, const double *lev, const hal_clock *clk)
{
    lux_status st = push_run(&s->e, lev, s->link, clk, &s->o, &s->r);
    hal_mb_close(s->link); /* the rack serves one client at a time: let readers in */
    s->e.connected = 0;
    return st;
}

static void session_close(session *s) { hal_mb_destroy(&s->lm); }

/* A rack as c says and an engine talking to it. */
static int start(fixture *f, session *s, rack_config c, uint32_t timeout_ms, int wrap)
{
    return fx_start(f, c) != 0 || session_open(s, f->port, timeout_ms, wrap) != 0 ? -1 : 0;
}

/* A rack answering exception code for registers lo..hi (times: 0 always). */
static rack_config exc_config(int code, uint32_t lo, uint32_t hi, long times)
{
    rack_config c = fx_config(512);
    c.f.exc_code = code;
    c.f.exc_lo = lo;
    c.f.exc_hi = hi;
    c.f.exc_times = times;
    return c;
}

/* Every patched register read back independently; unpatched ones in the span stay 0. */
static uint16_t regs1[512], regs2[512];
static int read_all(const fixture *f)
{
    memset(regs1, 0xff, sizeof regs1);
    memset(regs2, 0xff, sizeof regs2);
    return fx_read(f, 1, 0, 200, regs1) | fx_read(f, 2, 0, 200, regs2);
}

static uint16_t reg_of(const push_chan *c) { return c->unit == 1 ? regs1[c->reg] : regs2[c->reg]; }

static void check_all_at(const double *lev)
{
    for (int i = 0; i < NCH; i++) {
        const push_chan *c = &chans[i];
        long want = brute_register(c->curve, c->scale, lev[c->lum]);
        if (reg_of(c) != want)
            fprintf(stderr, "unit %u reg %u: %u, want %ld\n", c->unit, c->reg, reg_of(c), want);
        CHECK_EQ_INT(reg_of(c), want);
    }
}

/* Read every register back from the rack: each holds its level through its law. */
static void rack_holds(const fixture *f, const double *lev)
{
    CHECK(read_all(f) == 0);
    check_all_at(lev);
}

TEST(cut_every_law_and_scale)
{
    fixture f;
    session s;
    if (start(&f, &s, fx_config(512), 2000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    CHECK(session_push(&s, lev_a, &clk) == LUX_OK);
    CHECK_EQ_INT(s.r.unconfirmed, 0);
    CHECK_EQ_INT(s.r.frames_planned, 1);
    CHECK_EQ_INT(s.r.requests, REQS_PER_FRAME);
    CHECK_EQ_INT(t, 0); /* a cut does not wait */
    rack_holds(&f, lev_a);
    for (int r = 40; r < 200; r++) /* between the patched registers of unit 2 */
        if (r < 100 || (r - 100) % 3 != 0)
            CHECK_EQ_INT(regs2[r], 0);
    session_close(&s);
    fx_stop(&f);
}

/* The values register c passes through when its output fades from a to b in nf frames. */
static int on_path(const push_chan *c, double a, double b, uint32_t nf, long v)
{
    for (uint32_t k = 1; k <= nf; k++) {
        long want = brute_register(c->curve, c->scale, k == nf ? b : a + (b - a) * k / nf);
        if (labs(v - want) <= 1)
            return 1;
    }
    return 0;
}

/* Walk the rack log from offset: per channel the values written, checked to be monotonic
 * from its start value toward the target, on the fade path, ending on the target. */
static void check_fade_log(const fixture *f, size_t from, const uint16_t *start,
                           const double *afrom, const double *lev, uint32_t nf)
{
    static long last[NCH];
    static int changes[NCH];
    for (int i = 0; i < NCH; i++) {
        last[i] = start[i];
        changes[i] = 0;
    }
    for (const char *p = f->log + from; *p;) {
        unsigned u, reg, o, n;
        if (sscanf(p, "unit %u reg %u: %u -> %u", &u, &reg, &o, &n) == 4) {
            for (int i = 0; i < NCH; i++) {
                const push_chan *c = &chans[i];
                if (c->unit != u || c->reg != reg)
                    continue;
                long want_target = brute_register(c->curve, c->scale, lev[c->lum]);
                long dir = want_target - (long)start[i];
                CHECK_EQ_INT(o, last[i]);
                CHECK((long)(n - (long)last[i]) * dir >= 0); /* never backwards */
                CHECK(on_path(c, afrom[i], lev[c->lum], nf, n));
                last[i] = n;
                changes[i]++;
            }
        }
        const char *nl = strchr(p, '\n');
        if (nl == NULL)
            break;
        p = nl + 1;
    }
    for (int i = 0; i < NCH; i++) {
        const push_chan *c = &chans[i];
        CHECK_EQ_INT(last[i], brute_register(c->curve, c->scale, lev[c->lum]));
        CHECK(changes[i] <= (int)nf);
    }
}

TEST(fade_from_rack_levels)
{
    fixture f;
    session s;
    if (start(&f, &s, fx_config(512), 2000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    CHECK(session_push(&s, lev_a, &clk) == LUX_OK);
    /* a fresh engine (nothing sent before) must take its start from the rack itself */
    session s2;
    CHECK(session_open(&s2, f.port, 2000, 0) == 0);
    static uint16_t start[NCH];
    static double afrom[NCH];
    CHECK(read_all(&f) == 0);
    for (int i = 0; i < NCH; i++) {
        start[i] = reg_of(&chans[i]);
        afrom[i] = law_out(chans[i].curve, (double)start[i] / chans[i].scale);
    }
    fx_sync(&f);
    size_t mark = f.loglen;
    s2.o.fade_s = 0.4;
    s2.o.tick_hz = 25;
    int64_t t0 = t;
    CHECK(session_push(&s2, lev_b, &clk) == LUX_OK);
    CHECK_EQ_INT(s2.r.frames_planned, 10);
    CHECK_EQ_INT(s2.r.frames_sent, 10);
    CHECK_EQ_INT(s2.r.start_read, NCH);
    CHECK_EQ_INT(s2.r.requests, 10 * REQS_PER_FRAME);
    CHECK_EQ_INT(t - t0, 400000000); /* the last frame is due at the fade's end */
    rack_holds(&f, lev_b);
    fx_sync(&f);
    check_fade_log(&f, mark, start, afrom, lev_b, 10);
    session_close(&s2);
    session_close(&s);
    fx_stop(&f);
}

TEST(fade_from_last_sent_when_reads_fail)
{
    fixture f;
    session s;
    if (start(&f, &s, fx_config(512), 2000, 1) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    CHECK(session_push(&s, lev_a, &clk) == LUX_OK);
    /* someone else changes the rack meanwhile; reads fail, so the fade starts from A */
    modbus_t *ctx = modbus_new_tcp("127.0.0.1", f.port);
    CHECK(ctx != NULL && modbus_connect(ctx) == 0);
    static uint16_t ones[200];
    for (int i = 0; i < 200; i++)
        ones[i] = 1;
    modbus_set_slave(ctx, 1);
    CHECK(modbus_write_registers(ctx, 0, 100, ones) == 100);
    CHECK(modbus_write_registers(ctx, 100, 100, ones) == 100);
    modbus_close(ctx);
    modbus_free(ctx);
    CHECK(read_all(&f) == 0);
    static double afrom[NCH];
    for (int i = 0; i < NCH; i++) {
        const push_chan *c = &chans[i];
        CHECK_EQ_INT(reg_of(c), i < 200 && c->unit == 1 ? 1 : reg_of(c));
        afrom[i] = law_out(c->curve, (double)brute_register(c->curve, c->scale, lev_a[c->lum]) /
                                         c->scale);
    }
    s.fault.ops_mask = HAL_MB_FAULT_READ;
    s.fault.fail_from = 0;
    fx_sync(&f);
    size_t mark = f.loglen;
    s.o.fade_s = 0.2;
    CHECK(session_push(&s, lev_b, &clk) == LUX_OK);
    CHECK_EQ_INT(s.r.start_read, 0);
    CHECK_EQ_INT(s.r.frames_sent, 5);
    /* the first value of each register (after the stranger's 1) lies on the path from A */
    fx_sync(&f);
    for (const char *p = f.log + mark; *p;) {
        unsigned u, reg, o, n;
        if (sscanf(p, "unit %u reg %u: %u -> %u", &u, &reg, &o, &n) == 4)
            for (int i = 0; i < NCH; i++)
                if (chans[i].unit == u && chans[i].reg == reg)
                    CHECK(on_path(&chans[i], afrom[i], lev_b[chans[i].lum], 5, n));
        const char *nl = strchr(p, '\n');
        if (nl == NULL)
            break;
        p = nl + 1;
    }
    rack_holds(&f, lev_b);
    session_close(&s);

    /* no last values and no read-back: a cut, one change per register */
    session s2;
    CHECK(session_open(&s2, f.port, 2000, 1) == 0);
    s2.fault.ops_mask = HAL_MB_FAULT_READ;
    s2.fault.fail_from = 0;
    s2.o.fade_s = 0.2;
    fx_sync(&f);
    mark = f.loglen;
    CHECK(session_push(&s2, lev_a, &clk) == LUX_OK);
    fx_stop(&f);
    int changes = 0;
    for (const char *p = f.log + mark; (p = strstr(p, "reg ")) != NULL; p++)
        changes++;
    int differ = 0;
    for (int i = 0; i < NCH; i++) {
        const push_chan *c = &chans[i];
        differ += brute_register(c->curve, c->scale, lev_a[c->lum]) !=
                  brute_register(c->curve, c->scale, lev_b[c->lum]);
    }
    CHECK_EQ_INT(changes, differ);
    session_close(&s2);
}

TEST(drop_mid_fade)
{
    rack_config c = fx_config(512);
    c.f.drop_after = 3 * REQS_PER_FRAME + 5; /* inside the fade's 2nd frame (after reads) */
    fixture f;
    session s;
    if (start(&f, &s, c, 2000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    s.o.fade_s = 0.4;
    CHECK(session_push(&s, lev_b, &clk) == LUX_OK);
    CHECK_EQ_INT(s.r.reconnects, 1);
    CHECK_EQ_INT(s.r.retries, 1);
    CHECK_EQ_INT(s.r.unconfirmed, 0);
    rack_holds(&f, lev_b);
    fx_stop(&f);
    CHECK_EQ_INT(fx_count(&f, "fault: dropping"), 1);
    session_close(&s);
}

TEST(exception_range_is_named)
{
    rack_config c = exc_config(HAL_MB_EXC_ILLEGAL_ADDRESS, 50, 52, 0);
    fixture f;
    session s;
    if (start(&f, &s, c, 2000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    CHECK(session_push(&s, lev_a, &clk) == LUX_EDEVICE);
    CHECK_EQ_INT(s.r.refused, 3);
    CHECK_EQ_INT(s.r.unconfirmed, 3);
    CHECK_EQ_INT(s.r.retries, 0); /* refusal is not retried */
    for (uint32_t i = 0; i < s.e.n; i++) {
        const push_chan *ch = &s.e.ch[i];
        int bad = ch->unit == 1 && ch->reg >= 50 && ch->reg <= 52;
        CHECK_EQ_INT(s.e.confirmed[i], !bad);
    }
    /* everything else arrived: read around the refused range */
    memset(regs1, 0, sizeof regs1);
    CHECK(fx_read(&f, 1, 0, 50, regs1) == 0 && fx_read(&f, 1, 53, 147, regs1 + 53) == 0);
    CHECK(fx_read(&f, 2, 0, 50, regs2) == 0 && fx_read(&f, 2, 53, 147, regs2 + 53) == 0);
    for (int i = 0; i < NCH; i++) {
        const push_chan *ch = &chans[i];
        if (ch->unit == 1 && ch->reg >= 50 && ch->reg <= 52)
            continue;
        CHECK_EQ_INT(reg_of(ch), brute_register(ch->curve, ch->scale, lev_a[ch->lum]));
    }
    session_close(&s);
    fx_stop(&f);
}

TEST(busy_then_success)
{
    rack_config c = exc_config(HAL_MB_EXC_BUSY, 10, 12, 2);
    fixture f;
    session s;
    if (start(&f, &s, c, 2000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    CHECK(session_push(&s, lev_a, &clk) == LUX_OK);
    CHECK_EQ_INT(s.r.retries, 2);
    CHECK_EQ_INT(s.r.reconnects, 0); /* a busy answer is a good connection */
    CHECK_EQ_INT(t, (20 + 40) * 1000000); /* two back-offs, doubling */
    rack_holds(&f, lev_a);
    session_close(&s);
    fx_stop(&f);
}

TEST(slow_slave)
{
    /* slower than the response timeout once: time out, reconnect, succeed */
    rack_config c = fx_config(512);
    c.f.delay_ms = 300;
    c.f.delay_first = 1;
    fixture f;
    session s;
    if (start(&f, &s, c, 100, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    hal_clock clk = hal_clock_monotonic();
    s.o.retries = 10;
    CHECK(session_push(&s, lev_a, &clk) == LUX_OK);
    CHECK(s.r.retries >= 1);
    CHECK(s.r.reconnects >= 1);
    rack_holds(&f, lev_a);
    session_close(&s);
    fx_stop(&f);

    /* slow but within the timeout: no retry at all */
    c.f.delay_ms = 5;
    c.f.delay_first = 0;
    if (start(&f, &s, c, 5000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    CHECK(session_push(&s, lev_b, &clk) == LUX_OK);
    CHECK_EQ_INT(s.r.retries, 0);
    rack_holds(&f, lev_b);
    session_close(&s);
    fx_stop(&f);
}

TEST(connection_refused)
{
    int sk;
    int port = fx_refusing_port(&sk);
    if (port == 0)
        FAIL("could not bind on 127.0.0.1");
    session s;
    CHECK(session_open(&s, port, 500, 0) == 0);
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    s.o.retries = 3;
    s.o.fade_s = 1.0;
    CHECK(session_push(&s, lev_a, &clk) == LUX_EDEVICE);
    CHECK_EQ_INT(s.r.unconfirmed, NCH);
    CHECK_EQ_INT(s.r.retries, 3);
    CHECK_EQ_INT(s.r.frames_sent, 0);
    CHECK(strstr(s.r.what, "connect") != NULL);
    CHECK_EQ_INT(t, (20 + 40 + 80) * 1000000); /* bounded back-off, then give up */
    session_close(&s);
    close(sk);
}

TEST(refused_first_connections)
{
    rack_config c = fx_config(512);
    c.f.refuse = 2;
    fixture f;
    session s;
    if (start(&f, &s, c, 2000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    CHECK(session_push(&s, lev_a, &clk) == LUX_OK);
    CHECK_EQ_INT(s.r.retries, 2);
    rack_holds(&f, lev_a);
    session_close(&s);
    fx_stop(&f);
    CHECK_EQ_INT(fx_count(&f, "fault: refusing"), 2);
}

TEST(rebooting_rack)
{
    rack_config c = fx_config(512);
    c.f.reboot_after = 2 * REQS_PER_FRAME + 10;
    c.f.down_ms = 300;
    fixture f;
    session s;
    if (start(&f, &s, c, 1000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    hal_clock clk = hal_clock_monotonic();
    s.o.retries = 10; /* 20+40+...+200 ms caps: far more than the 300 ms away */
    s.o.fade_s = 0.2;
    CHECK(session_push(&s, lev_b, &clk) == LUX_OK);
    CHECK(s.r.retries >= 2); /* dropped, then refused at least once while away */
    CHECK_EQ_INT(s.r.unconfirmed, 0);
    rack_holds(&f, lev_b); /* the rack forgot everything: the whole frame was resent */
    session_close(&s);
    fx_stop(&f);
    CHECK_EQ_INT(fx_count(&f, "rebooting"), 1);
    CHECK_EQ_INT(fx_count(&f, "back after reboot"), 1);
}

/* A clock that raises the stop flag on its k-th sleep, as Ctrl-C would mid-fade. */
typedef struct stop_clock {
    int64_t t;
    int sleeps, stop_at;
    volatile sig_atomic_t *flag;
} stop_clock;
static int64_t sc_now(void *self) { return ((stop_clock *)self)->t; }
static int sc_sleep(void *self, int64_t t)
{
    stop_clock *c = self;
    if (++c->sleeps == c->stop_at) {
        *c->flag = 1;
        return -1; /* as a signal interrupts clock_nanosleep */
    }
    if (t > c->t)
        c->t = t;
    return 0;
}
static const hal_clock_ops sc_ops = {sc_now, sc_sleep};

TEST(stop_finishes_the_frame)
{
    fixture f;
    session s;
    if (start(&f, &s, fx_config(512), 2000, 0) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    volatile sig_atomic_t stop = 0;
    stop_clock sc = {0, 0, 4, &stop};
    hal_clock clk = {&sc_ops, &sc};
    s.o.fade_s = 0.4;
    s.o.stop = &stop;
    CHECK(session_push(&s, lev_b, &clk) == LUX_EINTR);
    CHECK(s.r.interrupted);
    CHECK_EQ_INT(s.r.frames_sent, 4); /* frames 1..3 slept after, the 4th sleep was cut */
    CHECK(read_all(&f) == 0);
    /* consistent: every register holds frame 4 of 10 of the fade from black */
    int not_at_target = 0;
    for (int i = 0; i < NCH; i++) {
        const push_chan *c = &chans[i];
        long want = brute_register(c->curve, c->scale, lev_b[c->lum] * 4 / 10);
        CHECK(labs((long)reg_of(c) - want) <= 1);
        not_at_target += reg_of(c) != brute_register(c->curve, c->scale, lev_b[c->lum]);
    }
    CHECK_EQ_INT(s.r.unconfirmed, not_at_target);
    session_close(&s);
    fx_stop(&f);
}

TEST(verify_reads_back)
{
    fixture f;
    session s;
    if (start(&f, &s, fx_config(512), 2000, 1) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    s.o.verify = 1;
    CHECK(session_push(&s, lev_a, &clk) == LUX_OK);
    CHECK_EQ_INT(s.r.verified, NCH);
    /* writes confirmed but the read-back fails: not verified, so not confirmed */
    s.fault.ops_mask = HAL_MB_FAULT_READ;
    s.fault.fail_from = 0;
    s.o.retries = 2;
    CHECK(session_push(&s, lev_b, &clk) == LUX_EDEVICE);
    CHECK_EQ_INT(s.r.verified, 0);
    CHECK_EQ_INT(s.r.unconfirmed, NCH);
    session_close(&s);
    fx_stop(&f);
}

/* Fail each call in turn: once (the push must recover), or for good (what the result
 * calls confirmed must be true on the rack). */
TEST(fault_sweep)
{
    fixture f;
    if (fx_start(&f, fx_config(512)) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    for (long k = 0; k < 4 * REQS_PER_FRAME + 8; k += 5) {
        for (int forever = 0; forever < 2; forever++) {
            session s;
            CHECK(session_open(&s, f.port, 2000, 1) == 0);
            const double *lev = (k / 5 + forever) % 2 ? lev_a : lev_b;
            s.fault.fail_from = k;
            s.fault.fail_n = forever ? 0 : 1;
            s.fault.fail_exception = (k / 5) % 3 == 2 ? HAL_MB_EXC_BUSY : 0;
            s.o.retries = 2;
            s.o.fade_s = 0.12; /* 3 frames */
            lux_status st = session_push(&s, lev, &clk);
            CHECK(read_all(&f) == 0);
            int wrong = 0;
            for (uint32_t i = 0; i < s.e.n; i++) {
                const push_chan *c = &s.e.ch[i];
                int at = reg_of(c) == brute_register(c->curve, c->scale, lev[c->lum]);
                if (s.e.confirmed[i] && !at)
                    wrong++;
            }
            CHECK_EQ_INT(wrong, 0);
            if (!forever) {
                CHECK(st == LUX_OK);
                check_all_at(lev);
            } else {
                CHECK(st == LUX_OK || st == LUX_EDEVICE || st == LUX_ETIMEOUT);
                CHECK((st == LUX_OK) == (s.r.unconfirmed == 0));
            }
            session_close(&s);
        }
    }
    fx_stop(&f);
}

TEST(init_refuses_bad_patch)
{
    lux_arena a;
    push_engine e;
    lux_diag d;
    push_chan two[2] = {{0, 1, 5, 0, 10000}, {1, 1, 5, 1, 255}};
    arena_init(&a, block, sizeof block, 0);
    CHECK(push_init(&e, &a, two, 2, &d) == LUX_EINVAL);
    CHECK(strstr(d.msg, "share unit 1 register 5") != NULL);
    two[1].unit = 2;
    arena_init(&a, block, sizeof block, 0);
    CHECK(push_init(&e, &a, two, 2, &d) == LUX_OK);
    const push_chan bad[4] = {{0, 0, 1, 0, 100}, {0, 248, 1, 0, 100}, {0, 1, 1, 9, 100},
                              {0, 1, 1, 0, 0}};
    for (int i = 0; i < 4; i++) {
        arena_init(&a, block, sizeof block, 0);
        CHECK(push_init(&e, &a, &bad[i], 1, &d) == LUX_EINVAL);
    }
    arena_init(&a, block, push_bytes(NCH) / 2, 0); /* too small: a clean ENOMEM */
    CHECK(push_init(&e, &a, chans, NCH, &d) == LUX_ENOMEM);
}

int main(void)
{
    make_patch();
    RUN(cut_every_law_and_scale);
    RUN(fade_from_rack_levels);
    RUN(fade_from_last_sent_when_reads_fail);
    RUN(drop_mid_fade);
    RUN(exception_range_is_named);
    RUN(busy_then_success);
    RUN(slow_slave);
    RUN(connection_refused);
    RUN(refused_first_connections);
    RUN(rebooting_rack);
    RUN(stop_finishes_the_frame);
    RUN(verify_reads_back);
    RUN(fault_sweep);
    RUN(init_refuses_bad_patch);
    return TEST_DONE();
}
