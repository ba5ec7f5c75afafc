/* The DMX link as core sees it (declared here, implemented in hal/: olad's client
 * library, hal/ola.h): a const ops table like the Modbus one (core/mb_ops.h): connect, ask
 * whether a universe has an output port, send one whole universe (512 slots), close.
 * Errors: LUX_EDEVICE (olad not reachable, connection lost, a refused send),
 * LUX_ETIMEOUT (olad did not answer in time); x->what says what failed in words. */
#ifndef LUX_CORE_DMX_OPS_H
#define LUX_CORE_DMX_OPS_H

#include <stdint.h>

#include "status.h"

#define HAL_DMX_SLOTS 512         /* slots per universe (DMX512) */

typedef struct hal_dmx hal_dmx;

typedef struct hal_dmx_ops {
    lux_status (*connect)(hal_dmx *x);
    void (*close)(hal_dmx *x); /* idempotent */
    /* *yes = 1 when universe u exists in olad with at least one output port patched. */
    lux_status (*has_output)(hal_dmx *x, uint32_t u, int *yes);
    /* Send slots[0..HAL_DMX_SLOTS) to universe u; returns once olad acknowledged it. */
    lux_status (*send)(hal_dmx *x, uint32_t u, const uint8_t *slots);
    /* The universe's current slots as olad holds them (shorter data: zeros after it). */
    lux_status (*read)(hal_dmx *x, uint32_t u, uint8_t *slots);
    void (*destroy)(hal_dmx *x); /* frees what open made; idempotent */
} hal_dmx_ops;

struct hal_dmx {
    const hal_dmx_ops *ops;
    void *self;       /* backend state */
    char what[160];   /* the last error in words */
};

static inline lux_status hal_dmx_connect(hal_dmx *x) { return x->ops->connect(x); }
static inline void hal_dmx_close(hal_dmx *x) { x->ops->close(x); }
static inline lux_status hal_dmx_has_output(hal_dmx *x, uint32_t u, int *yes)
{
    return x->ops->has_output(x, u, yes);
}
static inline lux_status hal_dmx_send(hal_dmx *x, uint32_t u, const uint8_t *slots)
{
    return x->ops->send(x, u, slots);
}
static inline lux_status hal_dmx_read(hal_dmx *x, uint32_t u, uint8_t *slots)
{
    return x->ops->read(x, u, slots);
}
static inline void hal_dmx_destroy(hal_dmx *x)
{
    if (x->ops != NULL)
        x->ops->destroy(x);
}


#endif
