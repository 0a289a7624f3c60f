/* vp-fw's loops: stepping on the plant's SYNC/ENC (lockstep or real time with the plant as the
 * time master) or on the controller's own timer; recording, sending, the summary. */
#define _GNU_SOURCE
#include "hal/cli.h"
#include "hal/clock.h"
#include "vp_fw.h"

#include <errno.h>
#include <inttypes.h>

#define PROG "vp-fw"

/* frames read in one go behind a wake-up: a few ticks' bursts */
#define FW_BATCH 64

static void rx_record(fw_prog_t *p, const vp_can_frame_t *f)
{
    p->rx_frames++;
    hal_canrec_push(&p->rec, p->h.now_us, f);
}

/* the receive side of a batch: one more queued frame (no waiting), recorded */
static int rx_next(void *ctx, vp_can_frame_t *f)
{
    fw_prog_t *p = ctx;
    if (hal_can_recv(&p->can, f, 0) != HAL_RECV_FRAME) {
        return 0;
    }
    rx_record(p, f);
    return 1;
}

/* lockstep with a live plant, a full transmit queue: the rest of the step's frames again until
 * the peer timeout (a TORQUE lost there is an answer never given: the plant would wait for it) */
static bool send_again(void *ctx)
{
    fw_prog_t *p = ctx;
    return !hal_cli_stop_requested() && p->h.lockstep && !p->h.plant_lost &&
           (hal_clock_now_ns() - p->send_t0_ns) / 1000u < p->h.peer_timeout_us;
}

/* send the step's frames in one batch; record the ones the bus took. Lockstep waits out a full
 * transmit queue; real time loses the frames, as full mailboxes do */
static void transmit(fw_prog_t *p, const vp_can_frame_t *tx, size_t n)
{
    if (n == 0) {
        return;
    }
    size_t nsent = 0;
    unsigned retries = 0;
    p->send_t0_ns = hal_clock_now_ns();
    if (hal_can_send_all(&p->can, tx, n, send_again, p, &nsent, &retries) < 0) {
        p->tx_fail++;
    }
    p->tx_retries += retries;
    p->tx_frames += nsent;
    for (size_t k = 0; k < nsent && k < n; k++) {
        hal_canrec_push(&p->rec, p->h.now_us, &tx[k]);
    }
}

/* what fwhost has to say about the plant */
static void report_events(fw_prog_t *p)
{
    fwhost_t *h = &p->h;
    if (h->events & FWHOST_EV_PLANT_LOST) {
        fprintf(stderr,
                PROG ": no frame from the plant for %.1f s in lockstep: the plant is lost (dead, "
                     "not slow); its silence is time now: state %s, fault %s, drives off\n",
                (double)h->lost_silence_us * 1e-6, vp_state_str(h->fw.state),
                vp_fault_str(h->fw.fault));
    }
    if ((h->events & FWHOST_EV_PLANT_BACK) && !p->o->quiet) {
        fprintf(stderr, PROG ": the plant is back (SYNC); state %s, fault %s\n",
                vp_state_str(h->fw.state), vp_fault_str(h->fw.fault));
    }
    h->events = 0;
}

/* 0 a frame or a timeout, -1 stop (receive error: exit status 1) */
static int receive(fw_prog_t *p, vp_can_frame_t *f, int64_t to_us)
{
    int r = hal_can_recv(&p->can, f, to_us);
    if (r == -EINTR) {
        return 0;
    }
    if (r < 0) {
        fprintf(stderr, PROG ": receive: %s\n", p->can.err);
        p->rc = 1;
        return -1;
    }
    return r;
}

/*
 * Stepping on SYNC. No clock reads on this path (under User-Mode Linux every system call costs
 * tens of microseconds). A tick's ENC follows its SYNC in the same burst; outside lockstep a
 * lost ENC ends the wait after two periods. In lockstep nothing ends it but the plant: the
 * receive waits in idle periods, fwhost counts them as silence and declares the plant lost only
 * after its peer timeout.
 */
void vp_fw_run_sync(fw_prog_t *p)
{
    fwhost_t *h = &p->h;
    const int64_t idle_us = p->o->idle_ms * 1000;
    vp_can_frame_t tx[FWHOST_TX_MAX], f;
    while (!hal_cli_stop_requested()) {
        const int close_open = h->tick_open && !h->lockstep;
        const int64_t to_us = close_open ? 2 * (int64_t)h->io_us : idle_us;
        int r = receive(p, &f, to_us);
        if (r < 0) {
            return;
        }
        if (r == HAL_RECV_FRAME) {
            rx_record(p, &f);
            /* take what has queued up behind this frame, without waiting: a backlog of ticks is
             * history, only the newest is worked (fwhost_gather) */
            vp_can_frame_t b[FW_BATCH];
            b[0] = f;
            size_t nb = fwhost_gather(h, b, FW_BATCH, 1, rx_next, p);
            for (size_t i = 0; i < nb; i++) {
                transmit(p, tx, fwhost_on_frame(h, &b[i], tx, FWHOST_TX_MAX));
            }
        } else if (close_open) {
            transmit(p, tx, fwhost_close_tick(h, tx, FWHOST_TX_MAX));
        } else {
            /* silent for the whole idle period (a few us more, not less) */
            transmit(p, tx, fwhost_on_idle(h, (uint64_t)idle_us, tx, FWHOST_TX_MAX));
        }
        if (h->events) {
            report_events(p);
        }
    }
}

/* Stepping on the controller's own timer, as an MCU does: every period (scaled, off the plant's
 * clock by the rate offset, random phase) with whatever arrived; the frames in between are only
 * collected, a SYNC's arrival trims the timer's phase (unless --timer-free). Controller time is
 * the step number times the io period. */
