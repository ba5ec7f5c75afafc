/* A simulated rack (hal/rack.c) on 127.0.0.1 with a port the kernel picks, served by a
 * child process (qemu-user here cannot start threads; a fork works in every build), and an
 * independent reader: a plain libmodbus client, not the hal_mb link under test. The rack's
 * log lines go to a file; fx_sync() loads what it holds so far (the rack logs a write's
 * changes before answering it, so after an answered write the log is complete). */
#ifndef LUX_TEST_RACK_FIXTURE_H
#define LUX_TEST_RACK_FIXTURE_H

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <modbus.h>

#include "../hal/rack.h"

#define FX_LOG_MAX (1 << 20)

typedef struct fixture {
    rack r;
    pid_t pid;
    int running;
    int logfd;       /* the child's log file, appended line by line */
    char logpath[256];
    char *log;       /* log text loaded by fx_sync (size FX_LOG_MAX) */
    size_t loglen;
    int port;
} fixture;

static char fx_logbuf[FX_LOG_MAX];
static volatile sig_atomic_t fx_child_stop;

static void fx_on_term(int sig)
{
    (void)sig;
    fx_child_stop = 1;
}

static void fx_log(void *user, const char *line)
{
    fixture *f = user;
    char buf[300];
    int n = snprintf(buf, sizeof buf, "%s\n", line);
    if (n > 0 && write(f->logfd, buf, (size_t)n) < 0)
        return;
}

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

static inline int fx_start(fixture *f, rack_config c)
{
    static int seq;
    memset(f, 0, sizeof *f);
    f->log = fx_logbuf;
    f->log[0] = '\0';
    const char *tmp = getenv("LUX_TMP");
    snprintf(f->logpath, sizeof f->logpath, "%s/rack.%ld.%d.log", tmp ? tmp : "/tmp",
             (long)getpid(), seq++);
    f->logfd = open(f->logpath, O_WRONLY | O_CREAT | O_TRUNC | O_APPEND, 0600);
    if (f->logfd < 0)
        return -1;
    c.log = fx_log;
    c.log_user = f;
    lux_diag d;
    if (rack_open(&f->r, &c, &d) != LUX_OK) {
        fprintf(stderr, "rack_open: %s\n", d.msg);
        close(f->logfd);
        return -1;
    }
    f->port = f->r.port;
    fflush(NULL);
    f->pid = fork();
    if (f->pid == 0) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = fx_on_term;
        sigaction(SIGTERM, &sa, NULL);
        signal(SIGPIPE, SIG_IGN);
        rack_serve(&f->r, &fx_child_stop);
        rack_close(&f->r);
        _exit(0);
    }
    rack_close(&f->r); /* the child owns the sockets now (a reboot must really close them) */
    close(f->logfd);
    if (f->pid < 0)
        return -1;
    f->running = 1;
    return 0;
}

static inline void fx_stop(fixture *f)
{
    if (!f->running)
        return;
    kill(f->pid, SIGTERM);
    waitpid(f->pid, NULL, 0);
    f->running = 0;
    fx_sync(f);
    unlink(f->logpath);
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

/* Count of occurrences of s in the log as last loaded. */
static inline int fx_count(const fixture *f, const char *s)
{
    int k = 0;
    for (const char *p = f->log; (p = strstr(p, s)) != NULL; p += strlen(s))
        k++;
    return k;
}

#endif
