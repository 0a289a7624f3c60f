/*
 * vp-mon's model of the bus: what each frame of the vibrophase set says, decoded with the
 * project's codec (vp/proto.h), with names, units and factors from protocol/vibrophase.dbc
 * (the table in mon_table.c; tests/tools/test_vp_mon_dbc.py checks it against the DBC), and
 * what the receivers would make of it: rate, E2E rejections (bad CRC, repeated, skipped,
 * stale counters, wrong length), the nodes' NMT state, the controller's state and faults.
 * Pure: frames and their time stamps go in, nothing here does I/O.
 */
#ifndef VP_MON_H
#define VP_MON_H

#include "vp/proto.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* ---- the frame set (from the DBC) ---------------------------------------- */

typedef struct {
    int64_t value;
    const char *text; /* DBC VAL_ description */
} mon_enum_t;

typedef enum {
    MON_SIG_VALUE = 0, /* shown with the values */
    MON_SIG_COUNTER,   /* the E2E alive counter (shown as the E2E columns) */
    MON_SIG_CRC        /* the E2E CRC */
} mon_sig_role_t;

typedef struct {
    const char *name;      /* DBC signal name */
    const char *unit;      /* DBC unit, "" for none */
    double factor;         /* DBC factor: physical = raw * factor (offset 0 throughout) */
    const mon_enum_t *val; /* DBC value table, NULL-terminated (text == NULL); NULL: none */
    uint8_t role;          /* mon_sig_role_t */
} mon_sig_t;

typedef enum {
    MON_E2E_NONE = 0, /* CANopen frames (HB, EMCY, SDO): length only */
    MON_E2E_SEQ,      /* alive counter in sequence (SYNC, STATUS, ORBIT, LOOP) */
    MON_E2E_TICK,     /* the current SYNC's counter, once a tick: ENCF, ENC, ACC, DISP, TORQUE */
    MON_E2E_CRC       /* CRC only: CMD, an event frame from any number of tools */
} mon_e2e_t;

#define MON_SIG_MAX 10

typedef struct {
    uint32_t id;
    const char *name; /* DBC message name */
    uint8_t dlc;
    uint8_t sender;    /* node id 1..3 */
    uint16_t cycle_ms; /* DBC GenMsgCycleTime; 0: event frame */
    uint8_t e2e;       /* mon_e2e_t */
    uint8_t nsig;
    const mon_sig_t *sig;
    /* the project's decoder: the raw value of each signal, in table order; vp_rc_t */
    int (*decode)(const vp_can_frame_t *f, int64_t raw[MON_SIG_MAX]);
} mon_msg_t;

#define MON_MSG_MAX 24

const mon_msg_t *mon_msgs(size_t *n);
/* index into mon_msgs of a standard-id data frame, or -1 */
int mon_msg_index(uint32_t id);
/* by DBC name (case-insensitive) or id ("0x282", "282"); -1 when unknown */
int mon_msg_lookup(const char *name_or_id);
/* the freshness value the monitor decodes TORQUE and CMD with: every frame goes through
 * mon_fv_hear (FRESH of both nodes, ACK) before it is decoded; mon_fv_reset forgets it */
void mon_fv_hear(const vp_can_frame_t *f);
void mon_fv_reset(void);
/* the value's text in the signal's value table, NULL when none */
const char *mon_enum_str(const mon_sig_t *s, int64_t raw);
/* physical value of a raw signal value */
double mon_phys(const mon_sig_t *s, int64_t raw);
/* decimals that show one LSB of the signal (0 for factor 1, 4 for 1/16) */
int mon_decimals(const mon_sig_t *s);

/* ---- statistics ------------------------------------------------------------ */

#define MON_RING 256 /* arrival times kept per frame for its rate */
#define MON_RATE_WIN_US 2000000u
#define MON_UNKNOWN_MAX 16 /* distinct unknown ids listed */

typedef struct {
    uint64_t count; /* every frame with this id */
    uint64_t ok;
    uint32_t bad_crc, bad_dlc, bad_format, bad_range;
    uint32_t repeated, skipped, stale;
    uint64_t t_first, t_last;     /* us, arrival of the first and the last frame */
    uint64_t ring[MON_RING];      /* arrival times, newest at ring[(head - 1) % MON_RING] */
    uint64_t ring_tick[MON_RING]; /* the SYNC tick count at each arrival (bus time) */
    uint32_t ring_n, ring_head;
    bool have;                /* raw holds the last good frame's values */
    int64_t raw[MON_SIG_MAX]; /* last good frame */
    uint64_t t_good;          /* its arrival */
    vp_can_frame_t last;      /* the last frame as it arrived, good or not */
    vp_seq_t seq;             /* MON_E2E_SEQ */
    uint64_t tick_seen;       /* MON_E2E_TICK: the SYNC tick of the last good one */
} mon_stat_t;

