/*
 * vibrophase firmware core: phase-locked control of the two crank drives.
 *
 * Pure C11, no heap, no OS, no clock reads: the caller owns the state struct
 * and calls vp_fw_step() once per control tick with the frames received since
 * the previous call and the tick time; the step returns the frames to send
 * (a TORQUE whenever a SYNC was processed). Control math in single-precision
 * float; positions, the crank phase offset gamma and its reference are kept in
 * integer encoder counts (Q16 for the slewed references) so nothing drifts.
 *
 * Channels: index 0 = channel 2 (slave crank, phi2 = phi + gamma),
 *           index 1 = channel 3 (master crank, phi3 = phi).
 * See firmware/README.md for the control design; the parameters and diagnostics are one table,
 * src/fw_params.def and src/fw_diag.def (vp_fw_obj_info() below, vp-fw --list-params).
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
/* tx capacity that never drops a frame (with <= 4 SDO requests per step) */
#define VP_FW_TX_MAX 12

/* control structure */
#define VP_FW_CTL_PHASE 0    /* speed loop on the master, phase lock + AFC on the slave */
#define VP_FW_CTL_BASELINE 1 /* textbook: independent PID position loops, virtual master */

/* The parameters. Meaning, unit, default and range of every field, and its object index:
 * one table, firmware/core/src/fw_params.def (vp-fw --list-params; vp_fw_obj_info() below). */
typedef struct {
    /* machine and I/O */
    uint32_t counts_per_rev;
    uint32_t count_bits;
    uint32_t io_period_us;
    float acc_lsb_g;
    int32_t enc_offset[2];
    /* targets */
    float omega_ref;
    float gamma_ref_deg;
    float accel_max;
    float gamma_slew_dps;
    float gamma_acc_dps2;
    /* estimator */
    float pll_bw;
    /* control */
    uint32_t ctl_mode; /* VP_FW_CTL_* */
    float tau_max;
    float master_kp;
    float master_ki;
    float master_emax;
    float phase_kp;
    float phase_ki;
    float phase_kd;
    float phase_ilim;
    float model_J;
    float model_lag;
    float afc_mu;
    uint32_t afc_nh;
    float afc_max;
    float afc_min_omega;
    uint32_t afc_hold_us;
    float couple_ff;
    /* supervision */
    float lock_tol_deg;
    float omega_tol;
    uint32_t lock_time_us;
    float lock_lost_deg;
    uint32_t lock_lost_us;
    float overspeed;
    float stop_omega;
    uint32_t sync_timeout_us;
    uint32_t sensor_timeout_us;
    uint32_t acc_timeout_us;
    uint32_t hb_timeout_us;
    uint32_t e2e_window_us;
    uint32_t e2e_max_rej;
    uint32_t orbit_revs;
    /* orbit loop (VP_MODE_ORBIT) */
    float orbit_gain;
    float orbit_step_max_deg;
    uint32_t orbit_settle_us;
    float orbit_tol_deg;
    float orbit_trim_max_deg;
    float orbit_gamma_min_deg;
    float orbit_gamma_max_deg;
    float orbit_min_um;
    float slip_reseed_deg;
    uint32_t spinup_timeout_us;
    float orbit_deadband_deg;
    /* torque saturation shared between the drives, adaptation under it, lock criterion */
    float gamma_priority;
    uint32_t lock_omega_tc_us;
    float afc_mu_boost;
    uint32_t afc_boost_tc_us;
    float tlim_min_nm;
    uint32_t tlim_gap_us;
    uint32_t tlim_fault_us;
    uint32_t afc_slow_tc_us;
    /* shape targets (VP_MODE_SHAPE): staged here, made active by CMD Mode SHAPE */
    uint32_t shape_kind;   /* vp_target_t: 2 LINE, 3 ELLIPSE, 4 CIRCLE (0: none staged) */
    float shape_ratio;     /* ellipse minor / major */
    float shape_angle_deg; /* line angle, ellipse major-axis angle */
    uint32_t shape_sense;  /* 0 either, 1 counter-clockwise, 2 clockwise */
    /* compact model of the orbit family: P(gamma) = A e^{j gamma} + B (um, vp-orbit --fw) */
    float ffm_ax_re, ffm_ax_im, ffm_ay_re, ffm_ay_im;
    float ffm_bx_re, ffm_bx_im, ffm_by_re, ffm_by_im;
    float shape_deadband_deg; /* model's gamma step at or below this: settled */
    float shape_forget;       /* forgetting factor of the on-line model (per update) */
    float shape_prior;        /* prior covariance: the compact model weighs as 1/this updates */
    float shape_probe_deg;    /* short of the target: probe gamma +- this for a local model */
    uint32_t afc_comp_spread;
    /* event-triggered stiff phase loop */
    float stiff_factor;
    float stiff_on_deg;
    float stiff_ratio;
    uint32_t stiff_arm_us;
    uint32_t stiff_hold_us;
    uint32_t stiff_tc_us;
    uint32_t stiff_max_us;
    /* the adaptation quieter while LOCKED with a small gamma error */
    float afc_quiet;
    float afc_quiet_deg;
    uint32_t afc_quiet_tc_us;
    uint32_t stiff_ring_us;
    uint32_t stiff_rollback;
    float stiff_backoff;
    /* the phase loop softer while LOCKED and quiet */
    float soft_factor;
    float soft_deg;
    uint32_t soft_tc_us;
    float soft_off_deg;
    /* a lead on the slave's feedback against the drive lag: normal loop, stiff episode */
    float phase_lead;
    float stiff_lead;
    uint32_t tx_torque_first;
    float stiff_trig_deg;
    uint32_t stiff_refill;
    uint32_t enc_interp;
    float stiff_trig_enc_deg;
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
    float s_re[VP_FW_NH], s_im[VP_FW_NH]; /* the same low-passed (afc_slow_tc_us) */
    float g_re[VP_FW_NH], g_im[VP_FW_NH]; /* 1/T(e^{j k w dt}) compensation */
    float g_omega;                        /* speed the compensation was computed at */
} vp_fw_afc_t;

