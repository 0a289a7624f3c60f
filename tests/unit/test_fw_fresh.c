/*
 * Firmware core: commands a replay cannot fake (issue 11; vp/proto.h "freshness"). CMD and SDO
 * downloads count only when sealed with this boot's token and the next command counter; a
 * recorded one is refused and counted; TORQUE is sealed for the plant's epoch; a frame with the
 * controller's own id from another sender is a fault (drives off). On the fuzz harnesses' small
 * plant (tests/fuzz/fz_loop.c), whose tool side learns the freshness value from FRESH and ACK.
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

static void init(uint32_t token)
{
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    assert_int_equal(fz_loop_init(&L, &p), 0);
    if (token != 0u) {
        vp_fw_set_boot_token(&L.fw, token);
    }
    ticks(2);
    assert_int_equal(L.fw.state, VP_ST_IDLE);
    assert_true(L.tool_knows_fv);
}

static const vp_can_frame_t *sent(uint32_t id)
{
    for (size_t i = 0; i < L.ntx; i++) {
        if (L.tx[i].id == id) {
            return &L.tx[i];
        }
    }
    return NULL;
}

static bool ack(vp_ack_t *a)
{
    const vp_can_frame_t *f = sent(VP_ID_ACK);
    return f != NULL && vp_decode_ack(f, a) == VP_OK;
}

/* a START of the old protocol (plain E2E, no freshness value) with E2E counter n, one tick,
 * then the ACK it got (false: none) */
static bool plain_start(uint8_t n, vp_ack_t *a)
{
    vp_cmd_t c = {VP_CMD_START, 0, 9425, 0, n, VP_CMD_F_OMEGA};
    vp_can_frame_t f;
    vp_encode_cmd(&c, &f);
    fz_loop_add(&L, &f);
    ticks(1);
    memset(a, 0, sizeof *a);
    return ack(a);
}

static vp_can_frame_t start_frame(const vp_fv_t *fv)
{
    vp_cmd_t c = {VP_CMD_START, VP_MODE_PHASE, 9425, 0, 0, VP_CMD_F_OMEGA};
    vp_can_frame_t f;
    vp_encode_cmd_fv(&c, fv, &f);
    return f;
}

/* FRESH at boot announces (T, N = T >> 16); the tool learns them; a sealed START is applied,
 * its ACK carries the next counter, and the counter moved by one */
static void test_fresh_start_applied(void **s)
{
    (void)s;
    init(0x12345678u);
    assert_int_equal(L.tool_fv.token, 0x12345678u);
    assert_int_equal(L.tool_fv.counter, 0x1234u);
    vp_can_frame_t f = start_frame(&L.tool_fv);
    fz_loop_add(&L, &f);
    ticks(1);
    vp_ack_t a = {0};
    assert_true(ack(&a));
    assert_int_equal(a.result, VP_ACK_APPLIED);
    assert_int_equal(a.fv_next, 0x35u);
    assert_int_equal(L.fw.fv.counter, 0x1235u);
    assert_int_equal(L.fw.state, VP_ST_SPINUP);
}

/* a START recorded at another boot (another token): refused, counted, unanswered, idle */
static void test_other_boot_refused(void **s)
{
    (void)s;
    init(0x12345678u);
    const vp_fv_t old = {0x9ABCDEF0u, 0x1234u}; /* same counter, other token */
    const uint32_t auth0 = L.fw.rx.bad_auth;
    for (int k = 0; k < 5; k++) {
        vp_can_frame_t f = start_frame(&old);
        fz_loop_add(&L, &f);
        ticks(1);
        vp_ack_t a = {0};
        assert_false(ack(&a));
    }
    ticks(200);
    assert_int_equal(L.fw.state, VP_ST_IDLE);
    assert_int_equal(L.fw.rx.bad_auth, auth0 + 5u);
    assert_int_equal(L.fw.cmd_refused, 5u);
    assert_int_equal(L.fw.fv.counter, 0x1234u);
    assert_int_equal(L.torque_nonzero, 0u);
}

/* the same START again: within 100 ms a repeat (the same ACK, nothing done twice); later (a
 * replay of this boot's own traffic) refused, its counter is used */
static void test_replay_same_boot(void **s)
{
    (void)s;
    init(0x0BADF00Du);
    vp_can_frame_t f = start_frame(&L.tool_fv);
    fz_loop_add(&L, &f);
    ticks(1);
    vp_ack_t a = {0};
    assert_true(ack(&a) && a.result == VP_ACK_APPLIED);
    vp_cmd_t stop = {VP_CMD_STOP, 0, 0, 0, 0, 0};
    vp_can_frame_t g;
    vp_encode_cmd_fv(&stop, &L.tool_fv, &g);
    fz_loop_add(&L, &f); /* the START resent at once: its ACK was lost */
    ticks(1);
    assert_true(ack(&a) && a.result == VP_ACK_APPLIED);
    assert_int_equal(L.fw.rx.repeated, 1u);
    ticks(500);
    fz_loop_add(&L, &g);
    ticks(1);
    assert_true(ack(&a) && a.result == VP_ACK_APPLIED && a.cmd == VP_CMD_STOP);
    assert_int_equal(L.fw.state, VP_ST_STOPPING);
    ticks(50);
    fz_loop_add(&L, &f); /* the recorded START, half a second later */
    ticks(1);
    assert_false(ack(&a));
    assert_int_equal(L.fw.cmd_refused, 1u);
    assert_int_equal(L.fw.state, VP_ST_STOPPING);
}

