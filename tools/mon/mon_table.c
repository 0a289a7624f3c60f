/*
 * The vibrophase frame set as protocol/vibrophase.dbc describes it: message and signal names,
 * units, factors, cycle times and value tables, each message with the project's decoder
 * (vp_decode_*) giving the raw value of every signal. tests/tools/test_vp_mon_dbc.py reads
 * the DBC with canmatrix and checks this table (vp-mon --list) and the decoded values
 * (vp-mon --json) against it: one source of truth, the DBC, with the codec as the decoder.
 */
#include "mon.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* ---- value tables (DBC VAL_) ----------------------------------------------- */

static const mon_enum_t k_state[] = {{0, "BOOT"},     {1, "IDLE"},  {2, "SPINUP"}, {3, "LOCKED"},
                                     {4, "STOPPING"}, {5, "FAULT"}, {0, NULL}};
static const mon_enum_t k_fault[] = {{0, "NONE"},      {1, "SYNC_TIMEOUT"},  {2, "SENSOR_TIMEOUT"},
                                     {3, "E2E_RATE"},  {4, "OVERSPEED"},     {5, "LOCK_LOST"},
                                     {6, "PLANT_HB"},  {7, "ENCODER"},       {8, "PARAM"},
                                     {9, "DRIVE_WDG"}, {10, "TORQUE_LIMIT"}, {11, "DUP_NODE"},
                                     {0, NULL}};
static const mon_enum_t k_cmd[] = {{0, "NOP"},   {1, "START"}, {2, "STOP"},
                                   {3, "RESET"}, {4, "SET"},   {0, NULL}};
static const mon_enum_t k_result[] = {
    {0, "APPLIED"},       {1, "NO_CHANGE"}, {2, "REFUSED_STATE"}, {3, "NOT_READY"},
    {4, "REFUSED_RANGE"}, {5, "AMBIGUOUS"}, {6, "NOT_FRESH"},     {0, NULL}};
static const mon_enum_t k_mode[] = {{0, "PHASE"}, {1, "ORBIT"}, {2, "SHAPE"}, {0, NULL}};
static const mon_enum_t k_sense[] = {{0, "NONE"}, {1, "CCW"}, {2, "CW"}, {0, NULL}};
static const mon_enum_t k_target[] = {{0, "NONE"},    {1, "ZETA"},   {2, "LINE"},
                                      {3, "ELLIPSE"}, {4, "CIRCLE"}, {0, NULL}};
static const mon_enum_t k_nmt[] = {
    {0, "BOOTUP"}, {4, "STOPPED"}, {5, "OPERATIONAL"}, {127, "PRE_OPERATIONAL"}, {0, NULL}};
static const mon_enum_t k_emcy[] = {{0x0000, "NO_ERROR"}, {0x8100, "COMM"},   {0x8130, "HEARTBEAT"},
                                    {0x8200, "PROTOCOL"}, {0xFF00, "DEVICE"}, {0, NULL}};
static const mon_enum_t k_emcy_reg[] = {{0, "NONE"}, {0x11, "GENERIC_COMMUNICATION"}, {0, NULL}};
static const mon_enum_t k_sdo_abort[] = {
    {0x05040001, "ABORT_CS"},       {0x06070010, "ABORT_TYPE"},
    {0x06010002, "ABORT_READONLY"}, {0x06020000, "ABORT_NO_OBJECT"},
    {0x06090030, "ABORT_RANGE"},    {0x08000020, "ABORT_NOT_FRESH"},
    {0x08000022, "ABORT_STATE"},    {0, NULL}};
static const mon_enum_t k_sdo_req[] = {
    {0x22, "DOWNLOAD_NOSIZE"}, {0x27, "DOWNLOAD_3"}, {0x23, "DOWNLOAD_4"}, {0x2B, "DOWNLOAD_2"},
    {0x2F, "DOWNLOAD_1"},      {0x40, "UPLOAD"},     {0x80, "ABORT"},      {0, NULL}};
static const mon_enum_t k_sdo_rsp[] = {
    {0x43, "UPLOAD_4"}, {0x4F, "UPLOAD_1"}, {0x60, "DOWNLOAD_OK"}, {0x80, "ABORT"}, {0, NULL}};

/* ---- signals (DBC SG_, in the DBC's order) ----------------------------------- */

#define V(n, u, f)                                                                                 \
    {                                                                                              \
        n, u, f, NULL, MON_SIG_VALUE                                                               \
    }
