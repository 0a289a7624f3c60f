/* The plant's CAN node role: model + codec, no I/O. See vp/pnode.h. */
#include "vp/pnode.h"

#include "params_text.h"

#include <stdio.h>
#include <string.h>

void vp_pnode_cfg_default(vp_pnode_cfg_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->wdg_timeout_us = 20000u;
    cfg->hb_period_us = VP_PERIOD_HB_US;
    cfg->lockstep = true;
}

int vp_pnode_init(vp_pnode_t *pn, const vp_params_t *p, const vp_pnode_cfg_t *cfg, char *err,
                  size_t errlen)
{
    memset(pn, 0, sizeof *pn);
    if (cfg) {
        pn->cfg = *cfg;
    } else {
        vp_pnode_cfg_default(&pn->cfg);
    }
    if (pn->cfg.wdg_timeout_us == 0u || pn->cfg.hb_period_us == 0u) {
        snprintf(err, errlen, "pnode: watchdog timeout and heartbeat period must be > 0");
        return -1;
    }
    double io_us = p->io_period * 1e6;
    if (io_us < 100.0 || io_us > 100000.0 || (double)(uint32_t)(io_us + 0.5) - io_us > 1e-6 ||
        io_us - (double)(uint32_t)(io_us + 0.5) > 1e-6) {
        snprintf(err, errlen,
                 "io_period: %.6g s is not a whole number of microseconds in [100, 100000]",
                 p->io_period);
        return -1;
    }
    if (vp_plant_start(&pn->plant, p, err, errlen) != 0) {
        return -1;
    }
    pn->io_us = (uint32_t)(io_us + 0.5);
    vp_seq_reset(&pn->torque_seq);
    vp_pnode_set_token(pn, vp_fv_token(p->seed, VP_NODE_PLANT));
    return 0;
}

void vp_pnode_set_token(vp_pnode_t *pn, uint32_t token)
{
    pn->p_token = token != 0u ? token : vp_fv_token(0u, VP_NODE_PLANT);
    pn->epochs = 1;
    pn->fresh_pending = pn->fresh_boot = true;
}

/* a new epoch: every TORQUE sealed for the old one (a recording, a controller that missed the
 * cut) is refused from now on; derived from the last, so lockstep runs stay deterministic */
static void new_epoch(vp_pnode_t *pn)
{
    pn->p_token = vp_fv_token(pn->p_token, (uint32_t)pn->epochs);
    pn->epochs++;
    pn->fresh_pending = pn->fresh_boot = true;
}

/* the drives cut at once (watchdog semantics: torque again from the next valid TORQUE of the
 * bound controller boot in the new epoch), an EMCY naming why */
static void cut_drives(vp_pnode_t *pn, uint8_t fault)
{
    if (!pn->wdg_tripped) {
        pn->wdg_tripped = true;
        pn->wdg_trips++;
    }
    pn->emcy_pending = true;
    pn->emcy_fault = fault;
    pn->tau_cmd[0] = pn->tau_cmd[1] = 0.0;
    pn->enable_flags = 0;
    new_epoch(pn);
}

static size_t push(vp_can_frame_t *tx, size_t n, size_t cap, const vp_can_frame_t *f)
{
    if (n < cap) {
        tx[n] = *f;
    }
    return n + 1u;
}

