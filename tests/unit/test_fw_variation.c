/* closed loop in process on plants that are not the nominal one (issue 10): the hard cell
 * (k2 = 0.85 k3 with m1 + 20 %), plant events while LOCKED, a slowly varying material load,
 * drives too weak for the load. Same fixture as test_fw_closedloop.c (tests/fixture: the real
 * plant node and the controller core over encoded frames); errors from the plant's true crank
 * angles. Label "closedloop". */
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

typedef struct {
    double n, s2, peak;
} stat_t;

static void stat_add(stat_t *s, double e)
{
    s->n += 1.0;
    s->s2 += e * e;
    s->peak = fmax(s->peak, fabs(e));
}

static double stat_rms(const stat_t *s)
{
    return s->n > 0.0 ? sqrt(s->s2 / s->n) : NAN;
}

/* START to 15 Hz, gamma 0 from rest; the time to LOCKED (-1: not within max_s) */
/* the loop on plant pp (NULL: nominal) with controller parameters fp (NULL: defaults), started
 * to 15 Hz, gamma 0: seconds to LOCKED, -1 when not within max_s */
static double start_fw(const vp_params_t *pp, const vp_fw_params_t *fp, double max_s)
{
    assert_int_equal(fx_init(&fx, pp, fp), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    double t0 = fx_time(&fx);
    while (fx_time(&fx) - t0 < max_s) {
        fx_tick(&fx);
        if (fx.fw.state == VP_ST_LOCKED) {
            return fx_time(&fx) - t0;
        }
    }
    return -1.0;
}

static double start(const vp_params_t *pp, double max_s)
{
    return start_fw(pp, NULL, max_s);
}

/* ticks until plant time t_end, every tick LOCKED; the true gamma error into st */
static void hold_until(double t_end, stat_t *st)
{
    while (fx_time(&fx) < t_end) {
        fx_tick(&fx);
        assert_int_equal(fx.fw.state, VP_ST_LOCKED);
        stat_add(st, fx_gamma_true_err_deg(&fx, 0.0));
    }
}

/* The hard cell: k2 = 0.85 k3 (crank 2 needs 67.8 N m peak with ideal drives, past the
 * 58 N m command limit) with m1 + 20 %. Before gamma priority it never locked (SPINUP 20 s,
 * then LOCK_LOST). Now: LOCKED within 3 s, RMS <= 0.05, peak <= 0.15 deg from the lock instant
 * on, the master giving up speed torque so that gamma holds. */
static void test_hard_cell(void **s)
{
    (void)s;
    vp_params_t pp;
    fx_default_plant(&pp);
    pp.k[VP_CH2] = 0.85 * pp.k[VP_CH3];
    pp.m1 *= 1.2;
    double t = start(&pp, 3.0);
    stat_t st = {0};
    bool shared = false;
    double t_end = fx_time(&fx) + 4.0;
    while (fx_time(&fx) < t_end) {
        fx_tick(&fx);
        assert_int_equal(fx.fw.state, VP_ST_LOCKED);
        stat_add(&st, fx_gamma_true_err_deg(&fx, 0.0));
        shared = shared || (fx.status.flags & VP_STATUS_F_SHARED);
    }
    printf("k2 = 0.85 k3, m1 + 20 %%: LOCKED after %.3f s; over 4 s from the lock: RMS %.4f, "
           "peak %.4f deg; the master shared %.2f s\n",
           t, stat_rms(&st), st.peak, (double)fx.fw.share_ticks * 1e-3);
    assert_true(t > 0.0 && t <= 3.0);
    assert_true(stat_rms(&st) <= 0.05);
    assert_true(st.peak <= 0.15);
    assert_true(shared); /* STATUS F_Shared: the torque was shared */
    assert_int_equal(fx.fw.faults, 0);
}

static void add_event(vp_params_t *pp, double t, const char *key, double value)
{
    assert_int_equal(fx_add_event(pp, t, key, value), 0);
}

/* Plant events while LOCKED on the default plant: m1 + 20 % at t = 10 s, k2 - 15 % at
 * t = 15 s (plant time), which ends on the hard cell. The k2 step moves crank 2's branch (m2 on
 * k2) to 92 rad/s, next to the 94 rad/s drive speed: the load changes within 0.1 s, before the
 * adaptation can follow, and the normal phase loop passes 1 and 2 times the crank frequency
 * almost unattenuated. The event is caught (fw_stiff.c: the triple pole x2.5 until the
 * adaptation has learnt the new load). Measured: m1 step peak 0.093 deg, k2 step 0.130 deg;
 * without the stiff loop (stiff_factor 1) 0.137 and 0.67 deg. */
static void plant_events_j(const vp_fw_params_t *fp, double jf, stat_t st[4])
{
    vp_params_t pp;
    fx_default_plant(&pp);
    pp.J *= jf;
    add_event(&pp, 10.0, "m1", pp.m1 * 1.2);
    add_event(&pp, 15.0, "k2", pp.k[VP_CH2] * 0.85);
    assert_true(start_fw(&pp, fp, 3.0) >= 0.0);
    memset(st, 0, 4 * sizeof st[0]);
    hold_until(10.0, &st[0]);
    hold_until(15.0, &st[1]);
    hold_until(16.5, &st[2]);
    hold_until(18.0, &st[3]);
    assert_true(fabs(pp.m1 - fx.pn.plant.p.m1) > 1.0); /* the events were applied */
    assert_int_equal(fx.fw.faults, 0);
}

static void plant_events(const vp_fw_params_t *fp, stat_t st[4])
{
    plant_events_j(fp, 1.0, st);
}

static void test_plant_events(void **s)
{
    (void)s;
    stat_t st[4];
    plant_events(NULL, st);
    printf("plant events while LOCKED: before (lock..10 s) peak %.4f deg; m1 + 20 %% at 10 s: "
           "peak %.4f deg; k2 - 15 %% at 15 s: peak %.4f deg, then 16.5..18 s RMS %.4f peak "
           "%.4f deg; events caught: %u\n",
           st[0].peak, st[1].peak, st[2].peak, stat_rms(&st[3]), st[3].peak,
           (unsigned)fx.fw.stiff_events);
    assert_true(st[1].peak <= 0.15);
    assert_true(st[2].peak <= 0.15);
    assert_true(stat_rms(&st[3]) <= 0.05);
    assert_true(st[3].peak <= 0.15);
    assert_true(fx.fw.stiff_events >= 2u);
    assert_false(fx.fw.stiff_off);
    /* the normal loop alone does not hold the k2 step (the reason for the stiff one) */
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    fp.stiff_factor = 1.0f;
    plant_events(&fp, st);
    printf("the same with stiff_factor 1: m1 step peak %.4f deg, k2 step peak %.4f deg\n",
           st[1].peak, st[2].peak);
    assert_true(st[2].peak > 0.3);
    assert_int_equal(fx.fw.stiff_events, 0);
}

/* The same events on drives 25 % lighter than the model. Without the lead (stiff_lead 0) the
 * stiff loop rings there (~125 Hz, its crossover near 1 / lag where the lag takes ~28 deg): the
 * ring is caught by its crossings (stiff_ring_us), the phasors it learnt are given back
 * (stiff_rollback) and the next episode, at once while the event is still on, is 0.8 x as
 * stiff (stiff_backoff); switched off at the doubling instead (the earlier design) the k2 step
 * peaks above 0.3 deg. With the lead (stiff_lead 1, the model's lag cancelled in the slave's
 * feedback) it does not ring: measured m1 step 0.100 deg, k2 step 0.152 deg, against
 * 0.146 / 0.201 with the ring handling alone. */
static void test_plant_events_light_drive(void **s)
{
    (void)s;
    stat_t st[4];
    plant_events_j(NULL, 0.75, st);
    printf("events on J 0.75 drives: m1 step peak %.4f deg, k2 step peak %.4f deg; episodes %u, "
           "factor now %.2f%s\n",
           st[1].peak, st[2].peak, (unsigned)fx.fw.stiff_events, (double)fx.fw.stiff_fmax,
           fx.fw.stiff_off ? " (off)" : "");
    assert_true(st[1].peak <= 0.15);
    assert_true(st[2].peak <= 0.16);
    assert_int_equal(fx.fw.stiff_rings, 0); /* no ring */
    assert_true(fx.fw.stiff_fmax >= fx.fw.p.stiff_factor);
    assert_false(fx.fw.stiff_off);
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    fp.stiff_lead = 0.0f;
    fp.stiff_refill = 0u; /* the back-off kept to the end, so that it shows */
    plant_events_j(&fp, 0.75, st);
    float fmax = fx.fw.stiff_fmax;
    assert_true(fx.fw.stiff_rings >= 1u);
    printf("the same without the lead: m1 step peak %.4f deg, k2 step peak %.4f deg; episodes "
           "%u, factor now %.2f%s\n",
           st[1].peak, st[2].peak, (unsigned)fx.fw.stiff_events, (double)fmax,
           fx.fw.stiff_off ? " (off)" : "");
    assert_true(fmax < fx.fw.p.stiff_factor - 0.1f); /* a ring was caught and backed off */
    assert_false(fx.fw.stiff_off);
    fp.stiff_ring_us = 0u;
    fp.stiff_rollback = 0u;
    fp.stiff_backoff = 0.0f;
    plant_events_j(&fp, 0.75, st);
    printf("the same, switched off at the doubling: m1 step peak %.4f deg, k2 step peak %.4f "
           "deg\n",
           st[1].peak, st[2].peak);
    assert_true(fx.fw.stiff_off);
    assert_true(st[2].peak > 0.3);
}

/* Caught early (the default plant's ENCF: stiff_trig_deg 0.03 deg; on whole counts
 * stiff_trig_enc_deg 0.08 deg, 4 counts; against the hold level stiff_on_deg 0.1 deg): the k2
 * step's 2nd harmonic builds up within one period, and with the trigger at the hold level its first
 * peak came at the trigger. On J 0.75 drives without the lead (a ring in the m1 episode, backed
 * off) stiff_refill gives the k2 step the whole factor again (on that drive it rings again there:
 * k2 step 0.31 deg against 0.17 with the back-off kept; over the nine drives of bench_variation
 * --events without the lead the worst k2 peak 0.41 deg against 0.77, with it 0.151 against 0.201).
 */
static void test_plant_events_early(void **s)
{
    (void)s;
    stat_t st[4];
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    plant_events_j(&fp, 0.75, st);
    double now[2] = {st[1].peak, st[2].peak};
    fp.stiff_trig_deg = 0.0f;
    plant_events_j(&fp, 0.75, st);
    printf("J 0.75 drives, caught at stiff_trig_deg: m1 step peak %.4f deg, k2 step %.4f deg; at "
           "stiff_on_deg: %.4f, %.4f deg\n",
           now[0], now[1], st[1].peak, st[2].peak);
    assert_true(now[0] < st[1].peak - 0.005);
    assert_true(now[1] < st[2].peak - 0.005);
    vp_fw_params_default(&fp);
    fp.stiff_lead = 0.0f;
    plant_events_j(&fp, 0.75, st);
    printf("without the lead, refilled: m1 step peak %.4f deg, k2 step peak %.4f deg; episodes "
           "%u, rings %u, factor now %.2f\n",
           st[1].peak, st[2].peak, (unsigned)fx.fw.stiff_events, (unsigned)fx.fw.stiff_rings,
           (double)fx.fw.stiff_fmax);
    assert_true(fx.fw.stiff_rings >= 1u);
    assert_true(fx.fw.stiff_fmax >= fx.fw.p.stiff_factor); /* the back-off undone */
}

/* The stiff loop's AFC compensation is rebuilt like the channels' (afc_comp_spread, M4 budget):
 * never in one tick. Over the two plant events, every change of it is the install of a spread
 * rebuild (the job had been under way for VP_FW_NH ticks), and each episode starts on the one
 * prepared for stiff_factor at the present speed. */
static void test_stiff_comp_spread(void **s)
{
    (void)s;
    vp_params_t pp;
    fx_default_plant(&pp);
    add_event(&pp, 10.0, "m1", pp.m1 * 1.2);
    add_event(&pp, 15.0, "k2", pp.k[VP_CH2] * 0.85);
    assert_int_equal(fx_init(&fx, &pp, NULL), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    float g_prev = fx.fw.stiff_g_re[0], f_prev = fx.fw.stiff;
    unsigned job_ticks = 0u, installs = 0u, starts_ready = 0u, starts = 0u;
    while (fx_time(&fx) < 18.0) {
        fx_tick(&fx);
        if (fx.fw.stiff > 1.0f && !(f_prev > 1.0f)) {
            starts++;
            starts_ready +=
                fx.fw.stiff_g_omega > 0.0f && fabsf(fx.fw.stiff_g_f - fx.fw.p.stiff_factor) < 1e-6f;
        }
        f_prev = fx.fw.stiff;
        if (fx.fw.stiff_g_re[0] != g_prev) { /* installed this tick: the job just ended */
            assert_int_equal(fx.fw.comp.busy, 0);
            assert_int_equal(job_ticks, VP_FW_NH);
            installs++;
        }
        g_prev = fx.fw.stiff_g_re[0];
        bool stiff_job = fx.fw.comp.busy && fx.fw.comp.ch == VP_FW_COMP_STIFF;
        job_ticks = stiff_job ? job_ticks + 1u : 0u;
    }
    printf("stiff compensation: %u spread rebuilds installed, %u of %u episodes started on the "
           "prepared one\n",
           installs, starts_ready, starts);
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
    assert_true(starts >= 2u && starts_ready == starts);
    assert_true(installs >= 3u);
}

/* The nominal plant in the steady state, skip .. skip + 12 s after the lock, in 3-s windows,
 * with the quiet adaptation's gain factor quiet (afc_quiet) and the quiet loop's soft_factor */
/* interp: enc_interp (0: the counts alone, the count noise these features are for) */
static void quiet_run(float quiet, float soft, uint32_t interp, double skip, stat_t *st,
                      double *win_peak)
{
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    fp.afc_quiet = quiet;
    fp.soft_factor = soft;
    fp.enc_interp = interp;
    assert_true(start_fw(NULL, &fp, 3.0) >= 0.0);
    fx_run(&fx, skip);
    memset(st, 0, sizeof *st);
    *win_peak = 0.0;
    for (int w = 0; w < 4; w++) {
        stat_t sw = {0};
        hold_until(fx_time(&fx) + 3.0, &sw);
        *win_peak = fmax(*win_peak, sw.peak);
        st->n += sw.n;
        st->s2 += sw.s2;
        st->peak = fmax(st->peak, sw.peak);
    }
}

/* The quiet adaptation (afc_quiet), 3..15 s after the lock, the quiet loop off, without the place
 * within ages (enc_interp 0: the counts alone): at the encoder's count noise the adaptation mostly
 * learns that noise, and the feedforward's random walk is what the loop answers. Measured: RMS
 * 0.00226 deg (3-s window peaks <= 0.0084) against 0.00252
 * (<= 0.0088) with afc_quiet 1. */
static void test_quiet_adaptation(void **s)
{
    (void)s;
    stat_t q, o;
    double qp, op;
    quiet_run(1.0f, 1.0f, 0u, 3.0, &o, &op);
    vp_fw_params_t d;
    vp_fw_params_default(&d);
    quiet_run(d.afc_quiet, 1.0f, 0u, 3.0, &q, &qp);
    printf("nominal, 3..15 s after the lock: quiet adaptation RMS %.5f deg, 3-s window peaks <= "
           "%.5f; afc_quiet 1: RMS %.5f, <= %.5f deg\n",
           stat_rms(&q), qp, stat_rms(&o), op);
    assert_true(stat_rms(&q) < 0.95 * stat_rms(&o));
    assert_true(qp < op);
    assert_true(stat_rms(&q) <= 0.0024);
}

/* The quiet loop (soft_factor, fw_stiff.c) on the nominal plant, 2..14 s after the lock (the
 * window hil.variation measures over vcan is 2..5 s), without the place within the count
 * (enc_interp 0): a count of the measured gamma that comes and goes in a tick kicks the slave
 * through the rate term, and the softer loop passes less of it. Measured: RMS 0.00208 deg, 3-s
 * window peaks <= 0.0069, against 0.00230 / 0.0084 with soft_factor 1; over 4 START instants x 8
 * windows (bench) <= 0.0076 against 7 of 32 windows above 0.008. */
static void test_soft_loop(void **s)
{
    (void)s;
    vp_fw_params_t d;
    vp_fw_params_default(&d);
    stat_t q, o;
    double qp, op;
    quiet_run(d.afc_quiet, 1.0f, 0u, 2.0, &o, &op);
    quiet_run(d.afc_quiet, d.soft_factor, 0u, 2.0, &q, &qp);
    float soft = fx.fw.soft;
    printf("nominal, 2..14 s after the lock: quiet loop RMS %.5f deg, 3-s window peaks <= %.5f "
           "(factor %.3f); soft_factor 1: RMS %.5f, <= %.5f deg\n",
           stat_rms(&q), qp, (double)soft, stat_rms(&o), op);
    assert_true(fabsf(soft - d.soft_factor) < 0.01f);
    assert_true(stat_rms(&q) < stat_rms(&o));
    assert_true(qp < op);
    assert_true(qp <= 0.0078);
    /* with the place within the count (ENCF, the default) the count noise is gone: the loop is 10x
     * quieter, soft or not (measured RMS 0.00018 deg, peaks <= 0.0012) */
    stat_t e;
    double ep;
    quiet_run(d.afc_quiet, d.soft_factor, 1u, 2.0, &e, &ep);
    printf("with ENCF (1/16 count): RMS %.5f deg, 3-s window peaks <= %.5f\n", stat_rms(&e), ep);
    assert_true(stat_rms(&e) < 0.25 * stat_rms(&q));
    assert_true(ep <= 0.003);
}

/* A slowly varying material load: m1 50 -> 60 -> 40 -> 50 kg (+-20 %) over 10 s, while LOCKED;
 * the adaptation follows it */
static void test_material_load(void **s)
{
    (void)s;
    assert_true(start(NULL, 3.0) > 0.0);
    fx_run(&fx, 1.0);
    stat_t st = {0};
    const double m10 = fx.pn.plant.p.m1, t0 = fx_time(&fx);
    const int id = fx_param_id("m1");
    assert_true(id >= 0);
    for (long k = 0; k < 10000; k++) {
        if (k % 10 == 0) {
            vp_pvalue_t v = {.d = m10 * (1.0 + 0.2 * sin(6.283185307 * (double)k / 1e4))};
            assert_int_equal(vp_plant_set_value(&fx.pn.plant, id, v, NULL), 0);
        }
        fx_tick(&fx);
        assert_int_equal(fx.fw.state, VP_ST_LOCKED);
        stat_add(&st, fx_gamma_true_err_deg(&fx, 0.0));
    }
    printf("m1 +-20 %% over %.0f s while LOCKED: RMS %.4f, peak %.4f deg\n", fx_time(&fx) - t0,
           stat_rms(&st), st.peak);
    assert_true(stat_rms(&st) <= 0.05);
    assert_true(st.peak <= 0.15);
}

/* Drives that differ from the controller's model (issue 10, ask 2): inertia and current-loop
 * lag 25 % off the assumed J 0.05 kg m^2 and 1 ms, each corner on the hard cell (k2 0.85 k3,
 * m1 + 20 %): LOCKED within 3 s and in spec over 3 s from the lock. Measured
 * (fw.variation): lock 1.99..2.14 s, RMS 0.0084..0.0145 deg, peak 0.047..0.066 deg. */
static void test_drive_mismatch(void **s)
{
    (void)s;
    static const double jf[] = {0.75, 0.75, 1.25, 1.25},
                        lag[] = {0.75e-3, 1.25e-3, 0.75e-3, 1.25e-3};
    for (int i = 0; i < 4; i++) {
        vp_params_t pp;
        fx_default_plant(&pp);
        pp.k[VP_CH2] = 0.85 * pp.k[VP_CH3];
        pp.m1 *= 1.2;
        pp.J *= jf[i];
        pp.lag = lag[i];
        double t = start(&pp, 3.0);
        assert_true(t > 0.0 && t <= 3.0);
        stat_t st = {0};
        hold_until(fx_time(&fx) + 3.0, &st);
        printf("hard cell, drive J %.2fx, lag %.2f ms (model 1x, 1 ms): LOCKED after %.3f s; "
               "3 s from the lock: RMS %.4f, peak %.4f deg\n",
               jf[i], lag[i] * 1e3, t, stat_rms(&st), st.peak);
        assert_true(stat_rms(&st) <= 0.05);
        assert_true(st.peak <= 0.15);
        assert_int_equal(fx.fw.faults, 0);
    }
}

/* Drives too weak for the load (0.7 x the nominal peak load: no split carries it): the named
 * diagnostic within seconds, drives off, instead of SPINUP at the limits for 20 s */
static void test_weak_drives(void **s)
{
    (void)s;
    vp_params_t pp;
    fx_default_plant(&pp);
    pp.tau_max = 0.7 * 48.2;
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    fp.tau_max = (float)(pp.tau_max * 58.0 / 60.0);
    assert_int_equal(fx_init(&fx, &pp, &fp), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    double t0 = fx_time(&fx);
    bool lack = false;
    while (fx.fw.state != VP_ST_FAULT && fx_time(&fx) - t0 < 6.0) {
        fx_tick(&fx);
        lack = lack || (fx.status.flags & VP_STATUS_F_LACK);
    }
    fx_run(&fx, 0.05);
    vp_tlim_info_t ti;
    vp_tlim_info_unpack(fx.emcy.info, &ti);
    printf("drives at %.1f N m: %s %s after %.2f s; EMCY: drive %u lacked %.1f N m for %.2f s\n",
           pp.tau_max, vp_state_str(fx.fw.state), vp_fault_str(fx.fw.fault), fx_time(&fx) - t0,
           (unsigned)ti.drive, (double)ti.lack_nm, (double)ti.duration_s);
    assert_true(lack);
    assert_int_equal(fx.fw.fault, VP_FLT_TORQUE_LIMIT);
    assert_true(fx_time(&fx) - t0 < 4.0);
    assert_int_equal(fx.emcy.vp_fault, VP_FLT_TORQUE_LIMIT);
    assert_true(ti.drive == 2 || ti.drive == 3);
    assert_true(ti.lack_nm > 5.0f && ti.duration_s >= 0.99f);
    assert_int_equal(fx.torque.flags, 0);
    assert_int_equal(fx.torque.cnm[0], 0);
    assert_int_equal(fx.torque.cnm[1], 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hard_cell),
        cmocka_unit_test(test_plant_events),
        cmocka_unit_test(test_plant_events_light_drive),
        cmocka_unit_test(test_plant_events_early),
        cmocka_unit_test(test_stiff_comp_spread),
        cmocka_unit_test(test_quiet_adaptation),
        cmocka_unit_test(test_soft_loop),
        cmocka_unit_test(test_material_load),
        cmocka_unit_test(test_drive_mismatch),
        cmocka_unit_test(test_weak_drives),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
