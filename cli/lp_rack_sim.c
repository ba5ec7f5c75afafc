/* The simulated rack: see lp_rack_sim.h. One client at a time: a select() loop with a 100 ms
 * tick on the listening socket or the client, so the stop flag and the idle timer are
 * seen promptly; libmodbus parses and answers each request. */
#include "lp_rack_sim.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <netinet/in.h>
#include <time.h>
#include <unistd.h>

#include <modbus.h>

#define TICK_MS 100

static void logf_(rack *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void logf_(rack *r, const char *fmt, ...)
{
    if (r->c.log == NULL)
        return;
    char line[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    r->c.log(r->c.log_user, line);
}

static int64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Sleep ms in ticks, returning early (1) when stop is set. */
static int nap(long ms, volatile sig_atomic_t *stop)
{
    int64_t end = now_ms() + ms;
    for (;;) {
        if (stop != NULL && *stop)
            return 1;
        int64_t left = end - now_ms();
        if (left <= 0)
            return 0;
        if (left > TICK_MS)
            left = TICK_MS;
        struct timespec ts = {.tv_sec = 0, .tv_nsec = (long)left * 1000000L};
        nanosleep(&ts, NULL);
    }
}

/* Wait until fd is readable or a tick passed: 1 readable, 0 not yet, -1 error. */
static int readable(int fd)
{
    fd_set rd;
    FD_ZERO(&rd);
    FD_SET(fd, &rd);
    struct timeval tv = {.tv_sec = 0, .tv_usec = TICK_MS * 1000};
    int rc = select(fd + 1, &rd, NULL, NULL, &tv);
    if (rc < 0)
        return errno == EINTR ? 0 : -1;
    return rc > 0;
}

static lux_status make_ctx(rack *r, lux_diag *d)
{
    const hal_mb_addr *a = &r->c.addr;
    modbus_t *ctx;
    if (a->kind == HAL_MB_TCP)
        ctx = modbus_new_tcp(a->host[0] ? a->host : NULL, r->port);
    else
        ctx = modbus_new_rtu(a->device, a->baud, a->parity, a->data_bits, a->stop_bits);
    if (ctx == NULL)
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "cannot create Modbus context: %s",
                            modbus_strerror(errno));
    r->ctx = ctx;
    return LUX_OK;
}

static lux_status start_listening(rack *r, lux_diag *d)
{
    lux_status s = make_ctx(r, d);
    if (s != LUX_OK)
        return s;
    if (r->c.addr.kind == HAL_MB_RTU) {
        modbus_set_slave(r->ctx, (int)r->c.units[0]);
        if (modbus_connect(r->ctx) != 0)
            return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "cannot open %s: %s", r->c.addr.device,
                                modbus_strerror(errno));
        return LUX_OK;
    }
    int fd = modbus_tcp_listen(r->ctx, 64); /* room for a client's quick reconnects */
    if (fd < 0)
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "cannot listen on %s:%d: %s",
                            r->c.addr.host, r->port, modbus_strerror(errno));
    r->listen_fd = fd;
    struct sockaddr_in sin;
    socklen_t len = sizeof sin;
    if (getsockname(fd, (struct sockaddr *)&sin, &len) == 0)
        r->port = ntohs(sin.sin_port);
    return LUX_OK;
}

static void stop_listening(rack *r)
{
    if (r->client_fd >= 0)
        close(r->client_fd);
    if (r->listen_fd >= 0)
        close(r->listen_fd);
    r->client_fd = r->listen_fd = -1;
    if (r->ctx != NULL) {
        modbus_set_socket(r->ctx, -1);
        if (r->c.addr.kind == HAL_MB_RTU)
            modbus_close(r->ctx);
        modbus_free(r->ctx);
        r->ctx = NULL;
    }
}

