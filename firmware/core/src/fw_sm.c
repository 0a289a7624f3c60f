/*
 * State machine and supervision (firmware/README.md, "State machine"): commands, transitions,
 * fault entry (zero torque, EMCY once, first fault kept, all latched), the timeouts of SYNC,
 * sensors and the plant heartbeat, the E2E rejection rate, overspeed, lock and spin-up.
 */
#include "fw_int.h"

void vp_fw_enter_fault(vp_fw_t *fw, uint8_t code)
{
    fw->faults = (uint16_t)(fw->faults | (1u << (code - 1u)));
    if (fw->state == VP_ST_FAULT) {
        return;
    }
    fw->state = VP_ST_FAULT;
    fw->fault = code;
    fw->emcy_pending = true;
    fw->enabled = false;
    fw->tau[0] = fw->tau[1] = 0.0f;
    if (code == VP_FLT_SYNC_TIMEOUT || code == VP_FLT_SENSOR_TIMEOUT || code == VP_FLT_ENCODER) {
        /* a gap in (or a break of) the encoder data: the PLL's prediction is stale, start the
         * estimators again from the next sample instead of tracking the gap as motion */
        for (int ch = 0; ch < 2; ch++) {
            vp_fw_est_reset(&fw->est[ch]);
            fw->omega[ch] = 0.0f;
        }
        fw->omega_avg = 0.0f;
    }
}

uint16_t vp_fw_emcy_code(uint8_t fault)
{
    switch (fault) {
    case VP_FLT_SYNC_TIMEOUT:
    case VP_FLT_SENSOR_TIMEOUT:
        return VP_EMCY_COMM;
    case VP_FLT_E2E_RATE:
        return VP_EMCY_PROTOCOL;
    case VP_FLT_PLANT_HB:
        return VP_EMCY_HEARTBEAT;
    default:
        return VP_EMCY_DEVICE;
    }
}

void vp_fw_reset_supervision_clocks(vp_fw_t *fw)
{
    uint32_t now = fw->t_now;
    fw->t_sync = fw->t_enc = fw->t_acc = fw->t_hb = now;
    fw->t_e2e_window = now;
    fw->rej_at_window = vp_rx_stats_rejected(&fw->rx) - fw->rx.bad_id;
}

void vp_fw_set_state(vp_fw_t *fw, uint8_t st)
{
    if (st == fw->state) {
        return;
    }
    if (st == VP_ST_SPINUP && (fw->state == VP_ST_IDLE)) {
        vp_fw_ctl_start(fw);
    }
    if (st == VP_ST_SPINUP) {
        fw->t_spinup = fw->t_now;
    }
    fw->in_tol = fw->out_tol = false;
    fw->state = st;
    /* a lack episode is judged within one state (fw->tlim keeps its whole span for the
     * diagnostics) */
    fw->tlim.t_eval = fw->t_now;
    fw->tlim.err_deg = 0.0f;
    fw->tlim.speed = false;
    fw->enabled = (st == VP_ST_SPINUP || st == VP_ST_LOCKED || st == VP_ST_STOPPING);
    if (!fw->enabled) {
        fw->tau[0] = fw->tau[1] = 0.0f;
    }
}

/* ---- commands ------------------------------------------------------------------------------- */

uint8_t vp_fw_cmd_result(uint8_t cmd, uint8_t state)
{
    switch (cmd) {
    case VP_CMD_START:
        if (state == VP_ST_FAULT) {
            return VP_ACK_REFUSED_STATE;
        }
        return state == VP_ST_BOOT ? VP_ACK_NOT_READY : VP_ACK_APPLIED;
    case VP_CMD_STOP:
        return state == VP_ST_SPINUP || state == VP_ST_LOCKED ? VP_ACK_APPLIED : VP_ACK_NO_CHANGE;
    case VP_CMD_RESET:
        return state == VP_ST_FAULT ? VP_ACK_APPLIED : VP_ACK_NO_CHANGE;
    case VP_CMD_SET:
        return VP_ACK_APPLIED; /* the references are stored in every state */
    default:
        return VP_ACK_NO_CHANGE;
    }
}

