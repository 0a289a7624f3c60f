/*
 * Receive and validation (firmware/README.md, "Receive path"): every frame through the vp_proto
 * decoder (format, id, DLC, CRC, ranges), then its E2E counter rule; a rejected frame is
 * counted in fw->rx and has no effect.
 */
#include "fw_int.h"

#include <string.h>

static void count(vp_fw_t *fw, vp_rc_t rc)
{
    vp_rx_stats_count(&fw->rx, rc);
}

/* SYNC: sequence-checked; an accepted one opens a tick and makes older sensor frames stale */
static void rx_sync(vp_fw_t *fw, const vp_can_frame_t *f)
{
    vp_sync_t m;
    vp_rc_t rc = vp_decode_sync(f, &m);
    if (rc == VP_OK) {
        rc = vp_seq_check(&fw->seq_sync, m.counter);
    }
    if (rc == VP_E_SEQ) {
        /* the time master's tick, valid and fresh, after lost SYNCs: accept it and count the
         * loss (E2E "OK, some data lost"); the tick's time comes from the counter */
        fw->sync_lost += (uint32_t)((m.counter - fw->sync_counter - 1u) & 0x0Fu);
        rc = VP_OK;
    }
    count(fw, rc);
    if (rc != VP_OK) {
        return;
    }
    fw->sync_pending = true;
    fw->sync_counter = m.counter;
    fw->sync_flags = m.flags;
    fw->enc_fresh = fw->acc_fresh = false;
    fw->have_sync = true;
    fw->t_sync = fw->t_now;
    if (m.flags & VP_SYNC_F_ACC) {
        if (!fw->acc_expected) {
            fw->t_acc = fw->t_now;
        }
        fw->acc_expected = true;
    }
}

/* A sensor frame (ENC, ACC) carries the counter of the SYNC it was sampled at: freshness
 * against the (sequence-checked) SYNC replaces a sequence check of its own; a second one in
 * the same tick is a repeat. */
static vp_rc_t sensor_fresh(const vp_fw_t *fw, uint8_t counter, bool seen)
{
    vp_rc_t rc = fw->sync_pending ? vp_check_fresh(counter, fw->sync_counter) : VP_E_STALE;
    return (rc == VP_OK && seen) ? VP_E_REPEAT : rc;
}

static void rx_enc(vp_fw_t *fw, const vp_can_frame_t *f)
{
    vp_enc_t m;
    vp_rc_t rc = vp_decode_enc(f, &m);
    if (rc == VP_OK) {
        rc = sensor_fresh(fw, m.counter, fw->enc_fresh);
    }
    count(fw, rc);
    if (rc == VP_OK) {
        fw->enc = m;
        fw->enc_fresh = true;
    }
}

static void rx_acc(vp_fw_t *fw, const vp_can_frame_t *f)
{
    vp_acc_t m;
    vp_rc_t rc = vp_decode_acc(f, &m);
    if (rc == VP_OK) {
        rc = sensor_fresh(fw, m.counter, fw->acc_fresh);
    }
    count(fw, rc);
    if (rc == VP_OK) {
        fw->acc = m;
        fw->acc_fresh = true;
    }
}

/* CMD range rules: omega within [0, overspeed), gamma within (-180, 180]; GammaRef is the zeta
 * target (0, 90) only with Mode ORBIT in the same frame; entering the orbit mode needs one */
static bool cmd_in_range(const vp_fw_t *fw, const vp_cmd_t *c)
{
    float omega = (float)c->omega_crads * 0.01f;
    float gamma = (float)c->gamma_cdeg * 0.01f;
    if ((c->flags & VP_CMD_F_OMEGA) && (omega < 0.0f || omega >= fw->p.overspeed)) {
        return false;
    }
    if ((c->flags & VP_CMD_F_MODE) && c->mode == VP_MODE_ORBIT) {
        if (c->flags & VP_CMD_F_GAMMA) {
            return gamma > 0.0f && gamma < 90.0f;
        }
        return fw->mode == VP_MODE_ORBIT;
    }
    /* Mode SHAPE: the staged target, no GammaRef (it would mean nothing) */
    if ((c->flags & VP_CMD_F_MODE) && c->mode == VP_MODE_SHAPE) {
        return !(c->flags & VP_CMD_F_GAMMA);
    }
    /* GammaRef without a mode in the same frame is ambiguous in the orbit and shape modes */
    if (fw->mode != VP_MODE_PHASE && (c->flags & VP_CMD_F_GAMMA) && !(c->flags & VP_CMD_F_MODE)) {
        return false;
    }
    return !((c->flags & VP_CMD_F_GAMMA) && (gamma <= -180.0f || gamma > 180.0f));
}