typedef struct {
    uint32_t id;
    uint8_t flags;
    uint64_t count, t_last;
    vp_can_frame_t last;
} mon_unknown_t;

typedef struct {
    mon_stat_t st[MON_MSG_MAX];
    mon_unknown_t unk[MON_UNKNOWN_MAX];
    size_t n_unk;
    uint64_t unknown; /* frames of ids outside the set (and RTR/extended/error frames) */
    uint64_t frames;
    uint64_t t_first, t_now; /* us: first frame, latest time (frame or clock) */
    bool started;
    /* the receivers' view of the tick */
    bool have_sync;
    uint8_t sync_counter;
    uint64_t ticks; /* SYNCs accepted */
    /* frames the monitor itself lost (its receive queue overflowed; set by the caller) */
    uint64_t dropped;
    bool live; /* time stamps of a clock (live), not of a log (set by the caller) */
} mon_t;

void mon_init(mon_t *m);
/* forget every counter and value (the frame set stays) */
void mon_reset(mon_t *m);
/* one frame that arrived at t_us (a log's time stamp, or a clock) */
void mon_feed(mon_t *m, uint64_t t_us, const vp_can_frame_t *f);
/* the time moves on without frames (a live bus that went quiet) */
void mon_tick_clock(mon_t *m, uint64_t t_us);

/* frames per second of bus time over the last 2 s of it up to the last arrival: of the
 * time stamps (wall clock live, the log's), or in a lockstep run of the SYNC ticks (1 ms of
 * bus each: the plant waits for the controller, the bus runs at the pace the two reach);
 * 0 when fewer than two frames there or when the frame went silent */
double mon_rate_hz(const mon_t *m, size_t i);
/* the rate a cyclic frame should have: 1000 / cycle_ms; 0 for event frames */
double mon_rate_expected(size_t i);
/* a cyclic frame seen before and not for 5 cycles and 0.5 s (of bus time: in a lockstep
 * run slower than real time the wall-clock age is scaled by the pace) */
bool mon_silent(const mon_t *m, size_t i);
/* the factor from wall-clock (or log) time to bus time: the pace of SYNC in a lockstep run
 * slower than real time while SYNC is on the bus, 1 otherwise */
double mon_time_scale(const mon_t *m);
/* E2E rejections of one frame */
uint32_t mon_rejected(const mon_stat_t *s);
/* pace of SYNC against 1 kHz (x real time), 0 when unknown */
double mon_pace(const mon_t *m);
bool mon_lockstep(const mon_t *m);

/* ---- nodes and alarms -------------------------------------------------------- */

typedef struct {
    uint8_t node;
    const char *name;
    bool hb_seen, hb_lost;
    uint8_t nmt;
    double hb_age_s;
    bool emcy_seen;
    uint16_t emcy_code;
    uint8_t emcy_fault;
    uint32_t emcy_info; /* fault specific (TORQUE_LIMIT: vp_tlim_info_t) */
    double emcy_age_s;
} mon_node_t;

/* node 1..3 */
void mon_node(const mon_t *m, uint8_t node, mon_node_t *out);
const char *mon_nmt_str(uint8_t nmt);
const char *mon_emcy_str(uint16_t code);

#define MON_ALARM_MAX 24
#define MON_ALARM_LEN 96
typedef struct {
    size_t n;
    char text[MON_ALARM_MAX][MON_ALARM_LEN];
    size_t msg[MON_ALARM_MAX]; /* the frame index it is about, or SIZE_MAX */
} mon_alarms_t;
/* what deserves attention now: a controller fault, latched faults, an EMCY, a lost
 * heartbeat, a silent cyclic frame, E2E rejections, a rate off its expectation */
void mon_alarms(const mon_t *m, mon_alarms_t *a);
/* frame i has an alarm of its own (E2E, rate, silence) */
bool mon_msg_alarm(const mon_t *m, size_t i);

#endif
