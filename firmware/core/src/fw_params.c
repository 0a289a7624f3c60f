/* Parameter defaults, validation and the object dictionary (SDO 0x602/0x582). */
#include "fw_int.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

void vp_fw_params_default(vp_fw_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->counts_per_rev = 16384u;
    p->count_bits = VP_ENC_COUNT_BITS;
    p->io_period_us = VP_PERIOD_IO_US;
    p->acc_lsb_g = VP_ACC_LSB_G;
    p->omega_ref = 94.2477796f; /* 15 Hz */
    p->gamma_ref_deg = 0.0f;
    p->accel_max = 60.0f;
    p->gamma_slew_dps = 1500.0f;
    p->gamma_acc_dps2 = 15000.0f;
    p->pll_bw = 300.0f;
    p->ctl_mode = VP_FW_CTL_PHASE;
    p->tau_max = 58.0f;
    /* master speed loop: double pole at 80 rad/s on J = 0.05 */
    p->master_kp = 8.0f;
    p->master_ki = 320.0f;
    p->master_emax = 0.5f;
    /* phase loop: triple pole at 80 rad/s on J = 0.05 */
    p->phase_kp = 960.0f;
    p->phase_ki = 25600.0f;
    p->phase_kd = 12.0f;
    p->phase_ilim = 40.0f;
    p->model_J = 0.05f;
    p->model_lag = 0.001f;
    p->afc_mu = 0.005f;
    p->afc_nh = 4u;
    p->afc_max = 40.0f;
    p->afc_min_omega = 20.0f;
    p->afc_hold_us = 50000u;
    p->couple_ff = 1.0f;
    p->lock_tol_deg = 0.5f;
    p->omega_tol = 1.0f;
    p->lock_time_us = 200000u;
    p->lock_lost_deg = 5.0f;
    p->lock_lost_us = 200000u;
    p->overspeed = 150.0f;
    p->stop_omega = 2.0f;
    p->sync_timeout_us = 10000u;
    p->sensor_timeout_us = 10000u;
    p->acc_timeout_us = 50000u;
    p->hb_timeout_us = 350000u;
    p->e2e_window_us = 100000u;
    p->e2e_max_rej = 20u;
    p->orbit_revs = 4u;
    /* zeta = 45 - gamma/2 on the symmetric baseline: sensitivity -0.5; gain -1.4 corrects 70 %
     * of an error per update and stays stable for sensitivities from -0.18 to -1.4 */
    p->orbit_gain = -1.4f;
    p->orbit_step_max_deg = 10.0f;
    p->orbit_settle_us = 1000000u; /* three support-mode time constants (2 zeta w = 2.2 /s) */
    p->orbit_tol_deg = 0.5f;
    p->orbit_trim_max_deg = 60.0f;
    p->orbit_gamma_min_deg = -85.0f;
    p->orbit_gamma_max_deg = 85.0f;
    p->orbit_min_um = 100.0f;
    p->slip_reseed_deg = 30.0f;
    p->spinup_timeout_us = 20000000u; /* spin-up from rest to lock takes 1.8 s */
    p->orbit_deadband_deg = 0.2f;     /* estimate scatter 0.004 deg (sd, 4 revs) */
}

enum { T_F32 = 0, T_U32 = 1, T_I32 = 2 };
#define F_RUNLOCK 0x01u /* not writable while the drives run */

typedef struct {
    const char *name;
    uint16_t off;
    uint8_t type;
    uint8_t flags;
    float min, max;
} od_param_t;

#define P_(field, type, flags, mn, mx)                                                             \
    {                                                                                              \
#field, (uint16_t)offsetof(vp_fw_params_t, field), type, flags, mn, mx                     \
    }

