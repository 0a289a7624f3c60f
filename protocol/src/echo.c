/* Own-frame echoes (vp/proto.h, "own-frame echoes"): the last frames a node sent, so that a copy
 * of one coming back is told from a second node with the same id. */
#include "vp/proto.h"

#include <string.h>

void vp_echo_sent(vp_echo_t *e, const vp_can_frame_t *f)
{
    e->sent[e->next] = *f;
    e->next = (uint8_t)((e->next + 1u) % VP_ECHO_N);
    if (e->n < VP_ECHO_N) {
        e->n++;
    }
}

static bool same(const vp_can_frame_t *a, const vp_can_frame_t *b)
{
    const uint8_t fmt = VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR;
    if (a->id != b->id || a->dlc != b->dlc || (a->flags & fmt) != (b->flags & fmt) || a->dlc > 8u) {
        return false;
    }
    return (a->flags & VP_CAN_F_RTR) != 0u || memcmp(a->data, b->data, a->dlc) == 0;
}

static vp_rc_t check_layout(const vp_can_frame_t *f)
{
    union {
        vp_sync_t sy;
        vp_enc_t en;
        vp_acc_t ac;
        vp_disp_t di;
        vp_status_t st;
        vp_orbit_t orb;
        vp_loop_t lo;
        vp_shape_t sh;
        vp_shapeq_t sq;
        vp_ack_t ak;
        vp_fresh_t fr;
        vp_hb_t hb;
        vp_emcy_t em;
    } u;
    switch (f->id) {
    case VP_ID_SYNC:
        return vp_decode_sync(f, &u.sy);
    case VP_ID_ENC:
        return vp_decode_enc(f, &u.en);
    case VP_ID_ACC:
        return vp_decode_acc(f, &u.ac);
    case VP_ID_DISP:
        return vp_decode_disp(f, &u.di);
    case VP_ID_STATUS:
        return vp_decode_status(f, &u.st);
    case VP_ID_ORBIT:
        return vp_decode_orbit(f, &u.orb);
    case VP_ID_LOOP:
        return vp_decode_loop(f, &u.lo);
    case VP_ID_SHAPE:
        return vp_decode_shape(f, &u.sh);
    case VP_ID_SHAPEQ:
        return vp_decode_shapeq(f, &u.sq);
    case VP_ID_ACK:
        return vp_decode_ack(f, &u.ak);
    case VP_ID_TORQUE:
        return f->dlc == VP_DLC_TORQUE ? VP_OK : VP_E_DLC;
    case VP_ID_CMD:
        return f->dlc == VP_DLC_CMD ? VP_OK : VP_E_DLC;
    default:
        break;
    }
    if (f->id >= VP_ID_FRESH(1u) && f->id <= VP_ID_FRESH(0x3Fu)) {
        return vp_decode_fresh(f, &u.fr);
    }
    if (f->id >= VP_ID_HB(1u) && f->id <= VP_ID_HB(0x7Fu)) {
        return vp_decode_hb(f, &u.hb);
    }
    if (f->id >= VP_ID_EMCY(1u) && f->id <= VP_ID_EMCY(0x7Fu)) {
        return vp_decode_emcy(f, &u.em);
    }
    if ((f->id & ~0x7Fu) == 0x580u || (f->id & ~0x7Fu) == 0x600u) {
        return f->dlc == VP_DLC_SDO ? VP_OK : VP_E_DLC;
    }
    return VP_OK;
}

vp_rc_t vp_frame_check(const vp_can_frame_t *f)
{
    if ((f->flags & (VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR)) != 0u) {
        return VP_E_FORMAT;
    }
    const vp_rc_t rc = check_layout(f);
    return rc == VP_E_RANGE ? VP_OK : rc;
}

bool vp_echo_is(const vp_echo_t *e, const vp_can_frame_t *f)
{
    for (unsigned i = 0; i < e->n; i++) {
        if (same(&e->sent[i], f)) {
            return true;
        }
    }
    return false;
}
