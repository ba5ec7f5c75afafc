/* Modbus links: see mb.h. The libmodbus backend keeps one context from open to destroy;
 * every request sets the unit id first (libmodbus would otherwise address unit 255) and
 * maps errno to a status, keeping the exception code when the slave sent one. */
#include "mb.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netdb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>

#include <modbus.h>

#include "../core/parse.h"

/* ---- addresses ---------------------------------------------------------------------- */

static lux_status parse_rtu_opts(const char *q, hal_mb_addr *a, lux_diag *d)
{
    char buf[160];
    if (strlen(q) >= sizeof buf)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "RTU options too long");
    strcpy(buf, q);
    for (char *save = NULL, *kv = strtok_r(buf, "&", &save); kv != NULL;
         kv = strtok_r(NULL, "&", &save)) {
        char *eq = strchr(kv, '=');
        if (eq == NULL)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "RTU option '%s' is not KEY=VALUE", kv);
        *eq = '\0';
        const char *v = eq + 1;
        long x;
        if (strcmp(kv, "baud") == 0) {
            if (parse_long(v, 50, 4000000, &x) != LUX_OK)
                return lux_diag_set(d, LUX_EINVAL, 0, NULL, "bad baud rate '%s'", v);
            a->baud = (int)x;
        } else if (strcmp(kv, "parity") == 0) {
            if (strlen(v) != 1 || strchr("NEOneo", v[0]) == NULL)
                return lux_diag_set(d, LUX_EINVAL, 0, NULL, "parity must be N, E or O, not '%s'", v);
            a->parity = (char)(v[0] & ~0x20);
        } else if (strcmp(kv, "data") == 0) {
            if (parse_long(v, 7, 8, &x) != LUX_OK)
                return lux_diag_set(d, LUX_EINVAL, 0, NULL, "data bits must be 7 or 8, not '%s'", v);
            a->data_bits = (int)x;
        } else if (strcmp(kv, "stop") == 0) {
            if (parse_long(v, 1, 2, &x) != LUX_OK)
                return lux_diag_set(d, LUX_EINVAL, 0, NULL, "stop bits must be 1 or 2, not '%s'", v);
            a->stop_bits = (int)x;
        } else {
            return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                                "unknown RTU option '%s' (baud, parity, data, stop)", kv);
        }
    }
    return LUX_OK;
}

lux_status hal_mb_parse_addr(const char *s, hal_mb_addr *a, lux_diag *d)
{
    memset(a, 0, sizeof *a);
    a->baud = 19200;
    a->parity = 'E';
    a->data_bits = 8;
    a->stop_bits = 1;
    if (strncmp(s, "tcp://", 6) == 0) {
        a->kind = HAL_MB_TCP;
        const char *h = s + 6;
        const char *colon = strrchr(h, ':');
        size_t hl = colon ? (size_t)(colon - h) : strlen(h);
        if (hl == 0 || hl >= sizeof a->host)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "bad host in '%s'", s);
        memcpy(a->host, h, hl);
        a->host[hl] = '\0';
        a->port = 502;
        if (colon != NULL) {
            long p;
            if (parse_long(colon + 1, 0, 65535, &p) != LUX_OK)
                return lux_diag_set(d, LUX_EINVAL, 0, NULL, "bad port in '%s'", s);
            a->port = (int)p;
        }
        return LUX_OK;
    }
    if (strncmp(s, "rtu:", 4) == 0) {
        a->kind = HAL_MB_RTU;
        const char *dev = s + 4;
        const char *q = strchr(dev, '?');
        size_t dl = q ? (size_t)(q - dev) : strlen(dev);
        if (dl == 0 || dl >= sizeof a->device)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "bad serial device in '%s'", s);
        memcpy(a->device, dev, dl);
        a->device[dl] = '\0';
        return q ? parse_rtu_opts(q + 1, a, d) : LUX_OK;
    }
    return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                        "'%s' is not tcp://HOST:PORT or rtu:DEVICE?baud=B&parity=P", s);
}

