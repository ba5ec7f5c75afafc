/* luxpaint push and luxpaint rack as separate processes ($LUXPAINT, which carries the qemu
 * prefix on arm): a venue made here and written with lpv_write, a LOOK.ini written by hand,
 * the rack on 127.0.0.1 with a port the kernel picks, and every register read back with a
 * plain libmodbus client. Expected register values come from tests/laws.h (brute force
 * over each law's definition) and, for a few, by hand. Each fault the rack can inject is
 * checked for its outcome: retried to success (exit 0) or exit 3 naming the registers. */
#include "harness.h"

#include <errno.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <modbus.h>

#include "../core/lpv.h"
#include "laws.h"
#include "rack_fixture.h"

#define NL 8
static const char *LP;      /* the luxpaint command line prefix */
static char dir[400];
static char out[65536], err[65536], rlog[1 << 20];

typedef struct fix { const char *name; unsigned unit, reg, curve, scale; const char *lev; } fix;
static const fix rig[NL] = {
    {"FOH1", 1, 0, LUX_CURVE_LINEAR, 10000, "0.5"},
    {"FOH2", 1, 1, LUX_CURVE_SQUARE, 10000, "0.25"},
    {"FOH3", 1, 2, LUX_CURVE_SCURVE, 10000, "0.375"},
    {"FOH4", 1, 3, LUX_CURVE_INVSQUARE, 10000, "0.7071"},
    {"SIDE1", 2, 10, LUX_CURVE_LINEAR, 255, "0.3"},
    {"SIDE2", 2, 11, LUX_CURVE_SQUARE, 1000, "0.81"},
    {"BACK1", 2, 20, LUX_CURVE_SCURVE, 65535, "0.12345"},
    {"SET.000", 0, 0, LUX_CURVE_LINEAR, 10000, "0"},
};
/* by hand: .5; sqrt(.25); .375 is halfway between knots .25 and .5 of the S law (40 % and
 * 50 % control); .7071 is the 50 % knot of the inverse-square table; 76.5 rounds up;
 * sqrt(.81) = .9 */
static const long by_hand[6] = {5000, 5000, 4500, 5000, 77, 900};

static double level_of(int i) { return strtod(rig[i].lev, NULL); }
static long want_of(int i, double lev) { return brute_register(rig[i].curve, rig[i].scale, lev); }

/* ---- files ------------------------------------------------------------------------- */

static lux_surface surf[1];
static lux_cache cache[4];
static lux_luminaire lum[NL];
static lux_view view[1];
static float S[4 * NL];

static int write_venue(int port)
{
    lux_venue v;
    memset(&v, 0, sizeof v);
    snprintf(v.name, sizeof v.name, "push test");
    snprintf(v.output_to, sizeof v.output_to, "tcp://127.0.0.1:%d", port);
    v.up = 1;
    v.bake.channels = 1;
    snprintf(surf[0].material, sizeof surf[0].material, "floor");
    surf[0].rho[0] = surf[0].rho[1] = surf[0].rho[2] = 0.2f;
    surf[0].area = 4;
    for (int i = 0; i < 4; i++) {
        cache[i].p[0] = (float)i;
        cache[i].n[1] = 1;
        cache[i].r = 0.5f;
    }
    for (int j = 0; j < NL; j++) {
        memset(&lum[j], 0, sizeof lum[j]);
        snprintf(lum[j].name, sizeof lum[j].name, "%s", rig[j].name);
        lum[j].aim[1] = -1;
        lum[j].color[0] = lum[j].color[1] = lum[j].color[2] = 1;
        lum[j].peak_cd = 1000;
        lum[j].unit_id = rig[j].unit;
        lum[j].reg = rig[j].reg;
        lum[j].curve = rig[j].curve;
        lum[j].scale = rig[j].scale;
        lum[j].candidate_set = j == NL - 1 ? 0 : -1;
    }
    for (int k = 0; k < 4 * NL; k++)
        S[k] = 1.0f + (float)k;
    snprintf(view[0].name, sizeof view[0].name, "stage");
    view[0].eye[2] = 5;
    view[0].fov_deg = 50;
    v.nsurfaces = 1, v.surfaces = surf;
    v.ncaches = 4, v.caches = cache;
    v.nlum = NL, v.lum = lum;
    v.nviews = 1, v.views = view;
    v.nchannels = 1, v.S = S;
    char p[512];
    snprintf(p, sizeof p, "%s/venue.lpv", dir);
    lux_diag d;
    if (lpv_write(p, &v, NULL, NULL, &d) != LUX_OK) {
        fprintf(stderr, "lpv_write: %s\n", d.msg);
        return -1;
    }
    return 0;
}

