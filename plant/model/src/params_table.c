/* THE plant parameter table: every key with its type, field, text scale, default, range, unit
 * and help. Defaults (vp_params_default), checks (vp_params_check), text parsing and printing
 * (plant/config), --list-params, --print-ini and the parameter list of plant/README.md all come
 * from here. Defaults and ranges are in struct units (SI, rad). */
#include "vp/params.h"
#include "vp/vpmath.h"

#include <stddef.h>

#define DEG VP_RAD_PER_DEG
#define HZ (2.0 * VP_PI) /* Hz -> rad/s */

static const char *const drive_names[] = {"ideal", "torque", "speed", NULL};
static const char *const init_names[] = {"rest", "steady", NULL};
static const char *const integ_names[] = {"auto", "rk4", NULL};

#define F(f) .off = offsetof(vp_params_t, f), .size = sizeof(((vp_params_t *)0)->f)
#define E(k, t, f, sc, d, l, h, fl, names, u, hp, cr)                                              \
    {                                                                                              \
        .key = (k), .type = (t), F(f), .scale = (sc), .def = (d), .lo = (l), .hi = (h),            \
        .flags = (fl), .enum_names = (names), .unit = (u), .help = (hp), .cross = (cr)             \
    }
/* a double in (0, hi] / [0, hi] / a range with flags; an int in [lo, hi]; 0/1; an enum */
#define POS(key, f, scale, def, hi, unit, help)                                                    \
    E(key, VP_PT_DBL, f, scale, def, 0.0, hi, VP_PF_LO_OPEN, NULL, unit, help, NULL)
#define NONNEG(key, f, scale, def, hi, unit, help)                                                 \
    E(key, VP_PT_DBL, f, scale, def, 0.0, hi, 0u, NULL, unit, help, NULL)
#define RANGE(key, f, scale, def, lo, hi, fl, unit, help, cross)                                   \
    E(key, VP_PT_DBL, f, scale, def, lo, hi, fl, NULL, unit, help, cross)
#define INT(key, f, def, lo, hi, fl, unit, help)                                                   \
    E(key, VP_PT_INT, f, 1.0, def, lo, hi, fl, NULL, unit, help, NULL)
#define U32(key, f, def, lo, hi, fl, unit, help)                                                   \
    E(key, VP_PT_U32, f, 1.0, def, lo, hi, fl, NULL, unit, help, NULL)
#define FLAG(key, f, def, fl, help) INT(key, f, def, 0, 1, fl, "0/1", help)
#define ENUM(key, f, def, names, help)                                                             \
    E(key, VP_PT_ENUM, f, 1.0, def, 0, 0, 0u, names, "-", help, NULL)