#define E(n, t)                                                                                    \
    {                                                                                              \
        n, "", 1.0, t, MON_SIG_VALUE                                                               \
    }
#define CNT                                                                                        \
    {                                                                                              \
        "Counter", "", 1.0, NULL, MON_SIG_COUNTER                                                  \
    }
#define CRC                                                                                        \
    {                                                                                              \
        "CRC", "", 1.0, NULL, MON_SIG_CRC                                                          \
    }

static const mon_sig_t s_sync[] = {CNT, V("F_Acc", "", 1), V("F_Lockstep", "", 1), CRC};
/* ENC and ENCF: the two positions, then the same counter, flags and CRC */
#define ENC_TAIL                                                                                   \
    CNT, V("F_Index2", "", 1), V("F_Index3", "", 1), V("F_Fault2", "", 1), V("F_Fault3", "", 1), CRC
static const mon_sig_t s_enc[] = {V("Count2", "counts", 1), V("Count3", "counts", 1), ENC_TAIL};
/* ENCF: ENC's layout in 1/16 count (the place within the count in the low 4 bits) */
static const mon_sig_t s_encf[] = {V("Pos2", "counts", 0.0625), V("Pos3", "counts", 0.0625),
                                   ENC_TAIL};
static const mon_sig_t s_acc[] = {V("AccX", "g", 0.00048828125), V("AccY", "g", 0.00048828125), CNT,
                                  V("F_Sat", "", 1), CRC};
static const mon_sig_t s_disp[] = {V("DispX1", "mm", 0.001), V("DispY1", "mm", 0.001), CNT, CRC};
static const mon_sig_t s_torque[] = {V("Torque2", "Nm", 0.01), V("Torque3", "Nm", 0.01), CNT,
                                     V("F_En2", "", 1),        V("F_En3", "", 1),        CRC};
static const mon_sig_t s_status[] = {E("State", k_state),
                                     E("Fault", k_fault),
                                     V("Gamma", "deg", 0.01),
                                     V("Omega", "rad/s", 0.01),
                                     CNT,
                                     V("F_Enabled", "", 1),
                                     V("F_Shared", "", 1),
                                     V("F_Lack", "", 1),
                                     CRC};
static const mon_sig_t s_orbit[] = {V("AmpX", "mm", 0.001),
                                    V("AmpY", "mm", 0.001),
                                    V("Delta", "deg", 0.01),
                                    CNT,
                                    V("F_Valid", "", 1),
                                    V("F_NoDelta", "", 1),
                                    CRC};
static const mon_sig_t s_shape[] = {V("Major", "mm", 0.001),
                                    V("Minor", "mm", 0.001),
                                    V("Orient", "deg", 0.01),
                                    CNT,
                                    V("F_Valid", "", 1),
                                    V("F_Orient", "", 1),
                                    CRC};
static const mon_sig_t s_shapeq[] = {
    V("Ratio", "", 0.0001), V("H2", "", 0.0001), E("Sense", k_sense),   E("Target", k_target), CNT,
    V("F_Ratio", "", 1),    V("F_H2", "", 1),    V("F_Reached", "", 1), V("F_Best", "", 1),    CRC};
static const mon_sig_t s_loop[] = {
    V("GammaRef", "deg", 0.01), V("GammaErr", "deg", 0.001), V("Faults", "", 1),     CNT,
    V("F_Orbit", "", 1),        V("F_OrbitOk", "", 1),       V("F_OrbitSat", "", 1), CRC};
static const mon_sig_t s_ack[] = {E("Cmd", k_cmd),
                                  V("CmdCounter", "", 1),
                                  E("Result", k_result),
                                  E("State", k_state),
                                  E("Fault", k_fault),
                                  V("FvNext", "", 1),
                                  CNT,
                                  CRC};
static const mon_sig_t s_fresh_p[] = {V("Token", "", 1), V("BoundToken", "", 1), CNT,
                                      V("F_Boot", "", 1), CRC};
static const mon_sig_t s_fresh_f[] = {V("Token", "", 1), V("CmdCounterNext", "", 1), CNT,
                                      V("F_Boot", "", 1), CRC};
static const mon_sig_t s_cmd[] = {E("Cmd", k_cmd),
                                  E("Mode", k_mode),
                                  V("OmegaRef", "rad/s", 0.01),
                                  V("GammaRef", "deg", 0.01),
                                  CNT,
                                  V("F_Omega", "", 1),
                                  V("F_Gamma", "", 1),
                                  V("F_Mode", "", 1),
                                  CRC};