/* a CMD of the old protocol (plain E2E): refused with ACK NOT_FRESH, which names the next
 * counter */
static void test_plain_cmd_not_fresh(void **s)
{
    (void)s;
    init(0x01020304u);
    vp_ack_t a;
    assert_true(plain_start(3, &a));
    assert_int_equal(a.result, VP_ACK_NOT_FRESH);
    assert_int_equal(a.cmd, VP_CMD_START);
    assert_int_equal(a.cmd_counter, 3u);
    assert_int_equal(a.fv_next, 0x02u);
    assert_int_equal(L.fw.state, VP_ST_IDLE);
    assert_int_equal(L.fw.rx.bad_auth, 1u);
}

/* SDO: a plain CANopen download (sub 0) and a recorded sealed one are refused with abort
 * 0x08000020, the parameter unchanged; a sealed one is written; reads need no seal */
static void test_sdo_download_sealed(void **s)
{
    (void)s;
    init(0x55AA55AAu);
    float v = 900.0f;
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    vp_sdo_t rq = {VP_NODE_FW, VP_SDO_CCS_DOWNLOAD, 0x2010, 0, u}; /* phase_kp */
    vp_can_frame_t plain;
    vp_encode_sdo(&rq, true, &plain);
    fz_loop_add(&L, &plain);
    ticks(1);
    vp_sdo_t rs;
    assert_int_equal(vp_decode_sdo(sent(VP_ID_SDO_TX(VP_NODE_FW)), false, &rs), VP_OK);
    assert_int_equal(rs.cs, VP_SDO_ABORT);
    assert_int_equal(rs.data, VP_SDO_ABORT_AUTH);
    assert_true(L.fw.p.phase_kp == 960.0f);
    vp_can_frame_t sealed;
    vp_encode_sdo_fv(&rq, &L.tool_fv, &sealed);
    fz_loop_add(&L, &sealed);
    ticks(1);
    assert_int_equal(vp_decode_sdo(sent(VP_ID_SDO_TX(VP_NODE_FW)), false, &rs), VP_OK);
    assert_int_equal(rs.cs, VP_SDO_SCS_DOWNLOAD_OK);
    assert_int_equal(rs.sub, sealed.data[3]); /* the answer echoes the request's sub-index */
    assert_true(L.fw.p.phase_kp == 900.0f);
    L.fw.p.phase_kp = 960.0f; /* as if someone wrote it back */
    fz_loop_add(&L, &sealed); /* the recorded write, replayed */
    ticks(1);
    assert_int_equal(vp_decode_sdo(sent(VP_ID_SDO_TX(VP_NODE_FW)), false, &rs), VP_OK);
    assert_int_equal(rs.data, VP_SDO_ABORT_AUTH);
    assert_true(L.fw.p.phase_kp == 960.0f);
    fz_loop_sdo(&L, VP_SDO_CCS_UPLOAD, 0x2010, 0, 0);
    ticks(1);
    assert_int_equal(vp_decode_sdo(sent(VP_ID_SDO_TX(VP_NODE_FW)), false, &rs), VP_OK);
    assert_int_equal(rs.cs, VP_SDO_SCS_UPLOAD_4);
    assert_int_equal(L.fw.cmd_refused, 2u);
}

/* TORQUE is sealed for the plant's epoch token: a new epoch (FRESH 0x2C1) changes the seal */
static void test_torque_sealed_for_epoch(void **s)
{
    (void)s;
    init(0x11111111u);
    const vp_can_frame_t *f = sent(VP_ID_TORQUE);
    vp_torque_t t;
    assert_non_null(f);
    assert_int_equal(vp_decode_torque_fv(f, 0x11111111u, L.p_token, &t), VP_OK);
    assert_int_equal(vp_decode_torque_fv(f, 0x11111112u, L.p_token, &t), VP_E_AUTH);
    vp_fresh_t ep = {VP_NODE_PLANT, 0x77777777u, (uint16_t)0x1111u, 0, VP_FRESH_F_BOOT};
    vp_can_frame_t g;
    vp_encode_fresh(&ep, &g);
    fz_loop_add(&L, &g);
    ticks(1);
    f = sent(VP_ID_TORQUE);
    assert_int_equal(L.fw.plant_token, 0x77777777u);
    assert_int_equal(vp_decode_torque_fv(f, 0x11111111u, 0x77777777u, &t), VP_OK);
}

