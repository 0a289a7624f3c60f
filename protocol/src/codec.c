/* Encoders and decoders of every vibrophase frame. Little-endian fields
 * (CANopen convention); the layouts are documented in vp/proto.h. */
#include "vp/proto.h"

#include <string.h>

#define VP_LOOP_FAULTS_MASK ((uint16_t)((1u << VP_FLT_LAST) - 1u)) /* bit (code - 1) */

/* ---- little-endian helpers ----------------------------------------------- */

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

static void put_i16(uint8_t *p, int16_t v)
{
    put_u16(p, (uint16_t)v);
}

static void put_u24(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
}

static void put_u32(uint8_t *p, uint32_t v)
{
    put_u24(p, v);
    p[3] = (uint8_t)(v >> 24);
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | ((uint16_t)p[1] << 8));
}

static int16_t get_i16(const uint8_t *p)
{
    const uint16_t u = get_u16(p);
    /* two's complement without implementation-defined conversion */
    return (u & 0x8000u) ? (int16_t)(-(int32_t)(uint16_t)(~u) - 1) : (int16_t)u;
}

static uint32_t get_u24(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16);
}

static uint32_t get_u32(const uint8_t *p)
{
    return get_u24(p) | ((uint32_t)p[3] << 24);
}

static void frame_init(vp_can_frame_t *f, uint32_t id, uint8_t dlc)
{
    memset(f, 0, sizeof *f);
    f->id = id;
    f->dlc = dlc;
}

static bool bad_format(const vp_can_frame_t *f)
{
    return (f->flags & (VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR)) != 0u;
}

/* format, id and E2E (dlc, CRC) of a cyclic/E2E-protected frame */
static vp_rc_t open_e2e(const vp_can_frame_t *f, uint32_t id, uint8_t dlc, uint8_t *counter,
                        uint8_t *flags)
{
    if (bad_format(f)) {
        return VP_E_FORMAT;
    }
    if (f->id != id) {
        return VP_E_ID;
    }
    return vp_e2e_open(f, dlc, counter, flags);
}

static bool gamma_ok(int16_t cdeg)
{
    return cdeg >= -VP_GAMMA_MAX_CDEG && cdeg <= VP_GAMMA_MAX_CDEG;
}

/* ---- SYNC ------------------------------------------------------------------ */

void vp_encode_sync(const vp_sync_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_SYNC, VP_DLC_SYNC);
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_sync(const vp_can_frame_t *f, vp_sync_t *m)
{
    vp_sync_t t;
    const vp_rc_t rc = open_e2e(f, VP_ID_SYNC, VP_DLC_SYNC, &t.counter, &t.flags);
    if (rc == VP_OK) {
        *m = t;
    }
    return rc;
}

/* ---- ENC, ENCF ------------------------------------------------------------ */