static const mon_sig_t s_hb[] = {E("NMT_State", k_nmt)};
static const mon_sig_t s_emcy[] = {E("ErrorCode", k_emcy), E("ErrorRegister", k_emcy_reg),
                                   E("VpFault", k_fault), V("Info", "", 1)};
static const mon_sig_t s_sdo_req[] = {E("CS", k_sdo_req), V("Index", "", 1), V("SubIndex", "", 1),
                                      V("Data", "", 1)};
static const mon_sig_t s_sdo_rsp[] = {E("CS", k_sdo_rsp), V("Index", "", 1), V("SubIndex", "", 1),
                                      E("Data", k_sdo_abort)};

/* ---- the freshness value, as the bus announces it (FRESH 0x2C1/0x2C2, ACK) ---------- */

/* TORQUE is sealed for the controller's boot and the plant's epoch, CMD for the controller's
 * boot and command counter (vp/proto.h "freshness"): the monitor decodes them with what it
 * heard last. One monitor per process. */
static vp_fv_t g_fv;
static uint32_t g_plant_token;

void mon_fv_hear(const vp_can_frame_t *f)
{
    vp_fresh_t fr;
    vp_ack_t a;
    if (vp_decode_fresh(f, &fr) == VP_OK) {
        if (fr.node == VP_NODE_FW) {
            g_fv.token = fr.token;
            g_fv.counter = fr.value;
        } else if (fr.node == VP_NODE_PLANT) {
            g_plant_token = fr.token;
        }
    } else if (f->id == VP_ID_ACK && vp_decode_ack(f, &a) == VP_OK) {
        g_fv.counter = vp_fv_counter_next(g_fv.counter, a.fv_next);
    }
}

void mon_fv_reset(void)
{
    memset(&g_fv, 0, sizeof g_fv);
    g_plant_token = 0;
}

/* ---- decoders: the codec's struct to the raw signal values ----------------------- */

static int64_t bit(uint8_t flags, uint8_t mask)
{
    return (flags & mask) ? 1 : 0;
}

static int64_t crc_of(const vp_can_frame_t *f)
{
    return f->dlc ? f->data[f->dlc - 1u] : 0;
}

static int dec_sync(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_sync_t m;
    vp_rc_t rc = vp_decode_sync(f, &m);
    if (rc == VP_OK) {
        r[0] = m.counter;
        r[1] = bit(m.flags, VP_SYNC_F_ACC);
        r[2] = bit(m.flags, VP_SYNC_F_LOCKSTEP);
        r[3] = crc_of(f);
    }
    return rc;
}

/* ENC and ENCF (the codec takes either id; the row's factor tells whole counts from 1/16) */
static int dec_enc(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_enc_t m;
    vp_rc_t rc = vp_decode_enc(f, &m);
    if (rc == VP_OK) {
        r[0] = m.count[0];
        r[1] = m.count[1];
        r[2] = m.counter;
        r[3] = bit(m.flags, VP_ENC_F_INDEX2);
        r[4] = bit(m.flags, VP_ENC_F_INDEX3);
        r[5] = bit(m.flags, VP_ENC_F_FAULT2);
        r[6] = bit(m.flags, VP_ENC_F_FAULT3);
        r[7] = crc_of(f);
    }
    return rc;
}

static int dec_acc(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_acc_t m;
    vp_rc_t rc = vp_decode_acc(f, &m);
    if (rc == VP_OK) {
        r[0] = m.raw[0];
        r[1] = m.raw[1];
        r[2] = m.counter;
        r[3] = bit(m.flags, VP_ACC_F_SAT);
        r[4] = crc_of(f);
    }
    return rc;
}

static int dec_disp(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_disp_t m;
    vp_rc_t rc = vp_decode_disp(f, &m);
    if (rc == VP_OK) {
        r[0] = m.um[0];
        r[1] = m.um[1];
        r[2] = m.counter;
        r[3] = crc_of(f);
    }
    return rc;
}

