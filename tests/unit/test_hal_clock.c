/* hal/linux clock_posix: monotonic time, absolute sleeps. */
#include "hal/clock.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

static void test_monotonic(void **state)
{
    (void)state;
    uint64_t prev = hal_clock_now_ns();
    assert_true(prev > 0);
    for (int i = 0; i < 100000; i++) {
        uint64_t t = hal_clock_now_ns();
        assert_true(t >= prev);
        prev = t;
    }
}

static void test_sleep_until_future(void **state)
{
    (void)state;
    uint64_t t0 = hal_clock_now_ns();
    uint64_t deadline = t0 + 5000000u; /* 5 ms */
    assert_int_equal(hal_clock_sleep_until_ns(deadline), 0);
    uint64_t t1 = hal_clock_now_ns();
    assert_true(t1 >= deadline);
    assert_true(t1 - t0 < 1000000000u); /* not absurdly late */
}

static void test_sleep_until_past_reports_lateness(void **state)
{
    (void)state;
    uint64_t now = hal_clock_now_ns();
    int64_t late = hal_clock_sleep_until_ns(now - 2000000u); /* 2 ms ago */
    assert_true(late >= 2000000);
    assert_true(late < 1000000000);
    uint64_t after = hal_clock_now_ns();
    assert_true(after - now < 500000000u); /* returned at once */
    assert_true(hal_clock_sleep_until_ns(0) > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_monotonic),
        cmocka_unit_test(test_sleep_until_future),
        cmocka_unit_test(test_sleep_until_past_reports_lateness),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
