/* firmware core estimator: unwrapping across the 24- and 32-bit counter wrap, PLL convergence
 * on quantized counts with a derived speed-error bound, gain / loop stability checks */
#include "vp/fw.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdio.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define DT 0.001f
#define CPR 16384.0

/* Noise gains of the PLL's velocity output for a position-measurement error n[k]:
 * v = h * n with h the impulse response of the same (linear) recurrence the firmware runs.
 * Quantization (floor) error is in [0, 1) count: a constant 0.5 offset, rejected in steady
 * state (H(1) = 0), plus a part bounded by 0.5 count. Hence |v_err| <= 0.5 * ||h||_1 (hard
 * bound) and, for white quantization noise of variance 1/12, rms = ||h||_2 / sqrt(12). */
static void pll_noise_gains(float bw, double *l1, double *l2)
{
    double kp = 2.0 * bw, ki = kp * kp / 4.0, dt = DT;
    double x = 0.0, v = 0.0, s1 = 0.0, s2 = 0.0;
    for (int k = 0; k < 20000; k++) {
        double n = (k == 0) ? 1.0 : 0.0;
        double pred = x + dt * v;
        double e = n - pred;
        x = pred + dt * kp * e;
        v += dt * ki * e;
        s1 += fabs(v);
        s2 += v * v;
    }
    *l1 = s1;
    *l2 = sqrt(s2);
}

typedef struct {
    double peak, rms; /* speed error rad/s after settling */
    int64_t pos_err;  /* unwrapped position minus truth, counts */
} run_t;

/* true position x0 + v t (counts), counter of `bits` bits, speed v_rad (rad/s) */
static run_t run_pll(float bw, uint32_t bits, double x0, double v_rad, double settle_s,
                     double meas_s)
{
    vp_fw_est_t e;
    vp_fw_est_reset(&e);
    float kp = 2.0f * bw, ki = kp * kp / 4.0f;
    double vc = v_rad * CPR / (2.0 * M_PI); /* counts/s */
    uint64_t mask = (bits >= 32u) ? 0xFFFFFFFFull : ((1ull << bits) - 1ull);
    long n_settle = lround(settle_s / DT), n = n_settle + lround(meas_s / DT);
    run_t r = {0.0, 0.0, 0};
    double s2 = 0.0;
    int64_t first = 0;
    for (long k = 0; k <= n; k++) {
        double x = x0 + vc * (double)k * (double)DT;
        int64_t q = (int64_t)floor(x);
        uint32_t raw = (uint32_t)((uint64_t)q & mask);
        vp_fw_est_update(&e, raw, bits, kp, ki, DT, 0u);
        if (k == 0) {
            first = q;
        }
        int64_t want = (int64_t)(q - first) + (int64_t)((uint64_t)first & mask);
        if (e.pos != want) {
            r.pos_err = e.pos - want;
        }
        if (k > n_settle) {
            double err = ((double)e.vel - vc) * 2.0 * M_PI / CPR;
            s2 += err * err;
            if (fabs(err) > r.peak) {
                r.peak = fabs(err);
            }
        }
    }
    r.rms = sqrt(s2 / (double)(n - n_settle));
    return r;
}

static void check_bound(float bw, uint32_t bits, double x0, double v)
{
    double l1, l2;
    pll_noise_gains(bw, &l1, &l2);
    double bound = 0.5 * l1 * 2.0 * M_PI / CPR; /* rad/s */
    double rms_white = l2 / sqrt(12.0) * 2.0 * M_PI / CPR;
    run_t r = run_pll(bw, bits, x0, v, 0.3, 2.0);
    printf("bw %.0f bits %u v %.2f: speed error peak %.4f rad/s (bound %.4f), rms %.4f "
           "(white-noise prediction %.4f)\n",
           (double)bw, bits, v, r.peak, bound, r.rms, rms_white);
    assert_int_equal(r.pos_err, 0);
    /* float rounding of the estimate adds a few 1e-4 rad/s at most */
    assert_true(r.peak <= bound * 1.02 + 1e-3);
    assert_true(r.rms <= bound);
    assert_true(r.rms <= 3.0 * rms_white);
}

static void test_wrap24(void **s)
{
    (void)s;
    /* starts 2000 counts below the 24-bit wrap, crosses it within ~8 ticks, many more later */
    check_bound(300.0f, 24u, 16777216.0 - 2000.0, 100.0);
    check_bound(300.0f, 24u, 2000.0, -100.0); /* downwards through 0 */
    check_bound(300.0f, 24u, 16777216.0 - 2000.0, 94.2477796);
}

static void test_wrap32(void **s)
{
    (void)s;
    check_bound(300.0f, 32u, 4294967296.0 - 3000.0, 100.0);
    check_bound(100.0f, 32u, 3000.0, -60.0);
    check_bound(450.0f, 32u, 4294967296.0 - 3000.0, 140.0);
}

static void test_converges_from_zero_speed(void **s)
{
    (void)s;
    /* a 94 rad/s speed step seen from rest: critically damped at bw, after 60 ms within 1 % */
    vp_fw_est_t e;
    vp_fw_est_reset(&e);
    float kp = 600.0f, ki = kp * kp / 4.0f;
    double vc = 94.2477796 * CPR / (2.0 * M_PI);
    for (int k = 0; k <= 60; k++) {
        vp_fw_est_update(&e, (uint32_t)floor(1000.0 + vc * k * 1e-3), 24u, kp, ki, DT, 0u);
    }
    assert_true(fabs((double)e.vel - vc) < 0.01 * vc);
}

