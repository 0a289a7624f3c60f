/* Trajectory synthesis from the frequency-domain model: the orbit family over gamma, the best
 * gamma for a target shape, a verdict, the geometry change that would reach it (vp/synth.h). */
#include "vp/synth.h"

#include <math.h>
#include <string.h>

#include "vp/freq.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define DEG (M_PI / 180.0)

void vp_syn_tol_default(vp_syn_tol_t *t)
{
    t->line_ratio = 0.02;
    t->circle_ratio = 0.98;
    t->ratio_rel = 0.02;
    t->angle = 1.0 * DEG;
    t->zeta = 0.5 * DEG;
    t->best_ratio = 0.1;
    t->best_angle = 5.0 * DEG;
}

int vp_syn_target_check(const vp_syn_target_t *t)
{
    if (!isfinite(t->angle) || t->sense < -1 || t->sense > 1) {
        return -2;
    }
    switch (t->kind) {
    case VP_SYN_ZETA:
        return (t->angle > 0.0 && t->angle < 0.5 * M_PI) ? 0 : -2;
    case VP_SYN_LINE:
        return t->sense == 0 ? 0 : -2; /* a line has no sense of rotation */
    case VP_SYN_ELLIPSE:
        return (t->ratio > 0.0 && t->ratio < 1.0) ? 0 : -2; /* 0: a line, 1: a circle */
    case VP_SYN_CIRCLE:
        return 0;
    default:
        return -2;
    }
}

static double wrap_half(double a)
{ /* to (-pi/2, pi/2] */
    a = fmod(a, M_PI);
    if (a <= -0.5 * M_PI) {
        a += M_PI;
    }
    if (a > 0.5 * M_PI) {
        a -= M_PI;
    }
    return a;
}

/* the fundamental displacement phasors of x1, y1 relative to phi3 at gamma (one solution):
 * re[0] + j im[0] of x1, re[1] + j im[1] of y1 */
static int phasors(const vp_params_t *p, double omega, double gamma, double re[2], double im[2])
{
    vp_params_t q = *p;
    q.gamma = gamma;
    q.harmonics = 1;
    vp_freq_t fs;
    if (vp_freq_solve(&q, omega, &fs) != 0) {
        return -1;
    }
    /* x = Re(Q e^{j w t}), phi3 = w t + phi0: relative to phi3 the phasor is Q e^{-j phi0} */
    double c = cos(q.phi0), s = sin(q.phi0);
    for (int k = 0; k < 2; k++) {
        double qr = fs.complex_re[1][k], qi = fs.complex_im[1][k];
        re[k] = qr * c + qi * s;
        im[k] = qi * c - qr * s;
    }
    return 0;
}

int vp_syn_linearise(const vp_params_t *p, double omega, vp_syn_lin_t *m)
{
    double r0[2], i0[2], r90[2], i90[2];
    if (omega <= 0.0) {
        omega = p->omega;
    }
    if (phasors(p, omega, 0.0, r0, i0) != 0 || phasors(p, omega, 0.5 * M_PI, r90, i90) != 0) {
        return -1;
    }
    /* P(0) = A + B, P(90) = j A + B: A = (P(0) - P(90)) / (1 - j) = (P(0) - P(90)) (1 + j) / 2 */
    double ar[2], ai[2];
    for (int k = 0; k < 2; k++) {
        double dr = r0[k] - r90[k], di = i0[k] - i90[k];
        ar[k] = 0.5 * (dr - di);
        ai[k] = 0.5 * (dr + di);
    }
    m->ax_re = ar[0];
    m->ax_im = ai[0];
    m->ay_re = ar[1];
    m->ay_im = ai[1];
    m->bx_re = r0[0] - ar[0];
    m->bx_im = i0[0] - ai[0];
    m->by_re = r0[1] - ar[1];
    m->by_im = i0[1] - ai[1];
    m->omega = omega;
    return 0;
}