static int dec_torque(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_torque_t m;
    vp_rc_t rc = vp_decode_torque_fv(f, g_fv.token, g_plant_token, &m);
    if (rc == VP_E_AUTH && vp_decode_torque(f, &m) == VP_OK) {
        rc = VP_OK; /* a controller of the protocol before freshness (a recording of one) */
    } else if (rc == VP_E_AUTH && (g_fv.token == 0u || g_plant_token == 0u)) {
        /* a monitor that joined the bus has not heard both FRESH frames yet (they come every
         * 100 ms): the CRC cannot be checked; decoded unchecked rather than counted as damage */
        vp_can_frame_t g = *f;
        g.data[f->dlc - 1u] = vp_crc8(f->id, f->data, f->dlc - 1u);
        rc = vp_decode_torque(&g, &m);
    }
    if (rc == VP_OK) {
        r[0] = m.cnm[0];
        r[1] = m.cnm[1];
        r[2] = m.counter;
        r[3] = bit(m.flags, VP_TQ_F_EN2);
        r[4] = bit(m.flags, VP_TQ_F_EN3);
        r[5] = crc_of(f);
    }
    return rc;
}

static int dec_status(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_status_t m;
    vp_rc_t rc = vp_decode_status(f, &m);
    if (rc == VP_OK) {
        r[0] = m.state;
        r[1] = m.fault;
        r[2] = m.gamma_cdeg;
        r[3] = m.omega_crads;
        r[4] = m.counter;
        r[5] = bit(m.flags, VP_STATUS_F_ENABLED);
        r[6] = bit(m.flags, VP_STATUS_F_SHARED);
        r[7] = bit(m.flags, VP_STATUS_F_LACK);
        r[8] = crc_of(f);
    }
    return rc;
}

static int dec_orbit(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_orbit_t m;
    vp_rc_t rc = vp_decode_orbit(f, &m);
    if (rc == VP_OK) {
        r[0] = m.x_um;
        r[1] = m.y_um;
        r[2] = m.delta_cdeg;
        r[3] = m.counter;
        r[4] = bit(m.flags, VP_ORBIT_F_VALID);
        r[5] = bit(m.flags, VP_ORBIT_F_NODELTA);
        r[6] = crc_of(f);
    }
    return rc;
}

static int dec_shape(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_shape_t m;
    vp_rc_t rc = vp_decode_shape(f, &m);
    if (rc == VP_OK) {
        r[0] = m.major_um;
        r[1] = m.minor_um;
        r[2] = m.orient_cdeg;
        r[3] = m.counter;
        r[4] = bit(m.flags, VP_SHAPE_F_VALID);
        r[5] = bit(m.flags, VP_SHAPE_F_ORIENT);
        r[6] = crc_of(f);
    }
    return rc;
}

static int dec_shapeq(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_shapeq_t m;
    vp_rc_t rc = vp_decode_shapeq(f, &m);
    if (rc == VP_OK) {
        r[0] = m.ratio_e4;
        r[1] = m.h2_e4;
        r[2] = m.sense;
        r[3] = m.target;
        r[4] = m.counter;
        r[5] = bit(m.flags, VP_SHAPEQ_F_RATIO);
        r[6] = bit(m.flags, VP_SHAPEQ_F_H2);
        r[7] = bit(m.flags, VP_SHAPEQ_F_REACHED);
        r[8] = bit(m.flags, VP_SHAPEQ_F_BEST);
        r[9] = crc_of(f);
    }
    return rc;
}

static int dec_loop(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_loop_t m;
    vp_rc_t rc = vp_decode_loop(f, &m);
    if (rc == VP_OK) {
        r[0] = m.gamma_ref_cdeg;
        r[1] = m.gamma_err_mdeg;
        r[2] = m.faults;
        r[3] = m.counter;
        r[4] = bit(m.flags, VP_LOOP_F_ORBIT);
        r[5] = bit(m.flags, VP_LOOP_F_ORBIT_OK);
        r[6] = bit(m.flags, VP_LOOP_F_ORBIT_SAT);
        r[7] = crc_of(f);
    }
    return rc;
}

static int dec_cmd(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_cmd_t m;
    vp_rc_t rc = vp_decode_cmd_fv(f, &g_fv, &m);
    if (rc == VP_E_AUTH && vp_decode_cmd(f, &m) == VP_OK) {
        /* sealed the old way (plain E2E CRC intact): the protocol before freshness, or a tool
         * of it, which the controller answers ACK NOT_FRESH; shown as what it asks */
        rc = VP_OK;
    }
    if (rc == VP_OK) {
        r[0] = m.cmd;
        r[1] = m.mode;
        r[2] = m.omega_crads;
        r[3] = m.gamma_cdeg;
        r[4] = m.counter;
        r[5] = bit(m.flags, VP_CMD_F_OMEGA);
        r[6] = bit(m.flags, VP_CMD_F_GAMMA);
        r[7] = bit(m.flags, VP_CMD_F_MODE);
        r[8] = crc_of(f);
    }
    return rc;
}

