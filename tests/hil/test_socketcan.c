/*
 * hal/linux SocketCAN backend against a real kernel CAN stack: runs where
 * vcan0 exists and is up (tools/vcan-run -i vcan0 -- test_socketcan).
 */
#define _GNU_SOURCE

#include "hal/clock.h"
#include "hal/log.h"
#include "hal/membus.h"
#include "hal/socketcan.h"

#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "fx_frame.h"

#define IF "vcan0"

#define frame fx_frame

static void open_ok(hal_can_t *c, const hal_socketcan_opts_t *o)
{
    char err[160] = "";
    int rc = hal_socketcan_open(c, IF, o, err, sizeof err);
    if (rc != 0) {
        print_error("open %s: %d %s\n", IF, rc, err);
    }
    assert_int_equal(rc, 0);
    assert_true(c->fd >= 0);
    assert_string_equal(c->name, IF);
}

/* drains whatever is queued */
static void drain(hal_can_t *c)
{
    vp_can_frame_t r;
    while (hal_can_recv(c, &r, 0) == 1) {
        ;
    }
}

static void test_both_ways(void **state)
{
    (void)state;
    hal_can_t a, b;
    open_ok(&a, NULL);
    open_ok(&b, NULL);
    vp_can_frame_t r;
    for (uint8_t i = 0; i < 9; i++) {
        vp_can_frame_t f = frame(0x100u + i, i, i);
        assert_int_equal(hal_can_send(&a, &f), 0);
        assert_int_equal(hal_can_recv(&b, &r, 1000000), 1);
        assert_memory_equal(&r, &f, sizeof r);
        vp_can_frame_t g = frame(0x700u + i, 1, (uint8_t)(0x80u + i));
        assert_int_equal(hal_can_send(&b, &g), 0);
        assert_int_equal(hal_can_recv(&a, &r, 1000000), 1);
        assert_memory_equal(&r, &g, sizeof r);
    }
    /* extended and remote frames */
    vp_can_frame_t e = frame(0x1ABCDE12u, 8, 3);
    e.flags = VP_CAN_F_EXT;
    assert_int_equal(hal_can_send(&a, &e), 0);
    assert_int_equal(hal_can_recv(&b, &r, 1000000), 1);
    assert_memory_equal(&r, &e, sizeof r);
    vp_can_frame_t rtr = frame(0x701, 0, 0);
    rtr.flags = VP_CAN_F_RTR;
    assert_int_equal(hal_can_send(&b, &rtr), 0);
    assert_int_equal(hal_can_recv(&a, &r, 1000000), 1);
    assert_memory_equal(&r, &rtr, sizeof r);
    /* no own frames by default */
    assert_int_equal(hal_can_recv(&a, &r, 0), 0);
    assert_int_equal(hal_can_recv(&b, &r, 0), 0);
    assert_int_equal(a.cnt.tx_frames, 10);
    assert_int_equal(a.cnt.rx_frames, 10);
    assert_int_equal(b.cnt.tx_frames, 10);
    assert_int_equal(b.cnt.rx_frames, 10);
    assert_int_equal(a.cnt.tx_errors + a.cnt.rx_dropped + b.cnt.rx_dropped, 0);
    /* invalid frames are refused and counted */
    vp_can_frame_t bad = frame(0x800, 1, 0);
    assert_int_equal(hal_can_send(&a, &bad), -EINVAL);
    assert_int_equal(a.cnt.tx_errors, 1);
    assert_int_equal(hal_can_state(&a), HAL_CAN_STATE_VIRTUAL);
    hal_can_close(&a);
    hal_can_close(&b);
}

static void test_filters(void **state)
{
    (void)state;
    hal_can_t a, b;
    open_ok(&a, NULL);
    open_ok(&b, NULL);
    const hal_can_filter_t flt[] = {{0x181, 0x7FF}, {0x700, 0x780}};
    assert_int_equal(hal_can_set_filters(&b, flt, 2), 0);
    const uint32_t ids[] = {0x080, 0x181, 0x182, 0x701, 0x77F, 0x781, 0x281};
    for (size_t i = 0; i < sizeof ids / sizeof ids[0]; i++) {
        vp_can_frame_t f = frame(ids[i], 2, 0);
        assert_int_equal(hal_can_send(&a, &f), 0);
    }
    const uint32_t want[] = {0x181, 0x701, 0x77F};
    vp_can_frame_t r;
    for (size_t i = 0; i < 3; i++) {
        assert_int_equal(hal_can_recv(&b, &r, 1000000), 1);
        assert_int_equal(r.id, want[i]);
    }
    assert_int_equal(hal_can_recv(&b, &r, 20000), 0);
    /* n == 0: everything again */
    assert_int_equal(hal_can_set_filters(&b, NULL, 0), 0);
    vp_can_frame_t f = frame(0x080, 2, 0);
    assert_int_equal(hal_can_send(&a, &f), 0);
    assert_int_equal(hal_can_recv(&b, &r, 1000000), 1);
    assert_int_equal(r.id, 0x080);
    hal_can_close(&a);
    hal_can_close(&b);
}

