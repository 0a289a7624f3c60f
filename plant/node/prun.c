/* The plant's host runner: one tick loop, pacing policies. See vp/prun.h. */
#include "vp/prun.h"

#include <errno.h>
#include <string.h>

void vp_prun_cfg_default(vp_prun_cfg_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->pace = VP_PACE_LOCKSTEP;
    cfg->peer_timeout_us = VP_PRUN_PEER_TIMEOUT_US;
    cfg->time_scale = 1.0;
}

void vp_prun_init(vp_prun_t *r, vp_pnode_t *pn, hal_can_t *can, const vp_prun_cfg_t *cfg,
                  const vp_prun_env_t *env)
{
    memset(r, 0, sizeof *r);
    r->pn = pn;
    r->can = can;
    if (cfg) {
        r->cfg = *cfg;
    } else {
        vp_prun_cfg_default(&r->cfg);
    }
    r->env = *env;
    if (!(r->cfg.time_scale > 0.0)) {
        r->cfg.time_scale = 1.0;
    }
}

static bool stop_requested(const vp_prun_t *r)
{
    return r->env.stop && r->env.stop(r->env.ctx);
}

static uint64_t now_ns(const vp_prun_t *r)
{
    return r->env.now_ns(r->env.ctx);
}

static void record(const vp_prun_t *r, uint64_t t_us, const vp_can_frame_t *f)
{
    if (r->env.record) {
        r->env.record(r->env.ctx, t_us, f);
    }
}

static bool realtime(const vp_prun_t *r)
{
    return r->cfg.pace == VP_PACE_REALTIME;
}

/* one I/O period of wall time */
static uint64_t period_ns(const vp_prun_t *r)
{
    return (uint64_t)((double)r->pn->io_us * 1000.0 / r->cfg.time_scale + 0.5);
}

uint64_t vp_prun_stamp_us(const vp_prun_t *r)
{
    if (!realtime(r)) {
        return r->pn->t_us;
    }
    return (uint64_t)((double)(now_ns(r) - r->t_start_ns) * 1e-3 * r->cfg.time_scale);
}

double vp_prun_wall_s(const vp_prun_t *r)
{
    return r->started ? (double)(now_ns(r) - r->t_start_ns) * 1e-9 : 0.0;
}

int vp_prun_wait_peer(vp_prun_t *r, uint64_t timeout_us)
{
    const uint64_t t0 = now_ns(r);
    vp_can_frame_t f;
    while (!stop_requested(r)) {
        int64_t left = (int64_t)timeout_us - (int64_t)((now_ns(r) - t0) / 1000u);
        if (left <= 0) {
            return 0;
        }
        if (r->env.peer) {
            r->env.peer(r->env.ctx);
        }
        int rc = hal_can_recv(r->can, &f, left);
        if (rc > 0) {
            return 1; /* a peer is alive; its frame is not part of the run */
        }
        if (rc < 0 && rc != -EINTR) {
            return -1;
        }
    }
    return 0;
}

/* realtime: sleep to the tick's deadline, count lateness */
static void pace_realtime(vp_prun_t *r)
{
    int64_t late = r->env.sleep_until_ns(r->env.ctx, r->deadline_ns);
    const int64_t period = (int64_t)period_ns(r);
    if (late > period / 5) { /* woke more than a fifth of a period after the deadline */
        r->st.late_ticks++;
        if (late > r->st.max_late_ns) {
            r->st.max_late_ns = late;
        }
    }
    /* overrun: started a whole period late, i.e. the previous tick's work (or the scheduler)
     * ate this tick's slot; the ticks then follow back to back to catch up */
    if (late >= period) {
        r->st.overruns++;
    }
}

/* lockstep, a full transmit queue: try the rest of the burst again until the peer timeout (a
 * frame of the burst lost there is an answer never given: the tick would wait for nothing) */
static bool send_again(void *ctx)
{
    vp_prun_t *r = ctx;
    return !stop_requested(r) && !r->degraded &&
           (now_ns(r) - r->send_t0_ns) / 1000u < (uint64_t)r->cfg.peer_timeout_us;
}

/* the tick's burst (r->burst) in one system call; the frames the bus took are recorded with
 * stamp t_log. Lockstep waits out a full transmit queue (a slow bus, as a slow peer is waited
 * for); real time loses the frames, as a node with full mailboxes does */
static unsigned send_burst(vp_prun_t *r, uint64_t t_log)
{
    size_t nsent = 0;
    unsigned retries = 0;
    r->send_t0_ns = now_ns(r);
    const int rc = hal_can_send_all(r->can, r->burst, r->nburst, realtime(r) ? NULL : send_again, r,
                                    &nsent, &retries);
    r->st.tx_retries += retries;
    r->st.tx_frames += nsent;
    for (size_t k = 0; k < nsent; k++) {
        record(r, t_log, &r->burst[k]);
    }
    if (rc < 0) {
        r->st.tx_fail++;
        return VP_PRUN_EV_TX_FAIL;
    }
    return 0;
}