void vp_fw_run_timer(fw_prog_t *p)
{
    fwhost_t *h = &p->h;
    fwhost_timer_t *t = &p->timer;
    vp_can_frame_t tx[FWHOST_TX_MAX], f;
    while (!hal_cli_stop_requested()) {
        uint64_t due = fwhost_timer_deadline_ns(t), now = hal_clock_now_ns();
        if (now < due) {
            int r = receive(p, &f, (int64_t)((due - now + 999u) / 1000u));
            if (r < 0) {
                return;
            }
            if (r == HAL_RECV_FRAME) {
                if (fwhost_sync_intact(&f)) { /* a damaged one may be another sender's */
                    fwhost_timer_sync(t, hal_clock_now_ns()); /* as received: its arrival time */
                }
                rx_record(p, &f);
                fwhost_timer_rx(h, &f);
            }
            continue;
        }
        /* what the CAN peripheral has received by now is the step's: the socket's queue */
        while (hal_can_recv(&p->can, &f, 0) == HAL_RECV_FRAME) {
            rx_record(p, &f);
            fwhost_timer_rx(h, &f);
        }
        uint64_t k = fwhost_timer_fire(t, now);
        transmit(p, tx, fwhost_on_timer(h, k * h->io_us, tx, FWHOST_TX_MAX));
    }
}

void vp_fw_summary(FILE *fp, void *prog)
{
    const fw_prog_t *p = prog;
    const fwhost_t *h = &p->h;
    const vp_fw_t *fw = &h->fw;
    const fwhost_timer_t *t = &p->timer;
    fprintf(fp,
            "{\"node\":\"fw\",\"pace\":\"%s\",\"steps\":%" PRIu64 ",\"idle_steps\":%" PRIu64
            ",\"ticks_without_enc\":%" PRIu64 ",\"damaged_syncs\":%" PRIu64
            ",\"rx_frames\":%" PRIu64 ",\"rx_overflow\":%" PRIu64 ",\"stale_ticks\":%" PRIu64
            ",\"stale_frames\":%" PRIu64 ",\"reasks\":%" PRIu64 ",\"repeat_frames\":%" PRIu64
            ",\"tx_frames\":%" PRIu64 ",\"tx_fail\":%" PRIu64 ",\"tx_retries\":%" PRIu64
            ",\"rx_ok\":%u,\"rx_rejected\":%u,\"rx_bad_id\":%u,"
            "\"rx_bad_dlc\":%u,\"rx_bad_crc\":%u,\"rx_repeated\":%u,\"rx_skipped\":%u,"
            "\"rx_stale\":%u,\"rx_bad_range\":%u,\"rx_bad_auth\":%u,\"cmd_refused\":%u,"
            "\"dup_frames\":%u,\"echoes\":%u,\"boot_token\":%u,\"state\":\"%s\",\"fault\":\"%s\","
            "\"faults\":%u,"
            "\"peer_losses\":%" PRIu64 ",\"rx_dropped\":%" PRIu64,
            p->o->timer ? "timer" : "sync", h->steps, h->idle_steps, h->ticks_without_enc,
            h->damaged_syncs, p->rx_frames, h->rx_overflow, h->stale_ticks, h->stale_frames,
            h->reasks, h->repeat_frames, p->tx_frames, p->tx_fail, p->tx_retries, fw->rx.ok,
            vp_rx_stats_rejected(&fw->rx), fw->rx.bad_id, fw->rx.bad_dlc, fw->rx.bad_crc,
            fw->rx.repeated, fw->rx.skipped, fw->rx.stale, fw->rx.bad_range, fw->rx.bad_auth,
            fw->cmd_refused, fw->dup_frames, fw->echoes, (unsigned)fw->fv.token,
            vp_state_str(fw->state), vp_fault_str(fw->fault), (unsigned)fw->faults,
            h->plant_lost_events, p->can.cnt.rx_dropped);
    if (p->o->timer) {
        fprintf(
            fp,
            ",\"time_scale\":%.4f,\"clock_ppm\":%.1f,\"clock_phase\":%.4f,\"timer_steps\":%" PRIu64
            ",\"late_steps\":%" PRIu64 ",\"overruns\":%" PRIu64 ",\"skipped_steps\":%" PRIu64
            ",\"max_late_us\":%.1f,\"sync_align\":%s,\"sync_trim_ppm\":%.1f,\"sync_err_max_us\":%."
            "1f,\"held_syncs\":%" PRIu64,
            t->time_scale, t->ppm, t->phase, t->steps, t->late, t->overruns, t->skipped,
            (double)t->max_late_ns * 1e-3, t->align ? "true" : "false",
            t->k ? -t->trim_ns / ((double)t->k * t->period_ns) * 1e6 : 0.0, t->max_err_ns * 1e-3,
            h->held_syncs);
    }
    fprintf(fp, "}\n");
}

void vp_fw_report(const fw_prog_t *p)
{
    const vp_fw_t *fw = &p->h.fw;
    fprintf(stderr,
            PROG ": %" PRIu64 " steps, state %s, fault %s, %u frames rejected, %" PRIu64
                 " stale ticks dropped\n",
            p->h.steps, vp_state_str(fw->state), vp_fault_str(fw->fault),
            vp_rx_stats_rejected(&fw->rx), p->h.stale_ticks);
    if (p->o->timer) {
        fprintf(stderr,
                PROG ": own timer x%.3g, %+.1f ppm, phase %.3f: %" PRIu64 " steps, %" PRIu64
                     " late, %" PRIu64 " overruns (%" PRIu64 " steps skipped)\n",
                p->timer.time_scale, p->timer.ppm, p->timer.phase, p->timer.steps, p->timer.late,
                p->timer.overruns, p->timer.skipped);
    }
}
