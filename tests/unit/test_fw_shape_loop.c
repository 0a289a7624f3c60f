/* Shape mode in process (fixture: real vp_pnode + vp_model, the firmware core over encoded
 * frames): the Fig. 2 targets on the default plant, a target switch while running, refusals,
 * and mismatched plants against the best reachable orbit found by sweeping the frequency model
 * with the true parameters (vp_syn_*). Label "closedloop". */
#include "fx.h"
#include "vp/synth.h"
#include "vp/vpmath.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static fx_t fx;

static void start_locked(const vp_params_t *plant, double gamma_deg)
{
    assert_int_equal(fx_init(&fx, plant, NULL), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2478f, (float)gamma_deg);
    for (int i = 0; i < 15000 && fx.fw.state != VP_ST_LOCKED; i++) {
        fx_tick(&fx);
    }
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
}

/* v in the object's own SDO type: an integer for UNSIGNED32 (shape_kind, shape_sense) */
static void sdo_write(uint16_t index, float v)
{
    unsigned n = fx.n_sdo;
    const vp_fw_obj_info_t *o = vp_fw_obj_find(index);
    assert_non_null(o);
    const uint32_t raw = o->type == VP_FW_TYPE_UNSIGNED32 ? (uint32_t)v : vp_f2u(v);
    fx_sdo(&fx, VP_SDO_CCS_DOWNLOAD, index, 0, raw);
    fx_tick(&fx);
    assert_int_equal(fx.n_sdo, n + 1u);
    assert_int_equal(fx.sdo.cs, VP_SDO_SCS_DOWNLOAD_OK);
}

/* a CMD SET and its ACK's result */
static uint8_t cmd(uint8_t flags, uint8_t mode, float gamma)
{
    unsigned n = fx.n_ack;
    fx_cmd_mode(&fx, VP_CMD_SET, flags, mode, 0.0f, gamma);
    fx_tick(&fx);
    assert_int_equal(fx.n_ack, n + 1u);
    return fx.ack.result;
}

/* stage the target over SDO, then CMD SET Mode SHAPE; the ACK's result */
static uint8_t target(unsigned kind, float ratio, float angle_deg, unsigned sense)
{
    sdo_write(VP_FW_OD_SHAPE_KIND, (float)kind);
    sdo_write(VP_FW_OD_SHAPE_KIND + 1u, ratio);
    sdo_write(VP_FW_OD_SHAPE_KIND + 2u, angle_deg);
    sdo_write(VP_FW_OD_SHAPE_KIND + 3u, (float)sense);
    return cmd(VP_CMD_F_MODE, VP_MODE_SHAPE, 0.0f);
}

/* runs until the loop is settled (reached or best effort) for two updates; the time or -1 */
static double until_settled(double max_s)
{
    double t0 = fx_time(&fx);
    uint32_t seen = fx.fw.shape.updates;
    int ok = 0;
    while (fx_time(&fx) - t0 < max_s) {
        fx_tick(&fx);
        assert_int_not_equal(fx.fw.state, VP_ST_FAULT);
        if (fx.fw.shape.updates != seen) {
            seen = fx.fw.shape.updates;
            if (getenv("TRACE")) {
                printf("  upd %u t %.2f gamma_meas_at %.3f now_ref %.3f ratio %.5f orient %.2f "
                       "best %.3f "
                       "probe %u\n",
                       seen, fx_time(&fx) - t0, fx.fw.shape.center_deg, fx.fw.p.gamma_ref_deg,
                       fx.fw.orbit.shape.ratio, fx.fw.orbit.shape.orient_deg,
                       fx.fw.shape.gamma_best_deg, fx.fw.shape.probe);
            }
            ok = (fx.fw.orbit_reached || fx.fw.orbit_sat) ? ok + 1 : 0;
            if (ok >= 1) {
                return fx_time(&fx) - t0;
            }
        }
    }
    return -1.0;
}

/* the plant's true orbit over 12 revolutions */
static void truth(fx_shape_t *t)
{
    fx_truth_start(&fx, 12.0);
    while (!fx.truth.done) {
        fx_tick(&fx);
    }
    fx_truth_shape(&fx, t);
}

static double angle_err(double a, double b)
{
    return fabs(fmod(a - b + 270.0, 180.0) - 90.0);
}

