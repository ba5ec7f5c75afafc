/* A simulated rack (hal/rack.c) served from a thread on 127.0.0.1 with a port the kernel
 * picks, and an independent reader: a plain libmodbus client, not the hal_mb link under
 * test. The rack's log lines are kept for tests that look at what it received. */
#ifndef LUX_TEST_RACK_FIXTURE_H
#define LUX_TEST_RACK_FIXTURE_H

#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include <modbus.h>

#include "../hal/rack.h"

#define FX_LOG_MAX (1 << 20)

typedef struct fixture {
    rack r;
    pthread_t th;
    volatile sig_atomic_t stop;
    int running;
    char *log;       /* log lines, '\n'-separated (size FX_LOG_MAX) */
    size_t loglen;
    int port;
} fixture;

static char fx_logbuf[FX_LOG_MAX];

static void fx_log(void *user, const char *line)
{
    fixture *f = user;
    size_t n = strlen(line);
    if (f->loglen + n + 2 < FX_LOG_MAX) {
        memcpy(f->log + f->loglen, line, n);
        f->loglen += n;
        f->log[f->loglen++] = '\n';
        f->log[f->loglen] = '\0';
    }
}

static void *fx_main(void *arg)
{
    fixture *f = arg;
    rack_serve(&f->r, &f->stop);
    return NULL;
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

static inline int fx_start(fixture *f, rack_config c)
{
    memset(f, 0, sizeof *f);
    f->log = fx_logbuf;
    f->log[0] = '\0';
    c.log = fx_log;
    c.log_user = f;
    lux_diag d;
    if (rack_open(&f->r, &c, &d) != LUX_OK) {
        fprintf(stderr, "rack_open: %s\n", d.msg);
        return -1;
    }
    f->port = f->r.port;
    if (pthread_create(&f->th, NULL, fx_main, f) != 0) {
        rack_close(&f->r);
        return -1;
    }
    f->running = 1;
    return 0;
}

static inline void fx_stop(fixture *f)
{
    if (!f->running)
        return;
    f->stop = 1;
    pthread_join(f->th, NULL);
    rack_close(&f->r);
    f->running = 0;
}

/* Read n registers of unit from addr with a fresh libmodbus client; 0 on success. */
static inline int fx_read(const fixture *f, int unit, int addr, int n, uint16_t *dst)
{
    modbus_t *ctx = modbus_new_tcp("127.0.0.1", f->port);
    if (ctx == NULL)
        return -1;
    modbus_set_response_timeout(ctx, 5, 0);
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

/* Count of lines in the rack log containing s. */
static inline int fx_count(const fixture *f, const char *s)
{
    int k = 0;
    for (const char *p = f->log; (p = strstr(p, s)) != NULL; p += strlen(s))
        k++;
    return k;
}

#endif