void vp_syn_orbit_at(const vp_syn_lin_t *m, double gamma, vp_syn_orbit_t *o)
{
    double c = cos(gamma), s = sin(gamma);
    double xr = m->ax_re * c - m->ax_im * s + m->bx_re, xi = m->ax_re * s + m->ax_im * c + m->bx_im;
    double yr = m->ay_re * c - m->ay_im * s + m->by_re, yi = m->ay_re * s + m->ay_im * c + m->by_im;
    memset(o, 0, sizeof *o);
    o->gamma = gamma;
    o->X = hypot(xr, xi);
    o->Y = hypot(yr, yi);
    o->Delta = atan2(yi, yr) - atan2(xi, xr);
    o->Delta = atan2(sin(o->Delta), cos(o->Delta));
    o->zeta = atan2(o->Y, o->X);
    /* P+ = (Dx + j Dy) / 2, P- = (conj Dx + j conj Dy) / 2 */
    double pr = 0.5 * (xr - yi), pi = 0.5 * (xi + yr);
    double mr = 0.5 * (xr + yi), mi = 0.5 * (yr - xi);
    double a2 = pr * pr + pi * pi, b2 = mr * mr + mi * mi;
    double mp = sqrt(a2), mm = sqrt(b2);
    o->major = mp + mm;
    o->minor = fabs(mp - mm);
    o->ratio = o->major > 0.0 ? o->minor / o->major : 0.0;
    o->orient = wrap_half(0.5 * (atan2(pi, pr) + atan2(mi, mr)));
    o->sense = o->ratio < 1e-9 ? 0 : (mp > mm ? 1 : -1);
    double s0 = a2 + b2;
    if (s0 > 0.0) {
        o->s[0] = 2.0 * (pr * mr - pi * mi) / s0; /* 2 Re(P+ P-) */
        o->s[1] = 2.0 * (pr * mi + pi * mr) / s0; /* 2 Im(P+ P-) */
        o->s[2] = (a2 - b2) / s0;
    }
}

void vp_syn_target_point(const vp_syn_target_t *t, double s[3])
{
    double chi = 0.0, psi = t->angle; /* ellipticity angle: tan chi = +-ratio */
    int sense = t->sense != 0 ? t->sense : 1;
    if (t->kind == VP_SYN_CIRCLE) {
        chi = 0.25 * M_PI * sense;
        psi = 0.0;
    } else if (t->kind == VP_SYN_ELLIPSE) {
        chi = atan(t->ratio) * sense;
    }
    s[0] = cos(2.0 * chi) * cos(2.0 * psi);
    s[1] = cos(2.0 * chi) * sin(2.0 * psi);
    s[2] = sin(2.0 * chi);
}

static double sphere_dist(const double a[3], const double b[3])
{ /* great-circle angle, accurate near 0 */
    double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                    (a[2] - b[2]) * (a[2] - b[2]));
    return 2.0 * asin(fmin(1.0, 0.5 * d));
}

double vp_syn_cost(const vp_syn_orbit_t *o, const vp_syn_target_t *t)
{
    if (t->kind == VP_SYN_ZETA) {
        return fabs(o->zeta - t->angle);
    }
    double s[3];
    vp_syn_target_point(t, s);
    double c = sphere_dist(o->s, s);
    if (t->sense == 0 && t->kind != VP_SYN_LINE) { /* either sense: the nearer mirror image */
        s[2] = -s[2];
        c = fmin(c, sphere_dist(o->s, s));
    }
    return c;
}

