/*
 * Internals of the firmware core shared between its service files (not installed):
 * integer phase helpers, the tx queue, the parameter table and the calls between services.
 *
 *   fw.c          init, vp_fw_step: receive -> tick -> supervision -> transmit
 *   fw_rx.c       receive and validation (frame checks, E2E, counters, CMD)
 *   fw_sm.c       state machine and supervision (faults, EMCY codes, timeouts)
 *   fw_params.c   the parameter table (fw_params.def): defaults, range and consistency checks
 *   fw_od.c       object dictionary (parameters + diagnostics, fw_diag.def) and SDO server
 *   fw_od_info.c  the table with units and help for tools (vp_fw_obj_info)
 *   fw_est.c      counter unwrapping, tracking PLL, the tick's estimator update
 *   fw_control.c  references (speed ramp, gamma profile), loop errors, slip guard, the loops
 *   fw_pid.h      the one PID step unit of the loops
 *   fw_share.c    torque saturation: gamma priority between the drives, the lack diagnostics
 *   fw_afc.c      adaptive harmonic feedforward
 *   fw_model.c    sampled-data loop model: stability check, complementary sensitivity
 *   fw_orbit.c    orbit estimate (lock-in) and orbit loop (gamma from the measured orbit)
 *   fw_tx.c       transmit framing (heartbeat, EMCY, ACK, STATUS, ORBIT, LOOP, TORQUE)
 */
#ifndef VP_FW_INT_H
#define VP_FW_INT_H

#include "vp/fw.h"
#include "vp/vpmath.h"

#include <math.h>

#define VP_FW_TWO_PI (2.0f * VP_PIF)
#define VP_FW_Q16 65536.0f

typedef struct {
    float re, im;
} vp_cpx_t;