static int dec_ack(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_ack_t m;
    vp_rc_t rc = vp_decode_ack(f, &m);
    if (rc == VP_OK) {
        r[0] = m.cmd;
        r[1] = m.cmd_counter;
        r[2] = m.result;
        r[3] = m.state;
        r[4] = m.fault;
        r[5] = m.fv_next;
        r[6] = m.counter;
        r[7] = crc_of(f);
    }
    return rc;
}

static int dec_fresh(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_fresh_t m;
    vp_rc_t rc = vp_decode_fresh(f, &m);
    if (rc == VP_OK) {
        r[0] = m.token;
        r[1] = m.value;
        r[2] = m.counter;
        r[3] = bit(m.flags, VP_FRESH_F_BOOT);
        r[4] = crc_of(f);
    }
    return rc;
}

static int dec_hb(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_hb_t m;
    vp_rc_t rc = vp_decode_hb(f, &m);
    if (rc == VP_OK) {
        r[0] = m.state;
    }
    return rc;
}

static int dec_emcy(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    vp_emcy_t m;
    vp_rc_t rc = vp_decode_emcy(f, &m);
    if (rc == VP_OK) {
        r[0] = m.code;
        r[1] = m.reg;
        r[2] = m.vp_fault;
        r[3] = m.info;
    }
    return rc;
}

static int dec_sdo(const vp_can_frame_t *f, bool to_server, int64_t r[MON_SIG_MAX])
{
    vp_sdo_t m;
    vp_rc_t rc = vp_decode_sdo(f, to_server, &m);
    if (rc == VP_OK) {
        r[0] = m.cs;
        r[1] = m.index;
        r[2] = m.sub;
        r[3] = m.data;
    }
    return rc;
}

static int dec_sdo_req(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    return dec_sdo(f, true, r);
}

static int dec_sdo_rsp(const vp_can_frame_t *f, int64_t r[MON_SIG_MAX])
{
    return dec_sdo(f, false, r);
}

/* ---- the messages (DBC BO_, in the DBC's order) --------------------------------- */

#define N(a) ((uint8_t)(sizeof(a) / sizeof((a)[0])))
#define P VP_NODE_PLANT
#define F VP_NODE_FW
#define T VP_NODE_TOOL

