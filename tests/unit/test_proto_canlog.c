/* Unit tests of the candump log format (vp/canlog.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "vp/canlog.h"

static vp_can_frame_t mk(uint32_t id, uint8_t flags, uint8_t dlc, const uint8_t *data)
{
    vp_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.flags = flags;
    f.dlc = dlc;
    if (data != NULL) {
        memcpy(f.data, data, dlc);
    }
    return f;
}

static void expect_line(uint64_t t_us, const char *iface, const vp_can_frame_t *f, const char *want)
{
    char buf[VP_CANLOG_LINE_MAX];
    const int n = vp_canlog_format(buf, sizeof buf, t_us, iface, f);
    assert_int_equal(n, (int)strlen(want));
    assert_string_equal(buf, want);

    /* and back */
    uint64_t t = 0;
    char ifc[16];
    vp_can_frame_t g;
    assert_int_equal(vp_canlog_parse(buf, &t, ifc, sizeof ifc, &g), 0);
    assert_true(t == t_us);
    assert_string_equal(ifc, iface);
    assert_int_equal(g.id, f->id);
    assert_int_equal(g.flags, f->flags);
    assert_int_equal(g.dlc, f->dlc);
    if (!(f->flags & VP_CAN_F_RTR)) {
        assert_memory_equal(g.data, f->data, f->dlc);
    }
}

static void test_format_exact(void **st)
{
    (void)st;
    const uint8_t d5[] = {0x2A, 0x36, 0x6C, 0x2B, 0xBA};
    vp_can_frame_t f = mk(0x044, 0, 5, d5);
    /* the example of the can-utils documentation */
    expect_line(1436509052249713ull, "vcan0", &f, "(1436509052.249713) vcan0 044#2A366C2BBA\n");
    expect_line(0, "can0", &f, "(0000000000.000000) can0 044#2A366C2BBA\n");
    expect_line(1500000, "vcan0", &f, "(0000000001.500000) vcan0 044#2A366C2BBA\n");
    expect_line(999999, "vcan0", &f, "(0000000000.999999) vcan0 044#2A366C2BBA\n");

    const uint8_t d8[] = {0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77};
    f = mk(0x181, 0, 8, d8);
    expect_line(12000001, "vcan0", &f, "(0000000012.000001) vcan0 181#0011223344556677\n");
    f = mk(0x7FF, 0, 0, NULL);
    expect_line(1, "vcan1", &f, "(0000000000.000001) vcan1 7FF#\n");
    f = mk(0x12345678u, VP_CAN_F_EXT, 4, (const uint8_t[]){0xDE, 0xAD, 0xBE, 0xEF});
    expect_line(2, "can1", &f, "(0000000000.000002) can1 12345678#DEADBEEF\n");
    f = mk(0x00000001u, VP_CAN_F_EXT, 0, NULL);
    expect_line(2, "can1", &f, "(0000000000.000002) can1 00000001#\n");
    f = mk(0x123, VP_CAN_F_RTR, 0, NULL);
    expect_line(3, "vcan0", &f, "(0000000000.000003) vcan0 123#R\n");
    f = mk(0x123, VP_CAN_F_RTR, 8, NULL);
    expect_line(3, "vcan0", &f, "(0000000000.000003) vcan0 123#R8\n");
    f = mk(0x080, VP_CAN_F_ERR, 8, (const uint8_t[]){0, 0, 0x08, 0, 0, 0, 0, 0});
    expect_line(4, "vcan0", &f, "(0000000000.000004) vcan0 20000080#0000080000000000\n");

    /* a real vibrophase frame */
    vp_encode_sync(&(vp_sync_t){.counter = 5, .flags = VP_SYNC_F_ACC}, &f);
    expect_line(1700000000000000ull, "vcan0", &f, "(1700000000.000000) vcan0 080#1595\n");
}

static void test_format_cap(void **st)
{
    (void)st;
    const vp_can_frame_t f = mk(0x181, 0, 8, (const uint8_t[]){1, 2, 3, 4, 5, 6, 7, 8});
    char buf[VP_CANLOG_LINE_MAX];
    const int n = vp_canlog_format(buf, sizeof buf, 1, "vcan0", &f);
    assert_true(n > 0);
    assert_int_equal(vp_canlog_format(buf, (size_t)n + 1u, 1, "vcan0", &f), n);
    assert_int_equal(vp_canlog_format(buf, (size_t)n, 1, "vcan0", &f), -1);
    assert_int_equal(vp_canlog_format(buf, 0, 1, "vcan0", &f), -1);
    /* the longest line of a classic frame (10-digit seconds, 15-character interface) fits */
    const vp_can_frame_t e = mk(0x1FFFFFFFu, VP_CAN_F_EXT, 8, (const uint8_t[8]){0});
    assert_true(vp_canlog_format(buf, sizeof buf, 9999999999999999ull, "abcdefghijklmno", &e) > 0);
}

