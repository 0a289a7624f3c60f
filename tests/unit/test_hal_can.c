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

/* one case: the queue takes `room` frames, then 2 after each again() call */
typedef struct {
    const char *what;
    size_t room;
    size_t n;    /* frames in the burst */
    size_t sent; /* expected: frames sent, return value, retries, again() calls */
    int err;
    int rc;
    unsigned again_max; /* again() says yes this many times */
    unsigned retries, again_calls;
    bool use_again; /* false: again NULL, one attempt */
} send_case_t;

static const send_case_t cases[] = {
    {.what = "full queue waited out: 1 + 2 + 2 + 2",
     .room = 1,
     .err = -ENOBUFS,
     .again_max = 100,
     .use_again = true,
     .n = 7,
     .rc = 0,
     .sent = 7,
     .retries = 3,
     .again_calls = 3},
    {.what = "-EAGAIN is a full queue too",
     .room = 0,
     .err = -EAGAIN,
     .again_max = 100,
     .use_again = true,
     .n = 3,
     .rc = 0,
     .sent = 3,
     .retries = 2,
     .again_calls = 2},
    {.what = "again says stop: the last error, what was sent",
     .room = 1,
     .err = -ENOBUFS,
     .again_max = 1,
     .use_again = true,
     .n = 7,
     .rc = -ENOBUFS,
     .sent = 3,
     .retries = 1,
     .again_calls = 2},
    {.what = "again NULL: one attempt",
     .room = 2,
     .err = -ENOBUFS,
     .again_max = 100,
     .use_again = false,
     .n = 7,
     .rc = -ENOBUFS,
     .sent = 2,
     .retries = 0,
     .again_calls = 0},
    {.what = "not a full queue (a link down): never again",
     .room = 1,
     .err = -ENETDOWN,
     .again_max = 100,
     .use_again = true,
     .n = 3,
     .rc = -ENETDOWN,
     .sent = 1,
     .retries = 0,
     .again_calls = 0},
    {.what = "nothing to send: nothing done",
     .room = 0,
     .err = -ENOBUFS,
     .again_max = 100,
     .use_again = true,
     .n = 0,
     .rc = 0,
     .sent = 0,
     .retries = 0,
     .again_calls = 0},
};

/* every case: its result, and the frames on the bus each once, in the burst's order */
static void test_send_all(void **s)
{
    (void)s;
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const send_case_t *t = &cases[k];
        print_message("%s\n", t->what);
        memset(&B, 0, sizeof B);
        B.room = t->room;
        B.err = t->err;
        B.again_max = t->again_max;
        hal_can_t c;
        memset(&c, 0, sizeof c);
        c.ops = &fake_ops;
        c.fd = -1;
        vp_can_frame_t f[8];
        burst(f, 8);
        size_t sent = 99;
        unsigned retries = 99;
        assert_int_equal(
            hal_can_send_all(&c, f, t->n, t->use_again ? again : NULL, NULL, &sent, &retries),
            t->rc);
        assert_int_equal(sent, t->sent);
        assert_int_equal(retries, t->retries);
        assert_int_equal(B.again_calls, t->again_calls);
        assert_int_equal(B.n_out, t->sent);
        for (size_t i = 0; i < B.n_out; i++) {
            assert_int_equal(B.out[i].id, 0x100u + i);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_send_all),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
