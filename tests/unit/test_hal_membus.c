/* hal/mem: in-memory CAN bus. */
#include "hal/membus.h"

#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fx_frame.h"

static hal_membus_t bus; /* ~25 KiB: not on the stack */

#define frame fx_frame

static void test_open_name_fd_state(void **state)
{
    (void)state;
    hal_membus_init(&bus, "vcan0");
    hal_can_t a;
    assert_int_equal(hal_membus_open(&bus, &a), 0);
    assert_string_equal(a.name, "vcan0");
    assert_int_equal(a.fd, -1);
    assert_int_equal(hal_can_state(&a), HAL_CAN_STATE_VIRTUAL);
    assert_string_equal(hal_can_state_str(HAL_CAN_STATE_VIRTUAL), "virtual");
    hal_can_close(&a);
    assert_null(a.ops);
}

static void test_order_and_not_sender(void **state)
{
    (void)state;
    hal_membus_init(&bus, "vcan0");
    hal_can_t a, b;
    assert_int_equal(hal_membus_open(&bus, &a), 0);
    assert_int_equal(hal_membus_open(&bus, &b), 0);
    for (uint8_t i = 0; i < 10; i++) {
        vp_can_frame_t f = frame(0x100u + i, (uint8_t)(i % 9), i);
        assert_int_equal(hal_can_send(&a, &f), 0);
    }
    vp_can_frame_t r;
    for (uint8_t i = 0; i < 10; i++) {
        assert_int_equal(hal_can_recv(&b, &r, 0), 1);
        vp_can_frame_t want = frame(0x100u + i, (uint8_t)(i % 9), i);
        assert_memory_equal(&r, &want, sizeof r);
    }
    assert_int_equal(hal_can_recv(&b, &r, 0), HAL_RECV_NONE);
    assert_int_equal(hal_can_recv(&b, &r, -1), HAL_RECV_NONE);   /* never blocks */
    assert_int_equal(hal_can_recv(&a, &r, 1000), HAL_RECV_NONE); /* sender gets nothing */
    assert_int_equal(a.cnt.tx_frames, 10);
    assert_int_equal(b.cnt.rx_frames, 10);
    assert_int_equal(a.cnt.rx_frames, 0);
    hal_can_close(&a);
    hal_can_close(&b);
}

static void test_broadcast(void **state)
{
    (void)state;
    hal_membus_init(&bus, "bus");
    hal_can_t p[HAL_MEMBUS_PORTS];
    for (int i = 0; i < HAL_MEMBUS_PORTS; i++) {
        assert_int_equal(hal_membus_open(&bus, &p[i]), 0);
    }
    hal_can_t extra;
    assert_int_equal(hal_membus_open(&bus, &extra), -ENOSPC);
    vp_can_frame_t f = frame(0x181, 8, 0xA0), r;
    assert_int_equal(hal_can_send(&p[3], &f), 0);
    for (int i = 0; i < HAL_MEMBUS_PORTS; i++) {
        if (i == 3) {
            assert_int_equal(hal_can_recv(&p[i], &r, 0), 0);
            continue;
        }
        assert_int_equal(hal_can_recv(&p[i], &r, 0), 1);
        assert_memory_equal(&r, &f, sizeof r);
        assert_int_equal(hal_can_recv(&p[i], &r, 0), 0);
    }
    for (int i = 0; i < HAL_MEMBUS_PORTS; i++) {
        hal_can_close(&p[i]);
    }
}

static void test_filters(void **state)
{
    (void)state;
    hal_membus_init(&bus, "vcan0");
    hal_can_t a, b, c;
    assert_int_equal(hal_membus_open(&bus, &a), 0);
    assert_int_equal(hal_membus_open(&bus, &b), 0);
    assert_int_equal(hal_membus_open(&bus, &c), 0);
    const hal_can_filter_t flt[] = {{0x181, 0x7FF}, {0x700, 0x780}}; /* ENC, heartbeats */
    assert_int_equal(hal_can_set_filters(&b, flt, 2), 0);
    const uint32_t ids[] = {0x080, 0x181, 0x182, 0x701, 0x77F, 0x781, 0x281};
    for (size_t i = 0; i < sizeof ids / sizeof ids[0]; i++) {
        vp_can_frame_t f = frame(ids[i], 1, 0);
        assert_int_equal(hal_can_send(&a, &f), 0);
    }
    vp_can_frame_t r;
    const uint32_t want[] = {0x181, 0x701, 0x77F};
    for (size_t i = 0; i < 3; i++) {
        assert_int_equal(hal_can_recv(&b, &r, 0), 1);
        assert_int_equal(r.id, want[i]);
    }
    assert_int_equal(hal_can_recv(&b, &r, 0), 0);
    /* no filter on c: everything */
    for (size_t i = 0; i < sizeof ids / sizeof ids[0]; i++) {
        assert_int_equal(hal_can_recv(&c, &r, 0), 1);
        assert_int_equal(r.id, ids[i]);
    }
    /* n == 0 resets to accept-all; too many filters refused */
    assert_int_equal(hal_can_set_filters(&b, NULL, 0), 0);
    hal_can_filter_t many[HAL_MEMBUS_FILTERS + 1];
    memset(many, 0, sizeof many);
    assert_int_equal(hal_can_set_filters(&b, many, HAL_MEMBUS_FILTERS + 1), -EINVAL);
    vp_can_frame_t f = frame(0x123, 0, 0);
    assert_int_equal(hal_can_send(&a, &f), 0);
    assert_int_equal(hal_can_recv(&b, &r, 0), 1);
    assert_int_equal(r.id, 0x123);
    hal_can_close(&a);
    hal_can_close(&b);
    hal_can_close(&c);
}