void hal_mb_format_addr(const hal_mb_addr *a, char *buf, size_t cap)
{
    if (a->kind == HAL_MB_TCP)
        snprintf(buf, cap, "tcp://%s:%d", a->host, a->port);
    else
        snprintf(buf, cap, "rtu:%s?baud=%d&parity=%c&data=%d&stop=%d", a->device, a->baud,
                 a->parity, a->data_bits, a->stop_bits);
}

/* ---- libmodbus backend -------------------------------------------------------------- */

/* Map errno after a failed libmodbus call to a status, filling m->exception and m->what. */
static lux_status lm_fail(hal_mb *m, const char *op)
{
    int e = errno;
    m->exception = 0;
    if (e > MODBUS_ENOBASE && e <= MODBUS_ENOBASE + MODBUS_EXCEPTION_GATEWAY_TARGET)
        m->exception = e - MODBUS_ENOBASE;
    snprintf(m->what, sizeof m->what, "%s: %s", op, modbus_strerror(e));
    return e == ETIMEDOUT ? LUX_ETIMEOUT : LUX_EDEVICE;
}

static lux_status lm_connect(hal_mb *m)
{
    hal_mb_lm *st = m->self;
    m->exception = 0;
    if (st->connected)
        return LUX_OK;
    if (modbus_connect(st->ctx) != 0) {
        lux_status s = lm_fail(m, "connect");
        modbus_close(st->ctx);
        return s;
    }
    st->connected = 1;
    return LUX_OK;
}

static void lm_close(hal_mb *m)
{
    hal_mb_lm *st = m->self;
    if (st->ctx != NULL && st->connected)
        modbus_close(st->ctx);
    st->connected = 0;
}

/* One request: function 16 (write, src) or 3 (read, dst) of n registers from addr. */
static lux_status lm_request(hal_mb *m, int write, int unit, int addr, int n, const uint16_t *src,
                             uint16_t *dst)
{
    hal_mb_lm *st = m->self;
    const char *op = write ? "write registers" : "read registers";
    m->exception = 0;
    if (!st->connected) {
        snprintf(m->what, sizeof m->what, "%s: not connected", op);
        return LUX_EDEVICE;
    }
    if (n < 1 || n > (write ? HAL_MB_MAX_WRITE : HAL_MB_MAX_READ) || addr < 0 || addr + n > 65536)
        return LUX_EINVAL;
    if (modbus_set_slave(st->ctx, unit) != 0)
        return lm_fail(m, "set unit id");
    int rc = write ? modbus_write_registers(st->ctx, addr, n, src)
                   : modbus_read_registers(st->ctx, addr, n, dst);
    if (rc < 0)
        return lm_fail(m, op);
    if (rc != n) {
        snprintf(m->what, sizeof m->what, "%s: the slave handled %d of %d", op, rc, n);
        return LUX_EDEVICE;
    }
    return LUX_OK;
}

static lux_status lm_write(hal_mb *m, int unit, int addr, int n, const uint16_t *src)
{
    return lm_request(m, 1, unit, addr, n, src, NULL);
}

static lux_status lm_read(hal_mb *m, int unit, int addr, int n, uint16_t *dst)
{
    return lm_request(m, 0, unit, addr, n, NULL, dst);
}

static void lm_destroy(hal_mb *m)
{
    hal_mb_lm *st = m->self;
    if (st == NULL || st->ctx == NULL)
        return;
    lm_close(m);
    modbus_free(st->ctx);
    st->ctx = NULL;
}

static const hal_mb_ops lm_ops = {lm_connect, lm_close, lm_write, lm_read, lm_destroy};

