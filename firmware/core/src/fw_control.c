/*
 * Control: one tick of the loops while the drives run (firmware/README.md, "Control design").
 *
 *   references    speed ramp + virtual master angle, second-order gamma profile
 *   loop errors   master: virtual angle - master angle (anti-windup clamp), slave: gamma error
 *                 (phase design) or virtual angle + gamma_ref - slave angle (baseline)
 *   slip guard    outside LOCKED a large gamma error restarts the reference (phase design)
 *   loops         ctl_mode 0: master speed loop + slave phase lock + AFC + cross-coupling,
 *                 the torque pair shared with gamma priority (fw_share.c); the phase loop's
 *                 triple pole x stiff in a plant event, x soft when quiet (fw_stiff.c), the
 *                 slave's feedback through a lead on the drive lag (phase_lead, stiff_lead);
 *                 ctl_mode 1: the baseline PID pair. Every loop is one PID step (fw_pid.h).
 */
#include "fw_int.h"
#include "fw_pid.h"

int64_t vp_fw_gamma_deg_to_q16(const vp_fw_t *fw, float deg)
{
    int64_t q = vp_fw_q16_of_counts(deg / 360.0f * (float)fw->p.counts_per_rev);
    return vp_fw_wrap_i64(q, vp_fw_cpr_q16(fw));
}

void vp_fw_set_gamma_target(vp_fw_t *fw, float deg)
{
    fw->p.gamma_ref_deg = deg;
    fw->gamma_tgt_q16 = vp_fw_gamma_deg_to_q16(fw, deg);
}

void vp_fw_ctl_start(vp_fw_t *fw)
{
    fw->theta_v_q16 = vp_fw_pos_q16(fw, VP_FW_CH3);
    fw->omega_ramp = fw->omega[VP_FW_CH3];
    fw->gamma_ref_q16 = fw->gamma_q16;
    fw->gamma_rate = 0.0f;
    fw->gamma_acc = 0.0f;
    vp_fw_pid_reset(&fw->pid[0]);
    vp_fw_pid_reset(&fw->pid[1]);
    fw->loop_init = false;
    fw->in_tol = fw->out_tol = false;
    fw->aw[0] = fw->aw[1] = 0.0f;
    fw->ub_prev = 0.0f;
    fw->mu_boost = 1.0f;
    fw->tlim.active = false;
    fw->share_ticks = 0u;
    fw->given_up = 0.0f;
    fw->lack_gamma = 0.0f;
    vp_fw_stiff_reset(fw);
}

/* ---- references ----------------------------------------------------------------------------- */

/* acceleration-limited speed ramp over el seconds and the virtual master angle it drives;
 * returns the ramp's acceleration (rad/s^2) */
static float speed_ramp(vp_fw_t *fw, float el)
{
    float dw = fw->p.accel_max * el;
    float w0 = fw->omega_ramp;
    fw->omega_ramp += vp_fw_clampf(fw->omega_target - fw->omega_ramp, -dw, dw);
    float alpha_ref = (fw->omega_ramp - w0) / el;
    fw->theta_v_q16 += vp_fw_q16_of_counts(fw->omega_ramp * el / fw->rad_per_count);
    return alpha_ref;
}

/* second-order gamma profile (shortest way round): rate limit gamma_slew, acceleration limit
 * gamma_acc, braking distance respected so the reference arrives without overshoot; its
 * acceleration (rad/s^2) is fed forward */
static void gamma_profile(vp_fw_t *fw, float dt)
{
    const vp_fw_params_t *p = &fw->p;
    float rpc = fw->rad_per_count;
    int64_t cq = vp_fw_cpr_q16(fw);
    /* in counts: rate limit (/s), acceleration limit (/s^2), distance to the target */
    float vmax = p->gamma_slew_dps * VP_RAD_PER_DEGF / rpc;
    float amax = p->gamma_acc_dps2 * VP_RAD_PER_DEGF / rpc;
    float d = (float)vp_fw_wrap_i64(fw->gamma_tgt_q16 - fw->gamma_ref_q16, cq) / VP_FW_Q16;
    float v = fw->gamma_rate;
    float v_des = sqrtf(2.0f * amax * fabsf(d) * 0.98f);
    v_des = (v_des > vmax ? vmax : v_des) * (d >= 0.0f ? 1.0f : -1.0f);
    float v_new = v + vp_fw_clampf(v_des - v, -amax * dt, amax * dt);
    int64_t stepq = vp_fw_q16_of_counts(v_new * dt);
    int64_t dq = vp_fw_wrap_i64(fw->gamma_tgt_q16 - fw->gamma_ref_q16, cq);
    if ((dq >= 0 && stepq >= dq) || (dq <= 0 && stepq <= dq) ||
        (fabsf(d) < 0.5f && fabsf(v_new) <= amax * dt)) {
        stepq = dq;
        v_new = 0.0f;
    }
    fw->gamma_ref_q16 = vp_fw_wrap_i64(fw->gamma_ref_q16 + stepq, cq);
    fw->gamma_acc = (v_new - v) / dt * rpc;
    fw->gamma_rate = v_new;
    if (stepq != 0) {
        fw->t_gamma_moved = fw->t_now;
    }
}

