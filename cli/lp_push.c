/* luxpaint push: send a look to the dimmer racks over Modbus (core/push.c). Everything is
 * sized and allocated at start-up (one arena, one libmodbus context); Ctrl-C finishes the
 * frame in flight and stops. Prints "key value" lines, then every luminaire whose register
 * was not confirmed. Exit 0 only when every register was confirmed at its target. */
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
#include "../hal/clock.h"
#include "../hal/mb.h"
#include "lp_rt.h"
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
            "usage: luxpaint push LOOK.ini --venue VENUE.lpv [--to ADDRESS] [--fade SECONDS]\n"
            "                     [--tick HZ] [--patch PATCH.ini] [--timeout MS] [--retries N]\n"
            "                     [--verify]\n"
            "  --to ADDRESS      tcp://HOST:PORT or rtu:/dev/ttyUSB0?baud=19200&parity=E\n"
            "                    (default: the venue's [output] to)\n"
            "  --fade SECONDS    fade from the rack's current levels (default 0: a cut)\n"
            "  --tick HZ         frames per second while fading (default 25)\n"
            "  --patch PATCH.ini [luminaire NAME] unit_id/register/curve/scale overrides\n"
            "  --timeout MS      reply timeout (default 500)\n"
            "  --retries N       reconnect-and-resend attempts per frame (default 5)\n"
            "  --verify          read every register back at the end\n"
            "exit status: 0 every register confirmed, 1 usage, 2 bad input, 3 registers not\n"
            "confirmed (listed) or interrupted, 4 out of memory budget\n");
}

/* "FILE:LINE: msg", "FILE: section S: msg" or "FILE: msg"; returns the exit status. */
static int bad_value(const char *flag, const char *v)
{
    fprintf(stderr, "luxpaint push: bad value '%s' for %s\n", v, flag);
    return LUX_EXIT_USAGE;
}

typedef struct push_args {
    const char *look, *venue, *to, *patch;
    push_opts o;
    uint32_t timeout_ms;
} push_args;

