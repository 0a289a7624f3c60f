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

bool vp_frame_same(const vp_can_frame_t *a, const vp_can_frame_t *b)
{
    const uint8_t fmt = VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR;
    if (a->id != b->id || a->dlc != b->dlc || (a->flags & fmt) != (b->flags & fmt) || a->dlc > 8u) {
        return false;
    }
    return (a->flags & VP_CAN_F_RTR) != 0u || memcmp(a->data, b->data, a->dlc) == 0;
}

bool vp_echo_is(const vp_echo_t *e, const vp_can_frame_t *f)
{
    for (unsigned i = 0; i < e->n; i++) {
        if (vp_frame_same(&e->sent[i], f)) {
            return true;
        }
    }
    return false;
}
