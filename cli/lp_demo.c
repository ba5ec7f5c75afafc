/* luxpaint demo VENUE.lpv: the runtime half of the demo job, run as the user would run it.
 * Starts the simulated rack on 127.0.0.1, paints strokes into a copy of the targets over
 * the "before" look (a plain wash: every luminaire at DEMO_WASH), solves, renders
 * before/after/error previews, pushes the look with a fade, reads the
 * registers back with a libmodbus client and prints luminaire, level, register, value.
 * With --ola ola://HOST:PORT/U every other luminaire is patched to DMX universe U instead
 * (the first of them 16-bit, the rest 8-bit), the look goes to the rack and to olad in
 * one push (--to twice), and the universe is read back from olad as well.
 * Each step is this same program run as a child with the documented command line, so the
 * demo exercises exactly the commands DESIGN.md promises. */
#include <errno.h>
#include <fcntl.h>
#include <modbus.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "../config/look.h"
#include "../core/afile.h"
#include "../config/parse.h"
#include "../core/lpv.h"
#include "../core/push_dmx.h"
#include "../core/view.h"
#include "../hal/ola.h"
#include "lp_util.h"

extern char **environ;

#define DEMO_WASH 0.15/* level of every luminaire in the before look */
#define DEMO_STROKE_CDM2 80.0 /* the default stroke's luminance when no targets are given */
#define DEMO_EV "6"   /* exposure of the before and after pictures */

/* Run this program (self) with args (NULL-terminated, without argv[0]); return its exit
 * status. */
static int run(const char *self, const char *const *args)
{
    const char *argv[32];
    int n = 0;
    argv[n++] = "luxpaint";
    for (; args[n - 1] != NULL && n < 31; n++)
        argv[n] = args[n - 1];
    argv[n] = NULL;
    printf("demo: luxpaint");
    for (int i = 1; argv[i] != NULL; i++)
        printf(" %s", argv[i]);
    printf("\n");
    fflush(stdout);
    pid_t pid;
    if (posix_spawn(&pid, self, NULL, NULL, (char *const *)argv, environ) != 0)
        return 127;
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR)
        ;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

static void sleep_ms(long ms)
{
    struct timespec t = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&t, NULL);
}

/* Wait until a Modbus TCP peer accepts connections (bounded). */
static int wait_for_rack(const char *host, int port)
{
    for (int i = 0; i < 100; i++) {
        modbus_t *c = modbus_new_tcp(host, port);
        if (c != NULL && modbus_connect(c) == 0) {
            modbus_close(c);
            modbus_free(c);
            return 0;
        }
        if (c != NULL)
            modbus_free(c);
        sleep_ms(50);
    }
    return -1;
}

/* Start `luxpaint rack` on 127.0.0.1:*port. Port 0: the kernel picks one; the rack's output
 * then goes to log and its "listening on tcp://127.0.0.1:PORT" line gives the port. */
