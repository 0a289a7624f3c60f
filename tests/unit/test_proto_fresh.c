/* protocol: freshness of commands (vp/proto.h "freshness"): FRESH, tokens, the freshness value
 * folded into the CRC of CMD, SDO downloads and TORQUE, re-sealing, the tool's counter */
#include "vp/proto.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <string.h>

static void test_fresh_frame(void **st)
{
    (void)st;
    const vp_fresh_t m = {VP_NODE_FW, 0xA1B2C3D4u, 0x1234u, 7u, VP_FRESH_F_BOOT};
    vp_can_frame_t f;
    vp_encode_fresh(&m, &f);
    assert_int_equal(f.id, 0x2C2);
    assert_int_equal(f.dlc, 8);
    const uint8_t want[6] = {0xD4, 0xC3, 0xB2, 0xA1, 0x34, 0x12};
    assert_memory_equal(f.data, want, 6);
    vp_fresh_t o;
    assert_int_equal(vp_decode_fresh(&f, &o), VP_OK);
    assert_int_equal(o.node, VP_NODE_FW);
    assert_int_equal(o.token, m.token);
    assert_int_equal(o.value, m.value);
    assert_int_equal(o.counter, 7);
    assert_int_equal(o.flags, VP_FRESH_F_BOOT);
    f.data[2] ^= 1u;
    assert_int_equal(vp_decode_fresh(&f, &o), VP_E_CRC);
    const vp_fresh_t z = {VP_NODE_PLANT, 0u, 0u, 0u, 0u};
    vp_encode_fresh(&z, &f);
    assert_int_equal(vp_decode_fresh(&f, &o), VP_E_RANGE); /* token 0 is none */
    f.id = 0x2C0;
    assert_int_equal(vp_decode_fresh(&f, &o), VP_E_ID);
}

static void test_tokens(void **st)
{
    (void)st;
    assert_int_equal(vp_fv_token(0, 2), vp_fv_token(0, 2)); /* deterministic */
    assert_int_not_equal(vp_fv_token(0, 2), vp_fv_token(1, 2));
    assert_int_not_equal(vp_fv_token(0, 1), vp_fv_token(0, 2));
    for (uint64_t s = 0; s < 10000u; s++) {
        assert_int_not_equal(vp_fv_token(s, 1), 0u);
    }
}

static void test_cmd_fv(void **st)
{
    (void)st;
    const vp_fv_t fv = {0x12345678u, 0x1234u};
    vp_cmd_t c = {VP_CMD_START, VP_MODE_PHASE, 9425, 2000, 9u, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA};
    vp_can_frame_t f;
    vp_encode_cmd_fv(&c, &fv, &f);
    assert_int_equal(f.data[6] & 0x0Fu, 0x4u); /* N & 15, not the counter given */
    vp_cmd_t o;
    assert_int_equal(vp_decode_cmd_fv(&f, &fv, &o), VP_OK);
    assert_int_equal(o.cmd, VP_CMD_START);
    assert_int_equal(o.omega_crads, 9425);
    assert_int_equal(o.counter, 4);
    /* another boot, the next counter, the old protocol: not fresh */
    const vp_fv_t other = {0x12345679u, 0x1234u}, next = {0x12345678u, 0x1235u},
                  wrap = {0x12345678u, 0x1244u};
    assert_int_equal(vp_decode_cmd_fv(&f, &other, &o), VP_E_AUTH);
    assert_int_equal(vp_decode_cmd_fv(&f, &next, &o), VP_E_AUTH);
    assert_int_equal(vp_decode_cmd_fv(&f, &wrap, &o), VP_E_AUTH); /* same nibble, other N */
    assert_int_equal(vp_decode_cmd(&f, &o), VP_E_CRC);
    vp_can_frame_t p;
    vp_encode_cmd(&c, &p);
    assert_int_equal(vp_decode_cmd_fv(&p, &fv, &o), VP_E_AUTH);
    /* sealed, but a field outside the protocol */
    c.cmd = 7;
    vp_encode_cmd_fv(&c, &fv, &f);
    assert_int_equal(vp_decode_cmd_fv(&f, &fv, &o), VP_E_RANGE);
    f.dlc = 7;
    assert_int_equal(vp_decode_cmd_fv(&f, &fv, &o), VP_E_DLC);
}