/* each Fig. 2 target on the default plant, one after the other while running */
static void test_fig2_targets(void **s)
{
    (void)s;
    start_locked(NULL, 0.0);
    const struct {
        unsigned kind;
        float ratio, angle;
        unsigned sense;
        const char *name;
    } c[] = {{VP_TGT_LINE, 0.0f, 90.0f, 0u, "vertical line"},
             {VP_TGT_CIRCLE, 0.0f, 0.0f, 1u, "circle ccw"},
             {VP_TGT_LINE, 0.0f, 0.0f, 0u, "horizontal line"},
             {VP_TGT_ELLIPSE, 0.26795f, 90.0f, 1u, "tall ellipse"},
             {VP_TGT_ELLIPSE, 0.26795f, 0.0f, 1u, "wide ellipse"},
             {VP_TGT_CIRCLE, 0.0f, 0.0f, 2u, "circle cw"}};
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        assert_int_equal(target(c[i].kind, c[i].ratio, c[i].angle, c[i].sense), VP_ACK_APPLIED);
        double ts = until_settled(30.0);
        fx_shape_t t;
        truth(&t);
        printf("%-16s settled in %.2f s: gamma %.3f deg, true ratio %.5f orient %.3f sense %d "
               "(reached %d)\n",
               c[i].name, ts, fx.fw.p.gamma_ref_deg, t.ratio, t.orient_deg, t.sense,
               fx.fw.orbit_reached);
        assert_true(ts > 0.0 && ts < 3.0);
        assert_true(fx.fw.orbit_reached);
        assert_int_equal(fx.shapeq.target, c[i].kind);
        if (c[i].kind == VP_TGT_LINE) {
            assert_true(t.ratio <= 0.02);
            assert_true(angle_err(t.orient_deg, c[i].angle) <= 1.0);
        } else if (c[i].kind == VP_TGT_CIRCLE) {
            assert_true(t.ratio >= 0.98);
            assert_int_equal(t.sense, c[i].sense);
        } else {
            assert_true(fabs(t.ratio / c[i].ratio - 1.0) <= 0.02);
            assert_true(angle_err(t.orient_deg, c[i].angle) <= 1.0);
            assert_int_equal(t.sense, c[i].sense);
        }
        assert_true(fx.loop.flags & VP_LOOP_F_ORBIT);
    }
    assert_int_equal(fx.n_emcy, 0u);
}

/* what the protocol cannot express is refused, and nothing changes */
static void test_refusals(void **s)
{
    (void)s;
    start_locked(NULL, 0.0);
    assert_int_equal(target(0u, 0.5f, 0.0f, 0u), VP_ACK_REFUSED_RANGE);          /* none staged */
    assert_int_equal(target(VP_TGT_LINE, 0.5f, 0.0f, 1u), VP_ACK_REFUSED_RANGE); /* sense */
    assert_int_equal(target(VP_TGT_ELLIPSE, 0.0f, 0.0f, 1u), VP_ACK_REFUSED_RANGE);
    assert_int_equal(target(VP_TGT_ELLIPSE, 1.0f, 0.0f, 1u), VP_ACK_REFUSED_RANGE);
    assert_int_equal(fx.fw.mode, VP_MODE_PHASE);
    /* Mode SHAPE with a GammaRef: means nothing, refused */
    assert_int_equal(cmd(VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_SHAPE, 10.0f),
                     VP_ACK_REFUSED_RANGE);
    /* a kind beyond the table: SDO abort */
    unsigned n = fx.n_sdo;
    fx_sdo(&fx, VP_SDO_CCS_DOWNLOAD, VP_FW_OD_SHAPE_KIND, 0, 5u);
    fx_tick(&fx);
    assert_int_equal(fx.n_sdo, n + 1u);
    assert_int_equal(fx.sdo.cs, VP_SDO_ABORT);
    /* in the shape mode gamma belongs to the loop: SDO gamma_ref_deg and a bare GammaRef refused */
    assert_int_equal(target(VP_TGT_CIRCLE, 0.0f, 0.0f, 1u), VP_ACK_APPLIED);
    fx_sdo(&fx, VP_SDO_CCS_DOWNLOAD, 0x2007, 0, vp_f2u(10.0f));
    fx_tick(&fx);
    assert_int_equal(fx.sdo.cs, VP_SDO_ABORT);
    assert_int_equal(fx.sdo.data, VP_SDO_ABORT_STATE);
    assert_int_equal(cmd(VP_CMD_F_GAMMA, VP_MODE_PHASE, 10.0f), VP_ACK_AMBIGUOUS);
    /* back to the phase mode */
    assert_int_equal(cmd(VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_PHASE, -90.0f), VP_ACK_APPLIED);
    assert_int_equal(fx.fw.mode, VP_MODE_PHASE);
}

