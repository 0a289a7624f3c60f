/* firmware core: state machine, every fault -> zero torque + fault code + EMCY, bad frames
 * rejected and counted, SDO read/write/abort. Synthetic plant frames, no model. */
#include "vp/fw.h"
#include "vp/vpmath.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

typedef struct {
    vp_fw_t fw;
    uint32_t t_us;
    uint8_t ctr;      /* SYNC counter */
    uint8_t cmd_ctr;  /* the counter nibble of the last CMD sealed */
    unsigned pending; /* commands sealed since the last step (each takes the next counter) */
    double pos[2];    /* counts */
    double vel;       /* counts per tick, both channels */
    bool send_enc, send_sync, send_hb, acc, acc_drop;
    uint8_t enc_flags;
    vp_can_frame_t extra[8];
    size_t nextra;
    /* outputs of the last step */
    vp_can_frame_t tx[VP_FW_TX_MAX];
    size_t ntx;
    vp_torque_t tq;
    bool tq_seen;
    vp_emcy_t emcy;
    unsigned n_emcy;
    vp_status_t st;
    vp_sdo_t sdo;
    bool sdo_seen;
    vp_ack_t ack; /* the last ACK */
    unsigned n_ack;
} sim_t;

static sim_t S;

static void sim_init(const vp_fw_params_t *p)
{
    memset(&S, 0, sizeof S);
    vp_fw_params_t d;
    if (!p) {
        vp_fw_params_default(&d);
        p = &d;
    }
    assert_int_equal(vp_fw_init(&S.fw, p), 0);
    S.send_enc = S.send_sync = S.send_hb = true;
    S.pos[0] = 16777216.0 - 100.0;
    S.pos[1] = 1000.0;
}

static void add(const vp_can_frame_t *f)
{
    S.extra[S.nextra++] = *f;
}

/* the freshness value the next command must carry: the tool side of these tests reads the
 * controller's (a tool learns it from FRESH and ACK), counting what it sealed but not sent */
static vp_fv_t next_fv(void)
{
    vp_fv_t fv = S.fw.fv;
    fv.counter = (uint16_t)(fv.counter + S.pending++);
    return fv;
}

static void add_cmd(const vp_cmd_t *m)
{
    vp_can_frame_t f;
    const vp_fv_t fv = next_fv();
    vp_encode_cmd_fv(m, &fv, &f);
    S.cmd_ctr = (uint8_t)(fv.counter & 0x0Fu);
    add(&f);
}

static void tick(void)
{
    vp_can_frame_t rx[16];
    size_t n = 0;
    vp_can_frame_t f;
    if (S.send_hb && S.t_us % 100000u == 0u) {
        vp_hb_t hb = {VP_NODE_PLANT, VP_NMT_OPERATIONAL};
        vp_encode_hb(&hb, &rx[n++]);
    }
    bool acc = S.acc && (S.ctr % 2u == 0u);
    if (S.send_sync) {
        vp_sync_t sy = {S.ctr, (uint8_t)(acc ? VP_SYNC_F_ACC : 0u)};
        vp_encode_sync(&sy, &rx[n++]);
    }
    if (acc && S.send_sync && !S.acc_drop) {
        vp_acc_t a = {{100, -100}, S.ctr, 0u};
        vp_encode_acc(&a, &rx[n++]);
    }
    if (S.send_enc) {
        vp_enc_t e = {0};
        e.count[0] = (uint32_t)(int64_t)floor(S.pos[0]) & 0xFFFFFFu;
        e.count[1] = (uint32_t)(int64_t)floor(S.pos[1]) & 0xFFFFFFu;
        e.counter = S.ctr;
        e.flags = S.enc_flags;
        vp_encode_enc(&e, &f);
        rx[n++] = f;
    }
    for (size_t i = 0; i < S.nextra; i++) {
        rx[n++] = S.extra[i];
    }
    S.nextra = 0;
    S.pending = 0;
    S.ntx = vp_fw_step(&S.fw, S.t_us, rx, n, S.tx, VP_FW_TX_MAX);
    S.tq_seen = false;
    S.sdo_seen = false;
    for (size_t i = 0; i < S.ntx; i++) {
        const vp_can_frame_t *o = &S.tx[i];
        if (o->id == VP_ID_TORQUE) {
            assert_int_equal(vp_decode_torque_fv(o, S.fw.fv.token, S.fw.plant_token, &S.tq), VP_OK);
            for (size_t k = i + 1u; k < S.ntx; k++) { /* ahead of higher ids (fw_tx.c) */
                assert_true(S.tx[k].id > VP_ID_TORQUE && S.tx[k].id != VP_ID_FRESH(VP_NODE_FW));
            }
            assert_int_equal(S.tq.counter, S.ctr);
            S.tq_seen = true;
        } else if (o->id == VP_ID_EMCY(VP_NODE_FW)) {
            assert_int_equal(vp_decode_emcy(o, &S.emcy), VP_OK);
            S.n_emcy++;
        } else if (o->id == VP_ID_STATUS) {
            assert_int_equal(vp_decode_status(o, &S.st), VP_OK);
        } else if (o->id == VP_ID_SDO_TX(VP_NODE_FW)) {
            assert_int_equal(vp_decode_sdo(o, false, &S.sdo), VP_OK);
            S.sdo_seen = true;
        } else if (o->id == VP_ID_ACK) {
            assert_int_equal(vp_decode_ack(o, &S.ack), VP_OK);
            S.n_ack++;
        }
    }
    if (S.send_sync) {
        S.ctr = (uint8_t)((S.ctr + 1u) & 0x0Fu);
    }
    S.pos[0] += S.vel;
    S.pos[1] += S.vel;
    S.t_us += 1000u;
}

