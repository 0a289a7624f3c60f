#include "fwhost.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int fwhost_init(fwhost_t *h, const vp_fw_params_t *p)
{
    memset(h, 0, sizeof *h);
    if (vp_fw_init(&h->fw, p) != 0) {
        return -1;
    }
    h->io_us = p->io_period_us;
    h->peer_timeout_us = FWHOST_PEER_TIMEOUT_US;
    return 0;
}

void fwhost_autostart(fwhost_t *h, float omega_rad_s, float gamma_deg)
{
    memset(&h->autostart_cmd, 0, sizeof h->autostart_cmd);
    h->autostart_cmd.cmd = VP_CMD_START;
    h->autostart_cmd.omega_crads = vp_sat_i16(omega_rad_s * 100.0f);
    h->autostart_cmd.gamma_cdeg = vp_sat_i16(gamma_deg * 100.0f);
    h->autostart_cmd.mode = VP_MODE_PHASE; /* explicit: GammaRef is a gamma */
    h->autostart_cmd.flags = VP_CMD_F_OMEGA | VP_CMD_F_GAMMA | VP_CMD_F_MODE;
    h->autostart = true;
}

int fwhost_parse_autostart(const char *arg, float *hz, float *deg, char *err, size_t errlen)
{
    char *end;
    errno = 0;
    float f = strtof(arg, &end);
    bool ok = end != arg && *end == ',';
    float g = 0.0f;
    if (ok) {
        const char *s = end + 1;
        g = strtof(s, &end);
        ok = end != s && !*end && !errno && f >= 0.0f && f < 100.0f && g >= -180.0f && g <= 180.0f;
    }
    if (!ok) {
        snprintf(err, errlen,
                 "--autostart '%s': expected HZ,DEG with 0 <= HZ < 100, -180 <= DEG <= 180", arg);
        return -1;
    }
    *hz = f;
    *deg = g;
    return 0;
}

int fwhost_start(fwhost_t *h, const vp_fw_params_t *p, bool autostart, float hz, float deg,
                 char *err, size_t errlen)
{
    const char *bad = NULL;
    if (vp_fw_params_check(p, &bad) != 0) {
        snprintf(err, errlen, "parameter %s is out of range or inconsistent", bad ? bad : "?");
        return -1;
    }
    if (fwhost_init(h, p) != 0) {
        snprintf(err, errlen, "controller refused its parameters");
        return -1;
    }
    if (autostart) {
        fwhost_autostart(h, 2.0f * (float)3.14159265358979323846 * hz, deg); /* 2 pi f */
    }
    return 0;
}

static void append(fwhost_t *h, const vp_can_frame_t *f)
{
    if (h->nrx < FWHOST_RX_MAX) {
        h->rx[h->nrx++] = *f;
    } else {
        h->rx_overflow++;
    }
}

static size_t step(fwhost_t *h, vp_can_frame_t *tx, size_t cap)
{
    size_t n = vp_fw_step(&h->fw, (uint32_t)h->now_us, h->rx, h->nrx, tx, cap);
    h->nrx = 0;
    h->tick_open = false;
    h->steps++;
    h->have_last_torque = false; /* a step without TORQUE (no valid SYNC) has no answer */
    for (size_t i = 0; i < n; i++) {
        if (tx[i].id == VP_ID_TORQUE && !(tx[i].flags & VP_CAN_F_EXT)) {
            h->last_torque = tx[i]; /* the answer, should the plant ask for it again */
            h->have_last_torque = true;
        }
    }
    return n;
}

static bool is_data(const vp_can_frame_t *f)
{
    return !(f->flags & (VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR));
}

static bool is_sync(const vp_can_frame_t *f)
{
    return is_data(f) && f->id == VP_ID_SYNC && f->dlc >= 1u;
}

/* a frame of one tick of the plant's sensor burst, intact (format and CRC). A damaged one is
 * never dropped as stale: it goes to the core, which counts it (E2E supervision) */
