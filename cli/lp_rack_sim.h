/* A simulated dimmer rack: a Modbus slave on libmodbus (TCP, or RTU on a serial device)
 * holding registers for one or more unit ids. It serves TCP clients one after another,
 * reports every register change through a log callback ("unit U reg R: OLD -> NEW"), and
 * can misbehave on purpose for tests: drop the connection instead of answering request N,
 * answer slowly, answer an exception for a register range, refuse the first K
 * connections, or go away for a while like a rebooting rack (registers cleared).
 * Requests are counted from 1 over the whole run. Library code: never prints. */
#ifndef LUX_CLI_RACK_SIM_H
#define LUX_CLI_RACK_SIM_H

#include <signal.h>
#include <stdint.h>

#include "../core/status.h"
#include "../hal/mb.h"
#include "../core/limits.h"

typedef struct rack_faults {
    long drop_after;    /* close the connection instead of answering request N, once (0: off) */
    long delay_ms;      /* delay replies by this many milliseconds */
    long delay_first;   /* ... only the first N requests (0: every request) */
    int exc_code;       /* exception to answer for requests touching [exc_lo, exc_hi] (0: off) */
    uint32_t exc_lo, exc_hi;
    long exc_times;     /* ... only that many times (0: always) */
    long refuse;        /* accept and at once close the first K connections */
    long reboot_after;  /* after request N (unanswered) go away: close, clear registers ... */
    long down_ms;       /* ... for this long, then listen again */
} rack_faults;

typedef void (*rack_log_fn)(void *user, const char *line);

typedef struct rack_config {
    hal_mb_addr addr;   /* TCP host and port (port 0: any free one), or an RTU device */
    uint32_t nregs;     /* holding registers per unit, 1..65536 (0: 512) */
    uint32_t units[RACK_MAX_UNITS]; /* unit ids served (RTU: the first only) */
    uint32_t nunits;    /* 0: unit 1 */
    long max_clients;   /* return after serving this many clients (0: no limit) */
    long idle_exit_ms;  /* return after this long with no client (0: never) */
    rack_faults f;
    rack_log_fn log;    /* may be NULL */
    void *log_user;
} rack_config;

typedef struct rack {
    rack_config c;
    void *ctx;                       /* modbus_t */
    void *map[RACK_MAX_UNITS];       /* modbus_mapping_t per unit */
    int listen_fd, client_fd;
    int port;                        /* TCP: the port actually bound */
    long requests, clients, connections;
    int dropped, exc_used;
} rack;

/* Create the registers (all 0) and bind/listen (TCP) or open the device (RTU). After a
 * successful return the rack is reachable. Errors: LUX_EDEVICE (bind, open), LUX_EINVAL. */
lux_status rack_open(rack *r, const rack_config *c, lux_diag *d);

/* Serve until *stop is set (checked at least every 100 ms), max_clients were served or
 * idle_exit_ms passed without a client. Returns LUX_OK, or LUX_EDEVICE when listening
 * again after a simulated reboot failed. */
lux_status rack_serve(rack *r, volatile sig_atomic_t *stop);

/* Register reg of unit (0 when not served) — for messages; tests read over Modbus. */
uint16_t rack_get(const rack *r, uint32_t unit, uint32_t reg);

/* Close everything rack_open made; idempotent. */
void rack_close(rack *r);

#endif
