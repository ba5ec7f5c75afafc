/* A simulated rack on 127.0.0.1 for tests: the real `luxpaint rack` command ($LUXPAINT,
 * which carries the qemu prefix on arm), started through /bin/sh with the fault switches
 * of a rack_config, on a port the kernel picks (read from its "listening on" line).
 * A process, not a thread or a fork: qemu-user here cannot start threads or run forked
 * children, but it can spawn. The reader is a plain libmodbus client, independent of the
 * hal_mb link under test. The rack logs a write's changes before answering it, so after
 * an answered write fx_sync() sees them. */
#ifndef LUX_TEST_RACK_FIXTURE_H
#define LUX_TEST_RACK_FIXTURE_H

#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <netinet/in.h>
#include <sys/socket.h>

#include <modbus.h>

#include "../cli/lp_rack_sim.h"

#define FX_LOG_MAX (1 << 20)

extern char **environ;

typedef struct fixture {
    pid_t pid;
    int running;
    char logpath[256];
    char *log;       /* log text loaded by fx_sync (size FX_LOG_MAX) */
    size_t loglen;
    int port;
} fixture;

static char fx_logbuf[FX_LOG_MAX];

/* A config for 127.0.0.1, any port, nregs registers, units 1 and 2. */
static inline rack_config fx_config(uint32_t nregs)
{
    rack_config c;
    memset(&c, 0, sizeof c);
    hal_mb_parse_addr("tcp://127.0.0.1:0", &c.addr, NULL);
    c.nregs = nregs;
    c.units[0] = 1;
    c.units[1] = 2;
    c.nunits = 2;
    return c;
}

/* The luxpaint command line: $LUXPAINT, else the host build. */
static inline const char *fx_luxpaint(void)
{
    const char *lp = getenv("LUXPAINT");
    return lp ? lp : "build/host/bin/luxpaint";
}

/* Run cmd through /bin/sh -c; the child's pid (exec makes it the command's). */
static inline pid_t fx_spawn(const char *cmd)
{
    pid_t pid;
    char *argv[] = {"sh", "-c", (char *)cmd, NULL};
    fflush(NULL);
    if (posix_spawn(&pid, "/bin/sh", NULL, NULL, argv, environ) != 0)
        return -1;
    return pid;
}

static inline void fx_nap_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* Load the log written so far. */
static inline void fx_sync(fixture *f)
{
    f->loglen = 0;
    f->log[0] = '\0';
    FILE *fp = fopen(f->logpath, "r");
    if (fp == NULL)
        return;
    f->loglen = fread(f->log, 1, FX_LOG_MAX - 1, fp);
    f->log[f->loglen] = '\0';
    fclose(fp);
}

/* Start the rack with extra command-line text and wait (up to 60 s: qemu) until it listens. */
static inline int fx_start_args(fixture *f, const char *args, const char *listening)
{
    static int seq;
    memset(f, 0, sizeof *f);
    f->log = fx_logbuf;
    f->log[0] = '\0';
    const char *tmp = getenv("LUX_TMP");
    snprintf(f->logpath, sizeof f->logpath, "%s/rack.%ld.%d.log", tmp ? tmp : "/tmp",
             (long)getpid(), seq++);
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "exec %s rack %s > '%s' 2>&1", fx_luxpaint(), args, f->logpath);
    f->pid = fx_spawn(cmd);
    if (f->pid < 0)
        return -1;
    f->running = 1;
    for (int i = 0; i < 1200; i++) {
        fx_sync(f);
        const char *l = strstr(f->log, listening);
        if (l != NULL && strchr(l, '\n') != NULL) {
            const char *t = strstr(f->log, "listening on tcp://");
            const char *colon = t ? strchr(t + 19, ':') : NULL;
            f->port = colon ? atoi(colon + 1) : 0;
            return 0;
        }
        int st;
        if (waitpid(f->pid, &st, WNOHANG) == f->pid) { /* it gave up */
            f->running = 0;
            fprintf(stderr, "rack did not start: %s\n", f->log);
            return -1;
        }
        fx_nap_ms(50);
    }
    return -1;
}

