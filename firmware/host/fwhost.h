/*
 * The host side of the firmware: when to step the portable core. Shared by the
 * vp-fw program (SocketCAN) and in-process runs over the in-memory bus, so both
 * step the core on exactly the same frames with exactly the same tick times.
 *
 * SYNC mode (the plant is the time master, PX4-lockstep style): a SYNC opens a
 * tick, the tick's ENC closes it and the core steps with every frame received
 * since the previous step. Tick time = SYNC count x I/O period, so a lockstep
 * run is deterministic. Before the first SYNC the core does not run.
 *
 * Silence (fwhost_on_idle): in lockstep time belongs to the plant. A silent plant is a slow
 * one and is waited for, without a step and without simulated time passing, until it has been
 * silent for peer_timeout_us of wall time (5 s): then it is dead, the whole silence becomes
 * time at once, the core's timeouts fire (SYNC_TIMEOUT: drives off) and the host program says
 * so (FWHOST_EV_PLANT_LOST); its next SYNC brings it back (FWHOST_EV_PLANT_BACK). Outside
 * lockstep (a real-time plant) the wall-clock gap advances time at once, as before.
 *
 * Own timer (real time on the controller's clock, as on an MCU): fwhost_timer_* pace the steps
 * on the host's clock scaled by a time factor and off the plant's by a rate offset (ppm) with a
 * random phase; fwhost_on_timer steps with every frame that arrived since the last step. With
 * SYNC alignment (fwhost_timer_sync, as a CiA 402 drive trims its cycle to SYNC) the timer's
 * phase is slewed, a bounded step per SYNC, until each step falls half a period after a SYNC's
 * arrival: the tick's sensor frames are in, and the answer is out before the next SYNC,
 * whatever the clocks' rate offset and initial phase. Without it (free running) the steps slide
 * through the plant's ticks at the rate offset, and where a step falls between a SYNC and its
 * ENC the tick is answered without fresh data and its ENC comes too late (counted stale).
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
#define FWHOST_PEER_TIMEOUT_US 5000000u /* lockstep: a plant silent this long (wall) is dead */

/* what the host program reports (fwhost_t.events: set here, read and cleared there) */
#define FWHOST_EV_PLANT_LOST 0x01u /* lockstep: the plant was silent for peer_timeout_us */
#define FWHOST_EV_PLANT_BACK 0x02u /* a SYNC after the plant was lost */

typedef struct {
    vp_fw_t fw;
    uint32_t io_us;
    vp_can_frame_t rx[FWHOST_RX_MAX];
    size_t nrx;
    uint64_t rx_overflow; /* frames that did not fit before a step: counted, not silently lost */
    bool seen_sync;
    bool tick_open;
    bool held;     /* own timer: the kept frames begin with a SYNC held for its ENC */
    bool lockstep; /* the plant announced lockstep in its last SYNC */
    uint8_t last_sync_counter;
    uint64_t held_syncs; /* own timer: SYNCs held a step for their ENC */
    uint64_t now_us;
    uint64_t steps;
    uint64_t idle_steps;
    uint64_t ticks_without_enc;
    uint64_t damaged_syncs; /* SYNCs that came damaged (CRC): no clock, flag or copy from them */
    uint32_t damaged_run;   /* of them in a row, since the last intact SYNC */
    uint64_t stale_ticks;   /* ticks dropped unprocessed: newer ones were already queued */
    uint64_t stale_frames;  /* their sensor frames (SYNC, ENC, ACC, DISP) */
    bool autostart;
    vp_cmd_t autostart_cmd;
    uint64_t peer_timeout_us; /* lockstep: wall silence after which the plant is dead */
    uint64_t silent_us;       /* wall silence of the plant so far (lockstep, idle calls) */
    bool plant_lost;          /* declared dead; its next SYNC clears it */
    uint64_t plant_lost_events;
    uint64_t lost_silence_us; /* the silence that made it dead, for the report */
    unsigned events;          /* FWHOST_EV_* */
    /* lockstep re-ask: the plant sends a tick's burst again when its answer did not come (a
     * frame lost on the way, e.g. a serial CAN link); the tick already worked is answered
     * again from here, the core never sees the copy */
    vp_can_frame_t last_sync;   /* the SYNC of the last tick opened */
    vp_can_frame_t last_torque; /* the TORQUE of the last step */
    bool have_last_torque;
    bool last_sync_newest;  /* no SYNC counted since last_sync (none dropped as stale) */
    bool repeat;            /* the rest of a re-sent burst follows: dropped up to a new SYNC */
    bool dedupe;            /* the open tick was asked again: copies of its frames dropped */
    uint64_t reasks;        /* re-sent SYNCs answered again from last_torque */
    uint64_t repeat_frames; /* frames of re-sent bursts dropped */
} fwhost_t;

