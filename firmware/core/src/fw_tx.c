/*
 * Transmit framing (firmware/README.md, "Receive path", transmit): boot-up heartbeat first, then
 * SDO responses (fw_od.c) and ACKs in the order of their requests, EMCY on fault entry,
 * heartbeat every 100 ms, STATUS every 20 ms, ORBIT and LOOP every 100 ms, TORQUE (counter =
 * SYNC counter) queued last and moved ahead of the frames with a higher identifier queued
 * after FRESH and the boot-up heartbeat (tx_torque_first; 0: left last). One slot is kept for
 * TORQUE once a SYNC came; frames that do not fit are counted in tx_dropped.
 */
#include "fw_int.h"

void vp_fw_tx_push(vp_fw_t *fw, vp_fw_txq_t *q, const vp_can_frame_t *f)
{
    if (q->n + q->reserve < q->cap) {
        q->tx[q->n++] = *f;
        vp_echo_sent(&fw->echo, f);
    } else {
        fw->tx_dropped++;
    }
}

/* the next 4-bit alive counter of a cyclic frame */
static uint8_t next_counter(uint8_t *ctr)
{
    uint8_t c = *ctr;
    *ctr = (uint8_t)((c + 1u) & 0x0Fu);
    return c;
}

/* period elapsed: advance the schedule (restarting it after a gap of more than a period) */
static bool due(uint32_t now, uint32_t *next, uint32_t period)
{
    if ((int32_t)(now - *next) < 0) {
        return false;
    }
    *next += period;
    if ((int32_t)(now - *next) >= 0) {
        *next = now + period;
    }
    return true;
}

static void tx_hb(vp_fw_t *fw, vp_fw_txq_t *q, uint8_t nmt)
{
    vp_hb_t hb = {VP_NODE_FW, nmt};
    vp_can_frame_t f;
    vp_encode_hb(&hb, &f);
    vp_fw_tx_push(fw, q, &f);
}

void vp_fw_tx_boot(vp_fw_t *fw, vp_fw_txq_t *q)
{
    tx_hb(fw, q, VP_NMT_BOOTUP);
    vp_fw_tx_fresh(fw, q, true);
    fw->booted = true;
    fw->t_hb_tx = fw->t_now + VP_PERIOD_HB_US;
    fw->t_status = fw->t_now;
    fw->t_orbit = fw->t_now;
}

/* EMCY info: for TORQUE_LIMIT the drive, the torque it lacked and for how long (proto.h
 * vp_tlim_info_t), for any other fault the latched fault bits */
static void tx_emcy(vp_fw_t *fw, vp_fw_txq_t *q)
{
    uint32_t info = (uint32_t)fw->faults;
    if (fw->fault == VP_FLT_TORQUE_LIMIT) {
        vp_tlim_info_t ti = {fw->tlim.drive, fw->tlim.lack_nm, vp_fw_tlim_duration_s(fw)};
        info = vp_tlim_info_pack(&ti);
    }
    vp_emcy_t em = {VP_NODE_FW, vp_fw_emcy_code(fw->fault),
                    (uint8_t)(VP_EMCY_REG_GENERIC | VP_EMCY_REG_COMM), fw->fault, info};
    vp_can_frame_t f;
    vp_encode_emcy(&em, &f);
    vp_fw_tx_push(fw, q, &f);
}

/* the answer to a CMD: the command and counter answered, the result, state and fault after it */
void vp_fw_tx_ack(vp_fw_t *fw, vp_fw_txq_t *q, const vp_cmd_t *c, uint8_t result)
{
    vp_ack_t a = {c->cmd,
                  (uint8_t)(c->counter & 0x0Fu),
                  result,
                  fw->state,
                  fw->fault,
                  fw->legacy ? 0u : (uint8_t)(fw->fv.counter & 0xFFu),
                  next_counter(&fw->ctr_ack),
                  0u};
    vp_can_frame_t f;
    vp_encode_ack(&a, &f);
    vp_fw_tx_push(fw, q, &f);
}

