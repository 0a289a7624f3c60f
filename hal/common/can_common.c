/* HAL common code shared by every backend: state names, frame validation. */
#include "hal_frame.h"

#include "hal/can.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

const char *hal_can_state_str(hal_can_state_t st)
{
    switch (st) {
    case HAL_CAN_STATE_UNKNOWN:
        return "unknown";
    case HAL_CAN_STATE_ACTIVE:
        return "error-active";
    case HAL_CAN_STATE_WARNING:
        return "error-warning";
    case HAL_CAN_STATE_PASSIVE:
        return "error-passive";
    case HAL_CAN_STATE_BUS_OFF:
        return "bus-off";
    case HAL_CAN_STATE_STOPPED:
        return "stopped";
    case HAL_CAN_STATE_VIRTUAL:
        return "virtual";
    }
    return "invalid";
}

int hal_frame_check(const vp_can_frame_t *f, char *err, size_t errlen)
{
    if (!f) {
        snprintf(err, errlen, "send: no frame");
        return -EINVAL;
    }
    if (f->dlc > 8u) {
        snprintf(err, errlen, "send: dlc %u > 8 (classic CAN)", (unsigned)f->dlc);
        return -EINVAL;
    }
    if (f->flags & VP_CAN_F_ERR) {
        snprintf(err, errlen, "send: error frames cannot be sent");
        return -EINVAL;
    }
    if (f->flags & ~(unsigned)(VP_CAN_F_EXT | VP_CAN_F_RTR)) {
        snprintf(err, errlen, "send: unknown frame flags 0x%02X", (unsigned)f->flags);
        return -EINVAL;
    }
    uint32_t max = (f->flags & VP_CAN_F_EXT) ? 0x1FFFFFFFu : 0x7FFu;
    if (f->id > max) {
        snprintf(err, errlen, "send: id 0x%X does not fit %s", (unsigned)f->id,
                 (f->flags & VP_CAN_F_EXT) ? "29 bits" : "11 bits (set VP_CAN_F_EXT)");
        return -EINVAL;
    }
    return 0;
}

void hal_frame_normalize(vp_can_frame_t *out, const vp_can_frame_t *in)
{
    vp_can_frame_t t;
    memset(&t, 0, sizeof t);
    t.id = in->id;
    t.dlc = in->dlc > 8u ? 8u : in->dlc;
    t.flags = in->flags;
    if (!(in->flags & VP_CAN_F_RTR)) {
        memcpy(t.data, in->data, t.dlc);
    }
    *out = t;
}

int hal_can_send_all(hal_can_t *c, const vp_can_frame_t *f, size_t n, bool (*again)(void *ctx),
                     void *ctx, size_t *sent, unsigned *retries)
{
    size_t done = 0;
    unsigned tries = 0;
    int rc = 0;
    for (;;) {
        const uint64_t before = c->cnt.tx_frames;
        rc = hal_can_send_batch(c, f + done, n - done);
        done += (size_t)(c->cnt.tx_frames - before);
        if (rc >= 0 || done >= n) {
            rc = done >= n ? 0 : rc;
            break;
        }
        if ((rc != -ENOBUFS && rc != -EAGAIN) || !again || !again(ctx)) {
            break;
        }
        tries++;
    }
    if (sent) {
        *sent = done;
    }
    if (retries) {
        *retries = tries;
    }
    return rc;
}
