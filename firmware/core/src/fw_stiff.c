/*
 * Event-triggered stiff phase loop (firmware/README.md, "Plant events"): a plant event while
 * LOCKED (a stiffness or mass step) moves the slave's load faster than the adaptation can
 * follow, and the phase loop (triple pole at 80 rad/s) passes the crank harmonics almost
 * unattenuated. When the gamma error jumps well above its own recent level, the triple pole is
 * moved out by stiff_factor (kd x f, kp x f^2, ki x f^3) until the adaptation, compensated for
 * that loop, has learnt the new load; then back over stiff_tc_us. The stiff loop has less
 * margin (encoder noise, drive lag and inertia against the model): where gamma error doubles
 * in it, or an episode lasts stiff_max_us, it stays off until the next START.
 */
#include "fw_int.h"

void vp_fw_stiff_reset(vp_fw_t *fw)
{
    fw->stiff = 1.0f;
    fw->stiff_e2 = 0.0f;
    fw->stiff_e0 = 0.0f;
    fw->stiff_t_arm = fw->t_now;
    fw->stiff_off = false;
    fw->stiff_events = 0u;
    fw->stiff_g_omega = -1.0f;
}

/* outside an episode: the error's mean square over the last second, and the trigger */
static void stiff_watch(vp_fw_t *fw, float e, float el)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    bool armed = (uint32_t)(now - fw->stiff_t_arm) >= p->stiff_arm_us && fw->stiff_e2 > 0.0f;
    if (armed && e > p->stiff_on_deg && e * e > p->stiff_ratio * p->stiff_ratio * fw->stiff_e2) {
        fw->stiff = p->stiff_factor;
        fw->stiff_t0 = now;
        fw->stiff_e0 = e;
        fw->stiff_events++;
        return;
    }
    fw->stiff_e2 += (e * e - fw->stiff_e2) * fminf(1.0f, el);
    fw->stiff_e2 = fmaxf(fw->stiff_e2, 1e-12f);
}

void vp_fw_stiff_update(vp_fw_t *fw, float el)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    float e = fabsf(fw->gamma_err) / VP_RAD_PER_DEGF;
    bool still = (uint32_t)(now - fw->t_gamma_moved) >= p->afc_hold_us;
    if (fw->state != VP_ST_LOCKED || !still || !(p->stiff_factor > 1.0f) || fw->stiff_off) {
        fw->stiff = 1.0f; /* armed again stiff_arm_us after the lock or the reference move */
        fw->stiff_t_arm = now;
        if (fw->state != VP_ST_LOCKED) {
            fw->stiff_e2 = 0.0f;
        }
        return;
    }
    if (!(fw->stiff > 1.0f)) {
        stiff_watch(fw, e, el);
        return;
    }
    /* the episode's clock runs from its start, held at stiff_hold_us while the error is high */
    uint32_t age = now - fw->stiff_t0;
    if ((p->stiff_max_us > 0u && age >= p->stiff_max_us) ||
        (age > 20000u && e > 2.0f * fmaxf(fw->stiff_e0, p->stiff_on_deg))) {
        fw->stiff = 1.0f; /* it rings (less margin than the model says) or it does not end */
        fw->stiff_off = true;
        return;
    }
    if (e > p->stiff_on_deg) {
        fw->stiff = p->stiff_factor;
        if (age > p->stiff_hold_us) {
            fw->stiff_t0 = now - p->stiff_hold_us;
        }
        return;
    }
    if (age >= p->stiff_hold_us) {
        float a = fminf(1.0f, el / ((float)p->stiff_tc_us * 1e-6f));
        fw->stiff = 1.0f + (fw->stiff - 1.0f) * (1.0f - a);
        if (fw->stiff < 1.02f) {
            fw->stiff = 1.0f;
        }
    }
}

void vp_fw_stiff_params(const vp_fw_params_t *p, float f, vp_fw_params_t *q)
{
    *q = *p;
    q->phase_kd *= f;
    q->phase_kp *= f * f;
    q->phase_ki *= f * f * f;
}

bool vp_fw_stiff_comp_stale(const vp_fw_t *fw, float omega, float f)
{
    return !(fabsf(omega - fw->stiff_g_omega) <= 0.02f * omega &&
             fabsf(f - fw->stiff_g_f) <= 0.02f * f);
}

void vp_fw_stiff_comp(vp_fw_t *fw, float omega)
{
    float f = fw->stiff;
    if (!vp_fw_stiff_comp_stale(fw, omega, f)) {
        return;
    }
    vp_fw_params_t q;
    vp_fw_stiff_params(&fw->p, f, &q);
    vp_fw_afc_t t;
    vp_fw_afc_update_comp(&t, &q, VP_FW_CH2, omega);
    for (int k = 0; k < VP_FW_NH; k++) {
        fw->stiff_g_re[k] = t.g_re[k];
        fw->stiff_g_im[k] = t.g_im[k];
    }
    fw->stiff_g_omega = omega;
    fw->stiff_g_f = f;
}
