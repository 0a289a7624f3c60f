/*
 * The host side of the firmware: when to step the portable core. Shared by the
 * vp-fw program (SocketCAN) and in-process runs over the in-memory bus, so both
 * step the core on exactly the same frames with exactly the same tick times.
 *
 * SYNC mode (the plant is the time master, PX4-lockstep style): a SYNC opens a
 * tick, the tick's ENC closes it and the core steps with every frame received
 * since the previous step. Tick time = SYNC count x I/O period, so a lockstep
 * run is deterministic. Before the first SYNC the core does not run. When the
 * bus falls silent, fwhost_on_idle() advances time by the wall-clock gap and
 * steps, so the core's timeouts fire and it commands zero torque.
 *
 * Stale ticks: a host that fell behind its receive queue (a stalled process, a
 * restart while the plant ran on) must not work through old ticks: its answers
 * would be late, and with a 4-bit counter an answer 16 ticks late looks fresh to
 * the plant -- a silent 16 ms loop delay (seen: a limit cycle at the torque
 * limits after a controller restart). fwhost_drop_stale() keeps only the newest
 * tick of what has queued up; the clock still counts the dropped ones.
 */
#ifndef VP_FWHOST_H
#define VP_FWHOST_H

#include "vp/fw.h"
#include "vp/proto.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define FWHOST_RX_MAX 64
#define FWHOST_TX_MAX 32

typedef struct {
    vp_fw_t fw;
    uint32_t io_us;
    vp_can_frame_t rx[FWHOST_RX_MAX];
    size_t nrx;
    uint64_t rx_overflow; /* frames that did not fit before a step: counted, not silently lost */
    bool seen_sync;
    bool tick_open;
    bool lockstep; /* the plant announced lockstep in its last SYNC */
    uint8_t last_sync_counter;
    uint64_t now_us;
    uint64_t steps;
    uint64_t idle_steps;
    uint64_t ticks_without_enc;
    uint64_t stale_ticks;  /* ticks dropped unprocessed: newer ones were already queued */
    uint64_t stale_frames; /* their sensor frames (SYNC, ENC, ACC, DISP) */
    bool autostart;
    vp_cmd_t autostart_cmd;
} fwhost_t;

int fwhost_init(fwhost_t *h, const vp_fw_params_t *p);
/* request a START at the first tick, injected as a CMD frame (same path as a tool's) */
void fwhost_autostart(fwhost_t *h, float omega_rad_s, float gamma_deg);
/* the HZ,DEG argument of --autostart: 0 <= HZ < 100, -180 <= DEG <= 180; 0 ok, -1 with the
 * message every host program gives */
int fwhost_parse_autostart(const char *arg, float *hz, float *deg, char *err, size_t errlen);
/* a host program's controller: the parameter set checked as a whole (the message names the
 * first offending parameter), the core initialised, and with `autostart` a START at the first
 * tick at hz, deg. 0 ok, -1 with message */
int fwhost_start(fwhost_t *h, const vp_fw_params_t *p, bool autostart, float hz, float deg,
                 char *err, size_t errlen);
/* feed one received frame; returns the number of frames to send (written to tx) */
size_t fwhost_on_frame(fwhost_t *h, const vp_can_frame_t *f, vp_can_frame_t *tx, size_t cap);
/* frames b[0..n) were queued at once (read without waiting). If a SYNC comes after other
 * sensor frames, everything before the last SYNC is history: those sensor frames are removed
 * (an open tick is closed without a step), the clock advances over their SYNCs, other frames
 * (CMD, SDO, heartbeats, EMCY) stay in order. Returns the new n; feed b[0..n) to
 * fwhost_on_frame() as usual. */
size_t fwhost_drop_stale(fwhost_t *h, vp_can_frame_t *b, size_t n);
/* b[0..n) received; reads on with recv (returns 1 with a frame, anything else: nothing more
 * queued) into b (capacity cap) until the queue is empty, applying fwhost_drop_stale whenever b
 * is full, so that a backlog longer than cap also ends on its newest tick. Returns the frames
 * to feed to fwhost_on_frame(). */
size_t fwhost_gather(fwhost_t *h, vp_can_frame_t *b, size_t cap, size_t n,
                     int (*recv)(void *ctx, vp_can_frame_t *f), void *ctx);
/* a tick was opened by SYNC but its ENC did not come: step without it */
size_t fwhost_close_tick(fwhost_t *h, vp_can_frame_t *tx, size_t cap);
/* the bus has been silent for elapsed_us of wall time */
size_t fwhost_on_idle(fwhost_t *h, uint64_t elapsed_us, vp_can_frame_t *tx, size_t cap);

/* object-dictionary index of a parameter or diagnostic by name; 0 ok, -1 unknown */
int fwhost_param_find(const char *name, uint16_t *index);
const char *fwhost_sdo_abort_str(uint32_t code);
/* NAME=VALUE: the parameter's name (into name), dictionary index and value, without applying
 * it; 0 ok, -1 with message (not NAME=VALUE, unknown parameter, not a number) */
#define FWHOST_NAME_MAX 64
int fwhost_param_parse_kv(const char *kv, char name[FWHOST_NAME_MAX], uint16_t *index, float *value,
                          char *err, size_t errlen);
/* NAME=VALUE against the core's parameter table; 0 ok, -1 with message */
int fwhost_param_set_kv(vp_fw_params_t *p, const char *kv, char *err, size_t errlen);

/* the core's object dictionary as text (vp_fw_obj_info, one table: fw_params.def, fw_diag.def):
 * "REAL32", "UNSIGNED32", "INTEGER32"; "rw", "rw, not running", "rw, phase mode", "ro" */
const char *fwhost_obj_type_str(const vp_fw_obj_info_t *o);
/* a table value as text: integral values as integers, others with the fewest digits that
 * read back to the same float */
#define FWHOST_NUM_MAX 32
const char *fwhost_num_str(float v, char buf[FWHOST_NUM_MAX]);
const char *fwhost_obj_access_str(const vp_fw_obj_info_t *o);
/* vp-fw --list-params: every object with index, type, access, default, range, unit, meaning */
void fwhost_params_list(FILE *f);
/* vp-fw --params-md: the same as the Markdown tables of firmware/README.md */
void fwhost_params_print_md(FILE *f);

#endif
