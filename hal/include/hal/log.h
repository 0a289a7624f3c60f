/*
 * HAL seam: log sinks. A candump-format bus recorder (what canplayer and
 * python-can read) and a plain text sink, both writing to a FILE or a buffer.
 */
#ifndef HAL_LOG_H
#define HAL_LOG_H

#include "hal/canring.h"
#include "vp/proto.h"

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    FILE *fp;
    char iface[32];
    uint64_t lines;
    int error;  /* first write error (errno), 0 if none */
    void *vbuf; /* stdio buffer owned by the sink (files other than stdout) */
} hal_canlog_t;

/* path "-" is stdout; returns 0 or -errno with message */
int hal_canlog_open(hal_canlog_t *lg, const char *path, const char *iface, char *err,
                    size_t errlen);
/* records one frame stamped with t_us (simulated time in lockstep, wall time otherwise) */
void hal_canlog_write(hal_canlog_t *lg, uint64_t t_us, const vp_can_frame_t *f);
/* records every frame of a flight recorder, oldest first */
void hal_canlog_write_ring(hal_canlog_t *lg, const hal_canring_t *r);
/* flushes and closes (stdout is flushed, not closed); 0, or -errno of the first write error */
int hal_canlog_close(hal_canlog_t *lg);

#ifdef __cplusplus
}
#endif
#endif
