/*
 * vp-replay's engine: a recorded candump log replayed through the controller (fwhost + core),
 * open loop. Every frame the controller did not send is fed to it in log order; what it sends
 * is compared, frame by frame, with what the recorded controller sent. No option parsing and
 * no printing here (tools/vp-replay.c; tests/fuzz/fuzz_replay.c feeds arbitrary logs to it).
 */
#ifndef VP_REPLAY_LOG_H
#define VP_REPLAY_LOG_H

#include "fwhost.h"
#include "hal/log.h"
#include "vp/canlog.h"

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#define REPLAY_IGNORE_MAX 8
#define REPLAY_PEND_MAX 256
#define REPLAY_LINE_MAX 255 /* bytes of a log line, newline included */

typedef struct {
    uint32_t ignore[REPLAY_IGNORE_MAX]; /* frames with these ids are neither fed nor compared */
    size_t nignore;
    hal_canlog_t *out; /* the replayed run as a candump log, or NULL */
} replay_opts_t;

typedef struct {
    uint64_t lines, fed, recorded, replayed, matched;
    uint64_t first_diff_line;
    char first_rec[VP_CANLOG_LINE_MAX], first_rep[VP_CANLOG_LINE_MAX];
    uint64_t torque_diff;   /* TORQUE frames that differ */
    double torque_max_diff; /* N m, largest |replayed - recorded| of either channel */
    uint64_t overflow;      /* replayed answers that did not fit the comparison queue */
} replay_stats_t;

/* the log through h's controller; 0 when read to its end, -1 on a line that is not candump
 * format, too long or holds a NUL byte, or a read error, with "NAME:LINE: message" in err (the
 * offending text quoted printable: vp_canlog_quote). st is filled in either case. */
int replay_run(FILE *in, const char *name, fwhost_t *h, const replay_opts_t *o, replay_stats_t *st,
               char *err, size_t errlen);
/* the boot token of the recorded controller: its first FRESH 0x2C2 in the log, which is
 * rewound. 0 found, -1 none (a recording from before freshness), -2 not rewindable */
int replay_find_token(FILE *in, uint32_t *token);
/* the run reproduced the recording exactly */
bool replay_identical(const replay_stats_t *st);

#endif
