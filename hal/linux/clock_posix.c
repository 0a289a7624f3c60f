/* hal/clock.h on POSIX: CLOCK_MONOTONIC, absolute sleeps. */
#define _POSIX_C_SOURCE 200809L

#include "hal/clock.h"

#include <errno.h>
#include <time.h>

uint64_t hal_clock_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

int64_t hal_clock_sleep_until_ns(uint64_t deadline_ns)
{
    uint64_t now = hal_clock_now_ns();
    if (now >= deadline_ns) {
        return (int64_t)(now - deadline_ns);
    }
    struct timespec ts = {.tv_sec = (time_t)(deadline_ns / 1000000000u),
                          .tv_nsec = (long)(deadline_ns % 1000000000u)};
    int rc;
    do {
        rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    } while (rc == EINTR);
    return 0;
}

uint64_t hal_clock_now_ctx(void *ctx)
{
    (void)ctx;
    return hal_clock_now_ns();
}

int64_t hal_clock_sleep_until_ctx(void *ctx, uint64_t deadline_ns)
{
    (void)ctx;
    return hal_clock_sleep_until_ns(deadline_ns);
}