/* a frame with the controller's own id from another sender (a second node with id 2, or a
 * recording played onto the bus): FAULT DUP_NODE, drives off; RESET clears it */
static void test_duplicate_node(void **s)
{
    (void)s;
    static const uint32_t own[] = {VP_ID_TORQUE, VP_ID_HB(VP_NODE_FW), VP_ID_STATUS,
                                   VP_ID_FRESH(VP_NODE_FW)};
    for (size_t i = 0; i < sizeof own / sizeof own[0]; i++) {
        init(0x22222222u);
        vp_can_frame_t f = start_frame(&L.tool_fv);
        fz_loop_add(&L, &f);
        ticks(1000);
        assert_int_equal(L.fw.state, VP_ST_SPINUP);
        vp_can_frame_t d;
        memset(&d, 0, sizeof d);
        d.id = own[i];
        d.dlc = own[i] == VP_ID_HB(VP_NODE_FW) ? 1u : 8u;
        /* not byte for byte one of ours (that would be an echo, see test_own_echo): a second
         * node's heartbeat in another NMT state */
        d.data[0] = VP_NMT_PREOP;
        fz_loop_add(&L, &d);
        ticks(1);
        assert_int_equal(L.fw.state, VP_ST_FAULT);
        assert_int_equal(L.fw.fault, VP_FLT_DUP_NODE);
        assert_int_equal(L.fw.dup_frames, 1u);
        vp_torque_t t;
        assert_int_equal(vp_decode_torque_fv(sent(VP_ID_TORQUE), L.bound_token, L.p_token, &t),
                         VP_OK);
        assert_true(t.cnm[0] == 0 && t.cnm[1] == 0 && (t.flags & 0x30u) == 0u);
        fz_loop_cmd(&L, VP_CMD_RESET, 0, 0, 0, 0);
        ticks(1);
        assert_int_equal(L.fw.state, VP_ST_IDLE);
    }
}

/* a copy of one of the controller's own last frames come back (netem duplicating on a looping
 * bus): an echo, counted and dropped, the run goes on; the same id with other bytes is a second
 * sender all the same */
static void test_own_echo(void **s)
{
    (void)s;
    init(0x22222222u);
    vp_can_frame_t f = start_frame(&L.tool_fv);
    fz_loop_add(&L, &f);
    ticks(1000);
    assert_int_equal(L.fw.state, VP_ST_SPINUP);
    const vp_can_frame_t torque = *sent(VP_ID_TORQUE);
    ticks(1);
    const vp_can_frame_t status_or_torque = L.tx[0];
    fz_loop_add(&L, &torque); /* the TORQUE of one tick ago */
    fz_loop_add(&L, &status_or_torque);
    ticks(1);
    assert_int_equal(L.fw.state, VP_ST_SPINUP);
    assert_int_equal(L.fw.echoes, 2u);
    assert_int_equal(L.fw.dup_frames, 0u);
    vp_can_frame_t other = torque;
    other.data[0] ^= 0x01u; /* another sender's TORQUE */
    fz_loop_add(&L, &other);
    ticks(1);
    assert_int_equal(L.fw.state, VP_ST_FAULT);
    assert_int_equal(L.fw.fault, VP_FLT_DUP_NODE);
    assert_int_equal(L.fw.dup_frames, 1u);
    assert_int_equal(L.fw.echoes, 2u);
}

/* the old protocol, for replays of recordings made before freshness: plain CMD accepted,
 * TORQUE with its plain CRC, no FRESH frame, ACK byte 5 zero */
static void test_legacy(void **s)
{
    (void)s;
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    assert_int_equal(fz_loop_init(&L, &p), 0);
    vp_fw_set_legacy(&L.fw, true);
    ticks(2);
    assert_false(L.tool_knows_fv);
    vp_ack_t a;
    assert_true(plain_start(5, &a) && a.result == VP_ACK_APPLIED && a.fv_next == 0u);
    vp_torque_t t;
    assert_int_equal(vp_decode_torque(sent(VP_ID_TORQUE), &t), VP_OK);
    for (int k = 0; k < 300; k++) {
        ticks(1);
        assert_null(sent(VP_ID_FRESH(VP_NODE_FW)));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fresh_start_applied),
        cmocka_unit_test(test_other_boot_refused),
        cmocka_unit_test(test_replay_same_boot),
        cmocka_unit_test(test_plain_cmd_not_fresh),
        cmocka_unit_test(test_sdo_download_sealed),
        cmocka_unit_test(test_torque_sealed_for_epoch),
        cmocka_unit_test(test_duplicate_node),
        cmocka_unit_test(test_own_echo),
        cmocka_unit_test(test_legacy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
