/* luxpaint rack: a simulated Modbus dimmer rack (hal/rack.c) for trying pushes without
 * hardware, with fault switches for tests. Prints "listening on ADDRESS" once reachable,
 * then one line per register change and per event; SIGTERM or Ctrl-C stop it cleanly. */
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "../config/parse.h"
#include "lp_rack_sim.h"
#include "lp_util.h"

static volatile sig_atomic_t rack_stop;

static void on_signal(int sig)
{
    (void)sig;
    rack_stop = 1;
}

static void print_line(void *user, const char *line)
{
    (void)user;
    printf("%s\n", line);
    fflush(stdout);
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: luxpaint rack [--listen HOST:PORT | --rtu DEVICE[?baud=B&parity=P]]\n"
            "                     [--registers N] [--unit ID[,ID...]] [--max-clients N]\n"
            "                     [--exit-after-idle S] [fault switches]\n"
            "  --listen HOST:PORT     TCP address (default 127.0.0.1:1502; port 0: any free)\n"
            "  --registers N          holding registers per unit (default 512)\n"
            "  --unit ID[,ID...]      unit ids served (default 1)\n"
            "fault switches (requests are counted from 1 over the whole run):\n"
            "  --drop-after N         close the connection instead of answering request N\n"
            "  --delay MS             answer every request MS milliseconds late\n"
            "  --delay-first N        ... only the first N requests\n"
            "  --exception KIND       answer KIND (illegal | busy | a code) for --exception-range\n"
            "  --exception-range A-B  registers A..B (0-based)\n"
            "  --exception-times K    only the first K such requests (default: always)\n"
            "  --refuse K             close the first K connections at once\n"
            "  --reboot-after N       after request N go away (registers cleared) ...\n"
            "  --down MS              ... for MS milliseconds (default 500), then listen again\n");
}

static int bad(const char *flag, const char *val)
{
    return lp_bad_flag("rack", flag, val, "a value in its range (see luxpaint rack --help)");
}

static int parse_units(const char *s, rack_config *c)
{
    char buf[128];
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    c->nunits = 0;
    for (char *save = NULL, *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        long u;
        if (c->nunits >= RACK_MAX_UNITS || parse_long(t, 1, 247, &u) != LUX_OK)
            return -1;
        c->units[c->nunits++] = (uint32_t)u;
    }
    return c->nunits > 0 ? 0 : -1;
}

int lp_cmd_rack(int argc, char **argv)
{
    rack_config c;
    memset(&c, 0, sizeof c);
    lux_diag d;
    memset(&d, 0, sizeof d);
    const char *listen = "127.0.0.1:1502", *rtu = NULL;
    c.f.down_ms = 500;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return LUX_EXIT_OK;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "luxpaint rack: unknown or incomplete option '%s'\n", a);
            usage(stderr);
            return LUX_EXIT_USAGE;
        }
        const char *v = argv[++i];
        long x;
        if (strcmp(a, "--listen") == 0) {
            listen = v;
        } else if (strcmp(a, "--rtu") == 0) {
            rtu = v;
        } else if (strcmp(a, "--registers") == 0) {
            if (parse_long(v, 1, 65536, &x) != LUX_OK)
                return bad(a, v);
            c.nregs = (uint32_t)x;
        } else if (strcmp(a, "--unit") == 0) {
            if (parse_units(v, &c) != 0)
                return bad(a, v);
        } else if (strcmp(a, "--exception") == 0) {
            if (strcmp(v, "illegal") == 0)
                c.f.exc_code = HAL_MB_EXC_ILLEGAL_ADDRESS;
            else if (strcmp(v, "busy") == 0)
                c.f.exc_code = HAL_MB_EXC_BUSY;
            else if (parse_long(v, 1, 255, &x) == LUX_OK)
                c.f.exc_code = (int)x;
            else
                return bad(a, v);
        } else if (strcmp(a, "--exception-range") == 0) {
            const char *dash = strchr(v, '-');
            char lo[16];
            long l, h;
            if (dash == NULL || (size_t)(dash - v) >= sizeof lo)
                return bad(a, v);
            memcpy(lo, v, (size_t)(dash - v));
            lo[dash - v] = '\0';
            if (parse_long(lo, 0, 65535, &l) != LUX_OK ||
                parse_long(dash + 1, l, 65535, &h) != LUX_OK)
                return bad(a, v);
            c.f.exc_lo = (uint32_t)l;
            c.f.exc_hi = (uint32_t)h;
        } else {
            long *slot = NULL, lo = 0, hi = 1000000000;
            if (strcmp(a, "--max-clients") == 0) slot = &c.max_clients;
            else if (strcmp(a, "--drop-after") == 0) slot = &c.f.drop_after, lo = 1;
            else if (strcmp(a, "--delay") == 0) slot = &c.f.delay_ms;
            else if (strcmp(a, "--delay-first") == 0) slot = &c.f.delay_first;
            else if (strcmp(a, "--exception-times") == 0) slot = &c.f.exc_times;
            else if (strcmp(a, "--refuse") == 0) slot = &c.f.refuse;
            else if (strcmp(a, "--reboot-after") == 0) slot = &c.f.reboot_after, lo = 1;
            else if (strcmp(a, "--down") == 0) slot = &c.f.down_ms;
            if (slot != NULL) {
                if (parse_long(v, lo, hi, &x) != LUX_OK)
                    return bad(a, v);
                *slot = x;
            } else if (strcmp(a, "--exit-after-idle") == 0) {
                double s;
                if (parse_double(v, &s) != LUX_OK || s < 0 || s > 1e6)
                    return bad(a, v);
                c.idle_exit_ms = (long)(s * 1000.0 + 0.5);
            } else {
                fprintf(stderr, "luxpaint rack: unknown option '%s'\n", a);
                usage(stderr);
                return LUX_EXIT_USAGE;
            }
        }
    }
    char addr[300];
    if (rtu != NULL)
        snprintf(addr, sizeof addr, "rtu:%s", rtu);
    else
        snprintf(addr, sizeof addr, "tcp://%s", listen);
    if (hal_mb_parse_addr(addr, &c.addr, &d) != LUX_OK) {
        fprintf(stderr, "luxpaint rack: %s\n", d.msg);
        return LUX_EXIT_USAGE;
    }
    c.log = print_line;

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: select wakes up at once */
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);

    rack r;
    lux_status s = rack_open(&r, &c, &d);
    if (s != LUX_OK) {
        fprintf(stderr, "luxpaint rack: %s\n", d.msg);
        return lux_exit_code(s);
    }
    if (c.addr.kind == HAL_MB_TCP)
        printf("listening on tcp://%s:%d\n", c.addr.host, r.port);
    else
        printf("listening on rtu:%s\n", c.addr.device);
    fflush(stdout);
    s = rack_serve(&r, &rack_stop);
    printf("stopped after %ld requests from %ld clients\n", r.requests, r.clients);
    fflush(stdout);
    rack_close(&r);
    if (s != LUX_OK) {
        fprintf(stderr, "luxpaint rack: could not listen again after the simulated reboot\n");
        return lux_exit_code(s);
    }
    return LUX_EXIT_OK;
}
