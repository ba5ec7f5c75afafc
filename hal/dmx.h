/* The DMX link: a const ops table like the Modbus one (hal/mb.h): connect, ask whether a
 * universe has an output port, send one whole universe (512 slots), close. The backend is
 * the Open Lighting Architecture (hal/ola.h: olad's client library, which gives E1.31,
 * Art-Net and the USB-DMX interfaces olad drives). A link is created at start-up; connect
 * and close may be repeated. Library code: never prints. Errors: LUX_EDEVICE (olad not
 * reachable, connection lost, a refused send), LUX_ETIMEOUT (olad did not answer in time);
 * x->what says what failed in words. */
#ifndef LUX_HAL_DMX_H
#define LUX_HAL_DMX_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

#define HAL_DMX_SLOTS 512         /* slots per universe (DMX512) */
#define HAL_DMX_MAX_UNIVERSES 32  /* universes one output address may list */
#define HAL_OLA_DEFAULT_PORT 9010 /* olad's RPC port */

typedef struct hal_dmx_addr {
    char host[64];                /* "127.0.0.1" for ola:U; ola://HOST:PORT/U as written */
    int port;                     /* olad RPC port, 1..65535 */
    uint32_t nuniverses;
    uint32_t universes[HAL_DMX_MAX_UNIVERSES]; /* 1..2^32-2, as listed, no repeats */
} hal_dmx_addr;

/* Is s a DMX output address (it starts with "ola:")? */
int hal_dmx_is_addr(const char *s);

/* Parse "ola:U[,U...]" (olad on this box, its default RPC port) or
 * "ola://HOST:PORT/U[,U...]". Errors: LUX_EINVAL with the reason in d->msg. */
lux_status hal_dmx_parse_addr(const char *s, hal_dmx_addr *a, lux_diag *d);

/* The address back as text (for messages). */
void hal_dmx_format_addr(const hal_dmx_addr *a, char *buf, size_t cap);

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
