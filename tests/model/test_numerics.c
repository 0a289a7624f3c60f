/* Integrator order and accuracy, determinism, parameter validation, sensors, events. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"

/* ideal drive, start on the exact steady orbit (K = 32), integrate T, error vs exact */
static double ideal_error(double h_us, double T, const char *integrator)
{
    vp_params_t p;
    vp_params_default(&p);
    vp_params_preset(&p, "circle");
    char b[64];
    snprintf(b, sizeof b, "%.17g", h_us);
    must_set(&p, "h_us", b);
    must_set(&p, "io_us", b);
    must_set(&p, "harmonics", "32");
    must_set(&p, "init", "steady");
    must_set(&p, "integrator", integrator);
    static vp_plant_t pl;
    must_init(&pl, &p);
    vp_freq_t fs;
    vp_freq_solve(&p, 0, &fs);
    long n = lround(T / (h_us * 1e-6));
    double e = 0;
    for (long k = 0; k < n; k++) {
        vp_plant_step(&pl);
        if ((k + 1) % (n / 8) == 0) {
            double q[4], dq[4];
            vp_freq_eval(&fs, pl.t, q, dq);
            for (int j = 0; j < 4; j++) {
                e = fmax(e, fabs(pl.q[j] - q[j]));
            }
        }
    }
    return e;
}

/* RK4 (integrator = rk4) and the default Adams-6 with RK4 start-up (integrator = auto) */
static void test_convergence_ideal(void **st)
{
    (void)st;
    /* (at 400 us h |lambda|max = 0.044 > 0.03: auto uses RK4 there, so its sequence is 200 -> 25)
     */
    double hs[] = {400, 200, 100, 50}, ha[] = {200, 100, 50, 25};
    double e[4], ea[4];
    for (int i = 0; i < 4; i++) {
        e[i] = ideal_error(hs[i], 0.4, "rk4");
        ea[i] = ideal_error(ha[i], 0.4, "auto");
        print_message("ideal  max error vs exact steady state: rk4 h=%3.0f us %.3e m, auto h=%3.0f "
                      "us %.3e m\n",
                      hs[i], e[i], ha[i], ea[i]);
    }
    for (int i = 1; i < 4; i++) {
        double order = log2(e[i - 1] / e[i]), oa = log2(ea[i - 1] / ea[i]);
        print_message("ideal  order rk4 %.0f->%.0f us: %.3f, auto %.0f->%.0f us: %.3f\n", hs[i - 1],
                      hs[i], order, ha[i - 1], ha[i], oa);
        assert_true(order > 3.8 && order < 4.3);
        if (i < 2) { /* 100 -> 50 us reaches rounding (~1e-15 m) */
            assert_true(oa > 5.6 && oa < 6.6);
        }
    }
    /* accuracy at the default tick: relative to the 8 mm orbit */
    assert_true(e[2] < 1e-9);
    assert_true(ea[1] < 1e-12);
    assert_true(ea[2] < 1e-14);
}

/* torque-driven drives (nonlinear coupling): self-convergence by step halving */
static void drive_run(double h_us, double T, const char *integrator, double out[6])
{
    vp_params_t p;
    vp_params_default(&p);
    char b[64];
    snprintf(b, sizeof b, "%.17g", h_us);
    must_set(&p, "h_us", b);
    must_set(&p, "io_us", b);
    must_set(&p, "drive.mode", "torque");
    must_set(&p, "drive.torque", "16.2");
    must_set(&p, "init", "steady");
    must_set(&p, "integrator", integrator);
    static vp_plant_t pl;
    must_init(&pl, &p);
    long n = lround(T / (h_us * 1e-6));
    for (long k = 0; k < n; k++) {
        vp_plant_step(&pl);
    }
    vp_truth_t t;
    vp_plant_truth(&pl, &t);
    double v[6] = {t.x1, t.y1, t.u2, t.u3, t.phi[0], t.phi[1]};
    memcpy(out, v, sizeof v);
}