static void ticks(int n)
{
    for (int i = 0; i < n; i++) {
        tick();
    }
}

static void cmd(uint8_t c, uint8_t flags, float omega, float gamma)
{
    vp_cmd_t m = {c, 0u, vp_sat_i16(omega * 100.0f), vp_sat_i16(gamma * 100.0f), 0u, flags};
    add_cmd(&m);
}

static void test_boot_and_transitions(void **s)
{
    (void)s;
    sim_init(NULL);
    tick();
    /* boot-up heartbeat is the very first frame */
    assert_true(S.ntx >= 2u);
    assert_int_equal(S.tx[0].id, VP_ID_HB(VP_NODE_FW));
    assert_int_equal(S.tx[0].data[0], VP_NMT_BOOTUP);
    assert_int_equal(S.fw.state, VP_ST_IDLE); /* first ENC: estimator valid */
    assert_true(S.tq_seen);
    assert_int_equal(S.tq.cnm[0], 0);
    assert_int_equal(S.tq.flags, 0);
    ticks(30);
    assert_int_equal(S.st.state, VP_ST_IDLE);
    /* START -> SPINUP, drives enabled */
    cmd(VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.25f, 0.0f);
    tick();
    assert_int_equal(S.fw.state, VP_ST_SPINUP);
    assert_int_equal(S.tq.flags, VP_TQ_F_EN2 | VP_TQ_F_EN3);
    ticks(5);
    /* the cranks do not move here: the master pushes forward */
    assert_true(S.fw.tau[VP_FW_CH3] > 0.0f);
    /* STOP -> STOPPING -> IDLE once the ramp is at 0 and the cranks stand */
    cmd(VP_CMD_STOP, 0u, 0.0f, 0.0f);
    tick();
    assert_int_equal(S.fw.state, VP_ST_STOPPING);
    ticks(20);
    assert_int_equal(S.fw.state, VP_ST_IDLE);
    assert_int_equal(S.tq.cnm[0], 0);
    assert_int_equal(S.tq.cnm[1], 0);
    assert_int_equal(S.tq.flags, 0);
    /* START while in FAULT is ignored; RESET -> IDLE; START works again */
    S.enc_flags = VP_ENC_F_FAULT2;
    tick();
    assert_int_equal(S.fw.state, VP_ST_FAULT);
    S.enc_flags = 0;
    cmd(VP_CMD_START, 0u, 0.0f, 0.0f);
    tick();
    assert_int_equal(S.fw.state, VP_ST_FAULT);
    cmd(VP_CMD_RESET, 0u, 0.0f, 0.0f);
    tick();
    assert_int_equal(S.fw.state, VP_ST_IDLE);
    assert_int_equal(S.fw.fault, VP_FLT_NONE);
    cmd(VP_CMD_START, 0u, 0.0f, 0.0f);
    tick();
    assert_int_equal(S.fw.state, VP_ST_SPINUP);
    /* out-of-range CMD is rejected and counted, not acted upon */
    uint32_t rng = S.fw.rx.bad_range;
    cmd(VP_CMD_SET, VP_CMD_F_OMEGA, 300.0f, 0.0f);
    tick();
    assert_int_equal(S.fw.rx.bad_range, rng + 1u);
    assert_true(S.fw.p.omega_ref < 100.0f);
}