static bool reask_on(const vp_prun_t *r)
{
    return r->cfg.reask_us > 0u && r->cfg.reask_us < r->cfg.peer_timeout_us;
}

/* lockstep: the tick's burst once more (its answer did not come: a frame lost on the way) */
static unsigned reask(vp_prun_t *r)
{
    r->st.reasks++;
    return VP_PRUN_EV_REASK | send_burst(r, vp_prun_stamp_us(r));
}

/* lockstep with re-ask: the re-asks a tick may make before its silence is a lost peer (one
 * every reask_us of silence, the last before the peer timeout) */
static unsigned max_asks(const vp_prun_t *r)
{
    return reask_on(r) ? (unsigned)((r->cfg.peer_timeout_us - 1u) / r->cfg.reask_us) : 0u;
}

/* how long the next receive may wait, us: the peer timeout, cut into re-ask periods */
static int64_t wait_left_us(const vp_prun_t *r, uint64_t wait_t0, unsigned asks)
{
    if (realtime(r)) {
        uint64_t now = now_ns(r);
        return now >= r->deadline_ns ? 0 : (int64_t)((r->deadline_ns - now) / 1000u);
    }
    int64_t lim = r->degraded ? (int64_t)(period_ns(r) / 1000u) : (int64_t)r->cfg.peer_timeout_us;
    if (!r->degraded && reask_on(r)) {
        lim = asks < max_asks(r)
                  ? (int64_t)r->cfg.reask_us
                  : (int64_t)r->cfg.peer_timeout_us - (int64_t)asks * (int64_t)r->cfg.reask_us;
    }
    if (!wait_t0) {
        return lim;
    }
    int64_t left = lim - (int64_t)((now_ns(r) - wait_t0) / 1000u);
    return left < 0 ? 0 : left;
}

/* receive for the present tick: lockstep until its TORQUE, realtime until the next deadline */
static unsigned receive(vp_prun_t *r)
{
    unsigned ev = 0;
    uint64_t wait_t0 = 0; /* lockstep: the silence is counted from the last frame */
    unsigned asks = 0;    /* lockstep: times the burst was sent again */
    vp_can_frame_t f;
    for (;;) {
        if (stop_requested(r)) {
            return ev;
        }
        if (r->env.peer) {
            r->env.peer(r->env.ctx);
        }
        int rc = hal_can_recv(r->can, &f, wait_left_us(r, wait_t0, asks));
        if (rc == -EINTR) {
            continue;
        }
        if (rc < 0) {
            return ev | VP_PRUN_EV_RX_ERROR;
        }
        if (rc == HAL_RECV_NONE) {
            if (!realtime(r) && !r->degraded && asks < max_asks(r)) {
                asks++; /* silent for reask_us: ask again (a copy may be lost too) */
                wait_t0 = 0;
                ev |= reask(r);
                continue;
            }
            if (!realtime(r)) {
                if (!r->degraded) { /* silent for the whole peer timeout: dead, not slow */
                    r->st.lockstep_timeouts++;
                    r->degraded = true;
                    ev |= VP_PRUN_EV_PEER_LOST;
                    vp_pnode_cut_drives(r->pn); /* no controller: no torque, now */
                }
                r->st.ticks_degraded++;
            }
            return ev;
        }
        r->st.rx_frames++;
        if (r->env.record) {
            record(r, vp_prun_stamp_us(r), &f);
        }
        /* degraded: any TORQUE, even one that came too late for its tick, shows the peer is
         * back; from now on it is waited for again */
        if (r->degraded && f.id == VP_ID_TORQUE) {
            r->degraded = false;
            ev |= VP_PRUN_EV_RESUMED;
        }
        if (vp_pnode_rx(r->pn, &f) == 1 && !realtime(r)) {
            return ev;
        }
        if (!realtime(r)) {
            wait_t0 = now_ns(r); /* a sign of life: the silence starts again */
        }
    }
}

unsigned vp_prun_tick(vp_prun_t *r)
{
    if (!r->started) {
        r->t_start_ns = now_ns(r);
        r->deadline_ns = r->t_start_ns;
        r->started = true;
    }
    if (realtime(r)) {
        pace_realtime(r);
    }
    r->ev_tick = r->pn->tick;
    r->nburst = vp_pnode_begin_tick(r->pn, r->burst, VP_PNODE_TX_MAX);
    unsigned ev = send_burst(r, vp_prun_stamp_us(r));
    r->deadline_ns += period_ns(r);
    ev |= receive(r);
    vp_pnode_end_tick(r->pn);
    return ev;
}

int vp_prun_run(vp_prun_t *r, uint64_t max_ticks, void (*after_tick)(void *ctx, unsigned ev),
                void *ctx)
{
    while (!stop_requested(r) && (max_ticks == 0 || r->pn->tick < max_ticks)) {
        unsigned ev = vp_prun_tick(r);
        if (after_tick) {
            after_tick(ctx, ev);
        }
        if (ev & VP_PRUN_EV_RX_ERROR) {
            return -1;
        }
    }
    return 0;
}
