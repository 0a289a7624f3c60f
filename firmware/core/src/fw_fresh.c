/*
 * Freshness of commands and the duplicate-node check (vp/proto.h "freshness", firmware/README.md
 * "Freshness"): the boot token and command counter, CMD and SDO downloads checked against them,
 * the plant's epoch token for TORQUE, the FRESH announcement, and frames with our own ids.
 */
#include "fw_int.h"

#include <string.h>

void vp_fw_set_boot_token(vp_fw_t *fw, uint32_t token)
{
    fw->fv.token = token != 0u ? token : vp_fv_token(0u, VP_NODE_FW);
    fw->fv.counter = (uint16_t)(fw->fv.token >> 16);
}

void vp_fw_set_legacy(vp_fw_t *fw, bool on)
{
    fw->legacy = on;
}

/* the ids this node sends: another sender of one is a second node with our id (or a recording
 * played onto the bus) */
bool vp_fw_own_id(uint32_t id)
{
    return vp_id_sender(id) == VP_NODE_FW;
}

void vp_fw_rx_own(vp_fw_t *fw, const vp_can_frame_t *f)
{
    if (vp_echo_is(&fw->echo, f)) {
        fw->echoes++; /* our own frame come back (vp/proto.h, "own-frame echoes") */
        return;
    }
    vp_rx_stats_count(&fw->rx, VP_E_ID);
    fw->dup_frames++;
    vp_fw_enter_fault(fw, VP_FLT_DUP_NODE);
}

/* the plant's FRESH: its epoch token, which TORQUE is sealed for */
void vp_fw_rx_fresh(vp_fw_t *fw, const vp_can_frame_t *f)
{
    vp_fresh_t m;
    vp_rc_t rc = vp_decode_fresh(f, &m);
    if (rc == VP_OK && m.node != VP_NODE_PLANT) {
        rc = VP_E_ID;
    }
    vp_rx_stats_count(&fw->rx, rc);
    if (rc == VP_OK) {
        fw->plant_token = m.token;
    }
}

vp_rc_t vp_fw_cmd_open(vp_fw_t *fw, const vp_can_frame_t *f, vp_cmd_t *m, bool *plain)
{
    *plain = false;
    if (fw->legacy) {
        return vp_decode_cmd(f, m);
    }
    vp_rc_t rc = vp_decode_cmd_fv(f, &fw->fv, m);
    if (rc == VP_OK || rc == VP_E_RANGE) {
        fw->fv.counter++; /* used: the same frame again is no longer fresh */
    } else if (rc == VP_E_AUTH) {
        fw->cmd_refused++;
        const vp_rc_t prc = vp_decode_cmd(f, m);
        *plain = prc == VP_OK || prc == VP_E_RANGE; /* intact, sealed the old way */
    }
    return rc;
}

int vp_fw_sdo_open(vp_fw_t *fw, vp_sdo_t *m)
{
    if (fw->legacy || (m->cs & 0xE0u) != 0x20u) {
        return 0; /* uploads (reads) are not sealed */
    }
    if (m->sub != vp_sdo_auth(m, &fw->fv)) {
        fw->cmd_refused++;
        return -1;
    }
    fw->fv.counter++;
    m->sub = 0u; /* the object's sub-index */
    return 0;
}

void vp_fw_encode_torque(const vp_fw_t *fw, const vp_torque_t *t, vp_can_frame_t *f)
{
    if (fw->legacy) {
        vp_encode_torque(t, f);
    } else {
        vp_encode_torque_fv(t, fw->fv.token, fw->plant_token, f);
    }
}

void vp_fw_tx_fresh(vp_fw_t *fw, vp_fw_txq_t *q, bool boot)
{
    if (fw->legacy) {
        return;
    }
    vp_fresh_t m = {VP_NODE_FW, fw->fv.token, fw->fv.counter, fw->ctr_fresh,
                    boot ? VP_FRESH_F_BOOT : 0u};
    fw->ctr_fresh = (uint8_t)((fw->ctr_fresh + 1u) & 0x0Fu);
    vp_can_frame_t f;
    vp_encode_fresh(&m, &f);
    vp_fw_tx_push(fw, q, &f);
    fw->fresh_pending = false;
}
