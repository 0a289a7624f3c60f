/* Adaptive harmonic feedforward (AFC), per channel, harmonics k = 1..afc_nh of the channel's own
 * crank angle: ff = sum Re(C_k e^{jk phi}), C_k <- C_k + mu 2 u_fb e^{-jk phi} / T(e^{jk w dt}).
 * T is the loop's complementary sensitivity from the loop model (fw_model.c).
 *
 * Why: the loop sees an input disturbance w = ff - load (+ aw) and answers u_fb = -T w, so
 * -u_fb / T is w harmonic by harmonic, and C moves to cancel the load's. Where the torque
 * applied is not the one wanted (gamma priority: aw = applied - wanted, fw_share.c) that part
 * of w is known exactly, at the plant input: it is taken out as it is, without 1/T
 * (vp_fw_afc_backcalc), so that the channel learns its load and not the torque it was not
 * given. mu = afc_mu, times afc_mu_boost until LOCKED (decaying after), times the quiet factor
 * while LOCKED (afc_quiet, below).
 *
 * The compensation 1/T(e^{jk w dt}) follows the speed: rebuilt when |w| moved by 2 %. With
 * afc_comp_spread (default) one channel at a time over 5 ticks, the loop's polynomials first,
 * then a harmonic a tick, the old values in use until the new ones are complete: ~3 500 M4
 * instructions per channel in one tick are the largest single item of the budget. The stiff
 * loop's compensation of the slave (fw_stiff.c) is built the same way: for stiff_factor ahead of
 * an episode (while LOCKED), and for the decaying factor during one, before the channels'. */
#include "fw_int.h"

#include <string.h>

/* cos(k phi), sin(k phi) for k = 1..VP_FW_NH by the angle-sum recurrence */
static void harmonics(float ph, float *ck, float *sk)
{
    ck[0] = cosf(ph);
    sk[0] = sinf(ph);
    for (int k = 1; k < VP_FW_NH; k++) {
        ck[k] = ck[k - 1] * ck[0] - sk[k - 1] * sk[0];
        sk[k] = sk[k - 1] * ck[0] + ck[k - 1] * sk[0];
    }
}

/* each |C_k| held within afc_max */
static void afc_clamp(vp_fw_afc_t *a, uint32_t k, float lim)
{
    float m2 = a->c_re[k] * a->c_re[k] + a->c_im[k] * a->c_im[k];
    if (m2 > lim * lim) {
        float s = lim / sqrtf(m2);
        a->c_re[k] *= s;
        a->c_im[k] *= s;
    }
}

/* C += mu U / T with U = 2 u_fb e^{-jk phi}; g = 1/T */
static void afc_adapt(vp_fw_afc_t *a, const vp_fw_params_t *p, float mu, float u, const float *ck,
                      const float *sk, const float *g_re, const float *g_im)
{
    float mu2 = 2.0f * mu * u;
    for (uint32_t k = 0; k < p->afc_nh; k++) {
        float ure = mu2 * ck[k], uim = -mu2 * sk[k];
        a->c_re[k] += ure * g_re[k] - uim * g_im[k];
        a->c_im[k] += ure * g_im[k] + uim * g_re[k];
        afc_clamp(a, k, p->afc_max);
    }
}

/* sum Re(C_k e^{jk phi}) */
static float afc_ff(const vp_fw_afc_t *a, uint32_t nh, const float *ck, const float *sk)
{
    float ff = 0.0f;
    for (uint32_t k = 0; k < nh; k++) {
        ff += a->c_re[k] * ck[k] - a->c_im[k] * sk[k];
    }
    return ff;
}

/* Quiet: LOCKED with the gamma error at the encoder's count noise, the adaptation mostly learns
 * that noise (u_fb through 1/T into the phasors, a random walk of the feedforward that the loop
 * answers): its gain times max(afc_quiet, RMS / afc_quiet_deg) up to 1, so the whole gain
 * returns as the error grows (a plant event, a load the feedforward has not yet learnt) and in
 * a stiff episode. The RMS of the measured error over afc_quiet_tc_us, starting at
 * afc_quiet_deg at the lock. The default 0.02 deg is a count of the 4096-line encoder: the
 * measured RMS of the nominal plant is 0.006 deg, a coarser encoder's count noise alone (1024
 * lines: 0.09 deg a count) keeps the whole gain. */