static void test_timeout(void **state)
{
    (void)state;
    hal_can_t a;
    open_ok(&a, NULL);
    vp_can_frame_t r;
    uint64_t t0 = hal_clock_now_ns();
    assert_int_equal(hal_can_recv(&a, &r, 0), 0);
    uint64_t t1 = hal_clock_now_ns();
    assert_int_equal(hal_can_recv(&a, &r, 100000), 0); /* 100 ms */
    uint64_t t2 = hal_clock_now_ns();
    print_message("poll: %.3f ms, 100 ms timeout: %.3f ms\n", (double)(t1 - t0) / 1e6,
                  (double)(t2 - t1) / 1e6);
    assert_true(t1 - t0 < 20000000u);
    assert_true(t2 - t1 >= 100000000u);
    assert_true(t2 - t1 < 400000000u); /* UML wake-ups are coarse (ms) */
    hal_can_close(&a);
}

static void test_recv_own(void **state)
{
    (void)state;
    hal_can_t a, own;
    open_ok(&a, NULL);
    hal_socketcan_opts_t o = {.recv_own = true, .error_frames = true};
    open_ok(&own, &o);
    vp_can_frame_t f = frame(0x282, 8, 9), r;
    assert_int_equal(hal_can_send(&own, &f), 0);
    assert_int_equal(hal_can_recv(&own, &r, 1000000), 1);
    assert_memory_equal(&r, &f, sizeof r);
    assert_int_equal(hal_can_recv(&a, &r, 1000000), 1);
    assert_memory_equal(&r, &f, sizeof r);
    assert_int_equal(hal_can_send(&a, &f), 0);
    assert_int_equal(hal_can_recv(&a, &r, 0), 0);
    assert_int_equal(hal_can_recv(&own, &r, 1000000), 1);
    assert_int_equal(own.cnt.rx_frames, 2);
    assert_int_equal(own.cnt.error_frames, 0); /* vcan has no controller */
    hal_can_close(&a);
    hal_can_close(&own);
}

static void test_rx_dropped(void **state)
{
    (void)state;
    hal_can_t a, slow;
    open_ok(&a, NULL);
    hal_socketcan_opts_t o = {.rcvbuf_bytes = 4096};
    open_ok(&slow, &o);
    const unsigned n = 2000;
    for (unsigned i = 0; i < n; i++) {
        vp_can_frame_t f = frame(0x181, 8, (uint8_t)i);
        assert_int_equal(hal_can_send(&a, &f), 0);
    }
    drain(&slow);
    /* the kernel reports drops with the next frame that is queued */
    vp_can_frame_t f = frame(0x080, 2, 0), r;
    assert_int_equal(hal_can_send(&a, &f), 0);
    assert_int_equal(hal_can_recv(&slow, &r, 1000000), 1);
    print_message("rcvbuf 4096: %u sent, %llu received, %llu dropped\n", n + 1,
                  (unsigned long long)slow.cnt.rx_frames, (unsigned long long)slow.cnt.rx_dropped);
    assert_true(slow.cnt.rx_dropped > 0);
    assert_int_equal(slow.cnt.rx_frames + slow.cnt.rx_dropped, n + 1);
    hal_can_close(&a);
    hal_can_close(&slow);
}

static void test_link_control_virtual(void **state)
{
    (void)state;
    char err[160] = "";
    const char *msg = IF ": virtual CAN interface has no bitrate/restart (only real controllers "
                         "such as can0 do)";
    assert_true(hal_socketcan_is_virtual(IF));
    assert_int_equal(hal_socketcan_link_state(IF), HAL_CAN_STATE_VIRTUAL);
    assert_int_equal(hal_socketcan_set_bitrate(IF, 500000, err, sizeof err), -ENOTSUP);
    assert_string_equal(err, msg);
    err[0] = '\0';
    assert_int_equal(hal_socketcan_set_restart_ms(IF, 100, err, sizeof err), -ENOTSUP);
    assert_string_equal(err, msg);
    err[0] = '\0';
    assert_int_equal(hal_socketcan_restart(IF, err, sizeof err), -ENOTSUP);
    assert_string_equal(err, msg);
    assert_false(hal_socketcan_is_virtual("lo"));
    assert_int_equal(hal_socketcan_link_state("vcan9"), HAL_CAN_STATE_UNKNOWN);
}

