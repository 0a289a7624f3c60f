/* Adaptive harmonic feedforward (AFC), per channel, harmonics k = 1..afc_nh of the channel's own
 * crank angle: ff = sum Re(C_k e^{jk phi}), C_k <- C_k + mu 2 u_fb e^{-jk phi} / T(e^{jk w dt}).
 * T is the loop's complementary sensitivity from the loop model (fw_model.c). */
#include "fw_int.h"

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

/* C += mu U / T with U = 2 u_fb e^{-jk phi}, each |C_k| held within afc_max */
static void afc_adapt(vp_fw_afc_t *a, const vp_fw_params_t *p, float u_fb, const float *ck,
                      const float *sk)
{
    float mu2 = 2.0f * p->afc_mu * u_fb;
    for (uint32_t k = 0; k < p->afc_nh; k++) {
        float ure = mu2 * ck[k], uim = -mu2 * sk[k];
        a->c_re[k] += ure * a->g_re[k] - uim * a->g_im[k];
        a->c_im[k] += ure * a->g_im[k] + uim * a->g_re[k];
        float m2 = a->c_re[k] * a->c_re[k] + a->c_im[k] * a->c_im[k];
        float lim = p->afc_max;
        if (m2 > lim * lim) {
            float s = lim / sqrtf(m2);
            a->c_re[k] *= s;
            a->c_im[k] *= s;
        }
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

void vp_fw_afc_run(vp_fw_t *fw, bool adapt)
{
    const vp_fw_params_t *p = &fw->p;
    float wabs = fabsf(fw->omega[VP_FW_CH3]);
    for (int ch = 0; ch < 2; ch++) {
        float ck[VP_FW_NH], sk[VP_FW_NH];
        harmonics(vp_fw_phase(fw, ch), ck, sk);
        vp_fw_afc_t *a = &fw->afc[ch];
        if (adapt && fabsf(wabs - a->g_omega) > 0.02f * wabs) {
            vp_fw_afc_update_comp(a, p, ch, wabs); /* the speed moved by 2 % */
        }
        if (adapt) {
            afc_adapt(a, p, fw->u_fb[ch], ck, sk);
        }
        fw->u_ff[ch] = afc_ff(a, p->afc_nh, ck, sk);
    }
}

void vp_fw_afc_update_comp(vp_fw_afc_t *a, const vp_fw_params_t *p, int ch, float omega)
{
    vp_cpx_t T[VP_FW_NH];
    vp_fw_loop_T_harmonics(p, ch, omega, VP_FW_NH, T);
    for (int k = 0; k < VP_FW_NH; k++) {
        vp_cpx_t one = {1.0f, 0.0f};
        vp_cpx_t g = vp_cpx_div(one, T[k]);
        /* bound the gain where the loop barely passes the harmonic */
        float m = sqrtf(g.re * g.re + g.im * g.im);
        if (m > 10.0f) {
            g.re *= 10.0f / m;
            g.im *= 10.0f / m;
        }
        a->g_re[k] = g.re;
        a->g_im[k] = g.im;
    }
    a->g_omega = omega;
}
