/*
 * In-memory CAN bus (see hal/membus.h). Pure: no OS calls, no heap, no
 * threads. A send copies the frame into the queue of every other open port
 * whose filters accept it; a full queue counts rx_dropped on that port.
 */
#include "hal/membus.h"

#include "hal_frame.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

static hal_membus_port_t *mb_port(hal_can_t *c)
{
    hal_membus_port_t *p = c->ctx;
    return (p && p->open && p->can == c) ? p : NULL;
}

static bool mb_accepts(const hal_membus_port_t *p, uint32_t id)
{
    if (p->nflt == 0) {
        return true;
    }
    for (size_t i = 0; i < p->nflt; i++) {
        if ((id & p->flt[i].mask) == (p->flt[i].id & p->flt[i].mask)) {
            return true;
        }
    }
    return false;
}

static int mb_send(hal_can_t *c, const vp_can_frame_t *f)
{
    hal_membus_port_t *p = mb_port(c);
    if (!p) {
        snprintf(c->err, sizeof c->err, "%s: send on a closed port", c->name);
        return -EBADF;
    }
    int rc = hal_frame_check(f, c->err, sizeof c->err);
    if (rc < 0) {
        c->cnt.tx_errors++;
        return rc;
    }
    vp_can_frame_t nf;
    hal_frame_normalize(&nf, f);
    hal_membus_t *bus = p->bus;
    for (int i = 0; i < HAL_MEMBUS_PORTS; i++) {
        hal_membus_port_t *q = &bus->port[i];
        if (q == p || !q->open || !mb_accepts(q, nf.id)) {
            continue;
        }
        if (q->count >= HAL_MEMBUS_QUEUE) {
            if (q->can) {
                q->can->cnt.rx_dropped++;
            }
            continue;
        }
        q->q[(q->head + q->count) % HAL_MEMBUS_QUEUE] = nf;
        q->count++;
    }
    c->cnt.tx_frames++;
    return 0;
}

static int mb_recv(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us)
{
    (void)timeout_us; /* single-threaded: nothing can arrive while we wait */
    hal_membus_port_t *p = mb_port(c);
    if (!p) {
        snprintf(c->err, sizeof c->err, "%s: recv on a closed port", c->name);
        return -EBADF;
    }
    if (p->count == 0) {
        return HAL_RECV_NONE;
    }
    *f = p->q[p->head];
    p->head = (p->head + 1u) % HAL_MEMBUS_QUEUE;
    p->count--;
    c->cnt.rx_frames++;
    return HAL_RECV_FRAME;
}

static int mb_set_filters(hal_can_t *c, const hal_can_filter_t *flt, size_t n)
{
    hal_membus_port_t *p = mb_port(c);
    if (!p) {
        snprintf(c->err, sizeof c->err, "%s: set_filters on a closed port", c->name);
        return -EBADF;
    }
    if (n > HAL_MEMBUS_FILTERS || (n > 0 && !flt)) {
        snprintf(c->err, sizeof c->err, "%s: %zu filters (at most %d)", c->name, n,
                 HAL_MEMBUS_FILTERS);
        return -EINVAL;
    }
    if (n > 0) {
        memcpy(p->flt, flt, n * sizeof *flt);
    }
    p->nflt = n;
    return 0;
}

static hal_can_state_t mb_state(hal_can_t *c)
{
    return mb_port(c) ? HAL_CAN_STATE_VIRTUAL : HAL_CAN_STATE_STOPPED;
}

static void mb_close(hal_can_t *c)
{
    hal_membus_port_t *p = mb_port(c);
    if (p) {
        p->open = false;
        p->count = 0;
        p->head = 0;
        p->nflt = 0;
        p->can = NULL;
    }
    c->ctx = NULL;
    c->fd = -1;
}

static const struct hal_can_ops mb_ops = {
    .send = mb_send,
    .recv = mb_recv,
    .set_filters = mb_set_filters,
    .state = mb_state,
    .close = mb_close,
};

void hal_membus_init(hal_membus_t *bus, const char *name)
{
    memset(bus, 0, sizeof *bus);
    if (name) {
        size_t n = strlen(name);
        if (n >= sizeof bus->name) {
            n = sizeof bus->name - 1;
        }
        memcpy(bus->name, name, n);
    }
    for (int i = 0; i < HAL_MEMBUS_PORTS; i++) {
        bus->port[i].bus = bus;
        bus->port[i].index = i;
    }
}

int hal_membus_open(hal_membus_t *bus, hal_can_t *c)
{
    memset(c, 0, sizeof *c);
    c->fd = -1;
    memcpy(c->name, bus->name, sizeof c->name);
    for (int i = 0; i < HAL_MEMBUS_PORTS; i++) {
        hal_membus_port_t *p = &bus->port[i];
        if (p->open) {
            continue;
        }
        p->open = true;
        p->head = 0;
        p->count = 0;
        p->nflt = 0;
        p->can = c;
        c->ops = &mb_ops;
        c->ctx = p;
        return 0;
    }
    snprintf(c->err, sizeof c->err, "%s: all %d ports in use", bus->name, HAL_MEMBUS_PORTS);
    return -ENOSPC;
}
