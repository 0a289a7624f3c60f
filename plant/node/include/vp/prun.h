/*
 * The plant's host runner: the one tick loop of the plant node behind a hal_can_t, with its
 * pacing policy. The plant's counterpart of firmware/host/fwhost, used by vp-plant (SocketCAN),
 * vp-loop and the tests (in-memory bus). Pure: the clock, the stop request, the recording of
 * frames and an in-process peer are injected (vp_prun_env_t); nothing here prints.
 *
 * One tick (vp_prun_tick): the node's burst (HB, EMCY, SYNC, ACC, DISP, ENC) goes out in one
 * send_batch, then frames are received per the pacing, then the model advances one I/O period.
 *
 *   lockstep (default): time belongs to the plant: no tick proceeds without its TORQUE answer
 *            while the controller lives. A slow controller is waited for; only one silent for
 *            the peer timeout (wall time, 3 s: every frame restarts it) is dead: that is
 *            counted and reported (a lockstep timeout, VP_PRUN_EV_PEER_LOST), the drive
 *            watchdog trips at once (zero torque, EMCY DRIVE_WDG) and the run goes on
 *            degraded, one period of wait per tick, until any TORQUE shows the peer is back. The
 * clock is read only when a frame other than the answer interrupts the wait (every read is a system
 * call under User-Mode Linux). realtime: ticks on absolute deadlines of the injected clock, one I/O
 * period / time_scale apart (time_scale < 1: slower than wall speed, for machines that cannot keep
 *            1 kHz); frames are received until the next deadline; late ticks (woke more than a
 *            fifth of a period after the deadline) and overruns (a whole period late) are
 *            counted. Stamps are the plant's clock: wall time since the start x time_scale.
 */
#ifndef VP_PRUN_H
#define VP_PRUN_H

#include "hal/can.h"
#include "vp/pnode.h"

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { VP_PACE_LOCKSTEP = 0, VP_PACE_REALTIME = 1 } vp_pace_t;

/* below the controller's 5 s (FWHOST_PEER_TIMEOUT_US): a TORQUE lost on the way (a flooded
 * socket) resumes the run before the controller gives up on the plant */
#define VP_PRUN_PEER_TIMEOUT_US 3000000u

typedef struct {
    vp_pace_t pace;
    uint32_t peer_timeout_us; /* lockstep: a controller silent this long (wall) is dead (3 s) */
    double time_scale;        /* realtime and degraded: simulated over wall speed (1) */
    /* lockstep re-ask: the answer not come after this much silence (wall), the tick's burst is
     * sent once more, the same frames, and again after each further reask_us of silence up to
     * the peer timeout (0: never; below peer_timeout_us). For links that can
     * lose a frame (a serial CAN adapter, netem): the controller answers the copy from its last
     * step (fwhost) and the run goes on instead of ending in a lost peer. The copies are on
     * the bus and in the record: a run that needed one is no longer the exact run. */
    uint32_t reask_us;
} vp_prun_cfg_t;

typedef struct {
    uint64_t (*now_ns)(void *ctx);                           /* monotonic clock */
    int64_t (*sleep_until_ns)(void *ctx, uint64_t deadline); /* 0 or the lateness in ns */
    int (*stop)(void *ctx);                                  /* non-zero: stop (may be NULL) */
    /* every frame sent (as the bus took it) and received, stamped (may be NULL) */
    void (*record)(void *ctx, uint64_t t_us, const vp_can_frame_t *f);
    /* an in-process peer: called before every receive, so that it answers what it was sent
     * (vp-loop, tests; NULL for a peer in another process) */
    void (*peer)(void *ctx);
    void *ctx;
} vp_prun_env_t;

typedef struct {
    uint64_t lockstep_timeouts; /* lockstep: the peer found dead (each outage once) */
    uint64_t ticks_degraded;    /* lockstep: ticks that went on without waiting for an answer */
    uint64_t late_ticks, overruns;
    int64_t max_late_ns;
    uint64_t tx_frames, rx_frames, tx_fail;
    uint64_t tx_retries; /* lockstep: attempts again after a full transmit queue (send_burst) */
    uint64_t reasks;     /* lockstep: bursts sent again for an answer that did not come */
} vp_prun_stats_t;

/* what happened in a tick (bit set returned by vp_prun_tick) */
#define VP_PRUN_EV_PEER_LOST 0x01u /* lockstep: the controller silent for the peer timeout */
#define VP_PRUN_EV_RESUMED 0x02u   /* degraded: a TORQUE came, lockstep resumed */
#define VP_PRUN_EV_TX_FAIL 0x04u   /* the burst was not sent whole (message in can->err) */
#define VP_PRUN_EV_RX_ERROR 0x08u  /* receive failed (message in can->err): stop the run */
#define VP_PRUN_EV_REASK 0x10u     /* lockstep: the burst sent again (cfg.reask_us) */

typedef struct {
    vp_pnode_t *pn;
    hal_can_t *can;
    vp_prun_cfg_t cfg;
    vp_prun_env_t env;
    vp_prun_stats_t st;
    bool started;
    bool degraded;       /* lockstep peer dead: one period of wait per tick */
    uint64_t t_start_ns; /* clock at the first tick */
    uint64_t deadline_ns;
    uint64_t send_t0_ns;                   /* the present burst's first send attempt */
    vp_can_frame_t burst[VP_PNODE_TX_MAX]; /* the present tick's burst, for a re-ask */
    size_t nburst;
    uint64_t ev_tick; /* tick of the last event reported */
} vp_prun_t;

void vp_prun_cfg_default(vp_prun_cfg_t *cfg);
void vp_prun_init(vp_prun_t *r, vp_pnode_t *pn, hal_can_t *can, const vp_prun_cfg_t *cfg,
                  const vp_prun_env_t *env);
/* one tick; returns VP_PRUN_EV_* bits */
unsigned vp_prun_tick(vp_prun_t *r);
/* ticks until max_ticks (0: no limit), a stop request or a receive error; after_tick (may be
 * NULL) is called after every tick with its events. Returns 0, or -1 after a receive error */
int vp_prun_run(vp_prun_t *r, uint64_t max_ticks, void (*after_tick)(void *ctx, unsigned ev),
                void *ctx);
/* before the first tick: wait up to timeout_us for any frame (a peer alive); the frame is not
 * part of the run. 1 a frame came, 0 none, -1 receive error */
int vp_prun_wait_peer(vp_prun_t *r, uint64_t timeout_us);
/* stamp of the present tick's frames: simulated time (lockstep) or clock time since start */
uint64_t vp_prun_stamp_us(const vp_prun_t *r);
/* clock time since the first tick, s */
double vp_prun_wall_s(const vp_prun_t *r);

#ifdef __cplusplus
}
#endif
#endif
