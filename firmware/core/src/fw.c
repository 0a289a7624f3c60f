/* Firmware core: initialisation and the step (receive -> tick -> supervision -> transmit). The
 * services live in their own files; fw_int.h lists them. */
#include "fw_int.h"

#include <string.h>

float vp_fw_gamma_deg(const vp_fw_t *fw)
{
    return ((float)fw->gamma_q16 / VP_FW_Q16) * 360.0f / (float)fw->p.counts_per_rev;
}

float vp_fw_gamma_err_deg(const vp_fw_t *fw)
{
    return fw->gamma_err / VP_RAD_PER_DEGF;
}

float vp_fw_gamma_ref_deg(const vp_fw_t *fw)
{
    return (float)fw->gamma_ref_q16 / VP_FW_Q16 * 360.0f / (float)fw->p.counts_per_rev;
}

void vp_fw_apply_params(vp_fw_t *fw, const vp_fw_params_t *np)
{
    bool geom = np->counts_per_rev != fw->p.counts_per_rev;
    fw->p = *np;
    fw->dt = (float)np->io_period_us * 1e-6f;
    fw->pll_kp = 2.0f * np->pll_bw;
    fw->pll_ki = 0.25f * fw->pll_kp * fw->pll_kp;
    fw->rad_per_count = VP_FW_TWO_PI / (float)np->counts_per_rev;
    /* the largest plausible encoder step per tick: twice the overspeed limit, plus margin */
    fw->enc_max_step = (uint32_t)(2.0f * np->overspeed * fw->dt / fw->rad_per_count) + 16u;
    fw->gamma_tgt_q16 = vp_fw_gamma_deg_to_q16(fw, np->gamma_ref_deg);
    if (geom) {
        fw->gamma_ref_q16 = vp_fw_wrap_i64(fw->gamma_ref_q16, vp_fw_cpr_q16(fw));
        /* the measured gamma in the new counts, so that STATUS stays within (-180, 180] until
         * the next ENC */
        vp_fw_est_gamma(fw);
    }
    for (int ch = 0; ch < 2; ch++) { /* the commanded torque within a lowered limit */
        fw->tau[ch] = vp_fw_clampf(fw->tau[ch], -np->tau_max, np->tau_max);
    }
    if (vp_fw_running(fw) && fw->state != VP_ST_STOPPING) {
        fw->omega_target = np->omega_ref;
    }
    for (int ch = 0; ch < 2; ch++) {
        fw->afc[ch].g_omega = -1.0f; /* recompute the compensation */
        fw->stiff_g_omega = -1.0f;
    }
    fw->comp.busy = 0; /* a rebuild under way used the old parameters */
}

int vp_fw_init(vp_fw_t *fw, const vp_fw_params_t *p)
{
    if (vp_fw_params_check(p, NULL) != 0) {
        return -1;
    }
    memset(fw, 0, sizeof *fw);
    fw->p.counts_per_rev = p->counts_per_rev;
    vp_fw_apply_params(fw, p);
    fw->state = VP_ST_BOOT;
    fw->mode = VP_MODE_PHASE;
    fw->zeta_ref_deg = 45.0f;
    fw->stiff = 1.0f;
    vp_fw_set_boot_token(fw, 0u);
    vp_seq_reset(&fw->seq_sync);
    vp_seq_reset(&fw->seq_enc);
    vp_seq_reset(&fw->seq_acc);
    vp_seq_reset(&fw->seq_cmd);
    for (int ch = 0; ch < 2; ch++) {
        vp_fw_est_reset(&fw->est[ch]);
        fw->pos_frac[ch] = 0x8000u;
    }
    return 0;
}

/* the tick opened by an accepted SYNC: sample, control, orbit, supervision */
static void tick(vp_fw_t *fw)
{
    fw->ticks++;
    if (fw->enc_fresh) {
        /* a jump is not crank motion: with the drives on it is an encoder fault, otherwise the
         * estimators have simply been re-seeded on the new counts */
        if (vp_fw_est_tick(fw) && fw->enabled) {
            vp_fw_enter_fault(fw, VP_FLT_ENCODER);
        }
        vp_fw_est_gamma(fw);
        if (fw->state == VP_ST_BOOT) {
            vp_fw_set_state(fw, VP_ST_IDLE);
        }
        if (fw->acc_fresh) {
            fw->t_acc = fw->t_now;
            vp_fw_orbit_sample(fw);
        }
        if (vp_fw_running(fw)) {
            vp_fw_control(fw);
        }
        vp_fw_orbit_loop(fw);
    } else if (fw->acc_fresh) {
        fw->t_acc = fw->t_now;
    }
    vp_fw_supervise_tick(fw);
}

size_t vp_fw_step(vp_fw_t *fw, uint32_t now_us, const vp_can_frame_t *rx, size_t nrx,
                  vp_can_frame_t *tx, size_t cap)
{
    vp_fw_txq_t q = {tx, cap, 0u, 0u};
    fw->t_now = now_us;
    /* one slot is kept for TORQUE as soon as a SYNC is among the frames */
    for (size_t i = 0; i < nrx; i++) {
        if (rx[i].id == VP_ID_SYNC) {
            q.reserve = 1u;
        }
    }
    if (!fw->booted) {
        vp_fw_tx_boot(fw, &q);
        vp_fw_reset_supervision_clocks(fw);
    }
    for (size_t i = 0; i < nrx; i++) {
        vp_fw_rx_frame(fw, &rx[i], &q);
    }
    if (fw->sync_pending) {
        tick(fw);
    }
    vp_fw_supervise_step(fw);
    vp_fw_tx_periodic(fw, &q);
    if (fw->sync_pending) {
        vp_fw_tx_torque(fw, &q);
    }
    return q.n;
}
