/*
 * HAL seam: a CAN port. The pure libraries never see it; thin programs open a
 * backend and pass frames between it and the codec.
 * Backends: hal/linux (SocketCAN raw sockets, link control via libsocketcan),
 * hal/mem (in-memory bus, same frames between nodes of one process),
 * hal/mcu (the microcontroller's CAN peripheral, later).
 */
#ifndef HAL_CAN_H
#define HAL_CAN_H

#include "vp/proto.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* return codes of the HAL: >= 0 success, < 0 a negated errno-style value.
 * send/set_filters: HAL_OK. recv: HAL_RECV_FRAME (a frame was written) or HAL_RECV_NONE
 * (nothing arrived within the timeout) -- two outcomes of one call, so two distinct values. */
#define HAL_OK 0
#define HAL_RECV_NONE 0
#define HAL_RECV_FRAME 1

typedef struct {
    uint32_t id;
    uint32_t mask; /* frame accepted when (frame.id & mask) == (id & mask) */
} hal_can_filter_t;

typedef enum {
    HAL_CAN_STATE_UNKNOWN = 0,
    HAL_CAN_STATE_ACTIVE,  /* error active */
    HAL_CAN_STATE_WARNING, /* error warning */
    HAL_CAN_STATE_PASSIVE, /* error passive */
    HAL_CAN_STATE_BUS_OFF,
    HAL_CAN_STATE_STOPPED,
    HAL_CAN_STATE_VIRTUAL /* vcan / in-memory: no controller state */
} hal_can_state_t;
const char *hal_can_state_str(hal_can_state_t st);

typedef struct {
    uint64_t tx_frames;
    uint64_t rx_frames;
    uint64_t tx_errors;    /* send failed (buffer full, link down) */
    uint64_t rx_dropped;   /* frames lost before we could read them (kernel / queue overflow) */
    uint64_t error_frames; /* error frames received from the controller */
} hal_can_counters_t;

typedef struct hal_can hal_can_t;

struct hal_can_ops {
    /* 0 sent (queued to the bus), < 0 error (counted in cnt.tx_errors, message in err) */
    int (*send)(hal_can_t *c, const vp_can_frame_t *f);
    /* optional: n frames in order, in as few system calls as the backend can;
     * 0 all sent, < 0 the first error (frames before it were sent) */
    int (*send_batch)(hal_can_t *c, const vp_can_frame_t *f, size_t n);
    /* timeout_us < 0: block; 0: poll. returns HAL_RECV_FRAME, HAL_RECV_NONE (timeout), -EINTR
     * when a signal interrupted the wait, other < 0 error */
    int (*recv)(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us);
    /* frame accepted when any filter matches; n == 0 accepts every frame (the default).
     * Only the identifier bits take part: flags (EXT/RTR) are not compared. */
    int (*set_filters)(hal_can_t *c, const hal_can_filter_t *flt, size_t n);
    hal_can_state_t (*state)(hal_can_t *c);
    void (*close)(hal_can_t *c);
};

struct hal_can {
    const struct hal_can_ops *ops;
    void *ctx;
    int fd; /* pollable descriptor, -1 if none */
    char name[32];
    hal_can_counters_t cnt;
    char err[128]; /* last error message */
};

static inline int hal_can_send(hal_can_t *c, const vp_can_frame_t *f)
{
    return c->ops->send(c, f);
}
static inline int hal_can_send_batch(hal_can_t *c, const vp_can_frame_t *f, size_t n)
{
    if (c->ops->send_batch) {
        return c->ops->send_batch(c, f, n);
    }
    for (size_t i = 0; i < n; i++) {
        int r = c->ops->send(c, &f[i]);
        if (r < 0) {
            return r;
        }
    }
    return 0;
}
/* f[0..n) in order, a full transmit queue waited out: after -ENOBUFS or -EAGAIN (each attempt of
 * the socketcan backend has waited up to 10 ms for room) the frames not yet sent are tried again
 * while again(ctx) returns true. Lockstep passes its peer-liveness test: a slow bus is waited
 * for as a slow peer is, or the tick's burst would lose a frame and both nodes wait for the
 * answer to it. again NULL: one attempt (real time: a full queue loses the frames, as a
 * controller's full mailboxes do). 0 all sent, else the last error; *sent (may be NULL) how
 * many were sent, *retries (may be NULL) the attempts after the first. */
int hal_can_send_all(hal_can_t *c, const vp_can_frame_t *f, size_t n, bool (*again)(void *ctx),
                     void *ctx, size_t *sent, unsigned *retries);
static inline int hal_can_recv(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us)
{
    return c->ops->recv(c, f, timeout_us);
}
static inline int hal_can_set_filters(hal_can_t *c, const hal_can_filter_t *flt, size_t n)
{
    return c->ops->set_filters ? c->ops->set_filters(c, flt, n) : 0;
}
static inline hal_can_state_t hal_can_state(hal_can_t *c)
{
    return c->ops->state ? c->ops->state(c) : HAL_CAN_STATE_UNKNOWN;
}
static inline void hal_can_close(hal_can_t *c)
{
    if (c->ops && c->ops->close) {
        c->ops->close(c);
    }
    c->ops = NULL;
}

#ifdef __cplusplus
}
#endif
#endif
