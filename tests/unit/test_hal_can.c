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

/* one case: the queue takes `room` frames, then `room_again` after each again() call */
typedef struct {
    const char *what;
    size_t room;
    int err;
    unsigned again_max; /* again() says yes this many times */
    bool use_again;     /* false: again NULL, one attempt */
    size_t n;           /* frames in the burst */
    int rc;             /* expected: return value, frames sent, retries, again() calls */
    size_t sent;
    unsigned retries, again_calls;
} send_case_t;

static const send_case_t cases[] = {
    {"full queue waited out: 1 + 2 + 2 + 2", 1, -ENOBUFS, 100, true, 7, 0, 7, 3, 3},
    {"-EAGAIN is a full queue too", 0, -EAGAIN, 100, true, 3, 0, 3, 2, 2},
    {"again says stop: the last error, what was sent", 1, -ENOBUFS, 1, true, 7, -ENOBUFS, 3, 1, 2},
    {"again NULL: one attempt", 2, -ENOBUFS, 100, false, 7, -ENOBUFS, 2, 0, 0},
    {"not a full queue (a link down): never again", 1, -ENETDOWN, 100, true, 3, -ENETDOWN, 1, 0, 0},
    {"nothing to send: nothing done", 0, -ENOBUFS, 100, true, 0, 0, 0, 0, 0},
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
