/* The orbit estimate as an ellipse (SHAPE, SHAPEQ) against the plant's true x1, y1: semi-axes,
 * orientation, axis ratio, sense, 2w content and their validity flags. In process (fixture:
 * real vp_pnode + vp_model with default sensor noise, the firmware core over encoded frames).
 * Label "closedloop". */
#include "fx.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static fx_t fx;

static void start_locked(double gamma_deg)
{
    assert_int_equal(fx_init(&fx, NULL, NULL), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2478f, (float)gamma_deg);
    for (int i = 0; i < 6000 && fx.fw.state != VP_ST_LOCKED; i++) {
        fx_tick(&fx);
    }
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
    fx_run(&fx, 2.5); /* support transient (sigma 1.9 /s) */
}

/* the worst difference between n consecutive firmware estimates and the truth over their span */
typedef struct {
    double major_pct, minor_um, ratio, orient_deg, h2;
    fx_shape_t truth;
    vp_fw_shape_t est;
} shape_err_t;

static void compare(int n, shape_err_t *e)
{
    memset(e, 0, sizeof *e);
    fx_truth_start(&fx, 4.0 * n + 8.0);
    uint32_t seq = fx.fw.orbit.seq;
    vp_fw_shape_t est[64];
    memset(est, 0, sizeof est);
    int got = 0;
    while (!fx.truth.done) {
        fx_tick(&fx);
        if (fx.fw.orbit.seq != seq) {
            seq = fx.fw.orbit.seq;
            if (got < n && got < 64) {
                est[got++] = fx.fw.orbit.shape;
            }
        }
    }
    assert_true(got >= n && got > 0);
    fx_truth_shape(&fx, &e->truth);
    const fx_shape_t *t = &e->truth;
    for (int i = 0; i < got; i++) {
        const vp_fw_shape_t *s = &est[i];
        assert_true(s->valid);
        e->major_pct = fmax(e->major_pct, fabs(s->major_um / t->major_um - 1.0) * 100.0);
        e->minor_um = fmax(e->minor_um, fabs(s->minor_um - t->minor_um));
        e->ratio = fmax(e->ratio, fabs(s->ratio - t->ratio));
        double d = fmod(s->orient_deg - t->orient_deg + 270.0, 180.0) - 90.0;
        e->orient_deg = fmax(e->orient_deg, fabs(d));
        e->h2 = fmax(e->h2, fabs(s->h2 - t->h2));
    }
    e->est = est[got - 1];
}

/* gamma -90: the vertical line of Fig. 2(a); orientation valid, no sense */
static void test_shape_line(void **s)
{
    (void)s;
    start_locked(-90.0);
    shape_err_t e;
    compare(8, &e);
    printf("line: truth major %.1f um minor %.1f um ratio %.5f orient %.3f deg h2 %.4f; "
           "est err major %.3f %% minor %.2f um ratio %.5f orient %.3f deg h2 %.5f\n",
           e.truth.major_um, e.truth.minor_um, e.truth.ratio, e.truth.orient_deg, e.truth.h2,
           e.major_pct, e.minor_um, e.ratio, e.orient_deg, e.h2);
    assert_true(e.truth.ratio < 0.02);
    assert_true(fabs(fabs(e.truth.orient_deg) - 90.0) < 1.0);
    assert_true(e.major_pct < 0.5);
    assert_true(e.ratio < 0.003);
    assert_true(e.orient_deg < 0.2);
    assert_true(e.h2 < 0.005);
    assert_true(e.est.orient_valid);
    /* the frames say the same */
    fx_run(&fx, 0.2);
    assert_true(fx.shape.flags & VP_SHAPE_F_VALID);
    assert_true(fx.shape.flags & VP_SHAPE_F_ORIENT);
    assert_true(fx.shape.minor_um <= fx.shape.major_um);
    assert_true(fabs(fabs(fx.shape.orient_cdeg / 100.0) - 90.0) < 1.0);
    assert_true(fx.shapeq.flags & VP_SHAPEQ_F_RATIO);
    assert_true(fx.shapeq.flags & VP_SHAPEQ_F_H2);
    assert_true(fx.shapeq.ratio_e4 < 200u);
    assert_int_equal(fx.shapeq.target, VP_TGT_NONE);
    if (e.est.ratio < VP_FW_SHAPE_FLAT) {
        assert_int_equal(fx.shapeq.sense, VP_SENSE_NONE); /* a line has no sense */
    }
}

/* gamma 0: the near-circle; no orientation, counter-clockwise like the truth */
static void test_shape_circle(void **s)
{
    (void)s;
    start_locked(0.0);
    shape_err_t e;
    compare(8, &e);
    printf("circle: truth ratio %.5f sense %d h2 %.4f; est err major %.3f %% ratio %.5f h2 %.5f\n",
           e.truth.ratio, e.truth.sense, e.truth.h2, e.major_pct, e.ratio, e.h2);
    assert_true(e.truth.ratio > 0.98);
    assert_int_equal(e.truth.sense, VP_SENSE_CCW);
    assert_int_equal(e.est.sense, VP_SENSE_CCW);
    assert_true(e.major_pct < 0.5);
    assert_true(e.ratio < 0.003);
    assert_true(e.h2 < 0.005);
    fx_run(&fx, 0.2);
    assert_int_equal(fx.shapeq.sense, VP_SENSE_CCW);
    assert_true(fx.shapeq.ratio_e4 > 9800u);
    if (e.est.ratio > VP_FW_SHAPE_ROUND) {
        assert_false(fx.shape.flags & VP_SHAPE_F_ORIENT); /* a circle has no orientation */
    }
}

/* gamma +60: the wide ellipse of Fig. 2(b), clockwise (gamma and gamma + 180 mirror the sense) */
static void test_shape_ellipse(void **s)
{
    (void)s;
    start_locked(60.0);
    shape_err_t e;
    compare(8, &e);
    printf("ellipse: truth ratio %.5f orient %.3f sense %d; est err major %.3f %% ratio %.5f "
           "orient %.3f deg\n",
           e.truth.ratio, e.truth.orient_deg, e.truth.sense, e.major_pct, e.ratio, e.orient_deg);
    assert_true(e.truth.ratio > 0.1 && e.truth.ratio < 0.9);
    assert_int_equal(e.est.sense, e.truth.sense);
    assert_true(e.ratio < 0.003);
    assert_true(e.orient_deg < 0.2);
    assert_true(fx.fw.orbit.shape.orient_valid);
}

/* not spinning: nothing valid */
static void test_shape_invalid_at_rest(void **s)
{
    (void)s;
    assert_int_equal(fx_init(&fx, NULL, NULL), 0);
    fx_run(&fx, 0.5);
    assert_false(fx.shape.flags & (VP_SHAPE_F_VALID | VP_SHAPE_F_ORIENT));
    assert_false(fx.shapeq.flags & (VP_SHAPEQ_F_RATIO | VP_SHAPEQ_F_H2));
    assert_int_equal(fx.shapeq.sense, VP_SENSE_NONE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shape_invalid_at_rest),
        cmocka_unit_test(test_shape_line),
        cmocka_unit_test(test_shape_circle),
        cmocka_unit_test(test_shape_ellipse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
