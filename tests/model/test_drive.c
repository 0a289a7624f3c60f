/* Drive model: spin-up speed, reaction-torque ripple, power balance, ideal = paper. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"

/* Predicted steady speed for a torque command: tau = b w + Tc - mean(F ds/dphi)(w), the mean
 * reaction torque from the frequency solution at constant w. First root from below (spin-up). */
static double predict_speed(const vp_params_t *p, double tau)
{
    double lo = 1.0, prev = 0;
    for (int iw = 0; iw < 1596; iw++) {
        double w = 1.0 + 0.25 * iw;
        vp_freq_t fs;
        vp_freq_solve(p, w, &fs);
        double need = p->b_visc * w + p->tau_coulomb - fs.tau_load_mean[VP_CH3];
        if (need > tau) {
            double hi = w;
            lo = prev;
            for (int it = 0; it < 60; it++) {
                double m = 0.5 * (lo + hi);
                vp_freq_solve(p, m, &fs);
                need = p->b_visc * m + p->tau_coulomb - fs.tau_load_mean[VP_CH3];
                if (need > tau) {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            return 0.5 * (lo + hi);
        }
        prev = w;
    }
    return -1;
}

static void test_spin_up(void **st)
{
    (void)st;
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "drive.mode", "torque");
    must_set(&p, "drive.torque", "16.2");
    static vp_plant_t pl;
    must_init(&pl, &p);
    double w_pred = predict_speed(&p, 16.2);
    /* from rest: 20 s spin-up (through the 7.1 Hz support resonance), then average 3 s */
    for (int k = 0; k < 20000; k++) {
        vp_plant_step_io(&pl);
    }
    double phi0[2], t0 = vp_plant_time(&pl);
    vp_truth_t t;
    vp_plant_truth(&pl, &t);
    phi0[0] = t.phi[0];
    phi0[1] = t.phi[1];
    for (int k = 0; k < 3000; k++) {
        vp_plant_step_io(&pl);
    }
    vp_plant_truth(&pl, &t);
    for (int i = 0; i < 2; i++) {
        double w = (t.phi[i] - phi0[i]) / (t.t - t0);
        print_message("spin-up ch%d: mean speed %.4f rad/s (%.4f Hz), predicted %.4f rad/s, "
                      "err %.3f %%\n",
                      i + 2, w, w / (2 * VP_PI), w_pred, 100 * (w / w_pred - 1));
        assert_true(fabs(w / w_pred - 1) < 0.005);
    }
    /* speed ripple at 2 w from the reaction torque, and the resulting phase ripple */
}

static void test_reaction_torque_ripple(void **st)
{
    (void)st;
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "init", "steady");
    static vp_plant_t pl;
    must_init(&pl, &p);
    vp_freq_t fs;
    vp_freq_solve(&p, 0, &fs);
    size_t n = 2000; /* 3 periods */
    double mn = 1e9, mx = -1e9, mean = 0, c1r = 0, c1i = 0, c2r = 0, c2i = 0, Fmax = 0;
    for (size_t k = 0; k < n; k++) {
        vp_truth_t t;
        vp_plant_truth(&pl, &t);
        double tl = t.tau_load[VP_CH3], a = t.phi[VP_CH3];
        mn = fmin(mn, tl);
        mx = fmax(mx, tl);
        mean += tl / n;
        c1r += tl * cos(a) / n;
        c1i += tl * sin(a) / n;
        c2r += tl * cos(2 * a) / n;
        c2i += tl * sin(2 * a) / n;
        Fmax = fmax(Fmax, fabs(t.F[VP_CH3]));
        vp_plant_step(&pl);
    }
    double h1 = 2 * hypot(c1r, c1i), h2 = 2 * hypot(c2r, c2i);
    print_message("reaction torque ch3: mean %.3f N m (freq %.3f), p-p %.2f N m, |1w| %.2f, "
                  "|2w| %.2f N m, peak link force %.0f N\n",
                  mean, fs.tau_load_mean[VP_CH3], mx - mn, h1, h2, Fmax);
    assert_true(fabs(mean / fs.tau_load_mean[VP_CH3] - 1) < 1e-3);
    assert_true(mean < -10 && mean > -20);     /* ~15 N m load */
    assert_true(mx - mn > 40 && mx - mn < 90); /* ~60 N m p-p ripple */
    assert_true(h2 > 2 * h1);                  /* at 2 w */
    assert_true(Fmax > 2000 && Fmax < 3500);   /* ~2.8 kN */

    /* torque drive at the mean torque: phase ripple about +-1 deg, nothing fights it */
    vp_params_default(&p);
    must_set(&p, "init", "steady");
    must_set(&p, "drive.mode", "torque");
    char b[32];
    snprintf(b, sizeof b, "%.10g", p.b_visc * p.omega + p.tau_coulomb - fs.tau_load_mean[VP_CH3]);
    must_set(&p, "drive.torque", b);
    must_init(&pl, &p);
    for (int k = 0; k < 3000; k++) {
        vp_plant_step_io(&pl);
    }
    double wmn = 1e9, wmx = -1e9;
    double pmn = 1e9, pmx = -1e9;
    vp_truth_t t0;
    vp_plant_truth(&pl, &t0);
    for (size_t k = 0; k < n; k++) {
        vp_truth_t t;
        vp_plant_truth(&pl, &t);
        wmn = fmin(wmn, t.dphi[VP_CH3]);
        wmx = fmax(wmx, t.dphi[VP_CH3]);
        /* phase error vs a uniform rotation at the mean speed over the window (detrended below) */
        double e = t.phi[VP_CH3] - t0.phi[VP_CH3] - p.omega * (t.t - t0.t);
        pmn = fmin(pmn, e);
        pmx = fmax(pmx, e);
        vp_plant_step(&pl);
    }
    print_message("torque drive at mean load: speed ripple %.3f rad/s p-p, phase excursion %.3f "
                  "deg p-p over 3 periods\n",
                  wmx - wmn, (pmx - pmn) * RAD2DEG);
    assert_true(wmx - wmn > 0.5);
}

