/* Modbus RTU through libmodbus' serial backend, end to end without hardware: two
 * pseudo-terminals joined by a relay (this binary run again with --relay: what
 * `socat pty,raw pty,raw` would do), `luxpaint rack --rtu` serving on one, the hal_mb RTU
 * link and the push engine on the other. Registers are read back over the same serial
 * line by a plain libmodbus RTU client. Spawned processes, not threads or forks: qemu-user
 * here cannot start threads or run forked children. */
#define _XOPEN_SOURCE 700
#include "harness.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <stdlib.h>
#include <unistd.h>

#include <modbus.h>

#include "../core/dimmer.h"
#include "../core/push.h"
#include "../hal/clock.h"
#include "laws.h"
#include "rack_fixture.h"

static int m1 = -1, m2 = -1;             /* pty masters */
static char dev1[128], dev2[128];        /* their slave devices */
static volatile sig_atomic_t child_stop;

static void on_term(int sig)
{
    (void)sig;
    child_stop = 1;
}

static int open_pty(char *name, size_t cap)
{
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    if (m < 0 || grantpt(m) != 0 || unlockpt(m) != 0 || ptsname(m) == NULL) {
        if (m >= 0)
            close(m);
        return -1;
    }
    snprintf(name, cap, "%s", ptsname(m));
    return m;
}

/* Copy bytes between the two masters until SIGTERM. */
static void relay(void)
{
    unsigned char buf[512];
    while (!child_stop) {
        struct pollfd p[2] = {{m1, POLLIN, 0}, {m2, POLLIN, 0}};
        if (poll(p, 2, 50) <= 0)
            continue;
        for (int k = 0; k < 2; k++) {
            if (!(p[k].revents & POLLIN))
                continue;
            ssize_t n = read(p[k].fd, buf, sizeof buf);
            if (n > 0) {
                ssize_t w = write(k == 0 ? m2 : m1, buf, (size_t)n);
                (void)w;
            }
        }
    }
}

static const char *self_path;

static void stop_child(pid_t pid)
{
    if (pid > 0) {
        kill(pid, SIGTERM);
        waitpid(pid, NULL, 0);
    }
}

static unsigned char block[1 << 16];

TEST(rtu_push_and_read_back)
{
    m1 = open_pty(dev1, sizeof dev1);
    m2 = open_pty(dev2, sizeof dev2);
    if (m1 < 0 || m2 < 0)
        SKIP("no pseudo-terminals here");
    /* the slave ends must stay open on our side too, or a master reads EIO when the last
     * user of its slave closes it (the link closes and reopens on errors) */
    int keep1 = open(dev1, O_RDWR | O_NOCTTY), keep2 = open(dev2, O_RDWR | O_NOCTTY);
    char cmd[1024];
    const char *runner = getenv("RUNNER");
    snprintf(cmd, sizeof cmd, "exec %s %s --relay %d %d", runner ? runner : "", self_path, m1, m2);
    pid_t rp = fx_spawn(cmd);
    if (rp < 0)
        FAIL("could not spawn the relay");

    char a1[200], a2[200], rargs[400];
    snprintf(a1, sizeof a1, "%s?baud=19200&parity=E", dev1);
    snprintf(a2, sizeof a2, "rtu:%s?baud=19200&parity=E", dev2);
    snprintf(rargs, sizeof rargs, "--rtu '%s' --unit 3 --registers 32", a1);
    fixture f;
    if (fx_start_args(&f, rargs, "listening on rtu:") != 0) {
        stop_child(rp);
        SKIP("cannot serve RTU on a pseudo-terminal here");
    }
    lux_diag d;
    push_chan ch[5] = {{0, 3, 0, LUX_CURVE_LINEAR, 10000}, {1, 3, 1, LUX_CURVE_SQUARE, 10000},
                       {2, 3, 2, LUX_CURVE_SCURVE, 255}, {3, 3, 7, LUX_CURVE_INVSQUARE, 1000},
                       {4, 3, 8, LUX_CURVE_LINEAR, 65535}};
    double lev[5] = {0.5, 0.25, 0.6, 0.2, 0.33333};
    lux_arena ar;
    arena_init(&ar, block, sizeof block, 0);
    push_engine e;
    CHECK(push_init(&e, &ar, ch, 5, &d) == LUX_OK);
    hal_mb_addr ad;
    CHECK(hal_mb_parse_addr(a2, &ad, &d) == LUX_OK);
    hal_mb link;
    hal_mb_lm lm;
    hal_mb_timeouts t = {1000, 200};
    CHECK(hal_mb_open(&link, &lm, &ad, &t, &d) == LUX_OK);
    push_opts o;
    push_opts_default(&o);
    o.fade_s = 0.12;
    o.verify = 1;
    int64_t now = 0;
    hal_clock clk = hal_clock_virtual(&now);
    push_result r;
    lux_status s = push_run(&e, lev, &link, &clk, &o, &r);
    if (s != LUX_OK)
        fprintf(stderr, "push: %s (%s)\n", lux_strerror(s), r.what);
    CHECK(s == LUX_OK);
    CHECK_EQ_INT(r.start_read, 5);
    CHECK_EQ_INT(r.verified, 5);
    CHECK_EQ_INT(r.frames_sent, 3);
    /* a unit the rack is not: RTU slaves stay silent, so it is a timeout */
    uint16_t x = 1;
    CHECK(hal_mb_write(&link, 9, 0, 1, &x) == LUX_ETIMEOUT);
    hal_mb_destroy(&link);

    /* read back with a plain libmodbus RTU client */
    modbus_t *cl = modbus_new_rtu(dev2, 19200, 'E', 8, 1);
    CHECK(cl != NULL);
    if (cl != NULL && modbus_connect(cl) == 0) {
        modbus_set_response_timeout(cl, 1, 0);
        modbus_set_slave(cl, 3);
        uint16_t regs[9];
        memset(regs, 0, sizeof regs);
        /* a libmodbus RTU slave that saw a request for another unit takes the next frame
         * for that unit's answer and ignores it (libmodbus 3.1 multi-drop rule): the
         * first read after the unit-9 request may go unanswered, so try twice */
        int rc = -1;
        for (int k = 0; k < 2 && rc != 9; k++)
            rc = modbus_read_registers(cl, 0, 9, regs);
        if (rc != 9)
            fprintf(stderr, "read: %s\n", modbus_strerror(errno));
        CHECK_EQ_INT(rc, 9);
        for (int i = 0; i < 5; i++)
            CHECK_EQ_INT(regs[ch[i].reg], brute_register(ch[i].curve, ch[i].scale, lev[i]));
        CHECK_EQ_INT(regs[0], 5000);
        CHECK_EQ_INT(regs[1], 5000);
        modbus_close(cl);
    }
    if (cl != NULL)
        modbus_free(cl);

    fx_stop(&f);
    stop_child(rp);
    CHECK(strstr(f.log, "unit 3 reg 0: 0 -> ") != NULL); /* the rack logged the fade */
    if (keep1 >= 0)
        close(keep1);
    if (keep2 >= 0)
        close(keep2);
    close(m1);
    close(m2);
}

int main(int argc, char **argv)
{
    if (argc == 4 && strcmp(argv[1], "--relay") == 0) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_term;
        sigaction(SIGTERM, &sa, NULL);
        m1 = atoi(argv[2]);
        m2 = atoi(argv[3]);
        relay();
        return 0;
    }
    self_path = argv[0];
    RUN(rtu_push_and_read_back);
    return TEST_DONE();
}