/* a step beyond max_step re-seeds the estimator (speed 0, position = the new counts) and is
 * reported; a step at the limit is motion; both across the 24-bit wrap */
static void test_jump_limit(void **s)
{
    (void)s;
    vp_fw_est_t e;
    vp_fw_est_reset(&e);
    float kp = 600.0f, ki = kp * kp / 4.0f;
    uint32_t raw = 0xFFFF00u, lim = 800u;
    for (int k = 0; k < 500; k++) { /* 400 counts per tick through the wrap */
        assert_int_equal(vp_fw_est_update(&e, raw & 0xFFFFFFu, 24u, kp, ki, DT, lim), 0);
        raw += 400u;
    }
    assert_true(fabsf(e.vel - 400000.0f) < 100.0f);
    int64_t pos = e.pos;
    raw = e.last_raw + lim; /* exactly the limit: motion */
    assert_int_equal(vp_fw_est_update(&e, raw & 0xFFFFFFu, 24u, kp, ki, DT, lim), 0);
    assert_true(e.pos == pos + (int64_t)lim);
    raw += 3000000u; /* a jump */
    assert_int_equal(vp_fw_est_update(&e, raw & 0xFFFFFFu, 24u, kp, ki, DT, lim), 1);
    assert_true(e.valid && e.vel == 0.0f);
    assert_true(e.pos == (int64_t)(raw & 0xFFFFFFu) && e.est_int == e.pos);
    raw -= 5000000u; /* backwards too */
    assert_int_equal(vp_fw_est_update(&e, raw & 0xFFFFFFu, 24u, kp, ki, DT, lim), 1);
    /* no limit: the same step is unwrapped as motion */
    assert_int_equal(vp_fw_est_update(&e, (raw + 3000000u) & 0xFFFFFFu, 24u, kp, ki, DT, 0u), 0);
}

static void test_gain_check(void **s)
{
    (void)s;
    assert_int_equal(vp_fw_pll_check(300.0f, DT), 0);
    assert_int_equal(vp_fw_pll_check(499.0f, DT), 0);  /* kp dt = 0.998 */
    assert_int_equal(vp_fw_pll_check(500.0f, DT), -1); /* kp dt = 1 */
    assert_int_equal(vp_fw_pll_check(2000.0f, DT), -1);
    assert_int_equal(vp_fw_pll_check(0.0f, DT), -1);
    assert_int_equal(vp_fw_pll_check(-5.0f, DT), -1);
    assert_int_equal(vp_fw_pll_check(NAN, DT), -1);
    assert_int_equal(vp_fw_pll_check(4000.0f, 100e-6f), 0); /* a faster tick supports more */

    vp_fw_params_t p;
    const char *bad = NULL;
    vp_fw_params_default(&p);
    assert_int_equal(vp_fw_params_check(&p, &bad), 0);
    p.pll_bw = 600.0f;
    assert_int_equal(vp_fw_params_check(&p, &bad), -1);
    assert_string_equal(bad, "pll_bw");
    vp_fw_t fw;
    assert_int_equal(vp_fw_init(&fw, &p), -1);
    p.io_period_us = 500u; /* the same bandwidth is fine at 2 kHz */
    assert_int_equal(vp_fw_params_check(&p, &bad), 0);

    /* the sampled-data phase loop: ZOH + 1 ms lag + J; too much gain is refused */
    vp_fw_params_default(&p);
    p.phase_kp = 20000.0f;
    p.phase_kd = 60.0f;
    assert_int_equal(vp_fw_params_check(&p, &bad), -1);
    assert_string_equal(bad, "phase_kp");
    vp_fw_params_default(&p);
    p.phase_kd = 0.0f; /* PI on a double integrator: never stable */
    assert_int_equal(vp_fw_params_check(&p, &bad), -1);
    vp_fw_params_default(&p);
    p.master_kp = 0.0f; /* no damping on the master: marginal at best -> refused */
    assert_int_equal(vp_fw_params_check(&p, &bad), -1);

    vp_fw_params_default(&p);
    p.count_bits = 12u; /* 4096 < counts per rev */
    assert_int_equal(vp_fw_params_check(&p, &bad), -1);
    assert_string_equal(bad, "count_bits");
    vp_fw_params_default(&p);
    p.lock_lost_deg = 0.1f; /* not above lock_tol_deg (0.15) */
    assert_int_equal(vp_fw_params_check(&p, &bad), -1);
    vp_fw_params_default(&p);
    p.omega_ref = 200.0f; /* above overspeed */
    assert_int_equal(vp_fw_params_check(&p, &bad), -1);
    vp_fw_params_default(&p);
    p.orbit_tol_deg = 0.2f; /* the deadband (0.2) must stay below the tolerance */
    assert_int_equal(vp_fw_params_check(&p, &bad), -1);
    assert_string_equal(bad, "orbit_deadband_deg");
    p.orbit_deadband_deg = 0.1f;
    assert_int_equal(vp_fw_params_check(&p, &bad), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wrap24),
        cmocka_unit_test(test_wrap32),
        cmocka_unit_test(test_converges_from_zero_speed),
        cmocka_unit_test(test_jump_limit),
        cmocka_unit_test(test_gain_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
