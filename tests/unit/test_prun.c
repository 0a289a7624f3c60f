/*
 * The plant's host runner (vp_prun) in process over the in-memory bus (hal/mem), with the
 * controller (fwhost + core) as its peer and a test clock: lockstep (every tick answered, the
 * frames recorded in bus order), a slow controller waited for (the run identical to an
 * undisturbed one), a dead one (silent for the peer timeout: counted once, then one period of
 * wait per tick, lockstep resumed by its next TORQUE), real time (deadlines, time scale, late
 * ticks and overruns), the drive watchdog, stop requests and receive errors.
 */
#include "fwhost.h"
#include "hal/membus.h"
#include "vp/prun.h"

#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

static vp_pnode_t pn;
static fwhost_t fh;
static hal_membus_t bus;
static hal_can_t pport, fport; /* membus ports of the plant and the controller */
static hal_can_t pcan;         /* the plant's port as the runner sees it (see slow_recv) */
static vp_prun_t run;

static struct {
    uint64_t now_ns;
    int64_t late_ns[64]; /* lateness to report for tick k of a real-time run */
    int fw_silent;       /* the controller works nothing (down) */
    int rx_error;        /* the next receive fails */
    uint64_t stop_at;    /* stop requested once the plant began this tick (0: never) */
    unsigned n_rec, n_torque_rec, n_emcy;
    unsigned n_fresh_fw_rec; /* FRESH 0x2C2: the plant takes it too */
    uint64_t last_rec_us;
    uint64_t waited_us;  /* receive timeouts spent waiting */
    uint64_t fw_wake_ns; /* > 0: the controller is stalled until then */
    uint64_t stall_at;   /* stall the controller for stall_ns once the plant began this tick */
    uint64_t stall_ns;
    uint64_t hash;    /* of every frame recorded, with its stamp */
    uint64_t full_at; /* the transmit queue is full once the plant began this tick (0: never) */
    unsigned full_n;  /* ... for this many send attempts, each waiting 10 ms for room */
    uint64_t lose_torque_at, lose_sync_at, lose_enc_at; /* that tick's frame lost, once */
    unsigned lose_torque_more;                          /* ... the TORQUE this many times more */
} T;

static uint64_t t_now(void *ctx)
{
    (void)ctx;
    return T.now_ns;
}

static int64_t t_sleep(void *ctx, uint64_t deadline)
{
    (void)ctx;
    uint64_t k = pn.tick < 64 ? pn.tick : 63;
    if (deadline > T.now_ns) {
        T.now_ns = deadline;
    }
    T.now_ns += (uint64_t)T.late_ns[k];
    return T.late_ns[k];
}

static int t_stop(void *ctx)
{
    (void)ctx;
    return T.stop_at && pn.tick >= T.stop_at;
}

static void t_record(void *ctx, uint64_t t_us, const vp_can_frame_t *f)
{
    (void)ctx;
    assert_true(t_us >= T.last_rec_us); /* stamps never go back */
    T.last_rec_us = t_us;
    T.n_rec++;
    const unsigned char *b = (const unsigned char *)f;
    T.hash = (T.hash ^ t_us) * 0x100000001b3ull;
    for (size_t i = 0; i < sizeof *f; i++) {
        T.hash = (T.hash ^ b[i]) * 0x100000001b3ull;
    }
    T.n_torque_rec += f->id == VP_ID_TORQUE;
    T.n_emcy += f->id == VP_ID_EMCY(VP_NODE_PLANT);
    T.n_fresh_fw_rec += f->id == VP_ID_FRESH(VP_NODE_FW);
}

/* the controller in process: everything that reached its port, answered at once */
static void controller(void *ctx)
{
    (void)ctx;
    vp_can_frame_t f, tx[FWHOST_TX_MAX];
    if (T.stall_at && pn.tick >= T.stall_at) {
        T.fw_wake_ns = T.now_ns + T.stall_ns; /* descheduled: works nothing until then */
        T.stall_at = 0;
    }
    if (T.fw_wake_ns > T.now_ns) {
        return;
    }
    if (T.fw_silent) {
        while (hal_can_recv(&fport, &f, 0) == 1) {
        }
        return;
    }
    while (hal_can_recv(&fport, &f, 0) == 1) {
        uint64_t *lose = f.id == VP_ID_SYNC   ? &T.lose_sync_at
                         : vp_id_is_enc(f.id) ? &T.lose_enc_at
                                              : NULL;
        if (lose && *lose && pn.tick == *lose) {
            *lose = 0; /* lost on the way to the controller */
            continue;
        }
        size_t m = fwhost_on_frame(&fh, &f, tx, FWHOST_TX_MAX);
        for (size_t k = 0; k < m; k++) {
            if (tx[k].id == VP_ID_TORQUE && T.lose_torque_at && pn.tick == T.lose_torque_at) {
                if (T.lose_torque_more > 0u) {
                    T.lose_torque_more--;
                } else {
                    T.lose_torque_at = 0; /* lost on the way to the plant */
                }
                continue;
            }
            assert_int_equal(hal_can_send(&fport, &tx[k]), 0);
        }
    }
}

