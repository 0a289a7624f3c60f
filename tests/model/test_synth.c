/* Trajectory synthesis (plant/model synth.c): the linear form of the orbit family against the
 * full frequency solution, the Fig. 2 targets on the default machine, a mismatched machine
 * (fold moved, circle out of reach with gamma alone, the stroke change that reaches it), bad
 * targets. Label "model". */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "helpers.h"
#include "vp/synth.h"

#define DEG (VP_PI / 180.0)

static double wrap_deg(double a)
{
    return atan2(sin(a * DEG), cos(a * DEG)) / DEG;
}

/* P(gamma) = A e^{j gamma} + B reproduces the frequency solution's fundamental at any gamma */
static void test_linear_family(void **s)
{
    (void)s;
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "k2", "42500");
    must_set(&p, "theta2_deg", "-110");
    vp_syn_lin_t m;
    assert_int_equal(vp_syn_linearise(&p, 0.0, &m), 0);
    for (int i = 0; i < 24; i++) {
        double g = -170.0 + 15.0 * i;
        p.gamma = g * DEG;
        vp_freq_t fs;
        assert_int_equal(vp_freq_solve(&p, 0.0, &fs), 0);
        vp_syn_orbit_t o;
        vp_syn_orbit_at(&m, g * DEG, &o);
        assert_true(fabs(o.X - fs.orbit.X) < 1e-9 * fs.orbit.a);
        assert_true(fabs(o.Y - fs.orbit.Y) < 1e-9 * fs.orbit.a);
        assert_true(fabs(o.major - fs.orbit.a) < 1e-9 * fs.orbit.a);
        assert_true(fabs(o.minor - fs.orbit.b) < 1e-9 * fs.orbit.a);
        if (fs.orbit.b < 0.99 * fs.orbit.a) {
            assert_true(fabs(wrap_deg(2.0 * (o.orient - fs.orbit.psi) / DEG)) < 1e-6);
        }
    }
}

static void best(const vp_params_t *p, vp_syn_target_t t, vp_syn_result_t *r)
{
    vp_syn_lin_t m;
    vp_syn_tol_t tol;
    vp_syn_tol_default(&tol);
    assert_int_equal(vp_syn_target_check(&t), 0);
    assert_int_equal(vp_syn_linearise(p, 0.0, &m), 0);
    vp_syn_best(&m, &t, &tol, r);
}

/* the Fig. 2 gammas come out of the targets on the default machine */
static void test_fig2_targets(void **s)
{
    (void)s;
    vp_params_t p;
    vp_params_default(&p);
    const struct {
        vp_syn_target_t t;
        double gamma;
    } c[] = {
        {{VP_SYN_LINE, 90.0 * DEG, 0.0, 0}, -90.0},        /* Fig. 2a curve 1 */
        {{VP_SYN_LINE, 0.0, 0.0, 0}, 90.0},                /* curve 2 */
        {{VP_SYN_ELLIPSE, 90.0 * DEG, 0.26795, 1}, -60.0}, /* Fig. 2b curve 1 */
        {{VP_SYN_ELLIPSE, 0.0, 0.26795, 1}, 60.0},         /* curve 2 */
        {{VP_SYN_CIRCLE, 0.0, 0.0, 1}, 0.0},               /* curve 4 */
        {{VP_SYN_CIRCLE, 0.0, 0.0, -1}, 180.0},            /* its mirror image */
        {{VP_SYN_ZETA, 30.0 * DEG, 0.0, 0}, 30.0},         /* the orbit mode's zeta */
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        vp_syn_result_t r;
        best(&p, c[i].t, &r);
        printf("target %zu: gamma %.4f deg (Fig. 2: %.0f), ratio %.5f, verdict %d\n", i,
               r.orbit.gamma / DEG, c[i].gamma, r.orbit.ratio, r.verdict);
        assert_int_equal(r.verdict, VP_SYN_REACHABLE);
        assert_true(fabs(wrap_deg(r.orbit.gamma / DEG - c[i].gamma)) < 0.05);
    }
    /* an inclined line is not in the symmetric machine's family: the guides must turn */
    vp_syn_target_t t = {VP_SYN_LINE, 60.0 * DEG, 0.0, 0};
    vp_syn_result_t r;
    best(&p, t, &r);
    assert_int_equal(r.verdict, VP_SYN_UNREACHABLE);
    vp_syn_tol_t tol;
    vp_syn_tol_default(&tol);
    vp_syn_geom_t g;
    assert_int_equal(vp_syn_geometry(&p, &t, &tol, &g), 0);
    assert_true(g.found);
    assert_true(fabs(g.rot / DEG + 30.0) <= 1.0); /* the symmetric pair turned by -30 deg */
    assert_true(fabs(g.r.d_angle) <= tol.angle);
}