static int parse_args(int argc, char **argv, push_args *a)
{
    memset(a, 0, sizeof *a);
    push_opts_default(&a->o);
    a->timeout_ms = 500;
    const char *fade = NULL, *tick = NULL, *timeout = NULL, *retries = NULL;
    const lp_opt opts[] = {{"--venue", .value = &a->venue}, {"--to", .value = &a->to},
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

/* What pushing takes beyond the venue: levels, the patch, the channels, the engine. */
static size_t push_extra(const lpv_info *in, void *u)
{
    (void)u;
    size_t n = in->nlum ? in->nlum : 1;
    return arena_need(n * sizeof(double), 16) + arena_need(n * sizeof(patch_slot), 16) +
           arena_need(n * sizeof(push_chan), 16) + push_bytes(in->nlum);
}

int lp_cmd_push(int argc, char **argv)
{
    push_args a;
    int rc = parse_args(argc, argv, &a);
    if (rc != 0)
        return rc < 0 ? LUX_EXIT_OK : rc;

    /* start-up: the venue and everything pushing takes, in one arena sized from the header */
    lprt rt;
    if ((rc = lprt_open(&rt, a.venue, push_extra, NULL)) != 0)
        return rc;
    lux_diag d;
    memset(&d, 0, sizeof d);
    lux_status s;
    const lux_venue v = rt.v;
    lux_arena *arena = &rt.a;
    size_t n = v.nlum ? v.nlum : 1;
    double *levels = NULL;
    patch_slot *slots = NULL;
    push_chan *chans = NULL;
    push_engine e;
    hal_mb link;
    hal_mb_lm lm;
    memset(&link, 0, sizeof link);
    rc = LUX_EXIT_OK;
#define FAIL(expr)                                                                         \
    do {                                                                                   \
        rc = (expr);                                                                       \
        goto done;                                                                         \
    } while (0)
    if (arena_array(arena, n, sizeof *levels, (void **)&levels) != LUX_OK ||
        arena_array(arena, n, sizeof *slots, (void **)&slots) != LUX_OK ||
        arena_array(arena, n, sizeof *chans, (void **)&chans) != LUX_OK) {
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
    uint32_t nch = patch_channels(&v, slots, chans);
    for (uint32_t j = 0; j < v.nlum; j++)
        if (slots[j].unit_id == 0 && levels[j] > 0)
            fprintf(stderr, "luxpaint push: warning: luminaire %s has level %g but no dimmer "
                            "(unit_id 0): not pushed\n", v.lum[j].name, levels[j]);
    if ((s = push_init(&e, arena, chans, nch, &d)) != LUX_OK)
        FAIL(lp_report_diag(a.venue, &d, s));

    const char *to = a.to ? a.to : v.output_to;
    if (to[0] == '\0') {
        fprintf(stderr, "luxpaint push: no Modbus address: give --to or [output] to in the "
                        "venue\n");
        FAIL(LUX_EXIT_USAGE);
    }
    hal_mb_addr addr;
    if (hal_mb_parse_addr(to, &addr, &d) != LUX_OK) {
        if (a.to != NULL) {
            fprintf(stderr, "luxpaint push: --to: %s\n", d.msg);
            FAIL(LUX_EXIT_USAGE);
        }
        snprintf(d.section, sizeof d.section, "output");
        FAIL(lp_report_diag(a.venue, &d, LUX_EFORMAT));
    }
    hal_mb_timeouts tmo = {a.timeout_ms, a.timeout_ms < 100 ? a.timeout_ms : 100};
    if ((s = hal_mb_open(&link, &lm, &addr, &tmo, &d)) != LUX_OK) {
        fprintf(stderr, "luxpaint push: %s: %s\n", to, d.msg);
        FAIL(LUX_EXIT_DEVICE);
    }
    arena_seal(arena); /* start-up is over */

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sa.sa_flags = SA_RESTART; /* socket calls carry on; the fade's sleep wakes up */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    a.o.stop = &push_stop;

    hal_clock clk = hal_clock_monotonic();
    int64_t t0 = hal_clock_now(&clk);
    push_result r;
    s = push_run(&e, levels, &link, &clk, &a.o, &r);
    int64_t t1 = hal_clock_now(&clk);
    hal_mb_close(&link);

    char where[300];
    hal_mb_format_addr(&addr, where, sizeof where);
    printf("to %s\n", where);
    printf("registers %u\n", e.n);
    printf("frames %u\n", r.frames_sent);
    printf("frames_planned %u\n", r.frames_planned);
    printf("frames_skipped %u\n", r.frames_skipped);
    printf("requests %u\n", r.requests);
    printf("retries %u\n", r.retries);
    printf("reconnects %u\n", r.reconnects);
    printf("start_read %u\n", r.start_read);
    if (a.o.verify)
        printf("verified %u\n", r.verified);
    printf("confirmed %u\n", e.n - r.unconfirmed);
    printf("unconfirmed %u\n", r.unconfirmed);
    printf("time_ms %.0f\n", (double)(t1 - t0) / 1e6);
    fflush(stdout);
    if (r.interrupted)
        fprintf(stderr, "luxpaint push: interrupted: stopped after frame %u of %u; every "
                        "register holds that frame\n", r.frames_sent, r.frames_planned);
    if (r.unconfirmed > 0) {
        fprintf(stderr, "luxpaint push: %u of %u registers not confirmed%s%s:\n", r.unconfirmed,
                e.n, r.what[0] ? "; last error: " : "", r.what);
        for (uint32_t i = 0; i < e.n; i++) {
            if (e.confirmed[i])
                continue;
            const push_chan *c = &e.ch[i];
            char b[64];
            fprintf(stderr, "not confirmed: %s unit %u register %u (wanted %u, %s)\n",
                    v.lum[c->lum].name, c->unit, c->reg, e.target[i], why(&e, i, b, sizeof b));
        }
    }
    rc = s == LUX_OK ? LUX_EXIT_OK : LUX_EXIT_DEVICE;
done:
    hal_mb_destroy(&link);
    lprt_close(&rt);
    return rc;
#undef FAIL
}