lux_status rack_open(rack *r, const rack_config *c, lux_diag *d)
{
    memset(r, 0, sizeof *r);
    r->c = *c;
    r->listen_fd = r->client_fd = -1;
    if (r->c.nregs == 0)
        r->c.nregs = 512;
    if (r->c.nregs > 65536)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "at most 65536 registers");
    if (r->c.nunits == 0) {
        r->c.units[0] = 1;
        r->c.nunits = 1;
    }
    if (r->c.nunits > RACK_MAX_UNITS)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "at most %d units", RACK_MAX_UNITS);
    for (uint32_t u = 0; u < r->c.nunits; u++) {
        r->map[u] = modbus_mapping_new(0, 0, (int)r->c.nregs, 0);
        if (r->map[u] == NULL) {
            rack_close(r);
            return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "cannot create registers");
        }
    }
    r->port = c->addr.port;
    lux_status s = start_listening(r, d);
    if (s != LUX_OK)
        rack_close(r);
    return s;
}

void rack_close(rack *r)
{
    stop_listening(r);
    for (uint32_t u = 0; u < RACK_MAX_UNITS; u++) {
        if (r->map[u] != NULL)
            modbus_mapping_free(r->map[u]);
        r->map[u] = NULL;
    }
}

static int unit_index(const rack *r, uint32_t unit)
{
    for (uint32_t u = 0; u < r->c.nunits; u++)
        if (r->c.units[u] == unit)
            return (int)u;
    return -1;
}

uint16_t rack_get(const rack *r, uint32_t unit, uint32_t reg)
{
    int u = unit_index(r, unit);
    if (u < 0 || reg >= r->c.nregs)
        return 0;
    return ((modbus_mapping_t *)r->map[u])->tab_registers[reg];
}

static void close_client(rack *r, const char *why)
{
    if (r->client_fd < 0)
        return;
    close(r->client_fd);
    r->client_fd = -1;
    modbus_set_socket(r->ctx, -1);
    logf_(r, "client %ld %s", r->clients, why);
}

/* Simulated reboot: everything goes away (connections are refused), registers clear. */
static lux_status reboot(rack *r, volatile sig_atomic_t *stop)
{
    logf_(r, "rebooting: away for %ld ms, registers cleared", r->c.f.down_ms);
    if (r->client_fd >= 0)
        logf_(r, "client %ld dropped by the reboot", r->clients);
    stop_listening(r);
    for (uint32_t u = 0; u < r->c.nunits; u++) {
        modbus_mapping_t *m = r->map[u];
        memset(m->tab_registers, 0, (size_t)m->nb_registers * sizeof *m->tab_registers);
    }
    nap(r->c.f.down_ms, stop);
    lux_diag d;
    lux_status s = start_listening(r, &d);
    if (s == LUX_OK)
        logf_(r, "back after reboot");
    return s;
}