static void cmd_start(vp_fw_t *fw, bool new_omega)
{
    if (fw->state == VP_ST_IDLE || fw->state == VP_ST_STOPPING) {
        vp_fw_set_state(fw, VP_ST_SPINUP);
        fw->omega_target = fw->p.omega_ref;
    } else if (fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED) {
        fw->omega_target = fw->p.omega_ref;
        if (new_omega) {
            vp_fw_set_state(fw, VP_ST_SPINUP);
        }
    }
}

static void cmd_reset(vp_fw_t *fw)
{
    if (fw->state != VP_ST_FAULT) {
        return;
    }
    fw->fault = VP_FLT_NONE;
    fw->faults = 0u;
    fw->emcy_pending = false;
    fw->state = fw->est[0].valid && fw->est[1].valid ? VP_ST_IDLE : VP_ST_BOOT;
    fw->enabled = false;
    vp_fw_reset_supervision_clocks(fw);
}

void vp_fw_command(vp_fw_t *fw, uint8_t cmd, uint8_t flags, float omega, float gamma_deg)
{
    if (flags & VP_CMD_F_GAMMA) {
        vp_fw_set_gamma_target(fw, gamma_deg);
    }
    bool new_omega = false;
    if (flags & VP_CMD_F_OMEGA) {
        new_omega = omega != fw->p.omega_ref;
        fw->p.omega_ref = omega;
        if (new_omega && fw->state == VP_ST_SPINUP) {
            fw->t_spinup = fw->t_now; /* a new spin-up: its own time limit */
        }
    }
    switch (cmd) {
    case VP_CMD_START:
        cmd_start(fw, new_omega);
        break;
    case VP_CMD_STOP:
        if (fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED) {
            vp_fw_set_state(fw, VP_ST_STOPPING);
            fw->omega_target = 0.0f;
        }
        break;
    case VP_CMD_RESET:
        cmd_reset(fw);
        break;
    case VP_CMD_SET:
        if (fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED) {
            fw->omega_target = fw->p.omega_ref;
            if (new_omega) {
                vp_fw_set_state(fw, VP_ST_SPINUP);
            }
        }
        break;
    default:
        break;
    }
}

/* ---- supervision ---------------------------------------------------------------------------- */

/* ENC of the current SYNC missing, announced ACC missing, encoder fault flags, overspeed */
static void supervise_sensors(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    if (fw->state != VP_ST_BOOT) {
        if (!fw->enc_fresh && (uint32_t)(now - fw->t_enc) > p->sensor_timeout_us) {
            vp_fw_enter_fault(fw, VP_FLT_SENSOR_TIMEOUT);
        }
        if (p->acc_timeout_us > 0u && fw->acc_expected &&
            (uint32_t)(now - fw->t_acc) > p->acc_timeout_us) {
            vp_fw_enter_fault(fw, VP_FLT_SENSOR_TIMEOUT);
        }
    }
    if (fw->enc_fresh && (fw->enc.flags & (VP_ENC_F_FAULT2 | VP_ENC_F_FAULT3))) {
        vp_fw_enter_fault(fw, VP_FLT_ENCODER);
    }
    if (fabsf(fw->omega[0]) > p->overspeed || fabsf(fw->omega[1]) > p->overspeed) {
        vp_fw_enter_fault(fw, VP_FLT_OVERSPEED);
    }
}

/* a lock that is lost, or never reached, while the drives lacked torque for gamma is reported
 * as what it is: a lack episode (fw_share.c) went on at time t (the lock lost: when gamma
 * left lock_lost_deg; the spin-up timeout: now) */
static uint8_t lock_fault(const vp_fw_t *fw, uint32_t t)
{
    const vp_fw_tlim_t *l = &fw->tlim;
    bool lacking = l->ticks > 0u && (int32_t)(t - l->t_first) >= 0 &&
                   (int32_t)(t - l->t_last) <= (int32_t)fw->p.tlim_gap_us;
    return lacking ? (uint8_t)VP_FLT_TORQUE_LIMIT : (uint8_t)VP_FLT_LOCK_LOST;
}

/* the lack episode's gamma error, and the fault when the drives lacked torque for
 * tlim_fault_us: in SPINUP once the speed ramp is through (the lock would be due), in LOCKED
 * once gamma left lock_tol_deg during the episode or the speed lacked */
