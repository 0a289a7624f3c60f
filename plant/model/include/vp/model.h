/* vibrophase plant model: three-mass vibratory system excited by a dual crank-slider mechanism.
 *
 * Pure library (no I/O, no heap, no clock). Paper Eq. (1), (3), (4) with exact crank-slider
 * kinematics, plus crank drives (rotor + torque-controlled motor) and sensors (incremental
 * encoders, 2-axis accelerometer, optional displacement sensor).
 *
 * Units: SI throughout, angles in rad inside the structs (INI keys use *_deg where noted).
 * Channel arrays: [VP_CH2] = channel 2 (slave crank, phi2 = phi + gamma),
 *                 [VP_CH3] = channel 3 (master crank, phi3 = phi).
 *
 * Sign conventions (see plant/README.md):
 *   s_i(phi_i) = r cos(a) + sqrt(l^2 - r^2 sin^2 a),  a = phi_i - theta_i          (Eq. 1)
 *   Delta_i = u_i - (s_i - sbar_i), sbar_i = exact mean of s_i over one revolution (no preload)
 *   F_i = k_i Delta_i + c_i dDelta_i/dt; F_i e_i acts on m1, -F_i on m_i           (Eq. 3, 4)
 *   J phi_i'' = tau_motor - tau_friction + F_i ds_i/dphi_i   (reaction torque, virtual work)
 *   Power from the crank into link i: P_i = -F_i ds_i/dt; in a steady cycle
 *   mean(tau_motor w) - mean(tau_friction w) = mean(sum_i P_i) = dissipation in all dampers.
 */
#ifndef VP_MODEL_H
#define VP_MODEL_H

#include "vp/params.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VP_AB_ORDER 6 /* Adams order */
#define VP_RK4_SUB 4  /* RK4 sub-steps per physics step while the Adams history builds up */

/* Crank-slider kinematics, Eq. (1): s(a), ds/da, a = angle between crank and guide axis. */
double vp_slider_s(double r, double l, double a);
double vp_slider_ds(double r, double l, double a);
/* Exact mean of s over one revolution (trapezoid on 2048 points, spectrally accurate). */
double vp_slider_mean(double r, double l);

/* ---- plant ---- */
#define VP_NSTATE 14 /* x1 y1 u2 u3 vx1 vy1 vu2 vu3 phi2 phi3 w2 w3 taum2 taum3 */

typedef struct {
    double t, x1, y1, u2, u3, vx1, vy1, vu2, vu3;
    double phi[2], dphi[2], tau_motor[2], tau_load[2], F[2], s[2], ax1, ay1;
    double tau_cmd[2];  /* command after clipping N m */
    double tau_fric[2]; /* friction torque N m (opposing motion) */
    double ds_dphi[2];  /* m/rad */
    double au[2];       /* relative accelerations of m2, m3 along guides */
    double p_link[2];   /* power from crank into link, -F ds/dt, W */
    double acc_filt[2]; /* accelerometer filter output g (before noise/quantization) */
} vp_truth_t;

typedef struct {
    uint32_t enc_count[2];
    uint8_t enc_index[2]; /* index pulse seen during last I/O period */
    uint8_t enc_sub[2];   /* the place within the count in 1/16 (enc.interp), else 0 */
    int16_t acc_raw[2];
    uint8_t acc_new; /* a new accelerometer sample is available this I/O period */
    uint8_t acc_sat;
    double disp[2]; /* x1, y1 m if displacement sensor enabled */
} vp_sensors_t;

/* Derived constants (re-derived whenever parameters change). */
typedef struct {
    double minv_m1;
    double ct[2], st[2]; /* cos/sin theta_i */
    double inv_m2[2];
    double sbar[2];
    double r2[2], l2[2]; /* r^2, l^2 */
    double inv_J;
    double e_half, e_full;     /* current-loop exp(-h/2T), exp(-h/T) */
    double e_half_s, e_full_s; /* the same for the RK4 start-up sub-step h/VP_RK4_SUB */
    double lag_i1, lag_i2;     /* T (1 - e_full), T (h - T (1 - e_full)): exact lag integrals */
    int ab_ok;                 /* Adams allowed by the parameters (stability and accuracy) */
    double w_ab_lo, w_ab_hi;   /* Adams only while w_ab_lo <= |w| <= w_ab_hi on both cranks */
    double acc_a;              /* accelerometer low-pass coefficient per physics step */
    double acc_sigma_g;        /* white noise rms per sample g */
    double acc_lsb;
    int steps_per_io;
    double w_ref;
    double rot_c, rot_s; /* cos/sin(omega h), ideal drive */
    double inv_w_eps;
} vp_derived_t;