static bool is_tick_frame(const vp_can_frame_t *f)
{
    if (!is_data(f)) {
        return false;
    }
    switch (f->id) {
    case VP_ID_SYNC: {
        vp_sync_t m;
        return vp_decode_sync(f, &m) == VP_OK;
    }
    case VP_ID_ENC:
    case VP_ID_ENCF: {
        vp_enc_t m;
        return vp_decode_enc(f, &m) == VP_OK;
    }
    case VP_ID_ACC: {
        vp_acc_t m;
        return vp_decode_acc(f, &m) == VP_OK;
    }
    case VP_ID_DISP: {
        vp_disp_t m;
        return vp_decode_disp(f, &m) == VP_OK;
    }
    default:
        return false;
    }
}

/* a frame of the plant's (its sensor burst, heartbeat, EMCY): the plant lives */
static bool from_plant(const vp_can_frame_t *f)
{
    return is_tick_frame(f) || f->id == VP_ID_HB(VP_NODE_PLANT) ||
           f->id == VP_ID_EMCY(VP_NODE_PLANT);
}

/* an intact SYNC (format and CRC): only these set the clock from their counter, the lockstep
 * flag, seen_sync and the autostart, trim the own timer (vp_fw_loop), and are compared for
 * re-ask copies. A damaged one's counter or flag bits may be the damaged ones (damaged_sync) */
bool fwhost_sync_intact(const vp_can_frame_t *f)
{
    return is_sync(f) && is_tick_frame(f);
}

bool fwhost_autostart_due(const fwhost_t *h, const vp_can_frame_t *f)
{
    return fwhost_sync_intact(f) && h->autostart && h->fw.state == VP_ST_IDLE;
}

/* the tick clock: time advances by the SYNC count, lost SYNCs included; a repeated counter
 * does not advance it (the core rejects the frame) */
static void count_sync(fwhost_t *h, const vp_can_frame_t *f)
{
    const uint8_t cnt = f->data[0] & 0x0Fu;
    h->silent_us = 0;
    h->last_sync_newest = false;
    if (h->plant_lost) {
        h->plant_lost = false;
        h->events |= FWHOST_EV_PLANT_BACK;
    }
    if (h->seen_sync) {
        h->now_us += (uint64_t)((cnt - h->last_sync_counter) & 0x0Fu) * h->io_us;
    }
    h->seen_sync = true;
    h->lockstep = (f->data[0] & VP_SYNC_F_LOCKSTEP) != 0;
    h->last_sync_counter = cnt;
    h->damaged_run = 0u;
}

static bool plant_burst_frame(const vp_can_frame_t *f)
{
    return from_plant(f) || (is_data(f) && f->id == VP_ID_FRESH(VP_NODE_PLANT));
}

/* the plant's boot-up heartbeat: a new plant, whose first SYNC may have the bytes of the old
 * one's last (a copy is only ever of the running plant's burst) */
static bool plant_bootup(const vp_can_frame_t *f)
{
    return is_data(f) && f->id == VP_ID_HB(VP_NODE_PLANT) && f->dlc == 1u &&
           f->data[0] == VP_NMT_BOOTUP;
}

static bool among(const vp_can_frame_t *set, size_t n, const vp_can_frame_t *f)
{
    for (size_t i = 0; i < n; i++) {
        if (vp_frame_same(&set[i], f)) {
            return true;
        }
    }
    return false;
}

/* lockstep: copies of a burst the plant sent again (re-ask) removed from b -- a SYNC equal to
 * the newest SYNC before it, and behind it the plant's frames already held (h->rx) or already
 * in b -- unless the copy asks again for the tick already worked (then its SYNC stays:
 * fwhost_on_frame answers it and drops the rest). A frame the first burst lost (its ENC) is
 * not a copy and stays. Only the newest SYNC is compared: one 16 ticks on has the same 4-bit
 * counter but follows other SYNCs. Returns the new n. */
static size_t drop_copies(fwhost_t *h, vp_can_frame_t *b, size_t n)
{
    if (!h->lockstep) {
        return n;
    }
    vp_can_frame_t prev;
    bool have_prev = h->last_sync_newest && !h->plant_lost, prev_worked = !h->tick_open;
    bool copy = false;
    if (have_prev) {
        prev = h->last_sync;
    }
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        const vp_can_frame_t f = b[i];
        if (plant_bootup(&f)) {
            have_prev = false;
            copy = false;
        }
        if (fwhost_sync_intact(&f)) {
            copy = have_prev && vp_frame_same(&f, &prev) && !prev_worked;
            if (copy) {
                h->repeat_frames++;
                continue;
            }
            have_prev = true;
            prev = f;
            prev_worked = false; /* a SYNC of this batch: not worked yet */
        } else if (copy && plant_burst_frame(&f) && (among(h->rx, h->nrx, &f) || among(b, k, &f))) {
            h->repeat_frames++;
            continue;
        }
        b[k++] = f;
    }
    return k;
}