static void write_file(const char *name, const char *text)
{
    char p[512];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

/* LOOK.ini with the rig's levels, or each scaled by mul (as text, as a designer writes). */
static void write_look(const char *name, double mul)
{
    char t[2048];
    size_t n = (size_t)snprintf(t, sizeof t, "[meta]\nvenue = push test\n\n[look]\n");
    for (int i = 0; i < NL; i++) {
        if (mul == 1.0)
            n += (size_t)snprintf(t + n, sizeof t - n, "%s = %s\n", rig[i].name, rig[i].lev);
        else
            n += (size_t)snprintf(t + n, sizeof t - n, "%s = %.6f\n", rig[i].name,
                                  level_of(i) * mul);
    }
    write_file(name, t);
}

static void slurp(const char *p, char *buf, size_t cap)
{
    buf[0] = '\0';
    FILE *f = fopen(p, "r");
    if (f == NULL)
        return;
    size_t n = fread(buf, 1, cap - 1, f);
    buf[n] = '\0';
    fclose(f);
}

/* ---- processes --------------------------------------------------------------------- */

typedef fixture rackp;

/* Start "luxpaint rack" on units 1 and 2 with extra flags, and point the venue at it. */
static int rack_start(rackp *r, const char *flags)
{
    char a[1024];
    snprintf(a, sizeof a, "--listen 127.0.0.1:0 --unit 1,2 --registers 64 %s", flags);
    if (fx_start_args(r, a, "listening on tcp://") != 0)
        return -1;
    return write_venue(r->port);
}

/* SIGTERM, wait, and keep the log in rlog; returns the rack's exit status. */
static int rack_stop(rackp *r)
{
    int st = fx_stop(r);
    snprintf(rlog, sizeof rlog, "%s", r->log);
    return st;
}

static int status_of(int st) { return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st); }

/* luxpaint push LOOK --venue venue.lpv ARGS; stdout in out, stderr in err. */
static int push_env(const char *env, const char *look, const char *args)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "%s %s push %s/%s --venue %s/venue.lpv %s > %s/out 2> %s/err", env,
             LP, dir, look, dir, args, dir, dir);
    int st = system(cmd);
    char p[512];
    snprintf(p, sizeof p, "%s/out", dir);
    slurp(p, out, sizeof out);
    snprintf(p, sizeof p, "%s/err", dir);
    slurp(p, err, sizeof err);
    return status_of(st);
}

static int push(const char *look, const char *args) { return push_env("", look, args); }

/* Register value of rig entry i read back from the rack (-1 when unreadable). */
static long read_back(const rackp *r, unsigned unit, unsigned reg)
{
    modbus_t *c = modbus_new_tcp("127.0.0.1", r->port);
    long v = -1;
    if (c == NULL)
        return -1;
    modbus_set_response_timeout(c, 10, 0);
    if (modbus_connect(c) == 0) {
        uint16_t x;
        modbus_set_slave(c, (int)unit);
        if (modbus_read_registers(c, (int)reg, 1, &x) == 1)
            v = x;
        modbus_close(c);
    }
    modbus_free(c);
    return v;
}

static void check_rig_at(const rackp *r, double mul)
{
    for (int i = 0; i < NL - 1; i++) {
        long want = want_of(i, mul == 1.0 ? level_of(i) : strtod("0", NULL) + 0);
        if (mul != 1.0) {
            char t[32];
            snprintf(t, sizeof t, "%.6f", level_of(i) * mul);
            want = want_of(i, strtod(t, NULL));
        }
        long got = read_back(r, rig[i].unit, rig[i].reg);
        if (got != want)
            fprintf(stderr, "%s unit %u reg %u: %ld, want %ld\n", rig[i].name, rig[i].unit,
                    rig[i].reg, got, want);
        CHECK_EQ_INT(got, want);
    }
}

static int has(const char *text, const char *s) { return strstr(text, s) != NULL; }

/* ---- tests ------------------------------------------------------------------------- */

