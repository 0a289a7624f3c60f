/*
 * candump log format, as written by `candump -l` and read by canplayer and
 * python-can:   (1436509052.249713) vcan0 181#0011223344556677
 * Standard ids as 3 hex digits, extended as 8; data bytes as upper-case hex;
 * remote frames as ID#R; error frames with CAN_ERR_FLAG (0x20000000) set in the id.
 * Pure formatting/parsing into caller buffers: no I/O.
 */
#ifndef VP_CANLOG_H
#define VP_CANLOG_H

#include "vp/proto.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VP_CANLOG_LINE_MAX 64u

/* formats one line including the trailing '\n'; returns its length, or -1 if cap is too small */
int vp_canlog_format(char *buf, size_t cap, uint64_t t_us, const char *iface,
                     const vp_can_frame_t *f);
/* parses one line (trailing newline optional); 0 ok, -1 malformed */
int vp_canlog_parse(const char *line, uint64_t *t_us, char *iface, size_t iface_cap,
                    vp_can_frame_t *f);

/* n bytes of text (a log line, anything read from a file) made fit for a message: printable
 * ASCII as is, a backslash doubled, every other byte as \xNN, a final newline dropped; cut
 * with "..." when it does not fit cap (cap < 4: empty). Returns out. */
char *vp_canlog_quote(char *out, size_t cap, const char *in, size_t n);

#ifdef __cplusplus
}
#endif
#endif