/* the plant's port: the membus port, but a receive with nothing queued waits its timeout on
 * the test clock (the in-memory bus itself never blocks) */
static int slow_send(hal_can_t *c, const vp_can_frame_t *f)
{
    if (T.full_at && pn.tick >= T.full_at && T.full_n > 0) {
        T.full_n--;
        T.now_ns += UINT64_C(10000000); /* the socketcan backend's 10 ms wait for room */
        snprintf(c->err, sizeof c->err, "test: transmit queue full (ENOBUFS)");
        return -ENOBUFS;
    }
    int r = hal_can_send(&pport, f);
    if (r == 0) {
        c->cnt.tx_frames++;
    }
    return r;
}

static int slow_recv(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us)
{
    (void)c;
    if (T.rx_error) {
        snprintf(c->err, sizeof c->err, "test: receive failed");
        return -EIO;
    }
    int r = hal_can_recv(&pport, f, 0);
    if (r != 0 || timeout_us <= 0) {
        return r;
    }
    uint64_t until = T.now_ns + (uint64_t)timeout_us * 1000u;
    if (T.fw_wake_ns > T.now_ns && T.fw_wake_ns <= until) { /* the stalled controller wakes up */
        T.waited_us += (T.fw_wake_ns - T.now_ns) / 1000u;
        T.now_ns = T.fw_wake_ns;
        controller(NULL);
        return hal_can_recv(&pport, f, 0);
    }
    T.now_ns = until;
    T.waited_us += (uint64_t)timeout_us;
    return 0;
}

static const struct hal_can_ops slow_ops = {slow_send, NULL, slow_recv, NULL, NULL, NULL};

static void setup_run(vp_pace_t pace)
{
    memset(&T, 0, sizeof T);
    vp_params_t p;
    vp_params_default(&p);
    p.drive_mode = VP_DRIVE_TORQUE;
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    cfg.lockstep = pace == VP_PACE_LOCKSTEP;
    char err[160];
    assert_int_equal(vp_pnode_init(&pn, &p, &cfg, err, sizeof err), 0);
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    assert_int_equal(fwhost_start(&fh, &fp, true, 15.0f, 0.0f, err, sizeof err), 0);
    hal_membus_init(&bus, "vcan0");
    assert_int_equal(hal_membus_open(&bus, &pport), 0);
    assert_int_equal(hal_membus_open(&bus, &fport), 0);
    memset(&pcan, 0, sizeof pcan);
    pcan.ops = &slow_ops;
    pcan.fd = -1;
    vp_prun_cfg_t rc;
    vp_prun_cfg_default(&rc);
    rc.pace = pace;
    const vp_prun_env_t env = {t_now, t_sleep, t_stop, t_record, controller, NULL};
    vp_prun_init(&run, &pn, &pcan, &rc, &env);
}

static void teardown_run(void)
{
    hal_can_close(&pport);
    hal_can_close(&fport);
}

/* lockstep: every tick answered by its own TORQUE, nothing lost, no timeout; the frames are
 * recorded in bus order with simulated-time stamps */
static void test_lockstep_every_tick_answered(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    assert_int_equal(vp_prun_run(&run, 3000, NULL, NULL), 0);
    assert_int_equal(pn.tick, 3000);
    assert_int_equal(pn.rx.ok, 3000 + T.n_fresh_fw_rec); /* every TORQUE, every FRESH */
    assert_true(T.n_fresh_fw_rec >= 30u);                /* one per 100 ms and at boot */
    assert_int_equal(pn.ticks_without_torque, 0);
    assert_int_equal(run.st.lockstep_timeouts, 0);
    assert_int_equal(T.n_torque_rec, 3000);
    assert_int_equal(T.n_rec, run.st.tx_frames + run.st.rx_frames);
    assert_int_equal(T.last_rec_us, 2999u * 1000u);
    assert_int_equal(T.waited_us, 0); /* the peer always answered at once */
    assert_int_equal(fh.steps, 3000);
    assert_int_equal(fh.fw.state, VP_ST_LOCKED); /* the autostart reached the controller */
    teardown_run();
}