size_t fwhost_drop_stale(fwhost_t *h, vp_can_frame_t *b, size_t n)
{
    n = drop_copies(h, b, n);
    size_t last = n; /* the newest intact SYNC */
    for (size_t i = n; i-- > 0;) {
        if (fwhost_sync_intact(&b[i])) {
            last = i;
            break;
        }
    }
    if (last == n) {
        return n;
    }
    bool stale = false;
    for (size_t i = 0; i < last && !stale; i++) {
        stale = is_tick_frame(&b[i]);
    }
    if (!stale) {
        return n;
    }
    /* The newest dropped SYNC is handed to the core right before the kept one (without its
     * sensor frames), so that the core's SYNC sequence sees the kept tick as the next one: with
     * 16 k ticks dropped, the kept SYNC alone would carry the counter of the last SYNC the core
     * saw and be rejected as a repeat (no answer, then SYNC_TIMEOUT). */
    vp_can_frame_t carrier;
    bool have = false;
    /* what the host holds for the next step: an open tick (its ENC came only now, behind newer
     * ticks) or an earlier carrier; both are history now */
    size_t k = 0;
    for (size_t i = 0; i < h->nrx; i++) {
        if (!is_tick_frame(&h->rx[i])) {
            h->rx[k++] = h->rx[i];
        } else if (is_sync(&h->rx[i])) {
            if (have) {
                h->stale_frames++;
            }
            carrier = h->rx[i];
            have = true;
        } else {
            h->stale_frames++;
        }
    }
    h->nrx = k;
    if (h->tick_open) {
        h->tick_open = false;
        h->stale_ticks++;
    }
    k = 0;
    for (size_t i = 0; i < n; i++) {
        if (i < last && is_tick_frame(&b[i])) {
            if (is_sync(&b[i])) {
                count_sync(h, &b[i]);
                h->stale_ticks++;
                if (have) {
                    h->stale_frames++;
                }
                carrier = b[i];
                have = true;
            } else {
                h->stale_frames++;
            }
            continue;
        }
        b[k++] = b[i];
    }
    if (have) {
        append(h, &carrier);
    }
    return k;
}

size_t fwhost_gather(fwhost_t *h, vp_can_frame_t *b, size_t cap, size_t n,
                     int (*recv)(void *ctx, vp_can_frame_t *f), void *ctx)
{
    for (;;) {
        while (n < cap && recv(ctx, &b[n]) == 1) {
            n++;
        }
        if (n < cap) {
            break; /* the queue is empty */
        }
        size_t k = fwhost_drop_stale(h, b, n);
        if (k == n) {
            break; /* a full batch with nothing stale: work it, the rest follows */
        }
        n = k;
    }
    return fwhost_drop_stale(h, b, n);
}

/* the autostart's START into the frames kept for the step, sealed as a tool seals it (this
 * boot's freshness value; plain under the old protocol) */
static void autostart_cmd(fwhost_t *h)
{
    vp_can_frame_t c;
    h->autostart_cmd.counter = 0;
    if (h->fw.legacy) {
        vp_encode_cmd(&h->autostart_cmd, &c);
    } else {
        vp_encode_cmd_fv(&h->autostart_cmd, &h->fw.fv, &c);
    }
    append(h, &c);
    h->autostart = false;
}

/* a re-sent SYNC of the last tick counted (lockstep): equal to it. The counter is 4 bits: a SYNC
 * 16 ticks on looks the same, but those ticks were counted (last_sync_newest cleared) */
static bool sync_copy(const fwhost_t *h, const vp_can_frame_t *f)
{
    return fwhost_sync_intact(f) && h->lockstep && h->last_sync_newest && !h->plant_lost &&
           vp_frame_same(f, &h->last_sync);
}