/* the controller's own timer: step k is due at t0 + k period (wall) */
typedef struct {
    uint64_t t0_ns;   /* wall time of step 0, the phase included */
    double period_ns; /* io period / (time scale x (1 + ppm 1e-6)) */
    uint32_t io_us;
    double time_scale, ppm, phase; /* phase: of a period, [0, 1) */
    uint64_t k;                    /* the next step */
    uint64_t steps, late, overruns, skipped;
    int64_t max_late_ns;
    bool align;         /* SYNC alignment on (fwhost_timer_sync) */
    uint64_t syncs;     /* SYNC arrivals seen by the alignment */
    double trim_ns;     /* sum of the phase corrections applied */
    double last_err_ns; /* the last SYNC's phase error (step due - wanted) */
    double max_err_ns;  /* its largest magnitude after the first 100 SYNCs (locked) */
} fwhost_timer_t;

/* lockstep: damaged SYNCs in a row (no intact one between) after which they are taken as ticks
 * of unknown content, as outside lockstep (fwhost.c, damaged_sync) */
#define FWHOST_DAMAGED_RUN_MAX 16u

int fwhost_init(fwhost_t *h, const vp_fw_params_t *p);
/* an intact SYNC (format and E2E CRC): the only kind that sets the clock, the lockstep flag or,
 * on the controller's own timer, trims the timer's phase to its arrival */
bool fwhost_sync_intact(const vp_can_frame_t *f);
/* the START of --autostart goes in ahead of this frame: an intact SYNC, the controller idle */
bool fwhost_autostart_due(const fwhost_t *h, const vp_can_frame_t *f);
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
/* feed one received frame; returns the number of frames to send (written to tx). In lockstep
 * a SYNC equal to the last one (the plant re-asks: prun's reask) is answered with the last
 * step's TORQUE again when that tick was worked, or dropped while it is open; the copies of
 * the burst's other frames are dropped (counted: reasks, repeat_frames) */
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
/* the bus has been silent for elapsed_us of wall time (since the last frame or idle call). In
 * lockstep: nothing, until the plant has been silent for peer_timeout_us (then it is lost, see
 * above); otherwise time advances by elapsed_us and the core steps */
size_t fwhost_on_idle(fwhost_t *h, uint64_t elapsed_us, vp_can_frame_t *tx, size_t cap);

/* own timer: time_scale (0, 10] of wall speed, ppm the rate offset, phase in [0, 1) */
void fwhost_timer_init(fwhost_timer_t *t, uint64_t now_ns, uint32_t io_us, double time_scale,
                       double ppm, double phase);
uint64_t fwhost_timer_deadline_ns(const fwhost_timer_t *t);
/* own timer, SYNC alignment: a SYNC arrived at now_ns (taken as it was received, not from a
 * queue worked later); slews the phase by at most 1/50 of a period toward "the next step half a
 * period after it". No effect unless t->align. */
void fwhost_timer_sync(fwhost_timer_t *t, uint64_t now_ns);
/* the timer fired at now_ns: returns the step's number (its controller time is that times the
 * io period). Woken over a fifth of a period late: a late step; a whole period or more: an
 * overrun, and the steps missed are skipped (as a timer interrupt that was blocked fires once) */
uint64_t fwhost_timer_fire(fwhost_timer_t *t, uint64_t now_ns);
/* own timer: keep a received frame for the next step */
void fwhost_timer_rx(fwhost_t *h, const vp_can_frame_t *f);
/* own timer: a step at controller time now_us with the frames kept since the last one (an
 * autostart goes in with the first SYNC) */
size_t fwhost_on_timer(fwhost_t *h, uint64_t now_us, vp_can_frame_t *tx, size_t cap);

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
/* the object dictionary as a CiA 306 EDS (protocol/vibrophase_fw.eds) */
void fwhost_params_print_eds(FILE *f);

#endif