TEST(cut_to_the_venue_address)
{
    rackp r;
    if (rack_start(&r, "") != 0)
        FAIL("could not start luxpaint rack");
    for (int i = 0; i < 6; i++)
        CHECK_EQ_INT(want_of(i, level_of(i)), by_hand[i]); /* the two truths agree */
    CHECK_EQ_INT(push("look.ini", "--verify"), 0);          /* no --to: the venue's */
    CHECK(has(out, "confirmed 7\n") && has(out, "unconfirmed 0\n") && has(out, "verified 7\n"));
    CHECK(has(out, "requests 3\n")); /* unit 1: 0..3; unit 2: 10..11, then 20 */
    check_rig_at(&r, 1.0);
    CHECK_EQ_INT(rack_stop(&r), 0);
    CHECK(has(rlog, "unit 1 reg 0: 0 -> 5000"));
    CHECK(has(rlog, "stopped after"));
}

/* Per register the values the rack saw, from its log; checks the fade's shape. */
static void check_fade(const char *log, double from_mul, double to_mul, unsigned nf)
{
    for (int i = 0; i < NL - 1; i++) {
        char key[64];
        snprintf(key, sizeof key, "unit %u reg %u: ", rig[i].unit, rig[i].reg);
        double a = level_of(i) * from_mul, b = level_of(i) * to_mul;
        char t[32];
        snprintf(t, sizeof t, "%.6f", a);
        a = strtod(t, NULL);
        snprintf(t, sizeof t, "%.6f", b);
        b = strtod(t, NULL);
        long last = want_of(i, a), target = want_of(i, b);
        int changes = 0;
        for (const char *p = log; (p = strstr(p, key)) != NULL; p += strlen(key)) {
            unsigned o, n;
            if (sscanf(p + strlen(key), "%u -> %u", &o, &n) != 2)
                continue;
            CHECK_EQ_INT(o, last);
            CHECK((long)(n - (long)last) * (target - last) >= 0); /* monotonic */
            last = n;
            changes++;
        }
        CHECK_EQ_INT(last, target); /* exactly on target */
        CHECK(changes <= (int)nf);
        CHECK(changes >= 2 || want_of(i, a) == target); /* it faded, it did not cut */
    }
}

TEST(fade_monotonic_to_target)
{
    rackp r;
    if (rack_start(&r, "") != 0)
        FAIL("could not start luxpaint rack");
    write_look("dim.ini", 0.2);
    char to[64];
    snprintf(to, sizeof to, "--to tcp://127.0.0.1:%d", r.port);
    CHECK_EQ_INT(push("dim.ini", to), 0);
    fx_sync(&r);
    size_t mark = r.loglen;
    char args[128];
    snprintf(args, sizeof args, "%s --fade 0.3 --tick 25", to);
    /* paced by the virtual clock: no frame can be late, however loaded the machine, so
       every planned frame is sent (on the wall clock a stall skips late frames) */
    CHECK_EQ_INT(push_env("LUX_PUSH_CLOCK=virtual", "look.ini", args), 0);
    CHECK(has(out, "frames 8\n") && has(out, "frames_planned 8\n")); /* ceil(0.3 * 25) */
    CHECK(has(out, "frames_skipped 0\n"));
    CHECK(has(out, "start_read 7\n"));
    check_rig_at(&r, 1.0);
    fx_sync(&r);
    check_fade(r.log + mark, 0.2, 1.0, 8);
    /* on the wall clock: the same plan, each frame sent or skipped as late, on target */
    CHECK_EQ_INT(push("dim.ini", args), 0);
    unsigned sent = 0, skipped = 0;
    const char *fs = strstr(out, "frames "), *fk = strstr(out, "frames_skipped ");
    CHECK(fs != NULL && fk != NULL && sscanf(fs, "frames %u", &sent) == 1 &&
          sscanf(fk, "frames_skipped %u", &skipped) == 1);
    CHECK(has(out, "frames_planned 8\n"));
    CHECK_EQ_INT(sent + skipped, 8);
    check_rig_at(&r, 0.2);
    rack_stop(&r);
}

TEST(refused_names_every_register)
{
    int sk;
    int port = fx_refusing_port(&sk);
    if (port == 0 || write_venue(port) != 0)
        FAIL("could not bind on 127.0.0.1");
    CHECK_EQ_INT(push("look.ini", "--retries 2 --timeout 300"), 3);
    CHECK(has(out, "unconfirmed 7\n") && has(out, "retries 2\n"));
    for (int i = 0; i < NL - 1; i++) {
        char line[128];
        snprintf(line, sizeof line, "not confirmed: %s unit %u register %u (wanted %ld, never",
                 rig[i].name, rig[i].unit, rig[i].reg, want_of(i, level_of(i)));
        CHECK(has(err, line));
    }
    CHECK(!has(err, "SET.000"));
    close(sk);
}