/* lockstep, the transmit queue full for 0.3 s (a serial CAN adapter's queue behind a loaded
 * host): the burst is sent whole once there is room, the tick waits, nothing is lost, the record
 * is the one of a run without it; longer than the peer timeout: a failure counted, the run goes
 * on (no hang). Real time: the burst is lost at once, counted */
static void test_full_queue(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    assert_int_equal(vp_prun_run(&run, 1000, NULL, NULL), 0);
    const uint64_t ref = T.hash;
    teardown_run();

    setup_run(VP_PACE_LOCKSTEP);
    T.full_at = 500;
    T.full_n = 30;
    assert_int_equal(vp_prun_run(&run, 1000, NULL, NULL), 0);
    assert_int_equal(run.st.tx_retries, 30);
    assert_int_equal(run.st.tx_fail, 0);
    assert_int_equal(run.st.lockstep_timeouts, 0);
    assert_int_equal(pn.ticks_without_torque, 0);
    assert_int_equal(pn.wdg_trips, 0);
    assert_true(T.hash == ref); /* the same run, byte for byte */
    teardown_run();

    setup_run(VP_PACE_LOCKSTEP);
    T.full_at = 500;
    T.full_n = 100000; /* for good: the peer timeout ends the attempts, then the silence */
    T.stop_at = 503;
    assert_int_equal(vp_prun_run(&run, 1000, NULL, NULL), 0);
    /* tick 500: attempts for the peer timeout (10 ms each), then its silence: the peer is
     * lost; the degraded ticks 501, 502 try once each */
    assert_int_equal(run.st.tx_retries, VP_PRUN_PEER_TIMEOUT_US / 10000u - 1u);
    assert_int_equal(run.st.tx_fail, 3);
    assert_int_equal(run.st.lockstep_timeouts, 1);
    teardown_run();

    setup_run(VP_PACE_REALTIME);
    T.full_at = 500;
    T.full_n = 3;
    assert_int_equal(vp_prun_run(&run, 1000, NULL, NULL), 0);
    assert_int_equal(run.st.tx_retries, 0);
    assert_int_equal(run.st.tx_fail, 3);
    teardown_run();
}

/* lockstep over a link that loses a frame: with the re-ask the tick's burst goes out again after
 * reask_us of silence and the controller answers it -- a lost TORQUE from its last step, a lost
 * SYNC or ENC by working the tick then; no lockstep timeout, no watchdog, and the plant's motion
 * is the one of the run without the loss. Without the re-ask the same loss is a lost peer */