static void test_link_down_up(void **state)
{
    (void)state;
    char err[160] = "";
    hal_can_t a, b;
    open_ok(&a, NULL);
    int rc = hal_socketcan_link_down(IF, err, sizeof err);
    if (rc == -EPERM) {
        hal_can_close(&a);
        skip(); /* no CAP_NET_ADMIN */
        return; /* not reached (skip() longjmps), but cmocka 1.1 does not declare it noreturn */
    }
    assert_int_equal(rc, 0);
    assert_int_equal(hal_socketcan_open(&b, IF, NULL, err, sizeof err), -ENETDOWN);
    assert_string_equal(err, IF ": interface is down");
    vp_can_frame_t f = frame(0x181, 8, 0);
    rc = hal_can_send(&a, &f);
    assert_true(rc < 0);
    assert_int_equal(a.cnt.tx_errors, 1);
    print_message("send on a down link: %d %s\n", rc, a.err);
    assert_int_equal(hal_socketcan_link_up(IF, err, sizeof err), 0);
    open_ok(&b, NULL);
    assert_int_equal(hal_can_send(&a, &f), 0);
    vp_can_frame_t r;
    assert_int_equal(hal_can_recv(&b, &r, 1000000), 1);
    hal_can_close(&a);
    hal_can_close(&b);
}

static void test_open_errors(void **state)
{
    (void)state;
    hal_can_t c;
    char err[160] = "";
    assert_int_equal(hal_socketcan_open(&c, "vcan9", NULL, err, sizeof err), -ENODEV);
    assert_string_equal(err, "vcan9: no such interface (create it: ip link add dev vcan9 type "
                             "vcan; or use tools/vcan-run)");
    assert_int_equal(c.fd, -1);
    assert_int_equal(hal_socketcan_open(&c, "lo", NULL, err, sizeof err), -EINVAL);
    assert_non_null(strstr(err, "not a CAN interface"));
    assert_int_equal(hal_socketcan_open(&c, "an-interface-name-too-long", NULL, err, sizeof err),
                     -EINVAL);
}

/* the same traffic through hal/mem named "vcan0" and through vcan0 logs byte-identically */
static void log_traffic(hal_can_t *tx, hal_can_t *rx, const char *path)
{
    hal_canlog_t lg;
    char err[160];
    assert_int_equal(hal_canlog_open(&lg, path, rx->name, err, sizeof err), 0);
    for (unsigned i = 0; i < 50; i++) {
        vp_can_frame_t f = frame(0x080u + 0x100u * (i % 7), (uint8_t)(i % 9), (uint8_t)i);
        if (i % 11 == 5) {
            f.flags = VP_CAN_F_RTR;
        }
        assert_int_equal(hal_can_send(tx, &f), 0);
        vp_can_frame_t r;
        assert_int_equal(hal_can_recv(rx, &r, 1000000), 1);
        hal_canlog_write(&lg, (uint64_t)i * 1000u, &r);
    }
    assert_int_equal(hal_canlog_close(&lg), 0);
}

static char *slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    static char buf[2][8192];
    static int which;
    char *b = buf[which++ & 1];
    *n = fread(b, 1, sizeof buf[0], fp);
    fclose(fp);
    return b;
}

static void test_log_identical_to_membus(void **state)
{
    (void)state;
    static hal_membus_t bus;
    hal_membus_init(&bus, IF);
    hal_can_t ma, mb, a, b;
    assert_int_equal(hal_membus_open(&bus, &ma), 0);
    assert_int_equal(hal_membus_open(&bus, &mb), 0);
    open_ok(&a, NULL);
    open_ok(&b, NULL);
    char p1[] = "/tmp/test_socketcan_mem.XXXXXX", p2[] = "/tmp/test_socketcan_vcan.XXXXXX";
    close(mkstemp(p1));
    close(mkstemp(p2));
    log_traffic(&ma, &mb, p1);
    log_traffic(&a, &b, p2);
    size_t n1, n2;
    const char *b1 = slurp(p1, &n1), *b2 = slurp(p2, &n2);
    assert_true(n1 > 0);
    assert_int_equal(n1, n2);
    assert_memory_equal(b1, b2, n1);
    unlink(p1);
    unlink(p2);
    hal_can_close(&ma);
    hal_can_close(&mb);
    hal_can_close(&a);
    hal_can_close(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_both_ways),
        cmocka_unit_test(test_filters),
        cmocka_unit_test(test_timeout),
        cmocka_unit_test(test_recv_own),
        cmocka_unit_test(test_rx_dropped),
        cmocka_unit_test(test_link_control_virtual),
        cmocka_unit_test(test_link_down_up),
        cmocka_unit_test(test_open_errors),
        cmocka_unit_test(test_log_identical_to_membus),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
