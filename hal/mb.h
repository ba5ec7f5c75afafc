/* The Modbus link's backends, behind the ops table core/mb_ops.h declares: libmodbus TCP and RTU (the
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

#include "../core/mb_ops.h"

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
#endif