static void test_convergence_drive(void **st)
{
    (void)st;
    static const char *const integ[] = {"rk4", "auto"};
    for (int m = 0; m < 2; m++) {
        /* auto: 200 us is the largest tick inside the Adams range (h |lambda|max <= 0.03) */
        double hs0[] = {400, 200, 100, 50, 25}, hs1[] = {200, 100, 50, 25, 12.5};
        const double *hs = m == 0 ? hs0 : hs1;
        double r[5][6];
        for (int i = 0; i < 5; i++) {
            drive_run(hs[i], 0.4, integ[m], r[i]);
        }
        double e[4];
        for (int i = 0; i < 4; i++) {
            e[i] = 0;
            for (int j = 0; j < 6; j++) {
                e[i] = fmax(e[i], fabs(r[i][j] - r[4][j]) * (j < 4 ? 1 : 0.02));
            }
        }
        for (int i = 1; i < 3; i++) {
            double order = log2(e[i - 1] / e[i]);
            print_message("torque %-4s h=%5.0f->%.0f us: diff %.3e -> %.3e, order %.3f\n", integ[m],
                          hs[i - 1], hs[i], e[i - 1], e[i], order);
            if (m == 0) {
                assert_true(order > 3.5 && order < 4.6);
            } else if (i == 1) { /* 100 -> 50 us is at rounding (2e-15 m) */
                assert_true(order > 5.5 && order < 6.7);
            }
        }
        if (m == 1) {
            assert_true(e[1] < 1e-12 && e[2] < 1e-14);
        }
    }
}

/* Adams coefficients: the formulas integrate polynomials up to degree 5 exactly (nodes t = -j,
 * j = 0..5, over [0, 1]): sum b_j (-j)^k = 1/(k+1), sum bb_j (-j)^k = 1/((k+1)(k+2)). */
static void test_adams_coefficients(void **st)
{
    (void)st;
    const double *b, *bb;
    vp_adams_coefficients(&b, &bb);
    for (int k = 0; k < VP_AB_ORDER; k++) {
        double sb = 0, sbb = 0, mag = 0;
        for (int j = 0; j < VP_AB_ORDER; j++) {
            double f = pow(-(double)j, k);
            sb += b[j] * f;
            sbb += bb[j] * f;
            mag += fabs(b[j] * f);
        }
        print_message("adams k=%d: sum b t^k = %.17g (1/%d), sum bb t^k = %.17g\n", k, sb, k + 1,
                      sbb);
        assert_true(fabs(sb - 1.0 / (k + 1)) < 1e-15 * mag);
        assert_true(fabs(sbb - 1.0 / ((k + 1) * (k + 2))) < 1e-15 * mag);
    }
    /* and not degree 6: the order is exactly 6 */
    double sb = 0;
    for (int j = 0; j < VP_AB_ORDER; j++) {
        sb += b[j] * pow(-(double)j, VP_AB_ORDER);
    }
    assert_true(fabs(sb - 1.0 / (VP_AB_ORDER + 1)) > 0.1);
}

/* The auto integrator switches methods: RK4 from rest (standstill, Coulomb region) and after a
 * parameter change, Adams while the cranks run. Its trajectory through those switches must agree
 * with a converged reference (rk4 at h/16) as closely as RK4 at the default tick does. */
static void switch_run(const char *h_us, const char *integrator, double out[6], uint64_t n[2])
{
    vp_params_t p;
    vp_params_default(&p);
    vp_params_preset(&p, "tall-ellipse");
    must_set(&p, "h_us", h_us);
    must_set(&p, "drive.mode", "torque");
    must_set(&p, "drive.torque", "20");
    must_set(&p, "integrator", integrator);
    must_set(&p, "event", "0.5 m1 60");
    must_set(&p, "event", "0.8 drive.torque 17");
    static vp_plant_t pl;
    must_init(&pl, &p);
    for (int k = 0; k < 1200; k++) {
        vp_plant_step_io(&pl);
    }
    vp_truth_t t;
    vp_plant_truth(&pl, &t);
    double v[6] = {t.x1, t.y1, t.u2, t.u3, t.phi[0] * 0.02, t.phi[1] * 0.02};
    memcpy(out, v, sizeof v);
    n[0] = pl.n_ab;
    n[1] = pl.n_rk4;
}