/* 0x2000 + i, sub 0. Order is the wire contract: append only. */
static const od_param_t od_params[] = {
    P_(counts_per_rev, T_U32, F_RUNLOCK, 4.0f, 16777216.0f),
    P_(count_bits, T_U32, F_RUNLOCK, 8.0f, 32.0f),
    P_(io_period_us, T_U32, F_RUNLOCK, 100.0f, 20000.0f),
    P_(acc_lsb_g, T_F32, 0, 1e-7f, 1.0f),
    P_(enc_offset[0], T_I32, F_RUNLOCK, -16777216.0f, 16777216.0f),
    P_(enc_offset[1], T_I32, F_RUNLOCK, -16777216.0f, 16777216.0f),
    P_(omega_ref, T_F32, 0, 0.0f, 1000.0f),
    P_(gamma_ref_deg, T_F32, 0, -180.0f, 180.0f),
    P_(accel_max, T_F32, 0, 0.1f, 10000.0f),
    P_(gamma_slew_dps, T_F32, 0, 0.1f, 100000.0f),
    P_(pll_bw, T_F32, F_RUNLOCK, 1.0f, 1e6f),
    P_(ctl_mode, T_U32, F_RUNLOCK, 0.0f, 1.0f),
    P_(tau_max, T_F32, 0, 0.0f, 1000.0f),
    P_(master_kp, T_F32, 0, 0.0f, 1e4f),
    P_(master_ki, T_F32, 0, 0.0f, 1e7f),
    P_(master_emax, T_F32, 0, 1e-4f, 100.0f),
    P_(phase_kp, T_F32, 0, 0.0f, 1e7f),
    P_(phase_ki, T_F32, 0, 0.0f, 1e9f),
    P_(phase_kd, T_F32, 0, 0.0f, 1e4f),
    P_(phase_ilim, T_F32, 0, 0.0f, 1000.0f),
    P_(model_J, T_F32, 0, 1e-6f, 100.0f),
    P_(model_lag, T_F32, 0, 0.0f, 1.0f),
    P_(afc_mu, T_F32, 0, 0.0f, 0.5f),
    P_(afc_nh, T_U32, 0, 0.0f, (float)VP_FW_NH),
    P_(afc_max, T_F32, 0, 0.0f, 1000.0f),
    P_(afc_min_omega, T_F32, 0, 0.0f, 1000.0f),
    P_(couple_ff, T_F32, 0, 0.0f, 1.0f),
    P_(lock_tol_deg, T_F32, 0, 0.001f, 90.0f),
    P_(omega_tol, T_F32, 0, 0.001f, 1000.0f),
    P_(lock_time_us, T_U32, 0, 0.0f, 6e7f),
    P_(lock_lost_deg, T_F32, 0, 0.01f, 180.0f),
    P_(lock_lost_us, T_U32, 0, 0.0f, 6e7f),
    P_(overspeed, T_F32, 0, 1.0f, 10000.0f),
    P_(stop_omega, T_F32, 0, 0.0f, 1000.0f),
    P_(sync_timeout_us, T_U32, 0, 100.0f, 6e7f),
    P_(sensor_timeout_us, T_U32, 0, 100.0f, 6e7f),
    P_(acc_timeout_us, T_U32, 0, 0.0f, 6e7f),
    P_(hb_timeout_us, T_U32, 0, 1000.0f, 6e7f),
    P_(e2e_window_us, T_U32, 0, 1000.0f, 6e7f),
    P_(e2e_max_rej, T_U32, 0, 0.0f, 1e6f),
    P_(orbit_revs, T_U32, 0, 1.0f, 1000.0f),
    P_(gamma_acc_dps2, T_F32, 0, 1.0f, 1e7f),
    P_(afc_hold_us, T_U32, 0, 0.0f, 6e7f),
    P_(orbit_gain, T_F32, 0, -100.0f, 100.0f),
    P_(orbit_step_max_deg, T_F32, 0, 0.01f, 90.0f),
    P_(orbit_settle_us, T_U32, 0, 0.0f, 6e7f),
    P_(orbit_tol_deg, T_F32, 0, 0.01f, 45.0f),
    P_(orbit_trim_max_deg, T_F32, 0, 0.0f, 180.0f),
    P_(orbit_gamma_min_deg, T_F32, 0, -180.0f, 180.0f),
    P_(orbit_gamma_max_deg, T_F32, 0, -180.0f, 180.0f),
    P_(orbit_min_um, T_F32, 0, 0.0f, 65535.0f),
    P_(slip_reseed_deg, T_F32, 0, 1.0f, 180.0f),
    P_(spinup_timeout_us, T_U32, 0, 0.0f, 6e8f),
    P_(orbit_deadband_deg, T_F32, 0, 0.0f, 45.0f),
};
#define N_OD_PARAMS (sizeof od_params / sizeof od_params[0])

static const char *const od_diag_names[] = {
    "state",
    "fault",
    "faults",
    "rx_ok",
    "rx_rejected",
    "rx_bad_crc",
    "rx_bad_dlc",
    "rx_repeated",
    "rx_skipped",
    "rx_stale",
    "rx_bad_other",
    "gamma_deg",
    "gamma_err_deg",
    "omega3",
    "omega2",
    "tau2",
    "tau3",
    "ticks",
    "orbit_x_um",
    "orbit_y_um",
    "orbit_delta_deg",
    "gamma_ref_deg_slewed",
    "sdo_requests",
    "tx_dropped",
    "enc_jumps",
    "sync_lost",
    "enc_lost",
    "mode",
    "zeta_ref_deg",
    "zeta_deg",
    "orbit_updates",
    "orbit_trim_deg",
    "slip_reseeds",
};
#define N_OD_DIAG (sizeof od_diag_names / sizeof od_diag_names[0])

