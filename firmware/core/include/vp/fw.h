/*
 * vibrophase firmware core: phase-locked control of the two crank drives.
 *
 * Pure C11, no heap, no OS, no clock reads: the caller owns the state struct
 * and calls vp_fw_step() once per control tick with the frames received since
 * the previous call and the tick time; the step returns the frames to send
 * (TORQUE last whenever a SYNC was processed). Control math in single-precision
 * float; positions, the crank phase offset gamma and its reference are kept in
 * integer encoder counts (Q16 for the slewed references) so nothing drifts.
 *
 * Channels: index 0 = channel 2 (slave crank, phi2 = phi + gamma),
 *           index 1 = channel 3 (master crank, phi3 = phi).
 * See firmware/README.md for the control design and the parameter table.
 */
#ifndef VP_FW_H
#define VP_FW_H

#include "vp/proto.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VP_FW_CH2 0
#define VP_FW_CH3 1
#define VP_FW_NH 4                  /* harmonics of the adaptive feedforward, k = 1..VP_FW_NH */
#define VP_FW_CMD_REPEAT_US 100000u /* identical CMD frames within this are one command */
#define VP_FW_TX_MAX                                                                               \
    12 /* tx capacity that never drops a frame (with <= 4 SDO requests per step)                   \
        */

/* control structure */
#define VP_FW_CTL_PHASE 0 /* speed loop on the master, phase lock + AFC on the slave (default) */
#define VP_FW_CTL_BASELINE                                                                         \
    1 /* textbook: independent PID position loops on a virtual master angle */

typedef struct {
    /* machine and I/O */
    uint32_t counts_per_rev; /* encoder counts per crank revolution (4096 lines x 4) */
    uint32_t count_bits;     /* width of the wrapping counter received (24 over CAN, 32 direct) */
    uint32_t io_period_us;   /* control tick */
    float acc_lsb_g;         /* accelerometer g per LSB */
    int32_t enc_offset[2];   /* counts at crank angle 0, per channel */
    /* targets */
    float omega_ref;      /* rad/s, master crank speed target */
    float gamma_ref_deg;  /* crank phase offset target, (-180, 180] */
    float accel_max;      /* rad/s^2, spin-up / spin-down ramp */
    float gamma_slew_dps; /* deg/s, slew limit of the gamma reference */
    float gamma_acc_dps2; /* deg/s^2, acceleration limit of the gamma reference */
    /* estimator */
    float pll_bw; /* rad/s; kp = 2 bw, ki = kp^2/4, requires kp*dt < 1 */
    /* control */
    uint32_t ctl_mode;    /* VP_FW_CTL_* */
    float tau_max;        /* N m, command limit (<= drive limit) */
    float master_kp;      /* N m s/rad, speed-loop proportional gain */
    float master_ki;      /* N m/rad, speed-loop integral gain (= position stiffness) */
    float master_emax;    /* rad, anti-windup clamp of the master's integrated speed error */
    float phase_kp;       /* N m/rad on the gamma error */
    float phase_ki;       /* N m/(rad s) */
    float phase_kd;       /* N m s/rad on the gamma-error rate */
    float phase_ilim;     /* N m, integrator clamp (anti-windup) */
    float model_J;        /* kg m^2, model inertia (AFC phase compensation) */
    float model_lag;      /* s, model current-loop lag (AFC phase compensation) */
    float afc_mu;         /* adaptation gain of the harmonic feedforward per tick (0: off) */
    uint32_t afc_nh;      /* harmonics used, 0..VP_FW_NH */
    float afc_max;        /* N m, clamp of each harmonic amplitude */
    float afc_min_omega;  /* rad/s, adaptation only above this speed */
    uint32_t afc_hold_us; /* adaptation paused while gamma_ref moves and this long after */
    float couple_ff;      /* 0..1: master torque and acceleration fed forward into the slave */
    /* supervision */
    float lock_tol_deg;    /* |gamma error| for declaring LOCKED */
    float omega_tol;       /* rad/s, |omega - omega_ref| for declaring LOCKED */
    uint32_t lock_time_us; /* within tolerance for this long -> LOCKED */
    float lock_lost_deg;   /* |gamma error| above this ... */
    uint32_t lock_lost_us; /* ... for this long -> FAULT LOCK_LOST */
    float overspeed;       /* rad/s, either crank */
    float stop_omega;      /* rad/s, STOPPING -> IDLE below this once the ramp reached 0 */
    uint32_t sync_timeout_us;
    uint32_t sensor_timeout_us; /* no valid ENC for the current SYNC */
    uint32_t acc_timeout_us;    /* announced ACC missing (0: not supervised) */
    uint32_t hb_timeout_us;     /* plant heartbeat (supervised once one was received) */
    uint32_t e2e_window_us;     /* E2E rejection-rate window */
    uint32_t e2e_max_rej;       /* rejections per window that trip VP_FLT_E2E_RATE */
    uint32_t orbit_revs;        /* whole revolutions per orbit estimate */
    /* orbit loop (VP_MODE_ORBIT): gamma corrected from the measured orbit so that the aspect
     * angle zeta = atan2(Y, X) of the fundamental orbit reaches its target */
    float orbit_gain;           /* deg of gamma per deg of zeta error, per orbit update (0: hold) */
    float orbit_step_max_deg;   /* largest gamma change per update */
    uint32_t orbit_settle_us;   /* wait after the gamma reference stopped before measuring */
    float orbit_tol_deg;        /* |zeta error| for "orbit reached" */
    float orbit_trim_max_deg;   /* |gamma - gamma when the orbit mode was entered| limit */
    float orbit_gamma_min_deg;  /* absolute gamma range of the orbit loop: on the baseline */
    float orbit_gamma_max_deg;  /* zeta(gamma) folds at the lines, gamma = -90 and +90 */
    float orbit_min_um;         /* X + Y below this: no usable orbit estimate */
    float slip_reseed_deg;      /* not LOCKED and |gamma error| above this: the slave has slipped,
                                 * gamma_ref restarts from the measured gamma */
    uint32_t spinup_timeout_us; /* SPINUP without reaching LOCKED for this long -> FAULT
                                 * LOCK_LOST, drives off (0: no limit) */
    float orbit_deadband_deg;   /* |zeta error| at or below this: no gamma step (below
                                 * orbit_tol_deg, so that the loop stops inside the band, not
                                 * on its edge where estimate noise flips "reached") */
} vp_fw_params_t;

