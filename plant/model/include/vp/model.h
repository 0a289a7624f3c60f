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

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VP_CH2 0
#define VP_CH3 1

#define VP_MAX_EVENTS 16
#define VP_EVENT_KEY_LEN 32
#define VP_EVENT_VAL_LEN 32
#define VP_MAX_HARMONICS 32

typedef enum { VP_DRIVE_IDEAL = 0, VP_DRIVE_TORQUE = 1, VP_DRIVE_SPEED = 2 } vp_drive_mode_t;
typedef enum { VP_INIT_REST = 0, VP_INIT_STEADY = 1 } vp_init_mode_t;
/* Integrator: auto = 6th-order Adams for the second-order system where it is stable and accurate
 * (running cranks), RK4 elsewhere (start-up history, standstill, after parameter changes); rk4 =
 * classical RK4 on every step. See plant/README.md, "Integrator choice". */
typedef enum { VP_INTEG_AUTO = 0, VP_INTEG_RK4 = 1 } vp_integrator_t;
#define VP_AB_ORDER 6 /* Adams order */
#define VP_RK4_SUB 4  /* RK4 sub-steps per physics step while the Adams history builds up */

typedef struct {
    double t;                   /* s, applied at the first I/O boundary with time >= t */
    char key[VP_EVENT_KEY_LEN]; /* any vp_params_set key (not event.*) */
    char value[VP_EVENT_VAL_LEN];
} vp_event_t;

typedef struct vp_params {
    /* machine (Section 3 baseline) */
    double m1, m2[2];      /* kg; m2[VP_CH2] = m2, m2[VP_CH3] = m3 */
    double kx, ky, cx, cy; /* N/m, N s/m */
    double k[2], c[2];     /* link stiffness / damping N/m, N s/m */
    double r[2], l[2];     /* crank radius / rod length m */
    double theta[2];       /* guide angles rad, from x1 axis */
    double gamma;          /* crank-pin offset rad: phi2 = phi + gamma */
    double phi0;           /* initial crank angle rad (phi3(0) = phi0) */
    double omega;          /* crank speed rad/s (ideal drive; frequency solution) */
    int harmonics;         /* K, harmonics of the frequency solution (3..32) */
    /* timing */
    double h;            /* physics step s */
    double io_period;    /* I/O period s, integer multiple of h */
    vp_init_mode_t init; /* rest, or start on the steady-state orbit (ideal drive) */
    vp_integrator_t integrator;
    /* drives */
    vp_drive_mode_t drive_mode;
    double J;                  /* rotor inertia at the crank kg m^2 */
    double tau_max;            /* torque limit N m (symmetric) */
    double lag;                /* current-loop time constant s (0 = none) */
    double b_visc;             /* viscous friction N m s/rad */
    double tau_coulomb;        /* Coulomb friction N m */
    double w_eps;              /* Coulomb smoothing speed rad/s */
    double torque_cmd0;        /* initial torque command N m (torque mode) */
    double speed_ref;          /* speed-mode reference rad/s (0 = omega) */
    double speed_kp, speed_ki; /* speed loop N m s/rad, N m/rad */
    double speed_ramp;         /* speed-mode reference ramp rad/s^2 (0 = step) */
    /* encoders */
    uint32_t enc_lines;
    uint32_t enc_count0[2];
    int enc_index; /* index pulse enabled */
    /* accelerometer on m1 */
    int acc_enable;
    double acc_range_g;
    int acc_bits;
    double acc_noise; /* noise density g/sqrt(Hz) */
    double acc_bw;    /* Hz, first-order low-pass */
    double acc_rate;  /* Hz sample rate */
    int acc_gravity;  /* add +1 g on y */
    /* displacement sensor */
    int disp_enable;
    double disp_noise; /* m rms */
    uint64_t seed;
    /* disturbance schedule */
    int n_events;
    vp_event_t events[VP_MAX_EVENTS];
} vp_params_t;

void vp_params_default(vp_params_t *p);
int vp_params_preset(vp_params_t *p, const char *name);
const char *const *vp_params_preset_names(void);
const char *vp_params_preset_description(const char *name);
int vp_params_set(vp_params_t *p, const char *key, const char *value, char *err, size_t errlen);
int vp_params_validate(const vp_params_t *p, char *err, size_t errlen);
double vp_params_acc_lsb_g(const vp_params_t *p);
uint32_t vp_params_counts_per_rev(const vp_params_t *p);

/* Parameter table for --list-params / documentation. */
typedef struct {
    const char *key, *unit, *help;
} vp_param_info_t;
const vp_param_info_t *vp_params_info(size_t *n);
/* Current value of a key as text (INI syntax); 0 ok, -1 unknown key. */
int vp_params_get(const vp_params_t *p, const char *key, char *buf, size_t buflen);

/* Highest natural frequency |lambda|max of the linear mechanical part (rad/s), from the roots of
 * det(K + sC + s^2 M) = 0. Also returns the slowest decay rate (min -Re lambda) if non-NULL. */
double vp_params_max_eigen(const vp_params_t *p, double *slowest_decay);
/* Largest |lambda| (rad/s) the integrator sees: the mechanical modes and, with real drives, the
 * link stiffness and damping seen through the crank, viscous friction and the speed loop; plus the
 * smoothed-Coulomb slope at standstill if coulomb != 0. */
double vp_params_lambda_max(const vp_params_t *p, int coulomb);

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

int vp_plant_init(vp_plant_t *pl, const vp_params_t *p, char *err, size_t errlen);
void vp_plant_set_torque(vp_plant_t *pl, const double tau_cmd[2]);
void vp_plant_step_io(vp_plant_t *pl);
void vp_plant_step(vp_plant_t *pl); /* one physics step h (no sensor sampling, no events) */
/* vp_plant_step_io with an observer called after every physics step (logging, analysis). */
typedef void (*vp_observer_fn)(const vp_plant_t *pl, void *ctx);
void vp_plant_step_io_observe(vp_plant_t *pl, vp_observer_fn obs, void *ctx);
double vp_plant_time(const vp_plant_t *pl);
void vp_plant_sensors(const vp_plant_t *pl, vp_sensors_t *s);
void vp_plant_truth(const vp_plant_t *pl, vp_truth_t *t);
/* Change a parameter of a running plant (vp_params_set semantics, re-validated, internals
 * re-derived). 0 ok, -1 with message (plant unchanged). */
int vp_plant_set_param(vp_plant_t *pl, const char *key, const char *value, char *err,
                       size_t errlen);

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