/* brings the core to SPINUP with enabled drives (parameters p, NULL: defaults) */
static void running_with(const vp_fw_params_t *p)
{
    sim_init(p);
    ticks(20);
    cmd(VP_CMD_START, 0u, 0.0f, 0.0f);
    ticks(5);
    assert_int_equal(S.fw.state, VP_ST_SPINUP);
}

static void running(void)
{
    running_with(NULL);
}

static void expect_fault(uint8_t code, uint16_t emcy_code)
{
    assert_int_equal(S.fw.state, VP_ST_FAULT);
    assert_int_equal(S.fw.fault, code);
    assert_true(S.fw.faults & (1u << (code - 1u)));
    assert_true(S.n_emcy >= 1u);
    assert_int_equal(S.emcy.vp_fault, code);
    assert_int_equal(S.emcy.code, emcy_code);
    assert_true(S.fw.tau[0] == 0.0f && S.fw.tau[1] == 0.0f);
    if (S.send_sync) {
        tick();
        assert_true(S.tq_seen);
        assert_int_equal(S.tq.cnm[0], 0);
        assert_int_equal(S.tq.cnm[1], 0);
        assert_int_equal(S.tq.flags, 0);
    }
    ticks(25);
    assert_int_equal(S.st.fault, code);
    assert_int_equal(S.st.state, VP_ST_FAULT);
    /* only a RESET leaves FAULT */
    unsigned n = S.n_emcy;
    ticks(5);
    assert_int_equal(S.n_emcy, n); /* EMCY once per fault entry */
}

static void test_fault_sync_timeout(void **s)
{
    (void)s;
    running();
    S.send_sync = S.send_enc = false;
    ticks(12);
    expect_fault(VP_FLT_SYNC_TIMEOUT, VP_EMCY_COMM);
}

static void test_fault_sensor_timeout(void **s)
{
    (void)s;
    running();
    S.send_enc = false;
    ticks(9);
    assert_int_equal(S.fw.state, VP_ST_SPINUP); /* missing samples are held briefly */
    ticks(3);
    expect_fault(VP_FLT_SENSOR_TIMEOUT, VP_EMCY_COMM);
}

static void test_fault_acc_timeout(void **s)
{
    (void)s;
    running();
    S.acc = true;
    ticks(20);
    assert_int_equal(S.fw.state, VP_ST_SPINUP);
    /* SYNC keeps announcing ACC, none arrives: 50 ms allowed */
    S.acc_drop = true;
    ticks(45);
    assert_int_equal(S.fw.state, VP_ST_SPINUP);
    ticks(10);
    expect_fault(VP_FLT_SENSOR_TIMEOUT, VP_EMCY_COMM);
}

static void test_fault_e2e_rate(void **s)
{
    (void)s;
    running();
    /* 25 corrupted CMD frames within one 100 ms window */
    for (int i = 0; i < 5; i++) {
        for (int k = 0; k < 5; k++) {
            vp_cmd_t m = {VP_CMD_STOP, 0u, 0, 0, (uint8_t)k, 0u};
            add_cmd(&m);
            S.extra[S.nextra - 1u].data[7] ^= 0xFFu;
        }
        tick();
        assert_int_equal(S.fw.state, VP_ST_SPINUP); /* never acted upon */
    }
    assert_true(S.fw.rx.bad_auth >= 25u); /* a CMD's CRC is its freshness check */
    ticks(110);
    expect_fault(VP_FLT_E2E_RATE, VP_EMCY_PROTOCOL);
}

static void test_fault_overspeed(void **s)
{
    (void)s;
    running();
    S.vel = 160.0 * 16384.0 / (2.0 * M_PI) * 1e-3; /* 160 rad/s */
    ticks(40);
    expect_fault(VP_FLT_OVERSPEED, VP_EMCY_DEVICE);
}

static void test_fault_plant_hb(void **s)
{
    (void)s;
    running();
    S.send_hb = false;
    ticks(300);
    assert_int_equal(S.fw.state, VP_ST_SPINUP);
    ticks(100);
    expect_fault(VP_FLT_PLANT_HB, VP_EMCY_HEARTBEAT);
}

