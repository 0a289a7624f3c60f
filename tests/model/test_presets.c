/* Fig. 2 presets with ideal drives: orbit class, and time-domain steady state vs the
 * frequency-domain solution (0.2 % on X, Y; 0.2 deg on Delta). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"

typedef struct {
    vp_freq_orbit_t td, fd; /* time domain, frequency domain */
} result_t;

static void run_preset(const char *name, result_t *r)
{
    vp_params_t p;
    vp_params_default(&p);
    assert_int_equal(vp_params_preset(&p, name), 0);
    vp_freq_t fs;
    assert_int_equal(vp_freq_solve(&p, 0, &fs), 0);
    r->fd = fs.orbit;
    static vp_plant_t pl;
    must_init(&pl, &p);
    /* from rest: slowest decay 2.0 1/s, 12 s leaves e^-24 of the transient */
    for (int k = 0; k < 12000; k++) {
        vp_plant_step_io(&pl);
    }
    analyse_orbit(&pl, 3, &r->td);
    const vp_freq_orbit_t *a = &r->td, *b = &r->fd;
    print_message("%-17s time: X=%.5f Y=%.5f mm D=%8.3f ptp %.4f/%.4f maj=%7.3f ratio=%.4f\n", name,
                  a->X * 1e3, a->Y * 1e3, a->Delta * RAD2DEG, a->ptp_x * 1e3, a->ptp_y * 1e3,
                  a->major_angle * RAD2DEG, a->axis_ratio);
    print_message(
        "%-17s freq: X=%.5f Y=%.5f mm D=%8.3f ptp %.4f/%.4f maj=%7.3f ratio=%.4f psi=%.3f\n", "",
        b->X * 1e3, b->Y * 1e3, b->Delta * RAD2DEG, b->ptp_x * 1e3, b->ptp_y * 1e3,
        b->major_angle * RAD2DEG, b->axis_ratio, b->psi * RAD2DEG);
    /* agreement: amplitudes relative to the larger one where one channel cancels */
    double big = fmax(b->X, b->Y);
    double tolX = b->X > 0.05 * big ? 0.002 * b->X : 0.002 * big;
    double tolY = b->Y > 0.05 * big ? 0.002 * b->Y : 0.002 * big;
    assert_true(fabs(a->X - b->X) < tolX);
    assert_true(fabs(a->Y - b->Y) < tolY);
    if (b->X > 0.05 * big && b->Y > 0.05 * big) {
        assert_true(fabs(vp_wrap180((a->Delta - b->Delta) * RAD2DEG)) < 0.2);
    }
    assert_true(fabs(a->ptp_x - b->ptp_x) < 0.002 * big + 1e-9);
    assert_true(fabs(a->ptp_y - b->ptp_y) < 0.002 * big + 1e-9);
}

static void test_vertical(void **st)
{
    (void)st;
    result_t r;
    run_preset("vertical", &r);
    assert_true(r.td.ptp_x < 0.01 * r.td.ptp_y);
    assert_true(fabs(fabs(r.td.major_angle * RAD2DEG) - 90.0) < 0.5);
}

static void test_horizontal(void **st)
{
    (void)st;
    result_t r;
    run_preset("horizontal", &r);
    assert_true(r.td.ptp_y < 0.01 * r.td.ptp_x);
    assert_true(fabs(r.td.major_angle * RAD2DEG) < 0.5);
}

static void test_inclined_line(void **st)
{
    (void)st;
    result_t r;
    run_preset("inclined-line", &r);
    double a = r.td.major_angle * RAD2DEG;
    assert_true(r.td.axis_ratio < 0.01);                     /* a line */
    assert_true(fabs(a) > 10 && fabs(a) < 80);               /* inclined */
    assert_true(fabs(a - r.fd.major_angle * RAD2DEG) < 0.2); /* = frequency solution */
    assert_true(fabs(a - r.fd.psi * RAD2DEG) < 0.2);         /* = Section 2.4 formula */
    /* Delta in {0, 180}: rectilinear */
    assert_true(fabs(fabs(r.td.Delta * RAD2DEG) - 180.0) < 0.2 || fabs(r.td.Delta * RAD2DEG) < 0.2);
}