/* ---- loop errors (rad) ---------------------------------------------------------------------- */

/* virtual master angle - master angle; |error| held within master_emax by moving the virtual
 * angle (anti-windup of the master's integrated speed error) */
static float master_error(vp_fw_t *fw)
{
    int64_t p3q = vp_fw_pos_q16(fw, VP_FW_CH3);
    int64_t e3q = fw->theta_v_q16 - p3q;
    int64_t emax = vp_fw_q16_of_counts(fw->p.master_emax / fw->rad_per_count);
    if (e3q > emax) {
        fw->theta_v_q16 = p3q + emax;
        e3q = emax;
    } else if (e3q < -emax) {
        fw->theta_v_q16 = p3q - emax;
        e3q = -emax;
    }
    return (float)e3q / VP_FW_Q16 * fw->rad_per_count;
}

/* both loops' errors; fw->gamma_err = wrapped gamma_ref - measured gamma */
static void loop_errors(vp_fw_t *fw, float e[2])
{
    int64_t cq = vp_fw_cpr_q16(fw);
    float rpc = fw->rad_per_count;
    e[VP_FW_CH3] = master_error(fw);
    fw->gamma_err = (float)vp_fw_wrap_i64(fw->gamma_ref_q16 - fw->gamma_q16, cq) / VP_FW_Q16 * rpc;
    e[VP_FW_CH2] = fw->gamma_err;
    if (fw->p.ctl_mode == VP_FW_CTL_BASELINE) {
        /* the slave follows the virtual master angle + gamma_ref, not the measured master */
        int64_t r2 = fw->theta_v_q16 + fw->gamma_ref_q16;
        e[VP_FW_CH2] =
            (float)vp_fw_wrap_i64(r2 - vp_fw_pos_q16(fw, VP_FW_CH2), cq) / VP_FW_Q16 * rpc;
    }
}

/* Slip guard: a large error outside LOCKED (START with the cranks at different speeds, a drive
 * that could not follow) means the slave has slipped. The wrapped error would flip sign at
 * 180 deg and the loop would push the wrong way (a slip limit cycle, or overspeed): restart the
 * reference from the measured gamma instead, so the error stays small and the rate term pulls
 * the slave to the master's speed; the profile then brings gamma home. */
static void slip_guard(vp_fw_t *fw, float e[2])
{
    if (fw->p.ctl_mode != VP_FW_CTL_PHASE || fw->state == VP_ST_LOCKED ||
        !(fabsf(fw->gamma_err) > fw->p.slip_reseed_deg * VP_RAD_PER_DEGF)) {
        return;
    }
    fw->gamma_ref_q16 = fw->gamma_q16;
    fw->gamma_rate = 0.0f;
    fw->gamma_acc = 0.0f;
    fw->t_gamma_moved = fw->t_now;
    vp_fw_pid_reset(&fw->pid[VP_FW_CH2]);
    fw->gamma_err = 0.0f;
    e[VP_FW_CH2] = 0.0f;
    fw->e_prev[VP_FW_CH2] = 0.0f;
    fw->slip_reseeds++;
}

/* backward differences of the errors over el seconds (the first tick: zero) */
static void loop_rates(vp_fw_t *fw, const float e[2], float de[2], float el)
{
    if (!fw->loop_init) {
        fw->e_prev[0] = e[0];
        fw->e_prev[1] = e[1];
        fw->loop_init = true;
    }
    de[0] = (e[0] - fw->e_prev[0]) / el;
    de[1] = (e[1] - fw->e_prev[1]) / el;
    fw->e_prev[0] = e[0];
    fw->e_prev[1] = e[1];
}

/* ---- the loops ------------------------------------------------------------------------------ */

/* the phase lock's PID on the gamma error (and the baseline's on both cranks) */
static vp_fw_pid_cfg_t phase_pid(const vp_fw_params_t *p)
{
    vp_fw_pid_cfg_t c = {p->phase_kp, p->phase_ki, p->phase_kd, p->phase_ilim};
    return c;
}

/* the master's speed PI as a PD on the virtual angle error: the I gain is the stiffness */
static vp_fw_pid_cfg_t master_pid(const vp_fw_params_t *p)
{
    vp_fw_pid_cfg_t c = {p->master_ki, 0.0f, p->master_kp, 0.0f};
    return c;
}

/* ctl_mode 1: textbook independent PID position loops with J alpha_ref feedforward */
static void control_baseline(vp_fw_t *fw, const float e[2], const float de[2], float acc_ff,
                             float el)
{
    vp_fw_pid_cfg_t c = phase_pid(&fw->p);
    for (int ch = 0; ch < 2; ch++) {
        float u = vp_fw_pid_out(&c, &fw->pid[ch], e[ch], de[ch]);
        fw->u_fb[ch] = u;
        fw->u_ff[ch] = 0.0f;
        fw->tau[ch] = vp_fw_pid_apply(&c, &fw->pid[ch], e[ch], u + acc_ff, fw->p.tau_max, el);
    }
}