static void test_fault_encoder_and_drive(void **s)
{
    (void)s;
    running();
    S.enc_flags = VP_ENC_F_FAULT3;
    tick();
    expect_fault(VP_FLT_ENCODER, VP_EMCY_DEVICE);
    running();
    vp_emcy_t em = {VP_NODE_PLANT, VP_EMCY_COMM, VP_EMCY_REG_GENERIC | VP_EMCY_REG_COMM,
                    VP_FLT_DRIVE_WDG, 0u};
    vp_can_frame_t f;
    vp_encode_emcy(&em, &f);
    add(&f);
    tick();
    expect_fault(VP_FLT_DRIVE_WDG, VP_EMCY_DEVICE);
}

/* LOCKED, then gamma pushed 20 deg off and held there (no drive could hold it) */
static void lock_and_slip(float tlim_min_nm)
{
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    p.tlim_min_nm = tlim_min_nm;
    running_with(&p);
    S.fw.state = VP_ST_LOCKED;     /* reached in the closed-loop tests */
    for (int i = 0; i < 10; i++) { /* gamma was -1100 counts; move it at a plausible rate */
        S.pos[0] += (1100.0 + 16384.0 * 20.0 / 360.0) / 10.0;
        tick();
    }
    ticks(140);
    assert_int_equal(S.fw.state, VP_ST_LOCKED);
    ticks(60);
}

static void test_fault_lock_lost(void **s)
{
    (void)s;
    /* the loop asked for no more than the drives can give (the lack threshold out of reach):
     * the lock is lost for another reason -> LOCK_LOST */
    lock_and_slip(1000.0f);
    expect_fault(VP_FLT_LOCK_LOST, VP_EMCY_DEVICE);
    /* the same push with the lack counted: before gamma left lock_lost_deg the slave asked
     * beyond what both drives together give -> TORQUE_LIMIT, the EMCY info names the slave */
    lock_and_slip(1.0f);
    expect_fault(VP_FLT_TORQUE_LIMIT, VP_EMCY_DEVICE);
    vp_tlim_info_t ti;
    vp_tlim_info_unpack(S.emcy.info, &ti);
    assert_int_equal(ti.drive, 2);
    assert_true(ti.lack_nm > 1.0f);
    assert_int_equal(S.fw.tlim.drive, 2);
}

/* Encoder counts that jump by more than a crank can turn in one tick (plant replaced, counter
 * reset): with the drives on an ENCODER fault; idle, the estimators are re-seeded and counted.
 * After a data gap (SYNC timeout) the estimators start again from the next sample. */
static void test_encoder_jump(void **s)
{
    (void)s;
    sim_init(NULL);
    ticks(20);
    assert_int_equal(S.fw.state, VP_ST_IDLE);
    S.pos[1] += 5e6;
    ticks(3);
    assert_int_equal(S.fw.state, VP_ST_IDLE);
    assert_int_equal(S.fw.enc_jumps, 1u);
    assert_true(fabsf(S.fw.omega[0]) < 1.0f && fabsf(S.fw.omega[1]) < 1.0f);
    float v = 0.0f;
    uint16_t di = VP_FW_OD_DIAG;
    while (vp_fw_od_name(di) && strcmp(vp_fw_od_name(di), "enc_jumps") != 0) {
        di++;
    }
    assert_non_null(vp_fw_od_name(di));
    assert_int_equal(vp_fw_od_read(&S.fw, di, 0u, &v), 0u);
    assert_true(v == 1.0f);
    /* below the limit: real motion, no jump (a step of 700 counts = 268 rad/s for one tick) */
    S.pos[0] += 700.0;
    tick();
    assert_int_equal(S.fw.enc_jumps, 1u);
    ticks(200);
    /* drives on: a jump is an encoder fault */
    running();
    S.pos[0] += 4e6;
    tick();
    assert_int_equal(S.fw.enc_jumps, 1u);
    expect_fault(VP_FLT_ENCODER, VP_EMCY_DEVICE);
    /* data gap: estimators invalidated, no speed carried over the gap */
    running();
    S.send_sync = S.send_enc = false;
    ticks(12);
    expect_fault(VP_FLT_SYNC_TIMEOUT, VP_EMCY_COMM);
    assert_false(S.fw.est[0].valid || S.fw.est[1].valid);
    S.send_sync = S.send_enc = true;
    S.pos[0] += 3e6; /* e.g. a restarted plant with other counts */
    ticks(30);
    assert_int_equal(S.fw.enc_jumps, 0u); /* re-seeded, not a jump */
    assert_true(fabsf(S.fw.omega[0]) < 1.0f && fabsf(S.fw.omega[1]) < 1.0f);
    cmd(VP_CMD_RESET, 0u, 0.0f, 0.0f);
    tick();
    assert_int_equal(S.fw.state, VP_ST_IDLE);
}