static float get_field(const vp_fw_params_t *p, const od_param_t *d)
{
    const unsigned char *b = (const unsigned char *)p + d->off;
    if (d->type == T_U32) {
        uint32_t v;
        memcpy(&v, b, sizeof v);
        return (float)v;
    }
    if (d->type == T_I32) {
        int32_t v;
        memcpy(&v, b, sizeof v);
        return (float)v;
    }
    float f;
    memcpy(&f, b, sizeof f);
    return f;
}

/* 0 ok, -1 not representable in the field's type */
static int set_field(vp_fw_params_t *p, const od_param_t *d, float v)
{
    unsigned char *b = (unsigned char *)p + d->off;
    if (!isfinite(v)) {
        return -1;
    }
    if (d->type == T_F32) {
        memcpy(b, &v, sizeof v);
        return 0;
    }
    if (floorf(v) != v) {
        return -1;
    }
    if (d->type == T_U32) {
        if (v < 0.0f || v > 4294967040.0f) {
            return -1;
        }
        uint32_t u = (uint32_t)v;
        memcpy(b, &u, sizeof u);
        return 0;
    }
    if (v < -2147483648.0f || v > 2147483520.0f) {
        return -1;
    }
    int32_t i = (int32_t)v;
    memcpy(b, &i, sizeof i);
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

int vp_fw_params_check(const vp_fw_params_t *p, const char **bad_name)
{
    const char *dummy;
    if (bad_name == NULL) {
        bad_name = &dummy;
    }
    *bad_name = NULL;
    for (size_t i = 0; i < N_OD_PARAMS; i++) {
        float v = get_field(p, &od_params[i]);
        if (!isfinite(v) || v < od_params[i].min || v > od_params[i].max) {
            *bad_name = od_params[i].name;
            return -1;
        }
    }
    float dt = (float)p->io_period_us * 1e-6f;
    if (vp_fw_pll_check(p->pll_bw, dt) != 0) {
        *bad_name = "pll_bw";
        return -1;
    }
    if (p->gamma_ref_deg <= -180.0f) {
        *bad_name = "gamma_ref_deg";
        return -1;
    }
    /* the unwrapper needs less than half a counter span per tick at overspeed */
    float span = (p->count_bits >= 32u) ? 4294967296.0f : (float)(1u << p->count_bits);
    float per_tick = p->overspeed * dt * (float)p->counts_per_rev / VP_FW_TWO_PI;
    if (per_tick >= 0.5f * span || (float)p->counts_per_rev > span) {
        *bad_name = "count_bits";
        return -1;
    }
    if (p->omega_ref >= p->overspeed) {
        *bad_name = "omega_ref";
        return -1;
    }
    if (p->orbit_gamma_max_deg <= p->orbit_gamma_min_deg) {
        *bad_name = "orbit_gamma_max_deg";
        return -1;
    }
    if (p->orbit_deadband_deg >= p->orbit_tol_deg) {
        *bad_name = "orbit_deadband_deg";
        return -1;
    }
    if (p->lock_lost_deg <= p->lock_tol_deg) {
        *bad_name = "lock_lost_deg";
        return -1;
    }
    /* the master's speed loop must be able to hold a phase: a proportional term on speed
     * without any stiffness would never settle the virtual angle */
    if (p->ctl_mode == VP_FW_CTL_PHASE && p->master_ki <= 0.0f && p->master_kp <= 0.0f) {
        *bad_name = "master_kp";
        return -1;
    }
    /* the phase loop's sampled-data stability: the discrete loop gain check, see fw_ctl.c */
    if (vp_fw_loop_check(p) != 0) {
        *bad_name = "phase_kp";
        return -1;
    }
    return 0;
}

static bool running(const vp_fw_t *fw)
{
    return fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED || fw->state == VP_ST_STOPPING;
}

const char *vp_fw_od_name(uint16_t index)
{
    if (index >= VP_FW_OD_PARAM && index < VP_FW_OD_PARAM + N_OD_PARAMS) {
        return od_params[index - VP_FW_OD_PARAM].name;
    }
    if (index >= VP_FW_OD_DIAG && index < VP_FW_OD_DIAG + N_OD_DIAG) {
        return od_diag_names[index - VP_FW_OD_DIAG];
    }
    return NULL;
}

static float diag(const vp_fw_t *fw, unsigned i)
{
    const vp_rx_stats_t *r = &fw->rx;
    switch (i) {
    case 0:
        return (float)fw->state;
    case 1:
        return (float)fw->fault;
    case 2:
        return (float)fw->faults;
    case 3:
        return (float)r->ok;
    case 4:
        return (float)vp_rx_stats_rejected(r);
    case 5:
        return (float)r->bad_crc;
    case 6:
        return (float)r->bad_dlc;
    case 7:
        return (float)r->repeated;
    case 8:
        return (float)r->skipped;
    case 9:
        return (float)r->stale;
    case 10:
        return (float)(r->bad_format + r->bad_range + r->bad_id);
    case 11:
        return vp_fw_gamma_deg(fw);
    case 12:
        return vp_fw_gamma_err_deg(fw);
    case 13:
        return fw->omega[VP_FW_CH3];
    case 14:
        return fw->omega[VP_FW_CH2];
    case 15:
        return fw->tau[VP_FW_CH2];
    case 16:
        return fw->tau[VP_FW_CH3];
    case 17:
        return (float)fw->ticks;
    case 18:
        return fw->orbit.x_um;
    case 19:
        return fw->orbit.y_um;
    case 20:
        return fw->orbit.delta_deg;
    case 21:
        return vp_fw_gamma_ref_deg(fw);
    case 22:
        return (float)fw->sdo_requests;
    case 23:
        return (float)fw->tx_dropped;
    case 24:
        return (float)fw->enc_jumps;
    case 25:
        return (float)fw->sync_lost;
    case 26:
        return (float)fw->enc_lost;
    case 27:
        return (float)fw->mode;
    case 28:
        return fw->zeta_ref_deg;
    case 29:
        return fw->zeta_deg;
    case 30:
        return (float)fw->orbit_updates;
    case 31:
        return vp_fw_orbit_trim_deg(fw);
    default:
        return (float)fw->slip_reseeds;
    }
}

uint32_t vp_fw_od_read(const vp_fw_t *fw, uint16_t index, uint8_t sub, float *value)
{
    if (sub != 0u) {
        return VP_SDO_ABORT_NO_OBJECT;
    }
    if (index >= VP_FW_OD_PARAM && index < VP_FW_OD_PARAM + N_OD_PARAMS) {
        *value = get_field(&fw->p, &od_params[index - VP_FW_OD_PARAM]);
        return 0;
    }
    if (index >= VP_FW_OD_DIAG && index < VP_FW_OD_DIAG + N_OD_DIAG) {
        *value = diag(fw, (unsigned)(index - VP_FW_OD_DIAG));
        return 0;
    }
    return VP_SDO_ABORT_NO_OBJECT;
}

uint32_t vp_fw_param_set(vp_fw_params_t *p, uint16_t index, float value)
{
    if (!(index >= VP_FW_OD_PARAM && index < VP_FW_OD_PARAM + N_OD_PARAMS)) {
        return index >= VP_FW_OD_DIAG && index < VP_FW_OD_DIAG + N_OD_DIAG ? VP_SDO_ABORT_READONLY
                                                                           : VP_SDO_ABORT_NO_OBJECT;
    }
    const od_param_t *d = &od_params[index - VP_FW_OD_PARAM];
    vp_fw_params_t np = *p;
    if (set_field(&np, d, value) != 0) {
        return VP_SDO_ABORT_RANGE;
    }
    float v = get_field(&np, d);
    if (!isfinite(v) || v < d->min || v > d->max) {
        return VP_SDO_ABORT_RANGE;
    }
    *p = np;
    return 0;
}

uint32_t vp_fw_od_write(vp_fw_t *fw, uint16_t index, uint8_t sub, float value)
{
    if (sub != 0u) {
        return VP_SDO_ABORT_NO_OBJECT;
    }
    if (index >= VP_FW_OD_DIAG && index < VP_FW_OD_DIAG + N_OD_DIAG) {
        return VP_SDO_ABORT_READONLY;
    }
    if (!(index >= VP_FW_OD_PARAM && index < VP_FW_OD_PARAM + N_OD_PARAMS)) {
        return VP_SDO_ABORT_NO_OBJECT;
    }
    const od_param_t *d = &od_params[index - VP_FW_OD_PARAM];
    if ((d->flags & F_RUNLOCK) && running(fw)) {
        return VP_SDO_ABORT_STATE;
    }
    /* in the orbit mode gamma belongs to the orbit loop */
    if (d->off == offsetof(vp_fw_params_t, gamma_ref_deg) && fw->mode == VP_MODE_ORBIT) {
        return VP_SDO_ABORT_STATE;
    }
    vp_fw_params_t np = fw->p;
    if (set_field(&np, d, value) != 0) {
        return VP_SDO_ABORT_RANGE;
    }
    if (vp_fw_params_check(&np, NULL) != 0) {
        return VP_SDO_ABORT_RANGE;
    }
    vp_fw_apply_params(fw, &np);
    return 0;
}