/* Answer one request in q (length len). Returns 0 to go on, 1 when the connection went. */
static int handle(rack *r, const uint8_t *q, int len, volatile sig_atomic_t *stop)
{
    const rack_faults *f = &r->c.f;
    long k = ++r->requests;
    int hl = modbus_get_header_length(r->ctx);
    uint32_t unit = q[hl - 1];
    int fn = q[hl];
    uint32_t addr = (uint32_t)(q[hl + 1] << 8 | q[hl + 2]);
    uint32_t cnt = (fn == 3 || fn == 16) ? (uint32_t)(q[hl + 3] << 8 | q[hl + 4]) : 1;

    if (f->drop_after > 0 && k == f->drop_after && !r->dropped) {
        r->dropped = 1;
        logf_(r, "fault: dropping the connection at request %ld", k);
        return 1;
    }
    if (f->reboot_after > 0 && k == f->reboot_after)
        return 2;
    if (f->delay_ms > 0 && (f->delay_first == 0 || k <= f->delay_first)) {
        if (nap(f->delay_ms, stop))
            return 1;
    }
    int u = unit_index(r, unit);
    if (u < 0) {
        logf_(r, "request %ld for unit %u: not served here", k, unit);
        modbus_reply_exception(r->ctx, q, MODBUS_EXCEPTION_GATEWAY_TARGET);
        return 0;
    }
    if (f->exc_code > 0 && (fn == 3 || fn == 16) && addr <= f->exc_hi &&
        addr + cnt > f->exc_lo && (f->exc_times == 0 || r->exc_used < f->exc_times)) {
        r->exc_used++;
        logf_(r, "fault: exception %d for unit %u registers %u..%u", f->exc_code, unit, addr,
              addr + cnt - 1);
        modbus_reply_exception(r->ctx, q, (unsigned)f->exc_code);
        return 0;
    }
    /* Log the changes a write will make before answering it, so that whoever got the
     * answer can rely on the log already holding them. */
    modbus_mapping_t *m = r->map[u];
    if (fn == 16 && cnt >= 1 && cnt <= MODBUS_MAX_WRITE_REGISTERS && addr + cnt <= r->c.nregs &&
        len >= hl + 6 + 2 * (int)cnt) {
        const uint8_t *val = q + hl + 6;
        for (uint32_t i = 0; i < cnt; i++) {
            uint16_t nv = (uint16_t)(val[2 * i] << 8 | val[2 * i + 1]);
            if (nv != m->tab_registers[addr + i])
                logf_(r, "unit %u reg %u: %u -> %u", unit, addr + i, m->tab_registers[addr + i], nv);
        }
    }
    if (modbus_reply(r->ctx, q, len, m) < 0) {
        logf_(r, "reply failed: %s", modbus_strerror(errno));
        return 1;
    }
    return 0;
}

lux_status rack_serve(rack *r, volatile sig_atomic_t *stop)
{
    uint8_t q[MODBUS_TCP_MAX_ADU_LENGTH > MODBUS_RTU_MAX_ADU_LENGTH ? MODBUS_TCP_MAX_ADU_LENGTH
                                                                     : MODBUS_RTU_MAX_ADU_LENGTH];
    int64_t idle_since = now_ms();
    int rtu = r->c.addr.kind == HAL_MB_RTU;
    while (stop == NULL || !*stop) {
        if (!rtu && r->client_fd < 0) {
            if (r->c.max_clients > 0 && r->clients >= r->c.max_clients)
                return LUX_OK;
            if (r->c.idle_exit_ms > 0 && now_ms() - idle_since >= r->c.idle_exit_ms) {
                logf_(r, "idle for %ld ms: exiting", r->c.idle_exit_ms);
                return LUX_OK;
            }
            int rd = readable(r->listen_fd);
            if (rd <= 0)
                continue;
            int fd = accept(r->listen_fd, NULL, NULL);
            if (fd < 0)
                continue;
            if (++r->connections <= r->c.f.refuse) {
                logf_(r, "fault: refusing connection %ld", r->connections);
                close(fd);
                continue;
            }
            r->client_fd = fd;
            r->clients++;
            modbus_set_socket(r->ctx, fd);
            logf_(r, "client %ld connected", r->clients);
        }
        int fd = rtu ? modbus_get_socket(r->ctx) : r->client_fd;
        int rd = readable(fd);
        if (rd == 0)
            continue;
        int len = rd < 0 ? -1 : modbus_receive(r->ctx, q);
        if (len == 0)
            continue; /* RTU: a frame for another unit */
        if (len < 0) {
            if (rtu) {
                modbus_flush(r->ctx);
                continue;
            }
            close_client(r, "disconnected");
            idle_since = now_ms();
            continue;
        }
        int h = handle(r, q, len, stop);
        if (h == 2) {
            if (reboot(r, stop) != LUX_OK)
                return LUX_EDEVICE;
            idle_since = now_ms();
        } else if (h == 1 && !rtu) {
            close_client(r, "dropped");
            idle_since = now_ms();
        }
    }
    return LUX_OK;
}