void vp_syn_judge(const vp_syn_orbit_t *o, const vp_syn_target_t *t, const vp_syn_tol_t *tol,
                  vp_syn_result_t *r)
{
    r->orbit = *o;
    r->cost = vp_syn_cost(o, t);
    r->sense_ok =
        t->kind == VP_SYN_LINE || t->kind == VP_SYN_ZETA || t->sense == 0 || o->sense == t->sense;
    r->d_angle = 0.0;
    int ok;
    switch (t->kind) {
    case VP_SYN_ZETA:
        r->d_ratio = 0.0;
        r->d_angle = o->zeta - t->angle;
        ok = fabs(r->d_angle) <= tol->zeta;
        break;
    case VP_SYN_LINE:
        r->d_ratio = o->ratio;
        r->d_angle = wrap_half(o->orient - t->angle);
        ok = o->ratio <= tol->line_ratio && fabs(r->d_angle) <= tol->angle;
        break;
    case VP_SYN_CIRCLE:
        r->d_ratio = o->ratio - 1.0;
        ok = o->ratio >= tol->circle_ratio && r->sense_ok;
        break;
    default: /* ellipse */
        r->d_ratio = o->ratio - t->ratio;
        r->d_angle = wrap_half(o->orient - t->angle);
        ok = fabs(o->ratio / t->ratio - 1.0) <= tol->ratio_rel && fabs(r->d_angle) <= tol->angle &&
             r->sense_ok;
        break;
    }
    if (ok) {
        r->verdict = VP_SYN_REACHABLE;
    } else if (r->sense_ok && fabs(r->d_ratio) <= tol->best_ratio &&
               fabs(r->d_angle) <= tol->best_angle) {
        r->verdict = VP_SYN_BEST;
    } else {
        r->verdict = VP_SYN_UNREACHABLE;
    }
}

static double cost_at(const vp_syn_lin_t *m, const vp_syn_target_t *t, double g)
{
    vp_syn_orbit_t o;
    vp_syn_orbit_at(m, g, &o);
    return vp_syn_cost(&o, t);
}

void vp_syn_best(const vp_syn_lin_t *m, const vp_syn_target_t *t, const vp_syn_tol_t *tol,
                 vp_syn_result_t *r)
{
    enum { N = 720 };
    double best = INFINITY, bg = 0.0;
    for (int i = 0; i < N; i++) {
        double g = -M_PI + 2.0 * M_PI * (i + 1) / N; /* (-180, 180] */
        double c = cost_at(m, t, g);
        if (c < best) {
            best = c;
            bg = g;
        }
    }
    const double gr = 0.6180339887498949;
    double lo = bg - 2.0 * M_PI / N, hi = bg + 2.0 * M_PI / N;
    double g1 = hi - gr * (hi - lo), g2 = lo + gr * (hi - lo);
    double c1 = cost_at(m, t, g1), c2 = cost_at(m, t, g2);
    for (int it = 0; it < 60; it++) {
        if (c1 < c2) {
            hi = g2;
            g2 = g1;
            c2 = c1;
            g1 = hi - gr * (hi - lo);
            c1 = cost_at(m, t, g1);
        } else {
            lo = g1;
            g1 = g2;
            c1 = c2;
            g2 = lo + gr * (hi - lo);
            c2 = cost_at(m, t, g2);
        }
    }
    double g = 0.5 * (lo + hi);
    if (cost_at(m, t, g) > best) {
        g = bg;
    }
    g = atan2(sin(g), cos(g));
    vp_syn_orbit_t o;
    vp_syn_orbit_at(m, g, &o);
    vp_syn_judge(&o, t, tol, r);
}

/* first cosine coefficient of the slider motion s(a) (Eq. 1): the base motion's fundamental */
static double slider_a1(double r, double l)
{
    enum { N = 512 };
    double a = 0.0;
    for (int j = 0; j < N; j++) {
        double ph = 2.0 * M_PI * j / N;
        a += vp_slider_s(r, l, ph) * cos(ph);
    }
    return a * 2.0 / N;
}

/* the model with branch 2's phasors A scaled by k2 and branch 3's B by k3 (strokes changed:
 * the fundamental is linear in each branch's base-motion fundamental) */
static void scale_lin(const vp_syn_lin_t *m, double k2, double k3, vp_syn_lin_t *o)
{
    *o = *m;
    o->ax_re *= k2;
    o->ax_im *= k2;
    o->ay_re *= k2;
    o->ay_im *= k2;
    o->bx_re *= k3;
    o->bx_im *= k3;
    o->by_re *= k3;
    o->by_im *= k3;
}