/* a polynomial of the loop model, coefficient i multiplies z^i */
#define VP_FW_POLY_MAX 8
typedef struct {
    float c[VP_FW_POLY_MAX];
    int n; /* degree */
} vp_fw_poly_t;

/* one AFC compensation rebuilt over ticks (afc_comp_spread): the loop's polynomials in the first
 * tick, then one harmonic a tick; the result replaces the channel's g (or the stiff loop's,
 * ch VP_FW_COMP_STIFF) at the end */
#define VP_FW_COMP_STIFF 2u /* comp job: the slave's compensation for the stiff loop */
typedef struct {
    vp_fw_poly_t q[4]; /* Np, Dp (plant), Nc, Dc (controller) */
    float g_re[VP_FW_NH], g_im[VP_FW_NH];
    float omega;  /* rad/s, the speed it is built for */
    float f;      /* VP_FW_COMP_STIFF: the stiff factor it is built for */
    uint8_t busy; /* 0: none under way */
    uint8_t ch;   /* VP_FW_CH2, VP_FW_CH3 or VP_FW_COMP_STIFF */
    uint8_t k;    /* harmonics done */
} vp_fw_comp_job_t;

/* the fundamental orbit as an ellipse, from one orbit estimate (firmware/README.md, "Orbit
 * shape"): x1 + j y1 = P+ e^{j phi3} + P- e^{-j phi3} */
typedef struct {
    float dx_re, dx_im, dy_re, dy_im; /* displacement phasors of x1, y1 at the master angle, um */
    float major_um, minor_um;         /* semi-axes |P+| + |P-|, ||P+| - |P-|| */
    float orient_deg;                 /* major-axis angle from x1, (-90, 90] */
    float ratio;                      /* minor / major, 0..1 */
    float h2;                         /* |2w displacement| / |fundamental| */
    uint8_t sense;                    /* vp_sense_t */
    bool valid;                       /* semi-axes, ratio, 2w content (the estimate is valid) */
    bool orient_valid;                /* orientation defined: ratio <= VP_FW_SHAPE_ROUND */
} vp_fw_shape_t;
#define VP_FW_SHAPE_ROUND 0.99f /* axis ratio above this: a circle, no orientation */
#define VP_FW_SHAPE_FLAT 0.01f  /* axis ratio below this: a line, no sense of rotation */

