/* Plant: state, initialisation, parameter changes and events, truth and the right-hand side
 * for external solvers. Time-domain integration of Eq. (3)-(4) with the crank drives
 * (plant_integ.c: 6th-order Adams while the cranks run, RK4 elsewhere, the current loop exact);
 * sensors in plant_sensors.c. Crank angles are kept as whole revolutions plus a fraction in
 * [0, 2 pi); their cos/sin are rotated by the step increment and resynchronised with libm every
 * I/O period. */
#include <math.h>
#include <string.h>

#include "plant_internal.h"
#include "vp/freq.h"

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

/* ---- derived constants ---- */
void pl_derive(vp_plant_t *pl)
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
    d->acc_sigma_g = p->acc_noise * sqrt(0.5 * VP_PI * p->acc_bw);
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

void pl_resync_angles(vp_plant_t *pl)
{
    for (int i = 0; i < 2; i++) {
        if (pl->p.drive_mode == VP_DRIVE_IDEAL) { /* imposed law phi = omega t + phi0 (+ gamma) */
            pl_set_angle(pl, i,
                         pl->p.omega * pl->t + pl->p.phi0 + (i == VP_CH2 ? pl->p.gamma : 0.0));
        }
        double a = pl->phf[i] - pl->p.theta[i];
        pl->cph[i] = cos(a);
        pl->sph[i] = sin(a);
    }
}

void pl_set_angle(vp_plant_t *pl, int i, double phi)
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

void pl_apply_events(vp_plant_t *pl)
{
    for (;;) {
        int best = -1;
        for (int i = 0; i < pl->p.n_events; i++) {
            if (pl->event_done[i] || pl->p.events[i].param < 0) {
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
        (void)vp_plant_set_value(pl, pl->p.events[best].param, pl->p.events[best].value, NULL);
    }
}

/* ---- init / accessors ---- */
int vp_plant_init(vp_plant_t *pl, const vp_params_t *p, vp_param_err_t *e)
{
    if (vp_params_check(p, e)) {
        return -1;
    }
    memset(pl, 0, sizeof *pl);
    pl->p = *p;
    pl_derive(pl);
    pl_rng_seed(pl->rng, p->seed);
    pl->next_event = p->n_events > 0;
    pl_set_angle(pl, VP_CH2, p->phi0 + p->gamma);
    pl_set_angle(pl, VP_CH3, p->phi0);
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
    pl_resync_angles(pl);
    vp_truth_t t;
    vp_plant_truth(pl, &t);
    pl->acc_f[0] = t.ax1 / VP_G0;
    pl->acc_f[1] = t.ay1 / VP_G0;
    pl->next_acc_t = pl->p.io_period; /* the first I/O read, then every 1/rate */
    pl_sample_sensors(pl);
    if (pl->next_event) {
        pl_apply_events(pl);
    }
    return 0;
}

int vp_plant_set_value(vp_plant_t *pl, int id, vp_pvalue_t v, vp_param_err_t *e)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    vp_params_t q = pl->p;
    q.n_events = 0;
    if (id < 0 || (size_t)id >= n || vp_params_put(&q, id, v) != 0 || vp_params_check(&q, e)) {
        return -1;
    }
    q.n_events = pl->p.n_events;
    pl->p = q;
    pl_derive(pl);
    if (t[id].off == offsetof(vp_params_t, seed)) {
        pl_rng_seed(pl->rng, q.seed);
        pl->gauss_have = 0;
    }
    /* sensor-only keys leave the dynamics (and the trajectory, bit for bit) alone */
    if (t[id].flags & VP_PF_SENSOR) {
        return 0;
    }
    pl_history_reset(pl); /* the right-hand side changed: the Adams history is stale */
    if (q.drive_mode == VP_DRIVE_IDEAL) {
        /* the imposed law phi = omega t + phi0 (+ gamma) holds from now on (freq_hz, phi0_deg,
         * gamma_deg or the switch to ideal): angles and speed follow at once */
        for (int i = 0; i < 2; i++) {
            pl->w[i] = q.omega;
        }
        pl_resync_angles(pl);
    }
    if (t[id].flags & VP_PF_ANGLE) {
        pl_resync_angles(pl);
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