/* one grid of guide rotations [r0, r1] step dr (deg) and stroke factors f0 * q^k, |k| <= nk:
 * keeps in g the reachable geometry of the smallest change (10 deg of rotation weighs as much
 * as 25 % of stroke ratio, 1 deg of residual distance as 1.7 deg of rotation), or, while none
 * is reachable, the one nearest to the target (*near, its cost) */
static int geometry_grid(const vp_params_t *p, const vp_syn_target_t *t, const vp_syn_tol_t *tol,
                         double r0, double r1, double dr, double f0, double q, int nk,
                         vp_syn_geom_t *g, double *best, double *near)
{
    double a2 = slider_a1(p->r[VP_CH2], p->l[VP_CH2]), a3 = slider_a1(p->r[VP_CH3], p->l[VP_CH3]);
    int nrot = (int)lround((r1 - r0) / dr);
    for (int ir = 0; ir <= nrot; ir++) {
        double rot = r0 + dr * ir;
        vp_params_t qp = *p;
        qp.theta[VP_CH2] += rot * DEG;
        qp.theta[VP_CH3] += rot * DEG;
        vp_syn_lin_t m;
        if (vp_syn_linearise(&qp, 0.0, &m) != 0) {
            return -1;
        }
        for (int k = -nk; k <= nk; k++) {
            double f = f0 * pow(q, k);
            double change = fabs(rot) / 10.0 + fabs(log(f)) / log(1.25);
            if (change >= *best) {
                continue;
            }
            double sf = sqrt(f), r2 = p->r[VP_CH2] * sf, r3 = p->r[VP_CH3] / sf;
            if (r2 >= p->l[VP_CH2] || r3 >= p->l[VP_CH3]) {
                continue; /* a crank longer than its rod: not a geometry */
            }
            vp_syn_lin_t ms;
            scale_lin(&m, slider_a1(r2, p->l[VP_CH2]) / a2, slider_a1(r3, p->l[VP_CH3]) / a3, &ms);
            vp_syn_result_t r;
            vp_syn_best(&ms, t, tol, &r);
            double score = change + 10.0 * r.cost;
            double nscore = r.cost + 1e-3 * change; /* nearest; of equals the smallest change */
            int take =
                r.verdict == VP_SYN_REACHABLE ? score < *best : (!g->found && nscore < *near);
            if (take) {
                if (r.verdict == VP_SYN_REACHABLE) {
                    *best = score;
                    g->found = 1;
                } else {
                    *near = nscore;
                }
                g->rot = rot * DEG;
                g->stroke = f;
                g->theta2 = qp.theta[VP_CH2];
                g->theta3 = qp.theta[VP_CH3];
                g->r2 = r2;
                g->r3 = r3;
                g->r = r;
            }
        }
    }
    return 0;
}

int vp_syn_geometry(const vp_params_t *p, const vp_syn_target_t *t, const vp_syn_tol_t *tol,
                    vp_syn_geom_t *g)
{
    memset(g, 0, sizeof *g);
    double best = INFINITY, near = INFINITY;
    /* coarse: rotation +-90 deg in 3 deg, stroke ratio x1/4..x4 in 5 % steps; then fine around
     * the coarse answer (reachable or nearest): +-3 deg in 0.5 deg, +-5 % in 0.5 % steps */
    if (geometry_grid(p, t, tol, -90.0, 90.0, 3.0, 1.0, 1.05, 28, g, &best, &near) != 0) {
        return -1;
    }
    double r0 = g->rot / DEG, f0 = g->stroke > 0.0 ? g->stroke : 1.0;
    if (geometry_grid(p, t, tol, fmax(-90.0, r0 - 3.0), fmin(90.0, r0 + 3.0), 0.5, f0, 1.005, 10, g,
                      &best, &near) != 0) {
        return -1;
    }
    if (!g->found) {
        memset(g, 0, sizeof *g);
    }
    return 0;
}