static void test_reask(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    assert_int_equal(vp_prun_run(&run, 1500, NULL, NULL), 0);
    vp_truth_t ref;
    vp_plant_truth(&pn.plant, &ref);
    const uint64_t steps = fh.steps;
    const uint8_t state = fh.fw.state;
    teardown_run();

    setup_run(VP_PACE_LOCKSTEP);
    run.cfg.reask_us = 1000000u;
    T.lose_torque_at = 400;
    T.lose_sync_at = 700;
    T.lose_enc_at = 1000;
    assert_int_equal(vp_prun_run(&run, 1500, NULL, NULL), 0);
    assert_int_equal(run.st.reasks, 3);
    assert_int_equal(run.st.lockstep_timeouts, 0);
    assert_int_equal(pn.wdg_trips, 0);
    assert_int_equal(pn.ticks_without_torque, 0);
    assert_int_equal(fh.reasks, 1);      /* the TORQUE: answered from the last step */
    assert_true(fh.repeat_frames >= 2u); /* that copy's ENC; the open tick's SYNC copy */
    assert_int_equal(fh.steps, steps);   /* every tick worked once */
    assert_int_equal(fh.ticks_without_enc, 0);
    assert_int_equal(fh.stale_ticks, 0);
    assert_int_equal(fh.fw.state, state);
    vp_truth_t tr;
    vp_plant_truth(&pn.plant, &tr);
    assert_memory_equal(&tr, &ref, sizeof tr); /* the same motion */
    teardown_run();

    setup_run(VP_PACE_LOCKSTEP); /* the copies' answers lost too: asked again each second */
    run.cfg.reask_us = 1000000u;
    T.lose_torque_at = 400;
    T.lose_torque_more = 1;
    assert_int_equal(vp_prun_run(&run, 1500, NULL, NULL), 0);
    assert_int_equal(run.st.reasks, 2);
    assert_int_equal(run.st.lockstep_timeouts, 0);
    assert_int_equal(pn.wdg_trips, 0);
    vp_plant_truth(&pn.plant, &tr);
    assert_memory_equal(&tr, &ref, sizeof tr);
    teardown_run();

    setup_run(
        VP_PACE_LOCKSTEP); /* every answer of a tick lost: re-asks at 1 and 2 s, lost at 3 s */
    run.cfg.reask_us = 1000000u;
    T.lose_torque_at = 400;
    T.lose_torque_more = 1000;
    assert_int_equal(vp_prun_run(&run, 500, NULL, NULL), 0);
    assert_int_equal(run.st.reasks, 2);
    assert_int_equal(run.st.lockstep_timeouts, 1);
    assert_int_equal(pn.wdg_trips, 1);
    teardown_run();

    setup_run(VP_PACE_LOCKSTEP); /* no re-ask: the lost TORQUE is a lost peer */
    T.lose_torque_at = 400;
    assert_int_equal(vp_prun_run(&run, 500, NULL, NULL), 0);
    assert_int_equal(run.st.reasks, 0);
    assert_int_equal(run.st.lockstep_timeouts, 1);
    assert_int_equal(pn.wdg_trips, 1);
    teardown_run();
}

/* a copy of one of the plant's own last frames come back (netem duplicating on vcan with
 * echo=1 hands it to the sender's socket too): an echo, counted and dropped, the drives stay on;
 * the same id with other bytes is a second plant all the same (DUP_NODE, drives cut) */
static void test_own_echo(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    assert_int_equal(vp_prun_run(&run, 1500, NULL, NULL), 0);
    assert_true(pn.enable_flags != 0u && !pn.wdg_tripped);
    const vp_can_frame_t last = pn.echo.sent[(pn.echo.next + VP_ECHO_N - 1u) % VP_ECHO_N];
    const vp_can_frame_t older = pn.echo.sent[pn.echo.next]; /* VP_ECHO_N frames ago */
    assert_true(vp_id_is_enc(last.id) && older.id != 0u);
    assert_int_equal(vp_pnode_rx(&pn, &last), 0);
    assert_int_equal(vp_pnode_rx(&pn, &older), 0);
    assert_int_equal(pn.echoes, 2);
    assert_int_equal(pn.dup_frames, 0);
    assert_false(pn.wdg_tripped);
    assert_int_equal(vp_prun_run(&run, 1600, NULL, NULL), 0);
    assert_true(pn.enable_flags != 0u && !pn.wdg_tripped);
    vp_can_frame_t other = pn.echo.sent[(pn.echo.next + VP_ECHO_N - 1u) % VP_ECHO_N];
    other.data[0] ^= 0x01u;
    assert_int_equal(vp_pnode_rx(&pn, &other), 0);
    assert_int_equal(pn.dup_frames, 1);
    assert_true(pn.wdg_tripped);
    teardown_run();
}

static unsigned ev_seen[3000];
static void note_events(void *ctx, unsigned ev)
{
    (void)ctx;
    ev_seen[pn.tick - 1] = ev;
    if (pn.tick == 300) {
        T.fw_silent = 1; /* the controller goes down after tick 299 */
    }
    if (pn.tick == 310) {
        T.fw_silent = 0; /* and is back for tick 310 */
    }
}

/* a controller stalled for 2.9 s in the middle of a run is waited for: no timeout, no tick
 * without its answer, and the bus record is the same as an undisturbed run's, bit for bit */