static void test_bad_frames(void **s)
{
    (void)s;
    sim_init(NULL);
    ticks(3);
    vp_rx_stats_t r0 = S.fw.rx;
    int64_t pos0 = S.fw.est[0].pos;
    vp_can_frame_t f;
    /* wrong DLC SYNC */
    vp_sync_t sy = {S.ctr, 0u};
    vp_encode_sync(&sy, &f);
    f.dlc = 3;
    add(&f);
    /* ENC with a bad CRC and a huge count jump: must not move the estimate */
    vp_enc_t e = {{12345u, 54321u}, (uint8_t)((S.ctr + 15u) & 0xFu), 0u, 0u};
    vp_encode_enc(&e, &f);
    f.data[0] ^= 1u;
    add(&f);
    /* RTR frame */
    vp_encode_sync(&sy, &f);
    f.flags = VP_CAN_F_RTR;
    add(&f);
    /* an unknown identifier */
    memset(&f, 0, sizeof f);
    f.id = 0x123u;
    f.dlc = 2;
    add(&f);
    tick();
    /* the extra frames come after this tick's ENC: the stale ENC (old counter) */
    e.counter = (uint8_t)((S.ctr + 10u) & 0xFu);
    e.count[0] = 999u;
    vp_encode_enc(&e, &f);
    add(&f);
    tick();
    assert_int_equal(S.fw.rx.bad_dlc, r0.bad_dlc + 1u);
    assert_int_equal(S.fw.rx.bad_crc, r0.bad_crc + 1u);
    assert_int_equal(S.fw.rx.bad_format, r0.bad_format + 1u);
    assert_int_equal(S.fw.rx.bad_id, r0.bad_id + 1u);
    assert_true(S.fw.rx.stale + S.fw.rx.repeated > r0.stale + r0.repeated);
    assert_true(llabs(S.fw.est[0].pos - pos0) < 10);
    /* a repeated SYNC counter and a skipped one */
    r0 = S.fw.rx;
    uint8_t c = S.ctr;
    S.ctr = (uint8_t)((c + 15u) & 0xFu); /* repeat of the last one */
    tick();
    assert_int_equal(S.fw.rx.repeated, r0.repeated + 1u);
    assert_true(vp_rx_stats_rejected(&S.fw.rx) > vp_rx_stats_rejected(&r0));
    /* a skipped one: SYNCs were lost; this one is valid and fresh, so it is accepted (its
     * tick runs, the sample is used) and the loss is counted; the PLL bridges the gap */
    r0 = S.fw.rx;
    uint32_t lost0 = S.fw.sync_lost, el0 = S.fw.enc_lost, t0 = S.fw.ticks;
    S.ctr = (uint8_t)((S.ctr + 3u) & 0xFu); /* SYNCs ctr+1 .. ctr+3 lost */
    S.t_us += 3000u;
    S.pos[0] += 3 * S.vel;
    S.pos[1] += 3 * S.vel;
    tick();
    assert_int_equal(S.fw.rx.skipped, r0.skipped);
    assert_int_equal(vp_rx_stats_rejected(&S.fw.rx), vp_rx_stats_rejected(&r0));
    assert_int_equal(S.fw.sync_lost, lost0 + 3u);
    assert_int_equal(S.fw.ticks, t0 + 1u);
    assert_true(S.fw.enc_lost >= el0 + 3u);
    assert_int_equal(S.fw.state, VP_ST_IDLE);
}

static void sdo(uint8_t cs, uint16_t idx, uint8_t sub, uint32_t data)
{
    vp_sdo_t m = {VP_NODE_FW, cs, idx, sub, data};
    vp_can_frame_t f;
    if ((cs & 0xE0u) == 0x20u && sub == 0u) { /* a download: sealed (the sub-index byte) */
        const vp_fv_t fv = next_fv();
        vp_encode_sdo_fv(&m, &fv, &f);
    } else {
        vp_encode_sdo(&m, true, &f);
    }
    add(&f);
    tick();
    assert_true(S.sdo_seen);
    assert_int_equal(S.sdo.index, idx);
    assert_int_equal(S.sdo.sub, f.data[3]);
}

