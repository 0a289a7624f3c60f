/* HAL-private helpers shared by the backends (not part of the public contract). */
#ifndef HAL_FRAME_H
#define HAL_FRAME_H

#include "vp/proto.h"

#include <stddef.h>

/* 0 if the frame can be sent on classic CAN (dlc <= 8, id fits, no error flag);
 * else -EINVAL with a message */
int hal_frame_check(const vp_can_frame_t *f, char *err, size_t errlen);
/* the canonical copy every backend delivers: data bytes past dlc (all of them
 * for RTR) are zero, so that logs of different backends compare byte for byte */
void hal_frame_normalize(vp_can_frame_t *out, const vp_can_frame_t *in);

#endif
