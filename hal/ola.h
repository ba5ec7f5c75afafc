/* The OLA backend of the DMX link (hal/dmx.h): olad's C++ client library (libola) behind a
 * C interface, in hal/ola.cc. hal_ola_open creates the client's event loop and keeps it
 * (OLA allocates internally: it is made at start-up, like a libmodbus context); connect
 * opens the TCP connection to olad's RPC port; every call waits for olad's answer for at
 * most timeout_ms. */
#ifndef LUX_HAL_OLA_H
#define LUX_HAL_OLA_H

#include <stdint.h>

#include "dmx.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Make x an OLA link to a (host, port), answers awaited for at most timeout_ms.
 * Errors: LUX_EDEVICE (no memory for the client, or host is not an IPv4 address). */
lux_status hal_ola_open(hal_dmx *x, const hal_dmx_addr *a, uint32_t timeout_ms, lux_diag *d);

#ifdef __cplusplus
}
#endif

#endif