void vp_encode_enc(const vp_enc_t *m, vp_can_frame_t *f)
{
    frame_init(f, m->frac_bits ? VP_ID_ENCF : VP_ID_ENC, VP_DLC_ENC);
    put_u24(&f->data[0], m->count[0]);
    put_u24(&f->data[3], m->count[1]);
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_enc(const vp_can_frame_t *f, vp_enc_t *m)
{
    vp_enc_t t;
    const uint32_t id = f->id == VP_ID_ENCF ? VP_ID_ENCF : VP_ID_ENC;
    const vp_rc_t rc = open_e2e(f, id, VP_DLC_ENC, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.count[0] = get_u24(&f->data[0]);
    t.count[1] = get_u24(&f->data[3]);
    t.frac_bits = id == VP_ID_ENCF ? (uint8_t)VP_ENCF_FRAC_BITS : 0u;
    *m = t;
    return VP_OK;
}

/* ---- ACC / DISP / TORQUE: two i16 ------------------------------------------ */

static void encode_2xi16(uint32_t id, const int16_t v[2], uint8_t counter, uint8_t flags,
                         vp_can_frame_t *f)
{
    frame_init(f, id, 6u);
    put_i16(&f->data[0], v[0]);
    put_i16(&f->data[2], v[1]);
    vp_e2e_seal(f, counter, flags);
}

static vp_rc_t decode_2xi16(const vp_can_frame_t *f, uint32_t id, int16_t v[2], uint8_t *counter,
                            uint8_t *flags)
{
    const vp_rc_t rc = open_e2e(f, id, 6u, counter, flags);
    if (rc == VP_OK) {
        v[0] = get_i16(&f->data[0]);
        v[1] = get_i16(&f->data[2]);
    }
    return rc;
}

void vp_encode_acc(const vp_acc_t *m, vp_can_frame_t *f)
{
    encode_2xi16(VP_ID_ACC, m->raw, m->counter, m->flags, f);
}

vp_rc_t vp_decode_acc(const vp_can_frame_t *f, vp_acc_t *m)
{
    vp_acc_t t;
    const vp_rc_t rc = decode_2xi16(f, VP_ID_ACC, t.raw, &t.counter, &t.flags);
    if (rc == VP_OK) {
        *m = t;
    }
    return rc;
}

void vp_encode_disp(const vp_disp_t *m, vp_can_frame_t *f)
{
    encode_2xi16(VP_ID_DISP, m->um, m->counter, m->flags, f);
}

vp_rc_t vp_decode_disp(const vp_can_frame_t *f, vp_disp_t *m)
{
    vp_disp_t t;
    const vp_rc_t rc = decode_2xi16(f, VP_ID_DISP, t.um, &t.counter, &t.flags);
    if (rc == VP_OK) {
        *m = t;
    }
    return rc;
}

void vp_encode_torque(const vp_torque_t *m, vp_can_frame_t *f)
{
    encode_2xi16(VP_ID_TORQUE, m->cnm, m->counter, m->flags, f);
}

vp_rc_t vp_decode_torque(const vp_can_frame_t *f, vp_torque_t *m)
{
    vp_torque_t t;
    const vp_rc_t rc = decode_2xi16(f, VP_ID_TORQUE, t.cnm, &t.counter, &t.flags);
    if (rc == VP_OK) {
        *m = t;
    }
    return rc;
}

/* ---- STATUS ------------------------------------------------------------------ */

void vp_encode_status(const vp_status_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_STATUS, VP_DLC_STATUS);
    f->data[0] = m->state;
    f->data[1] = m->fault;
    put_i16(&f->data[2], m->gamma_cdeg);
    put_i16(&f->data[4], m->omega_crads);
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_status(const vp_can_frame_t *f, vp_status_t *m)
{
    vp_status_t t;
    const vp_rc_t rc = open_e2e(f, VP_ID_STATUS, VP_DLC_STATUS, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.state = f->data[0];
    t.fault = f->data[1];
    t.gamma_cdeg = get_i16(&f->data[2]);
    t.omega_crads = get_i16(&f->data[4]);
    if (t.state > (uint8_t)VP_ST_FAULT || t.fault > (uint8_t)VP_FLT_LAST ||
        !gamma_ok(t.gamma_cdeg)) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

/* ---- ORBIT ------------------------------------------------------------------- */

void vp_encode_orbit(const vp_orbit_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_ORBIT, VP_DLC_ORBIT);
    put_u16(&f->data[0], m->x_um);
    put_u16(&f->data[2], m->y_um);
    put_i16(&f->data[4], m->delta_cdeg);
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_orbit(const vp_can_frame_t *f, vp_orbit_t *m)
{
    vp_orbit_t t;
    const vp_rc_t rc = open_e2e(f, VP_ID_ORBIT, VP_DLC_ORBIT, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.x_um = get_u16(&f->data[0]);
    t.y_um = get_u16(&f->data[2]);
    t.delta_cdeg = get_i16(&f->data[4]);
    if (!gamma_ok(t.delta_cdeg)) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

/* ---- LOOP -------------------------------------------------------------------- */

void vp_encode_loop(const vp_loop_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_LOOP, VP_DLC_LOOP);
    put_i16(&f->data[0], m->gamma_ref_cdeg);
    put_i16(&f->data[2], m->gamma_err_mdeg);
    put_u16(&f->data[4], m->faults);
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_loop(const vp_can_frame_t *f, vp_loop_t *m)
{
    vp_loop_t t;
    const vp_rc_t rc = open_e2e(f, VP_ID_LOOP, VP_DLC_LOOP, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.gamma_ref_cdeg = get_i16(&f->data[0]);
    t.gamma_err_mdeg = get_i16(&f->data[2]);
    t.faults = get_u16(&f->data[4]);
    if (!gamma_ok(t.gamma_ref_cdeg) || (t.faults & (uint16_t)~VP_LOOP_FAULTS_MASK) != 0u) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

/* ---- SHAPE, SHAPEQ ------------------------------------------------------------ */

void vp_encode_shape(const vp_shape_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_SHAPE, VP_DLC_SHAPE);
    put_u16(&f->data[0], m->major_um);
    put_u16(&f->data[2], m->minor_um);
    put_i16(&f->data[4], m->orient_cdeg);
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_shape(const vp_can_frame_t *f, vp_shape_t *m)
{
    vp_shape_t t;
    const vp_rc_t rc = open_e2e(f, VP_ID_SHAPE, VP_DLC_SHAPE, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.major_um = get_u16(&f->data[0]);
    t.minor_um = get_u16(&f->data[2]);
    t.orient_cdeg = get_i16(&f->data[4]);
    if (t.minor_um > t.major_um || t.orient_cdeg <= -VP_SHAPE_ORIENT_MAX_CDEG ||
        t.orient_cdeg > VP_SHAPE_ORIENT_MAX_CDEG) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

void vp_encode_shapeq(const vp_shapeq_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_SHAPEQ, VP_DLC_SHAPEQ);
    put_u16(&f->data[0], m->ratio_e4);
    put_u16(&f->data[2], m->h2_e4);
    f->data[4] = m->sense;
    f->data[5] = m->target;
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_shapeq(const vp_can_frame_t *f, vp_shapeq_t *m)
{
    vp_shapeq_t t;
    const vp_rc_t rc = open_e2e(f, VP_ID_SHAPEQ, VP_DLC_SHAPEQ, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.ratio_e4 = get_u16(&f->data[0]);
    t.h2_e4 = get_u16(&f->data[2]);
    t.sense = f->data[4];
    t.target = f->data[5];
    if (t.ratio_e4 > VP_SHAPEQ_RATIO_MAX || t.sense > VP_SENSE_CW || t.target > VP_TGT_LAST) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

/* ---- CMD --------------------------------------------------------------------- */

void vp_encode_cmd(const vp_cmd_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_CMD, VP_DLC_CMD);
    f->data[0] = m->cmd;
    f->data[1] = m->mode;
    put_i16(&f->data[2], m->omega_crads);
    put_i16(&f->data[4], m->gamma_cdeg);
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_cmd(const vp_can_frame_t *f, vp_cmd_t *m)
{
    vp_cmd_t t;
    const vp_rc_t rc = open_e2e(f, VP_ID_CMD, VP_DLC_CMD, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.cmd = f->data[0];
    t.mode = f->data[1];
    t.omega_crads = get_i16(&f->data[2]);
    t.gamma_cdeg = get_i16(&f->data[4]);
    if (t.cmd > (uint8_t)VP_CMD_SET || t.mode > (uint8_t)VP_MODE_SHAPE || !gamma_ok(t.gamma_cdeg)) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

/* ---- ACK --------------------------------------------------------------------- */

void vp_encode_ack(const vp_ack_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_ACK, VP_DLC_ACK);
    f->data[0] = m->cmd;
    f->data[1] = (uint8_t)(m->cmd_counter & 0x0Fu);
    f->data[2] = m->result;
    f->data[3] = m->state;
    f->data[4] = m->fault;
    f->data[5] = m->fv_next;
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_ack(const vp_can_frame_t *f, vp_ack_t *m)
{
    vp_ack_t t;
    const vp_rc_t rc = open_e2e(f, VP_ID_ACK, VP_DLC_ACK, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.cmd = f->data[0];
    t.cmd_counter = f->data[1];
    t.result = f->data[2];
    t.state = f->data[3];
    t.fault = f->data[4];
    t.fv_next = f->data[5];
    if (t.cmd > (uint8_t)VP_CMD_SET || t.cmd_counter > 15u ||
        t.result > (uint8_t)VP_ACK_RESULT_LAST || t.state > (uint8_t)VP_ST_FAULT ||
        t.fault > (uint8_t)VP_FLT_LAST) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

const char *vp_ack_result_str(uint8_t result)
{
    static const char *const names[] = {"applied",
                                        "no change",
                                        "refused in this state",
                                        "not ready",
                                        "out of range",
                                        "ambiguous in orbit mode",
                                        "not fresh (seal with the boot token and counter)"};
    return result <= (uint8_t)VP_ACK_RESULT_LAST ? names[result] : "?";
}

/* ---- CANopen heartbeat -------------------------------------------------------- */

static bool node_id_ok(uint32_t node)
{
    return node >= 1u && node <= 0x7Fu;
}

void vp_encode_hb(const vp_hb_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_HB(m->node & 0x7Fu), VP_DLC_HB);
    f->data[0] = m->state;
}

vp_rc_t vp_decode_hb(const vp_can_frame_t *f, vp_hb_t *m)
{
    if (bad_format(f)) {
        return VP_E_FORMAT;
    }
    if (f->id < VP_ID_HB(0u) || !node_id_ok(f->id - VP_ID_HB(0u))) {
        return VP_E_ID;
    }
    if (f->dlc != VP_DLC_HB) {
        return VP_E_DLC;
    }
    const uint8_t st = f->data[0];
    if (st != VP_NMT_BOOTUP && st != VP_NMT_STOPPED && st != VP_NMT_OPERATIONAL &&
        st != VP_NMT_PREOP) {
        return VP_E_RANGE;
    }
    m->node = (uint8_t)(f->id - VP_ID_HB(0u));
    m->state = st;
    return VP_OK;
}

/* ---- CANopen EMCY -------------------------------------------------------------- */

void vp_encode_emcy(const vp_emcy_t *m, vp_can_frame_t *f)
{
    frame_init(f, VP_ID_EMCY(m->node & 0x7Fu), VP_DLC_EMCY);
    put_u16(&f->data[0], m->code);
    f->data[2] = m->reg;
    f->data[3] = m->vp_fault;
    put_u32(&f->data[4], m->info);
}

vp_rc_t vp_decode_emcy(const vp_can_frame_t *f, vp_emcy_t *m)
{
    if (bad_format(f)) {
        return VP_E_FORMAT;
    }
    if (f->id < VP_ID_EMCY(0u) || !node_id_ok(f->id - VP_ID_EMCY(0u))) {
        return VP_E_ID;
    }
    if (f->dlc != VP_DLC_EMCY) {
        return VP_E_DLC;
    }
    vp_emcy_t t;
    t.node = (uint8_t)(f->id - VP_ID_EMCY(0u));
    t.code = get_u16(&f->data[0]);
    t.reg = f->data[2];
    t.vp_fault = f->data[3];
    t.info = get_u32(&f->data[4]);
    if (t.vp_fault > (uint8_t)VP_FLT_LAST) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

/* a non-negative value in units of lsb, rounded, saturated at max */
static uint32_t sat_field(float v, float lsb, uint32_t max)
{
    float u = v / lsb + 0.5f;
    if (!(u > 0.0f)) {
        return 0u;
    }
    return u >= (float)max ? max : (uint32_t)u;
}

uint32_t vp_tlim_info_pack(const vp_tlim_info_t *t)
{
    return (uint32_t)t->drive | (sat_field(t->lack_nm, 0.1f, 0xFFFu) << 8) |
           (sat_field(t->duration_s, 0.01f, 0xFFFu) << 20);
}

void vp_tlim_info_unpack(uint32_t info, vp_tlim_info_t *t)
{
    t->drive = (uint8_t)(info & 0xFFu);
    t->lack_nm = (float)((info >> 8) & 0xFFFu) * 0.1f;
    t->duration_s = (float)(info >> 20) * 0.01f;
}

/* ---- CANopen SDO (expedited) ------------------------------------------------------ */

void vp_encode_sdo(const vp_sdo_t *m, bool to_server, vp_can_frame_t *f)
{
    const uint32_t node = m->node & 0x7Fu;
    frame_init(f, to_server ? VP_ID_SDO_RX(node) : VP_ID_SDO_TX(node), VP_DLC_SDO);
    f->data[0] = m->cs;
    put_u16(&f->data[1], m->index);
    f->data[3] = m->sub;
    put_u32(&f->data[4], m->data);
}

vp_rc_t vp_decode_sdo(const vp_can_frame_t *f, bool to_server, vp_sdo_t *m)
{
    if (bad_format(f)) {
        return VP_E_FORMAT;
    }
    const uint32_t base = to_server ? VP_ID_SDO_RX(0u) : VP_ID_SDO_TX(0u);
    if (f->id < base || !node_id_ok(f->id - base)) {
        return VP_E_ID;
    }
    if (f->dlc != VP_DLC_SDO) {
        return VP_E_DLC;
    }
    m->node = (uint8_t)(f->id - base);
    m->cs = f->data[0];
    m->index = get_u16(&f->data[1]);
    m->sub = f->data[3];
    m->data = get_u32(&f->data[4]);
    return VP_OK;
}

/* ---- unit helpers ---------------------------------------------------------------- */

/* round half away from zero; exact for |v| < 2^23 (trunc and the difference are exact) */
static int32_t round_f(float v)
{
    int32_t i = (int32_t)v;
    const float frac = v - (float)i;
    if (frac >= 0.5f) {
        i++;
    } else if (frac <= -0.5f) {
        i--;
    }
    return i;
}

int16_t vp_sat_i16(float v)
{
    if (!(v == v)) { /* NaN */
        return 0;
    }
    if (v >= 32767.0f) {
        return INT16_MAX;
    }
    if (v <= -32768.0f) {
        return INT16_MIN;
    }
    const int32_t r = round_f(v);
    return (int16_t)(r > INT16_MAX ? INT16_MAX : (r < INT16_MIN ? INT16_MIN : r));
}

uint16_t vp_sat_u16(float v)
{
    if (!(v == v) || v <= 0.0f) {
        return 0;
    }
    if (v >= 65535.0f) {
        return UINT16_MAX;
    }
    const int32_t r = round_f(v);
    return (uint16_t)(r > (int32_t)UINT16_MAX ? (int32_t)UINT16_MAX : r);
}