static void test_slow_peer_waited_for(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    assert_int_equal(vp_prun_run(&run, 2000, NULL, NULL), 0);
    uint64_t ref = T.hash;
    teardown_run();
    setup_run(VP_PACE_LOCKSTEP);
    T.stall_at = 700;
    T.stall_ns = 2900000000u;
    assert_int_equal(vp_prun_run(&run, 2000, NULL, NULL), 0);
    assert_int_equal(run.st.lockstep_timeouts, 0);
    assert_int_equal(run.st.ticks_degraded, 0);
    assert_int_equal(pn.ticks_without_torque, 0);
    assert_true(T.waited_us >= 2900000u);
    assert_true(T.hash == ref);
    teardown_run();
    /* 3.1 s: that is a dead controller */
    setup_run(VP_PACE_LOCKSTEP);
    T.stall_at = 700;
    T.stall_ns = 3100000000u;
    assert_int_equal(vp_prun_run(&run, 2000, NULL, NULL), 0);
    assert_int_equal(run.st.lockstep_timeouts, 1);
    assert_true(T.hash != ref);
    teardown_run();
}

/* a dead controller: silent for 10 ticks. The first of them waits the peer timeout and is
 * counted once, and the drives it was spinning up lose their torque at once; the others wait
 * one period each; the controller's first TORQUE resumes lockstep and re-arms the drives */
static void test_dead_peer_and_back(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    memset(ev_seen, 0, sizeof ev_seen);
    assert_int_equal(vp_prun_run(&run, 1000, note_events, NULL), 0);
    assert_int_equal(run.st.lockstep_timeouts, 1);
    assert_int_equal(run.st.ticks_degraded, 10);
    assert_int_equal(ev_seen[300], VP_PRUN_EV_PEER_LOST);
    assert_int_equal(ev_seen[310], VP_PRUN_EV_RESUMED);
    for (unsigned k = 0; k < 1000; k++) {
        if (k != 300 && k != 310) {
            assert_int_equal(ev_seen[k], 0);
        }
    }
    /* and tick 310's: sealed for the epoch before the cut (the controller missed the plant's
     * FRESH while down), answers the tick but is refused; the FRESH again, torque from 311 */
    assert_int_equal(pn.ticks_without_torque, 11);
    assert_int_equal(pn.torque_unauth, 1);
    assert_int_equal(T.waited_us, 3000000u + 9u * 1000u);
    assert_false(run.degraded);
    assert_int_equal(pn.wdg_trips, 1);
    assert_false(pn.wdg_tripped);
    teardown_run();
}

/* a controller that never answers: lost once, then one period per tick; the watchdog never
 * trips as no torque was ever commanded */
static void test_silent_peer_from_start(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    T.fw_silent = 1;
    assert_int_equal(vp_prun_run(&run, 200, NULL, NULL), 0);
    assert_int_equal(run.st.lockstep_timeouts, 1);
    assert_true(run.degraded);
    assert_int_equal(pn.ticks_without_torque, 200);
    assert_int_equal(T.waited_us, 3000000u + 199u * 1000u);
    assert_int_equal(pn.wdg_trips, 0);
    teardown_run();
}

/* the drive watchdog: a controller lost while it drove the cranks (LOCKED) -> the plant cuts
 * the torque as soon as it finds it dead and says so once (EMCY DRIVE_WDG); a TORQUE-less gap
 * trips it after its 20 ms; one lost while it held the drives off (IDLE) trips nothing */
static void test_watchdog_only_while_driving(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    assert_int_equal(vp_prun_run(&run, 3000, NULL, NULL), 0);
    assert_int_equal(fh.fw.state, VP_ST_LOCKED);
    assert_true(pn.enable_flags != 0);
    T.fw_silent = 1;
    assert_int_equal(vp_prun_run(&run, 3001, NULL, NULL), 0);
    assert_int_equal(run.st.lockstep_timeouts, 1);
    assert_int_equal(pn.wdg_trips, 1); /* at once */
    assert_true(pn.wdg_tripped);
    assert_int_equal(pn.enable_flags, 0);
    assert_int_equal(vp_prun_run(&run, 3040, NULL, NULL), 0);
    assert_int_equal(pn.wdg_trips, 1);
    vp_truth_t t;
    vp_plant_truth(&pn.plant, &t);
    assert_true(t.tau_cmd[0] == 0.0 && t.tau_cmd[1] == 0.0);
    assert_int_equal(T.n_emcy, 1); /* said once, at the tick after the trip */
    teardown_run();
    /* idle controller: drives off in every TORQUE */
    setup_run(VP_PACE_LOCKSTEP);
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    char err[128];
    assert_int_equal(fwhost_start(&fh, &fp, false, 0.0f, 0.0f, err, sizeof err), 0);
    assert_int_equal(vp_prun_run(&run, 500, NULL, NULL), 0);
    assert_int_equal(pn.torque_ok, 500);
    T.fw_silent = 1;
    assert_int_equal(vp_prun_run(&run, 600, NULL, NULL), 0);
    assert_int_equal(pn.wdg_trips, 0);
    teardown_run();
}