static void test_sdo_fv(void **st)
{
    (void)st;
    const vp_fv_t fv = {0xCAFEF00Du, 0x0042u};
    const vp_sdo_t s = {VP_NODE_FW, VP_SDO_CCS_DOWNLOAD, 0x2010, 0u, 0x44610000u};
    vp_can_frame_t f;
    vp_encode_sdo_fv(&s, &fv, &f);
    assert_int_equal(f.id, 0x602);
    assert_int_equal(f.data[3], vp_sdo_auth(&s, &fv));
    assert_int_not_equal(f.data[3], 0u);
    /* the check byte depends on every byte of the request and on (T, N) */
    vp_sdo_t s2 = s;
    s2.data ^= 1u;
    const vp_fv_t n1 = {fv.token, (uint16_t)(fv.counter + 1u)};
    unsigned differ = 0;
    differ += vp_sdo_auth(&s2, &fv) != vp_sdo_auth(&s, &fv);
    differ += vp_sdo_auth(&s, &n1) != vp_sdo_auth(&s, &fv);
    assert_int_equal(differ, 2);
    /* never 0, for any counter */
    for (unsigned n = 0; n < 65536u; n++) {
        const vp_fv_t k = {fv.token, (uint16_t)n};
        assert_int_not_equal(vp_sdo_auth(&s, &k), 0u);
    }
}

static void test_torque_fv(void **st)
{
    (void)st;
    const vp_torque_t t = {{-5800, 5800}, 3u, VP_TQ_F_EN2 | VP_TQ_F_EN3};
    vp_can_frame_t f;
    vp_encode_torque_fv(&t, 0x11111111u, 0x22222222u, &f);
    vp_torque_t o;
    assert_int_equal(vp_decode_torque_fv(&f, 0x11111111u, 0x22222222u, &o), VP_OK);
    assert_int_equal(o.cnm[0], -5800);
    assert_int_equal(o.counter, 3);
    assert_int_equal(vp_decode_torque_fv(&f, 0x11111111u, 0x22222223u, &o), VP_E_AUTH);
    assert_int_equal(vp_decode_torque_fv(&f, 0x11111112u, 0x22222222u, &o), VP_E_AUTH);
    assert_int_equal(vp_decode_torque(&f, &o), VP_E_CRC);
}

static void test_reseal_and_counter(void **st)
{
    (void)st;
    const vp_fv_t fv = {0x0BADF00Du, 0x0BADu};
    vp_cmd_t c = {VP_CMD_STOP, 0, 0, 0, 5u, 0};
    vp_can_frame_t plain, out;
    vp_encode_cmd(&c, &plain);
    assert_int_equal(vp_fv_reseal(&plain, &fv, &out), 1);
    vp_cmd_t o;
    assert_int_equal(vp_decode_cmd_fv(&out, &fv, &o), VP_OK);
    assert_int_equal(o.cmd, VP_CMD_STOP);
    assert_int_equal(vp_fv_reseal(&out, &fv, &plain), -1); /* not plain-intact: left alone */
    const vp_sdo_t s = {VP_NODE_FW, VP_SDO_CCS_DOWNLOAD, 0x200C, 0u, 0x42000000u};
    vp_encode_sdo(&s, true, &plain);
    assert_int_equal(vp_fv_reseal(&plain, &fv, &out), 1);
    assert_int_equal(out.data[3], vp_sdo_auth(&s, &fv));
    const vp_sdo_t r = {VP_NODE_FW, VP_SDO_CCS_UPLOAD, 0x200C, 0u, 0u};
    vp_encode_sdo(&r, true, &plain);
    assert_int_equal(vp_fv_reseal(&plain, &fv, &out), 0); /* uploads are not sealed */
    /* the tool's counter after an ACK: the low byte replaced, carried forward */
    assert_int_equal(vp_fv_counter_next(0x12FE, 0xFF), 0x12FF);
    assert_int_equal(vp_fv_counter_next(0x12FF, 0x00), 0x1300);
    assert_int_equal(vp_fv_counter_next(0x12FF, 0x03), 0x1303);
    assert_int_equal(vp_fv_counter_next(0xFFFF, 0x00), 0x0000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fresh_frame), cmocka_unit_test(test_tokens),
        cmocka_unit_test(test_cmd_fv),      cmocka_unit_test(test_sdo_fv),
        cmocka_unit_test(test_torque_fv),   cmocka_unit_test(test_reseal_and_counter),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
