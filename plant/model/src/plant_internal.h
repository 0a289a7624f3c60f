/* Internals of the plant model shared by its translation units (plant.c: state, init,
 * parameters, truth; plant_integ.c: the integrators and the drives; plant_sensors.c: encoders,
 * accelerometer, displacement sensor, noise). Not installed: include/ has the API. */
#ifndef VP_PLANT_INTERNAL_H
#define VP_PLANT_INTERNAL_H

#include <math.h>

#include "vp/model.h"
#include "vp/vpmath.h"

#define TWO_PI (2.0 * VP_PI)

/* ---- the right-hand side of Eq. (1), (3), (4) with the crank drives ---- */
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

static inline double clip(double x, double m)
{
    return x > m ? m : (x < -m ? -m : x);
}

/* the (revolutions, fraction) angle of crank i set to phi */
void pl_set_angle(vp_plant_t *pl, int i, double phi);
/* ideal drive: angles from the imposed law; cos/sin of phi - theta from libm */
void pl_resync_angles(vp_plant_t *pl);
/* derived constants from pl->p */
void pl_derive(vp_plant_t *pl);
/* the right-hand side must be re-evaluated and the Adams history rebuilt */
void pl_history_reset(vp_plant_t *pl);
/* the events due at the present time applied */
void pl_apply_events(vp_plant_t *pl);
/* sensors sampled at an I/O boundary (plant_sensors.c) */
void pl_sample_sensors(vp_plant_t *pl);
void pl_rng_seed(uint64_t s[4], uint64_t seed);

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
        pl_set_angle(pl, i, phi);
    }
}

#endif