/* real time: ticks on deadlines one period apart; lateness over a fifth of a period is a late
 * tick, a whole period an overrun; frames are taken until the next deadline. At time scale 0.2
 * a period is 5 ms of wall time and the stamps are the plant's clock (wall x 0.2) */
static void test_realtime_deadlines(void **s)
{
    (void)s;
    setup_run(VP_PACE_REALTIME);
    T.now_ns = 5000000u;
    T.late_ns[3] = 150000;  /* on time (below 200 us) */
    T.late_ns[4] = 250000;  /* late */
    T.late_ns[5] = 1200000; /* an overrun, the worst */
    assert_int_equal(vp_prun_run(&run, 50, NULL, NULL), 0);
    assert_int_equal(run.st.late_ticks, 2);
    assert_int_equal(run.st.overruns, 1);
    assert_int_equal(run.st.max_late_ns, 1200000);
    assert_int_equal(run.st.lockstep_timeouts, 0);
    /* the deadlines are absolute: the late ticks caught up, the run took its 50 periods */
    assert_int_equal(T.now_ns, 5000000u + 50u * 1000000u);
    /* the in-process controller answers within the period (and announces its FRESH) */
    assert_int_equal(pn.rx.ok, 50 + T.n_fresh_fw_rec);
    teardown_run();
    setup_run(VP_PACE_REALTIME);
    run.cfg.time_scale = 0.2;
    T.late_ns[2] = 1100000; /* late (a fifth of 5 ms is 1 ms), no overrun */
    assert_int_equal(vp_prun_run(&run, 40, NULL, NULL), 0);
    assert_int_equal(run.st.late_ticks, 1);
    assert_int_equal(run.st.overruns, 0);
    assert_int_equal(T.now_ns, 40u * 5000000u);
    assert_true(T.last_rec_us >= 38000u && T.last_rec_us <= 40000u);
    teardown_run();
}

/* a stop request ends the run at a tick boundary; a receive error ends it with -1 */
static void test_stop_and_error(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    T.stop_at = 123;
    assert_int_equal(vp_prun_run(&run, 0, NULL, NULL), 0);
    assert_int_equal(pn.tick, 123);
    teardown_run();
    setup_run(VP_PACE_LOCKSTEP);
    assert_int_equal(vp_prun_run(&run, 10, NULL, NULL), 0);
    T.rx_error = 1;
    assert_int_equal(vp_prun_tick(&run) & VP_PRUN_EV_RX_ERROR, VP_PRUN_EV_RX_ERROR);
    assert_int_equal(vp_prun_run(&run, 20, NULL, NULL), -1);
    assert_int_equal(pn.tick, 12); /* the failed ticks still end (the model advances) */
    teardown_run();
}

/* waiting for a peer before the first tick: a frame ends the wait, none waits the time out */
static void test_wait_peer(void **s)
{
    (void)s;
    setup_run(VP_PACE_LOCKSTEP);
    assert_int_equal(vp_prun_wait_peer(&run, 50000), 0);
    assert_true(T.waited_us >= 50000);
    vp_can_frame_t hb;
    const vp_hb_t m = {VP_NODE_FW, VP_NMT_OPERATIONAL};
    vp_encode_hb(&m, &hb);
    assert_int_equal(hal_can_send(&fport, &hb), 0);
    assert_int_equal(vp_prun_wait_peer(&run, 50000), 1);
    assert_int_equal(pn.tick, 0);
    teardown_run();
}

/* the plant node alone: a TORQUE answering the previous tick, arrived after that tick's
 * deadline. In real time a drive applies it (counted late, not rejected) unless it was applied
 * already or the tick's own answer came first; in lockstep it is stale (rejected) */
static vp_can_frame_t torque_frame(uint8_t counter, int16_t cnm)
{
    vp_torque_t t;
    memset(&t, 0, sizeof t);
    t.cnm[0] = t.cnm[1] = cnm;
    t.counter = counter & 0x0Fu;
    t.flags = VP_TQ_F_EN2 | VP_TQ_F_EN3;
    vp_can_frame_t f;
    vp_encode_torque(&t, &f);
    return f;
}