static void tx_status(vp_fw_t *fw, vp_fw_txq_t *q)
{
    vp_status_t st;
    st.state = fw->state;
    st.fault = fw->fault;
    st.gamma_cdeg = vp_sat_i16(vp_fw_gamma_deg(fw) * 100.0f);
    st.omega_crads = vp_sat_i16(fw->omega[VP_FW_CH3] * 100.0f);
    st.counter = next_counter(&fw->ctr_status);
    st.flags = (uint8_t)((fw->enabled ? VP_STATUS_F_ENABLED : 0u) |
                         (fw->shared_seen ? VP_STATUS_F_SHARED : 0u) |
                         (fw->lack_seen ? VP_STATUS_F_LACK : 0u));
    fw->shared_seen = fw->lack_seen = false;
    vp_can_frame_t f;
    vp_encode_status(&st, &f);
    vp_fw_tx_push(fw, q, &f);
}

static void tx_orbit(vp_fw_t *fw, vp_fw_txq_t *q)
{
    vp_orbit_t ob;
    ob.x_um = vp_sat_u16(fw->orbit.x_um);
    ob.y_um = vp_sat_u16(fw->orbit.y_um);
    ob.delta_cdeg = vp_sat_i16(fw->orbit.delta_deg * 100.0f);
    ob.counter = next_counter(&fw->ctr_orbit);
    ob.flags = fw->orbit.valid ? VP_ORBIT_F_VALID : 0u;
    /* the phase between X and Y means nothing for a line along an axis (one amplitude in the
     * noise, below 1 % of the other): not sent as if it were valid */
    const float lo = fminf(fw->orbit.x_um, fw->orbit.y_um);
    const float hi = fmaxf(fw->orbit.x_um, fw->orbit.y_um);
    if (fw->orbit.valid && 100.0f * lo < hi) {
        ob.flags |= VP_ORBIT_F_NODELTA;
        ob.delta_cdeg = 0;
    }
    vp_can_frame_t f;
    vp_encode_orbit(&ob, &f);
    vp_fw_tx_push(fw, q, &f);
}

/* the orbit estimate as an ellipse (SHAPE) and its quality figures (SHAPEQ) */
static void tx_shape(vp_fw_t *fw, vp_fw_txq_t *q)
{
    const vp_fw_shape_t *sh = &fw->orbit.shape;
    vp_shape_t a;
    a.major_um = vp_sat_u16(sh->major_um);
    a.minor_um = vp_sat_u16(sh->minor_um);
    if (a.minor_um > a.major_um) {
        a.minor_um = a.major_um;
    }
    int16_t o = vp_sat_i16(sh->orient_deg * 100.0f);
    a.orient_cdeg = o <= -VP_SHAPE_ORIENT_MAX_CDEG ? (int16_t)VP_SHAPE_ORIENT_MAX_CDEG : o;
    if (a.orient_cdeg > VP_SHAPE_ORIENT_MAX_CDEG) {
        a.orient_cdeg = VP_SHAPE_ORIENT_MAX_CDEG;
    }
    a.counter = next_counter(&fw->ctr_shape);
    a.flags = (uint8_t)((sh->valid ? VP_SHAPE_F_VALID : 0u) |
                        (sh->orient_valid ? VP_SHAPE_F_ORIENT : 0u));
    vp_can_frame_t f;
    vp_encode_shape(&a, &f);
    vp_fw_tx_push(fw, q, &f);
    vp_shapeq_t b;
    float r = sh->ratio * 10000.0f;
    b.ratio_e4 = (uint16_t)(r > 10000.0f ? 10000u : vp_sat_u16(r));
    b.h2_e4 = vp_sat_u16(sh->h2 * 10000.0f);
    b.sense = sh->valid ? sh->sense : (uint8_t)VP_SENSE_NONE;
    b.target = vp_fw_target_kind(fw);
    b.counter = next_counter(&fw->ctr_shapeq);
    b.flags = (uint8_t)(sh->valid ? (VP_SHAPEQ_F_RATIO | VP_SHAPEQ_F_H2) : 0u);
    b.flags |= vp_fw_shape_loop_flags(fw);
    vp_encode_shapeq(&b, &f);
    vp_fw_tx_push(fw, q, &f);
}

