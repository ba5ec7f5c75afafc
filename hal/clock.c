/* Clocks: see clock.h. */
#include "clock.h"

#include <errno.h>
#include <time.h>

static int64_t mono_now(void *self)
{
    (void)self;
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + (int64_t)ts.tv_nsec;
}

static int mono_sleep_until(void *self, int64_t t)
{
    (void)self;
    if (t <= 0)
        return 0;
    struct timespec ts = {.tv_sec = (time_t)(t / 1000000000), .tv_nsec = (long)(t % 1000000000)};
    int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    return rc == 0 ? 0 : -1; /* EINTR: a signal arrived (Ctrl-C) */
}

static const hal_clock_ops mono_ops = {mono_now, mono_sleep_until};

hal_clock hal_clock_monotonic(void)
{
    hal_clock c = {&mono_ops, NULL};
    return c;
}

static int64_t virt_now(void *self) { return *(int64_t *)self; }

static int virt_sleep_until(void *self, int64_t t)
{
    int64_t *now = self;
    if (t > *now)
        *now = t;
    return 0;
}

static const hal_clock_ops virt_ops = {virt_now, virt_sleep_until};

hal_clock hal_clock_virtual(int64_t *t_ns)
{
    hal_clock c = {&virt_ops, t_ns};
    return c;
}