/* a lockstep SYNC the plant sent again (prun's re-ask): answered from the last step, or
 * dropped while its tick is open (the ENC sent again closes it); returns the frames in tx */
static size_t reask(fwhost_t *h, vp_can_frame_t *tx, size_t cap)
{
    if (h->tick_open) {
        h->repeat_frames++;
        h->dedupe = true; /* behind it: what the tick holds already is a copy */
        return 0;
    }
    h->reasks++;
    h->repeat = true;
    if (h->have_last_torque && cap > 0u) {
        tx[0] = h->last_torque;
        return 1;
    }
    return 0;
}

/* a new burst (an intact or damaged SYNC, a plant's boot-up): the frames that follow are no
 * copy of a worked or open tick */
static void copies_off(fwhost_t *h)
{
    h->repeat = false;
    h->dedupe = false;
}

/* A SYNC that came damaged (its CRC fails) marks a new burst all the same: what follows is no
 * copy's rest. In lockstep its tick is left unworked: the core takes no sensor frame without its
 * SYNC, and the plant's re-ask brings the burst again (an exact run stays exact). Outside
 * lockstep, and in lockstep after FWHOST_DAMAGED_RUN_MAX of them in a row (a link that damages
 * every SYNC is not waited out), it is a tick of unknown content: an open tick is closed, time
 * moves on by one period (not by its counter), and its ENC steps the core, which counts the
 * damage: without an intact SYNC for sync_timeout_us it faults (SYNC_TIMEOUT, drives off), with
 * too many damaged frames too (E2E_RATE). */
static size_t damaged_sync(fwhost_t *h, const vp_can_frame_t *f, vp_can_frame_t *tx, size_t cap)
{
    size_t n = 0;
    h->damaged_syncs++;
    h->damaged_run++;
    copies_off(h);
    if (h->seen_sync && (!h->lockstep || h->damaged_run > FWHOST_DAMAGED_RUN_MAX)) {
        n = fwhost_close_tick(h, tx, cap);
        h->now_us += h->io_us;
        h->last_sync_counter = (uint8_t)((h->last_sync_counter + 1u) & 0x0Fu);
        h->last_sync_newest = false;
        h->tick_open = true;
    }
    append(h, f);
    return n;
}

size_t fwhost_on_frame(fwhost_t *h, const vp_can_frame_t *f, vp_can_frame_t *tx, size_t cap)
{
    size_t n = 0;
    const bool data = is_data(f);
    if (from_plant(f)) {
        h->silent_us = 0;
    }
    if (plant_bootup(f)) {
        h->last_sync_newest = false; /* a new plant: nothing it sends is a copy of the old one */
        copies_off(h);
    }
    if (is_sync(f) && !fwhost_sync_intact(f)) {
        return damaged_sync(h, f, tx, cap);
    }
    if (!is_sync(f) && plant_burst_frame(f) &&
        (h->repeat || (h->dedupe && h->tick_open && among(h->rx, h->nrx, f)))) {
        h->repeat_frames++; /* a copy of the worked (or the open) tick's burst */
        return 0;
    }
    if (sync_copy(h, f)) {
        return reask(h, tx, cap);
    }
    if (fwhost_sync_intact(f)) {
        copies_off(h);
        h->last_sync = *f;
        n = fwhost_close_tick(h, tx, cap); /* the previous tick never closed (ENC lost): run it */
        if (fwhost_autostart_due(h, f)) {
            /* the first SYNC once the controller is up and idle */
            autostart_cmd(h);
        }
        count_sync(h, f);
        h->last_sync_newest = true;
        h->tick_open = true;
        append(h, f);
        return n;
    }
    append(h, f);
    if (data && vp_id_is_enc(f->id) && h->tick_open) {
        n = step(h, tx, cap);
    }
    return n;
}