size_t vp_pnode_begin_tick(vp_pnode_t *pn, vp_can_frame_t *tx, size_t cap)
{
    size_t n = 0;
    vp_can_frame_t f;
    vp_sensors_t s;

    pn->torque_this_tick = false;
    pn->torque_any_this_tick = false;
    pn->sync_counter = (uint8_t)(pn->tick & 0x0Fu);

    if (!pn->booted) {
        const vp_hb_t hb = {VP_NODE_PLANT, VP_NMT_BOOTUP};
        vp_encode_hb(&hb, &f);
        n = push(tx, n, cap, &f);
        pn->booted = true;
    } else if (pn->t_us % pn->cfg.hb_period_us == 0u) {
        const vp_hb_t hb = {VP_NODE_PLANT, VP_NMT_OPERATIONAL};
        vp_encode_hb(&hb, &f);
        n = push(tx, n, cap, &f);
    }
    if (!pn->legacy &&
        (pn->fresh_pending || (pn->booted && pn->t_us % pn->cfg.hb_period_us == 0u))) {
        const vp_fresh_t fr = {VP_NODE_PLANT, pn->p_token, (uint16_t)(pn->bound_token & 0xFFFFu),
                               pn->fresh_ctr, pn->fresh_boot ? VP_FRESH_F_BOOT : 0u};
        pn->fresh_ctr = (uint8_t)((pn->fresh_ctr + 1u) & 0x0Fu);
        vp_encode_fresh(&fr, &f);
        n = push(tx, n, cap, &f);
        pn->fresh_pending = pn->fresh_boot = false;
    }
    if (pn->emcy_pending) {
        vp_emcy_t e;
        memset(&e, 0, sizeof e);
        e.node = VP_NODE_PLANT;
        e.code = pn->emcy_fault ? VP_EMCY_COMM : VP_EMCY_NO_ERROR;
        e.reg = pn->emcy_fault ? 0x11u : 0x00u; /* generic + communication */
        e.vp_fault = pn->emcy_fault;
        e.info = (uint32_t)pn->tick;
        vp_encode_emcy(&e, &f);
        n = push(tx, n, cap, &f);
        pn->emcy_pending = false;
    }

    vp_plant_sensors(&pn->plant, &s);

    vp_sync_t sy;
    sy.counter = pn->sync_counter;
    sy.flags =
        (uint8_t)((s.acc_new ? VP_SYNC_F_ACC : 0u) | (pn->cfg.lockstep ? VP_SYNC_F_LOCKSTEP : 0u));
    vp_encode_sync(&sy, &f);
    n = push(tx, n, cap, &f);

    if (s.acc_new) {
        vp_acc_t a;
        a.raw[0] = s.acc_raw[0];
        a.raw[1] = s.acc_raw[1];
        a.counter = pn->sync_counter;
        a.flags = s.acc_sat ? VP_ACC_F_SAT : 0u;
        vp_encode_acc(&a, &f);
        n = push(tx, n, cap, &f);
    }
    if (pn->plant.p.disp_enable) {
        vp_disp_t d;
        for (int i = 0; i < 2; i++) {
            double um = s.disp[i] * 1e6;
            d.um[i] = (int16_t)(um > 32767.0    ? 32767
                                : um < -32768.0 ? -32768
                                                : (int)(um + (um >= 0 ? 0.5 : -0.5)));
        }
        d.counter = pn->sync_counter;
        d.flags = 0;
        vp_encode_disp(&d, &f);
        n = push(tx, n, cap, &f);
    }

    vp_enc_t e;
    e.frac_bits = pn->plant.p.enc_interp ? (uint8_t)VP_ENCF_FRAC_BITS : 0u;
    for (int i = 0; i < 2; i++) { /* ENCF: the counter in 1/16 count, 20 bits of whole counts */
        e.count[i] = ((s.enc_count[i] << e.frac_bits) | s.enc_sub[i]) & 0x00FFFFFFu;
    }
    e.counter = pn->sync_counter;
    e.flags = (uint8_t)((s.enc_index[0] ? VP_ENC_F_INDEX2 : 0u) |
                        (s.enc_index[1] ? VP_ENC_F_INDEX3 : 0u));
    vp_encode_enc(&e, &f);
    n = push(tx, n, cap, &f);

    n = n > cap ? cap : n;
    for (size_t i = 0; i < n; i++) {
        vp_echo_sent(&pn->echo, &tx[i]);
    }
    return n;
}

/* the ids this node sends: another sender of one is a second plant node (or a recording) */
static bool is_own(uint32_t id)
{
    return vp_id_sender(id) == VP_NODE_PLANT;
}

/* the controller's FRESH: the boot TORQUE is taken from. A new boot is taken once the bound one
 * has fallen silent (drives already cut by the watchdog: a restarted controller); while the
 * bound one still commands torque, a second boot means two controllers (or a recording played
 * onto the bus): the drives are cut and the next announcement binds again */