static void test_integrator_switching(void **st)
{
    (void)st;
    double ref[6], a[6], r[6];
    uint64_t na[2], nr[2], nf[2];
    switch_run("6.25", "rk4", ref, nf);
    switch_run("100", "auto", a, na);
    switch_run("100", "rk4", r, nr);
    double ea = 0, er = 0;
    for (int j = 0; j < 6; j++) {
        ea = fmax(ea, fabs(a[j] - ref[j]));
        er = fmax(er, fabs(r[j] - ref[j]));
    }
    print_message(
        "spin-up from rest + 2 parameter events, 1.2 s: auto %llu Adams + %llu RK4 steps, "
        "error %.3e m; rk4 error %.3e m\n",
        (unsigned long long)na[0], (unsigned long long)na[1], ea, er);
    assert_true(nr[0] == 0 && nr[1] == 12000);
    assert_true(na[0] + na[1] == 12000);
    assert_true(na[1] >= (uint64_t)(3 * (VP_AB_ORDER - 1))); /* start + restart per event */
    assert_true(na[0] > 11000);
    assert_true(ea <= er);
}

/* Ideal drives with events that change the imposed angle law (freq_hz, phi0_deg) and a switch
 * torque -> ideal: angles and speed follow at once and the history restarts, so both integrators
 * keep their accuracy (a stale history or speed made them first order). */
static double ideal_events_run(const char *h_us, const char *integrator, const char *ev1,
                               const char *ev2, const char *mode)
{
    vp_params_t p;
    vp_params_default(&p);
    vp_params_preset(&p, "circle");
    must_set(&p, "h_us", h_us);
    must_set(&p, "drive.mode", mode);
    must_set(&p, "drive.torque", "16.2");
    must_set(&p, "init", "steady");
    must_set(&p, "integrator", integrator);
    must_set(&p, "event", ev1);
    must_set(&p, "event", ev2);
    static vp_plant_t pl;
    must_init(&pl, &p);
    for (int k = 0; k < 600; k++) {
        vp_plant_step_io(&pl);
    }
    vp_truth_t t;
    vp_plant_truth(&pl, &t);
    return t.x1 + 1e3 * t.y1; /* both coordinates, distinguishable */
}

static void test_ideal_events(void **st)
{
    (void)st;
    static const char *const ev[3][3] = {{"0.2 freq_hz 15.5", "0.4 freq_hz 14", "ideal"},
                                         {"0.2 phi0_deg 30", "0.4 gamma_deg 45", "ideal"},
                                         {"0.2 drive.mode ideal", "0.4 freq_hz 16", "torque"}};
    for (int c = 0; c < 3; c++) {
        double ref = ideal_events_run("6.25", "rk4", ev[c][0], ev[c][1], ev[c][2]);
        double ea = fabs(ideal_events_run("100", "auto", ev[c][0], ev[c][1], ev[c][2]) - ref);
        double er = fabs(ideal_events_run("100", "rk4", ev[c][0], ev[c][1], ev[c][2]) - ref);
        print_message("events {%s, %s} from %s: error auto %.3e, rk4 %.3e (x1 + 1e3 y1, m)\n",
                      ev[c][0], ev[c][1], ev[c][2], ea, er);
        assert_true(ea < 1e-10);
        assert_true(er < 1e-8);
    }
}

/* lag = 0: command changes jump the crank acceleration, so the plant keeps to RK4 */
static void test_lag0_uses_rk4(void **st)
{
    (void)st;
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "drive.mode", "speed");
    must_set(&p, "drive.lag_ms", "0");
    must_set(&p, "init", "steady");
    static vp_plant_t pl;
    must_init(&pl, &p);
    for (int k = 0; k < 100; k++) {
        vp_plant_step_io(&pl);
    }
    assert_int_equal(pl.n_ab, 0);
    assert_int_equal(pl.n_rk4, 1000);
}

/* a sensor-only parameter change (event) leaves the true trajectory bit for bit unchanged */
static void test_sensor_event_keeps_trajectory(void **st)
{
    (void)st;
    double q[2][8];
    for (int r = 0; r < 2; r++) {
        vp_params_t p;
        vp_params_default(&p);
        must_set(&p, "drive.mode", "torque");
        must_set(&p, "drive.torque", "16.2");
        must_set(&p, "init", "steady");
        if (r) {
            must_set(&p, "event", "0.1 acc.noise_ug 300");
        }
        static vp_plant_t pl;
        must_init(&pl, &p);
        for (int k = 0; k < 300; k++) {
            vp_plant_step_io(&pl);
        }
        memcpy(q[r], pl.q, sizeof pl.q);
        memcpy(q[r] + 4, pl.v, sizeof pl.v);
    }
    assert_memory_equal(q[0], q[1], sizeof q[0]);
}