typedef struct {
    float sx_re, sx_im, sy_re, sy_im;     /* windowed lock-in sums over the current block */
    float s2x_re, s2x_im, s2y_re, s2y_im; /* the same at twice the master angle (2w content) */
    float p2x_re, p2x_im, p2y_re, p2y_im; /* the previous sample's 2w terms */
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
    vp_fw_shape_t shape; /* the last estimate as an ellipse */
    bool valid;
    bool sat;      /* a sample of the current block was clipped */
    uint32_t seq;  /* completed estimates */
    bool wait_rev; /* restarted: collect from the next revolution boundary */
} vp_fw_orbit_t;

/* state of one PID step unit (firmware/core/src/fw_pid.h) */
typedef struct {
    float integ; /* integral term, output units */
} vp_fw_pid_t;

/* a torque lack episode: ticks in which no split of the two drives' torque delivered the
 * difference gamma asked for, recurring within tlim_gap_us of each other */
typedef struct {
    bool active;      /* the last lack is at most tlim_gap_us old */
    uint8_t drive;    /* 2 or 3: the drive whose own demand was further beyond its limit */
    float lack_nm;    /* largest lack of the episode, N m */
    uint32_t t_first; /* first and last tick lacking, us */
    uint32_t t_last;
    uint32_t ticks; /* ticks lacking in the episode */
    /* judged in the present state only (fw_sm.c): since t_eval (state entry, us) */
    uint32_t t_eval;
    float err_deg; /* largest |gamma error| while the episode was active, deg */
    bool speed;    /* the speed lacked (not only gamma): the master's speed torque given up */
} vp_fw_tlim_t;
/* shape mode (VP_MODE_SHAPE): the active target and the on-line model of the orbit family,
 * P(gamma) = A e^{j gamma} + B per axis, identified by recursive least squares from the orbit
 * estimates (firmware/README.md, "Shape targets") */
typedef struct {
    uint8_t kind, sense; /* active target: vp_target_t; 0 either, 1 ccw, 2 cw */
    float ratio, angle;  /* ellipse ratio; angle rad */
    float t[3];          /* the target on the Poincare sphere */
    float a_re[2], a_im[2], b_re[2], b_im[2]; /* model per axis (x1, y1), um */
    float p00, p11, p01_re, p01_im;           /* RLS covariance, shared by both axes */
    float omega;          /* speed the model's measurements are from (0: prior only) */
    float gamma_best_deg; /* the model's best gamma */
    float cost_deg;       /* last measured orbit's shape distance to the target */
    uint32_t updates;     /* measurements taken into the model */
    float center_deg;     /* probing: the gamma probed around */
    uint8_t probe;        /* 0 none, 1 at center + shape_probe_deg, 2 at center - shape_probe_deg */
    bool model_ok;
} vp_fw_shape_loop_t;