static uint16_t idx_of(const char *name)
{
    for (uint16_t i = VP_FW_OD_PARAM; i < VP_FW_OD_PARAM + 0x100u; i++) {
        if (vp_fw_od_name(i) && strcmp(vp_fw_od_name(i), name) == 0) {
            return i;
        }
    }
    fail();
    return 0;
}

static void test_sdo(void **s)
{
    (void)s;
    sim_init(NULL);
    ticks(3);
    /* read a parameter */
    sdo(VP_SDO_CCS_UPLOAD, idx_of("omega_ref"), 0, 0);
    assert_int_equal(S.sdo.cs, VP_SDO_SCS_UPLOAD_4);
    assert_true(fabsf(vp_u2f(S.sdo.data) - 94.2477796f) < 1e-4f);
    /* write, read back */
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("gamma_ref_deg"), 0, vp_f2u(45.0f));
    assert_int_equal(S.sdo.cs, VP_SDO_SCS_DOWNLOAD_OK);
    sdo(VP_SDO_CCS_UPLOAD, idx_of("gamma_ref_deg"), 0, 0);
    assert_true(vp_u2f(S.sdo.data) == 45.0f);
    /* integer parameters travel as integers (UNSIGNED32): exact beyond 2^24, where a REAL32
     * loses single counts; the bits of a REAL32 are a huge integer, out of range */
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("orbit_revs"), 0, 8u);
    assert_int_equal(S.sdo.cs, VP_SDO_SCS_DOWNLOAD_OK);
    assert_int_equal(S.fw.p.orbit_revs, 8u);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("orbit_revs"), 0, vp_f2u(8.0f));
    assert_int_equal(S.sdo.cs, VP_SDO_ABORT);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_RANGE);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("spinup_timeout_us"), 0, 20000001u);
    assert_int_equal(S.sdo.cs, VP_SDO_SCS_DOWNLOAD_OK);
    assert_int_equal(S.fw.p.spinup_timeout_us, 20000001u);
    sdo(VP_SDO_CCS_UPLOAD, idx_of("spinup_timeout_us"), 0, 0);
    assert_int_equal(S.sdo.data, 20000001u);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("spinup_timeout_us"), 0, 600000001u); /* max 6e8 */
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_RANGE);
    /* INTEGER32: negative offsets as two's complement */
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("enc_offset[0]"), 0, (uint32_t)-16777215);
    assert_int_equal(S.sdo.cs, VP_SDO_SCS_DOWNLOAD_OK);
    assert_int_equal(S.fw.p.enc_offset[0], -16777215);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("enc_offset[0]"), 0, (uint32_t)-16777217);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_RANGE);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("enc_offset[0]"), 0, 0u);
    /* out of range, NaN, and a stability violation */
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("count_bits"), 0, 40u);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_RANGE);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("tau_max"), 0, vp_f2u(NAN));
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_RANGE);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("pll_bw"), 0, vp_f2u(600.0f));
    assert_int_equal(S.sdo.cs, VP_SDO_ABORT);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_RANGE);
    assert_true(S.fw.p.pll_bw == 300.0f);
    /* diagnostics: readable, read-only */
    sdo(VP_SDO_CCS_UPLOAD, VP_FW_OD_DIAG + 0u, 0, 0);
    assert_int_equal(S.sdo.cs, VP_SDO_SCS_UPLOAD_4);
    assert_int_equal(S.sdo.data, VP_ST_IDLE);         /* a counter or state: an integer */
    sdo(VP_SDO_CCS_UPLOAD, VP_FW_OD_DIAG + 3u, 0, 0); /* rx_ok */
    assert_true(S.sdo.data > 5u && S.sdo.data <= S.fw.rx.ok);
    sdo(VP_SDO_CCS_DOWNLOAD, VP_FW_OD_DIAG + 0u, 0, 3u);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_READONLY);
    /* unknown objects and subindices */
    sdo(VP_SDO_CCS_UPLOAD, 0x3000u, 0, 0);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_NO_OBJECT);
    sdo(VP_SDO_CCS_UPLOAD, idx_of("omega_ref"), 1, 0);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_NO_OBJECT);
    sdo(VP_SDO_CCS_DOWNLOAD, 0x2FFFu, 0, 0);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_NO_OBJECT);
    /* wrong size and unknown command specifier */
    sdo(VP_SDO_CCS_DOWNLOAD_2, idx_of("omega_ref"), 0, 0);
    assert_int_equal(S.sdo.data, VP_FW_SDO_ABORT_TYPE);
    sdo(0xE0u, idx_of("omega_ref"), 0, 0);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_CS);
    /* structural parameters are locked while running, gains and targets are not */
    cmd(VP_CMD_START, 0u, 0.0f, 0.0f);
    tick();
    assert_int_equal(S.fw.state, VP_ST_SPINUP);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("count_bits"), 0, 32u);
    assert_int_equal(S.sdo.data, VP_SDO_ABORT_STATE);
    sdo(VP_SDO_CCS_DOWNLOAD, idx_of("phase_kp"), 0, vp_f2u(900.0f));
    assert_int_equal(S.sdo.cs, VP_SDO_SCS_DOWNLOAD_OK);
    assert_true(S.fw.p.phase_kp == 900.0f);
    /* SDO for another node is not answered */
    vp_sdo_t m = {5u, VP_SDO_CCS_UPLOAD, idx_of("omega_ref"), 0, 0};
    vp_can_frame_t f;
    vp_encode_sdo(&m, true, &f);
    add(&f);
    tick();
    assert_false(S.sdo_seen);
}