lux_status hal_mb_open(hal_mb *m, hal_mb_lm *st, const hal_mb_addr *a, const hal_mb_timeouts *t,
                       lux_diag *d)
{
    memset(m, 0, sizeof *m);
    memset(st, 0, sizeof *st);
    st->addr = *a;
    uint32_t resp = (t && t->response_ms) ? t->response_ms : 500;
    uint32_t byte = (t && t->byte_ms) ? t->byte_ms : 100;
    modbus_t *ctx = NULL;
    if (a->kind == HAL_MB_TCP) {
        /* modbus_new_tcp takes a dotted IPv4 address; resolve names once, now. */
        struct addrinfo hints, *res = NULL;
        memset(&hints, 0, sizeof hints);
        hints.ai_family = AF_INET;
        hints.ai_socktype = SOCK_STREAM;
        int g = getaddrinfo(a->host, NULL, &hints, &res);
        if (g != 0 || res == NULL)
            return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "cannot resolve '%s': %s", a->host,
                                gai_strerror(g));
        const struct sockaddr_in *sin = (const struct sockaddr_in *)(const void *)res->ai_addr;
        inet_ntop(AF_INET, &sin->sin_addr, st->ip, sizeof st->ip);
        freeaddrinfo(res);
        ctx = modbus_new_tcp(st->ip, a->port);
    } else {
        ctx = modbus_new_rtu(a->device, a->baud, a->parity, a->data_bits, a->stop_bits);
    }
    if (ctx == NULL)
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "cannot create Modbus context: %s",
                            modbus_strerror(errno));
    modbus_set_response_timeout(ctx, resp / 1000, (resp % 1000) * 1000);
    modbus_set_byte_timeout(ctx, byte / 1000, (byte % 1000) * 1000);
    st->ctx = ctx;
    m->ops = &lm_ops;
    m->self = st;
    return LUX_OK;
}

/* ---- fault injection ---------------------------------------------------------------- */

/* Whether this call (of kind bit) is one to fail; counts the call either way. */
static int fault_hit(hal_mb *m, unsigned bit)
{
    hal_mb_fault *f = m->self;
    if ((f->ops_mask & bit) == 0)
        return 0;
    long k = f->calls++;
    if (f->fail_from < 0 || k < f->fail_from)
        return 0;
    if (f->fail_n > 0 && k >= f->fail_from + f->fail_n)
        return 0;
    f->injected++;
    m->exception = f->fail_exception;
    snprintf(m->what, sizeof m->what, "injected fault at call %ld", k);
    if (f->fail_exception == 0 && bit != HAL_MB_FAULT_CONNECT)
        f->inner->ops->close(f->inner); /* a broken connection stays broken */
    return 1;
}

static void fault_copy_err(hal_mb *m)
{
    hal_mb_fault *f = m->self;
    m->exception = f->inner->exception;
    memcpy(m->what, f->inner->what, sizeof m->what);
}

static lux_status fault_connect(hal_mb *m)
{
    hal_mb_fault *f = m->self;
    m->exception = 0;
    if (fault_hit(m, HAL_MB_FAULT_CONNECT))
        return f->fail_status;
    lux_status s = hal_mb_connect(f->inner);
    fault_copy_err(m);
    return s;
}

static void fault_close(hal_mb *m)
{
    hal_mb_fault *f = m->self;
    hal_mb_close(f->inner);
}

static lux_status fault_write(hal_mb *m, int unit, int addr, int n, const uint16_t *src)
{
    hal_mb_fault *f = m->self;
    m->exception = 0;
    if (fault_hit(m, HAL_MB_FAULT_WRITE))
        return f->fail_status;
    lux_status s = hal_mb_write(f->inner, unit, addr, n, src);
    fault_copy_err(m);
    return s;
}

static lux_status fault_read(hal_mb *m, int unit, int addr, int n, uint16_t *dst)
{
    hal_mb_fault *f = m->self;
    m->exception = 0;
    if (fault_hit(m, HAL_MB_FAULT_READ))
        return f->fail_status;
    lux_status s = hal_mb_read(f->inner, unit, addr, n, dst);
    fault_copy_err(m);
    return s;
}

static void fault_destroy(hal_mb *m) { (void)m; } /* the inner link is the owner's */

static const hal_mb_ops fault_ops = {fault_connect, fault_close, fault_write, fault_read,
                                     fault_destroy};

void hal_mb_fault_wrap(hal_mb *m, hal_mb_fault *f, hal_mb *inner)
{
    memset(m, 0, sizeof *m);
    memset(f, 0, sizeof *f);
    f->inner = inner;
    f->fail_from = -1;
    f->ops_mask = HAL_MB_FAULT_CONNECT | HAL_MB_FAULT_WRITE | HAL_MB_FAULT_READ;
    f->fail_status = LUX_EDEVICE;
    m->ops = &fault_ops;
    m->self = f;
}