/* a mismatched plant: the loop settles at the best reachable orbit of the true model */
static void mismatched(const char *name, const vp_params_t *pp, unsigned kind, unsigned sense)
{
    vp_syn_lin_t m;
    assert_int_equal(vp_syn_linearise(pp, 0.0, &m), 0);
    vp_syn_tol_t tol;
    vp_syn_tol_default(&tol);
    vp_syn_target_t st = {kind == VP_TGT_LINE ? VP_SYN_LINE : VP_SYN_CIRCLE,
                          kind == VP_TGT_LINE ? 90.0 * VP_PI / 180.0 : 0.0, 0.0,
                          sense == 1u ? 1 : 0};
    vp_syn_result_t best;
    vp_syn_best(&m, &st, &tol, &best);
    /* the nominal open-loop gamma (the default compact model) on the true plant */
    vp_params_t nom;
    fx_default_plant(&nom);
    vp_syn_lin_t mn;
    assert_int_equal(vp_syn_linearise(&nom, 0.0, &mn), 0);
    vp_syn_result_t rn;
    vp_syn_best(&mn, &st, &tol, &rn);
    vp_syn_orbit_t on;
    vp_syn_orbit_at(&m, rn.orbit.gamma, &on);
    start_locked(pp, 0.0);
    assert_int_equal(target(kind, 0.0f, 90.0f, sense), VP_ACK_APPLIED);
    double ts = until_settled(40.0);
    fx_run(&fx, 1.0);
    fx_shape_t t;
    truth(&t);
    double g = fx.fw.p.gamma_ref_deg;
    double gb = best.orbit.gamma * 180.0 / VP_PI;
    printf("%s: settled %.2f s; loop gamma %.3f ratio %.4f orient %.2f | best (true model) gamma "
           "%.3f ratio %.4f orient %.2f | nominal open loop gamma %.2f ratio %.4f orient %.2f\n",
           name, ts, g, t.ratio, t.orient_deg, gb, best.orbit.ratio,
           best.orbit.orient * 180.0 / VP_PI, rn.orbit.gamma * 180.0 / VP_PI, on.ratio,
           on.orient * 180.0 / VP_PI);
    const vp_fw_shape_loop_t *sl = &fx.fw.shape;
    printf("  model A x %.1f%+.1fj y %.1f%+.1fj B x %.1f%+.1fj y %.1f%+.1fj | true A x %.1f%+.1fj "
           "y %.1f%+.1fj B x %.1f%+.1fj y %.1f%+.1fj | updates %u\n",
           sl->a_re[0], sl->a_im[0], sl->a_re[1], sl->a_im[1], sl->b_re[0], sl->b_im[0],
           sl->b_re[1], sl->b_im[1], m.ax_re * 1e6, m.ax_im * 1e6, m.ay_re * 1e6, m.ay_im * 1e6,
           m.bx_re * 1e6, m.bx_im * 1e6, m.by_re * 1e6, m.by_im * 1e6, sl->updates);
    assert_true(ts > 0.0);
    assert_true(fabs(vp_wrap180(g - gb)) <= 0.5);
    assert_true(fabs(t.ratio - best.orbit.ratio) <= 0.01);
}

/* k2 = 0.85 k3 with m1 + 20 % (the issue's), the milder k2 = 0.95 k3 with m1 + 20 %, k2 + 20 % */
static void test_mismatched_k2_m1(void **s)
{
    (void)s;
    vp_params_t p;
    fx_default_plant(&p);
    p.k[VP_CH2] = 0.85 * p.k[VP_CH3];
    p.m1 *= 1.2;
    mismatched("k2 0.85 k3, m1 +20 %, circle", &p, VP_TGT_CIRCLE, 1u);
    mismatched("k2 0.85 k3, m1 +20 %, vertical line", &p, VP_TGT_LINE, 0u);
    fx_default_plant(&p);
    p.k[VP_CH2] = 0.95 * p.k[VP_CH3];
    p.m1 *= 1.2;
    mismatched("k2 0.95 k3, m1 +20 %, circle", &p, VP_TGT_CIRCLE, 1u);
    mismatched("k2 0.95 k3, m1 +20 %, vertical line", &p, VP_TGT_LINE, 0u);
    fx_default_plant(&p);
    p.k[VP_CH2] *= 1.2;
    mismatched("k2 +20 %, circle", &p, VP_TGT_CIRCLE, 1u);
    mismatched("k2 +20 %, vertical line", &p, VP_TGT_LINE, 0u);
}