/* Start a TCP rack as c says (faults included). */
static inline int fx_start(fixture *f, rack_config c)
{
    char a[1024];
    size_t n = (size_t)snprintf(a, sizeof a, "--listen 127.0.0.1:0 --registers %u --unit ",
                                c.nregs ? c.nregs : 512);
    for (uint32_t u = 0; u < (c.nunits ? c.nunits : 1); u++)
        n += (size_t)snprintf(a + n, sizeof a - n, "%s%u", u ? "," : "",
                              c.nunits ? c.units[u] : 1);
#define FX_FLAG(cond, ...)                                                                 \
    if (cond)                                                                              \
    n += (size_t)snprintf(a + n, sizeof a - n, __VA_ARGS__)
    FX_FLAG(c.f.drop_after, " --drop-after %ld", c.f.drop_after);
    FX_FLAG(c.f.delay_ms, " --delay %ld", c.f.delay_ms);
    FX_FLAG(c.f.delay_first, " --delay-first %ld", c.f.delay_first);
    FX_FLAG(c.f.exc_code, " --exception %d --exception-range %u-%u", c.f.exc_code, c.f.exc_lo,
            c.f.exc_hi);
    FX_FLAG(c.f.exc_times, " --exception-times %ld", c.f.exc_times);
    FX_FLAG(c.f.refuse, " --refuse %ld", c.f.refuse);
    FX_FLAG(c.f.reboot_after, " --reboot-after %ld --down %ld", c.f.reboot_after,
            c.f.down_ms);
#undef FX_FLAG
    return fx_start_args(f, a, "listening on tcp://");
}

/* SIGTERM, wait, load the whole log; the rack's exit status (-1: not running or killed). */
static inline int fx_stop(fixture *f)
{
    if (!f->running)
        return -1;
    int st = 0;
    kill(f->pid, SIGTERM);
    waitpid(f->pid, &st, 0);
    f->running = 0;
    fx_sync(f);
    unlink(f->logpath);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Read n registers of unit from addr with a fresh libmodbus client; 0 on success. */
static inline int fx_read(const fixture *f, int unit, int addr, int n, uint16_t *dst)
{
    modbus_t *ctx = modbus_new_tcp("127.0.0.1", f->port);
    if (ctx == NULL)
        return -1;
    modbus_set_response_timeout(ctx, 10, 0);
    int rc = -1;
    if (modbus_connect(ctx) == 0) {
        modbus_set_slave(ctx, unit);
        rc = 0;
        for (int done = 0; done < n && rc == 0; done += 100) {
            int k = n - done < 100 ? n - done : 100;
            if (modbus_read_registers(ctx, addr + done, k, dst + done) != k)
                rc = -1;
        }
        modbus_close(ctx);
    }
    modbus_free(ctx);
    return rc;
}

/* A port on 127.0.0.1 that refuses connections: a bound socket that does not listen,
 * held open (so nobody else takes the port) until the caller closes *fd. 0 on failure. */
static inline int fx_refusing_port(int *fd)
{
    struct sockaddr_in sin;
    memset(&sin, 0, sizeof sin);
    sin.sin_family = AF_INET;
    sin.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof sin;
    *fd = socket(AF_INET, SOCK_STREAM, 0);
    if (*fd < 0 || bind(*fd, (struct sockaddr *)&sin, sizeof sin) != 0 ||
        getsockname(*fd, (struct sockaddr *)&sin, &len) != 0)
        return 0;
    return ntohs(sin.sin_port);
}

/* Count of occurrences of s in the log as last loaded. */
static inline int fx_count(const fixture *f, const char *s)
{
    int k = 0;
    for (const char *p = f->log; (p = strstr(p, s)) != NULL; p += strlen(s))
        k++;
    return k;
}

#endif