static void run_bytes(unsigned char *buf, size_t n_io)
{
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "drive.mode", "torque");
    must_set(&p, "drive.torque", "20");
    must_set(&p, "seed", "1234");
    must_set(&p, "disp.enable", "1");
    must_set(&p, "disp.noise_um", "5");
    must_set(&p, "event", "0.3 m1 60");
    must_set(&p, "event", "0.6 k2 45000");
    static vp_plant_t pl;
    must_init(&pl, &p);
    for (size_t i = 0; i < n_io; i++) {
        vp_plant_step_io(&pl);
        vp_sensors_t s;
        vp_truth_t t;
        memset(&s, 0, sizeof s);
        vp_plant_sensors(&pl, &s);
        vp_plant_truth(&pl, &t);
        memcpy(buf, &s, sizeof s);
        buf += sizeof s;
        memcpy(buf, &t, sizeof t);
        buf += sizeof t;
    }
}

static void test_determinism(void **st)
{
    (void)st;
    size_t n = 1000, sz = n * (sizeof(vp_sensors_t) + sizeof(vp_truth_t));
    unsigned char *a = calloc(1, sz), *b = calloc(1, sz);
    run_bytes(a, n);
    run_bytes(b, n);
    assert_memory_equal(a, b, sz);
    free(a);
    free(b);
}

static void expect_bad(const char *key, const char *value, const char *must_contain)
{
    vp_params_t p;
    vp_params_default(&p);
    char err[256] = "";
    int rc = vp_params_set(&p, key, value, err, sizeof err);
    if (rc == 0) {
        rc = vp_params_validate(&p, err, sizeof err);
    }
    print_message("  %s=%s -> %s\n", key, value, err);
    assert_int_equal(rc, -1);
    assert_non_null(strstr(err, must_contain));
    if (vp_params_set(&p, key, value, NULL, 0) == 0) {
        static vp_plant_t pl;
        assert_int_equal(vp_plant_start(&pl, &p, err, sizeof err), -1);
    }
}

static void test_bad_params(void **st)
{
    (void)st;
    expect_bad("m1", "-1", "m1");
    expect_bad("m1", "0", "must be > 0");
    expect_bad("m3", "0", "m3");
    expect_bad("kx", "0", "kx");
    expect_bad("k2", "-5", "k2");
    expect_bad("cy", "-1", "cy");
    expect_bad("drive.J", "0", "drive.J");
    expect_bad("r2", "0.1", "r2 = 0.1 is out of range: must be > 0 and < l2");
    expect_bad("l3", "0.01", "r3");
    expect_bad("theta2_deg", "nan", "theta2_deg");
    expect_bad("gamma_deg", "inf", "gamma_deg");
    expect_bad("gamma_deg", "1e300", "gamma_deg");
    expect_bad("freq_hz", "0", "freq_hz");
    expect_bad("harmonics", "2", "harmonics");
    expect_bad("h_us", "0", "h_us");
    expect_bad("io_us", "950", "integer multiple");
    expect_bad("acc.bits", "20", "acc.bits");
    expect_bad("acc.rate_hz", "5000", "acc.rate_hz");
    expect_bad("enc.lines", "0", "enc.lines");
    expect_bad("enc.count0_2", "-3", "enc.count0_2");
    expect_bad("m1", "abc", "not a finite number");
    expect_bad("no.such.key", "1", "unknown parameter");
    expect_bad("drive.mode", "turbo", "ideal, torque or speed");
    expect_bad("integrator", "euler", "auto or rk4");
    expect_bad("event", "0.5 m1 -3", "m1");
    expect_bad("event", "0.5 bogus 3", "unknown parameter key");
    expect_bad("event", "-1 m1 3", "t_s >= 0");
    /* tick too large for the highest natural frequency (stiff support) */
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "kx", "1e9");
    must_set(&p, "m1", "1");
    char err[256];
    assert_int_equal(vp_params_validate(&p, err, sizeof err), -1);
    print_message("  kx=1e9 m1=1 -> %s\n", err);
    assert_non_null(strstr(err, "h_us = 100 is too large"));
    must_set(&p, "h_us", "20");
    must_set(&p, "io_us", "1000");
    assert_int_equal(vp_params_validate(&p, err, sizeof err), 0);
    /* NaN written directly into the struct */
    vp_params_default(&p);
    p.theta[VP_CH3] = NAN;
    assert_int_equal(vp_params_validate(&p, err, sizeof err), -1);
    assert_non_null(strstr(err, "theta3_deg"));
}

