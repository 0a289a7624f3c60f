/* vibrophase plant parameters: the struct, THE parameter table, defaults, presets, checks.
 *
 * Pure (libm only, no text parsing, no formatting): the table is data (name, type, default,
 * range, unit, help per key); text goes through plant/config (params_text.h), which parses
 * KEY=VALUE and INI files, formats messages and prints the lists and docs from this table.
 * Struct units: SI, angles in rad; a key's text is in its unit (`*_deg` in degrees, `h_us` in
 * microseconds...): struct value = text value x scale.
 */
#ifndef VP_PARAMS_H
#define VP_PARAMS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VP_CH2 0
#define VP_CH3 1

#define VP_MAX_EVENTS 16
#define VP_MAX_HARMONICS 32

typedef enum { VP_DRIVE_IDEAL = 0, VP_DRIVE_TORQUE = 1, VP_DRIVE_SPEED = 2 } vp_drive_mode_t;
typedef enum { VP_INIT_REST = 0, VP_INIT_STEADY = 1 } vp_init_mode_t;
/* Integrator: auto = 6th-order Adams for the second-order system where it is stable and accurate
 * (running cranks), RK4 elsewhere (start-up history, standstill, after parameter changes); rk4 =
 * classical RK4 on every step. See plant/README.md, "Integrator choice". */
typedef enum { VP_INTEG_AUTO = 0, VP_INTEG_RK4 = 1 } vp_integrator_t;

/* a parameter value in struct units: .d for VP_PT_DBL, .i for VP_PT_INT / VP_PT_ENUM, .u for
 * VP_PT_U32 / VP_PT_U64 */
typedef union {
    double d;
    int64_t i;
    uint64_t u;
} vp_pvalue_t;

/* A disturbance: at time t (s; the first I/O boundary at or after it) parameter `param` (an
 * index into the table, never an event) takes `value`. param < 0: an empty slot. */
typedef struct {
    double t;
    int param;
    vp_pvalue_t value;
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
    int enc_index;  /* index pulse enabled */
    int enc_interp; /* interpolating input: the place within the count (ENCF, 1/16 count) */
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

/* ---- the parameter table ---- */
typedef enum { VP_PT_DBL, VP_PT_INT, VP_PT_U32, VP_PT_U64, VP_PT_ENUM } vp_ptype_t;

/* flags of a table entry */
#define VP_PF_LO_OPEN 0x01u /* value > lo (else >= lo) */
#define VP_PF_NO_HI 0x02u   /* no upper bound (hi unused) */
#define VP_PF_ANY 0x04u     /* no range at all: any value of the type (doubles still finite) */
#define VP_PF_SENSOR 0x08u  /* a sensor key: changing it leaves the trajectory bit for bit alone */
#define VP_PF_ANGLE 0x10u   /* a guide angle: the crank-angle cos/sin are re-derived on change */

typedef struct {
    const char *key;
    size_t off, size;              /* field in vp_params_t */
    double scale;                  /* struct value = text value x scale */
    double def;                    /* default, struct units (VP_PT_DBL) or the integer value */
    double lo, hi;                 /* range, struct units (see the flags) */
    const char *const *enum_names; /* VP_PT_ENUM: names of the values 0.., NULL-terminated */
    const char *unit, *help;       /* the text unit of the key; one line of help */
    const char *cross;             /* further conditions checked with other keys, or NULL */
    vp_ptype_t type;
    unsigned flags; /* VP_PF_* */
} vp_param_desc_t;

/* the table (n entries); the index of an entry is the parameter's id */
const vp_param_desc_t *vp_params_table(size_t *n);
/* the field of parameter id as a value / written from one (struct units); -1 bad id */
int vp_params_value(const vp_params_t *p, int id, vp_pvalue_t *v);
int vp_params_put(vp_params_t *p, int id, vp_pvalue_t v);

/* every table entry at its default, no events */
void vp_params_default(vp_params_t *p);

/* ---- presets (Fig. 2): gamma, theta2, theta3, r2, r3 on top of the baseline machine ---- */
typedef struct {
    const char *name, *description;
    double gamma_deg, theta2_deg, theta3_deg, r2, r3;
} vp_preset_t;
const vp_preset_t *vp_params_presets(size_t *n);
void vp_params_apply_preset(vp_params_t *p, const vp_preset_t *ps);

/* ---- checks: structured results, worded by plant/config (vp_param_err_format) ---- */
typedef enum {
    VP_PE_OK = 0,
    VP_PE_RANGE,    /* param's value outside its table range */
    VP_PE_ENUM,     /* param's value is none of its names */
    VP_PE_LESS,     /* param must be < other (r < l) */
    VP_PE_BELOW,    /* param must be >= other (io period >= h) */
    VP_PE_MULTIPLE, /* param must be an integer multiple of other (io period of h) */
    VP_PE_RATE,     /* param must be <= 1 / other (accelerometer rate and io period) */
    VP_PE_TICK,     /* param (h) too large for the highest natural frequency `limit` */
    VP_PE_N_EVENTS, /* n_events outside 0..VP_MAX_EVENTS (value) */
    VP_PE_EVENT,    /* an event names no parameter (param = its id) */
    VP_PE_BOUND,    /* no bound on the natural frequencies (an eigenvalue not finite) */
} vp_perr_code_t;

typedef struct {
    vp_perr_code_t code;
    int param, other; /* table ids (-1 none) */
    double value;     /* param's value, struct units */
    double other_value, limit;
    int event; /* >= 0: the check failed once event `event` of the schedule was applied */
    double event_t;
    int event_param;
    vp_pvalue_t event_value;
} vp_param_err_t;

/* 0 valid; -1 with e filled (e may be NULL). Checks every parameter against its range, the
 * conditions between them, and every intermediate state of the event schedule. */
int vp_params_check(const vp_params_t *p, vp_param_err_t *e);

double vp_params_acc_lsb_g(const vp_params_t *p);
uint32_t vp_params_counts_per_rev(const vp_params_t *p);

/* Highest natural frequency |lambda|max of the linear mechanical part (rad/s), from the roots of
 * det(K + sC + s^2 M) = 0. Also returns the slowest decay rate (min -Re lambda) if non-NULL. */
double vp_params_max_eigen(const vp_params_t *p, double *slowest_decay);
/* Largest |lambda| (rad/s) the integrator sees: the mechanical modes and, with real drives, the
 * link stiffness and damping seen through the crank, viscous friction and the speed loop; plus the
 * smoothed-Coulomb slope at standstill if coulomb != 0. */
double vp_params_lambda_max(const vp_params_t *p, int coulomb);

#ifdef __cplusplus
}
#endif
#endif
