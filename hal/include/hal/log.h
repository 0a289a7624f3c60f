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

/* A program's flight recorder: the last `cap` frames in memory (one allocation at open, no
 * system call per frame), written to a candump log at close. Off (every call a no-op) when
 * opened with path NULL. */
typedef struct {
    hal_canring_t ring;
    hal_canring_rec_t *buf;
    hal_canlog_t log;
    int on;
} hal_blackbox_t;
/* 0 ok (also for path NULL: off), -1 with message (no memory, file not writable) */
int hal_blackbox_open(hal_blackbox_t *b, const char *path, const char *iface, size_t cap, char *err,
                      size_t errlen);
void hal_blackbox_push(hal_blackbox_t *b, uint64_t t_us, const vp_can_frame_t *f);
/* writes the held frames (oldest first) and frees; 0, or -errno of the first write error */
int hal_blackbox_close(hal_blackbox_t *b);

/* A program's bus recording: a candump log (--log) and a flight recorder (--blackbox), each
 * optional, the same stamps in both. Zero-initialised it is off and closing it is a no-op. */
typedef struct {
    hal_canlog_t log;
    int have_log;
    hal_blackbox_t bb;
} hal_canrec_t;
/* log_path / bb_path NULL: that one off. Both files are opened here, so that a bad path fails
 * before the bus is touched. 0 ok, -1 with message ("--log: ..." or "--blackbox: ..."; what
 * was opened is closed again) */
int hal_canrec_open(hal_canrec_t *r, const char *log_path, const char *bb_path, const char *iface,
                    size_t bb_cap, char *err, size_t errlen);
/* 1 when anything records */
int hal_canrec_on(const hal_canrec_t *r);
void hal_canrec_push(hal_canrec_t *r, uint64_t t_us, const vp_can_frame_t *f);
/* writes the flight recorder and closes both; 0, or -1 with a message naming the failed one */
int hal_canrec_close(hal_canrec_t *r, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
