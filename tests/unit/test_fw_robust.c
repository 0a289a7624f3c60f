/*
 * Firmware core against bad input (issue 11): the defects the fuzzers and a third-party client
 * found, each reproduced on the core with the fuzz harnesses' small plant (tests/fuzz/fz_loop.c,
 * whose invariants also run on every step here).
 */
#include "fz_loop.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <string.h>

static fz_loop_t L;

static void ticks(int n)
{
    for (int i = 0; i < n; i++) {
        fz_loop_tick(&L);
    }
}

static void init_default(void)
{
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    assert_int_equal(fz_loop_init(&L, &p), 0);
    ticks(2);
    assert_int_equal(L.fw.state, VP_ST_IDLE);
}

static void sdo_write(uint16_t index, float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    fz_loop_sdo(&L, VP_SDO_CCS_DOWNLOAD, index, 0, u);
}

/* the last frame with id in the last tick's output, NULL if none */
static const vp_can_frame_t *sent(uint32_t id)
{
    for (size_t i = 0; i < L.ntx; i++) {
        if (L.tx[i].id == id) {
            return &L.tx[i];
        }
    }
    return NULL;
}

/* tau_max lowered over SDO while running, then SYNCs without ENC: the TORQUE of those ticks
 * repeated the previous command above the new limit, drives on, until the sensor timeout */
static void test_tau_max_lowered_without_enc(void **s)
{
    (void)s;
    init_default();
    fz_loop_cmd(&L, VP_CMD_START, VP_CMD_F_OMEGA, VP_MODE_PHASE, 9425, 0);
    ticks(1500);
    assert_int_equal(L.fw.state, VP_ST_SPINUP);
    sdo_write(0x200C, 5.0f); /* tau_max, in a tick whose ENC is lost, and the next ones */
    for (int k = 0; k < 8; k++) {
        L.drop_enc = true;
        ticks(1);
        assert_true(L.fw.p.tau_max == 5.0f);
        const vp_can_frame_t *f = sent(VP_ID_TORQUE);
        assert_non_null(f);
        vp_torque_t t;
        assert_int_equal(vp_decode_torque_fv(f, L.bound_token, L.p_token, &t), VP_OK);
        assert_true(t.cnm[0] >= -500 && t.cnm[0] <= 500);
        assert_true(t.cnm[1] >= -500 && t.cnm[1] <= 500);
        assert_true(L.fw.tau[0] >= -5.0f && L.fw.tau[0] <= 5.0f);
    }
}

/* counts_per_rev written in IDLE: STATUS carried the old gamma counts scaled by the new count
 * (368640 deg for cpr 16), which its own decoder refuses, until the next ENC */
static void test_cpr_write_keeps_status_in_range(void **s)
{
    (void)s;
    init_default();
    L.phi[0] = 2.5; /* gamma about 143 deg: many counts */
    ticks(2);
    fz_loop_sdo(&L, VP_SDO_CCS_DOWNLOAD, 0x2000, 0, 16u); /* an UNSIGNED32 object */
    for (int k = 0; k < 40; k++) {
        L.drop_enc = true;
        ticks(1);
        const vp_can_frame_t *f = sent(VP_ID_STATUS);
        if (f) {
            vp_status_t st;
            assert_int_equal(vp_decode_status(f, &st), VP_OK);
        }
    }
    assert_int_equal(L.fw.p.counts_per_rev, 16u);
    assert_true(vp_fw_gamma_deg(&L.fw) > -180.0f && vp_fw_gamma_deg(&L.fw) <= 180.0f);
}

/* a CMD with intact CRC but a field outside the protocol: answered REFUSED_RANGE with the code
 * and counter received (the ACK was built from uninitialised memory, and its Cmd field was
 * refused by the ACK's own decoder) */
static void test_cmd_outside_protocol_answered(void **s)
{
    (void)s;
    init_default();
    static const struct {
        uint8_t cmd, mode;
        int16_t gamma;
        uint8_t ack_cmd;
    } cases[] = {{7, 0, 0, VP_CMD_NOP},
                 {VP_CMD_START, 3, 0, VP_CMD_START}, /* modes: 0 PHASE, 1 ORBIT, 2 SHAPE */
                 {VP_CMD_SET, 0, 18001, VP_CMD_SET}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        vp_cmd_t c = {cases[i].cmd,   cases[i].mode,     5000,
                      cases[i].gamma, (uint8_t)(i + 3u), VP_CMD_F_OMEGA | VP_CMD_F_GAMMA};
        vp_can_frame_t f;
        vp_encode_cmd_fv(&c, &L.tool_fv, &f);
        fz_loop_add(&L, &f);
        const uint32_t range0 = L.fw.rx.bad_range;
        ticks(1);
        const vp_can_frame_t *a = sent(VP_ID_ACK);
        assert_non_null(a);
        vp_ack_t ack;
        assert_int_equal(vp_decode_ack(a, &ack), VP_OK);
        assert_int_equal(ack.result, VP_ACK_REFUSED_RANGE);
        assert_int_equal(ack.cmd, cases[i].ack_cmd);
        assert_int_equal(ack.cmd_counter, (L.tool_fv.counter - 1u) & 15u); /* N, used */
        assert_int_equal(L.fw.rx.bad_range, range0 + 1u);
        assert_int_equal(L.fw.state, VP_ST_IDLE);
    }
}

/* an orbit along an axis (Y in the noise): ORBIT said "valid" with a Delta that means nothing;
 * now F_NODELTA and Delta 0, while X and Y stay valid */
static void test_orbit_delta_undefined_on_a_line(void **s)
{
    (void)s;
    init_default();
    L.acc_gain[1] = 0.002;
    fz_loop_cmd(&L, VP_CMD_START, VP_CMD_F_OMEGA, VP_MODE_PHASE, 6000, 0);
    unsigned n_valid = 0;
    for (int k = 0; k < 3000; k++) {
        ticks(1);
        const vp_can_frame_t *f = sent(VP_ID_ORBIT);
        vp_orbit_t o;
        if (f && vp_decode_orbit(f, &o) == VP_OK && (o.flags & VP_ORBIT_F_VALID)) {
            assert_true(o.y_um * 100u < o.x_um);
            assert_true(o.flags & VP_ORBIT_F_NODELTA);
            assert_int_equal(o.delta_cdeg, 0);
            n_valid++;
        }
    }
    assert_true(n_valid >= 10u);
    L.acc_gain[1] = 0.5; /* an ellipse again: Delta defined */
    ticks(1500);
    const vp_can_frame_t *f = NULL;
    for (int k = 0; k < 200 && !f; k++) {
        ticks(1);
        f = sent(VP_ID_ORBIT);
    }
    vp_orbit_t o;
    assert_non_null(f);
    assert_int_equal(vp_decode_orbit(f, &o), VP_OK);
    assert_true(o.flags & VP_ORBIT_F_VALID);
    assert_false(o.flags & VP_ORBIT_F_NODELTA);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tau_max_lowered_without_enc),
        cmocka_unit_test(test_cpr_write_keeps_status_in_range),
        cmocka_unit_test(test_cmd_outside_protocol_answered),
        cmocka_unit_test(test_orbit_delta_undefined_on_a_line),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