/* an accepted CMD: the mode first, then the command with its targets; the ACK's result */
static uint8_t handle_cmd(vp_fw_t *fw, const vp_cmd_t *c)
{
    float omega = (float)c->omega_crads * 0.01f;
    float gamma = (float)c->gamma_cdeg * 0.01f;
    uint8_t flags = c->flags;
    const uint8_t result = vp_fw_cmd_result(c->cmd, fw->state);
    if (result == VP_ACK_REFUSED_STATE || result == VP_ACK_NOT_READY) {
        return result; /* nothing of it is applied */
    }
    /* GammaRef is zeta only with Mode ORBIT in the same frame (cmd_in_range rejects the rest) */
    if ((flags & VP_CMD_F_MODE) && c->mode == VP_MODE_ORBIT) {
        if ((flags & VP_CMD_F_GAMMA) && vp_fw_set_orbit_target(fw, gamma) != 0) {
            return VP_ACK_REFUSED_RANGE;
        }
        flags &= (uint8_t)~VP_CMD_F_GAMMA; /* not a gamma target */
    } else if ((flags & VP_CMD_F_MODE) && c->mode == VP_MODE_SHAPE) {
        if (vp_fw_set_shape_target(fw) != 0) {
            return VP_ACK_REFUSED_RANGE; /* no target staged, or one the protocol cannot express */
        }
    } else if (flags & VP_CMD_F_MODE) {
        vp_fw_set_phase_mode(fw);
    }
    vp_fw_command(fw, c->cmd, flags, omega, gamma);
    return result;
}

/* the one out-of-range case that has its own answer: GammaRef without Mode in the orbit mode */
static bool cmd_ambiguous(const vp_fw_t *fw, const vp_cmd_t *c)
{
    return fw->mode != VP_MODE_PHASE && (c->flags & VP_CMD_F_GAMMA) && !(c->flags & VP_CMD_F_MODE);
}

/* the fields of an intact CMD whatever its CRC or ranges (a decoder leaves its output alone on
 * error): the code received (NOP when it is no command) and the counter, for its ACK */
static void cmd_fields(const vp_can_frame_t *f, vp_cmd_t *m)
{
    memset(m, 0, sizeof *m);
    m->cmd = f->data[0] <= (uint8_t)VP_CMD_SET ? f->data[0] : (uint8_t)VP_CMD_NOP;
    m->mode = f->data[1];
    m->counter = (uint8_t)(f->data[VP_DLC_CMD - 2u] & 0x0Fu);
    m->flags = (uint8_t)(f->data[VP_DLC_CMD - 2u] & 0xF0u);
}

/* a resend of the last authentic CMD within VP_FW_CMD_REPEAT_US: its ACK may have been lost */
static bool cmd_repeat(const vp_fw_t *fw, const vp_can_frame_t *f)
{
    return fw->cmd_seen && fw->t_now - fw->t_cmd < VP_FW_CMD_REPEAT_US && f->dlc == VP_DLC_CMD &&
           (f->flags & (VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR)) == 0u &&
           memcmp(fw->cmd_last, f->data, sizeof fw->cmd_last) == 0;
}

/* CMD, from any number of tools: fresh when sealed with this boot's token and the next command
 * counter (vp_fw_cmd_open; a resend of the last one is a repeat, answered again). Every CMD
 * received intact is answered by an ACK: the result, or NOT_FRESH for one sealed the old way;
 * a recorded one (another boot's token, a used counter) is refused and counted, unanswered. */