static vp_rc_t rx_fresh(vp_pnode_t *pn, const vp_can_frame_t *f)
{
    vp_fresh_t m;
    vp_rc_t rc = vp_decode_fresh(f, &m);
    if (rc != VP_OK || pn->legacy) {
        return rc;
    }
    if (pn->bound_token == 0u || m.token == pn->bound_token) {
        pn->bound_token = m.token;
    } else if (pn->wdg_tripped || !pn->have_torque) {
        pn->bound_token = m.token;
        pn->rebinds++;
        pn->fresh_pending = true;
    } else {
        pn->dup_ctl++;
        pn->bound_token = 0u;
        cut_drives(pn, VP_FLT_DUP_NODE);
    }
    return VP_OK;
}

static bool is_known_foreign(uint32_t id)
{
    /* frames of the protocol meant for other nodes; the plant's own (SYNC, ENC, ACC, DISP)
     * coming from elsewhere are not: those count as bad ids */
    if (vp_id_sender(id) == VP_NODE_PLANT) {
        return false;
    }
    return vp_id_known(id) != 0;
}

/* a TORQUE not sealed for the bound controller boot and the present epoch, with the alive
 * counter of this tick's SYNC: refused (no torque, the drives stay off), but the tick is
 * answered, so that lockstep ticks on. A controller that missed the cut (silent through it, or
 * its TORQUE crossed our FRESH) or a second controller (DUP_NODE, drives cut) answers so */
static bool answers_tick(const vp_pnode_t *pn, const vp_can_frame_t *f)
{
    return f->dlc == VP_DLC_TORQUE && !pn->torque_this_tick &&
           (f->data[VP_DLC_TORQUE - 2u] & 0x0Fu) == (pn->sync_counter & 0x0Fu);
}

/* a TORQUE the drives take: its command, the watchdog fed, a tripped watchdog reset */
static void apply_torque(vp_pnode_t *pn, const vp_torque_t *m)
{
    pn->torque_seq.last = m->counter;
    pn->torque_seq.valid = true;
    pn->tau_cmd[0] = (m->flags & VP_TQ_F_EN2) ? (double)m->cnm[0] * 0.01 : 0.0;
    pn->tau_cmd[1] = (m->flags & VP_TQ_F_EN3) ? (double)m->cnm[1] * 0.01 : 0.0;
    pn->enable_flags = m->flags & (VP_TQ_F_EN2 | VP_TQ_F_EN3);
    pn->torque_any_this_tick = true;
    pn->have_torque = true;
    pn->last_torque_us = pn->t_us;
    if (pn->wdg_tripped) {
        pn->wdg_tripped = false;
        pn->emcy_pending = true; /* error reset */
        pn->emcy_fault = VP_FLT_NONE;
    }
}

/* real time only: m answers the tick before this one, was not applied, and this tick's own
 * answer has not come (lockstep never has late answers: each tick waits for its own). Also when
 * no TORQUE was applied yet: a bus whose round trip is longer than a tick makes every answer
 * late, from the first one on */
static bool late_answer(const vp_pnode_t *pn, const vp_torque_t *m)
{
    return !pn->cfg.lockstep && !pn->torque_this_tick &&
           (m->counter & 0x0Fu) == ((pn->sync_counter - 1u) & 0x0Fu) &&
           (!pn->torque_seq.valid || (m->counter & 0x0Fu) != (pn->torque_seq.last & 0x0Fu));
}

