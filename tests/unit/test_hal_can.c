/* hal/common: hal_can_send_all, the burst sent whole through a full transmit queue. */
#include "hal/can.h"

#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

/* a backend whose queue takes `room` frames per call, then says ENOBUFS (or `err`) */
static struct {
    vp_can_frame_t out[32];
    size_t n_out;
    size_t room;
    int err;
    unsigned again_calls, again_max;
} B;

static int fake_send(hal_can_t *c, const vp_can_frame_t *f)
{
    if (B.room == 0) {
        return B.err;
    }
    B.room--;
    B.out[B.n_out++] = *f;
    c->cnt.tx_frames++;
    return 0;
}

static int fake_recv(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us)
{
    (void)c;
    (void)f;
    (void)timeout_us;
    return HAL_RECV_NONE;
}

static const struct hal_can_ops fake_ops = {fake_send, NULL, fake_recv, NULL, NULL, NULL};

static bool again(void *ctx)
{
    (void)ctx;
    B.again_calls++;
    B.room = 2; /* the queue drained a little meanwhile */
    return B.again_calls <= B.again_max;
}

static void burst(vp_can_frame_t *f, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        memset(&f[i], 0, sizeof f[i]);
        f[i].id = 0x100u + (uint32_t)i;
        f[i].dlc = 1;
        f[i].data[0] = (uint8_t)i;
    }
}

static void setup(hal_can_t *c, size_t room, int err, unsigned again_max)
{
    memset(&B, 0, sizeof B);
    B.room = room;
    B.err = err;
    B.again_max = again_max;
    memset(c, 0, sizeof *c);
    c->ops = &fake_ops;
    c->fd = -1;
}

/* a full queue waited out: every frame once, in order, after the attempts it took */
static void test_all_in_order(void **s)
{
    (void)s;
    hal_can_t c;
    vp_can_frame_t f[7];
    burst(f, 7);
    setup(&c, 1, -ENOBUFS, 100);
    size_t sent = 99;
    unsigned retries = 99;
    assert_int_equal(hal_can_send_all(&c, f, 7, again, NULL, &sent, &retries), 0);
    assert_int_equal(sent, 7);
    assert_int_equal(retries, 3); /* 1 + 2 + 2 + 2 */
    assert_int_equal(B.n_out, 7);
    for (size_t i = 0; i < 7; i++) {
        assert_int_equal(B.out[i].id, 0x100u + i);
    }
    /* -EAGAIN is a full queue too */
    setup(&c, 0, -EAGAIN, 100);
    assert_int_equal(hal_can_send_all(&c, f, 3, again, NULL, &sent, &retries), 0);
    assert_int_equal(sent, 3);
    assert_int_equal(retries, 2);
}

/* again says stop: the last error, what was sent; NULL again: one attempt */
static void test_given_up(void **s)
{
    (void)s;
    hal_can_t c;
    vp_can_frame_t f[7];
    burst(f, 7);
    setup(&c, 1, -ENOBUFS, 1);
    size_t sent = 0;
    unsigned retries = 0;
    assert_int_equal(hal_can_send_all(&c, f, 7, again, NULL, &sent, &retries), -ENOBUFS);
    assert_int_equal(sent, 3);
    assert_int_equal(retries, 1);
    assert_int_equal(B.again_calls, 2);

    setup(&c, 2, -ENOBUFS, 100);
    assert_int_equal(hal_can_send_all(&c, f, 7, NULL, NULL, &sent, NULL), -ENOBUFS);
    assert_int_equal(sent, 2);
    assert_int_equal(B.again_calls, 0);
}

/* an error that is not a full queue (a link down, a bad frame) is never tried again */
static void test_other_error_not_retried(void **s)
{
    (void)s;
    hal_can_t c;
    vp_can_frame_t f[3];
    burst(f, 3);
    setup(&c, 1, -ENETDOWN, 100);
    size_t sent = 0;
    assert_int_equal(hal_can_send_all(&c, f, 3, again, NULL, &sent, NULL), -ENETDOWN);
    assert_int_equal(sent, 1);
    assert_int_equal(B.again_calls, 0);
    /* nothing to send: nothing done */
    setup(&c, 0, -ENOBUFS, 100);
    assert_int_equal(hal_can_send_all(&c, f, 0, again, NULL, &sent, NULL), 0);
    assert_int_equal(sent, 0);
    assert_int_equal(B.again_calls, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_all_in_order),
        cmocka_unit_test(test_given_up),
        cmocka_unit_test(test_other_error_not_retried),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
