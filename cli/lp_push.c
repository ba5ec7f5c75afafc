/* luxpaint push: send a look to the dimmer racks over Modbus (core/push.c) and to DMX
 * universes through OLA (core/push_dmx.c), one output per --to (or the venue's [output] to,
 * which may list several, blank-separated): at most one Modbus address, any number of
 * ola:U[,U...] / ola://HOST:PORT/U outputs; each DMX luminaire goes to the output listing
 * its universe. The DMX outputs fade in step with the Modbus one (frame k of each goes out
 * after the rack confirmed its frame k), or on their own clock when there is no Modbus
 * output; the hold (--hold) comes after the fade. Everything is sized and
 * allocated at start-up (one arena, one libmodbus context, one OLA client per output);
 * Ctrl-C finishes the frame in flight and stops. Prints "key value" lines, then every
 * luminaire not confirmed / not sent. Exit 0 only when every output took the whole look. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../config/look.h"
#include "../config/parse.h"
#include "../config/patch.h"
#include "../core/dimmer.h"
#include "../core/lpv.h"
#include "../core/push.h"
#include "../core/push_dmx.h"
#include "../hal/clock.h"
#include "../hal/dmx.h"
#include "../hal/mb.h"
#include "../hal/ola.h"
#include "lp_util.h"

static volatile sig_atomic_t push_stop;

static void on_sigint(int sig)
{
    (void)sig;
    push_stop = 1;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: luxpaint push LOOK.ini --venue VENUE.lpv [--to ADDRESS ...] [--fade SECONDS]\n"
            "                     [--tick HZ] [--hold SECONDS] [--patch PATCH.ini] [--timeout MS]\n"
            "                     [--retries N] [--verify]\n"
            "  --to ADDRESS      one output each: tcp://HOST:PORT or rtu:/dev/ttyUSB0?baud=19200\n"
            "                    (Modbus, at most one), ola:U[,U...] (olad on this box) or\n"
            "                    ola://HOST:PORT/U[,U...] (DMX universes through OLA)\n"
            "                    (default: the venue's [output] to, blank-separated)\n"
            "  --hold SECONDS    DMX: resend the final frame at the tick this long (default 0)\n"
            "  --fade SECONDS    fade from the rack's current levels (default 0: a cut)\n"
            "  --tick HZ         frames per second while fading (default 25)\n"
            "  --patch PATCH.ini [luminaire NAME] unit_id/register/curve/scale overrides\n"
            "  --timeout MS      reply timeout (default 500)\n"
            "  --retries N       reconnect-and-resend attempts per frame (default 5)\n"
            "  --verify          read every register back at the end\n"
            "exit status: 0 every register confirmed and every universe sent, 1 usage, 2 bad\n"
            "input, 3 registers not confirmed or universes not sent (listed: olad missing, no\n"
            "output port) or interrupted, 4 out of memory budget\n");
}

/* "FILE:LINE: msg", "FILE: section S: msg" or "FILE: msg"; returns the exit status. */
static int bad_value(const char *flag, const char *v)
{
    return lp_bad_flag("push", flag, v, "a number in its range (see luxpaint push --help)");
}

#define MAX_OUTPUTS 8

typedef struct push_args {
    const char *look, *venue, *to, *patch;
    const char *tos[MAX_OUTPUTS];
    int nto;
    push_opts o;
    double hold_s;
    uint32_t timeout_ms;
} push_args;