TEST(exception_range_named)
{
    rackp r;
    if (rack_start(&r, "--exception illegal --exception-range 1-2") != 0)
        FAIL("could not start luxpaint rack");
    CHECK_EQ_INT(push("look.ini", ""), 3);
    CHECK(has(out, "unconfirmed 2\n") && has(out, "retries 0\n"));
    CHECK(has(err, "not confirmed: FOH2 unit 1 register 1 (wanted 5000, refused by the rack)"));
    CHECK(has(err, "not confirmed: FOH3 unit 1 register 2 (wanted 4500, refused by the rack)"));
    int lines = 0;
    for (const char *p = err; (p = strstr(p, "not confirmed: ")) != NULL; p++)
        lines++;
    CHECK_EQ_INT(lines, 2);
    CHECK_EQ_INT(read_back(&r, 1, 0), 5000); /* the rest arrived */
    CHECK_EQ_INT(read_back(&r, 1, 3), 5000);
    CHECK_EQ_INT(read_back(&r, 2, 10), 77);
    rack_stop(&r);
}

/* Faults that a push must ride out: outcome exit 0 and every register at its target. */
TEST(faults_retried_to_success)
{
    static const struct { const char *rack, *push, *expect_out, *expect_log; } cases[] = {
        {"--delay 400 --delay-first 1", "--timeout 150 --retries 10", "retries [1-9]",
         "client 2 connected"},
        {"--exception busy --exception-range 10-10 --exception-times 2", "", "retries 2\n",
         "fault: exception 6"},
        {"--refuse 2", "", "retries 2\n", "fault: refusing connection 2"},
        {"--drop-after 6", "--fade 0.3", "reconnects 1\n", "fault: dropping"},
        {"--reboot-after 6 --down 300", "--fade 0.3 --retries 10", "unconfirmed 0\n",
         "back after reboot"},
        {"--delay 20", "--fade 0.2 --timeout 5000", "retries 0\n", "client 1 connected"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof *cases; k++) {
        rackp r;
        if (rack_start(&r, cases[k].rack) != 0)
            FAIL("could not start luxpaint rack");
        int rc = push("look.ini", cases[k].push);
        if (rc != 0)
            fprintf(stderr, "case %s: exit %d\n%s%s", cases[k].rack, rc, out, err);
        CHECK_EQ_INT(rc, 0);
        if (cases[k].expect_out[strlen(cases[k].expect_out) - 1] == ']') {
            CHECK(has(out, "retries ") && !has(out, "retries 0\n"));
        } else {
            CHECK(has(out, cases[k].expect_out));
        }
        check_rig_at(&r, 1.0);
        rack_stop(&r);
        CHECK(has(rlog, cases[k].expect_log));
    }
}

TEST(interrupt_stops_between_frames)
{
    rackp r;
    if (rack_start(&r, "") != 0)
        FAIL("could not start luxpaint rack");
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "exec %s push %s/look.ini --venue %s/venue.lpv --fade 3 > %s/out 2> %s/err", LP,
             dir, dir, dir, dir);
    pid_t pid = fx_spawn(cmd);
    CHECK(pid > 0);
    /* once the rack has seen a frame, press Ctrl-C */
    for (int i = 0; i < 1200; i++) {
        fx_sync(&r);
        if (has(r.log, "unit 1 reg 0: 0 -> "))
            break;
        fx_nap_ms(20);
    }
    kill(pid, SIGINT);
    int st = 0;
    waitpid(pid, &st, 0);
    char p[512];
    snprintf(p, sizeof p, "%s/out", dir);
    slurp(p, out, sizeof out);
    snprintf(p, sizeof p, "%s/err", dir);
    slurp(p, err, sizeof err);
    CHECK_EQ_INT(status_of(st), 3);
    CHECK(has(err, "interrupted: stopped after frame"));
    unsigned k = 0, nf = 0;
    const char *q = strstr(err, "stopped after frame ");
    CHECK(q && sscanf(q, "stopped after frame %u of %u", &k, &nf) == 2 && nf == 75 && k < nf);
    /* consistent: every register holds frame k of the fade from black */
    for (int i = 0; i < NL - 1; i++) {
        long want = want_of(i, level_of(i) * k / nf);
        long got = read_back(&r, rig[i].unit, rig[i].reg);
        CHECK(labs(got - want) <= 1);
    }
    rack_stop(&r);
}