static void supervise_lack(vp_fw_t *fw, float gerr)
{
    vp_fw_tlim_t *l = &fw->tlim;
    if (!l->active || !(fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED)) {
        return;
    }
    l->err_deg = fmaxf(l->err_deg, gerr);
    uint32_t lim = fw->p.tlim_fault_us;
    uint32_t t0 = (int32_t)(l->t_eval - l->t_first) > 0 ? l->t_eval : l->t_first;
    if (lim == 0u || (int32_t)(l->t_last - t0) < (int32_t)lim) {
        return;
    }
    bool held = fw->state == VP_ST_LOCKED ? l->err_deg <= fw->p.lock_tol_deg && !l->speed
                                          : fw->omega_ramp != fw->omega_target;
    if (!held) {
        vp_fw_enter_fault(fw, VP_FLT_TORQUE_LIMIT);
    }
}

/* LOCKED: |gamma error| above lock_lost_deg for lock_lost_us -> LOCK_LOST */
static void supervise_lock(vp_fw_t *fw, float gerr)
{
    if (fw->state != VP_ST_LOCKED) {
        return;
    }
    if (gerr > fw->p.lock_lost_deg) {
        if (!fw->out_tol) {
            fw->out_tol = true;
            fw->t_out_tol = fw->t_now;
        } else if ((uint32_t)(fw->t_now - fw->t_out_tol) >= fw->p.lock_lost_us) {
            vp_fw_enter_fault(fw, lock_fault(fw, fw->t_out_tol));
        }
    } else {
        fw->out_tol = false;
    }
}

/* SPINUP: LOCKED once speed and gamma held their tolerances for lock_time_us; a spin-up that
 * does not converge (torque limit, a trapped resonance, a slip cycle) must not run the drives
 * at their limit for ever */
static void supervise_spinup(vp_fw_t *fw, float gerr)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    if (fw->state == VP_ST_SPINUP && p->spinup_timeout_us > 0u &&
        (uint32_t)(now - fw->t_spinup) >= p->spinup_timeout_us) {
        vp_fw_enter_fault(fw, lock_fault(fw, now));
    }
    if (fw->state != VP_ST_SPINUP) {
        return;
    }
    bool ok = fw->omega_ramp == fw->omega_target &&
              fabsf(fw->omega_avg - fw->omega_target) <= p->omega_tol &&
              fw->gamma_ref_q16 == fw->gamma_tgt_q16 && gerr <= p->lock_tol_deg;
    if (!ok) {
        fw->in_tol = false;
    } else if (!fw->in_tol) {
        fw->in_tol = true;
        fw->t_in_tol = now;
    } else if ((uint32_t)(now - fw->t_in_tol) >= p->lock_time_us) {
        vp_fw_set_state(fw, VP_ST_LOCKED);
    }
}

void vp_fw_supervise_tick(vp_fw_t *fw)
{
    supervise_sensors(fw);
    float gerr = fabsf(fw->gamma_err) / VP_RAD_PER_DEGF;
    supervise_lack(fw, gerr);
    supervise_lock(fw, gerr);
    supervise_spinup(fw, gerr);
    if (fw->state == VP_ST_STOPPING && fw->omega_ramp == 0.0f &&
        fabsf(fw->omega[0]) < fw->p.stop_omega && fabsf(fw->omega[1]) < fw->p.stop_omega) {
        vp_fw_set_state(fw, VP_ST_IDLE);
    }
}

void vp_fw_supervise_step(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    if (fw->state == VP_ST_BOOT || fw->state == VP_ST_FAULT) {
        return;
    }
    if (fw->have_sync && (uint32_t)(now - fw->t_sync) > p->sync_timeout_us) {
        vp_fw_enter_fault(fw, VP_FLT_SYNC_TIMEOUT);
    }
    if (fw->have_hb && (uint32_t)(now - fw->t_hb) > p->hb_timeout_us) {
        vp_fw_enter_fault(fw, VP_FLT_PLANT_HB);
    }
    if ((uint32_t)(now - fw->t_e2e_window) >= p->e2e_window_us) {
        uint32_t rej = vp_rx_stats_rejected(&fw->rx) - fw->rx.bad_id;
        if (rej - fw->rej_at_window > p->e2e_max_rej) {
            vp_fw_enter_fault(fw, VP_FLT_E2E_RATE);
        }
        fw->rej_at_window = rej;
        fw->t_e2e_window = now;
    }
}