static void late_answer_node(bool lockstep)
{
    vp_params_t p;
    vp_params_default(&p);
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    cfg.lockstep = lockstep;
    char err[160];
    assert_int_equal(vp_pnode_init(&pn, &p, &cfg, err, sizeof err), 0);
    pn.legacy = true; /* plain TORQUE frames; the rule below comes after the seal's check */
    vp_can_frame_t tx[VP_PNODE_TX_MAX];
    (void)vp_pnode_begin_tick(&pn, tx, VP_PNODE_TX_MAX); /* tick 0 */
    vp_can_frame_t f = torque_frame(pn.sync_counter, 100);
    assert_int_equal(vp_pnode_rx(&pn, &f), 1);
    vp_pnode_end_tick(&pn);
    (void)vp_pnode_begin_tick(&pn, tx, VP_PNODE_TX_MAX); /* tick 1: its answer is late */
    const uint8_t c1 = pn.sync_counter;
    vp_pnode_end_tick(&pn);
    (void)vp_pnode_begin_tick(&pn, tx, VP_PNODE_TX_MAX); /* tick 2 */
    f = torque_frame(c1, 200);
    assert_int_equal(vp_pnode_rx(&pn, &f), 0); /* never the tick's own answer */
}

static void test_realtime_late_answer(void **s)
{
    (void)s;
    late_answer_node(false);
    assert_int_equal(pn.torque_late, 1);
    assert_int_equal(vp_rx_stats_rejected(&pn.rx), 0);
    assert_true(fabs(pn.tau_cmd[0] - 2.0) < 1e-9); /* applied */
    vp_can_frame_t f = torque_frame((uint8_t)(pn.sync_counter - 1u), 300);
    assert_int_equal(vp_pnode_rx(&pn, &f), 0); /* the same late answer again: a repeat */
    assert_int_equal(pn.torque_late, 1);
    assert_int_equal(pn.rx.stale, 1);
    f = torque_frame(pn.sync_counter, 400); /* the tick's own answer still counts */
    assert_int_equal(vp_pnode_rx(&pn, &f), 1);
    assert_true(fabs(pn.tau_cmd[0] - 4.0) < 1e-9);
    vp_pnode_end_tick(&pn);
    assert_int_equal(pn.ticks_without_torque, 1); /* tick 1 only */
    late_answer_node(true);
    assert_int_equal(pn.torque_late, 0);
    assert_int_equal(pn.rx.stale, 1);
    assert_true(fabs(pn.tau_cmd[0] - 1.0) < 1e-9); /* tick 0's command still */
}

/* a round trip longer than a tick from the start (netem delay, a slow bus): every answer comes
 * in the tick after its own and is applied there, the very first one included */
static void test_realtime_always_late(void **s)
{
    (void)s;
    vp_params_t p;
    vp_params_default(&p);
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    cfg.lockstep = false;
    char err[160];
    assert_int_equal(vp_pnode_init(&pn, &p, &cfg, err, sizeof err), 0);
    pn.legacy = true;
    vp_can_frame_t tx[VP_PNODE_TX_MAX];
    uint8_t prev = 0;
    for (int k = 0; k < 50; k++) {
        (void)vp_pnode_begin_tick(&pn, tx, VP_PNODE_TX_MAX);
        if (k > 0) {
            vp_can_frame_t f = torque_frame(prev, (int16_t)(100 + k));
            assert_int_equal(vp_pnode_rx(&pn, &f), 0);
            assert_true(fabs(pn.tau_cmd[0] - (100 + k) * 0.01) < 1e-9);
        }
        prev = pn.sync_counter;
        vp_pnode_end_tick(&pn);
    }
    assert_int_equal(pn.torque_late, 49);
    assert_int_equal(vp_rx_stats_rejected(&pn.rx), 0);
    assert_int_equal(pn.wdg_trips, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lockstep_every_tick_answered),
        cmocka_unit_test(test_slow_peer_waited_for),
        cmocka_unit_test(test_dead_peer_and_back),
        cmocka_unit_test(test_watchdog_only_while_driving),
        cmocka_unit_test(test_silent_peer_from_start),
        cmocka_unit_test(test_realtime_deadlines),
        cmocka_unit_test(test_stop_and_error),
        cmocka_unit_test(test_wait_peer),
        cmocka_unit_test(test_realtime_late_answer),
        cmocka_unit_test(test_own_echo),
        cmocka_unit_test(test_realtime_always_late),
        cmocka_unit_test(test_full_queue),
        cmocka_unit_test(test_reask),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
