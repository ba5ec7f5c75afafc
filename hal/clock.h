/* Time for the runtime, behind a small ops table: the monotonic clock (never steps with
 * wall-clock changes, so fades keep a steady tick) and a virtual clock for tests, whose
 * sleep simply advances its time. Times are nanoseconds from an arbitrary origin. */
#ifndef LUX_HAL_CLOCK_H
#define LUX_HAL_CLOCK_H

#include <stdint.h>

typedef struct hal_clock_ops {
    int64_t (*now_ns)(void *self);
    /* Sleep until now_ns() >= t. Returns 0 when reached, -1 when a signal interrupted the
     * sleep early (the caller checks its stop flag and calls again if it wants). */
    int (*sleep_until_ns)(void *self, int64_t t);
} hal_clock_ops;

typedef struct hal_clock {
    const hal_clock_ops *ops;
    void *self;
} hal_clock;

/* CLOCK_MONOTONIC with absolute clock_nanosleep. */
hal_clock hal_clock_monotonic(void);

/* A virtual clock over *t_ns: now returns *t_ns, sleep_until sets it (never backwards). */
hal_clock hal_clock_virtual(int64_t *t_ns);

static inline int64_t hal_clock_now(const hal_clock *c) { return c->ops->now_ns(c->self); }
static inline int hal_clock_sleep_until(const hal_clock *c, int64_t t)
{
    return c->ops->sleep_until_ns(c->self, t);
}

/* Sleep for ms milliseconds on c (interruptible as sleep_until_ns). */
int hal_clock_sleep_ms(const hal_clock *c, uint32_t ms);

#endif