static void test_mismatched_others(void **s)
{
    (void)s;
    vp_params_t p;
    fx_default_plant(&p);
    p.m2[VP_CH3] *= 1.10; /* m3 +10 % */
    mismatched("m3 +10 %, circle", &p, VP_TGT_CIRCLE, 1u);
    mismatched("m3 +10 %, vertical line", &p, VP_TGT_LINE, 0u);
    fx_default_plant(&p);
    p.c[VP_CH2] *= 1.5; /* c2 +50 %, kx -20 % */
    p.kx *= 0.8;
    mismatched("c2 +50 %, kx -20 %, circle", &p, VP_TGT_CIRCLE, 1u);
    mismatched("c2 +50 %, kx -20 %, vertical line", &p, VP_TGT_LINE, 0u);
}

/* the Fig. 2 curves that need another geometry: the firmware gets that machine's compact model
 * (vp-orbit --fw: ffm_*) and reaches the inclined line and the inclined ellipse */
static void inclined(const char *preset, unsigned kind, float ratio, float angle)
{
    vp_params_t p;
    fx_default_plant(&p);
    size_t np = 0;
    const vp_preset_t *ps = vp_params_presets(&np);
    size_t k = 0;
    while (k < np && strcmp(ps[k].name, preset) != 0) {
        k++;
    }
    assert_true(k < np);
    vp_params_apply_preset(&p, &ps[k]);
    vp_syn_lin_t m;
    assert_int_equal(vp_syn_linearise(&p, 0.0, &m), 0);
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    fp.ffm_ax_re = (float)(m.ax_re * 1e6);
    fp.ffm_ax_im = (float)(m.ax_im * 1e6);
    fp.ffm_ay_re = (float)(m.ay_re * 1e6);
    fp.ffm_ay_im = (float)(m.ay_im * 1e6);
    fp.ffm_bx_re = (float)(m.bx_re * 1e6);
    fp.ffm_bx_im = (float)(m.bx_im * 1e6);
    fp.ffm_by_re = (float)(m.by_re * 1e6);
    fp.ffm_by_im = (float)(m.by_im * 1e6);
    assert_int_equal(fx_init(&fx, &p, &fp), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2478f, (float)ps[k].gamma_deg);
    for (int i = 0; i < 15000 && fx.fw.state != VP_ST_LOCKED; i++) {
        fx_tick(&fx);
    }
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
    assert_int_equal(target(kind, ratio, angle, kind == VP_TGT_LINE ? 0u : 1u), VP_ACK_APPLIED);
    double ts = until_settled(30.0);
    fx_shape_t t;
    truth(&t);
    printf("%s: settled in %.2f s, gamma %.3f deg, true ratio %.5f orient %.3f (reached %d)\n",
           preset, ts, fx.fw.p.gamma_ref_deg, t.ratio, t.orient_deg, fx.fw.orbit_reached);
    assert_true(ts > 0.0 && ts < 3.0);
    assert_true(fx.fw.orbit_reached);
    if (kind == VP_TGT_LINE) {
        assert_true(t.ratio <= 0.02);
    } else {
        assert_true(fabs(t.ratio / ratio - 1.0) <= 0.02);
    }
    assert_true(angle_err(t.orient_deg, angle) <= 1.0);
}

static void test_inclined(void **s)
{
    (void)s;
    inclined("inclined-line", VP_TGT_LINE, 0.0f, -63.435f);
    inclined("inclined-ellipse", VP_TGT_ELLIPSE, 0.26795f, -65.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_refusals),         cmocka_unit_test(test_fig2_targets),
        cmocka_unit_test(test_inclined),         cmocka_unit_test(test_mismatched_others),
        cmocka_unit_test(test_mismatched_k2_m1),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
