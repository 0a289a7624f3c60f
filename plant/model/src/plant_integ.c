/* The plant's integrators: a 6th-order Adams method for the second-order system while both
 * cranks run, classical RK4 (as h/4 sub-steps, or plain at h) where that does not apply, the
 * motor torque (ZOH command through the exact first-order current loop) integrated in closed
 * form; the drive command (torque or speed mode). See plant/README.md, "Integrator choice". */
#include <math.h>

#include "plant_internal.h"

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

/* the right-hand side must be re-evaluated and the Adams history rebuilt (start, parameter
 * change, imposed angle change) */
void pl_history_reset(vp_plant_t *pl)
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
        const double ig = 1.0 / VP_G0;
        pl->acc_f[0] += a * (pl->acc_last[0] * ig - pl->acc_f[0]);
        pl->acc_f[1] += a * (pl->acc_last[1] * ig - pl->acc_f[1]);
    }
}

void vp_plant_step_io_observe(vp_plant_t *pl, vp_observer_fn obs, void *ctx)
{
    if (pl->next_event) {
        pl_apply_events(pl);
    }
    int n = pl->d.steps_per_io;
    for (int k = 0; k < n; k++) {
        vp_plant_step(pl);
        if (obs) {
            obs(pl, ctx);
        }
    }
    pl_resync_angles(pl);
    pl_sample_sensors(pl);
}

void vp_plant_step_io(vp_plant_t *pl)
{
    vp_plant_step_io_observe(pl, NULL, NULL);
}