static void quiet_track(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    if (fw->state != VP_ST_LOCKED) {
        fw->afc_e2 = p->afc_quiet_deg * p->afc_quiet_deg;
        return;
    }
    float e = fw->gamma_err / VP_RAD_PER_DEGF;
    float a = fminf(1.0f, (float)fw->n_elapsed * fw->dt / ((float)p->afc_quiet_tc_us * 1e-6f));
    fw->afc_e2 += (e * e - fw->afc_e2) * a;
}

static float quiet_factor(const vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    if (!(p->afc_quiet < 1.0f) || fw->state != VP_ST_LOCKED || fw->stiff > 1.0f) {
        return 1.0f;
    }
    return vp_fw_clampf(sqrtf(fw->afc_e2) / p->afc_quiet_deg, p->afc_quiet, 1.0f);
}

static float afc_mu(const vp_fw_t *fw)
{
    float mu = fw->p.afc_mu * (1.0f + (fw->p.afc_mu_boost - 1.0f) * fw->mu_boost);
    return fw->p.afc_quiet < 1.0f ? mu * quiet_factor(fw) : mu;
}

/* 1/T, its gain bounded where the loop barely passes the harmonic */
static vp_cpx_t comp_gain(vp_cpx_t T)
{
    vp_cpx_t one = {1.0f, 0.0f};
    vp_cpx_t g = vp_cpx_div(one, T);
    float m = sqrtf(g.re * g.re + g.im * g.im);
    if (m > 10.0f) {
        g.re *= 10.0f / m;
        g.im *= 10.0f / m;
    }
    return g;
}

static bool comp_stale(const vp_fw_afc_t *a, float wabs)
{
    return fabsf(wabs - a->g_omega) > 0.02f * wabs;
}

/* a rebuild of the stiff loop's compensation begun, when one is due (fw_stiff.c): during an
 * episode for its present factor, before one (LOCKED, the stiff loop armed) for the factor an
 * episode begins with, so that it is there from the episode's first tick; 1 begun */
static int comp_job_stiff(vp_fw_t *fw, float wabs)
{
    const vp_fw_params_t *p = &fw->p;
    float f = fw->stiff;
    if (!(f > 1.0f)) {
        bool armed = fw->state == VP_ST_LOCKED && p->stiff_factor > 1.0f && !fw->stiff_off;
        f = armed ? vp_fw_stiff_fmax(fw) : 0.0f;
    }
    if (!(f > 1.0f) || !vp_fw_stiff_comp_stale(fw, wabs, f)) {
        return 0;
    }
    vp_fw_comp_job_t *j = &fw->comp;
    vp_fw_params_t q;
    vp_fw_stiff_params(p, f, &q);
    j->busy = 1;
    j->ch = VP_FW_COMP_STIFF;
    j->k = 0;
    j->omega = wabs;
    j->f = f;
    vp_fw_loop_polys(&q, VP_FW_CH2, j->q);
    return 1;
}

/* the completed rebuild in place of the old compensation */
static void comp_job_install(vp_fw_t *fw, const vp_fw_comp_job_t *j)
{
    if (j->ch == VP_FW_COMP_STIFF) {
        memcpy(fw->stiff_g_re, j->g_re, sizeof fw->stiff_g_re);
        memcpy(fw->stiff_g_im, j->g_im, sizeof fw->stiff_g_im);
        fw->stiff_g_omega = j->omega;
        fw->stiff_g_f = j->f;
        return;
    }
    vp_fw_afc_t *a = &fw->afc[j->ch];
    memcpy(a->g_re, j->g_re, sizeof a->g_re);
    memcpy(a->g_im, j->g_im, sizeof a->g_im);
    a->g_omega = j->omega;
}

/* one tick of the spread rebuild: start one where due (the stiff loop's during an episode,
 * then the master's, then the slave's), or advance the one under way by a harmonic, installing
 * it when complete */