static void test_slider_kinematics(void **st)
{
    (void)st;
    /* mean by trapezoid is converged: compare with 8x refinement */
    double r = 0.02, l = 0.1, m = vp_slider_mean(r, l), m8 = 0;
    for (int j = 0; j < 16384; j++) {
        m8 += vp_slider_s(r, l, 2 * VP_PI * j / 16384);
    }
    m8 /= 16384;
    assert_true(fabs(m - m8) < 1e-16);
    /* ds/da against a central difference */
    for (int ia = 0; ia < 17; ia++) {
        double a = -3 + 0.37 * ia;
        double d = (vp_slider_s(r, l, a + 1e-6) - vp_slider_s(r, l, a - 1e-6)) / 2e-6;
        assert_true(fabs(d - vp_slider_ds(r, l, a)) < 1e-9);
    }
    assert_true(fabs(vp_slider_s(r, l, 0) - (r + l)) < 1e-15);
}

static void test_encoder_wrap_index(void **st)
{
    (void)st;
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "enc.count0_2", "4294967000");
    must_set(&p, "enc.count0_3", "4294967295");
    must_set(&p, "phi0_deg", "0");
    static vp_plant_t pl;
    must_init(&pl, &p);
    uint32_t cpr = vp_params_counts_per_rev(&p);
    assert_int_equal(cpr, 16384);
    vp_sensors_t s;
    vp_plant_sensors(&pl, &s);
    uint32_t last[2] = {s.enc_count[0], s.enc_count[1]};
    int idx[2] = {0, 0};
    for (int k = 0; k < 1000; k++) { /* 1 s = 15 revolutions */
        vp_plant_step_io(&pl);
        vp_plant_sensors(&pl, &s);
        for (int i = 0; i < 2; i++) {
            uint32_t d = s.enc_count[i] - last[i]; /* modular difference */
            assert_true(d > 0 && d < cpr / 2);     /* increases with phi, ~246 counts/ms */
            last[i] = s.enc_count[i];
            idx[i] += s.enc_index[i];
        }
        vp_truth_t t;
        vp_plant_truth(&pl, &t);
        double expect = floor(t.phi[VP_CH3] / (2 * VP_PI) * cpr);
        uint32_t want = 4294967295u + (uint32_t)expect, got = s.enc_count[VP_CH3];
        assert_true(got - want + 1u <= 2u); /* +-1 count at an edge (rounding) */
    }
    assert_true(last[1] < 1000000u);           /* wrapped */
    assert_true(idx[1] >= 14 && idx[1] <= 15); /* the 15th edge falls exactly at t = 1 s */
    assert_true(idx[0] == 15 || idx[0] == 14 || idx[0] == 16);
}

