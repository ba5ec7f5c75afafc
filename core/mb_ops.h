/* The Modbus link as core sees it (the interface the push engine drives, declared here,
 * implemented in hal/mb.c: libmodbus TCP and RTU, and a fault-injecting wrapper): a const
 * ops table (connect, write holding registers with function 16, read them with function 3,
 * close) over a backend. Errors: LUX_ETIMEOUT when the peer did not answer in time,
 * LUX_EDEVICE otherwise; when the peer answered with a Modbus exception, m->exception
 * holds its code (else 0). m->what says what failed in words. */
#ifndef LUX_CORE_MB_OPS_H
#define LUX_CORE_MB_OPS_H

#include <stdint.h>

#include "status.h"

#define HAL_MB_MAX_WRITE 123 /* registers per function-16 request (protocol limit) */
#define HAL_MB_MAX_READ 125  /* registers per function-3 request (protocol limit) */

/* Modbus exception codes the engine tells apart. */
#define HAL_MB_EXC_ILLEGAL_FUNCTION 1
#define HAL_MB_EXC_ILLEGAL_ADDRESS 2
#define HAL_MB_EXC_ILLEGAL_VALUE 3
#define HAL_MB_EXC_SLAVE_FAILURE 4
#define HAL_MB_EXC_BUSY 6
#define HAL_MB_EXC_GATEWAY_TARGET 11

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