void vp_fw_params_default(vp_fw_params_t *p);
/* 0 ok; -1 with *bad_name (may be NULL) naming the first offending parameter */
int vp_fw_params_check(const vp_fw_params_t *p, const char **bad_name);
/* PLL gain check alone: 0 when kp = 2 bw is supported by the tick (0 < kp dt < 1) */
int vp_fw_pll_check(float bw, float dt);

/* per-channel position estimator: unwrapping + tracking PLL */
typedef struct {
    uint32_t last_raw;
    int64_t pos;     /* unwrapped counts */
    int64_t est_int; /* PLL angle estimate, integer counts ... */
    float est_frac;  /* ... plus fraction [0, 1) */
    float vel;       /* PLL speed estimate, counts/s */
    bool valid;
} vp_fw_est_t;

void vp_fw_est_reset(vp_fw_est_t *e);
/* Unwraps raw (count_bits wide) into e->pos and runs one PLL update with kp, ki (1/s, 1/s^2).
 * A step larger than max_step counts (0: no limit) is not motion the crank can make in one tick
 * (counter replaced, plant restarted, corrupted source): the estimator is re-seeded at raw with
 * zero speed and 1 is returned; otherwise 0. */
int vp_fw_est_update(vp_fw_est_t *e, uint32_t raw, uint32_t count_bits, float kp, float ki,
                     float dt, uint32_t max_step);

/* PLL prediction only, for a tick whose sample was lost: the estimate runs on at its speed */
void vp_fw_est_predict(vp_fw_est_t *e, float dt);

/* adaptive harmonic feedforward of one channel */
typedef struct {
    float c_re[VP_FW_NH], c_im[VP_FW_NH]; /* feedforward phasors, N m */
    float g_re[VP_FW_NH], g_im[VP_FW_NH]; /* 1/T(e^{j k w dt}) compensation */
    float g_omega;                        /* speed the compensation was computed at */
} vp_fw_afc_t;