static int start_rack(const char *exe, long *port, const char *log, pid_t *pid)
{
    char listen[64], regs[16];
    snprintf(listen, sizeof listen, "127.0.0.1:%ld", *port);
    snprintf(regs, sizeof regs, "%u", 64u);
    const char *rack_argv[] = {"luxpaint", "rack", "--listen", listen, "--registers", regs, NULL};
    posix_spawn_file_actions_t fa;
    if (posix_spawn_file_actions_init(&fa) != 0)
        return -1;
    int st = *port != 0 ? 0
                        : posix_spawn_file_actions_addopen(&fa, 1, log, O_WRONLY | O_CREAT | O_TRUNC,
                                                           0666);
    if (st == 0)
        st = posix_spawn(pid, exe, &fa, NULL, (char *const *)rack_argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (st != 0)
        return -1;
    for (int i = 0; *port == 0 && i < 200; i++) {
        char line[256] = "";
        FILE *f = fopen(log, "r");
        while (f != NULL && fgets(line, sizeof line, f) != NULL)
            if (sscanf(line, "listening on tcp://127.0.0.1:%ld", port) == 1)
                break;
        if (f != NULL)
            fclose(f);
        if (*port == 0)
            sleep_ms(50);
    }
    if (*port != 0 && wait_for_rack("127.0.0.1", (int)*port) == 0)
        return 0;
    kill(*pid, SIGTERM);
    waitpid(*pid, NULL, 0);
    return -1;
}

static int copy_file(const char *from, const char *to)
{
    char tmp[AFILE_TMP_MAX];
    FILE *a = fopen(from, "rb"), *b = a ? afile_open(to, tmp) : NULL;
    int ok = a != NULL && b != NULL;
    char buf[8192];
    size_t n;
    while (ok && (n = fread(buf, 1, sizeof buf, a)) > 0)
        ok = fwrite(buf, 1, n, b) == n;
    ok = ok && !ferror(a);
    if (a)
        fclose(a);
    if (b)
        ok = (afile_commit(b, ok, tmp, to) == 0) && ok;
    return ok ? 0 : -1;
}

/* --ola: every other luminaire (odd index) on DMX universe a->universes[0], the first of
 * them as a 16-bit pair, in a PATCH.ini at path. */
static int write_dmx_patch(const char *path, const lux_venue *v, const hal_dmx_addr *a)
{
    char tmp[AFILE_TMP_MAX];
    FILE *f = afile_open(path, tmp);
    if (f == NULL)
        return -1;
    uint32_t slot = 1;
    for (uint32_t j = 1; j < v->nlum && slot + 1 <= HAL_DMX_SLOTS; j += 2) {
        fprintf(f, "[luminaire %s]\nuniverse = %u\naddress = %u\n", v->lum[j].name,
                a->universes[0], slot);
        if (j == 1)
            fprintf(f, "address_fine = %u\n", ++slot);
        slot++;
    }
    return afile_commit(f, !ferror(f), tmp, path);
}

/* Read the DMX luminaires back from olad and print them beside the dimmer law's value. */
static int dmx_readback(const lux_venue *v, const double *levels, const hal_dmx_addr *a)
{
    hal_dmx x;
    lux_diag d = {0};
    static uint8_t slots[HAL_DMX_SLOTS];
    if (hal_ola_open(&x, a, 2000, &d) != LUX_OK ||
        hal_dmx_read(&x, a->universes[0], slots) != LUX_OK) {
        fprintf(stderr, "luxpaint demo: cannot read universe %u back: %s\n", a->universes[0],
                d.msg[0] ? d.msg : x.what);
        hal_dmx_destroy(&x);
        return LUX_EXIT_DEVICE;
    }
    hal_dmx_destroy(&x);
    printf("\n%-12s %8s %8s %9s %10s %9s\n", "luminaire", "level", "universe", "slots",
           "read_back", "law");
    int rc = 0;
    uint32_t slot = 1;
    for (uint32_t j = 1; j < v->nlum && slot + 1 <= HAL_DMX_SLOTS; j += 2) {
        push_dmx_chan c = {j, a->universes[0], slot, j == 1 ? slot + 1 : 0, v->lum[j].curve};
        unsigned got = c.fine ? slots[c.address - 1] * 256u + slots[c.fine - 1]
                              : slots[c.address - 1];
        unsigned want = push_dmx_value(&c, levels[j]);
        char where[16];
        snprintf(where, sizeof where, c.fine ? "%u+%u" : "%u", c.address, c.fine);
        printf("%-12s %8.4f %8u %9s %10u %9u\n", v->lum[j].name, levels[j], c.universe, where,
               got, want);
        rc |= got != want;
        slot += c.fine ? 2 : 1;
    }
    return rc ? LUX_EXIT_DEVICE : 0;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: luxpaint demo VENUE.lpv [--targets TARGETS.ini] [--out DIR] [--port N]\n"
               "  [--stroke X,Y,R,L ...] [--view NAME] [--fade SECONDS] [--ola ola://HOST:PORT/U]\n"
               "Starts a simulated rack on 127.0.0.1:PORT (default 1502; 0: a free port the "
               "kernel picks, the rack's log then in DIR/demo-rack.log), paints the strokes "
               "into a copy of the targets, solves, renders before/after/error PNGs into DIR "
               "(default: the folder of VENUE.lpv), pushes the look and reads it back.\n"
               "Defaults: the targets are targets.ini beside VENUE.lpv when there is one, "
               "else none and one stroke of %g cd/m2 at the middle of the view; the view is "
               "the venue's first.\n", DEMO_STROKE_CDM2);
}

