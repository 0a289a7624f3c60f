/* Plant: time-domain integration of Eq. (3)-(4) with crank drives and sensors.
 *
 * Integrator: classical RK4 on [q, dq, phi, w] with the current-loop lag integrated exactly
 * (first-order lag of a ZOH command has a closed form, evaluated at the stage times). The crank
 * angles are kept as fraction in [0, 2 pi) plus whole revolutions; cos/sin of the stage angles are
 * obtained by rotating the step-start value by the (small) stage increment with a Taylor series
 * accurate to rounding, and re-synchronised with cos/sin every I/O period. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "vp/freq.h"
#include "vp/model.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define TWO_PI (2.0 * M_PI)

/* ---- kinematics, Eq. (1) ---- */
double vp_slider_s(double r, double l, double a)
{
    double sa = sin(a);
    return r * cos(a) + sqrt(l * l - r * r * sa * sa);
}

double vp_slider_ds(double r, double l, double a)
{
    double sa = sin(a), ca = cos(a);
    return -r * sa * (1.0 + r * ca / sqrt(l * l - r * r * sa * sa));
}

double vp_slider_mean(double r, double l)
{
    /* periodic analytic integrand: the trapezoid rule converges geometrically; 2048 points give
     * the mean to rounding for any r/l <= 0.99 in practice (checked in the tests) */
    const int n = 2048;
    double s = 0;
    for (int j = 0; j < n; j++) {
        s += vp_slider_s(r, l, TWO_PI * j / n);
    }
    return s / n;
}

/* ---- random numbers (xoshiro256**, splitmix64 seeding) ---- */
static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

static uint64_t rng_next(uint64_t s[4])
{
    uint64_t r = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return r;
}

