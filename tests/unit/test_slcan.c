/* slcan (LAWICEL) codec and the byte-stream CAN port (hal/common/slcan.c). */
#include "hal/slcan.h"

#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

static void test_encode(void **state)
{
    (void)state;
    char l[HAL_SLCAN_LINE_MAX];
    vp_can_frame_t f = {
        .id = 0x123, .dlc = 8, .data = {0, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77}};
    size_t n = hal_slcan_encode(&f, l);
    assert_int_equal(n, 22);
    assert_memory_equal(l, "t12380011223344556677\r", n);
    vp_can_frame_t e = {.id = 0x1ABCDEF0u, .dlc = 2, .flags = VP_CAN_F_EXT, .data = {0xA5, 0x0F}};
    n = hal_slcan_encode(&e, l);
    assert_memory_equal(l, "T1ABCDEF02A50F\r", n);
    vp_can_frame_t r = {.id = 0x7FF, .dlc = 4, .flags = VP_CAN_F_RTR};
    n = hal_slcan_encode(&r, l);
    assert_memory_equal(l, "r7FF4\r", n);
    vp_can_frame_t z = {.id = 0x80, .dlc = 0};
    n = hal_slcan_encode(&z, l);
    assert_memory_equal(l, "t0800\r", n);
    /* the longest line fits */
    vp_can_frame_t big = {.id = 0x1FFFFFFFu, .dlc = 8, .flags = VP_CAN_F_EXT};
    assert_int_equal(hal_slcan_encode(&big, l), 27);
    vp_can_frame_t bad = {.id = 0x800, .dlc = 1};
    assert_int_equal(hal_slcan_encode(&bad, l), 0);
    bad.id = 1;
    bad.dlc = 9;
    assert_int_equal(hal_slcan_encode(&bad, l), 0);
    bad.dlc = 0;
    bad.flags = VP_CAN_F_ERR;
    assert_int_equal(hal_slcan_encode(&bad, l), 0);
}

static void test_parse(void **state)
{
    (void)state;
    vp_can_frame_t f;
    assert_int_equal(hal_slcan_parse("t1808AABBCCDD00112233", 21, &f), HAL_SLCAN_FRAME);
    assert_int_equal(f.id, 0x180);
    assert_int_equal(f.dlc, 8);
    assert_int_equal(f.data[0], 0xAA);
    assert_int_equal(f.data[7], 0x33);
    assert_int_equal(hal_slcan_parse("t1802aabb", 9, &f), HAL_SLCAN_FRAME); /* lower case hex */
    assert_int_equal(f.data[1], 0xBB);
    assert_int_equal(f.data[2], 0); /* bytes past dlc zero */
    assert_int_equal(hal_slcan_parse("t1802AABB1234", 13, &f), HAL_SLCAN_FRAME); /* + stamp */
    assert_int_equal(hal_slcan_parse("T000001231FF", 12, &f), HAL_SLCAN_FRAME);
    assert_int_equal(f.id, 0x123);
    assert_int_equal(f.flags, VP_CAN_F_EXT);
    assert_int_equal(hal_slcan_parse("r1233", 5, &f), HAL_SLCAN_FRAME);
    assert_int_equal(f.flags, VP_CAN_F_RTR);
    assert_int_equal(f.dlc, 3);
    /* malformed frame lines */
    assert_int_equal(hal_slcan_parse("t1809", 5, &f), HAL_SLCAN_BAD);       /* dlc 9 */
    assert_int_equal(hal_slcan_parse("t1802AA", 7, &f), HAL_SLCAN_BAD);     /* short */
    assert_int_equal(hal_slcan_parse("t1802AABBC", 10, &f), HAL_SLCAN_BAD); /* long */
    assert_int_equal(hal_slcan_parse("t18G1AA", 7, &f), HAL_SLCAN_BAD);     /* not hex */
    assert_int_equal(hal_slcan_parse("t8001AA", 7, &f), HAL_SLCAN_BAD);     /* > 0x7FF */
    assert_int_equal(hal_slcan_parse("T200000000", 10, &f), HAL_SLCAN_BAD); /* > 29 bits */
    assert_int_equal(hal_slcan_parse("t1801ZZ", 7, &f), HAL_SLCAN_BAD);
    /* commands are not frames */
    assert_int_equal(hal_slcan_parse("S8", 2, &f), HAL_SLCAN_CMD);
    assert_int_equal(hal_slcan_parse("", 0, &f), HAL_SLCAN_CMD);
}