static inline vp_cpx_t vp_cpx_mul(vp_cpx_t a, vp_cpx_t b)
{
    vp_cpx_t r = {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
    return r;
}

static inline vp_cpx_t vp_cpx_div(vp_cpx_t a, vp_cpx_t b)
{
    float d = b.re * b.re + b.im * b.im;
    vp_cpx_t r = {(a.re * b.re + a.im * b.im) / d, (a.im * b.re - a.re * b.im) / d};
    return r;
}

/* ---- integer phase helpers -------------------------------------------------------------- */

static inline int64_t vp_fw_mod_i64(int64_t x, int64_t m)
{
    int64_t r = x % m;
    return (r < 0) ? r + m : r;
}

/* wrap to (-m/2, m/2] */
static inline int64_t vp_fw_wrap_i64(int64_t x, int64_t m)
{
    int64_t r = vp_fw_mod_i64(x, m);
    return (r > m / 2) ? r - m : r;
}

static inline int64_t vp_fw_floordiv_i64(int64_t x, int64_t m)
{
    int64_t q = x / m;
    return (x % m != 0 && x < 0) ? q - 1 : q;
}

/* counts (float, |c| < 2^31) to Q16 counts, rounded to the nearest 1/65536 count; goes through
 * int32 so that no float -> int64 (soft double on the M4) conversion is needed */
static inline int64_t vp_fw_q16_of_counts(float c)
{
    float w = floorf(c);
    int32_t fi = (int32_t)((c - w) * VP_FW_Q16 + 0.5f);
    return (int64_t)(int32_t)w * 65536 + fi;
}

static inline float vp_fw_clampf(float x, float lo, float hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* the lead (z - a) / ((1 - a) z), a = exp(-dt / (lead model_lag)), on u (u_prev: the previous
 * tick's u): the model's drive lag pole cancelled; lead 0 or no lag: u */
static inline float vp_fw_lead_a(const vp_fw_params_t *p, float lead)
{
    float T = lead * p->model_lag;
    return T > 0.0f ? expf(-(float)p->io_period_us * 1e-6f / T) : 0.0f;
}

static inline float vp_fw_lead(const vp_fw_params_t *p, float lead, float u, float u_prev)
{
    float a = vp_fw_lead_a(p, lead);
    return a > 0.0f ? (u - a * u_prev) / (1.0f - a) : u;
}

static inline int64_t vp_fw_cpr_q16(const vp_fw_t *fw)
{
    return (int64_t)fw->p.counts_per_rev * 65536;
}

/* unwrapped position of channel ch relative to its crank zero, counts */
static inline int64_t vp_fw_pos(const vp_fw_t *fw, int ch)
{
    return fw->est[ch].pos - (int64_t)fw->p.enc_offset[ch];
}

/* the same with the crank's place within its count (ENCF), 1/65536 count */
static inline int64_t vp_fw_pos_q16(const vp_fw_t *fw, int ch)
{
    return vp_fw_pos(fw, ch) * 65536 + (int64_t)fw->pos_frac[ch];
}

/* the positions are known within their counts (ENCF, enc_interp) */
static inline bool vp_fw_fine(const vp_fw_t *fw)
{
    return fw->enc_frac_bits > 0u && fw->p.enc_interp != 0u;
}

/* crank angle of channel ch in [0, 2 pi) */
static inline float vp_fw_phase(const vp_fw_t *fw, int ch)
{
    return (float)vp_fw_mod_i64(vp_fw_pos(fw, ch), (int64_t)fw->p.counts_per_rev) *
           fw->rad_per_count;
}

/* the drives run: SPINUP, LOCKED or STOPPING */
static inline bool vp_fw_running(const vp_fw_t *fw)
{
    return fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED || fw->state == VP_ST_STOPPING;
}

/* ---- fw.c ---------------------------------------------------------------------------------- */
void vp_fw_apply_params(vp_fw_t *fw, const vp_fw_params_t *np);

/* the last torque lack episode: from its first to its last tick lacking, s (0: none yet) */
static inline float vp_fw_tlim_duration_s(const vp_fw_t *fw)
{
    return fw->tlim.ticks == 0u ? 0.0f : (float)(fw->tlim.t_last - fw->tlim.t_first) * 1e-6f;
}

/* ---- fw_tx.c: the step's tx queue; one slot is kept for TORQUE once a SYNC came --------- */
typedef struct {
    vp_can_frame_t *tx;
    size_t cap, n, reserve;
} vp_fw_txq_t;

void vp_fw_tx_push(vp_fw_t *fw, vp_fw_txq_t *q, const vp_can_frame_t *f);
void vp_fw_tx_boot(vp_fw_t *fw, vp_fw_txq_t *q);     /* boot-up heartbeat, first step only */
void vp_fw_tx_periodic(vp_fw_t *fw, vp_fw_txq_t *q); /* EMCY on fault entry, HB, STATUS, ... */
void vp_fw_tx_torque(vp_fw_t *fw, vp_fw_txq_t *q);   /* the SYNC's answer, last */
void vp_fw_tx_ack(vp_fw_t *fw, vp_fw_txq_t *q, const vp_cmd_t *c, uint8_t result);

/* ---- fw_fresh.c: freshness of commands, duplicate node ------------------------------------ */
bool vp_fw_own_id(uint32_t id);
void vp_fw_rx_own(vp_fw_t *fw, const vp_can_frame_t *f);   /* our id from another sender */
void vp_fw_rx_fresh(vp_fw_t *fw, const vp_can_frame_t *f); /* the plant's FRESH */
/* a CMD through the freshness check: VP_OK or VP_E_RANGE when authentic (counter used),
 * VP_E_AUTH when not (*plain: intact under the old protocol, m filled), else the decode error */
vp_rc_t vp_fw_cmd_open(vp_fw_t *fw, const vp_can_frame_t *f, vp_cmd_t *m, bool *plain);
/* an SDO request through the freshness check: 0 go on (a download authentic: counter used,
 * m->sub 0), -1 refused */
int vp_fw_sdo_open(vp_fw_t *fw, vp_sdo_t *m);
void vp_fw_encode_torque(const vp_fw_t *fw, const vp_torque_t *t, vp_can_frame_t *f);
void vp_fw_tx_fresh(vp_fw_t *fw, vp_fw_txq_t *q, bool boot);

/* ---- fw_rx.c ------------------------------------------------------------------------------ */
void vp_fw_rx_frame(vp_fw_t *fw, const vp_can_frame_t *f, vp_fw_txq_t *q);

/* ---- fw_sm.c ------------------------------------------------------------------------------ */
void vp_fw_enter_fault(vp_fw_t *fw, uint8_t code);
void vp_fw_set_state(vp_fw_t *fw, uint8_t st);
void vp_fw_reset_supervision_clocks(vp_fw_t *fw);
void vp_fw_supervise_tick(vp_fw_t *fw); /* after a tick's sample: timeouts, lock, transitions */
void vp_fw_supervise_step(vp_fw_t *fw); /* every step: SYNC, heartbeat, E2E rate */
uint16_t vp_fw_emcy_code(uint8_t fault);
/* what a valid command does in the state it meets (vp_ack_result_t) */
uint8_t vp_fw_cmd_result(uint8_t cmd, uint8_t state);

/* ---- fw_params.c: the parameter table ---------------------------------------------------- */
typedef struct {
    const char *name;
    uint16_t off;  /* offsetof(vp_fw_params_t, field) */
    uint8_t type;  /* VP_FW_TYPE_* (low byte) */
    uint8_t flags; /* VP_FW_OBJ_* */
    float def, min, max;
} vp_fw_pdesc_t;

extern const vp_fw_pdesc_t vp_fw_pdesc[];
extern const uint16_t vp_fw_n_params;
extern const uint16_t vp_fw_n_diags;

float vp_fw_pdesc_get(const vp_fw_params_t *p, const vp_fw_pdesc_t *d);
/* 0 ok, -1 not representable in the field's type (non-integral, NaN, beyond the type) */
int vp_fw_pdesc_set(vp_fw_params_t *p, const vp_fw_pdesc_t *d, float v);
/* the field's 32 bits as they go over SDO (its own type) */
uint32_t vp_fw_pdesc_raw(const vp_fw_params_t *p, const vp_fw_pdesc_t *d);
/* the field from its SDO value, range checked in its own type (integers exactly); 0 ok, -1 */
int vp_fw_pdesc_set_raw(vp_fw_params_t *p, const vp_fw_pdesc_t *d, uint32_t raw);
/* the descriptor of object index, NULL when index is no parameter */
const vp_fw_pdesc_t *vp_fw_pdesc_of(uint16_t index);

/* ---- fw_od.c ------------------------------------------------------------------------------ */
/* the answer to request rq (sub-index 0 for the dictionary); the response carries echo_sub */
void vp_fw_sdo_serve(vp_fw_t *fw, const vp_sdo_t *rq, uint8_t echo_sub, vp_fw_txq_t *q);
/* an abort answer to rq without serving it */
void vp_fw_sdo_refuse(vp_fw_t *fw, const vp_sdo_t *rq, uint32_t abort, vp_fw_txq_t *q);

/* ---- fw_est.c ----------------------------------------------------------------------------- */
/* the tick's ENC sample into both estimators (lost ticks bridged by prediction) and the PLL
 * speeds; 1 when a channel's count step was beyond the plausible (estimator re-seeded) */
int vp_fw_est_tick(vp_fw_t *fw);
/* measured gamma from the two positions, (-cpr/2, cpr/2] counts */
static inline void vp_fw_est_gamma(vp_fw_t *fw)
{
    fw->gamma_q16 = vp_fw_wrap_i64(vp_fw_pos_q16(fw, VP_FW_CH2) - vp_fw_pos_q16(fw, VP_FW_CH3),
                                   vp_fw_cpr_q16(fw));
}

/* ---- fw_control.c ------------------------------------------------------------------------- */
void vp_fw_ctl_start(vp_fw_t *fw); /* bumpless: the references start where the cranks are */
void vp_fw_control(vp_fw_t *fw);   /* one control tick (drives running) */
void vp_fw_set_gamma_target(vp_fw_t *fw, float deg);
int64_t vp_fw_gamma_deg_to_q16(const vp_fw_t *fw, float deg);

/* ---- fw_share.c --------------------------------------------------------------------------- */
/* the torque pair from the wanted t2, t3 with gamma priority; the slave integrator (ki, ilim)
 * advanced on eg over el unless the difference applied falls short in eg's direction */
void vp_fw_share(vp_fw_t *fw, float ki, float ilim, float eg, float t2, float t3, float el);
/* the tick's torque lack into the episode record (after the torques are set) */
void vp_fw_lack(vp_fw_t *fw, float t2, float t3, float el);

/* ---- fw_stiff.c: the event-triggered stiff phase loop --------------------------------------- */
void vp_fw_stiff_reset(vp_fw_t *fw);
/* the present factor fw->stiff of the phase loop's triple pole, once per control tick */
void vp_fw_stiff_update(vp_fw_t *fw, float el);
/* the quiet loop's factor fw->soft (soft_factor, 1: the normal loop), after the stiff update */
void vp_fw_soft_update(vp_fw_t *fw, float el);
/* the factor the next stiff episode begins with: stiff_factor, backed off after rings */
static inline float vp_fw_stiff_fmax(const vp_fw_t *fw)
{
    return fminf(fw->stiff_fmax, fw->p.stiff_factor);
}
/* the parameter set of the stiff loop with factor f (the phase gains scaled) */
void vp_fw_stiff_params(const vp_fw_params_t *p, float f, vp_fw_params_t *q);
/* the stiff loop's compensation fw->stiff_g_* does not fit speed omega and factor f (2 %) */
bool vp_fw_stiff_comp_stale(const vp_fw_t *fw, float omega, float f);
/* the slave's AFC compensation for the stiff loop at speed omega into fw->stiff_g_*, in one
 * tick when stale (afc_comp_spread 0; else spread by fw_afc.c's rebuild job) */
void vp_fw_stiff_comp(vp_fw_t *fw, float omega);

/* ---- fw_afc.c ----------------------------------------------------------------------------- */
/* cos, sin of k phi, k = 1..VP_FW_NH, of each channel's crank angle this tick */
typedef struct {
    float c[2][VP_FW_NH], s[2][VP_FW_NH];
} vp_fw_harm_t;
/* the harmonic feedforward of both channels (u_ff), adapted from u_fb when `adapt`; the tick's
 * harmonics into h */
void vp_fw_afc_run(vp_fw_t *fw, bool adapt, vp_fw_harm_t *h);
/* the adaptation's back-calculation: aw (applied - wanted torque this tick, N m per channel)
 * taken out of what the channels learn, at the plant input (no loop compensation) */
void vp_fw_afc_backcalc(vp_fw_t *fw, const vp_fw_harm_t *h, const float aw[2]);
void vp_fw_afc_update_comp(vp_fw_afc_t *a, const vp_fw_params_t *p, int ch, float omega);

/* ---- fw_model.c --------------------------------------------------------------------------- */
/* 0 when the sampled-data closed loops (ZOH + current lag + inertia with the configured
 * controllers) have all poles inside the unit circle */
int vp_fw_loop_check(const vp_fw_params_t *p);
/* closed-loop complementary sensitivity T(e^{j w dt}) of channel ch's loop */
vp_cpx_t vp_fw_loop_T(const vp_fw_params_t *p, int ch, float w);
/* T[k] = vp_fw_loop_T(p, ch, (k + 1) omega) for k < nh, the loop's polynomials computed once
 * (the AFC compensation's 4 harmonics: 3 500 instead of 9 700 M4 instructions) */
void vp_fw_loop_T_harmonics(const vp_fw_params_t *p, int ch, float omega, int nh, vp_cpx_t *T);
/* the same in parts, for a rebuild spread over ticks: the polynomials of channel ch's loop
 * (Np, Dp, Nc, Dc), then T at w from them (bit for bit vp_fw_loop_T's) */
void vp_fw_loop_polys(const vp_fw_params_t *p, int ch, vp_fw_poly_t q[4]);
vp_cpx_t vp_fw_loop_T_polys(const vp_fw_params_t *p, const vp_fw_poly_t q[4], float w);

/* ---- fw_orbit.c --------------------------------------------------------------------------- */
void vp_fw_orbit_sample(vp_fw_t *fw); /* the tick's ACC sample into the lock-in */
void vp_fw_orbit_loop(vp_fw_t *fw);   /* orbit mode: step, settle, measure, correct */
/* orbit mode: gamma target minus the gamma the zeta target was set at, deg (0 in phase mode) */
float vp_fw_orbit_trim_deg(const vp_fw_t *fw);
uint8_t vp_fw_target_kind(const vp_fw_t *fw); /* vp_target_t of the present mode */
void vp_fw_shape_correct(vp_fw_t *fw);     /* shape mode: a measured orbit into the model, step */
void vp_fw_shape_model_reset(vp_fw_t *fw); /* the compact model (ffm_*) was written */
uint8_t vp_fw_shape_loop_flags(const vp_fw_t *fw); /* SHAPEQ F_Reached, F_Best */

#endif