static int parse_args(int argc, char **argv, push_args *a)
{
    memset(a, 0, sizeof *a);
    push_opts_default(&a->o);
    a->timeout_ms = 500;
    const char *fade = NULL, *tick = NULL, *timeout = NULL, *retries = NULL, *hold = NULL;
    const lp_opt opts[] = {{"--venue", .value = &a->venue},
                           {"--to", .list = a->tos, .cap = MAX_OUTPUTS, .count = &a->nto},
                           {"--hold", .value = &hold},
                           {"--patch", .value = &a->patch}, {"--fade", .value = &fade},
                           {"--tick", .value = &tick},      {"--timeout", .value = &timeout},
                           {"--retries", .value = &retries}, {"--verify", .flag = &a->o.verify}};
    int rc = lp_args("push", argc, argv, opts, sizeof opts / sizeof opts[0], &a->look, 1, usage);
    if (rc >= 0)
        return rc == 0 ? -1 : rc;
    if (a->look == NULL || a->venue == NULL)
        return lp_usage_error(usage);
    double x;
    long n;
    if (fade != NULL) {
        if (parse_double(fade, &x) != LUX_OK || x < 0 || x > 3600)
            return bad_value("--fade", fade);
        a->o.fade_s = x;
    }
    if (tick != NULL) {
        if (parse_double(tick, &x) != LUX_OK || x < 1 || x > 1000)
            return bad_value("--tick", tick);
        a->o.tick_hz = x;
    }
    if (hold != NULL) {
        if (parse_double(hold, &x) != LUX_OK || x < 0 || x > 86400)
            return bad_value("--hold", hold);
        a->hold_s = x;
    }
    a->to = a->nto > 0 ? a->tos[0] : NULL;
    if (timeout != NULL) {
        if (parse_long(timeout, 1, 600000, &n) != LUX_OK)
            return bad_value("--timeout", timeout);
        a->timeout_ms = (uint32_t)n;
    }
    if (retries != NULL) {
        if (parse_long(retries, 0, 1000, &n) != LUX_OK)
            return bad_value("--retries", retries);
        a->o.retries = (uint32_t)n;
    }
    return 0;
}

/* Why channel i is not confirmed, in words. */
static const char *why(const push_engine *e, uint32_t i, char *buf, size_t cap)
{
    if (e->refused[i])
        snprintf(buf, cap, "refused by the rack");
    else if (!e->sent_run[i])
        snprintf(buf, cap, "never confirmed");
    else if (e->sent[i] != e->target[i])
        snprintf(buf, cap, "last confirmed %u", e->sent[i]);
    else
        snprintf(buf, cap, "read back differs");
    return buf;
}

/* What pushing takes beyond the venue: levels, the patch, the channels, the Modbus
 * engine, and for each possible DMX output its channels and engine (sized for the most
 * universes an output may list: the outputs are known only once the venue is read). */
static int push_reserve(const lpv_info *in, engine_resv *r, void *u)
{
    (void)u;
    size_t n = in->nlum ? in->nlum : 1;
    r[0] = (engine_resv){"push state", 0, NULL};
    r[0].bytes = arena_need(n * sizeof(double), 16) + arena_need(n * sizeof(patch_slot), 16) +
           arena_need(n * sizeof(push_chan), 16) + push_bytes(in->nlum) +
           arena_need(n * sizeof(push_dmx_chan), 16) +
           MAX_OUTPUTS * (arena_need(n * sizeof(push_dmx_chan), 16) +
                          push_dmx_bytes(in->nlum, HAL_DMX_MAX_UNIVERSES));
    return 1;
}

typedef struct dmx_out {    /* one ola: output */
    const char *text;       /* as given */
    hal_dmx_addr addr;
    hal_dmx link;
    push_dmx_engine e;
    push_dmx_result r;
} dmx_out;

typedef struct outputs {
    const char *mb;         /* the Modbus address, NULL when none */
    int from_venue;         /* the list came from [output] to */
    int ndmx;
    dmx_out dmx[MAX_OUTPUTS];
    char split[LUX_TEXT_MAX]; /* the venue's list, cut at blanks */
} outputs;