int vp_pnode_rx(vp_pnode_t *pn, const vp_can_frame_t *f)
{
    const bool std = !(f->flags & (VP_CAN_F_EXT | VP_CAN_F_ERR | VP_CAN_F_RTR));
    if (std && is_own(f->id)) {
        if (vp_echo_is(&pn->echo, f)) {
            pn->echoes++; /* our own frame come back (vp/proto.h, "own-frame echoes") */
            return 0;
        }
        vp_rx_stats_count(&pn->rx, VP_E_ID);
        pn->dup_frames++;
        cut_drives(pn, VP_FLT_DUP_NODE);
        return 0;
    }
    if (std && f->id == VP_ID_FRESH(VP_NODE_FW)) {
        vp_rx_stats_count(&pn->rx, rx_fresh(pn, f));
        return 0;
    }
    if (std && f->id == VP_ID_HB(VP_NODE_FW) && f->dlc == 1u && f->data[0] == VP_NMT_BOOTUP) {
        pn->fresh_pending = true; /* a controller booted: it needs our epoch token now */
    }
    if (f->id == VP_ID_TORQUE && !(f->flags & (VP_CAN_F_EXT | VP_CAN_F_ERR))) {
        vp_torque_t m;
        vp_rc_t rc = pn->legacy ? vp_decode_torque(f, &m)
                                : vp_decode_torque_fv(f, pn->bound_token, pn->p_token, &m);
        if (rc == VP_E_AUTH) {
            pn->torque_unauth++;
            pn->fresh_pending = true; /* our epoch token again, in the next burst */
            vp_rx_stats_count(&pn->rx, rc);
            return answers_tick(pn, f) ? 1 : 0;
        }
        if (rc == VP_OK) {
            /* the torque sequence follows the plant's own SYNC sequence: a frame
             * that does not answer the current SYNC is stale (it answers an older
             * one, e.g. arriving late in real-time mode); a second answer to the
             * current SYNC in the same tick is a repeat */
            rc = vp_check_fresh(m.counter, pn->sync_counter);
            if (rc == VP_OK && pn->torque_this_tick) {
                rc = VP_E_REPEAT;
            }
            if (rc == VP_E_STALE && late_answer(pn, &m)) {
                /* real time: the previous tick's answer, arrived after that tick's deadline and
                 * never applied, no newer one yet -- a drive applies the newest command it has
                 * (counted: torque_late); not the tick's own answer */
                pn->torque_late++;
                apply_torque(pn, &m);
                return 0;
            }
        }
        vp_rx_stats_count(&pn->rx, rc);
        if (rc != VP_OK) {
            return 0;
        }
        apply_torque(pn, &m);
        pn->torque_this_tick = true;
        pn->torque_ok++;
        return 1;
    }
    if (f->flags & VP_CAN_F_ERR) {
        vp_rx_stats_count(&pn->rx, VP_E_FORMAT);
        return 0;
    }
    if (!(f->flags & VP_CAN_F_EXT) && is_known_foreign(f->id)) {
        pn->ignored++;
        if (f->id == VP_ID_STATUS && vp_decode_status(f, &pn->status) == VP_OK) {
            pn->have_status = true;
        } else if (f->id == VP_ID_LOOP && vp_decode_loop(f, &pn->loop) == VP_OK) {
            pn->have_loop = true;
        }
        return 0;
    }
    vp_rx_stats_count(&pn->rx, VP_E_ID);
    return 0;
}

void vp_pnode_cut_drives(vp_pnode_t *pn)
{
    if (pn->have_torque && !pn->wdg_tripped && pn->enable_flags != 0u) {
        cut_drives(pn, VP_FLT_DRIVE_WDG);
    }
}

void vp_pnode_end_tick(vp_pnode_t *pn)
{
    if (!pn->torque_any_this_tick) {
        pn->ticks_without_torque++;
    }
    /* drive watchdog: torque only while the controller keeps commanding it (drives it
     * disabled have none to lose) */
    if (pn->have_torque && !pn->wdg_tripped && pn->enable_flags != 0u &&
        pn->t_us + pn->io_us - pn->last_torque_us > (uint64_t)pn->cfg.wdg_timeout_us) {
        cut_drives(pn, VP_FLT_DRIVE_WDG);
    }
    double tau[2] = {pn->tau_cmd[0], pn->tau_cmd[1]};
    if (pn->wdg_tripped || !pn->have_torque) {
        tau[0] = 0.0;
        tau[1] = 0.0;
        pn->enable_flags = 0;
    }
    vp_plant_set_torque(&pn->plant, tau);
    vp_plant_step_io(&pn->plant);
    pn->tick++;
    pn->t_us += pn->io_us;
}