typedef struct {
    float sx_re, sx_im, sy_re, sy_im;     /* windowed lock-in sums over the current block */
    float wsum;                           /* integral of the window over the phase span */
    float px_re, px_im, py_re, py_im, pw; /* the previous sample's windowed terms */
    int64_t prev_pos;                     /* and its master position (counts) */
    uint32_t n;
    uint32_t revs;
    int64_t rev_start;
    int64_t pos0; /* master position (counts) of the block's first sample: window start */
    float omega_sum;
    uint32_t omega_n;
    float x_um, y_um, delta_deg;
    bool valid;
    bool sat;      /* a sample of the current block was clipped */
    uint32_t seq;  /* completed estimates */
    bool wait_rev; /* restarted: collect from the next revolution boundary */
} vp_fw_orbit_t;

/* orbit loop phases */
#define VP_FW_ORB_WAIT 0u    /* gamma reference moving or settling */
#define VP_FW_ORB_MEASURE 1u /* a fresh lock-in block is being collected */

/* LOOP.flags */

struct vp_fw {
    vp_fw_params_t p;
    float dt;
    float pll_kp, pll_ki;
    float rad_per_count;
    /* state machine */
    uint8_t state;   /* vp_state_t */
    uint8_t fault;   /* first active fault, VP_FLT_* */
    uint16_t faults; /* latched fault bits, bit (code-1) */
    bool emcy_pending;
    bool booted;  /* boot-up heartbeat sent */
    uint8_t mode; /* vp_mode_t from CMD */
    /* receive side */
    vp_rx_stats_t rx;
    vp_seq_t seq_sync, seq_enc, seq_acc, seq_cmd;
    uint8_t cmd_last[8]; /* payload of the last accepted CMD (duplicate detection) */
    uint32_t t_cmd;
    bool cmd_seen;
    bool sync_pending;
    uint8_t sync_counter;
    uint8_t sync_flags;
    bool enc_fresh, acc_fresh;
    vp_enc_t enc;
    vp_acc_t acc;
    bool have_sync, have_enc, have_hb;
    uint32_t t_sync, t_enc, t_acc, t_hb, t_now;
    bool acc_expected;
    uint32_t t_e2e_window;
    uint32_t rej_at_window;
    uint32_t sdo_requests;
    uint32_t tx_dropped;
    uint32_t ticks;
    uint32_t enc_jumps;    /* encoder steps beyond max_step (estimator re-seeded) */
    uint32_t sync_lost;    /* SYNCs missing between accepted ones (counter skips) */
    uint32_t enc_lost;     /* ticks bridged by PLL prediction (sample missing or late) */
    uint32_t n_elapsed;    /* ticks since the previous sample (1 normally) */
    uint32_t slip_reseeds; /* gamma_ref restarted from the measured gamma after a slip */
    uint32_t enc_max_step; /* counts per tick: twice the overspeed limit */
    /* estimation */
    vp_fw_est_t est[2];
    int32_t gamma_counts; /* measured gamma, (-cpr/2, cpr/2] */
    float omega[2];       /* rad/s, PLL */
    /* references */
    float omega_target;    /* rad/s, commanded */
    float omega_ramp;      /* rad/s, acceleration-limited */
    int64_t theta_v_q16;   /* virtual master angle, counts Q16 */
    int64_t gamma_ref_q16; /* slewed gamma reference, counts Q16, (-cpr/2, cpr/2] */
    int64_t gamma_tgt_q16;
    float gamma_rate;       /* counts/s, rate of the slewed reference */
    float gamma_acc;        /* rad/s^2, reference acceleration this tick (feedforward) */
    uint32_t t_gamma_moved; /* last tick time the reference moved */
    float gamma_err;        /* rad, wrapped gamma_ref - gamma_meas */
    /* loops */
    float e_prev[2];     /* position errors of the previous tick, rad */
    float integ;         /* slave integrator, N m */
    float base_integ[2]; /* baseline PID integrators */
    float u_fb[2];       /* feedback torques */
    float u_ff[2];       /* AFC feedforward torques */
    float tau[2];        /* commanded torque, N m */
    bool enabled;
    bool loop_init;
    vp_fw_afc_t afc[2];
    /* supervision timers */
    uint32_t t_in_tol;  /* time the lock conditions have held */
    uint32_t t_spinup;  /* SPINUP entered (or its speed target changed) */
    uint32_t t_out_tol; /* time |gamma err| exceeded lock_lost */
    bool in_tol, out_tol;
    /* periodic tx */
    uint32_t t_status, t_orbit, t_hb_tx;
    uint8_t ctr_status, ctr_orbit, ctr_loop, ctr_ack;
    uint8_t ack_last; /* result of the last accepted CMD, answered again to its duplicates */
    vp_fw_orbit_t orbit;
    /* orbit loop (VP_MODE_ORBIT) */
    float zeta_ref_deg;     /* target aspect angle atan2(Y, X), (0, 90) deg */
    float zeta_deg;         /* last measured aspect angle */
    float orbit_gamma0;     /* gamma target (deg) when the zeta target was set: trim origin */
    uint32_t orbit_seq;     /* estimate sequence number the loop has used */
    uint32_t orbit_updates; /* corrections computed */
    uint8_t orbit_phase;    /* VP_FW_ORB_* */
    bool orbit_reached;     /* last estimate within orbit_tol_deg of the target */
    bool orbit_sat;         /* gamma held at the trim limit */
};
typedef struct vp_fw vp_fw_t;