/* Sort the outputs into one Modbus address and the DMX ones; returns an exit status. */
static int sort_outputs(const push_args *a, const lux_venue *v, outputs *out, lux_diag *d)
{
    const char *list[MAX_OUTPUTS];
    int n = 0;
    memset(out, 0, sizeof *out);
    for (int i = 0; i < a->nto; i++)
        list[n++] = a->tos[i];
    if (n == 0) {
        out->from_venue = 1;
        snprintf(out->split, sizeof out->split, "%s", v->output_to);
        for (char *t = strtok(out->split, " \t"); t != NULL; t = strtok(NULL, " \t")) {
            if (n == MAX_OUTPUTS) {
                snprintf(d->section, sizeof d->section, "output");
                lux_diag_set(d, LUX_EFORMAT, 0, "output", "more than %d outputs", MAX_OUTPUTS);
                return lp_report_diag(a->venue, d, LUX_EFORMAT);
            }
            list[n++] = t;
        }
    }
    if (n == 0) {
        fprintf(stderr, "luxpaint push: no output: give --to or [output] to in the venue\n");
        return LUX_EXIT_USAGE;
    }
    for (int i = 0; i < n; i++) {
        if (!hal_dmx_is_addr(list[i])) {
            if (out->mb != NULL) {
                fprintf(stderr, "luxpaint push: two Modbus outputs (%s, %s): give one\n",
                        out->mb, list[i]);
                return LUX_EXIT_USAGE;
            }
            out->mb = list[i];
            continue;
        }
        dmx_out *o = &out->dmx[out->ndmx++];
        o->text = list[i];
        if (hal_dmx_parse_addr(list[i], &o->addr, d) != LUX_OK) {
            if (!out->from_venue) {
                fprintf(stderr, "luxpaint push: --to %s: %s\n", list[i], d->msg);
                return LUX_EXIT_USAGE;
            }
            snprintf(d->section, sizeof d->section, "output");
            return lp_report_diag(a->venue, d, LUX_EFORMAT);
        }
        for (int k = 0; k + 1 < out->ndmx; k++)
            for (uint32_t x = 0; x < o->addr.nuniverses; x++)
                for (uint32_t y = 0; y < out->dmx[k].addr.nuniverses; y++)
                    if (o->addr.universes[x] == out->dmx[k].addr.universes[y]) {
                        fprintf(stderr, "luxpaint push: universe %u is in two outputs (%s, "
                                        "%s)\n", o->addr.universes[x], out->dmx[k].text,
                                o->text);
                        return LUX_EXIT_USAGE;
                    }
    }
    return LUX_EXIT_OK;
}

/* Print a Modbus push's result lines and what was not confirmed. */
static void report_modbus(const push_engine *e, const push_result *r, const hal_mb_addr *addr,
                          const lux_venue *v, int verify, double ms)
{
    char where[300];
    hal_mb_format_addr(addr, where, sizeof where);
    printf("to %s\n", where);
    printf("registers %u\n", e->n);
    printf("frames %u\n", r->frames_sent);
    printf("frames_planned %u\n", r->frames_planned);
    printf("frames_skipped %u\n", r->frames_skipped);
    printf("requests %u\n", r->requests);
    printf("retries %u\n", r->retries);
    printf("reconnects %u\n", r->reconnects);
    printf("start_read %u\n", r->start_read);
    if (verify)
        printf("verified %u\n", r->verified);
    printf("confirmed %u\n", e->n - r->unconfirmed);
    printf("unconfirmed %u\n", r->unconfirmed);
    printf("time_ms %.0f\n", ms);
    fflush(stdout);
    if (r->interrupted)
        fprintf(stderr, "luxpaint push: interrupted: stopped after frame %u of %u; every "
                        "register holds that frame\n", r->frames_sent, r->frames_planned);
    if (r->unconfirmed > 0) {
        fprintf(stderr, "luxpaint push: %u of %u registers not confirmed%s%s:\n", r->unconfirmed,
                e->n, r->what[0] ? "; last error: " : "", r->what);
        for (uint32_t i = 0; i < e->n; i++) {
            if (e->confirmed[i])
                continue;
            const push_chan *c = &e->ch[i];
            char b[64];
            fprintf(stderr, "not confirmed: %s unit %u register %u (wanted %u, %s)\n",
                    v->lum[c->lum].name, c->unit, c->reg, e->target[i], why(e, i, b, sizeof b));
        }
    }
}