static void test_round_trip_all_dlc(void **state)
{
    (void)state;
    hal_slcan_dec_t d;
    hal_slcan_dec_init(&d);
    for (uint32_t id = 0; id <= 0x7FFu; id += 0x35u) {
        for (uint8_t dlc = 0; dlc <= 8u; dlc++) {
            vp_can_frame_t f;
            memset(&f, 0, sizeof f);
            f.id = id;
            f.dlc = dlc;
            for (unsigned i = 0; i < dlc; i++) {
                f.data[i] = (uint8_t)(id * 7u + i * 31u);
            }
            char l[HAL_SLCAN_LINE_MAX];
            const size_t n = hal_slcan_encode(&f, l);
            vp_can_frame_t g;
            const char *line = NULL;
            for (size_t i = 0; i + 1u < n; i++) {
                assert_int_equal(hal_slcan_dec_byte(&d, (uint8_t)l[i], &g, &line), HAL_SLCAN_NONE);
            }
            assert_int_equal(hal_slcan_dec_byte(&d, '\r', &g, &line), HAL_SLCAN_FRAME);
            assert_memory_equal(&f, &g, sizeof f);
        }
    }
    assert_int_equal(d.bad_lines, 0);
}

static void test_decoder_resync(void **state)
{
    (void)state;
    hal_slcan_dec_t d;
    hal_slcan_dec_init(&d);
    vp_can_frame_t f;
    const char *line;
    /* an overlong line (noise, a lost CR) is dropped whole; the next line decodes */
    for (int i = 0; i < 60; i++) {
        assert_int_equal(hal_slcan_dec_byte(&d, 'x', &f, &line), HAL_SLCAN_NONE);
    }
    assert_int_equal(hal_slcan_dec_byte(&d, '\r', &f, &line), HAL_SLCAN_BAD);
    assert_int_equal(d.overlong_lines, 1);
    const char *s = "t0811AB\r\n";
    hal_slcan_event_t ev = HAL_SLCAN_NONE;
    for (const char *p = s; *p; p++) {
        hal_slcan_event_t e = hal_slcan_dec_byte(&d, (uint8_t)*p, &f, &line);
        if (e != HAL_SLCAN_NONE) {
            ev = e;
        }
    }
    assert_int_equal(ev, HAL_SLCAN_FRAME); /* LF after CR ignored */
    assert_int_equal(f.id, 0x081);
    assert_int_equal(f.data[0], 0xAB);
    /* a BEL answer has no CR: it ends its line, the frame after it still decodes */
    assert_int_equal(hal_slcan_dec_byte(&d, '\a', &f, &line), HAL_SLCAN_CMD);
    assert_string_equal(line, "\a");
    ev = HAL_SLCAN_NONE;
    for (const char *p = "t0820\r"; *p; p++) {
        hal_slcan_event_t e = hal_slcan_dec_byte(&d, (uint8_t)*p, &f, &line);
        if (e != HAL_SLCAN_NONE) {
            ev = e;
        }
    }
    assert_int_equal(ev, HAL_SLCAN_FRAME);
    assert_int_equal(f.id, 0x082);
}

/* a byte pipe standing in for the UART */
typedef struct {
    uint8_t in[512], out[512];
    size_t in_n, in_pos, out_n;
} pipe_t;

static int p_getc(void *ctx, uint8_t *c)
{
    pipe_t *p = ctx;
    if (p->in_pos == p->in_n) {
        return 0;
    }
    *c = p->in[p->in_pos++];
    return 1;
}