/* orbit loop phases */
#define VP_FW_ORB_WAIT 0u    /* gamma reference moving or settling */
#define VP_FW_ORB_MEASURE 1u /* a fresh lock-in block is being collected */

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
    uint8_t enc_counter_prev; /* SYNC counter of the previous ENC sample taken */
    bool enc_fresh, acc_fresh;
    vp_enc_t enc;
    uint8_t enc_frac_bits;     /* of the last sample taken: 0 ENC, VP_ENCF_FRAC_BITS ENCF */
    uint16_t pos_frac[2];      /* each crank's place within its count, 1/65536 count (0x8000: the
                                * count's middle, when only the count is known) */
    uint32_t enc_fine_ticks;   /* ticks whose cranks were placed within their counts (ENCF) */
    uint32_t enc_kind_changes; /* samples of another kind (ENC, ENCF) than the one before */
    vp_acc_t acc;
    bool have_sync, have_enc, have_hb;
    bool acc_expected;
    uint32_t t_sync, t_enc, t_acc, t_hb, t_now;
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
    int64_t gamma_q16; /* measured gamma, (-cpr/2, cpr/2] counts with the positions within
                        * their counts, 1/65536 count */
    float omega[2];    /* rad/s, PLL */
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
    float e_prev[2];    /* position errors of the previous tick, rad */
    vp_fw_pid_t pid[2]; /* loop integrators, N m: [CH2] the slave's phase (or baseline
                         * position) loop, [CH3] the baseline master (the phase design's
                         * master integrates in theta_v) */
    float u_fb[2];      /* feedback torques */
    float ub_prev;      /* the slave's feedback torque of the previous tick (its lead) */
    float u_ff[2];      /* AFC feedforward torques */
    float ff3_slow;     /* the master's AFC torque from its low-passed phasors */
    float tau[2];       /* commanded torque, N m */
    bool enabled;
    bool loop_init;
    bool stiff_off; /* off until the next START (rang or lasted too long) */
    vp_fw_afc_t afc[2];
    vp_fw_comp_job_t comp; /* the compensation rebuild under way */
    float aw[2];    /* N m, applied - wanted of the last tick, for the adaptation (back-calc.) */
    float mu_boost; /* adaptation gain boost left, 1 before LOCKED, decaying to 0 once LOCKED */
    float afc_e2;   /* deg^2, gamma error squared low-passed over afc_quiet_tc_us (LOCKED) */
    /* event-triggered stiff phase loop (fw_stiff.c) */
    float stiff;                /* present factor of the triple pole, 1: the normal loop */
    float soft;                 /* the same below 1: the quiet loop (soft_factor) */
    uint32_t soft_t_off;        /* us, the quiet loop last left for a large error */
    float stiff_e2;             /* deg^2, gamma error squared over the last second */
    float stiff_e0;             /* deg, |gamma error| when the episode began */
    uint32_t stiff_t0;          /* us, the episode's start */
    uint32_t stiff_t_hi;        /* us, last tick with |gamma error| > stiff_on_deg */
    uint32_t stiff_t_arm;       /* us, LOCKED with the reference still since */
    uint32_t stiff_events;      /* episodes since START */
    uint32_t stiff_rings;       /* of those, ended by a ring */
    float stiff_g_re[VP_FW_NH]; /* the slave's AFC compensation for the stiff loop */
    float stiff_g_im[VP_FW_NH];
    float stiff_g_omega, stiff_g_f; /* speed and factor it was computed at */
    float stiff_c_re[2][VP_FW_NH];  /* both channels' AFC phasors when the episode began */
    float stiff_c_im[2][VP_FW_NH];
    uint32_t stiff_t_x; /* us, the gamma error's last crossing of the band (ring) */
    int8_t stiff_side;  /* side of the band it was last on: -1, 0 (inside), +1 */
    uint8_t stiff_fast; /* crossings in a row each within stiff_ring_us */
    float stiff_fmax;   /* the factor episodes begin with (backed off after a ring) */
    float omega_avg;    /* rad/s, master speed low-passed over lock_omega_tc_us (lock criterion) */
    /* torque saturation: sharing and lack (no split held gamma) */
    bool shared_seen, lack_seen; /* since the last STATUS (its flags) */
    bool in_tol, out_tol;
    uint32_t share_ticks; /* ticks the master gave up speed torque for gamma */
    float given_up;       /* N m, master torque applied - wanted, low-passed */
    float lack_gamma;     /* N m, |t2 - t3| beyond 2 tau_max, low-passed (5 ms) */
    vp_fw_tlim_t tlim;    /* the last (or the present) lack episode */
    /* supervision timers */
    uint32_t t_in_tol;  /* time the lock conditions have held */
    uint32_t t_spinup;  /* SPINUP entered (or its speed target changed) */
    uint32_t t_out_tol; /* time |gamma err| exceeded lock_lost */
    /* periodic tx */
    uint32_t t_status, t_orbit, t_hb_tx;
    uint8_t ctr_status, ctr_orbit, ctr_loop, ctr_ack, ctr_shape, ctr_shapeq;
    uint8_t ack_last; /* result of the last accepted CMD, answered again to its duplicates */
    /* freshness (vp/proto.h): this boot's token and command counter, the plant's epoch */
    vp_fv_t fv;
    uint32_t plant_token; /* the plant's epoch token P (FRESH 0x2C1), 0 until one came */
    bool legacy;          /* the protocol before freshness (vp_fw_set_legacy) */
    bool fresh_pending;   /* announce FRESH in this step (boot, the plant booted) */
    uint8_t ctr_fresh;    /* FRESH alive counter */
    uint32_t cmd_refused; /* CMD and SDO downloads refused as not fresh */
    uint32_t dup_frames;  /* frames with one of our own ids from another sender */
    uint32_t echoes;      /* copies of our own recent frames come back: dropped */
    vp_echo_t echo;       /* our last frames sent, to tell an echo from a second sender */
    vp_fw_orbit_t orbit;
    /* orbit loop (VP_MODE_ORBIT) */
    float zeta_ref_deg;     /* target aspect angle atan2(Y, X), (0, 90) deg */
    float zeta_deg;         /* last measured aspect angle */
    float orbit_gamma0;     /* gamma target (deg) when the zeta target was set: trim origin */
    uint32_t orbit_seq;     /* estimate sequence number the loop has used */
    uint32_t orbit_updates; /* corrections computed */
    uint8_t orbit_phase;    /* VP_FW_ORB_* */
    bool orbit_reached;     /* last estimate within orbit_tol_deg of the target */
    bool orbit_sat;         /* gamma held at the trim limit or the absolute range; shape mode:
                             * settled at the best reachable orbit, short of the target */
    vp_fw_shape_loop_t shape;
};
typedef struct vp_fw vp_fw_t;