/* Print a DMX output's result lines and, per universe not sent, why and its luminaires. */
static void report_dmx(const dmx_out *o, const lux_venue *v, double ms)
{
    const push_dmx_engine *e = &o->e;
    const push_dmx_result *r = &o->r;
    char where[300];
    hal_dmx_format_addr(&o->addr, where, sizeof where);
    uint32_t sent = 0;
    for (uint32_t j = 0; j < e->nu; j++)
        sent += e->sent[j];
    printf("dmx_to %s\n", where);
    printf("dmx_universes %u\n", e->nu);
    printf("dmx_luminaires %u\n", e->n);
    printf("dmx_frames %u\n", r->frames_sent);
    printf("dmx_frames_planned %u\n", r->frames_planned);
    printf("dmx_frames_held %u\n", r->frames_held);
    printf("dmx_frames_skipped %u\n", r->frames_skipped);
    printf("dmx_retries %u\n", r->retries);
    printf("dmx_start_read %u\n", r->start_read);
    printf("dmx_sent_universes %u\n", sent);
    printf("dmx_unsent_universes %u\n", e->nu - sent);
    printf("dmx_time_ms %.0f\n", ms);
    fflush(stdout);
    if (r->interrupted)
        fprintf(stderr, "luxpaint push: %s: interrupted after frame %u of %u; every universe "
                        "holds that frame\n", where, r->frames_sent, r->frames_planned);
    for (uint32_t j = 0; j < e->nu; j++) {
        if (e->sent[j] || (r->interrupted && r->status == LUX_EINTR))
            continue;
        const char *why_not = r->no_olad           ? "olad not reachable"
                              : !e->usable[j]      ? "no output port patched in olad"
                                                   : "the link failed";
        fprintf(stderr, "not sent: universe %u (%s%s%s):", e->u[j], why_not,
                r->what[0] && e->usable[j] ? ": " : r->no_olad ? ": " : "",
                e->usable[j] || r->no_olad ? r->what : "");
        int any = 0;
        for (uint32_t i = 0; i < e->n; i++)
            if (e->ch[i].universe == e->u[j]) {
                fprintf(stderr, "%s %s", any ? "," : "", v->lum[e->ch[i].lum].name);
                any = 1;
            }
        fprintf(stderr, "%s\n", any ? "" : " no luminaires");
    }
}

/* Start-up of one DMX output: its channels (those on its universes), engine and link. */
static int open_dmx(dmx_out *o, lux_arena *arena, const push_dmx_chan *all, uint32_t nall,
                    const push_args *a, const char *venue, lux_diag *d)
{
    push_dmx_chan *mine = NULL;
    size_t n = nall ? nall : 1;
    if (arena_array(arena, n, sizeof *mine, (void **)&mine) != LUX_OK) {
        fprintf(stderr, "luxpaint push: arena too small\n");
        return LUX_EXIT_BUDGET;
    }
    uint32_t k = 0;
    for (uint32_t i = 0; i < nall; i++)
        for (uint32_t j = 0; j < o->addr.nuniverses; j++)
            if (all[i].universe == o->addr.universes[j])
                mine[k++] = all[i];
    lux_status s = push_dmx_init(&o->e, arena, mine, k, o->addr.universes, o->addr.nuniverses,
                                 d);
    if (s != LUX_OK)
        return lp_report_diag(venue, d, s);
    if ((s = hal_ola_open(&o->link, &o->addr, a->timeout_ms, d)) != LUX_OK) {
        fprintf(stderr, "luxpaint push: %s: %s\n", o->text, d->msg);
        return LUX_EXIT_DEVICE;
    }
    return LUX_EXIT_OK;
}

typedef struct dmx_step { /* what the Modbus engine's frame hook needs */
    outputs *out;
    const double *levels;
    const hal_clock *clk;
    const push_dmx_opts *o;
} dmx_step;

/* push_opts.on_frame: frame k of nf of every DMX output, right after the rack's. */
static void on_modbus_frame(void *ctx, uint32_t k, uint32_t nf)
{
    dmx_step *ds = ctx;
    for (int i = 0; i < ds->out->ndmx; i++) {
        dmx_out *o = &ds->out->dmx[i];
        push_dmx_frame(&o->e, ds->levels, &o->link, ds->clk, ds->o, k, nf, &o->r);
    }
}