/* one ACK per CMD received intact, with what was done and why not */
static void expect_ack(uint8_t code, uint8_t counter, uint8_t result, uint8_t state)
{
    assert_int_equal(S.n_ack, 1u);
    assert_int_equal(S.ack.cmd, code);
    assert_int_equal(S.ack.cmd_counter, counter);
    assert_int_equal(S.ack.result, result);
    assert_int_equal(S.ack.state, state);
    S.n_ack = 0;
}

static void test_cmd_ack(void **s)
{
    (void)s;
    sim_init(NULL);
    /* no encoder position yet (BOOT): START is not applied, "not ready" */
    S.send_enc = false;
    cmd(VP_CMD_START, VP_CMD_F_OMEGA, 94.25f, 0.0f);
    tick();
    expect_ack(VP_CMD_START, S.cmd_ctr, VP_ACK_NOT_READY, VP_ST_BOOT);
    assert_int_equal(S.fw.state, VP_ST_BOOT);
    S.send_enc = true;
    ticks(5);
    assert_int_equal(S.n_ack, 0u);
    /* STOP when idle: nothing to do; START: applied, SPINUP */
    cmd(VP_CMD_STOP, 0u, 0.0f, 0.0f);
    tick();
    expect_ack(VP_CMD_STOP, S.cmd_ctr, VP_ACK_NO_CHANGE, VP_ST_IDLE);
    cmd(VP_CMD_START, VP_CMD_F_OMEGA, 94.25f, 0.0f);
    tick();
    expect_ack(VP_CMD_START, S.cmd_ctr, VP_ACK_APPLIED, VP_ST_SPINUP);
    /* the same frame again within 100 ms: a repeat, not applied twice, answered again */
    vp_cmd_t m = {VP_CMD_SET, 0u, 0, 1000, 9u, VP_CMD_F_GAMMA};
    add_cmd(&m);
    const vp_can_frame_t f = S.extra[S.nextra - 1u];
    tick();
    const uint8_t c9 = S.cmd_ctr;
    expect_ack(VP_CMD_SET, c9, VP_ACK_APPLIED, VP_ST_SPINUP);
    uint32_t rep = S.fw.rx.repeated;
    add(&f);
    tick();
    expect_ack(VP_CMD_SET, c9, VP_ACK_APPLIED, VP_ST_SPINUP);
    assert_int_equal(S.fw.rx.repeated, rep + 1u);
    /* out of range: refused, with its reason */
    cmd(VP_CMD_SET, VP_CMD_F_OMEGA, 300.0f, 0.0f);
    tick();
    expect_ack(VP_CMD_SET, S.cmd_ctr, VP_ACK_REFUSED_RANGE, VP_ST_SPINUP);
    assert_true(S.fw.p.omega_ref < 100.0f);
    /* orbit mode, then a GammaRef without Mode: ambiguous */
    vp_cmd_t o = {VP_CMD_SET, VP_MODE_ORBIT, 0, 3000, 10u, VP_CMD_F_GAMMA | VP_CMD_F_MODE};
    add_cmd(&o);
    tick();
    expect_ack(VP_CMD_SET, S.cmd_ctr, VP_ACK_APPLIED, VP_ST_SPINUP);
    cmd(VP_CMD_SET, VP_CMD_F_GAMMA, 0.0f, 20.0f);
    tick();
    expect_ack(VP_CMD_SET, S.cmd_ctr, VP_ACK_AMBIGUOUS, VP_ST_SPINUP);
    /* a damaged CMD gets no answer (it is not known what it said) */
    cmd(VP_CMD_STOP, 0u, 0.0f, 0.0f);
    S.extra[S.nextra - 1].data[7] ^= 0xFFu;
    tick();
    assert_int_equal(S.n_ack, 0u);
    /* in FAULT: START refused with the state and fault; RESET applied */
    S.enc_flags = VP_ENC_F_FAULT2;
    tick();
    S.enc_flags = 0;
    assert_int_equal(S.fw.state, VP_ST_FAULT);
    cmd(VP_CMD_START, 0u, 0.0f, 0.0f);
    tick();
    expect_ack(VP_CMD_START, S.cmd_ctr, VP_ACK_REFUSED_STATE, VP_ST_FAULT);
    assert_int_equal(S.ack.fault, VP_FLT_ENCODER);
    assert_int_equal(S.fw.state, VP_ST_FAULT);
    cmd(VP_CMD_RESET, 0u, 0.0f, 0.0f);
    tick();
    expect_ack(VP_CMD_RESET, S.cmd_ctr, VP_ACK_APPLIED, VP_ST_IDLE);
}