typedef struct demo_args { /* the command line, and storage for the defaults it leaves */
    const char *venue, *targets, *out, *view, *fade, *ola;
    const char *strokes[8];
    int nstrokes;
    long port;
    hal_dmx_addr dmx;  /* --ola, parsed */
    char self[4096];   /* this program, run for each step */
    char beside[2300]; /* targets.ini beside the venue, when that is the default */
    char stroke_buf[96]; /* the default stroke */
} demo_args;

typedef struct demo_files { /* what the demo writes into its folder */
    char dir[2048], t_copy[2300], look[2300], before[2300], after[2300], err[2300],
        wash[2300], dpatch[2300], racklog[2300];
} demo_files;

/* Flags and their values; -1: go on, else the exit status. */
static int demo_parse(int argc, char **argv, demo_args *a)
{
    const char *port_s = NULL;
    a->fade = "2";
    a->port = 1502;
    const lp_opt opts[] = {{"--targets", .value = &a->targets}, {"--out", .value = &a->out},
                           {"--view", .value = &a->view},       {"--fade", .value = &a->fade},
                           {"--port", .value = &port_s},        {"--ola", .value = &a->ola},
                           {"--stroke", .list = a->strokes, .cap = 8, .count = &a->nstrokes}};
    int rc = lp_args("demo", argc, argv, opts, sizeof opts / sizeof opts[0], &a->venue, 1, usage);
    if (rc >= 0)
        return rc;
    if (a->venue == NULL)
        return lp_usage_error(usage);
    if (port_s != NULL && parse_long(port_s, 0, 65535, &a->port) != LUX_OK)
        return lp_bad_flag("demo", "--port", port_s, "a port number (0: any free)");
    double fade_s;
    if (parse_double(a->fade, &fade_s) != LUX_OK || fade_s < 0 || fade_s > 3600)
        return lp_bad_flag("demo", "--fade", a->fade, "a time in [0, 3600] seconds");
    lux_diag dd = {0};
    if (a->ola != NULL && hal_dmx_parse_addr(a->ola, &a->dmx, &dd) != LUX_OK) {
        fprintf(stderr, "luxpaint demo: --ola: %s\n", dd.msg);
        return LUX_EXIT_USAGE;
    }
    ssize_t sn = readlink("/proc/self/exe", a->self, sizeof a->self - 1);
    if (sn <= 0) {
        fprintf(stderr, "luxpaint demo: cannot find its own executable\n");
        return LUX_EXIT_DEVICE;
    }
    a->self[sn] = '\0';
    return -1;
}