static void comp_job_step(vp_fw_t *fw, float wabs)
{
    vp_fw_comp_job_t *j = &fw->comp;
    if (!j->busy) {
        if (comp_job_stiff(fw, wabs)) {
            return;
        }
        const int order[2] = {VP_FW_CH3, VP_FW_CH2};
        for (int i = 0; i < 2; i++) {
            if (comp_stale(&fw->afc[order[i]], wabs)) {
                j->busy = 1;
                j->ch = (uint8_t)order[i];
                j->k = 0;
                j->omega = wabs;
                vp_fw_loop_polys(&fw->p, order[i], j->q);
                return;
            }
        }
        return;
    }
    vp_cpx_t g = comp_gain(vp_fw_loop_T_polys(&fw->p, j->q, (float)(j->k + 1) * j->omega));
    j->g_re[j->k] = g.re;
    j->g_im[j->k] = g.im;
    if (++j->k == VP_FW_NH) {
        comp_job_install(fw, j);
        j->busy = 0;
    }
}

void vp_fw_afc_run(vp_fw_t *fw, bool adapt, vp_fw_harm_t *h)
{
    const vp_fw_params_t *p = &fw->p;
    float wabs = fabsf(fw->omega[VP_FW_CH3]);
    float mu = afc_mu(fw);
    const bool spread = p->afc_comp_spread != 0u;
    quiet_track(fw);
    if (adapt && spread) {
        comp_job_step(fw, wabs);
    }
    for (int ch = 0; ch < 2; ch++) {
        float *ck = h->c[ch], *sk = h->s[ch];
        harmonics(vp_fw_phase(fw, ch), ck, sk);
        vp_fw_afc_t *a = &fw->afc[ch];
        if (adapt && !spread && comp_stale(a, wabs)) {
            vp_fw_afc_update_comp(a, p, ch, wabs); /* the speed moved by 2 % */
        }
        if (adapt && ch == VP_FW_CH2 && fw->stiff > 1.0f && !spread) {
            vp_fw_stiff_comp(fw, wabs); /* the loop is the stiff one (fw_stiff.c) */
            afc_adapt(a, p, mu, fw->u_fb[ch], ck, sk, fw->stiff_g_re, fw->stiff_g_im);
        } else if (adapt && ch == VP_FW_CH2 && fw->stiff > 1.0f && fw->stiff_g_omega > 0.0f) {
            /* spread: the stiff compensation prepared before the episode, or the last complete
             * one while a rebuild for the decaying factor is under way */
            afc_adapt(a, p, mu, fw->u_fb[ch], ck, sk, fw->stiff_g_re, fw->stiff_g_im);
        } else if (adapt) {
            afc_adapt(a, p, mu, fw->u_fb[ch], ck, sk, a->g_re, a->g_im);
        }
        fw->u_ff[ch] = afc_ff(a, p->afc_nh, ck, sk);
    }
    /* the master's phasors low-passed: what the slave takes of the master's feedforward */
    vp_fw_afc_t *m = &fw->afc[VP_FW_CH3];
    float al =
        p->afc_slow_tc_us == 0u ? 1.0f : fminf(1.0f, fw->dt / ((float)p->afc_slow_tc_us * 1e-6f));
    float ffs = 0.0f;
    for (uint32_t k = 0; k < p->afc_nh; k++) {
        m->s_re[k] += (m->c_re[k] - m->s_re[k]) * al;
        m->s_im[k] += (m->c_im[k] - m->s_im[k]) * al;
        ffs += m->s_re[k] * h->c[VP_FW_CH3][k] - m->s_im[k] * h->s[VP_FW_CH3][k];
    }
    fw->ff3_slow = ffs;
}

void vp_fw_afc_backcalc(vp_fw_t *fw, const vp_fw_harm_t *h, const float aw[2])
{
    const vp_fw_params_t *p = &fw->p;
    float mu = afc_mu(fw);
    for (int ch = 0; ch < 2; ch++) {
        vp_fw_afc_t *a = &fw->afc[ch];
        float mu2 = 2.0f * mu * aw[ch];
        for (uint32_t k = 0; k < p->afc_nh; k++) {
            a->c_re[k] += mu2 * h->c[ch][k];
            a->c_im[k] -= mu2 * h->s[ch][k];
            afc_clamp(a, k, p->afc_max);
        }
    }
}

void vp_fw_afc_update_comp(vp_fw_afc_t *a, const vp_fw_params_t *p, int ch, float omega)
{
    vp_cpx_t T[VP_FW_NH];
    vp_fw_loop_T_harmonics(p, ch, omega, VP_FW_NH, T);
    for (int k = 0; k < VP_FW_NH; k++) {
        vp_cpx_t g = comp_gain(T[k]);
        a->g_re[k] = g.re;
        a->g_im[k] = g.im;
    }
    a->g_omega = omega;
}