/* Power balance over a steady cycle in torque mode (physics-rate trapezoid). Sign analysis:
 * J w' = tau_m - tau_f + F ds/dphi, so d/dt(J w^2/2) = tau_m w - tau_f w + F s'. Over a steady
 * cycle mean(tau_m w) - mean(tau_f w) = -mean(F s') = mean power from the crank into the link. */
static void test_power_balance(void **st)
{
    (void)st;
    vp_params_t p;
    vp_params_default(&p);
    vp_params_preset(&p, "tall-ellipse");
    must_set(&p, "init", "steady");
    must_set(&p, "drive.mode", "torque");
    must_set(&p, "drive.torque", "16.25");
    must_set(&p, "io_us", "100");
    static vp_plant_t pl;
    must_init(&pl, &p);
    for (int k = 0; k < 80000; k++) {
        vp_plant_step_io(&pl); /* settle 8 s */
    }
    double Pm = 0, Pf = 0, Pl = 0, W = 0;
    vp_truth_t prev, t;
    vp_plant_truth(&pl, &prev);
    for (int k = 0; k < 40000; k++) { /* 4 s, ~60 cycles */
        vp_plant_step_io(&pl);
        vp_plant_truth(&pl, &t);
        double h = t.t - prev.t;
        for (int i = 0; i < 2; i++) {
            Pm += 0.5 * h * (t.tau_motor[i] * t.dphi[i] + prev.tau_motor[i] * prev.dphi[i]);
            Pf += 0.5 * h * (t.tau_fric[i] * t.dphi[i] + prev.tau_fric[i] * prev.dphi[i]);
            Pl += 0.5 * h * (t.p_link[i] + prev.p_link[i]);
        }
        W += h;
        prev = t;
    }
    Pm /= W;
    Pf /= W;
    Pl /= W;
    print_message("power: motor %.2f W, friction %.2f W, motor-friction %.2f W, into links "
                  "(-F ds/dt) %.2f W, mismatch %.4f %%\n",
                  Pm, Pf, Pm - Pf, Pl, 100 * ((Pm - Pf) / Pl - 1));
    assert_true(Pl > 1000);
    assert_true(fabs((Pm - Pf) / Pl - 1) < 0.005);
}

/* With ideal drives the model is Eq. (3)-(4) with phi = w t + phi0: compare with an independent
 * straightforward RK4 of the paper's equations (direct sin/cos, full M inverse by Gauss). */
static void paper_rhs(const vp_params_t *p, double sbar[2], double t, const double y[8],
                      double dy[8])
{
    double F[2];
    for (int i = 0; i < 2; i++) {
        double phi = p->omega * t + p->phi0 + (i == 0 ? p->gamma : 0.0);
        double a = phi - p->theta[i];
        double s = vp_slider_s(p->r[i], p->l[i], a) - sbar[i];
        double sd = vp_slider_ds(p->r[i], p->l[i], a) * p->omega;
        F[i] = p->k[i] * (y[2 + i] - s) + p->c[i] * (y[6 + i] - sd);
    }
    double M[4][5] = {{0}};
    M[0][0] = M[1][1] = p->m1;
    M[0][4] = -p->cx * y[4] - p->kx * y[0] + F[0] * cos(p->theta[0]) + F[1] * cos(p->theta[1]);
    M[1][4] = -p->cy * y[5] - p->ky * y[1] + F[0] * sin(p->theta[0]) + F[1] * sin(p->theta[1]);
    for (int i = 0; i < 2; i++) {
        M[2 + i][0] = p->m2[i] * cos(p->theta[i]);
        M[2 + i][1] = p->m2[i] * sin(p->theta[i]);
        M[2 + i][2 + i] = p->m2[i];
        M[2 + i][4] = -F[i];
    }
    for (int c = 0; c < 4; c++) { /* no pivoting needed: M is lower triangular */
        for (int r = c + 1; r < 4; r++) {
            double f = M[r][c] / M[c][c];
            for (int j = c; j < 5; j++) {
                M[r][j] -= f * M[c][j];
            }
        }
    }
    double acc[4] = {0};
    for (int r = 3; r >= 0; r--) {
        double s = M[r][4];
        for (int j = r + 1; j < 4; j++) {
            s -= M[r][j] * acc[j];
        }
        acc[r] = s / M[r][r];
    }
    for (int j = 0; j < 4; j++) {
        dy[j] = y[4 + j];
        dy[4 + j] = acc[j];
    }
}