/* ctl_mode 0: master speed loop, slave phase lock on the measured gamma, harmonic feedforward at
 * each crank's own angle, and the master's accelerating torque fed into the slave */
static void control_phase(vp_fw_t *fw, const float e[2], const float de[2], float acc_ff, float el)
{
    const vp_fw_params_t *p = &fw->p;
    float tmax = p->tau_max;
    vp_fw_pid_cfg_t cm = master_pid(p), cs = phase_pid(p);
    vp_fw_stiff_update(fw, el);
    vp_fw_soft_update(fw, el);
    /* a plant event caught, or quiet (fw_stiff.c): the triple pole x stiff, or x soft */
    float f = fw->stiff > 1.0f ? fw->stiff : fw->soft;
    if (f != 1.0f) {
        cs.kd *= f;
        cs.kp *= f * f;
        cs.ki *= f * f * f;
    }
    fw->u_fb[VP_FW_CH3] = vp_fw_pid_out(&cm, &fw->pid[VP_FW_CH3], e[VP_FW_CH3], de[VP_FW_CH3]);
    fw->u_fb[VP_FW_CH2] = vp_fw_pid_out(&cs, &fw->pid[VP_FW_CH2], e[VP_FW_CH2], de[VP_FW_CH2]);
    bool adapt = p->afc_mu > 0.0f && fabsf(fw->omega[VP_FW_CH3]) >= p->afc_min_omega &&
                 (uint32_t)(fw->t_now - fw->t_gamma_moved) >= p->afc_hold_us;
    vp_fw_harm_t h;
    vp_fw_afc_run(fw, adapt, &h);
    float t3 = fw->u_fb[VP_FW_CH3] + fw->u_ff[VP_FW_CH3] + acc_ff;
    /* cross-coupling: the part of the master torque that accelerates the master (its feedback
     * and reference acceleration, not its own load compensation) drives the slave too */
    float couple = p->couple_ff * (fw->u_fb[VP_FW_CH3] + acc_ff) + p->model_J * fw->gamma_acc;
    if (p->afc_slow_tc_us > 0u) {
        couple += fw->u_ff[VP_FW_CH3] - fw->ff3_slow;
    }
    float ub = vp_fw_lead(p, fw->stiff > 1.0f ? p->stiff_lead : p->phase_lead, fw->u_fb[VP_FW_CH2],
                          fw->ub_prev);
    fw->ub_prev = fw->u_fb[VP_FW_CH2];
    float t2 = ub + fw->u_ff[VP_FW_CH2] + couple;
    if (p->gamma_priority > 0.0f) {
        vp_fw_share(fw, cs.ki, cs.ilim, e[VP_FW_CH2], t2, t3, el);
        if (adapt) {
            vp_fw_afc_backcalc(fw, &h, fw->aw);
        }
    } else {
        fw->tau[VP_FW_CH3] = vp_fw_pid_apply(&cm, &fw->pid[VP_FW_CH3], e[VP_FW_CH3], t3, tmax, el);
        fw->tau[VP_FW_CH2] = vp_fw_pid_apply(&cs, &fw->pid[VP_FW_CH2], e[VP_FW_CH2], t2, tmax, el);
    }
    vp_fw_lack(fw, t2, t3, el);
}

/* the adaptation gain boost: whole until LOCKED, then decaying with afc_boost_tc_us (an abrupt
 * switch at the lock moved gamma by 0.45 deg on a mismatched plant) */
static void boost_decay(vp_fw_t *fw, float el)
{
    if (fw->state != VP_ST_LOCKED) {
        fw->mu_boost = 1.0f;
    } else if (fw->p.afc_boost_tc_us == 0u) {
        fw->mu_boost = 0.0f;
    } else {
        fw->mu_boost -= fw->mu_boost * fminf(1.0f, el / ((float)fw->p.afc_boost_tc_us * 1e-6f));
    }
}

void vp_fw_control(vp_fw_t *fw)
{
    /* time since the last control tick: more than one period when samples were lost (the
     * virtual master, ramps, rates and integrators follow real time, not the call count) */
    const float el = fw->dt * (float)fw->n_elapsed;
    float alpha_ref = speed_ramp(fw, el);
    gamma_profile(fw, fw->dt);
    float e[2], de[2];
    loop_errors(fw, e);
    slip_guard(fw, e);
    loop_rates(fw, e, de, el);
    float acc_ff = fw->p.model_J * alpha_ref;
    boost_decay(fw, el);
    if (fw->p.ctl_mode == VP_FW_CTL_BASELINE) {
        control_baseline(fw, e, de, acc_ff, el);
    } else {
        control_phase(fw, e, de, acc_ff, el);
    }
}
