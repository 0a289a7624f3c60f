/* Estimation: counter unwrapping and the tracking PLL per channel, and the tick's sample into
 * both (lost ticks bridged by prediction). */
#include "fw_int.h"

#include <string.h>

void vp_fw_est_reset(vp_fw_est_t *e)
{
    memset(e, 0, sizeof *e);
}

static void est_seed(vp_fw_est_t *e, uint32_t raw)
{
    e->last_raw = raw;
    e->pos = (int64_t)raw;
    e->est_int = e->pos;
    e->est_frac = 0.0f;
    e->vel = 0.0f;
    e->valid = true;
}

void vp_fw_est_predict(vp_fw_est_t *e, float dt)
{
    if (!e->valid) {
        return;
    }
    float frac = e->est_frac + dt * e->vel;
    float whole = floorf(frac);
    e->est_int += (int64_t)(int32_t)whole;
    e->est_frac = frac - whole;
}

int vp_fw_est_update(vp_fw_est_t *e, uint32_t raw, uint32_t count_bits, float kp, float ki,
                     float dt, uint32_t max_step)
{
    if (!e->valid) {
        est_seed(e, raw);
        return 0;
    }
    int64_t d;
    if (count_bits >= 32u) {
        d = (int64_t)(int32_t)(raw - e->last_raw);
    } else {
        uint32_t mask = (1u << count_bits) - 1u;
        uint32_t u = (raw - e->last_raw) & mask;
        d = (int64_t)u;
        if (u & (1u << (count_bits - 1u))) {
            d -= (int64_t)1 << count_bits;
        }
    }
    if (max_step > 0u && (d > (int64_t)max_step || d < -(int64_t)max_step)) {
        est_seed(e, raw);
        return 1;
    }
    e->last_raw = raw;
    e->pos += d;
    /* PLL (ODrive style): predict, then correct with the integer-exact innovation */
    float frac = e->est_frac + dt * e->vel;
    float err = (float)(e->pos - e->est_int) - frac;
    frac += dt * kp * err;
    e->vel += dt * ki * err;
    float whole = floorf(frac);
    e->est_int += (int64_t)(int32_t)whole; /* |whole| is a few hundred counts per tick */
    e->est_frac = frac - whole;
    return 0;
}

int vp_fw_pll_check(float bw, float dt)
{
    if (!isfinite(bw) || !isfinite(dt) || bw <= 0.0f || dt <= 0.0f) {
        return -1;
    }
    float kp = 2.0f * bw;
    /* ODrive rule: the proportional correction must not overshoot within one tick */
    return (kp * dt < 1.0f) ? 0 : -1;
}

/* ticks since the previous sample: a lost or late sample is bridged by PLL prediction, so the
 * next one is not read as a speed spike. The samples' SYNC counters give the gap modulo 16; the
 * controller's time between the steps that took them picks the multiple of 16. On the plant's
 * SYNC the two agree; on the controller's own timer a step may take several ticks' frames at
 * once (a late plant, a burst), and only the counters say how many ticks lie between. */
static uint32_t ticks_elapsed(vp_fw_t *fw)
{
    uint32_t n = 1u;
    if (fw->est[0].valid && fw->est[1].valid && fw->p.io_period_us > 0u) {
        uint32_t n_time =
            ((uint32_t)(fw->t_now - fw->t_enc) + fw->p.io_period_us / 2u) / fw->p.io_period_us;
        uint32_t gap = (uint32_t)(fw->enc.counter - fw->enc_counter_prev) & 0x0Fu;
        if (gap == 0u) {
            gap = 16u;
        }
        n = gap;
        if (n_time > gap) {
            n += 16u * ((n_time - gap + 8u) / 16u);
        }
        if (n > 64u) { /* far too long: start again (supervision faults long before) */
            vp_fw_est_reset(&fw->est[0]);
            vp_fw_est_reset(&fw->est[1]);
            n = 1u;
        }
    }
    return n;
}

/* each crank's place within its count: ENCF's sixteenth (its middle), or the count's middle
 * (ENC, or enc_interp 0: gamma and the loop errors are then those of the counts alone) */
static void est_place(vp_fw_t *fw)
{
    const uint32_t fb = fw->enc_frac_bits;
    const bool fine = vp_fw_fine(fw);
    for (int ch = 0; ch < 2; ch++) {
        uint32_t part = fw->enc.count[ch] & ((1u << fb) - 1u);
        uint32_t q = fine ? ((part << (16u - fb)) | (0x8000u >> fb)) : 0x8000u;
        fw->pos_frac[ch] = (uint16_t)q;
    }
    fw->enc_fine_ticks += fine ? 1u : 0u;
}

/* the counter span of the received field: count_bits for ENC; for ENCF the whole counts of the
 * 24-bit field (20), or fewer when count_bits says the counter itself is narrower */
static uint32_t enc_span_bits(uint32_t count_bits, uint32_t fb)
{
    if (fb == 0u) {
        return count_bits;
    }
    const uint32_t whole = VP_ENC_COUNT_BITS - fb;
    return count_bits < whole ? count_bits : whole;
}

int vp_fw_est_tick(vp_fw_t *fw)
{
    uint32_t n = ticks_elapsed(fw);
    fw->enc_counter_prev = fw->enc.counter;
    fw->enc_lost += n - 1u;
    fw->n_elapsed = n;
    fw->t_enc = fw->t_now;
    /* ENCF: the whole counts are the 24-bit field's upper 20 bits. A change of the input's kind
     * (ENC <-> ENCF) changes the counter's span: that one step is unwrapped over the narrower
     * of the two (both are the same counter modulo 2^20), so the position goes on */
    const uint32_t fb = fw->enc.frac_bits;
    uint32_t bits = enc_span_bits(fw->p.count_bits, fb);
    if (fb != fw->enc_frac_bits) {
        uint32_t was = enc_span_bits(fw->p.count_bits, fw->enc_frac_bits);
        bits = was < bits ? was : bits;
        fw->enc_frac_bits = (uint8_t)fb;
        fw->enc_kind_changes += (fw->est[0].valid || fw->est[1].valid) ? 1u : 0u;
    }
    int jump = 0;
    for (int ch = 0; ch < 2; ch++) {
        for (uint32_t k = 1u; k < n; k++) {
            vp_fw_est_predict(&fw->est[ch], fw->dt);
        }
        if (vp_fw_est_update(&fw->est[ch], fw->enc.count[ch] >> fb, bits, fw->pll_kp, fw->pll_ki,
                             fw->dt, fw->enc_max_step * n)) {
            fw->enc_jumps++;
            jump = 1;
        }
        fw->omega[ch] = fw->est[ch].vel * fw->rad_per_count;
    }
    est_place(fw);
    /* the master speed averaged (first order) for the lock criterion: with gamma priority the
     * speed ripples where a drive saturates, and the criterion asks for the mean */
    uint32_t tc = fw->p.lock_omega_tc_us;
    if (tc == 0u) {
        fw->omega_avg = fw->omega[VP_FW_CH3];
    } else {
        float a = fminf(1.0f, (float)(n * fw->p.io_period_us) / (float)tc);
        fw->omega_avg += (fw->omega[VP_FW_CH3] - fw->omega_avg) * a;
    }
    return jump;
}