/* k2 = 0.85 k3 with m1 + 20 %: the vertical line's fold moves by about 30 deg and leans; the
 * circle is out of reach with gamma alone; a stroke ratio brings it back */
static void test_mismatched(void **s)
{
    (void)s;
    vp_params_t p;
    vp_params_default(&p);
    must_set(&p, "k2", "42500");
    must_set(&p, "m1", "60");
    vp_syn_result_t r;
    best(&p, (vp_syn_target_t){VP_SYN_LINE, 90.0 * DEG, 0.0, 0}, &r);
    printf("mismatched vertical line: gamma %.2f deg, orientation %.2f deg, verdict %d\n",
           r.orbit.gamma / DEG, r.orbit.orient / DEG, r.verdict);
    assert_true(fabs(r.orbit.gamma / DEG + 90.0) > 20.0);
    assert_true(r.orbit.ratio < 0.001);
    assert_int_equal(r.verdict, VP_SYN_BEST);
    vp_syn_target_t c = {VP_SYN_CIRCLE, 0.0, 0.0, 1};
    best(&p, c, &r);
    printf("mismatched circle: gamma %.2f deg, ratio %.4f, verdict %d\n", r.orbit.gamma / DEG,
           r.orbit.ratio, r.verdict);
    assert_true(r.orbit.ratio < 0.9);
    assert_int_equal(r.verdict, VP_SYN_UNREACHABLE);
    vp_syn_tol_t tol;
    vp_syn_tol_default(&tol);
    vp_syn_geom_t g;
    assert_int_equal(vp_syn_geometry(&p, &c, &tol, &g), 0);
    assert_true(g.found);
    assert_true(g.stroke < 0.95 && g.stroke > 0.7); /* the softer branch gets the shorter crank */
    assert_true(g.r.orbit.ratio >= 0.98);
    /* the speed is a knob too: a little slower balances the branches */
}

static void test_bad_targets(void **s)
{
    (void)s;
    assert_int_equal(vp_syn_target_check(&(vp_syn_target_t){VP_SYN_ELLIPSE, 0.0, 1.0, 1}), -2);
    assert_int_equal(vp_syn_target_check(&(vp_syn_target_t){VP_SYN_ELLIPSE, 0.0, 0.0, 1}), -2);
    assert_int_equal(vp_syn_target_check(&(vp_syn_target_t){VP_SYN_LINE, 0.0, 0.0, 1}), -2);
    assert_int_equal(vp_syn_target_check(&(vp_syn_target_t){VP_SYN_ZETA, 0.0, 0.0, 0}), -2);
    assert_int_equal(vp_syn_target_check(&(vp_syn_target_t){VP_SYN_CIRCLE, 0.0, 0.0, 2}), -2);
    assert_int_equal(vp_syn_target_check(&(vp_syn_target_t){7, 0.0, 0.0, 0}), -2);
    assert_int_equal(vp_syn_target_check(&(vp_syn_target_t){VP_SYN_CIRCLE, NAN, 0.0, 0}), -2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_family),
        cmocka_unit_test(test_fig2_targets),
        cmocka_unit_test(test_mismatched),
        cmocka_unit_test(test_bad_targets),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