int vp_fw_init(vp_fw_t *fw, const vp_fw_params_t *p);
size_t vp_fw_step(vp_fw_t *fw, uint32_t now_us, const vp_can_frame_t *rx, size_t nrx,
                  vp_can_frame_t *tx, size_t cap);

/* parameter service (also reachable over SDO 0x602/0x582) */
/* CiA 301 objects of the controller: 0x1000 device type (0), 0x1001 error register, 0x1018
 * identity (vendor 0, this product code and revision, serial 0), all read-only */
#define VP_FW_PRODUCT_CODE 0x76704657u /* "vpFW" */
#define VP_FW_REVISION 0x00010000u
#define VP_FW_OD_PARAM 0x2000u /* 0x2000 + i, sub 0: parameter i, its own type, read/write */
#define VP_FW_OD_DIAG 0x2100u  /* 0x2100 + i, sub 0: diagnostic i, its own type, read-only */
#define VP_FW_SDO_ABORT_TYPE VP_SDO_ABORT_TYPE /* data type / length does not match */
/* 0 ok, else an SDO abort code (VP_SDO_ABORT_*) */
uint32_t vp_fw_od_read(const vp_fw_t *fw, uint16_t index, uint8_t sub, float *value);
uint32_t vp_fw_od_write(vp_fw_t *fw, uint16_t index, uint8_t sub, float value);
/* the same as the SDO server sees them: the 32-bit data in the object's own type (UNSIGNED32 and
 * INTEGER32 as integers, exact beyond 2^24; REAL32 as IEEE 754 bits) */
uint32_t vp_fw_od_read_raw(const vp_fw_t *fw, uint16_t index, uint8_t sub, uint32_t *raw);
uint32_t vp_fw_od_write_raw(vp_fw_t *fw, uint16_t index, uint8_t sub, uint32_t raw);
/* one parameter into a parameter set with its type and range check only (no consistency check
 * with the others: vp_fw_params_check() on the whole set afterwards); 0 or an SDO abort code */
uint32_t vp_fw_param_set(vp_fw_params_t *p, uint16_t index, float value);
/* one parameter of a parameter set as a float; 0 or an SDO abort code */
uint32_t vp_fw_param_get(const vp_fw_params_t *p, uint16_t index, float *value);
/* name of object index (NULL if none), for tools and documentation */
const char *vp_fw_od_name(uint16_t index);

/* The dictionary as a table, for tools and documentation (vp-fw --list-params, --print-ini,
 * --params-md; an EDS later). One source: src/fw_params.def and src/fw_diag.def. */