static void test_tx_capacity(void **s)
{
    (void)s;
    sim_init(NULL);
    vp_can_frame_t rx[2], tx[2];
    vp_sync_t sy = {0u, 0u};
    vp_encode_sync(&sy, &rx[0]);
    vp_enc_t e = {{1u, 2u}, 0u, 0u, 0u};
    vp_encode_enc(&e, &rx[1]);
    /* first step wants HB + STATUS + ORBIT + LOOP + TORQUE; with 2 slots TORQUE survives */
    size_t n = vp_fw_step(&S.fw, 0u, rx, 2, tx, 2);
    assert_int_equal(n, 2u);
    assert_int_equal(tx[1].id, VP_ID_TORQUE);
    assert_true(S.fw.tx_dropped > 0u);
}

/* index of the first frame `id` of the last step, S.ntx when none */
static size_t tx_index(uint32_t id)
{
    size_t i = 0;
    while (i < S.ntx && S.tx[i].id != id) {
        i++;
    }
    return i;
}

/* a 100 ms step (HB, FRESH, STATUS, ORBIT, LOOP, SHAPE, SHAPEQ): TORQUE right behind FRESH and
 * ahead of the rest (tx_torque_first), or last with tx_torque_first = 0 */
static void test_tx_order(void **s)
{
    (void)s;
    for (uint32_t first = 0; first < 2u; first++) {
        vp_fw_params_t p;
        vp_fw_params_default(&p);
        p.tx_torque_first = first;
        running_with(&p);
        int k = 0;
        do {
            tick();
        } while (tx_index(VP_ID_ORBIT) == S.ntx && ++k < 200);
        assert_true(k < 200);
        const size_t tq = tx_index(VP_ID_TORQUE);
        assert_true(tq < S.ntx && tx_index(VP_ID_STATUS) < S.ntx);
        if (first) {
            assert_int_equal(tq, tx_index(VP_ID_FRESH(VP_NODE_FW)) + 1u);
            assert_true(tq < tx_index(VP_ID_STATUS) && tq < tx_index(VP_ID_ORBIT));
        } else {
            assert_int_equal(tq, S.ntx - 1u);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_boot_and_transitions),
        cmocka_unit_test(test_fault_sync_timeout),
        cmocka_unit_test(test_fault_sensor_timeout),
        cmocka_unit_test(test_fault_acc_timeout),
        cmocka_unit_test(test_fault_e2e_rate),
        cmocka_unit_test(test_fault_overspeed),
        cmocka_unit_test(test_fault_plant_hb),
        cmocka_unit_test(test_fault_encoder_and_drive),
        cmocka_unit_test(test_fault_lock_lost),
        cmocka_unit_test(test_encoder_jump),
        cmocka_unit_test(test_bad_frames),
        cmocka_unit_test(test_sdo),
        cmocka_unit_test(test_tx_capacity),
        cmocka_unit_test(test_cmd_ack),
        cmocka_unit_test(test_tx_order),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