static void test_parse_variants(void **st)
{
    (void)st;
    uint64_t t;
    char ifc[16];
    vp_can_frame_t f;
    assert_int_equal(vp_canlog_parse("(1.000001) vcan0 18a#deadbeef", &t, ifc, sizeof ifc, &f), 0);
    assert_int_equal(f.id, 0x18A);
    assert_int_equal(f.dlc, 4);
    assert_int_equal(f.flags, 0);
    assert_int_equal(f.data[0], 0xDE);
    assert_int_equal(f.data[3], 0xEF);
    assert_true(t == 1000001u);
    assert_int_equal(vp_canlog_parse("(1.5) can0 123#r\r\n", &t, ifc, sizeof ifc, &f), 0);
    assert_true(t == 1500000u);
    assert_int_equal(f.flags, VP_CAN_F_RTR);
    assert_int_equal(f.dlc, 0);
    assert_string_equal(ifc, "can0");
    /* candump -x appends the direction */
    assert_int_equal(vp_canlog_parse("(10.000000) vcan0 080#0031 R\n", &t, ifc, sizeof ifc, &f), 0);
    assert_int_equal(f.id, 0x080);
    assert_int_equal(f.dlc, 2);
    assert_int_equal(vp_canlog_parse("(10.000000) vcan0 1abcdef0#01 T", &t, ifc, sizeof ifc, &f),
                     0);
    assert_int_equal(f.id, 0x1ABCDEF0u);
    assert_int_equal(f.flags, VP_CAN_F_EXT);
    assert_int_equal(vp_canlog_parse("(0.000000)  vcan0\t701#05\n", &t, ifc, sizeof ifc, &f), 0);
    assert_int_equal(f.id, 0x701);
    assert_int_equal(f.data[0], 5);
}

static void test_parse_malformed(void **st)
{
    (void)st;
    static const char *const bad[] = {
        "",
        "\n",
        "1.000000) vcan0 123#00",
        "(1.000000 vcan0 123#00",
        "(.5) vcan0 123#00",
        "(1.) vcan0 123#00",
        "(1.1234567) vcan0 123#00",
        "(1.000000)vcan0 123#00",
        "(1.000000) vcan0",
        "(1.000000) vcan0 123",
        "(1.000000) 123#00",
        "(1.000000) vcan0 12#00",
        "(1.000000) vcan0 1234#00",
        "(1.000000) vcan0 123456789#00",
        "(1.000000) vcan0 800#00",
        "(1.000000) vcan0 40000000#00",
        "(1.000000) vcan0 123#0",
        "(1.000000) vcan0 123#0G",
        "(1.000000) vcan0 123#001122334455667788",
        "(1.000000) vcan0 123##100112233",
        "(1.000000) vcan0 123#00 junk",
        "(1.000000) vcan0 123#R9",
        "(1.000000) vcan0 123#00\n\n",
        "(1.000000) averyveryverylonginterfacename 123#00",
        "(99999999999999999999.000000) vcan0 123#00",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        uint64_t t = 77;
        char ifc[16] = "keep";
        vp_can_frame_t f;
        memset(&f, 0x5A, sizeof f);
        const vp_can_frame_t ref = f;
        if (vp_canlog_parse(bad[i], &t, ifc, sizeof ifc, &f) != -1) {
            fail_msg("accepted malformed line %zu: \"%s\"", i, bad[i]);
        }
        assert_true(t == 77u);
        assert_string_equal(ifc, "keep");
        assert_memory_equal(&f, &ref, sizeof f);
    }
}

/* text from a file quoted for a message: printable, cut to the buffer, never raw bytes */
static void test_quote(void **st)
{
    (void)st;
    char out[32];
    const char bin[] = "08\x1b[2J\xff\\x\n";
    assert_string_equal(vp_canlog_quote(out, sizeof out, bin, sizeof bin - 1u),
                        "08\\x1B[2J\\xFF\\\\x");
    const char nul[] = {'a', '\0', 'b'};
    assert_string_equal(vp_canlog_quote(out, sizeof out, nul, 3), "a\\x00b");
    char small[8];
    assert_string_equal(vp_canlog_quote(small, sizeof small, "0123456789", 10), "0123...");
    assert_string_equal(vp_canlog_quote(small, sizeof small, "\x01\x02", 2), "\\x01...");
    assert_string_equal(vp_canlog_quote(small, 3, "abc", 3), "");
    assert_string_equal(vp_canlog_quote(out, sizeof out, "", 0), "");
}

static void test_roundtrip_all_ids(void **st)
{
    (void)st;
    for (uint32_t id = 0; id <= 0x7FFu; id += 7u) {
        vp_can_frame_t f = mk(id, 0, (uint8_t)(id % 9u), NULL);
        for (uint8_t i = 0; i < f.dlc; i++) {
            f.data[i] = (uint8_t)(id * 31u + i * 17u);
        }
        char buf[VP_CANLOG_LINE_MAX];
        assert_true(vp_canlog_format(buf, sizeof buf, (uint64_t)id * 1234567u, "vcan0", &f) > 0);
        uint64_t t;
        char ifc[8];
        vp_can_frame_t g;
        assert_int_equal(vp_canlog_parse(buf, &t, ifc, sizeof ifc, &g), 0);
        assert_memory_equal(&f, &g, sizeof f);
        assert_true(t == (uint64_t)id * 1234567u);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_format_exact),      cmocka_unit_test(test_format_cap),
        cmocka_unit_test(test_parse_variants),    cmocka_unit_test(test_parse_malformed),
        cmocka_unit_test(test_roundtrip_all_ids), cmocka_unit_test(test_quote),
    };
    return cmocka_run_group_tests_name("proto.canlog", tests, NULL, NULL);
}