static const vp_param_desc_t table[] = {
    POS("m1", m1, 1, 50.0, 1e6, "kg", "working-body mass m1"),
    POS("m2", m2[0], 1, 5.0, 1e6, "kg", "auxiliary mass m2"),
    POS("m3", m2[1], 1, 5.0, 1e6, "kg", "auxiliary mass m3"),
    POS("kx", kx, 1, 1e5, 1e12, "N/m", "support stiffness x"),
    POS("ky", ky, 1, 1e5, 1e12, "N/m", "support stiffness y"),
    NONNEG("cx", cx, 1, 224.0, 1e9, "N s/m", "support damping x"),
    NONNEG("cy", cy, 1, 224.0, 1e9, "N s/m", "support damping y"),
    POS("k2", k[0], 1, 5e4, 1e12, "N/m", "link 2 stiffness"),
    POS("k3", k[1], 1, 5e4, 1e12, "N/m", "link 3 stiffness"),
    NONNEG("c2", c[0], 1, 100.0, 1e9, "N s/m", "link 2 damping"),
    NONNEG("c3", c[1], 1, 100.0, 1e9, "N s/m", "link 3 damping"),
    RANGE("r2", r[0], 1, 0.02, 0.0, 0.0, VP_PF_LO_OPEN | VP_PF_NO_HI, "m", "crank radius 2",
          "< l2"),
    RANGE("r3", r[1], 1, 0.02, 0.0, 0.0, VP_PF_LO_OPEN | VP_PF_NO_HI, "m", "crank radius 3",
          "< l3"),
    POS("l2", l[0], 1, 0.10, 100.0, "m", "connecting-rod length 2"),
    POS("l3", l[1], 1, 0.10, 100.0, "m", "connecting-rod length 3"),
    RANGE("theta2_deg", theta[0], DEG, -135.0 * DEG, -1e4, 1e4, VP_PF_ANGLE, "deg",
          "guide 2 angle from x1", NULL),
    RANGE("theta3_deg", theta[1], DEG, -45.0 * DEG, -1e4, 1e4, VP_PF_ANGLE, "deg",
          "guide 3 angle from x1", NULL),
    RANGE("gamma_deg", gamma, DEG, -90.0 * DEG, -1e4, 1e4, 0u, "deg",
          "crank-pin offset, phi2 = phi + gamma", NULL),
    RANGE("phi0_deg", phi0, DEG, 0.0, -1e4, 1e4, 0u, "deg", "initial crank angle phi3(0)", NULL),
    POS("freq_hz", omega, HZ, 2.0 * VP_PI * 15.0, HZ * 1000.0, "Hz",
        "crank speed omega/2pi (ideal drive; frequency solution)"),
    INT("harmonics", harmonics, 8, 3, VP_MAX_HARMONICS, 0u, "-",
        "harmonics of the frequency solution"),
    RANGE("h_us", h, 1e-6, 100e-6, 1e-7, 0.01, 0u, "us", "physics step",
          "h |lambda|max <= 2 (RK4 stability)"),
    ENUM("integrator", integrator, VP_INTEG_AUTO, integ_names,
         "auto (6th-order Adams while the cranks run, RK4 elsewhere) | rk4"),
    RANGE("io_us", io_period, 1e-6, 1e-3, 0.0, 1.0, VP_PF_LO_OPEN, "us", "I/O period",
          ">= h_us, integer multiple of h_us"),
    ENUM("init", init, VP_INIT_REST, init_names,
         "initial state: rest | steady (steady-state orbit)"),
    ENUM("drive.mode", drive_mode, VP_DRIVE_IDEAL, drive_names, "ideal | torque | speed"),
    POS("drive.J", J, 1, 0.05, 1e6, "kg m^2", "rotor inertia at the crank"),
    POS("drive.tau_max", tau_max, 1, 60.0, 1e7, "N m", "motor torque limit at the crank"),
    NONNEG("drive.lag_ms", lag, 1e-3, 1e-3, 1.0, "ms", "current-loop time constant"),
    NONNEG("drive.b", b_visc, 1, 0.01, 1e6, "N m s/rad", "viscous friction"),
    NONNEG("drive.tc", tau_coulomb, 1, 0.5, 1e6, "N m", "Coulomb friction"),
    POS("drive.w_eps", w_eps, 1, 0.01, 1e3, "rad/s", "Coulomb smoothing speed"),
    RANGE("drive.torque", torque_cmd0, 1, 0.0, -1e7, 1e7, 0u, "N m",
          "initial torque command (torque mode)", NULL),
    NONNEG("drive.speed_hz", speed_ref, HZ, 0.0, HZ * 1000.0, "Hz",
           "speed-mode reference (0 = freq_hz)"),
    NONNEG("drive.kp", speed_kp, 1, 5.0, 1e6, "N m s/rad", "speed-loop proportional gain"),
    NONNEG("drive.ki", speed_ki, 1, 100.0, 1e9, "N m/rad", "speed-loop integral gain"),
    RANGE("drive.ramp_hz_s", speed_ramp, HZ, 2.0 * VP_PI * 10.0, 0.0, 0.0, VP_PF_NO_HI, "Hz/s",
          "speed reference ramp (0 = step)", NULL),
    U32("enc.lines", enc_lines, 4096, 1, 16777216.0, VP_PF_SENSOR, "lines",
        "encoder lines per rev (x4 decoding)"),
    U32("enc.count0_2", enc_count0[0], 0, 0, 0, VP_PF_ANY | VP_PF_SENSOR, "counts",
        "initial counter channel 2"),
    U32("enc.count0_3", enc_count0[1], 0, 0, 0, VP_PF_ANY | VP_PF_SENSOR, "counts",
        "initial counter channel 3"),
    FLAG("enc.index", enc_index, 1, VP_PF_SENSOR, "index pulse at phi = 0 mod 2pi"),
    FLAG("enc.interp", enc_interp, 1, VP_PF_SENSOR,
         "interpolating input: the place within the count from the edge times, sent as ENCF in "
         "1/16 count (0: a plain counter, ENC)"),
    FLAG("acc.enable", acc_enable, 1, VP_PF_SENSOR, "accelerometer on m1"),
    RANGE("acc.range_g", acc_range_g, 1, 16.0, 0.0, 1e4, VP_PF_LO_OPEN | VP_PF_SENSOR, "g",
          "full-scale range +-", NULL),
    INT("acc.bits", acc_bits, 16, 2, 16, VP_PF_SENSOR, "bits", "resolution"),
    RANGE("acc.noise_ug", acc_noise, 1e-6, 150e-6, 0.0, 1.0, VP_PF_SENSOR, "ug/sqrt(Hz)",
          "noise density", NULL),
    RANGE("acc.bw_hz", acc_bw, 1, 500.0, 0.0, 1e6, VP_PF_LO_OPEN | VP_PF_SENSOR, "Hz",
          "first-order low-pass bandwidth", NULL),
    RANGE("acc.rate_hz", acc_rate, 1, 500.0, 0.0, 0.0, VP_PF_LO_OPEN | VP_PF_NO_HI | VP_PF_SENSOR,
          "Hz", "sample rate", "<= 1/io period"),
    FLAG("acc.gravity", acc_gravity, 0, VP_PF_SENSOR, "add +1 g on y"),
    FLAG("disp.enable", disp_enable, 0, VP_PF_SENSOR, "displacement sensor x1, y1"),
    RANGE("disp.noise_um", disp_noise, 1e-6, 0.0, 0.0, 1.0, VP_PF_SENSOR, "um",
          "displacement sensor noise rms", NULL),
    E("seed", VP_PT_U64, seed, 1.0, 1, 0, 0, VP_PF_ANY | VP_PF_SENSOR, NULL, "-",
      "sensor noise seed", NULL),
};

const vp_param_desc_t *vp_params_table(size_t *n)
{
    *n = sizeof table / sizeof table[0];
    return table;
}