/* The output folder (--out, default the venue's), made, and the names of the files in it. */
static int demo_files_make(demo_files *f, const char *venue, const char *out)
{
    if (out != NULL) {
        snprintf(f->dir, sizeof f->dir, "%s", out);
    } else {
        snprintf(f->dir, sizeof f->dir, "%s", venue);
        char *slash = strrchr(f->dir, '/');
        if (slash)
            *slash = '\0';
        else
            snprintf(f->dir, sizeof f->dir, ".");
    }
    if (mkdir(f->dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "luxpaint demo: cannot create %s: %s\n", f->dir, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    snprintf(f->racklog, sizeof f->racklog, "%s/demo-rack.log", f->dir);
    snprintf(f->dpatch, sizeof f->dpatch, "%s/demo-patch.ini", f->dir);
    snprintf(f->t_copy, sizeof f->t_copy, "%s/demo-targets.ini", f->dir);
    snprintf(f->look, sizeof f->look, "%s/demo-look.ini", f->dir);
    snprintf(f->wash, sizeof f->wash, "%s/demo-before.ini", f->dir);
    snprintf(f->before, sizeof f->before, "%s/before.png", f->dir);
    snprintf(f->after, sizeof f->after, "%s/after.png", f->dir);
    snprintf(f->err, sizeof f->err, "%s/error.png", f->dir);
    return 0;
}

/* The view (default: the venue's first) and the targets (default: targets.ini beside
   the venue, else only a stroke in the middle of the view), copied into the folder. */
static int demo_pick(demo_args *a, const lux_venue *v, const demo_files *f)
{
    if (a->view == NULL && v->nviews > 0)
        a->view = v->views[0].name;
    if (a->view == NULL) {
        fprintf(stderr, "%s: the venue has no views: give one with [view NAME] in its "
                        "venue.ini\n", a->venue);
        return LUX_EXIT_INPUT;
    }
    if (a->targets == NULL) {
        const char *slash = strrchr(a->venue, '/');
        snprintf(a->beside, sizeof a->beside, "%.*stargets.ini",
                 slash ? (int)(slash - a->venue + 1) : 0, a->venue);
        if (access(a->beside, R_OK) == 0)
            a->targets = a->beside;
    }
    int copied = a->targets != NULL ? copy_file(a->targets, f->t_copy)
                                    : copy_file("/dev/null", f->t_copy);
    if (copied != 0) {
        fprintf(stderr, "%s: cannot copy to %s\n", a->targets ? a->targets : "(no targets)",
                f->t_copy);
        return LUX_EXIT_INPUT;
    }
    if (a->targets == NULL && a->nstrokes == 0) {
        uint32_t vw = 0, vh = 0;
        for (uint32_t k = 0; k < v->nviews; k++)
            if (strcmp(v->views[k].name, a->view) == 0)
                view_size(&v->views[k], &vw, &vh);
        snprintf(a->stroke_buf, sizeof a->stroke_buf, "%u,%u,%u,%g", vw / 2, vh * 3 / 5,
                 vh / 12 > 0 ? vh / 12 : 1, DEMO_STROKE_CDM2);
        a->strokes[a->nstrokes++] = a->stroke_buf;
    }
    printf("demo: view %s; targets %s; %d stroke%s\n", a->view,
           a->targets ? a->targets : "none (the strokes only)", a->nstrokes,
           a->nstrokes == 1 ? "" : "s");
    return 0;
}

/* The commands, in order: paint each stroke, solve, render before / after / error, push
   (to the rack at `to`, and to olad with --ola). */
static int demo_steps(const demo_args *a, const lux_venue *v, const demo_files *f,
                      const char *to)
{
    int rc = 0;
    for (int k = 0; k < a->nstrokes && rc == 0; k++) {
        const char *c[] = {"paint", a->venue, "--view", a->view, "--stroke", a->strokes[k],
                           "--targets", f->t_copy, "--look", f->wash, NULL};
        rc = run(a->self, c);
    }
    if (rc == 0) {
        const char *c[] = {"solve", a->venue, "--targets", f->t_copy, "-o", f->look, NULL};
        rc = run(a->self, c);
        if (rc == 4) /* best result written and said so: carry on with it */
            rc = 0;
    }
    /* before and after through one fixed exposure, so that they compare (EV 6: 76.8 cd/m^2
       is white; the 800 lx pool on the 0.25 stage floor is 64 cd/m^2) */
    const char *r1[] = {"render", a->venue, "--look", f->wash, "--view", a->view,
                        "--exposure", DEMO_EV, "-o", f->before, NULL};
    const char *r2[] = {"render", a->venue, "--look", f->look, "--view", a->view,
                        "--exposure", DEMO_EV, "-o", f->after, NULL};
    const char *r3[] = {"render", a->venue, "--look", f->look, "--targets", f->t_copy,
                        "--view", a->view, "--mode", "error", "-o", f->err, NULL};
    const char *p[] = {"push", f->look, "--venue", a->venue, "--to", to, "--fade", a->fade,
                       NULL, NULL, NULL, NULL, NULL};
    if (a->ola != NULL) { /* the same push to the rack and to olad */
        if (write_dmx_patch(f->dpatch, v, &a->dmx) != 0) {
            fprintf(stderr, "luxpaint demo: cannot write %s\n", f->dpatch);
            rc = LUX_EXIT_DEVICE;
        }
        p[8] = "--to", p[9] = a->ola, p[10] = "--patch", p[11] = f->dpatch;
    }
    if (rc == 0)
        rc = run(a->self, r1);
    if (rc == 0)
        rc = run(a->self, r2);
    if (rc == 0 && a->targets != NULL) /* the error view shows the [target] parts */
        rc = run(a->self, r3);
    if (rc == 0)
        rc = run(a->self, p);
    return rc;
}

/* Read back every patched register (and with --ola the universe from olad) and print the
   table of luminaire, level, unit, register, value. */
static int demo_readback(const demo_args *a, const lux_venue *v, double *levels,
                         const char *look)
{
    lux_diag d = {0};
    lux_status s = look_read(look, v, levels, &d);
    if (s != LUX_OK) {
        fprintf(stderr, "%s:%d: %s\n", look, d.line, d.msg);
        return lux_exit_code(s);
    }
    int rc = 0;
    modbus_t *c = modbus_new_tcp("127.0.0.1", (int)a->port);
    if (c == NULL || modbus_connect(c) != 0) {
        fprintf(stderr, "luxpaint demo: cannot reconnect to the rack: %s\n",
                modbus_strerror(errno));
        rc = LUX_EXIT_DEVICE;
    } else {
        modbus_set_response_timeout(c, 1, 0);
        printf("\n%-12s %8s %5s %9s %10s\n", "luminaire", "level", "unit", "register",
               "read_back");
        for (uint32_t j = 0; j < v->nlum; j++) {
            if (a->ola != NULL && j % 2 == 1)
                continue; /* on DMX: read back from olad below */
            uint16_t val = 0;
            modbus_set_slave(c, (int)v->lum[j].unit_id);
            int ok = modbus_read_registers(c, (int)v->lum[j].reg, 1, &val) == 1;
            char back[16];
            snprintf(back, sizeof back, ok ? "%u" : "unread", (unsigned)val);
            printf("%-12s %8.4f %5u %9u %10s\n", v->lum[j].name, levels[j], v->lum[j].unit_id,
                   v->lum[j].reg, back);
            if (!ok)
                rc = LUX_EXIT_DEVICE;
        }
        modbus_close(c);
    }
    if (c)
        modbus_free(c);
    if (rc == 0 && a->ola != NULL)
        rc = dmx_readback(v, levels, &a->dmx);
    return rc;
}

/* Demo's block: the wash look's levels (the steps are the other commands, each its own
 * start-up). */
static int demo_reserve(const lpv_info *in, engine_resv *r, void *u)
{
    (void)u;
    r[0] = (engine_resv){"levels", ((size_t)in->nlum + 1) * sizeof(double), NULL};
    return 1;
}

int lp_cmd_demo(int argc, char **argv)
{
    demo_args a;
    memset(&a, 0, sizeof a);
    int rc = demo_parse(argc, argv, &a);
    if (rc >= 0)
        return rc;
    demo_files f;
    if ((rc = demo_files_make(&f, a.venue, a.out)) != 0)
        return rc;

    /* the venue itself, for its views and the patch table at the end */
    lux_engine e;
    engine_opts eo = {.no_solver = 1, .reserve = demo_reserve};
    if ((rc = lp_start(&e, a.venue, &eo)) != 0)
        return rc;
    const lux_venue v = e.venue;
    lux_diag d = {0};
    double *levels = engine_block(&e, "levels", NULL);
    for (uint32_t j = 0; j < v.nlum; j++)
        levels[j] = DEMO_WASH;
    if (look_write(f.wash, &v, levels, &d) != LUX_OK) {
        fprintf(stderr, "luxpaint demo: cannot write %s\n", f.wash);
        rc = LUX_EXIT_DEVICE;
    }
    if (rc == 0)
        rc = demo_pick(&a, &v, &f);
    pid_t rack = 0;
    if (rc == 0 && start_rack(a.self, &a.port, f.racklog, &rack) != 0) {
        fprintf(stderr, "luxpaint demo: the simulated rack did not start on 127.0.0.1:%ld\n",
                a.port);
        rc = LUX_EXIT_DEVICE;
    } else if (rc == 0) {
        char to[64], listen[64];
        snprintf(to, sizeof to, "tcp://127.0.0.1:%ld", a.port);
        snprintf(listen, sizeof listen, "127.0.0.1:%ld", a.port);
        printf("demo: simulated rack listening on %s (pid %ld)\n", listen, (long)rack);
        rc = demo_steps(&a, &v, &f, to);
        if (rc == 0)
            rc = demo_readback(&a, &v, levels, f.look);
        kill(rack, SIGTERM);
        waitpid(rack, NULL, 0);
        if (rc == 0)
            printf("\ndemo: pictures: %s (before: every luminaire at %.0f %%), %s (after), "
                   "%s%s; before and after at exposure EV %s\n",
                   f.before, 100 * DEMO_WASH, f.after, a.targets != NULL ? f.err : "no error view",
                   a.targets != NULL ? " (error view)" : " (no targets file)", DEMO_EV);
        else
            fprintf(stderr, "luxpaint demo: a step failed (exit %d); see the messages above\n",
                    rc);
    }
    engine_stop(&e);
    return rc;
}
