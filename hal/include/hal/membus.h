/*
 * In-memory CAN bus: the very same frames between nodes of one process.
 * A frame sent on one port is delivered, in send order, to every other port
 * whose filters accept it (a broadcast medium, like CAN). Fixed-size queues,
 * no heap; a full queue counts the frame as rx_dropped on that port (never
 * silent). Single-threaded: recv never blocks (a timeout just polls).
 * The hal_can_t given to hal_membus_open must stay at its address until it is
 * closed (the bus counts rx_dropped into it). Filters: none (the default, or
 * set_filters with n == 0) accept every frame.
 */
#ifndef HAL_MEMBUS_H
#define HAL_MEMBUS_H

#include "hal/can.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HAL_MEMBUS_PORTS 8
#define HAL_MEMBUS_QUEUE 256
#define HAL_MEMBUS_FILTERS 16

typedef struct hal_membus hal_membus_t;

typedef struct {
    hal_membus_t *bus;
    int index;
    vp_can_frame_t q[HAL_MEMBUS_QUEUE];
    unsigned head, count;
    hal_can_filter_t flt[HAL_MEMBUS_FILTERS];
    size_t nflt;
    bool open;
    hal_can_t *can; /* the handle this port is open as (rx_dropped is counted there) */
} hal_membus_port_t;

struct hal_membus {
    char name[32];
    hal_membus_port_t port[HAL_MEMBUS_PORTS];
};

void hal_membus_init(hal_membus_t *bus, const char *name);
/* opens the next free port as a hal_can_t named after the bus; 0 ok, -ENOSPC when full */
int hal_membus_open(hal_membus_t *bus, hal_can_t *c);

#ifdef __cplusplus
}
#endif
#endif
