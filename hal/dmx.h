/* The DMX link's addresses and backend, behind the ops table core/dmx_ops.h declares
 * (connect, has an output port, send one universe, close). The backend is
 * the Open Lighting Architecture (hal/ola.h: olad's client library, which gives E1.31,
 * Art-Net and the USB-DMX interfaces olad drives). A link is created at start-up; connect
 * and close may be repeated. Library code: never prints. Errors: LUX_EDEVICE (olad not
 * reachable, connection lost, a refused send), LUX_ETIMEOUT (olad did not answer in time);
 * x->what says what failed in words. */
#ifndef LUX_HAL_DMX_H
#define LUX_HAL_DMX_H

#include <stddef.h>
#include <stdint.h>

#include "../core/dmx_ops.h"
#include "../core/limits.h"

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

#endif