static void test_accelerometer(void **st)
{
    (void)st;
    vp_params_t p;
    vp_params_default(&p);
    vp_params_preset(&p, "circle");
    must_set(&p, "acc.noise_ug", "0");
    must_set(&p, "acc.bw_hz", "5000");
    must_set(&p, "init", "steady");
    static vp_plant_t pl;
    must_init(&pl, &p);
    double lsb = vp_params_acc_lsb_g(&p), amax = 0;
    assert_true(fabs(lsb - 32.0 / 65536) < 1e-15);
    int nnew = 0;
    for (int k = 0; k < 1000; k++) {
        vp_plant_step_io(&pl);
        vp_sensors_t s;
        vp_plant_sensors(&pl, &s);
        vp_truth_t t;
        vp_plant_truth(&pl, &t);
        if (!s.acc_new) {
            continue;
        }
        nnew++;
        double gx = t.ax1 / VP_G0, gy = t.ay1 / VP_G0;
        amax = fmax(amax, hypot(gx, gy));
        /* wide filter: within phase lag of 1/(2 pi 5 kHz) at 15-45 Hz, plus 1 LSB */
        assert_true(fabs(s.acc_raw[0] * lsb - gx) < 0.06 + lsb);
        assert_true(fabs(s.acc_raw[1] * lsb - gy) < 0.06 + lsb);
        assert_int_equal(s.acc_sat, 0);
    }
    assert_int_equal(nnew, 500);
    print_message("circle preset peak acceleration %.2f g\n", amax);
    assert_true(amax > 4 && amax < 12);
    /* saturation with a 2 g range */
    must_set(&p, "acc.range_g", "2");
    must_init(&pl, &p);
    int sat = 0;
    for (int k = 0; k < 100; k++) {
        vp_plant_step_io(&pl);
        vp_sensors_t s;
        vp_plant_sensors(&pl, &s);
        sat |= s.acc_sat;
        assert_true(s.acc_raw[0] >= -32768 && s.acc_raw[0] <= 32767);
    }
    assert_true(sat);
    /* noise: at rest (ideal drive off not possible) use torque mode with zero command */
    vp_params_default(&p);
    must_set(&p, "drive.mode", "torque");
    must_set(&p, "acc.gravity", "1");
    must_init(&pl, &p);
    double s1 = 0, s2 = 0, my = 0;
    int n = 0, last = -2;
    for (int k = 0; k < 20000; k++) {
        vp_plant_step_io(&pl);
        vp_sensors_t s;
        vp_plant_sensors(&pl, &s);
        if (!s.acc_new) {
            continue;
        }
        /* 500 Hz on the 1 kHz tick: every second tick, for 20 s (rounding of the sums of h
         * and of 1/rate once moved a sample by one tick) */
        assert_int_equal(k - last, 2);
        last = k;
        s1 += s.acc_raw[0] * lsb;
        s2 += s.acc_raw[0] * lsb * s.acc_raw[0] * lsb;
        my += s.acc_raw[1] * lsb;
        n++;
    }
    double rms = sqrt(s2 / n - (s1 / n) * (s1 / n)), expect = 150e-6 * sqrt(VP_PI / 2 * 500);
    print_message("accelerometer noise rms %.3f mg (expected %.3f mg), mean y %.4f g\n", rms * 1e3,
                  expect * 1e3, my / n);
    assert_true(fabs(rms / expect - 1) < 0.05);
    assert_true(fabs(my / n - 1.0) < 0.001);
    /* a rate that does not divide the tick: samples at the first tick at or after they are
     * due, 2 or 3 ticks apart at 400 Hz, 4000 in 10 s */
    must_set(&p, "acc.rate_hz", "400");
    must_init(&pl, &p);
    n = 0;
    last = -3;
    for (int k = 0; k < 10000; k++) {
        vp_plant_step_io(&pl);
        vp_sensors_t s;
        vp_plant_sensors(&pl, &s);
        if (!s.acc_new) {
            continue;
        }
        assert_true(k - last == 2 || k - last == 3);
        last = k;
        n++;
    }
    assert_int_equal(n, 4000);
}

static void test_events(void **st)
{
    (void)st;
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "event.0", "0.5 m1 60");
    must_set(&p, "event.1", "0.25 k3 40000");
    must_set(&p, "event.2", "0.75 cx 300");
    static vp_plant_t pl;
    must_init(&pl, &p);
    for (int k = 0; k < 1000; k++) {
        vp_plant_step_io(&pl);
        double t = vp_plant_time(&pl);
        assert_true(pl.p.m1 == (t > 0.5 + 1e-9 ? 60.0 : 50.0) || fabs(t - 0.5) < 2e-3);
        assert_true(pl.p.k[1] == (t > 0.25 + 1e-9 ? 40000.0 : 50000.0) || fabs(t - 0.25) < 2e-3);
    }
    assert_true(pl.p.cx == 300.0);
    /* mismatch changes the orbit: x no longer cancels */
    vp_truth_t t;
    vp_plant_truth(&pl, &t);
    char buf[64];
    assert_int_equal(vp_params_get(&pl.p, "k3", buf, sizeof buf), 0);
    assert_string_equal(buf, "40000");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_slider_kinematics),
        cmocka_unit_test(test_convergence_ideal),
        cmocka_unit_test(test_convergence_drive),
        cmocka_unit_test(test_adams_coefficients),
        cmocka_unit_test(test_integrator_switching),
        cmocka_unit_test(test_ideal_events),
        cmocka_unit_test(test_lag0_uses_rk4),
        cmocka_unit_test(test_sensor_event_keeps_trajectory),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_bad_params),
        cmocka_unit_test(test_encoder_wrap_index),
        cmocka_unit_test(test_accelerometer),
        cmocka_unit_test(test_events),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