typedef struct vp_plant {
    vp_params_t p;
    vp_derived_t d;
    double q[4], v[4];
    double phf[2];         /* crank angle fraction in [0, 2 pi) */
    int64_t rev[2];        /* whole revolutions */
    double cph[2], sph[2]; /* cos/sin(phf - theta) */
    double w[2];
    double taum[2]; /* motor torque (after current loop) */
    double tau_cmd_user[2];
    double tau_cmd[2]; /* clipped command in effect */
    double speed_int[2];
    double w_start; /* speed-mode ramp start rad/s */
    uint64_t nstep; /* physics steps since start */
    double t;
    double acc_f[2];    /* filtered acceleration g */
    double acc_last[2]; /* last true absolute acceleration m/s^2 */
    double next_acc_t;
    int next_event;
    uint8_t event_done[VP_MAX_EVENTS];
    uint64_t rng[4];
    double gauss_spare; /* second deviate of the last Box-Muller pair */
    int gauss_have;
    vp_sensors_t sens;
    int64_t rev_io_start[2];
    /* integrator history: accelerations at the last VP_AB_ORDER step points, newest first:
     * [0..3] = q'', [4..5] = crank acceleration without the motor torque (integrated exactly) */
    double hist[VP_AB_ORDER][6];
    int hist_valid; /* hist[0] is the right-hand side at the current state */
    int hist_run;   /* consecutive step points in the Adams regime (saturates at VP_AB_ORDER) */
    uint64_t n_ab, n_rk4; /* physics steps taken by each method */
} vp_plant_t;

/* checks p (vp_params_check; e may be NULL) and starts the plant from it; 0 ok, -1 invalid */
int vp_plant_init(vp_plant_t *pl, const vp_params_t *p, vp_param_err_t *e);
void vp_plant_set_torque(vp_plant_t *pl, const double tau_cmd[2]);
void vp_plant_step_io(vp_plant_t *pl);
void vp_plant_step(vp_plant_t *pl); /* one physics step h (no sensor sampling, no events) */
/* vp_plant_step_io with an observer called after every physics step (logging, analysis). */
typedef void (*vp_observer_fn)(const vp_plant_t *pl, void *ctx);
void vp_plant_step_io_observe(vp_plant_t *pl, vp_observer_fn obs, void *ctx);
double vp_plant_time(const vp_plant_t *pl);
void vp_plant_sensors(const vp_plant_t *pl, vp_sensors_t *s);
void vp_plant_truth(const vp_plant_t *pl, vp_truth_t *t);
/* Change parameter `id` (table index) of a running plant to v (struct units): re-checked, internals
 * re-derived; the events do so at their time. 0 ok, -1 invalid (plant unchanged, e filled). Text
 * keys and values: vp_plant_set_param in plant/config. */
int vp_plant_set_value(vp_plant_t *pl, int id, vp_pvalue_t v, vp_param_err_t *e);

/* Right-hand side of the full first-order model for external solvers (CVODE, tests):
 * y = [x1 y1 u2 u3 vx1 vy1 vu2 vu3 phi2 phi3 w2 w3 taum2 taum3] (phi unwrapped),
 * tau_cmd = clipped command held over the step. Ideal drive: phi, w rows give omega, 0. */
void vp_plant_rhs(const vp_plant_t *pl, const double y[VP_NSTATE], const double tau_cmd[2],
                  double dy[VP_NSTATE]);
/* The Adams coefficients the plant uses (VP_AB_ORDER each, newest first), for tests. */
void vp_adams_coefficients(const double **b, const double **bb);
/* Copy of the current state in that layout. */
void vp_plant_get_state(const vp_plant_t *pl, double y[VP_NSTATE]);

#ifdef __cplusplus
}
#endif
#endif