static void test_overflow_counted(void **state)
{
    (void)state;
    hal_membus_init(&bus, "vcan0");
    hal_can_t a, b;
    assert_int_equal(hal_membus_open(&bus, &a), 0);
    assert_int_equal(hal_membus_open(&bus, &b), 0);
    const unsigned extra = 17;
    for (unsigned i = 0; i < HAL_MEMBUS_QUEUE + extra; i++) {
        vp_can_frame_t f = frame(0x100u + (i & 0xFFu), 2, (uint8_t)i);
        assert_int_equal(hal_can_send(&a, &f), 0);
    }
    assert_int_equal(a.cnt.tx_frames, HAL_MEMBUS_QUEUE + extra);
    assert_int_equal(b.cnt.rx_dropped, extra);
    vp_can_frame_t r;
    unsigned n = 0;
    while (hal_can_recv(&b, &r, 0) == 1) {
        assert_int_equal(r.data[0], (uint8_t)n); /* the oldest are kept */
        n++;
    }
    assert_int_equal(n, HAL_MEMBUS_QUEUE);
    /* queue wraps correctly after draining */
    for (unsigned i = 0; i < 3; i++) {
        vp_can_frame_t f = frame(0x200u + i, 1, 0);
        assert_int_equal(hal_can_send(&a, &f), 0);
    }
    for (unsigned i = 0; i < 3; i++) {
        assert_int_equal(hal_can_recv(&b, &r, 0), 1);
        assert_int_equal(r.id, 0x200u + i);
    }
    assert_int_equal(b.cnt.rx_dropped, extra);
    hal_can_close(&a);
    hal_can_close(&b);
}

static void test_closed_port(void **state)
{
    (void)state;
    hal_membus_init(&bus, "vcan0");
    hal_can_t a, b, c;
    assert_int_equal(hal_membus_open(&bus, &a), 0);
    assert_int_equal(hal_membus_open(&bus, &b), 0);
    vp_can_frame_t f = frame(0x181, 8, 1), r;
    assert_int_equal(hal_can_send(&a, &f), 0);
    hal_can_close(&b);
    /* a frame on the bus with the port closed is not queued for it */
    assert_int_equal(hal_can_send(&a, &f), 0);
    /* the slot is reused, with an empty queue and no filters */
    assert_int_equal(hal_membus_open(&bus, &c), 0);
    assert_int_equal(hal_can_recv(&c, &r, 0), 0);
    assert_int_equal(hal_can_send(&a, &f), 0);
    assert_int_equal(hal_can_recv(&c, &r, 0), 1);
    assert_int_equal(c.cnt.rx_dropped, 0);
    hal_can_close(&c);
    /* a sender alone on the bus still succeeds */
    assert_int_equal(hal_can_send(&a, &f), 0);
    hal_can_close(&a);
}

static void test_invalid_frames(void **state)
{
    (void)state;
    hal_membus_init(&bus, "vcan0");
    hal_can_t a, b;
    assert_int_equal(hal_membus_open(&bus, &a), 0);
    assert_int_equal(hal_membus_open(&bus, &b), 0);
    vp_can_frame_t f = frame(0x181, 9, 0);
    assert_int_equal(hal_can_send(&a, &f), -EINVAL);
    f = frame(0x800, 1, 0);
    assert_int_equal(hal_can_send(&a, &f), -EINVAL);
    assert_non_null(strstr(a.err, "11 bits"));
    f = frame(0x12345678, 8, 0);
    f.flags = VP_CAN_F_EXT;
    assert_int_equal(hal_can_send(&a, &f), 0);
    f = frame(0x1, 0, 0);
    f.flags = VP_CAN_F_ERR;
    assert_int_equal(hal_can_send(&a, &f), -EINVAL);
    assert_int_equal(a.cnt.tx_errors, 3);
    assert_int_equal(a.cnt.tx_frames, 1);
    /* bytes past dlc are not carried (like a can_frame from the kernel) */
    f = frame(0x181, 2, 7);
    f.data[5] = 0xEE;
    vp_can_frame_t r;
    assert_int_equal(hal_can_recv(&b, &r, 0), 1); /* the extended one */
    assert_int_equal(r.flags, VP_CAN_F_EXT);
    assert_int_equal(hal_can_send(&a, &f), 0);
    assert_int_equal(hal_can_recv(&b, &r, 0), 1);
    assert_int_equal(r.data[5], 0);
    hal_can_close(&a);
    hal_can_close(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_open_name_fd_state), cmocka_unit_test(test_order_and_not_sender),
        cmocka_unit_test(test_broadcast),          cmocka_unit_test(test_filters),
        cmocka_unit_test(test_overflow_counted),   cmocka_unit_test(test_closed_port),
        cmocka_unit_test(test_invalid_frames),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
