/* CAN flight recorder: keeps the newest `cap` frames in order, counts what it overwrote. */
#include "hal/canring.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

static vp_can_frame_t frame(uint32_t id)
{
    vp_can_frame_t f = {0};
    f.id = id;
    f.dlc = 1;
    f.data[0] = (uint8_t)id;
    return f;
}

static void test_bad_init(void **s)
{
    (void)s;
    hal_canring_t r;
    hal_canring_rec_t buf[1];
    assert_int_equal(hal_canring_init(&r, NULL, 4), -1);
    assert_int_equal(hal_canring_init(&r, buf, 0), -1);
    assert_int_equal(hal_canring_init(NULL, buf, 1), -1);
}

static void test_fill_and_wrap(void **s)
{
    (void)s;
    hal_canring_t r;
    hal_canring_rec_t buf[4];
    assert_int_equal(hal_canring_init(&r, buf, 4), 0);
    assert_int_equal(hal_canring_count(&r), 0);
    assert_null(hal_canring_at(&r, 0));
    for (uint32_t i = 0; i < 3; i++) {
        vp_can_frame_t f = frame(0x100 + i);
        hal_canring_push(&r, 1000ull * i, &f);
    }
    assert_int_equal(hal_canring_count(&r), 3);
    assert_int_equal(hal_canring_lost(&r), 0);
    for (size_t i = 0; i < 3; i++) {
        assert_int_equal(hal_canring_at(&r, i)->f.id, 0x100 + i);
        assert_int_equal(hal_canring_at(&r, i)->t_us, 1000u * i);
    }
    assert_null(hal_canring_at(&r, 3));
    /* 10 frames into 4 slots: the newest 4 (6..9), oldest first, 6 lost */
    for (uint32_t i = 3; i < 10; i++) {
        vp_can_frame_t f = frame(0x100 + i);
        hal_canring_push(&r, 1000ull * i, &f);
    }
    assert_int_equal(hal_canring_count(&r), 4);
    assert_int_equal(hal_canring_lost(&r), 6);
    for (size_t i = 0; i < 4; i++) {
        const hal_canring_rec_t *x = hal_canring_at(&r, i);
        assert_non_null(x);
        assert_int_equal(x->f.id, 0x106 + i);
        assert_int_equal(x->f.data[0], (uint8_t)(0x106 + i));
        assert_int_equal(x->t_us, 1000u * (6 + i));
    }
    assert_null(hal_canring_at(&r, 4));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_init),
        cmocka_unit_test(test_fill_and_wrap),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