size_t fwhost_on_idle(fwhost_t *h, uint64_t elapsed_us, vp_can_frame_t *tx, size_t cap)
{
    if (!h->seen_sync) {
        return 0;
    }
    if (h->lockstep && !h->plant_lost) {
        /* time belongs to the plant: a slow plant is waited for, only a dead one is a fault */
        h->silent_us += elapsed_us;
        if (h->silent_us < h->peer_timeout_us) {
            return 0;
        }
        h->plant_lost = true;
        h->plant_lost_events++;
        h->lost_silence_us = h->silent_us;
        h->events |= FWHOST_EV_PLANT_LOST;
        elapsed_us = h->silent_us; /* all of it becomes time now: the core's timeouts fire */
        if (h->tick_open) {
            h->ticks_without_enc++;
        }
    }
    h->now_us += elapsed_us;
    h->idle_steps++;
    return step(h, tx, cap);
}

/* own timer, the frames kept for the next step are full (the controller was late): ticks older
 * than the newest kept SYNC are history and go (counted as stale); the newest of them stays as
 * the kept tick's predecessor (see fwhost_drop_stale); CMD, SDO and the rest stay */
static void compact_kept(fwhost_t *h)
{
    size_t last = h->nrx;
    for (size_t i = h->nrx; i-- > 0;) {
        if (fwhost_sync_intact(&h->rx[i])) {
            last = i;
            break;
        }
    }
    if (last == h->nrx) {
        return;
    }
    size_t carrier = h->nrx;
    for (size_t i = 0; i < last; i++) {
        if (fwhost_sync_intact(&h->rx[i])) {
            carrier = i;
        }
    }
    size_t k = 0;
    for (size_t i = 0; i < h->nrx; i++) {
        if (i < last && is_tick_frame(&h->rx[i]) && i != carrier) {
            h->stale_frames++;
            h->stale_ticks += is_sync(&h->rx[i]);
            continue;
        }
        h->rx[k++] = h->rx[i];
    }
    h->nrx = k;
}

void fwhost_timer_rx(fwhost_t *h, const vp_can_frame_t *f)
{
    if (h->nrx >= FWHOST_RX_MAX) {
        compact_kept(h);
    }
    if (fwhost_autostart_due(h, f)) {
        autostart_cmd(h);
    }
    if (fwhost_sync_intact(f)) {
        h->seen_sync = true;
        h->lockstep = (f->data[0] & VP_SYNC_F_LOCKSTEP) != 0;
    }
    append(h, f);
}

/* own timer: the index of the newest intact SYNC if no ENC of its tick has come behind it yet
 * (the step fell between them), else nrx */
static size_t open_sync(const fwhost_t *h)
{
    for (size_t i = h->nrx; i-- > 0;) {
        vp_sync_t sy;
        if (!is_sync(&h->rx[i]) || vp_decode_sync(&h->rx[i], &sy) != VP_OK) {
            continue;
        }
        for (size_t k = i + 1u; k < h->nrx; k++) {
            vp_enc_t e;
            if (is_data(&h->rx[k]) && vp_id_is_enc(h->rx[k].id) &&
                vp_decode_enc(&h->rx[k], &e) == VP_OK && e.counter == sy.counter) {
                return h->nrx;
            }
        }
        return i;
    }
    return h->nrx;
}

size_t fwhost_on_timer(fwhost_t *h, uint64_t now_us, vp_can_frame_t *tx, size_t cap)
{
    h->now_us = now_us;
    /* a SYNC whose ENC is not in yet is held for one step, with what came after it (as a CAN
     * driver hands over complete sample sets): its tick is answered a step late, not without
     * its data, and the ENC is not thrown away as stale. Held once only: then it goes alone. */
    const size_t i = h->held ? h->nrx : open_sync(h);
    h->held = false;
    if (i < h->nrx) {
        vp_can_frame_t keep[FWHOST_RX_MAX];
        const size_t nk = h->nrx - i;
        memcpy(keep, &h->rx[i], nk * sizeof keep[0]);
        h->nrx = i;
        size_t n = step(h, tx, cap);
        memcpy(h->rx, keep, nk * sizeof keep[0]);
        h->nrx = nk;
        h->held = true;
        h->held_syncs++;
        return n;
    }
    return step(h, tx, cap);
}

size_t fwhost_close_tick(fwhost_t *h, vp_can_frame_t *tx, size_t cap)
{
    if (!h->tick_open) {
        return 0;
    }
    h->ticks_without_enc++;
    return step(h, tx, cap);
}
