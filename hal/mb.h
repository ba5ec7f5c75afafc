/* The Modbus link: a const ops table (connect, write holding registers with function 16,
 * read them with function 3, close) over a backend. Backends: libmodbus TCP and RTU (the
 * real thing), and a fault-injection wrapper for what a real slave cannot be made to do
 * on cue (fail exactly the k-th call, fail only reads). A link is created at start-up;
 * connect/close may be repeated without allocating. Library code: never prints.
 * Errors: LUX_ETIMEOUT when the peer did not answer in time, LUX_EDEVICE otherwise; when
 * the peer answered with a Modbus exception, m->exception holds its code (else 0). m->what
 * says what failed in words. */
#ifndef LUX_HAL_MB_H
#define LUX_HAL_MB_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

#define HAL_MB_MAX_WRITE 123 /* registers per function-16 request (protocol limit) */
#define HAL_MB_MAX_READ 125  /* registers per function-3 request (protocol limit) */

/* Modbus exception codes the engine tells apart. */
#define HAL_MB_EXC_ILLEGAL_FUNCTION 1
#define HAL_MB_EXC_ILLEGAL_ADDRESS 2
#define HAL_MB_EXC_ILLEGAL_VALUE 3
#define HAL_MB_EXC_SLAVE_FAILURE 4
#define HAL_MB_EXC_BUSY 6
#define HAL_MB_EXC_GATEWAY_TARGET 11

typedef enum hal_mb_kind { HAL_MB_TCP = 0, HAL_MB_RTU = 1 } hal_mb_kind;

typedef struct hal_mb_addr {
    uint32_t kind;     /* hal_mb_kind */
    char host[64];     /* TCP: host name or dotted address as written */
    int port;          /* TCP: 1..65535 (0 only for a listener: any free port) */
    char device[128];  /* RTU: serial device path */
    int baud;          /* RTU: default 19200 */
    char parity;       /* RTU: 'N', 'E' or 'O' (default 'E', as Modbus specifies) */
    int data_bits;     /* RTU: 7 or 8 (default 8) */
    int stop_bits;     /* RTU: 1 or 2 (default 1) */
} hal_mb_addr;

/* Parse "tcp://HOST:PORT" or "rtu:DEVICE[?baud=B&parity=N|E|O&data=8&stop=1]".
 * Errors: LUX_EINVAL with the reason in d->msg. */
lux_status hal_mb_parse_addr(const char *s, hal_mb_addr *a, lux_diag *d);

/* The address back as text (for messages). */
void hal_mb_format_addr(const hal_mb_addr *a, char *buf, size_t cap);

typedef struct hal_mb hal_mb;

typedef struct hal_mb_ops {
    lux_status (*connect)(hal_mb *m);
    void (*close)(hal_mb *m); /* idempotent */
    /* Function 16: write n (1..HAL_MB_MAX_WRITE) registers from addr on unit. */
    lux_status (*write_regs)(hal_mb *m, int unit, int addr, int n, const uint16_t *src);
    /* Function 3: read n (1..HAL_MB_MAX_READ) registers from addr on unit into dst. */
    lux_status (*read_regs)(hal_mb *m, int unit, int addr, int n, uint16_t *dst);
    void (*destroy)(hal_mb *m); /* frees what open made; idempotent */
} hal_mb_ops;

struct hal_mb {
    const hal_mb_ops *ops;
    void *self;        /* backend state (caller-owned storage) */
    int exception;     /* Modbus exception code of the last failed call, 0 if none */
    char what[160];    /* the last error in words */
};

typedef struct hal_mb_timeouts {
    uint32_t response_ms; /* connect and whole-reply timeout (default 500) */
    uint32_t byte_ms;     /* gap allowed between bytes of a reply (default 100; RTU) */
} hal_mb_timeouts;

/* libmodbus backend state; the context is created by hal_mb_open and kept until destroy. */
typedef struct hal_mb_lm {
    void *ctx;            /* modbus_t */
    hal_mb_addr addr;
    int connected;
    char ip[64];          /* TCP: the host resolved at open (no lookups while pushing) */
} hal_mb_lm;

/* Create a libmodbus link for a (TCP or RTU) with timeouts t (NULL: defaults), state in
 * *st. Resolves a TCP host name here, once. Errors: LUX_EDEVICE (with d->msg). */
lux_status hal_mb_open(hal_mb *m, hal_mb_lm *st, const hal_mb_addr *a, const hal_mb_timeouts *t,
                       lux_diag *d);

/* Fault injection around another link. Calls (connect, write, read) are numbered from 0
 * in the order made; the ones selected fail with fail_status / fail_exception instead of
 * reaching the inner link (a failed write or read also closes the inner link, as a real
 * broken connection would be). */
typedef struct hal_mb_fault {
    hal_mb *inner;
    long calls;            /* calls seen so far */
    long fail_from;        /* first call index to fail, -1: never */
    long fail_n;           /* how many calls to fail from fail_from (0: all later ones) */
    unsigned ops_mask;     /* which calls count: HAL_MB_FAULT_CONNECT | _WRITE | _READ */
    lux_status fail_status;/* LUX_EDEVICE or LUX_ETIMEOUT */
    int fail_exception;    /* exception code to report (0: a connection-level failure) */
    long injected;         /* failures injected so far */
} hal_mb_fault;

#define HAL_MB_FAULT_CONNECT 1u
#define HAL_MB_FAULT_WRITE 2u
#define HAL_MB_FAULT_READ 4u

/* Make m a fault-injecting link over inner, with state f (fail nothing until set). */
void hal_mb_fault_wrap(hal_mb *m, hal_mb_fault *f, hal_mb *inner);

/* Short forms. */
static inline lux_status hal_mb_connect(hal_mb *m) { return m->ops->connect(m); }
static inline void hal_mb_close(hal_mb *m) { m->ops->close(m); }
static inline lux_status hal_mb_write(hal_mb *m, int unit, int addr, int n, const uint16_t *v)
{
    return m->ops->write_regs(m, unit, addr, n, v);
}
static inline lux_status hal_mb_read(hal_mb *m, int unit, int addr, int n, uint16_t *v)
{
    return m->ops->read_regs(m, unit, addr, n, v);
}
static inline void hal_mb_destroy(hal_mb *m)
{
    if (m->ops != NULL)
        m->ops->destroy(m);
}

#endif
