/* HAL seam: time. The pure libraries never read a clock; programs inject it. */
#ifndef HAL_CLOCK_H
#define HAL_CLOCK_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* monotonic time in nanoseconds (CLOCK_MONOTONIC on Linux) */
uint64_t hal_clock_now_ns(void);
/* sleeps until the absolute monotonic deadline; returns 0, or the lateness in ns
 * if the deadline had already passed when called */
int64_t hal_clock_sleep_until_ns(uint64_t deadline_ns);
/* the same in the injected-clock form of the runners (vp/prun.h: ctx unused) */
uint64_t hal_clock_now_ctx(void *ctx);
int64_t hal_clock_sleep_until_ctx(void *ctx, uint64_t deadline_ns);

#ifdef __cplusplus
}
#endif
#endif