static void p_write(void *ctx, const void *b, size_t n)
{
    pipe_t *p = ctx;
    memcpy(&p->out[p->out_n], b, n);
    p->out_n += n;
}

static void feed(pipe_t *p, const char *s)
{
    memcpy(&p->in[p->in_n], s, strlen(s));
    p->in_n += strlen(s);
}

static void test_port(void **state)
{
    (void)state;
    static pipe_t p;
    memset(&p, 0, sizeof p);
    const hal_slcan_io_t io = {p_getc, p_write, &p};
    static hal_slcan_port_t port;
    hal_slcan_port_init(&port, &io, "slcan", false);
    hal_can_t *c = &port.can;
    vp_can_frame_t f = {.id = 0x182, .dlc = 2, .data = {1, 2}}, g;
    /* closed: no frames either way */
    assert_int_equal(hal_can_state(c), HAL_CAN_STATE_STOPPED);
    assert_int_equal(hal_can_send(c, &f), -ENETDOWN);
    feed(&p, "t0801A5\r");
    assert_int_equal(hal_can_recv(c, &g, 0), 0);
    assert_int_equal(port.rx_closed, 1);
    assert_memory_equal(p.out, "\a", 1);
    p.out_n = 0;
    /* slcand's setup: C, S8, O -> three CRs */
    feed(&p, "C\rS8\rO\r");
    assert_int_equal(hal_can_recv(c, &g, 0), 0);
    assert_true(port.open);
    assert_int_equal(port.bitrate, 8);
    assert_int_equal(p.out_n, 3);
    assert_memory_equal(p.out, "\r\r\r", 3);
    assert_int_equal(hal_can_state(c), HAL_CAN_STATE_VIRTUAL);
    /* frames both ways; each received one answered z (Z for an extended frame) */
    p.out_n = 0;
    feed(&p, "t0801A5\rt18180011223344556677\rT123456780\r");
    assert_int_equal(hal_can_recv(c, &g, 0), 1);
    assert_int_equal(g.id, 0x080);
    assert_int_equal(hal_can_recv(c, &g, 0), 1);
    assert_int_equal(g.id, 0x181);
    assert_int_equal(g.data[7], 0x77);
    assert_int_equal(hal_can_recv(c, &g, 0), 1);
    assert_int_equal(g.flags, VP_CAN_F_EXT);
    assert_int_equal(hal_can_recv(c, &g, 0), 0);
    assert_int_equal(p.out_n, 6);
    assert_memory_equal(p.out, "z\rz\rZ\r", 6);
    p.out_n = 0;
    assert_int_equal(hal_can_send(c, &f), 0);
    assert_memory_equal(p.out, "t18220102\r", 10);
    assert_int_equal(c->cnt.tx_frames, 1);
    assert_int_equal(c->cnt.rx_frames, 3);
    /* errors: S while open, unknown command, bad frame line -> BEL */
    p.out_n = 0;
    feed(&p, "S6\rQ\rt0809\r");
    assert_int_equal(hal_can_recv(c, &g, 0), 0);
    assert_memory_equal(p.out, "\a\a\a", 3);
    assert_int_equal(port.bad_cmds, 2);
    assert_int_equal(c->cnt.rx_dropped, 1);
    assert_int_equal(port.bitrate, 8);
    /* version, close */
    p.out_n = 0;
    feed(&p, "V\rC\r");
    assert_int_equal(hal_can_recv(c, &g, 0), 0);
    assert_memory_equal(p.out, "V1013\r\r", 7);
    assert_int_equal(port.closes, 2); /* slcand's first C on the closed channel counts too */
    assert_int_equal(port.opens, 1);
    assert_false(port.open);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode),
        cmocka_unit_test(test_parse),
        cmocka_unit_test(test_round_trip_all_dlc),
        cmocka_unit_test(test_decoder_resync),
        cmocka_unit_test(test_port),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