#define VP_FW_TYPE_INTEGER32 0x0004u /* CiA 301 data type codes */
#define VP_FW_TYPE_UNSIGNED32 0x0007u
#define VP_FW_TYPE_REAL32 0x0008u
#define VP_FW_OBJ_RUNLOCK 0x01u   /* not writable while the drives run (SPINUP, LOCKED, STOPPING) */
#define VP_FW_OBJ_ORBITLOCK 0x02u /* not writable in the orbit mode (the orbit loop owns it) */
#define VP_FW_OBJ_RO 0x04u        /* read-only: a diagnostic */
typedef struct {
    const char *name;
    uint16_t index;   /* object index, sub-index 0 */
    uint16_t type;    /* VP_FW_TYPE_*: the value's own type, and its type over SDO (the integer
                       * types as integers: exact counters, EDS DataType) */
    uint8_t flags;    /* VP_FW_OBJ_* */
    float def;        /* default (parameters; 0 for diagnostics) */
    float min, max;   /* closed range (parameters; 0, 0 for diagnostics) */
    const char *unit; /* "" when dimensionless */
    const char *help;
} vp_fw_obj_info_t;
/* object i of the dictionary, parameters (0x2000...) first, then diagnostics (0x2100...);
 * NULL past the end */
const vp_fw_obj_info_t *vp_fw_obj_info(size_t i);
/* the object at index, NULL if none */
const vp_fw_obj_info_t *vp_fw_obj_find(uint16_t index);

/* parameter indices of the shape mode (fw_params.def): the staged target (kind, ratio, angle,
 * sense in this order) and the compact model's eight ffm_* values */
#define VP_FW_OD_SHAPE_KIND (VP_FW_OD_PARAM + 0x3Eu)
#define VP_FW_OD_FFM_FIRST (VP_FW_OD_PARAM + 0x42u)
#define VP_FW_OD_FFM_LAST (VP_FW_OD_PARAM + 0x49u)

/* Freshness (vp/proto.h, protocol/README.md). vp_fw_init leaves a fixed token (the same in every
 * boot: in-process runs and tests); a controller on a real bus must be given one drawn at boot
 * (getrandom, a hardware RNG), or one from a seed (vp_fv_token) where lockstep logs must be
 * byte-identical run to run. Before the first step; 0 is replaced by a fixed non-zero token.
 * The command counter starts at token >> 16. */
void vp_fw_set_boot_token(vp_fw_t *fw, uint32_t token);
/* the protocol before freshness, for replays of recordings made before it (vp-replay
 * --legacy): CMD and SDO downloads as plain E2E / CANopen, TORQUE with its plain CRC, no FRESH
 * frames, ACK byte 5 zero. Never on a live bus. */
void vp_fw_set_legacy(vp_fw_t *fw, bool on);

/* commands without going through a CMD frame (tests, host tools) */
void vp_fw_command(vp_fw_t *fw, uint8_t cmd, uint8_t flags, float omega, float gamma_deg);

/* orbit mode: from now on gamma is corrected so that zeta = atan2(Y, X) reaches zeta_deg,
 * 0 < zeta_deg < 90 (45: equal amplitudes, towards 0 a flat, towards 90 a tall orbit); -1 when
 * out of range (nothing changed). The trim window is centred on the gamma at which the target
 * is set; the absolute range bounds every target. vp_fw_set_phase_mode() returns to the phase
 * mode with the present gamma target. */
int vp_fw_set_orbit_target(vp_fw_t *fw, float zeta_deg);
void vp_fw_set_phase_mode(vp_fw_t *fw);
/* shape mode: the target staged in shape_kind, shape_ratio, shape_angle_deg, shape_sense becomes
 * active; gamma goes to the model's best at once (feedforward) and, while LOCKED, is corrected
 * from the measured orbit towards the best reachable one. -1 when the staged target is none or
 * not expressible (an ellipse of ratio 0 or 1, a line with a sense): nothing changed. */
int vp_fw_set_shape_target(vp_fw_t *fw);

/* convenience read-outs */
float vp_fw_gamma_deg(const vp_fw_t *fw);     /* measured gamma */
float vp_fw_gamma_err_deg(const vp_fw_t *fw); /* reference - measured */
float vp_fw_gamma_ref_deg(const vp_fw_t *fw); /* slewed reference */

#ifdef __cplusplus
}
#endif
#endif
