/*
 * Event-triggered stiff phase loop (firmware/README.md, "Plant events"): a plant event while
 * LOCKED (a stiffness or mass step) moves the slave's load faster than the adaptation can
 * follow, and the phase loop (triple pole at 80 rad/s) passes the crank harmonics almost
 * unattenuated. When the gamma error jumps well above its own recent level, the triple pole is
 * moved out by stiff_factor (kd x f, kp x f^2, ki x f^3) until the adaptation, compensated for
 * that loop, has learnt the new load; then back over stiff_tc_us. The stiff loop has less
 * margin (encoder noise, drive lag and inertia against the model): where gamma error doubles
 * in it, or an episode lasts stiff_max_us, it stays off until the next START.
 *
 * A ring (a drive lighter or slower than the model: the stiff loop oscillates at ~125 Hz, near
 * its crossover) is caught before the doubling by its crossings: the error going from one side
 * of a band (stiff_on_deg / 2, at least 1.5 counts) to the other 3 times, each within
 * stiff_ring_us (5 ms) of the last; the event's own error crosses at the crank harmonics (30 Hz
 * and below). With stiff_rollback the AFC phasors go back to those of the episode's start: what
 * the adaptation learnt while the loop rang is no load, and the normal loop would have to
 * unlearn it (drives 25 % lighter: m1 + 20 % peaked at 0.34 deg after the switch-off).
 *
 * In an episode the slave's feedback goes through a lead that cancels the model's drive lag
 * (stiff_lead, fw_control.c): the stiff crossover (~540 rad/s) lies near 1 / lag, where the lag
 * alone takes ~28 deg of phase; with it a J 0.75 / lag 1.25 drive no longer rings.
 *
 * Caught early (stiff_trig_deg 0.03 deg with the place within the count, ENCF; on whole counts
 * alone stiff_trig_enc_deg 0.08 deg, 4 counts of the 4096-line encoder, as the count noise
 * allows; against the hold level stiff_on_deg 0.1 deg): the k2 step's 2nd harmonic builds up
 * within one period, and its first peak came at the trigger. A ring's back-off lasts until an
 * episode ends without one (stiff_refill): the next event gets the whole factor again.
 *
 * The quiet loop (vp_fw_soft_update, at the end): the other way, the triple pole moved in by
 * soft_factor while LOCKED with the error at the encoder's count noise.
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
    fw->stiff_rings = 0u;
    fw->stiff_g_omega = -1.0f;
    fw->stiff_side = 0;
    fw->stiff_fast = 0u;
    fw->stiff_fmax = fw->p.stiff_factor;
    fw->soft = 1.0f;
    fw->soft_t_off = fw->t_now;
}

/* the episode's start: the phasors kept for a rollback, the ring watch from this side */
static void stiff_begin(vp_fw_t *fw, float e)
{
    fw->stiff = vp_fw_stiff_fmax(fw);
    fw->stiff_t0 = fw->t_now;
    fw->stiff_e0 = e;
    fw->stiff_events++;
    for (int ch = 0; ch < 2; ch++) {
        for (int k = 0; k < VP_FW_NH; k++) {
            fw->stiff_c_re[ch][k] = fw->afc[ch].c_re[k];
            fw->stiff_c_im[ch][k] = fw->afc[ch].c_im[k];
        }
    }
    fw->stiff_side = fw->gamma_err > 0.0f ? 1 : -1;
    fw->stiff_t_x = fw->t_now;
    fw->stiff_fast = 0u;
}

/* 1 when this tick's crossing of the band completes a ring (see the head of the file) */
static bool stiff_rings(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    if (p->stiff_ring_us == 0u) {
        return false;
    }
    float band = fmaxf(0.5f * p->stiff_on_deg * VP_RAD_PER_DEGF, 1.5f * fw->rad_per_count);
    int8_t side = fw->gamma_err > band ? 1 : (fw->gamma_err < -band ? -1 : 0);
    if (side == 0 || side == fw->stiff_side) {
        return false;
    }
    bool fast = (uint32_t)(fw->t_now - fw->stiff_t_x) <= p->stiff_ring_us;
    fw->stiff_fast = fast ? (uint8_t)(fw->stiff_fast + 1u) : 0u;
    fw->stiff_side = side;
    fw->stiff_t_x = fw->t_now;
    return fw->stiff_fast >= 2u;
}