/* Luminaires with a level but nowhere to go: no patch, or no output for their patch. */
static void warn_unrouted(const lux_venue *v, const patch_slot *slots, const double *levels,
                          const outputs *out)
{
    for (uint32_t j = 0; j < v->nlum; j++) {
        const patch_slot *p = &slots[j];
        if (!(levels[j] > 0))
            continue;
        int routed = 0;
        if (p->universe != 0) {
            for (int k = 0; k < out->ndmx; k++)
                for (uint32_t x = 0; x < out->dmx[k].addr.nuniverses; x++)
                    routed |= out->dmx[k].addr.universes[x] == p->universe;
        } else {
            routed = p->unit_id != 0 && out->mb != NULL;
        }
        if (routed)
            continue;
        if (p->universe != 0)
            fprintf(stderr, "luxpaint push: warning: luminaire %s has level %g on universe %u, "
                            "which no ola: output lists: not pushed\n", v->lum[j].name,
                    levels[j], p->universe);
        else if (p->unit_id != 0)
            fprintf(stderr, "luxpaint push: warning: luminaire %s has level %g on Modbus unit "
                            "%u but no Modbus output is given: not pushed\n", v->lum[j].name,
                    levels[j], p->unit_id);
        else
            fprintf(stderr, "luxpaint push: warning: luminaire %s has level %g but no dimmer "
                            "(unit_id 0): not pushed\n", v->lum[j].name, levels[j]);
    }
}