static void test_tall_ellipse(void **st)
{
    (void)st;
    result_t r;
    run_preset("tall-ellipse", &r);
    assert_true(fabs(fabs(r.td.major_angle * RAD2DEG) - 90.0) < 1.0);
    assert_true(r.td.axis_ratio > 0.1 && r.td.axis_ratio < 0.9);
    assert_true(r.td.ptp_y > 2 * r.td.ptp_x);
}

static void test_wide_ellipse(void **st)
{
    (void)st;
    result_t r;
    run_preset("wide-ellipse", &r);
    assert_true(fabs(r.td.major_angle * RAD2DEG) < 1.0);
    assert_true(r.td.axis_ratio > 0.1 && r.td.axis_ratio < 0.9);
    assert_true(r.td.ptp_x > 2 * r.td.ptp_y);
}

static void test_inclined_ellipse(void **st)
{
    (void)st;
    result_t r, tall;
    run_preset("inclined-ellipse", &r);
    run_preset("tall-ellipse", &tall);
    double a = r.td.major_angle * RAD2DEG, at = tall.td.major_angle * RAD2DEG;
    /* rotated by the guide layout: guides turned by +25 deg, orbit follows */
    double rot = vp_wrap180(2 * (a - at)) / 2;
    print_message("inclined-ellipse rotation vs tall ellipse: %.3f deg\n", rot);
    assert_true(fabs(rot) > 10 && fabs(rot) < 40);
    assert_true(fabs(a - r.fd.major_angle * RAD2DEG) < 0.2);
    assert_true(r.td.axis_ratio > 0.1 && r.td.axis_ratio < 0.9);
}

static void test_circle(void **st)
{
    (void)st;
    result_t r;
    run_preset("circle", &r);
    assert_true(r.td.axis_ratio > 0.98);
    assert_true(fabs(fabs(r.td.Delta * RAD2DEG) - 90.0) < 0.5);
    assert_true(fabs(r.td.rho - 1.0) < 0.01);
}

static void test_preset_names(void **st)
{
    (void)st;
    size_t count;
    const vp_preset_t *ps = vp_params_presets(&count);
    vp_params_t p;
    for (size_t i = 0; i < count; i++) {
        vp_params_default(&p);
        assert_int_equal(vp_params_preset(&p, ps[i].name), 0);
        assert_non_null(vp_params_preset_description(ps[i].name));
        assert_int_equal(vp_params_validate(&p, NULL, 0), 0);
    }
    assert_true(count >= 7);
    assert_int_equal(vp_params_preset(&p, "no-such-preset"), -1);
    /* paper values */
    vp_params_default(&p);
    vp_params_preset(&p, "inclined-ellipse");
    assert_true(fabs(p.theta[VP_CH2] * RAD2DEG + 110) < 1e-9);
    assert_true(fabs(p.theta[VP_CH3] * RAD2DEG + 20) < 1e-9);
    assert_true(fabs(p.gamma * RAD2DEG + 60) < 1e-9);
    vp_params_preset(&p, "inclined-line");
    assert_true(p.r[VP_CH2] == 0.01 && p.r[VP_CH3] == 0.03);
    vp_params_default(&p);
    assert_true(fabs(p.gamma * RAD2DEG + 90) < 1e-9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_preset_names),     cmocka_unit_test(test_vertical),
        cmocka_unit_test(test_horizontal),       cmocka_unit_test(test_inclined_line),
        cmocka_unit_test(test_tall_ellipse),     cmocka_unit_test(test_wide_ellipse),
        cmocka_unit_test(test_inclined_ellipse), cmocka_unit_test(test_circle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