TEST(patch_overrides_and_conflicts)
{
    rackp r;
    if (rack_start(&r, "") != 0)
        FAIL("could not start luxpaint rack");
    write_file("patch.ini", "; move FOH1 to the other rack\n[luminaire FOH1]\nunit_id = 2\n"
                            "register = 30\ncurve = square\nscale = 1000\n");
    char args[600];
    snprintf(args, sizeof args, "--patch %s/patch.ini", dir);
    CHECK_EQ_INT(push("look.ini", args), 0);
    CHECK_EQ_INT(read_back(&r, 2, 30), 707); /* sqrt(.5) * 1000 = 707.1 */
    CHECK_EQ_INT(read_back(&r, 1, 0), 0);    /* its venue register was left alone */
    CHECK_EQ_INT(read_back(&r, 1, 1), 5000);

    write_file("clash.ini", "[luminaire SIDE2]\ncurve = linear\n\n[luminaire SIDE1]\n"
                            "unit_id = 1\nregister = 3\n");
    snprintf(args, sizeof args, "--patch %s/clash.ini", dir);
    CHECK_EQ_INT(push("look.ini", args), 2);
    char want[700];
    snprintf(want, sizeof want,
             "%s/clash.ini:6: luminaire SIDE1: unit 1 register 3 is already luminaire FOH4's "
             "(the venue)", dir);
    CHECK(has(err, want));
    CHECK(!has(out, "confirmed"));

    write_file("typo.ini", "[luminaire FOH9]\nunit_id = 1\n");
    snprintf(args, sizeof args, "--patch %s/typo.ini", dir);
    CHECK_EQ_INT(push("look.ini", args), 2);
    CHECK(has(err, "typo.ini:2: no luminaire 'FOH9'"));
    write_file("range.ini", "[luminaire FOH1]\n\nscale = 0\n");
    snprintf(args, sizeof args, "--patch %s/range.ini", dir);
    CHECK_EQ_INT(push("look.ini", args), 2);
    CHECK(has(err, "range.ini:3: scale '0'"));
    rack_stop(&r);
    CHECK(!has(rlog, "unit 1 reg 3: 5000 ->")); /* refused patches sent nothing */
}

TEST(usage_and_bad_input)
{
    CHECK_EQ_INT(push("look.ini", "--fade -1"), 2); /* a bad flag value: exit 2 */
    CHECK(has(err, "--fade"));
    CHECK_EQ_INT(push("look.ini", "--to udp://1.2.3.4:5"), 1);
    CHECK(has(err, "--to"));
    CHECK_EQ_INT(push("look.ini", "--tick 0"), 2);
    CHECK_EQ_INT(push("look.ini", "--bogus 1"), 1);
    write_file("bad.ini", "[look]\nFOH1 = 0.5\nNOPE = 0.1\n");
    CHECK_EQ_INT(push("bad.ini", ""), 2);
    CHECK(has(err, "bad.ini:3:"));
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s push %s/look.ini --venue %s/missing.lpv 2>/dev/null", LP, dir, dir);
    CHECK_EQ_INT(status_of(system(cmd)), 2);
    snprintf(cmd, sizeof cmd, "%s rack --frobnicate 1 2>/dev/null", LP);
    CHECK_EQ_INT(status_of(system(cmd)), 1);
}

int main(void)
{
    LP = getenv("LUXPAINT");
    const char *tmp = getenv("LUX_TMP");
    if (LP == NULL || tmp == NULL) {
        fprintf(stderr, "test_push_cli: skipped: needs LUXPAINT and LUX_TMP (run by tests/run.sh)\n");
        th_skip = 1;
        return TEST_DONE();
    }
    snprintf(dir, sizeof dir, "%s/push_cli.%ld", tmp, (long)getpid());
    mkdir(dir, 0700);
    signal(SIGPIPE, SIG_IGN);
    if (write_venue(1502) != 0) {
        fprintf(stderr, "cannot write the venue\n");
        return 1;
    }
    write_look("look.ini", 1.0);
    RUN(cut_to_the_venue_address);
    RUN(fade_monotonic_to_target);
    RUN(refused_names_every_register);
    RUN(exception_range_named);
    RUN(faults_retried_to_success);
    RUN(interrupt_stops_between_frames);
    RUN(patch_overrides_and_conflicts);
    RUN(usage_and_bad_input);
    return TEST_DONE();
}