static const mon_msg_t k_msgs[] = {
    {VP_ID_SYNC, "SYNC", VP_DLC_SYNC, P, 1, MON_E2E_SEQ, N(s_sync), s_sync, dec_sync},
    {VP_ID_ENC, "ENC", VP_DLC_ENC, P, 1, MON_E2E_TICK, N(s_enc), s_enc, dec_enc},
    {VP_ID_ENCF, "ENCF", VP_DLC_ENCF, P, 1, MON_E2E_TICK, N(s_encf), s_encf, dec_enc},
    {VP_ID_ACC, "ACC", VP_DLC_ACC, P, 2, MON_E2E_TICK, N(s_acc), s_acc, dec_acc},
    {VP_ID_DISP, "DISP", VP_DLC_DISP, P, 0, MON_E2E_TICK, N(s_disp), s_disp, dec_disp},
    {VP_ID_TORQUE, "TORQUE", VP_DLC_TORQUE, F, 1, MON_E2E_TICK, N(s_torque), s_torque, dec_torque},
    {VP_ID_STATUS, "STATUS", VP_DLC_STATUS, F, 20, MON_E2E_SEQ, N(s_status), s_status, dec_status},
    {VP_ID_ORBIT, "ORBIT", VP_DLC_ORBIT, F, 100, MON_E2E_SEQ, N(s_orbit), s_orbit, dec_orbit},
    {VP_ID_SHAPE, "SHAPE", VP_DLC_SHAPE, F, 100, MON_E2E_SEQ, N(s_shape), s_shape, dec_shape},
    {VP_ID_SHAPEQ, "SHAPEQ", VP_DLC_SHAPEQ, F, 100, MON_E2E_SEQ, N(s_shapeq), s_shapeq, dec_shapeq},
    {VP_ID_LOOP, "LOOP", VP_DLC_LOOP, F, 100, MON_E2E_SEQ, N(s_loop), s_loop, dec_loop},
    {VP_ID_ACK, "ACK", VP_DLC_ACK, F, 0, MON_E2E_SEQ, N(s_ack), s_ack, dec_ack},
    {VP_ID_FRESH(P), "FRESH_PLANT", VP_DLC_FRESH, P, 100, MON_E2E_SEQ, N(s_fresh_p), s_fresh_p,
     dec_fresh},
    {VP_ID_FRESH(F), "FRESH_FW", VP_DLC_FRESH, F, 100, MON_E2E_SEQ, N(s_fresh_f), s_fresh_f,
     dec_fresh},
    {VP_ID_CMD, "CMD", VP_DLC_CMD, T, 0, MON_E2E_CRC, N(s_cmd), s_cmd, dec_cmd},
    {VP_ID_HB(P), "HB_PLANT", VP_DLC_HB, P, 100, MON_E2E_NONE, N(s_hb), s_hb, dec_hb},
    {VP_ID_HB(F), "HB_FW", VP_DLC_HB, F, 100, MON_E2E_NONE, N(s_hb), s_hb, dec_hb},
    {VP_ID_HB(T), "HB_TOOL", VP_DLC_HB, T, 100, MON_E2E_NONE, N(s_hb), s_hb, dec_hb},
    {VP_ID_EMCY(P), "EMCY_PLANT", VP_DLC_EMCY, P, 0, MON_E2E_NONE, N(s_emcy), s_emcy, dec_emcy},
    {VP_ID_EMCY(F), "EMCY_FW", VP_DLC_EMCY, F, 0, MON_E2E_NONE, N(s_emcy), s_emcy, dec_emcy},
    {VP_ID_SDO_RX(P), "SDO_REQ_PLANT", VP_DLC_SDO, T, 0, MON_E2E_NONE, N(s_sdo_req), s_sdo_req,
     dec_sdo_req},
    {VP_ID_SDO_TX(P), "SDO_RSP_PLANT", VP_DLC_SDO, P, 0, MON_E2E_NONE, N(s_sdo_rsp), s_sdo_rsp,
     dec_sdo_rsp},
    {VP_ID_SDO_RX(F), "SDO_REQ_FW", VP_DLC_SDO, T, 0, MON_E2E_NONE, N(s_sdo_req), s_sdo_req,
     dec_sdo_req},
    {VP_ID_SDO_TX(F), "SDO_RSP_FW", VP_DLC_SDO, F, 0, MON_E2E_NONE, N(s_sdo_rsp), s_sdo_rsp,
     dec_sdo_rsp},
};

/* mon_t keeps one mon_stat_t per message: the table must fit (24 with ENCF: full) */
_Static_assert(sizeof k_msgs / sizeof k_msgs[0] <= MON_MSG_MAX, "k_msgs beyond MON_MSG_MAX");

const mon_msg_t *mon_msgs(size_t *n)
{
    *n = sizeof k_msgs / sizeof k_msgs[0];
    return k_msgs;
}

int mon_msg_index(uint32_t id)
{
    for (size_t i = 0; i < sizeof k_msgs / sizeof k_msgs[0]; i++) {
        if (k_msgs[i].id == id) {
            return (int)i;
        }
    }
    return -1;
}

int mon_msg_lookup(const char *s)
{
    for (size_t i = 0; i < sizeof k_msgs / sizeof k_msgs[0]; i++) {
        if (strcasecmp(k_msgs[i].name, s) == 0) {
            return (int)i;
        }
    }
    char *end;
    unsigned long id = strtoul(s, &end, 16);
    if (end == s || *end || id > 0x7FFu) {
        return -1;
    }
    return mon_msg_index((uint32_t)id);
}

const char *mon_enum_str(const mon_sig_t *s, int64_t raw)
{
    if (!s->val) {
        return NULL;
    }
    for (const mon_enum_t *e = s->val; e->text; e++) {
        if (e->value == raw) {
            return e->text;
        }
    }
    return NULL;
}

double mon_phys(const mon_sig_t *s, int64_t raw)
{
    return (double)raw * s->factor;
}

int mon_decimals(const mon_sig_t *s)
{
    int d = 0;
    for (double f = s->factor; f < 0.999999 && d < 12; f *= 10.0) {
        d++;
    }
    /* all of the LSB where it takes at most two more (1/16 count: 4, "1234.5625"); else to
     * its first digit (0.01 deg: 2; ACC's 2^-11 g: 4) */
    double f = s->factor;
    for (int k = 0; k < d; k++) {
        f *= 10.0;
    }
    for (int e = d; e <= d + 2 && e <= 12; e++, f *= 10.0) {
        const double r = (double)(int64_t)(f + 0.5);
        if (f - r < 1e-9 * f && r - f < 1e-9 * f) {
            return e;
        }
    }
    return d;
}
