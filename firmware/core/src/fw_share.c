/*
 * Torque saturation (firmware/README.md, "Gamma priority"): the two wanted torques shared so that
 * gamma holds, and the lack diagnostics where no split can.
 *
 *   share   only the difference d = t2 - t3 moves gamma, the common part the speed: d first,
 *           the speed gets what is left (gamma_priority blends from independent clipping)
 *   lack    a tick in which no split delivers d (gamma lack), or the master's speed torque
 *           given up on average while the speed is off target (speed lack): an episode with
 *           the drive, the largest lack and its duration; STATUS F_Lack, diagnostics tlim_*,
 *           FAULT TORQUE_LIMIT (fw_sm.c)
 */
#include "fw_int.h"

#define VP_FW_LACK_TC_S 0.005f /* s, low-pass of the gamma lack */

/* d is delivered within +-2 tau_max, the common part c takes what is left to both drives:
 * tau3 = c, tau2 = c + d, c as close to t3 as the limits allow. The slave's integrator stops
 * only when the difference applied falls short of d in the error's direction (the other
 * drive's limit counts too). aw feeds the adaptation the torques applied (fw_afc.c): the master
 * learns the feedback it was allowed to apply (what it gave up for gamma included), the slave
 * only what no split could deliver (a common shift moves no gamma). */
void vp_fw_share(vp_fw_t *fw, float ki, float ilim, float eg, float t2, float t3, float el)
{
    const vp_fw_params_t *p = &fw->p;
    float tmax = p->tau_max, w = p->gamma_priority;
    float d = t2 - t3;
    float dsat = vp_fw_clampf(d, -2.0f * tmax, 2.0f * tmax);
    float c = vp_fw_clampf(t3, fmaxf(-tmax, -tmax - dsat), fminf(tmax, tmax - dsat));
    float c3 = vp_fw_clampf(t3, -tmax, tmax), c2 = vp_fw_clampf(t2, -tmax, tmax);
    fw->tau[VP_FW_CH3] = w >= 1.0f ? c : c3 + w * (c - c3);
    fw->tau[VP_FW_CH2] = w >= 1.0f ? c + dsat : c2 + w * (c + dsat - c2);
    float dapp = w >= 1.0f ? dsat : fw->tau[VP_FW_CH2] - fw->tau[VP_FW_CH3];
    fw->aw[VP_FW_CH3] = fw->tau[VP_FW_CH3] - t3;
    fw->aw[VP_FW_CH2] = dapp - d;
    float shortfall = d - dapp, tiny = 1e-4f * tmax;
    bool wind = (shortfall > tiny && eg > 0.0f) || (shortfall < -tiny && eg < 0.0f);
    if (!wind) {
        vp_fw_pid_t *s = &fw->pid[VP_FW_CH2];
        s->integ = vp_fw_clampf(s->integ + ki * eg * el, -ilim, ilim);
    }
    if (fabsf(fw->tau[VP_FW_CH3] - c3) > tiny) {
        fw->shared_seen = true;
        fw->share_ticks++;
    }
}

/* the master's speed torque given up on average (low-passed over lock_omega_tc_us), counted as
 * a lack once the speed ramp is through and the speed is off target the way that torque would
 * have corrected; N m, 0 when none */
static float speed_lack(vp_fw_t *fw, float t3, float el)
{
    const vp_fw_params_t *p = &fw->p;
    float a =
        p->lock_omega_tc_us == 0u ? 1.0f : fminf(1.0f, el / ((float)p->lock_omega_tc_us * 1e-6f));
    fw->given_up += (fw->tau[VP_FW_CH3] - t3 - fw->given_up) * a;
    if (fw->omega_ramp != fw->omega_target) {
        return 0.0f;
    }
    float dw = fw->omega_avg - fw->omega_target;
    if ((dw < -p->omega_tol && fw->given_up < 0.0f) || (dw > p->omega_tol && fw->given_up > 0.0f)) {
        return fabsf(fw->given_up);
    }
    return 0.0f;
}

/* Lacks within tlim_gap_us of each other form one episode. A gamma lack counts only while gamma
 * is still within lock_lost_deg: beyond, the loop's reaction to a lost lock asks the
 * impossible, a consequence and not the cause. The drive named is the one whose own demand lies
 * further beyond its limit. */
void vp_fw_lack(vp_fw_t *fw, float t2, float t3, float el)
{
    const vp_fw_params_t *p = &fw->p;
    vp_fw_tlim_t *l = &fw->tlim;
    uint32_t now = fw->t_now;
    if (l->active && (uint32_t)(now - l->t_last) > p->tlim_gap_us) {
        l->active = false;
    }
    float lg = fmaxf(0.0f, fabsf(t2 - t3) - 2.0f * p->tau_max);
    if (fabsf(fw->gamma_err) > p->lock_lost_deg * VP_RAD_PER_DEGF) {
        lg = 0.0f;
    }
    /* over VP_FW_LACK_TC_S: a lack that moves gamma lasts a part of a load peak, a one-tick
     * spike of the loop's own noise (a count step in the rate term) does not */
    fw->lack_gamma += (lg - fw->lack_gamma) * fminf(1.0f, el / VP_FW_LACK_TC_S);
    lg = fw->lack_gamma;
    float ls = speed_lack(fw, t3, el);
    float lack = fmaxf(lg, ls);
    if (!(lack > p->tlim_min_nm)) {
        return;
    }
    fw->lack_seen = true;
    if (!l->active) {
        *l = (vp_fw_tlim_t){0};
        l->active = true;
        l->t_first = l->t_eval = now;
    }
    l->t_last = now;
    l->ticks++;
    l->speed = l->speed || ls > p->tlim_min_nm;
    if (lack > l->lack_nm) {
        l->lack_nm = lack;
        l->drive = fabsf(t2) >= fabsf(t3) ? 2u : 3u;
    }
}
