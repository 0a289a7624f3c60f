/* CAN flight recorder (see hal/canring.h): pure, no OS calls, no heap. */
#include "hal/canring.h"

int hal_canring_init(hal_canring_t *r, hal_canring_rec_t *buf, size_t cap)
{
    if (r == NULL || buf == NULL || cap == 0u) {
        return -1;
    }
    r->rec = buf;
    r->cap = cap;
    r->next = 0u;
    r->total = 0u;
    return 0;
}

void hal_canring_push(hal_canring_t *r, uint64_t t_us, const vp_can_frame_t *f)
{
    hal_canring_rec_t *d = &r->rec[r->next];
    d->t_us = t_us;
    d->f = *f;
    r->next = (r->next + 1u == r->cap) ? 0u : r->next + 1u;
    r->total++;
}

size_t hal_canring_count(const hal_canring_t *r)
{
    return r->total < (uint64_t)r->cap ? (size_t)r->total : r->cap;
}

const hal_canring_rec_t *hal_canring_at(const hal_canring_t *r, size_t i)
{
    size_t n = hal_canring_count(r);
    if (i >= n) {
        return NULL;
    }
    /* the oldest record is at `next` once the ring has wrapped, at 0 before */
    size_t first = (n == r->cap) ? r->next : 0u;
    size_t k = first + i;
    if (k >= r->cap) {
        k -= r->cap;
    }
    return &r->rec[k];
}

uint64_t hal_canring_lost(const hal_canring_t *r)
{
    return r->total - (uint64_t)hal_canring_count(r);
}