int vp_fw_init(vp_fw_t *fw, const vp_fw_params_t *p);
size_t vp_fw_step(vp_fw_t *fw, uint32_t now_us, const vp_can_frame_t *rx, size_t nrx,
                  vp_can_frame_t *tx, size_t cap);

/* parameter service (also reachable over SDO 0x602/0x582) */
#define VP_FW_OD_PARAM 0x2000u           /* 0x2000 + i, sub 0: parameter i, REAL32, read/write */
#define VP_FW_OD_DIAG 0x2100u            /* 0x2100 + i, sub 0: diagnostic i, REAL32, read-only */
#define VP_FW_SDO_ABORT_TYPE 0x06070010u /* data type / length does not match */
/* 0 ok, else an SDO abort code (VP_SDO_ABORT_*) */
uint32_t vp_fw_od_read(const vp_fw_t *fw, uint16_t index, uint8_t sub, float *value);
uint32_t vp_fw_od_write(vp_fw_t *fw, uint16_t index, uint8_t sub, float value);
/* one parameter into a parameter set with its type and range check only (no consistency check
 * with the others: vp_fw_params_check() on the whole set afterwards); 0 or an SDO abort code */
uint32_t vp_fw_param_set(vp_fw_params_t *p, uint16_t index, float value);
/* name of object index (NULL if none), for tools and documentation */
const char *vp_fw_od_name(uint16_t index);

/* commands without going through a CMD frame (tests, host tools) */
void vp_fw_command(vp_fw_t *fw, uint8_t cmd, uint8_t flags, float omega, float gamma_deg);

/* orbit mode: from now on gamma is corrected so that zeta = atan2(Y, X) reaches zeta_deg,
 * 0 < zeta_deg < 90 (45: equal amplitudes, towards 0 a flat, towards 90 a tall orbit); -1 when
 * out of range (nothing changed). The trim window is centred on the gamma at which the target
 * is set; the absolute range bounds every target. vp_fw_set_phase_mode() returns to the phase
 * mode with the present gamma target. */
int vp_fw_set_orbit_target(vp_fw_t *fw, float zeta_deg);
void vp_fw_set_phase_mode(vp_fw_t *fw);

/* convenience read-outs */
float vp_fw_gamma_deg(const vp_fw_t *fw);     /* measured gamma */
float vp_fw_gamma_err_deg(const vp_fw_t *fw); /* reference - measured */
float vp_fw_gamma_ref_deg(const vp_fw_t *fw); /* slewed reference */

#ifdef __cplusplus
}
#endif
#endif