/* integrator rk4: the same scheme, so rounding only; integrator auto (Adams-6): against the
 * independent RK4 run with 8 sub-steps per tick (converged to ~1e-14 m). */
static double ideal_vs_paper(const char *integrator, int nsub)
{
    vp_params_t p;
    vp_params_default(&p);
    vp_params_preset(&p, "inclined-ellipse");
    must_set(&p, "phi0_deg", "17");
    must_set(&p, "integrator", integrator);
    static vp_plant_t pl;
    must_init(&pl, &p);
    double sbar[2] = {vp_slider_mean(p.r[0], p.l[0]), vp_slider_mean(p.r[1], p.l[1])};
    double y[8] = {0}, h = p.h / nsub, maxd = 0, amp = 0;
    for (int k = 0; k < 10000 * nsub; k++) {
        double t = k * h, k1[8], k2[8], k3[8], k4[8], z[8];
        paper_rhs(&p, sbar, t, y, k1);
        for (int j = 0; j < 8; j++) {
            z[j] = y[j] + 0.5 * h * k1[j];
        }
        paper_rhs(&p, sbar, t + 0.5 * h, z, k2);
        for (int j = 0; j < 8; j++) {
            z[j] = y[j] + 0.5 * h * k2[j];
        }
        paper_rhs(&p, sbar, t + 0.5 * h, z, k3);
        for (int j = 0; j < 8; j++) {
            z[j] = y[j] + h * k3[j];
        }
        paper_rhs(&p, sbar, t + h, z, k4);
        for (int j = 0; j < 8; j++) {
            y[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
        }
        if (k % (10 * nsub) != 10 * nsub - 1) {
            continue;
        }
        vp_plant_step_io(&pl); /* 10 physics steps */
        for (int j = 0; j < 4; j++) {
            maxd = fmax(maxd, fabs(pl.q[j] - y[j]));
            maxd = fmax(maxd, fabs(pl.v[j] - y[4 + j]) / p.omega);
            amp = fmax(amp, fabs(y[j]));
        }
    }
    print_message("ideal drive (%s) vs independent RK4 of Eq. (3)-(4) at h/%d: max |dq| %.3e m "
                  "(amplitude %.3e)\n",
                  integrator, nsub, maxd, amp);
    /* and the vp_plant_rhs export is the same model */
    double yy[VP_NSTATE], dy[VP_NSTATE], tc[2] = {0, 0}, ref[8];
    vp_plant_get_state(&pl, yy);
    vp_plant_rhs(&pl, yy, tc, dy);
    paper_rhs(&p, sbar, pl.t, yy, ref);
    for (int j = 0; j < 8; j++) {
        assert_true(fabs(dy[j] - ref[j]) < 1e-9 * (1 + fabs(ref[j])));
    }
    return maxd;
}

static void test_ideal_is_paper(void **st)
{
    (void)st;
    assert_true(ideal_vs_paper("rk4", 1) < 1e-12); /* rounding only: same equations, same scheme */
    assert_true(ideal_vs_paper("auto", 8) < 1e-12);
}

static void test_speed_mode(void **st)
{
    (void)st;
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "drive.mode", "speed");
    static vp_plant_t pl;
    must_init(&pl, &p);
    for (int k = 0; k < 6000; k++) {
        vp_plant_step_io(&pl);
    }
    vp_truth_t a, b;
    vp_plant_truth(&pl, &a);
    for (int k = 0; k < 2000; k++) {
        vp_plant_step_io(&pl);
    }
    vp_plant_truth(&pl, &b);
    double w = (b.phi[VP_CH3] - a.phi[VP_CH3]) / (b.t - a.t);
    double g = (b.phi[VP_CH2] - b.phi[VP_CH3]) * RAD2DEG;
    print_message("speed mode: mean %.4f rad/s (ref %.4f), phi2 - phi3 = %.3f deg\n", w, p.omega,
                  g);
    assert_true(fabs(w / p.omega - 1) < 1e-3);
    assert_true(fabs(vp_wrap180(g + 90)) < 1.0);
    /* torque limit respected */
    assert_true(fabs(b.tau_motor[0]) <= p.tau_max + 1e-9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ideal_is_paper), cmocka_unit_test(test_reaction_torque_ripple),
        cmocka_unit_test(test_spin_up),        cmocka_unit_test(test_power_balance),
        cmocka_unit_test(test_speed_mode),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