int lp_cmd_push(int argc, char **argv)
{
    push_args a;
    int rc = parse_args(argc, argv, &a);
    if (rc != 0)
        return rc < 0 ? LUX_EXIT_OK : rc;

    /* start-up: the venue and everything pushing takes, in one arena sized from the header */
    lux_engine en;
    engine_opts eo = {.no_solver = 1, .reserve = push_reserve};
    if ((rc = lp_start(&en, a.venue, &eo)) != 0)
        return rc;
    lux_diag d;
    memset(&d, 0, sizeof d);
    lux_status s;
    const lux_venue v = en.venue;
    size_t pbytes;
    void *pmem = engine_block(&en, "push state", &pbytes);
    lux_arena pa, *arena = &pa; /* the push state's block, carved once here */
    arena_init(arena, pmem, pbytes, 0);
    size_t n = v.nlum ? v.nlum : 1;
    double *levels = NULL;
    patch_slot *slots = NULL;
    push_chan *chans = NULL;
    push_dmx_chan *dchans = NULL;
    push_engine e;
    hal_mb link;
    hal_mb_lm lm;
    hal_mb_addr addr;
    static outputs out; /* large: the DMX links and engines */
    memset(&link, 0, sizeof link);
    memset(&out, 0, sizeof out);
    rc = LUX_EXIT_OK;
#define FAIL(expr)                                                                         \
    do {                                                                                   \
        rc = (expr);                                                                       \
        goto done;                                                                         \
    } while (0)
    if (arena_array(arena, n, sizeof *levels, (void **)&levels) != LUX_OK ||
        arena_array(arena, n, sizeof *slots, (void **)&slots) != LUX_OK ||
        arena_array(arena, n, sizeof *chans, (void **)&chans) != LUX_OK ||
        arena_array(arena, n, sizeof *dchans, (void **)&dchans) != LUX_OK) {
        fprintf(stderr, "luxpaint push: arena too small\n");
        FAIL(LUX_EXIT_BUDGET);
    }
    if ((s = look_read(a.look, &v, levels, &d)) != LUX_OK)
        FAIL(lp_report_diag(a.look, &d, s));
    patch_init(&v, slots);
    if (a.patch != NULL && (s = patch_read(a.patch, &v, slots, &d)) != LUX_OK)
        FAIL(lp_report_diag(a.patch, &d, s));
    if ((s = patch_check(&v, slots, &d)) != LUX_OK)
        FAIL(lp_report_diag(d.line > 0 ? a.patch : a.venue, &d, s));
    if ((rc = sort_outputs(&a, &v, &out, &d)) != LUX_EXIT_OK)
        goto done;
    uint32_t nch = patch_channels(&v, slots, chans);
    uint32_t ndc = patch_dmx_channels(&v, slots, dchans);
    warn_unrouted(&v, slots, levels, &out);
    if (out.mb != NULL) {
        if ((s = push_init(&e, arena, chans, nch, &d)) != LUX_OK)
            FAIL(lp_report_diag(a.venue, &d, s));
        if (hal_mb_parse_addr(out.mb, &addr, &d) != LUX_OK) {
            if (!out.from_venue) {
                fprintf(stderr, "luxpaint push: --to: %s\n", d.msg);
                FAIL(LUX_EXIT_USAGE);
            }
            snprintf(d.section, sizeof d.section, "output");
            FAIL(lp_report_diag(a.venue, &d, LUX_EFORMAT));
        }
        hal_mb_timeouts tmo = {a.timeout_ms, a.timeout_ms < 100 ? a.timeout_ms : 100};
        if ((s = hal_mb_open(&link, &lm, &addr, &tmo, &d)) != LUX_OK) {
            fprintf(stderr, "luxpaint push: %s: %s\n", out.mb, d.msg);
            FAIL(LUX_EXIT_DEVICE);
        }
    }
    for (int k = 0; k < out.ndmx; k++)
        if ((rc = open_dmx(&out.dmx[k], arena, dchans, ndc, &a, a.venue, &d)) != LUX_EXIT_OK)
            goto done;
    arena_seal(arena); /* start-up is over */

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sa.sa_flags = SA_RESTART; /* socket calls carry on; the fade's sleep wakes up */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    a.o.stop = &push_stop;

    /* LUX_PUSH_CLOCK=virtual (tests): frames paced by a virtual clock whose sleep advances
       its time, so no frame is ever late and every planned frame is sent, under any load */
    int64_t vt = 0;
    const char *ck = getenv("LUX_PUSH_CLOCK");
    hal_clock clk = ck != NULL && strcmp(ck, "virtual") == 0 ? hal_clock_virtual(&vt)
                                                                : hal_clock_monotonic();
    push_dmx_opts dopt;
    push_dmx_opts_default(&dopt);
    dopt.fade_s = a.o.fade_s;
    dopt.tick_hz = a.o.tick_hz;
    dopt.hold_s = a.hold_s;
    dopt.retries = a.o.retries;
    dopt.stop = &push_stop;
    int64_t t0 = hal_clock_now(&clk);
    dmx_step ds = {&out, levels, &clk, &dopt};
    if (out.mb != NULL) {
        for (int k = 0; k < out.ndmx; k++) /* in step with the rack's frames */
            push_dmx_start(&out.dmx[k].e, levels, &out.dmx[k].link, &dopt,
                           push_dmx_frames(&dopt), &out.dmx[k].r);
        a.o.on_frame = out.ndmx > 0 ? on_modbus_frame : NULL;
        a.o.on_frame_ctx = &ds;
        push_result r;
        s = push_run(&e, levels, &link, &clk, &a.o, &r);
        int64_t t1 = hal_clock_now(&clk);
        hal_mb_close(&link);
        report_modbus(&e, &r, &addr, &v, a.o.verify, (double)(t1 - t0) / 1e6);
        if (s != LUX_OK)
            rc = LUX_EXIT_DEVICE;
    }
    for (int k = 0; k < out.ndmx; k++) {
        dmx_out *o = &out.dmx[k];
        s = out.mb != NULL ? push_dmx_finish(&o->e, levels, &o->link, &clk, &dopt, &o->r)
                           : push_dmx_run(&o->e, levels, &o->link, &clk, &dopt, &o->r);
        int64_t t1 = hal_clock_now(&clk);
        hal_dmx_close(&o->link);
        report_dmx(o, &v, (double)(t1 - t0) / 1e6);
        if (s != LUX_OK)
            rc = LUX_EXIT_DEVICE;
        t0 = t1;
    }
done:
    hal_mb_destroy(&link);
    for (int k = 0; k < out.ndmx; k++)
        hal_dmx_destroy(&out.dmx[k].link);
    engine_stop(&en);
    return rc;
#undef FAIL
}