/* the episode ended: off until the next START, or after a ring (rang) on with a smaller factor
 * (stiff_backoff); after a ring the phasors of the episode's start back (stiff_rollback) */
static void stiff_give_up(vp_fw_t *fw, bool rang)
{
    const vp_fw_params_t *p = &fw->p;
    fw->stiff = 1.0f;
    fw->stiff_rings += rang ? 1u : 0u;
    fw->stiff_fmax = rang ? vp_fw_stiff_fmax(fw) * p->stiff_backoff : 0.0f;
    fw->stiff_off = !(fw->stiff_fmax >= 1.2f);
    if (!rang || p->stiff_rollback == 0u) {
        return;
    }
    for (int ch = 0; ch < 2; ch++) {
        for (int k = 0; k < VP_FW_NH; k++) {
            fw->afc[ch].c_re[k] = fw->stiff_c_re[ch][k];
            fw->afc[ch].c_im[k] = fw->stiff_c_im[ch][k];
        }
    }
}

/* outside an episode: the error's mean square over the last second, and the trigger */
static void stiff_watch(vp_fw_t *fw, float e, float el)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    bool armed = (uint32_t)(now - fw->stiff_t_arm) >= p->stiff_arm_us && fw->stiff_e2 > 0.0f;
    float trig = vp_fw_fine(fw) ? p->stiff_trig_deg : p->stiff_trig_enc_deg;
    float on = trig > 0.0f ? trig : p->stiff_on_deg;
    if (armed && e > on && e * e > p->stiff_ratio * p->stiff_ratio * fw->stiff_e2) {
        stiff_begin(fw, e);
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
    bool rang =
        stiff_rings(fw) || (age > 20000u && e > 2.0f * fmaxf(fw->stiff_e0, p->stiff_on_deg));
    if (rang || (p->stiff_max_us > 0u && age >= p->stiff_max_us)) {
        stiff_give_up(fw, rang); /* it rings (less margin than the model says) or does not end */
        return;
    }
    if (e > p->stiff_on_deg) {
        fw->stiff = vp_fw_stiff_fmax(fw);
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
            if (p->stiff_refill != 0u) {
                fw->stiff_fmax = p->stiff_factor; /* ended without a ring */
            }
        }
    }
}

void vp_fw_stiff_params(const vp_fw_params_t *p, float f, vp_fw_params_t *q)
{
    *q = *p;
    q->phase_kd *= f;
    q->phase_kp *= f * f;
    q->phase_ki *= f * f * f;
    q->phase_lead = p->stiff_lead;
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

/* Quiet loop: LOCKED with the measured gamma error at the encoder's count noise, the phase loop
 * mostly answers that noise (a count that comes and goes in a tick kicks the slave through the
 * rate term), and what it passes grows with its bandwidth: the triple pole is moved in by
 * soft_factor. Any sign of work (the reference moving, a stiff episode, the error RMS above
 * soft_deg) gives the normal loop back at once. */
void vp_fw_soft_update(vp_fw_t *fw, float el)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    if (fabsf(fw->gamma_err) > p->soft_off_deg * VP_RAD_PER_DEGF) {
        fw->soft_t_off = now;
    }
    bool still = (uint32_t)(now - fw->t_gamma_moved) >= p->afc_hold_us &&
                 (uint32_t)(now - fw->soft_t_off) >= p->stiff_arm_us;
    bool quiet = fw->state == VP_ST_LOCKED && still && !(fw->stiff > 1.0f) &&
                 fw->afc_e2 <= p->soft_deg * p->soft_deg;
    if (!(p->soft_factor < 1.0f) || !quiet) {
        fw->soft = 1.0f;
        return;
    }
    float a = fminf(1.0f, el / ((float)p->soft_tc_us * 1e-6f));
    fw->soft += (p->soft_factor - fw->soft) * a;
}
