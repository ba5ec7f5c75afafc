/* The clocks behind core/clock_ops.h: the monotonic clock (never steps with
 * wall-clock changes, so fades keep a steady tick) and a virtual clock for tests, whose
 * sleep simply advances its time. Times are nanoseconds from an arbitrary origin. */
#ifndef LUX_HAL_CLOCK_H
#define LUX_HAL_CLOCK_H

#include "../core/clock_ops.h"

/* CLOCK_MONOTONIC with absolute clock_nanosleep. */
hal_clock hal_clock_monotonic(void);

/* A virtual clock over *t_ns: now returns *t_ns, sleep_until sets it (never backwards). */
hal_clock hal_clock_virtual(int64_t *t_ns);

#endif
