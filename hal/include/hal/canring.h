/*
 * HAL seam: a flight recorder for CAN frames. Keeps the last `cap` frames with
 * their time stamps in a caller-provided buffer (no heap, no I/O); written out
 * (e.g. as a candump log) only when asked, so recording costs no system call
 * on the tick path -- for timing-sensitive runs that a file log would perturb.
 */
#ifndef HAL_CANRING_H
#define HAL_CANRING_H

#include "vp/proto.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint64_t t_us;
    vp_can_frame_t f;
} hal_canring_rec_t;

typedef struct {
    hal_canring_rec_t *rec;
    size_t cap;
    size_t next;    /* slot of the next record */
    uint64_t total; /* records pushed */
} hal_canring_t;

/* buf of cap records (cap > 0); returns 0, or -1 for a NULL buffer or cap 0 */
int hal_canring_init(hal_canring_t *r, hal_canring_rec_t *buf, size_t cap);
void hal_canring_push(hal_canring_t *r, uint64_t t_us, const vp_can_frame_t *f);
/* records held (at most cap), oldest first: i in [0, count) */
size_t hal_canring_count(const hal_canring_t *r);
const hal_canring_rec_t *hal_canring_at(const hal_canring_t *r, size_t i);
/* records pushed but overwritten */
uint64_t hal_canring_lost(const hal_canring_t *r);

#ifdef __cplusplus
}
#endif
#endif