static void rng_seed(uint64_t s[4], uint64_t seed)
{
    for (int i = 0; i < 4; i++) {
        uint64_t z = (seed += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        s[i] = z ^ (z >> 31);
    }
}

/* standard normal deviates by Box-Muller, both of each pair used (the second one is kept) */
static double rng_gauss(vp_plant_t *pl)
{
    if (pl->gauss_have) {
        pl->gauss_have = 0;
        return pl->gauss_spare;
    }
    double u1 = ((rng_next(pl->rng) >> 11) + 0.5) * 0x1.0p-53;
    double u2 = (rng_next(pl->rng) >> 11) * 0x1.0p-53;
    double r = sqrt(-2.0 * log(u1)), a = TWO_PI * u2;
    pl->gauss_spare = r * sin(a);
    pl->gauss_have = 1;
    return r * cos(a);
}

/* ---- derived constants ---- */
static void derive(vp_plant_t *pl)
{
    const vp_params_t *p = &pl->p;
    vp_derived_t *d = &pl->d;
    d->minv_m1 = 1.0 / p->m1;
    for (int i = 0; i < 2; i++) {
        d->ct[i] = cos(p->theta[i]);
        d->st[i] = sin(p->theta[i]);
        d->inv_m2[i] = 1.0 / p->m2[i];
        d->sbar[i] = vp_slider_mean(p->r[i], p->l[i]);
        d->r2[i] = p->r[i] * p->r[i];
        d->l2[i] = p->l[i] * p->l[i];
    }
    d->inv_J = 1.0 / p->J;
    d->e_half = p->lag > 0 ? exp(-0.5 * p->h / p->lag) : 0.0;
    d->e_full = p->lag > 0 ? exp(-p->h / p->lag) : 0.0;
    d->acc_a = 1.0 - exp(-TWO_PI * p->acc_bw * p->h);
    /* white noise of density n through a first-order low-pass: rms = n sqrt(pi/2 fc) */
    d->acc_sigma_g = p->acc_noise * sqrt(0.5 * M_PI * p->acc_bw);
    d->acc_lsb = vp_params_acc_lsb_g(p);
    d->steps_per_io = (int)floor(p->io_period / p->h + 0.5);
    d->w_ref = p->speed_ref > 0 ? p->speed_ref : p->omega;
    d->inv_w_eps = 1.0 / p->w_eps;
    d->rot_c = cos(p->h * p->omega);
    d->rot_s = sin(p->h * p->omega);
    const double hs = p->h / VP_RK4_SUB;
    d->e_half_s = p->lag > 0 ? exp(-0.5 * hs / p->lag) : 0.0;
    d->e_full_s = p->lag > 0 ? exp(-hs / p->lag) : 0.0;
    if (p->lag > 0) { /* x = h/T: T (1 - e^-x) and T^2 (x - (1 - e^-x)), no cancellation */
        double x = p->h / p->lag, em = -expm1(-x), r;
        if (x < 1e-3) { /* x - (1 - e^-x) = x^2/2 - x^3/6 + x^4/24 - ... */
            r = x * x * (0.5 - x * (1.0 / 6 - x * (1.0 / 24 - x / 120)));
        } else {
            r = x - em;
        }
        d->lag_i1 = p->lag * em;
        d->lag_i2 = p->lag * p->lag * r;
    } else {
        d->lag_i1 = d->lag_i2 = 0.0;
    }
    /* Adams (order 6, form for y'' = f) is stable for h |lambda| up to 0.044 for critically
     * damped modes (0.09 on the negative real axis, far more for lightly damped oscillations);
     * keep h |lambda| <= 0.03 without the standstill Coulomb slope (the plant steps RK4 there),
     * and |w| h <= 0.1 for accuracy (its error constant beats RK4's up to about 0.16 per
     * harmonic). Real drives need a current-loop lag > 0: with lag 0 every command change is a
     * jump in the crank acceleration, which costs a multistep method its order. */
    d->ab_ok = p->integrator == VP_INTEG_AUTO && p->h * vp_params_lambda_max(p, 0) <= 0.03 &&
               (p->drive_mode == VP_DRIVE_IDEAL ? p->omega * p->h <= 0.1 : p->lag > 0);
    d->w_ab_lo = 1000.0 * p->w_eps + 4.0 * p->h * (p->tau_max + p->tau_coulomb) * d->inv_J;
    d->w_ab_hi = 0.1 / p->h;
}

/* ---- Adams coefficients for y'' = f (order VP_AB_ORDER = 6, equidistant, newest first) ----
 * v+ = v + h sum_j b_j f_{n-j},  x+ = x + h v + h^2 sum_j bb_j f_{n-j}: the integrals over one step
 * of the polynomial through f_n .. f_{n-5}, plain (b) and with the kernel (t_{n+1} - t)/h (bb).
 * Exact rationals over 10080 (sum b = 1, sum bb = 1/2; tests check exactness on t^k, k <= 5). */
static const double ab_b[VP_AB_ORDER] = {29939.0 / 10080,  -55461.0 / 10080, 69874.0 / 10080,
                                         -51086.0 / 10080, 20139.0 / 10080,  -3325.0 / 10080};
static const double ab_bb[VP_AB_ORDER] = {10852.0 / 10080,  -15487.0 / 10080, 18752.0 / 10080,
                                          -13474.0 / 10080, 5260.0 / 10080,   -863.0 / 10080};

void vp_adams_coefficients(const double **b, const double **bb)
{
    *b = ab_b;
    *bb = ab_bb;
}

/* ---- model core ---- */
typedef struct {
    double acc[4];     /* qdd */
    double alpha[2];   /* crank angular acceleration */
    double alpha_r[2]; /* the same without the motor torque: (F ds/dphi - friction) / J */
    double F[2], ds[2], sd[2], s[2], fric[2];
} vp_eval_t;

static inline double coulomb_sat(double x)
{
    if (x >= 1.0) {
        return 1.0;
    }
    if (x <= -1.0) {
        return -1.0;
    }
    return x * (1.5 - 0.5 * x * x);
}

/* ca, sa: cos/sin of a_i = phi_i - theta_i */
static inline void eval(const vp_plant_t *pl, const double *q, const double *v, const double *ca,
                        const double *sa, const double *w, const double *taum, vp_eval_t *e)
{
    const vp_derived_t *d = &pl->d;
    const vp_params_t *p = &pl->p;
    for (int i = 0; i < 2; i++) {
        double z = d->l2[i] - d->r2[i] * sa[i] * sa[i];
        double root = sqrt(z), iz = 1.0 / z; /* independent: sqrt and divide overlap */
        double s = p->r[i] * ca[i] + root - d->sbar[i];
        double ds = -p->r[i] * sa[i] * (1.0 + p->r[i] * ca[i] * root * iz);
        double sd = ds * w[i];
        e->F[i] = p->k[i] * (q[2 + i] - s) + p->c[i] * (v[2 + i] - sd);
        e->ds[i] = ds;
        e->sd[i] = sd;
        e->s[i] = s;
    }
    double fx = -p->cx * v[0] - p->kx * q[0] + e->F[0] * d->ct[0] + e->F[1] * d->ct[1];
    double fy = -p->cy * v[1] - p->ky * q[1] + e->F[0] * d->st[0] + e->F[1] * d->st[1];
    double ax = fx * d->minv_m1, ay = fy * d->minv_m1;
    e->acc[0] = ax;
    e->acc[1] = ay;
    for (int i = 0; i < 2; i++) {
        e->acc[2 + i] = -e->F[i] * d->inv_m2[i] - (ax * d->ct[i] + ay * d->st[i]);
        e->fric[i] = p->b_visc * w[i] + p->tau_coulomb * coulomb_sat(w[i] * d->inv_w_eps);
        e->alpha_r[i] = (e->F[i] * e->ds[i] - e->fric[i]) * d->inv_J;
        e->alpha[i] = e->alpha_r[i] + taum[i] * d->inv_J;
    }
}

/* rotate (c, s) by angle x (small: Taylor, else libm) */
static inline void rot(double c, double s, double x, double *co, double *so)
{
    double cx, sx;
    if (fabs(x) < 0.02) { /* truncation below x^8/8! < 6.4e-19 */
        double x2 = x * x;
        cx = 1.0 - x2 * (1.0 / 2 - x2 * (1.0 / 24 - x2 * (1.0 / 720)));
        sx = x * (1.0 - x2 * (1.0 / 6 - x2 * (1.0 / 120 - x2 * (1.0 / 5040))));
    } else if (fabs(x) < 0.05) {
        double x2 = x * x;
        cx = 1.0 - x2 * (1.0 / 2 - x2 * (1.0 / 24 - x2 * (1.0 / 720 - x2 * (1.0 / 40320))));
        sx = x * (1.0 - x2 * (1.0 / 6 - x2 * (1.0 / 120 - x2 * (1.0 / 5040 - x2 / 362880.0))));
    } else {
        cx = cos(x);
        sx = sin(x);
    }
    *co = c * cx - s * sx;
    *so = s * cx + c * sx;
}

/* rotate by a tiny angle e (|e| < 1e-3: error < 1e-19), else fall back to rot() */
static inline void rot_small(double c, double s, double e, double *co, double *so)
{
    if (fabs(e) < 1e-3) {
        double e2 = e * e, ce = 1.0 - 0.5 * e2, se = e * (1.0 - e2 * (1.0 / 6));
        *co = c * ce - s * se;
        *so = s * ce + c * se;
    } else {
        rot(c, s, e, co, so);
    }
}

static void set_angle(vp_plant_t *pl, int i, double phi);

static void resync_angles(vp_plant_t *pl)
{
    for (int i = 0; i < 2; i++) {
        if (pl->p.drive_mode == VP_DRIVE_IDEAL) { /* imposed law phi = omega t + phi0 (+ gamma) */
            set_angle(pl, i, pl->p.omega * pl->t + pl->p.phi0 + (i == VP_CH2 ? pl->p.gamma : 0.0));
        }
        double a = pl->phf[i] - pl->p.theta[i];
        pl->cph[i] = cos(a);
        pl->sph[i] = sin(a);
    }
}

static void set_angle(vp_plant_t *pl, int i, double phi)
{
    double r = floor(phi / TWO_PI);
    pl->rev[i] = (int64_t)r;
    pl->phf[i] = phi - r * TWO_PI;
    if (pl->phf[i] >= TWO_PI) { /* rounding */
        pl->phf[i] -= TWO_PI;
        pl->rev[i]++;
    }
    if (pl->phf[i] < 0) {
        pl->phf[i] = 0;
    }
}

/* advance the (revolutions, fraction) angle of crank i by dphi */
static inline void advance_angle(vp_plant_t *pl, int i, double dphi)
{
    pl->phf[i] += dphi;
    if (pl->phf[i] >= TWO_PI) {
        pl->phf[i] -= TWO_PI;
        pl->rev[i]++;
    } else if (pl->phf[i] < 0) {
        pl->phf[i] += TWO_PI;
        pl->rev[i]--;
    }
    if (pl->phf[i] >= TWO_PI || pl->phf[i] < 0) { /* huge step: renormalise */
        double phi = (double)pl->rev[i] * TWO_PI + pl->phf[i];
        set_angle(pl, i, phi);
    }
}

static double clip(double x, double m)
{
    return x > m ? m : (x < -m ? -m : x);
}

/* the right-hand side must be re-evaluated and the Adams history rebuilt (start, parameter
 * change, imposed angle change) */
static void history_reset(vp_plant_t *pl)
{
    pl->hist_valid = 0;
    pl->hist_run = 0;
}

/* both cranks in the Adams regime: clear of the smoothed-Coulomb region (stiff at standstill)
 * and slow enough per step for 6th order to beat RK4 */
static inline int adams_regime(const vp_plant_t *pl)
{
    if (pl->p.drive_mode == VP_DRIVE_IDEAL) {
        return 1;
    }
    for (int i = 0; i < 2; i++) {
        double a = fabs(pl->w[i]);
        if (a < pl->d.w_ab_lo || a > pl->d.w_ab_hi) {
            return 0;
        }
    }
    return 1;
}

/* evaluate the right-hand side at the current state and push it onto the history */
static void history_push(vp_plant_t *pl)
{
    vp_eval_t e;
    eval(pl, pl->q, pl->v, pl->cph, pl->sph, pl->w, pl->taum, &e);
    for (int k = VP_AB_ORDER - 1; k > 0; k--) {
        for (int j = 0; j < 6; j++) {
            pl->hist[k][j] = pl->hist[k - 1][j];
        }
    }
    for (int j = 0; j < 4; j++) {
        pl->hist[0][j] = e.acc[j];
    }
    for (int i = 0; i < 2; i++) {
        pl->hist[0][4 + i] = pl->p.drive_mode == VP_DRIVE_IDEAL ? 0.0 : e.alpha_r[i];
    }
    pl->hist_valid = 1;
    if (adams_regime(pl)) {
        pl->hist_run += pl->hist_run < VP_AB_ORDER;
    } else {
        pl->hist_run = 0;
    }
    pl->acc_last[0] = e.acc[0]; /* true acceleration at the new step point */
    pl->acc_last[1] = e.acc[1];
}

/* motor torque command held over the next physics step (ZOH) */
static void drive_command(vp_plant_t *pl, double cmd[2])
{
    const vp_params_t *p = &pl->p;
    if (p->drive_mode == VP_DRIVE_IDEAL) {
        cmd[0] = cmd[1] = 0.0;
    } else if (p->drive_mode == VP_DRIVE_SPEED) {
        double ref = pl->d.w_ref;
        if (p->speed_ramp > 0) {
            ref = fmin(ref, pl->w_start + p->speed_ramp * pl->t);
        }
        for (int i = 0; i < 2; i++) {
            double errw = ref - pl->w[i];
            pl->speed_int[i] = clip(pl->speed_int[i] + p->speed_ki * errw * p->h, p->tau_max);
            cmd[i] = clip(p->speed_kp * errw + pl->speed_int[i], p->tau_max);
        }
    } else {
        for (int i = 0; i < 2; i++) {
            cmd[i] = clip(pl->tau_cmd_user[i], p->tau_max);
        }
    }
    pl->tau_cmd[0] = cmd[0];
    pl->tau_cmd[1] = cmd[1];
}

/* One classical RK4 step of size h on [q, v, phi, w], the current loop exact at the stage times
 * (e_h = exp(-h/2T), e_f = exp(-h/T)). f0: right-hand side at the current state (history layout)
 * or NULL. Ideal drive: w = omega, no crank dynamics. */
static void step_rk4(vp_plant_t *pl, double h, double e_h, double e_f, const double cmd[2],
                     const double *f0)
{
    const vp_params_t *p = &pl->p;
    const int ideal = p->drive_mode == VP_DRIVE_IDEAL;
    double t1[2], t2[2], t4[2];
    for (int i = 0; i < 2; i++) {
        double dt0 = ideal ? 0.0 : pl->taum[i] - cmd[i];
        t1[i] = p->lag > 0 ? pl->taum[i] : cmd[i];
        t2[i] = cmd[i] + dt0 * e_h;
        t4[i] = cmd[i] + dt0 * e_f;
    }
    double c[2], s[2], q[4], v[4], w[2], cb[2], sb[2];
    double qv2[4], qv3[4], w2[2], w3[2];
    double ch[2], sh[2], cf[2], sf[2]; /* base angle advanced by h/2 w_n and h w_n (off-chain) */
    vp_eval_t e1, e2, e3, e4;
    for (int i = 0; i < 2; i++) {
        cb[i] = pl->cph[i];
        sb[i] = pl->sph[i];
        rot(cb[i], sb[i], 0.5 * h * pl->w[i], &ch[i], &sh[i]);
        rot(cb[i], sb[i], h * pl->w[i], &cf[i], &sf[i]);
    }
    if (f0) {
        for (int j = 0; j < 4; j++) {
            e1.acc[j] = f0[j];
        }
        for (int i = 0; i < 2; i++) {
            e1.alpha[i] = f0[4 + i] + t1[i] * pl->d.inv_J;
        }
    } else {
        eval(pl, pl->q, pl->v, cb, sb, pl->w, t1, &e1);
    }
    if (ideal) {
        e1.alpha[0] = e1.alpha[1] = 0.0;
    }
    for (int j = 0; j < 4; j++) {
        q[j] = pl->q[j] + 0.5 * h * pl->v[j];
        v[j] = pl->v[j] + 0.5 * h * e1.acc[j];
    }
    for (int i = 0; i < 2; i++) {
        w[i] = pl->w[i] + 0.5 * h * e1.alpha[i];
    }
    eval(pl, q, v, ch, sh, w, t2, &e2); /* stage-2 angle phi_n + h/2 w_n: off the chain */
    if (ideal) {
        e2.alpha[0] = e2.alpha[1] = 0.0;
    }
    for (int j = 0; j < 4; j++) {
        qv2[j] = v[j];
        q[j] = pl->q[j] + 0.5 * h * v[j];
        v[j] = pl->v[j] + 0.5 * h * e2.acc[j];
    }
    for (int i = 0; i < 2; i++) {
        w2[i] = w[i];
        /* phi_n + h/2 w2 = (phi_n + h/2 w_n) + h/2 (w2 - w_n), the last term O(h^2) */
        rot_small(ch[i], sh[i], 0.5 * h * (w[i] - pl->w[i]), &c[i], &s[i]);
        w[i] = pl->w[i] + 0.5 * h * e2.alpha[i];
    }
    eval(pl, q, v, c, s, w, t2, &e3);
    if (ideal) {
        e3.alpha[0] = e3.alpha[1] = 0.0;
    }
    for (int j = 0; j < 4; j++) {
        qv3[j] = v[j];
        q[j] = pl->q[j] + h * v[j];
        v[j] = pl->v[j] + h * e3.acc[j];
    }
    for (int i = 0; i < 2; i++) {
        w3[i] = w[i];
        rot_small(cf[i], sf[i], h * (w[i] - pl->w[i]), &c[i], &s[i]);
        w[i] = pl->w[i] + h * e3.alpha[i];
    }
    eval(pl, q, v, c, s, w, t4, &e4);
    if (ideal) {
        e4.alpha[0] = e4.alpha[1] = 0.0;
    }
    for (int j = 0; j < 4; j++) {
        pl->q[j] += h / 6.0 * (pl->v[j] + 2.0 * qv2[j] + 2.0 * qv3[j] + v[j]);
        pl->v[j] += h / 6.0 * (e1.acc[j] + 2.0 * e2.acc[j] + 2.0 * e3.acc[j] + e4.acc[j]);
    }
    for (int i = 0; i < 2; i++) {
        double dphi = h / 6.0 * (pl->w[i] + 2.0 * w2[i] + 2.0 * w3[i] + w[i]);
        rot_small(cf[i], sf[i], dphi - h * pl->w[i], &pl->cph[i], &pl->sph[i]);
        pl->w[i] += h / 6.0 * (e1.alpha[i] + 2.0 * e2.alpha[i] + 2.0 * e3.alpha[i] + e4.alpha[i]);
        advance_angle(pl, i, dphi);
        pl->taum[i] = ideal ? 0.0 : t4[i];
    }
}

/* One Adams step (order 6) from the history; the motor torque (ZOH command through the exact
 * first-order lag) enters the crank equation additively and is integrated in closed form, so
 * the multistep formula only sees the smooth remainder. */
static void step_adams(vp_plant_t *pl, const double cmd[2])
{
    const vp_params_t *p = &pl->p;
    const vp_derived_t *d = &pl->d;
    const double h = p->h, hh = h * h;
    double sv[6], sq[6];
    for (int j = 0; j < 6; j++) { /* oldest first: only the newest term is on the critical path */
        double a = 0.0, b = 0.0;
        for (int k = VP_AB_ORDER - 1; k >= 0; k--) {
            a += ab_b[k] * pl->hist[k][j];
            b += ab_bb[k] * pl->hist[k][j];
        }
        sv[j] = a;
        sq[j] = b;
    }
    for (int j = 0; j < 4; j++) {
        pl->q[j] += h * pl->v[j] + hh * sq[j];
        pl->v[j] += h * sv[j];
    }
    if (p->drive_mode == VP_DRIVE_IDEAL) {
        for (int i = 0; i < 2; i++) {
            double c = pl->cph[i], s = pl->sph[i];
            pl->cph[i] = c * d->rot_c - s * d->rot_s;
            pl->sph[i] = s * d->rot_c + c * d->rot_s;
            advance_angle(pl, i, p->omega * h); /* exact value restored in resync_angles */
        }
        return;
    }
    for (int i = 0; i < 2; i++) {
        double dt0 = pl->taum[i] - cmd[i];
        double i1 = cmd[i] * h + dt0 * d->lag_i1;        /* int taum dt */
        double i2 = 0.5 * cmd[i] * hh + dt0 * d->lag_i2; /* int (t_n+1 - t) taum dt */
        double dphi = h * pl->w[i] + hh * sq[4 + i] + i2 * d->inv_J;
        pl->w[i] += h * sv[4 + i] + i1 * d->inv_J;
        pl->taum[i] = cmd[i] + dt0 * d->e_full;
        rot(pl->cph[i], pl->sph[i], dphi, &pl->cph[i], &pl->sph[i]);
        advance_angle(pl, i, dphi);
    }
}

void vp_plant_step(vp_plant_t *pl)
{
    double cmd[2];
    drive_command(pl, cmd);
    if (!pl->hist_valid) {
        history_push(pl);
    }
    if (pl->d.ab_ok && pl->hist_run >= VP_AB_ORDER) {
        step_adams(pl, cmd);
        pl->n_ab++;
    } else if (!pl->d.ab_ok) { /* integrator rk4, or parameters outside the Adams range */
        step_rk4(pl, pl->p.h, pl->d.e_half, pl->d.e_full, cmd, pl->hist[0]);
        pl->n_rk4++;
    } else { /* building the history, standstill, fast cranks: RK4 sub-steps keep the error of
              * these steps below the Adams steps' (4x the cost, for a few steps) */
        const double hs = pl->p.h / VP_RK4_SUB;
        for (int k = 0; k < VP_RK4_SUB; k++) {
            step_rk4(pl, hs, pl->d.e_half_s, pl->d.e_full_s, cmd, k == 0 ? pl->hist[0] : NULL);
        }
        pl->n_rk4++;
    }
    pl->nstep++;
    pl->t = (double)pl->nstep * pl->p.h;
    history_push(pl);
    if (pl->p.acc_enable) {
        double a = pl->d.acc_a;
        const double ig = 1.0 / 9.80665;
        pl->acc_f[0] += a * (pl->acc_last[0] * ig - pl->acc_f[0]);
        pl->acc_f[1] += a * (pl->acc_last[1] * ig - pl->acc_f[1]);
    }
}

/* ---- sensors ---- */
static void sample_sensors(vp_plant_t *pl)
{
    const vp_params_t *p = &pl->p;
    vp_sensors_t *s = &pl->sens;
    uint32_t cpr = vp_params_counts_per_rev(p);
    for (int i = 0; i < 2; i++) {
        uint32_t frac = (uint32_t)floor(pl->phf[i] * (double)cpr / TWO_PI);
        if (frac >= cpr) {
            frac = cpr - 1;
        }
        s->enc_count[i] =
            p->enc_count0[i] + (uint32_t)((uint64_t)pl->rev[i] * (uint64_t)cpr) + frac;
        s->enc_index[i] = (uint8_t)(p->enc_index && pl->rev[i] != pl->rev_io_start[i]);
        pl->rev_io_start[i] = pl->rev[i];
    }
    s->acc_new = 0;
    /* a sample is due at the first I/O read at or after its time. t and next_acc_t are sums of
     * different increments (h, 1/rate): a tolerance of 1e-9 h let the rounding decide, which
     * at 500 Hz on a 1 kHz tick now and then moved the sampling by one tick (two samples 1 ms
     * apart); 1e-3 h is far above the rounding and far below any real offset */
    if (p->acc_enable && pl->t - pl->next_acc_t > 1.0 / p->acc_rate) {
        pl->next_acc_t = pl->t; /* switched on after a pause (event): sample now, then on rate */
    }
    if (p->acc_enable && pl->t >= pl->next_acc_t - 1e-3 * p->h) {
        s->acc_new = 1;
        s->acc_sat = 0;
        double full = ldexp(1.0, p->acc_bits - 1);
        for (int j = 0; j < 2; j++) {
            double g = pl->acc_f[j] + (j == 1 && p->acc_gravity ? 1.0 : 0.0);
            if (pl->d.acc_sigma_g > 0) {
                g += pl->d.acc_sigma_g * rng_gauss(pl);
            }
            double n = floor(g / pl->d.acc_lsb + 0.5);
            if (n > full - 1) {
                n = full - 1;
                s->acc_sat = 1;
            } else if (n < -full) {
                n = -full;
                s->acc_sat = 1;
            }
            s->acc_raw[j] = (int16_t)n;
        }
        pl->next_acc_t += 1.0 / p->acc_rate;
    }
    if (p->disp_enable) {
        for (int j = 0; j < 2; j++) {
            s->disp[j] = pl->q[j] + (p->disp_noise > 0 ? p->disp_noise * rng_gauss(pl) : 0.0);
        }
    } else {
        s->disp[0] = s->disp[1] = 0.0;
    }
}

static void apply_events(vp_plant_t *pl)
{
    for (;;) {
        int best = -1;
        for (int i = 0; i < pl->p.n_events; i++) {
            if (pl->event_done[i] || !pl->p.events[i].key[0]) {
                continue;
            }
            if (pl->p.events[i].t > pl->t + 1e-9 * pl->p.h) {
                continue;
            }
            if (best < 0 || pl->p.events[i].t < pl->p.events[best].t) {
                best = i;
            }
        }
        if (best < 0) {
            return;
        }
        pl->event_done[best] = 1;
        (void)vp_plant_set_param(pl, pl->p.events[best].key, pl->p.events[best].value, NULL, 0);
    }
}

void vp_plant_step_io_observe(vp_plant_t *pl, vp_observer_fn obs, void *ctx)
{
    if (pl->next_event) {
        apply_events(pl);
    }
    int n = pl->d.steps_per_io;
    for (int k = 0; k < n; k++) {
        vp_plant_step(pl);
        if (obs) {
            obs(pl, ctx);
        }
    }
    resync_angles(pl);
    sample_sensors(pl);
}

void vp_plant_step_io(vp_plant_t *pl)
{
    vp_plant_step_io_observe(pl, NULL, NULL);
}

/* ---- init / accessors ---- */
int vp_plant_init(vp_plant_t *pl, const vp_params_t *p, char *err, size_t errlen)
{
    if (vp_params_validate(p, err, errlen)) {
        return -1;
    }
    memset(pl, 0, sizeof *pl);
    pl->p = *p;
    derive(pl);
    rng_seed(pl->rng, p->seed);
    pl->next_event = p->n_events > 0;
    set_angle(pl, VP_CH2, p->phi0 + p->gamma);
    set_angle(pl, VP_CH3, p->phi0);
    for (int i = 0; i < 2; i++) {
        pl->w[i] = p->drive_mode == VP_DRIVE_IDEAL ? p->omega : 0.0;
        pl->tau_cmd_user[i] = p->torque_cmd0;
        pl->tau_cmd[i] = clip(p->torque_cmd0, p->tau_max);
        pl->rev_io_start[i] = pl->rev[i];
    }
    if (p->init == VP_INIT_STEADY) {
        vp_freq_t fs;
        if (vp_freq_solve(p, p->omega, &fs) == 0) {
            vp_freq_eval(&fs, 0.0, pl->q, pl->v);
            for (int i = 0; i < 2; i++) {
                pl->w[i] = p->omega;
                if (p->drive_mode == VP_DRIVE_SPEED) {
                    double tl = p->b_visc * p->omega + p->tau_coulomb - fs.tau_load_mean[i];
                    pl->speed_int[i] = clip(tl, p->tau_max);
                    pl->taum[i] = pl->speed_int[i];
                } else if (p->drive_mode == VP_DRIVE_TORQUE) {
                    pl->taum[i] = pl->tau_cmd[i];
                }
            }
        }
    }
    pl->w_start = pl->w[VP_CH3];
    resync_angles(pl);
    vp_truth_t t;
    vp_plant_truth(pl, &t);
    pl->acc_f[0] = t.ax1 / 9.80665;
    pl->acc_f[1] = t.ay1 / 9.80665;
    pl->next_acc_t = pl->p.io_period; /* the first I/O read, then every 1/rate */
    sample_sensors(pl);
    if (pl->next_event) {
        apply_events(pl);
    }
    return 0;
}

int vp_plant_set_param(vp_plant_t *pl, const char *key, const char *value, char *err, size_t errlen)
{
    vp_params_t q = pl->p;
    q.n_events = 0;
    if (vp_params_set(&q, key, value, err, errlen) || vp_params_validate(&q, err, errlen)) {
        return -1;
    }
    q.n_events = pl->p.n_events;
    pl->p = q;
    derive(pl);
    if (!strcmp(key, "seed")) {
        rng_seed(pl->rng, q.seed);
        pl->gauss_have = 0;
    }
    /* sensor-only keys leave the dynamics (and the trajectory, bit for bit) alone */
    if (!strcmp(key, "seed") || !strncmp(key, "acc.", 4) || !strncmp(key, "disp.", 5) ||
        !strncmp(key, "enc.", 4)) {
        return 0;
    }
    history_reset(pl); /* the right-hand side changed: the Adams history is stale */
    if (q.drive_mode == VP_DRIVE_IDEAL) {
        /* the imposed law phi = omega t + phi0 (+ gamma) holds from now on (freq_hz, phi0_deg,
         * gamma_deg or the switch to ideal): angles and speed follow at once */
        for (int i = 0; i < 2; i++) {
            pl->w[i] = q.omega;
        }
        resync_angles(pl);
    }
    if (!strncmp(key, "theta", 5)) {
        resync_angles(pl);
    }
    return 0;
}

void vp_plant_set_torque(vp_plant_t *pl, const double tau_cmd[2])
{
    for (int i = 0; i < 2; i++) {
        pl->tau_cmd_user[i] = isfinite(tau_cmd[i]) ? tau_cmd[i] : 0.0;
        if (pl->p.drive_mode == VP_DRIVE_TORQUE) {
            pl->tau_cmd[i] = clip(pl->tau_cmd_user[i], pl->p.tau_max);
        }
    }
}

double vp_plant_time(const vp_plant_t *pl)
{
    return pl->t;
}

void vp_plant_sensors(const vp_plant_t *pl, vp_sensors_t *s)
{
    *s = pl->sens;
}

void vp_plant_truth(const vp_plant_t *pl, vp_truth_t *t)
{
    vp_eval_t e;
    double tz[2] = {pl->taum[0], pl->taum[1]};
    memset(t, 0, sizeof *t);
    eval(pl, pl->q, pl->v, pl->cph, pl->sph, pl->w, tz, &e);
    t->t = pl->t;
    t->x1 = pl->q[0];
    t->y1 = pl->q[1];
    t->u2 = pl->q[2];
    t->u3 = pl->q[3];
    t->vx1 = pl->v[0];
    t->vy1 = pl->v[1];
    t->vu2 = pl->v[2];
    t->vu3 = pl->v[3];
    t->ax1 = e.acc[0];
    t->ay1 = e.acc[1];
    for (int i = 0; i < 2; i++) {
        t->phi[i] = (double)pl->rev[i] * TWO_PI + pl->phf[i];
        t->dphi[i] = pl->w[i];
        t->tau_load[i] = e.F[i] * e.ds[i];
        t->F[i] = e.F[i];
        t->s[i] = e.s[i];
        t->ds_dphi[i] = e.ds[i];
        t->au[i] = e.acc[2 + i];
        t->tau_fric[i] = e.fric[i];
        t->p_link[i] = -e.F[i] * e.sd[i];
        t->acc_filt[i] = pl->acc_f[i];
        if (pl->p.drive_mode == VP_DRIVE_IDEAL) {
            /* torque an ideal drive must deliver: J phi'' = 0 */
            t->tau_motor[i] = e.fric[i] - t->tau_load[i];
            t->tau_cmd[i] = t->tau_motor[i];
        } else {
            t->tau_motor[i] = pl->taum[i];
            t->tau_cmd[i] = pl->tau_cmd[i];
        }
    }
}

void vp_plant_get_state(const vp_plant_t *pl, double y[VP_NSTATE])
{
    for (int j = 0; j < 4; j++) {
        y[j] = pl->q[j];
        y[4 + j] = pl->v[j];
    }
    for (int i = 0; i < 2; i++) {
        y[8 + i] = (double)pl->rev[i] * TWO_PI + pl->phf[i];
        y[10 + i] = pl->w[i];
        y[12 + i] = pl->taum[i];
    }
}

void vp_plant_rhs(const vp_plant_t *pl, const double y[VP_NSTATE], const double tau_cmd[2],
                  double dy[VP_NSTATE])
{
    double ca[2], sa[2], w[2], tm[2];
    vp_eval_t e;
    int ideal = pl->p.drive_mode == VP_DRIVE_IDEAL;
    for (int i = 0; i < 2; i++) {
        double a = y[8 + i] - pl->p.theta[i];
        ca[i] = cos(a);
        sa[i] = sin(a);
        w[i] = ideal ? pl->p.omega : y[10 + i];
        tm[i] = pl->p.lag > 0 ? y[12 + i] : tau_cmd[i];
    }
    eval(pl, y, y + 4, ca, sa, w, tm, &e);
    for (int j = 0; j < 4; j++) {
        dy[j] = y[4 + j];
        dy[4 + j] = e.acc[j];
    }
    for (int i = 0; i < 2; i++) {
        dy[8 + i] = w[i];
        dy[10 + i] = ideal ? 0.0 : e.alpha[i];
        dy[12 + i] = (ideal || pl->p.lag <= 0) ? 0.0 : (tau_cmd[i] - y[12 + i]) / pl->p.lag;
    }
}