static void rx_cmd(vp_fw_t *fw, const vp_can_frame_t *f, vp_fw_txq_t *q)
{
    vp_cmd_t m;
    if (cmd_repeat(fw, f)) {
        count(fw, VP_E_REPEAT);
        cmd_fields(f, &m);
        vp_fw_tx_ack(fw, q, &m, fw->ack_last);
        return;
    }
    bool plain;
    vp_rc_t rc = vp_fw_cmd_open(fw, f, &m, &plain);
    if (rc == VP_E_AUTH) {
        count(fw, rc);
        if (plain) {
            cmd_fields(f, &m);
            vp_fw_tx_ack(fw, q, &m, VP_ACK_NOT_FRESH);
        }
        return;
    }
    uint8_t result = VP_ACK_REFUSED_RANGE;
    if (rc == VP_E_RANGE) {
        cmd_fields(f, &m); /* intact, a field outside the protocol */
    } else if (rc == VP_OK && !cmd_in_range(fw, &m)) {
        rc = VP_E_RANGE;
        result = cmd_ambiguous(fw, &m) ? VP_ACK_AMBIGUOUS : VP_ACK_REFUSED_RANGE;
    }
    count(fw, rc);
    if (rc != VP_OK && rc != VP_E_RANGE) {
        return;
    }
    memcpy(fw->cmd_last, f->data, sizeof fw->cmd_last);
    fw->t_cmd = fw->t_now;
    fw->cmd_seen = true;
    if (rc == VP_OK) {
        result = handle_cmd(fw, &m);
    }
    fw->ack_last = result;
    vp_fw_tx_ack(fw, q, &m, result);
}

/* SDO requests to us: a download (write) must be sealed (vp_fw_sdo_open), else it is refused
 * with an abort and counted */
static void rx_sdo(vp_fw_t *fw, const vp_can_frame_t *f, vp_fw_txq_t *q)
{
    vp_sdo_t m;
    vp_rc_t rc = vp_decode_sdo(f, true, &m);
    const uint8_t sub = m.sub;
    if (rc == VP_OK && vp_fw_sdo_open(fw, &m) != 0) {
        rc = VP_E_AUTH;
    }
    count(fw, rc);
    if (rc == VP_OK) {
        vp_fw_sdo_serve(fw, &m, sub, q);
    } else if (rc == VP_E_AUTH) {
        vp_fw_sdo_refuse(fw, &m, VP_SDO_ABORT_AUTH, q);
    }
}

/* the plant's EMCY with an error code: its drive watchdog tripped */
static void rx_emcy(vp_fw_t *fw, const vp_can_frame_t *f)
{
    vp_emcy_t m;
    vp_rc_t rc = vp_decode_emcy(f, &m);
    count(fw, rc);
    if (rc == VP_OK && m.code != VP_EMCY_NO_ERROR) {
        vp_fw_enter_fault(fw, VP_FLT_DRIVE_WDG);
    }
}

/* heartbeats of any node are counted; the plant's feeds its supervision, and its boot-up asks
 * for our FRESH at once (the plant binds to this boot's token) */
static void rx_hb(vp_fw_t *fw, const vp_can_frame_t *f)
{
    vp_hb_t m;
    vp_rc_t rc = vp_decode_hb(f, &m);
    count(fw, rc);
    if (rc == VP_OK && m.node == VP_NODE_PLANT) {
        fw->have_hb = true;
        fw->t_hb = fw->t_now;
        if (m.state == VP_NMT_BOOTUP) {
            fw->fresh_pending = true;
        }
    }
}

void vp_fw_rx_frame(vp_fw_t *fw, const vp_can_frame_t *f, vp_fw_txq_t *q)
{
    if (vp_fw_own_id(f->id) && (f->flags & (VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR)) == 0u) {
        vp_fw_rx_own(fw, f);
        return;
    }
    switch (f->id) {
    case VP_ID_SYNC:
        rx_sync(fw, f);
        return;
    case VP_ID_ENC:
    case VP_ID_ENCF: /* one of them per tick: the second is a repeat */
        rx_enc(fw, f);
        return;
    case VP_ID_ACC:
        rx_acc(fw, f);
        return;
    case VP_ID_CMD:
        rx_cmd(fw, f, q);
        return;
    case VP_ID_SDO_RX(VP_NODE_FW):
        rx_sdo(fw, f, q);
        return;
    case VP_ID_EMCY(VP_NODE_PLANT):
        rx_emcy(fw, f);
        return;
    case VP_ID_FRESH(VP_NODE_PLANT):
        vp_fw_rx_fresh(fw, f);
        return;
    default:
        break;
    }
    if (f->id > VP_ID_HB(0u) && f->id <= VP_ID_HB(VP_NODE_MAX)) {
        rx_hb(fw, f);
        return;
    }
    count(fw, VP_E_ID); /* not for us; not part of the E2E rate */
}
