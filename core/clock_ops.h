/* Time as core sees it: a small ops table (now, sleep until) that hal/clock.c fills in
 * with the monotonic clock (never steps with wall-clock changes, so fades keep a steady
 * tick) and a virtual clock for tests, whose sleep simply advances its time. Times are
 * nanoseconds from an arbitrary origin. */
#ifndef LUX_CORE_CLOCK_OPS_H
#define LUX_CORE_CLOCK_OPS_H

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

static inline int64_t hal_clock_now(const hal_clock *c) { return c->ops->now_ns(c->self); }
static inline int hal_clock_sleep_until(const hal_clock *c, int64_t t)
{
    return c->ops->sleep_until_ns(c->self, t);
}

/* Sleep for ms milliseconds on c (interruptible as sleep_until_ns). */
static inline int hal_clock_sleep_ms(const hal_clock *c, uint32_t ms)
{
    return hal_clock_sleep_until(c, hal_clock_now(c) + (int64_t)ms * 1000000);
}

#endif