static void tx_loop(vp_fw_t *fw, vp_fw_txq_t *q)
{
    vp_loop_t lp;
    lp.gamma_ref_cdeg = vp_sat_i16(vp_fw_gamma_ref_deg(fw) * 100.0f);
    lp.gamma_err_mdeg = vp_sat_i16(vp_fw_gamma_err_deg(fw) * 1000.0f);
    lp.faults = fw->faults;
    lp.counter = next_counter(&fw->ctr_loop);
    lp.flags = 0u;
    if (fw->mode != VP_MODE_PHASE) {
        lp.flags = (uint8_t)(VP_LOOP_F_ORBIT | (fw->orbit_reached ? VP_LOOP_F_ORBIT_OK : 0u) |
                             (fw->orbit_sat ? VP_LOOP_F_ORBIT_SAT : 0u));
    }
    vp_can_frame_t f;
    vp_encode_loop(&lp, &f);
    vp_fw_tx_push(fw, q, &f);
}

void vp_fw_tx_periodic(vp_fw_t *fw, vp_fw_txq_t *q)
{
    uint32_t now = fw->t_now;
    if (fw->emcy_pending) {
        tx_emcy(fw, q);
        fw->emcy_pending = false;
    }
    if (due(now, &fw->t_hb_tx, VP_PERIOD_HB_US)) {
        tx_hb(fw, q, VP_NMT_OPERATIONAL);
        fw->fresh_pending = true;
    }
    if (fw->fresh_pending) {
        vp_fw_tx_fresh(fw, q, false);
    }
    if (due(now, &fw->t_status, VP_PERIOD_STATUS_US)) {
        tx_status(fw, q);
    }
    if (due(now, &fw->t_orbit, VP_PERIOD_ORBIT_US)) {
        tx_orbit(fw, q);
        tx_loop(fw, q);
        tx_shape(fw, q);
    }
}

/* a frame TORQUE is not moved ahead of: the boot-up heartbeat (first after boot, CiA 301) and
 * FRESH (the token TORQUE is sealed for must be known to the plant before it) */
static bool barrier(const vp_can_frame_t *f)
{
    return f->id == VP_ID_FRESH(VP_NODE_FW) ||
           (f->id == VP_ID_HB(VP_NODE_FW) && f->dlc == 1u && f->data[0] == VP_NMT_BOOTUP);
}

/* the step's TORQUE (the last frame queued) moved ahead of the frames with a higher identifier
 * after the last barrier: a 100 ms step's STATUS, ORBIT, LOOP, SHAPE and SHAPEQ take ~0.7 ms of
 * a 1 Mbit/s bus, and behind them the TORQUE would miss its tick */
static void move_forward(vp_fw_txq_t *q)
{
    size_t i = q->n - 1u;
    const vp_can_frame_t t = q->tx[i];
    while (i > 0u && q->tx[i - 1u].id > VP_ID_TORQUE && !barrier(&q->tx[i - 1u])) {
        q->tx[i] = q->tx[i - 1u];
        i--;
    }
    q->tx[i] = t;
}

void vp_fw_tx_torque(vp_fw_t *fw, vp_fw_txq_t *q)
{
    vp_torque_t t;
    bool en = fw->enabled && fw->state != VP_ST_FAULT;
    /* within the limit in force now: a torque computed before tau_max was lowered is not sent
     * above it (a tick without ENC repeats the last command) */
    const float lim = fw->p.tau_max;
    t.cnm[0] = en ? vp_sat_i16(vp_fw_clampf(fw->tau[0], -lim, lim) / VP_TORQUE_LSB_NM) : 0;
    t.cnm[1] = en ? vp_sat_i16(vp_fw_clampf(fw->tau[1], -lim, lim) / VP_TORQUE_LSB_NM) : 0;
    t.counter = fw->sync_counter;
    t.flags = en ? (uint8_t)(VP_TQ_F_EN2 | VP_TQ_F_EN3) : 0u;
    vp_can_frame_t f;
    vp_fw_encode_torque(fw, &t, &f);
    q->reserve = 0u;
    vp_fw_tx_push(fw, q, &f);
    fw->sync_pending = false;
    if (fw->p.tx_torque_first != 0u && q->n > 0u && q->tx[q->n - 1u].id == VP_ID_TORQUE) {
        move_forward(q);
    }
}
