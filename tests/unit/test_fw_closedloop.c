/* closed loop in process: the real plant node (vp_pnode + vp_model, torque drives, default
 * parameters) and the firmware core through encoded frames (tests/fixture). Errors are
 * measured on the plant's true crank angles. Label "closedloop". */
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

/* runs until LOCKED, returns the time taken or -1 */
static double until_locked(double max_s)
{
    double t0 = fx_time(&fx);
    while (fx_time(&fx) - t0 < max_s) {
        fx_tick(&fx);
        if (fx.fw.state == VP_ST_LOCKED) {
            return fx_time(&fx) - t0;
        }
        if (fx.fw.state == VP_ST_FAULT) {
            return -1.0;
        }
    }
    return -1.0;
}

/* max |true gamma error| over `s` seconds */
static double hold(double ref, double s)
{
    double pk = 0.0;
    long n = lround(s * 1000.0);
    for (long i = 0; i < n; i++) {
        fx_tick(&fx);
        double e = fabs(fx_gamma_true_err_deg(&fx, ref));
        if (e > pk) {
            pk = e;
        }
        assert_int_equal(fx.fw.state, VP_ST_LOCKED);
    }
    return pk;
}

/* time until the true error enters +-band and stays for `stay` s, or -1 */
static double reach(double ref, double band, double max_s, double stay)
{
    double t0 = fx_time(&fx), t_in = -1.0;
    while (fx_time(&fx) - t0 < max_s) {
        fx_tick(&fx);
        double e = fabs(fx_gamma_true_err_deg(&fx, ref));
        if (e <= band) {
            if (t_in < 0.0) {
                t_in = fx_time(&fx);
            }
            if (fx_time(&fx) - t_in >= stay) {
                return t_in - t0;
            }
        } else {
            t_in = -1.0;
        }
    }
    return -1.0;
}

static void start_and_lock(void)
{
    assert_int_equal(fx_init(&fx, NULL, NULL), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    double t = until_locked(3.0);
    printf("spin-up from rest (plant gamma -90 deg) to LOCKED at 15 Hz, gamma 0: %.3f s\n", t);
    assert_true(t > 0.0 && t <= 3.0);
    assert_true(fabs(fx.omega_true[1] - 94.2477796) < 1.0);
}

static void test_spinup_and_lock(void **s)
{
    (void)s;
    start_and_lock();
    fx_run(&fx, 1.0);
    double pk = hold(0.0, 2.0);
    printf("held gamma 0: peak true error %.4f deg\n", pk);
    assert_true(pk < 0.15);
    /* STATUS on the wire says the same */
    assert_int_equal(fx.status.state, VP_ST_LOCKED);
    assert_true(fx.status.flags & VP_STATUS_F_ENABLED);
    assert_true(fx.status.gamma_cdeg >= -5 && fx.status.gamma_cdeg <= 5);
    /* orbit estimate from the accelerometer: gamma 0 with the symmetric guides is the
     * near-circular orbit of the paper's Fig. 2(b), |Delta| ~ 90 deg */
    assert_true(fx.orbit.flags & VP_ORBIT_F_VALID);
    assert_true(fx.orbit.x_um > 1000 && fx.orbit.y_um > 1000);
    assert_true(fabs(fabs(fx.orbit.delta_cdeg / 100.0) - 90.0) < 10.0);
}

static void test_gamma_steps(void **s)
{
    (void)s;
    start_and_lock();
    fx_run(&fx, 0.5);
    const float steps[3] = {-90.0f, 90.0f, 0.0f};
    for (int i = 0; i < 3; i++) {
        fx_cmd(&fx, VP_CMD_SET, VP_CMD_F_GAMMA, 0.0f, steps[i]);
        double t = reach(steps[i], 0.5, 1.5, 0.2);
        fx_run(&fx, 0.5);
        double pk = hold(steps[i], 1.0);
        printf("gamma -> %+.0f deg: within 0.5 deg after %.3f s, then held, peak %.4f deg\n",
               (double)steps[i], t, pk);
        assert_true(t > 0.0 && t < 0.6);
        assert_true(pk < 0.15);
    }
}

/* Lost frames on the wire (every 11th SYNC, every 7th ENC) while locked: the time master's next
 * SYNC is accepted and the loss counted, the PLL bridges the missing samples (before, two ticks
 * of motion in one sample read as double speed and tripped OVERSPEED); the lock holds. */
static void test_lost_frames_hold_lock(void **s)
{
    (void)s;
    start_and_lock();
    fx_run(&fx, 0.5);
    fx.lose_sync_every = 11;
    fx.lose_enc_every = 7;
    double pk = hold(0.0, 2.0);
    printf("every 11th SYNC and 7th ENC lost for 2 s: peak true error %.4f deg, sync_lost %u, "
           "enc_lost %u, state %u\n",
           pk, (unsigned)fx.fw.sync_lost, (unsigned)fx.fw.enc_lost, (unsigned)fx.fw.state);
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
    assert_int_equal(fx.fw.faults, 0);
    assert_true(fx.fw.sync_lost >= 150u);
    assert_true(fx.fw.enc_lost >= 400u);
    assert_true(pk < 0.4); /* measured 0.22 deg (lock band 0.5) */
}

/* The encoder input: ENCF (the default plant) past the 20-bit wrap of its whole counts, then the
 * plant's input switched to a plain counter (ENC) and back while LOCKED: the position goes on
 * (no jump, no fault), only the place within the count comes and goes */
static void test_encoder_kinds(void **s)
{
    (void)s;
    start_and_lock();
    while (fx.fw.est[VP_FW_CH3].pos < 1100000) {
        fx_tick(&fx); /* beyond 2^20 counts on the master (the plant's counter starts at 0) */
        assert_int_equal(fx.fw.state, VP_ST_LOCKED);
    }
    double pk_f = hold(0.0, 1.0);
    assert_true(fx.fw.enc_fine_ticks > 0u);
    const int id = fx_param_id("enc.interp");
    assert_true(id >= 0);
    vp_pvalue_t v = {.i = 0};
    assert_int_equal(vp_plant_set_value(&fx.pn.plant, id, v, NULL), 0);
    uint32_t fine = fx.fw.enc_fine_ticks;
    double pk_c = hold(0.0, 1.0);
    assert_int_equal(fx.fw.enc_fine_ticks, fine); /* ENC: whole counts only */
    v.i = 1;
    assert_int_equal(vp_plant_set_value(&fx.pn.plant, id, v, NULL), 0);
    double pk_back = hold(0.0, 1.0);
    printf("encoder kinds while LOCKED at %lld counts: ENCF peak %.4f deg, ENC %.4f, ENCF again "
           "%.4f; kind changes %u, jumps %u\n",
           (long long)fx.fw.est[VP_FW_CH3].pos, pk_f, pk_c, pk_back,
           (unsigned)fx.fw.enc_kind_changes, (unsigned)fx.fw.enc_jumps);
    assert_true(fx.fw.enc_fine_ticks > fine);
    assert_int_equal(fx.fw.enc_kind_changes, 2);
    assert_int_equal(fx.fw.enc_jumps, 0);
    assert_int_equal(fx.fw.faults, 0);
    assert_true(pk_f < 0.01 && pk_c < 0.05 && pk_back < 0.05);
    assert_true(pk_f < pk_c); /* the place within the count is worth having */
}

static void test_sensor_silence_and_recovery(void **s)
{
    (void)s;
    start_and_lock();
    fx_run(&fx, 0.5);
    unsigned emcy0 = fx.n_emcy;
    fx.drop_enc = true;
    fx_run(&fx, 0.02);
    assert_int_equal(fx.fw.state, VP_ST_FAULT);
    assert_int_equal(fx.fw.fault, VP_FLT_SENSOR_TIMEOUT);
    assert_int_equal(fx.n_emcy, emcy0 + 1u);
    assert_int_equal(fx.emcy.vp_fault, VP_FLT_SENSOR_TIMEOUT);
    /* zero torque, drives disabled, as the plant sees it */
    assert_int_equal(fx.torque.cnm[0], 0);
    assert_int_equal(fx.torque.cnm[1], 0);
    assert_int_equal(fx.torque.flags, 0);
    assert_true(fx.pn.tau_cmd[0] == 0.0 && fx.pn.tau_cmd[1] == 0.0);
    fx.drop_enc = false;
    fx_run(&fx, 0.5);
    assert_int_equal(fx.fw.state, VP_ST_FAULT); /* no recovery without a command */
    assert_int_equal(fx.status.fault, VP_FLT_SENSOR_TIMEOUT);
    /* START alone does nothing; RESET then START re-locks (the cranks coast meanwhile) */
    fx_cmd(&fx, VP_CMD_START, 0u, 0.0f, 0.0f);
    fx_run(&fx, 0.01);
    assert_int_equal(fx.fw.state, VP_ST_FAULT);
    fx_cmd(&fx, VP_CMD_RESET, 0u, 0.0f, 0.0f);
    fx_run(&fx, 0.01);
    assert_int_equal(fx.fw.state, VP_ST_IDLE);
    fx_cmd(&fx, VP_CMD_START, 0u, 0.0f, 0.0f);
    double t = until_locked(4.0);
    printf("RESET + START after sensor silence: LOCKED again after %.3f s\n", t);
    assert_true(t > 0.0);
    assert_true(hold(0.0, 0.5) < 0.5);
}

/* the fault and the torque lack as the tool sees them: state, zero torque on the wire, EMCY
 * with the drive named in its info, the diagnostics over the dictionary */
static void expect_torque_limit(uint8_t drive)
{
    assert_int_equal(fx.fw.state, VP_ST_FAULT);
    assert_int_equal(fx.fw.fault, VP_FLT_TORQUE_LIMIT);
    assert_int_equal(fx.torque.flags, 0);
    assert_int_equal(fx.torque.cnm[0], 0);
    assert_int_equal(fx.torque.cnm[1], 0);
    assert_int_equal(fx.emcy.vp_fault, VP_FLT_TORQUE_LIMIT);
    vp_tlim_info_t ti;
    vp_tlim_info_unpack(fx.emcy.info, &ti);
    assert_int_equal(ti.drive, drive);
    float v = 0.0f;
    const vp_fw_obj_info_t *o = NULL;
    for (size_t i = 0; (o = vp_fw_obj_info(i)) != NULL; i++) {
        if (strcmp(o->name, "tlim_drive") == 0) {
            break;
        }
    }
    if (o == NULL) {
        fail_msg("no diagnostic tlim_drive");
        return;
    }
    assert_int_equal(vp_fw_od_read(&fx.fw, o->index, 0u, &v), 0u);
    assert_true(v == (float)drive);
    printf("  EMCY TORQUE_LIMIT: drive %u lacked %.1f N m, episode %.2f s\n", (unsigned)ti.drive,
           (double)ti.lack_nm, (double)ti.duration_s);
}

/* a spin-up that cannot converge ends in a fault with the drives off, not at the torque
 * limit for ever: the slave drive delivers 5 N m only, less than its link load. The controller
 * sees the lack (the master gives up its speed torque, the speed stays below target) and names
 * it: TORQUE_LIMIT, drive 2, tlim_fault_us after the speed ramp. Without that rule the spin-up
 * timeout ends it, and names it the same way. */
static void test_spinup_timeout(void **s)
{
    (void)s;
    assert_int_equal(fx_init(&fx, NULL, NULL), 0);
    fx_run(&fx, 0.05);
    fx.slave_limit_nm = 5.0;
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    double t0 = fx_time(&fx);
    bool lack_flag = false;
    while (fx.fw.state != VP_ST_FAULT && fx_time(&fx) - t0 < 5.0) {
        fx_tick(&fx);
        lack_flag = lack_flag || (fx.status.flags & VP_STATUS_F_LACK);
    }
    printf("spin-up with a 5 N m slave drive: %s %s after %.2f s\n", vp_state_str(fx.fw.state),
           vp_fault_str(fx.fw.fault), fx_time(&fx) - t0);
    assert_true(lack_flag);
    fx_run(&fx, 0.05);
    expect_torque_limit(2);

    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    fp.tlim_fault_us = 0u; /* the spin-up timeout only */
    assert_int_equal(fx_init(&fx, NULL, &fp), 0);
    fx_run(&fx, 0.05);
    fx.slave_limit_nm = 5.0;
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    fx_run(&fx, 19.5);
    assert_int_equal(fx.fw.state, VP_ST_SPINUP);
    fx_run(&fx, 1.0);
    printf("the same, tlim_fault_us 0: state %s, fault %s after 20.5 s\n",
           vp_state_str(fx.fw.state), vp_fault_str(fx.fw.fault));
    expect_torque_limit(2);
    fx.slave_limit_nm = 0.0;
}

static void test_lock_lost_and_stop(void **s)
{
    (void)s;
    start_and_lock();
    fx_run(&fx, 0.3);
    /* the slave drive weakens to 5 N m: it cannot carry its link load. With gamma priority the
     * master gives up speed to hold gamma, the speed falls: TORQUE_LIMIT, drive 2 */
    fx.slave_limit_nm = 5.0;
    fx_run(&fx, 1.5);
    expect_torque_limit(2);
    fx.slave_limit_nm = 0.0;
    /* each drive clipped alone (the earlier design): gamma runs away and the lock is lost.
     * Its wanted torque stays within what both drives give (the weak drive is the plant's, not
     * a command limit), so it is LOCK_LOST; before the interpolating input (ENCF) the rate term's
     * count noise pushed it over for a tick or two and it was named TORQUE_LIMIT */
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    fp.gamma_priority = 0.0f;
    assert_int_equal(fx_init(&fx, NULL, &fp), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    assert_true(until_locked(3.0) > 0.0);
    fx_run(&fx, 0.3);
    fx.slave_limit_nm = 5.0;
    fx_run(&fx, 1.0);
    assert_int_equal(fx.fw.state, VP_ST_FAULT);
    assert_int_equal(fx.fw.fault, VP_FLT_LOCK_LOST);
    assert_int_equal(fx.torque.flags, 0);
    assert_int_equal(fx.torque.cnm[0], 0);
    assert_int_equal(fx.torque.cnm[1], 0);
    fx.slave_limit_nm = 0.0;
    /* a controlled stop from lock: STOPPING ramps down, then IDLE */
    start_and_lock();
    fx_cmd(&fx, VP_CMD_STOP, 0u, 0.0f, 0.0f);
    fx_run(&fx, 0.01);
    assert_int_equal(fx.fw.state, VP_ST_STOPPING);
    fx_run(&fx, 3.0);
    assert_int_equal(fx.fw.state, VP_ST_IDLE);
    assert_true(fabs(fx.omega_true[1]) < 2.5);
}

/* START while the cranks run at very different speeds (a restarted controller on a coasting
 * machine): without the slip guard the wrapped gamma error flips sign at 180 deg and the slave
 * either runs into OVERSPEED or into a slip limit cycle; with it, the lock is reached */
static void test_start_with_slipped_cranks(void **s)
{
    (void)s;
    const double w[][3] = {
        {30.0, 120.0, 0.0}, {0.0, 80.0, -1.5708}, {20.0, 100.0, -1.5708}, {90.0, 10.0, 3.0}};
    for (size_t i = 0; i < sizeof w / sizeof w[0]; i++) {
        start_and_lock();
        vp_fw_params_t p;
        vp_fw_params_default(&p);
        assert_int_equal(vp_fw_init(&fx.fw, &p), 0); /* controller restarted */
        fx_set_crank(&fx, VP_CH2, w[i][0], w[i][2]);
        fx_set_crank(&fx, VP_CH3, w[i][1], 0.0);
        fx_run(&fx, 0.02);
        fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
        double t = until_locked(8.0);
        printf("START at w2 %.0f, w3 %.0f rad/s: LOCKED after %.2f s, %u slip re-seeds\n", w[i][0],
               w[i][1], t, fx.fw.slip_reseeds);
        assert_true(t > 0.0);
        assert_true(fx.fw.slip_reseeds > 0u);
        assert_true(hold(0.0, 0.5) < 0.5);
    }
}

/* ---- orbit mode ------------------------------------------------------------------- */

/* aspect angle zeta = atan2(Y, X) of the plant's TRUE body motion: fundamental of x1, y1 over
 * `revs` whole master revolutions (lock-in at the true master angle, Hann window over the
 * phase span: 66.7 ticks per revolution do not fill whole revolutions) */
static double true_zeta_deg(int revs)
{
    const vp_plant_t *pl = &fx.pn.plant;
    double sx_re = 0, sx_im = 0, sy_re = 0, sy_im = 0;
    int64_t r0 = pl->rev[1];
    while (pl->rev[1] == r0) { /* start at a revolution boundary */
        fx_tick(&fx);
    }
    r0 = pl->rev[1];
    while (pl->rev[1] - r0 < revs) {
        fx_tick(&fx);
        double span = (double)(pl->rev[1] - r0) + pl->phf[1] / (6.283185307179586);
        double w = 1.0 - cos(6.283185307179586 * span / revs);
        double c = w * cos(pl->phf[1]), sn = w * sin(pl->phf[1]);
        sx_re += pl->q[0] * c;
        sx_im -= pl->q[0] * sn;
        sy_re += pl->q[1] * c;
        sy_im -= pl->q[1] * sn;
    }
    return atan2(hypot(sy_re, sy_im), hypot(sx_re, sx_im)) * 57.29577951308232;
}

/* consecutive orbit estimates (blocks of orbit_revs revolutions): their scatter and their
 * mean against the plant's true zeta */
static void orbit_estimates(int n_want, double zt, double *mean, double *sd, double *range)
{
    uint32_t seq = fx.fw.orbit.seq;
    double sum = 0.0, sum2 = 0.0, lo = 90.0, hi = 0.0;
    int n = 0;
    while (n < n_want) {
        fx_tick(&fx);
        if (fx.fw.orbit.seq == seq) {
            continue;
        }
        seq = fx.fw.orbit.seq;
        assert_true(fx.fw.orbit.valid);
        double z = atan2((double)fx.fw.orbit.y_um, (double)fx.fw.orbit.x_um) * 57.29577951308232;
        sum += z;
        sum2 += z * z;
        lo = fmin(lo, z);
        hi = fmax(hi, z);
        n++;
    }
    *mean = sum / n;
    *sd = sqrt(fmax(sum2 / n - *mean * *mean, 0.0));
    *range = hi - lo;
    printf("  %d estimates: zeta mean %.4f sd %.4f range %.4f, true %.4f deg\n", n, *mean, *sd,
           *range, zt);
}

/* the firmware's orbit estimate at a fixed gamma (phase mode, steady state) scatters little and
 * agrees with the plant's true zeta, also when ACC frames are lost. With a flat lock-in window
 * the 33.3 accelerometer samples per revolution gave a 3-block pattern of +-0.17 deg (sd
 * 0.155 deg), and unevenly spaced samples 0.18 deg outliers. */
static void test_orbit_estimate_scatter(void **s)
{
    (void)s;
    assert_int_equal(fx_init(&fx, NULL, NULL), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 30.0f);
    assert_true(until_locked(3.0) > 0.0);
    fx_run(&fx, 6.0); /* support transient gone */
    double zt = true_zeta_deg(8), mean, sd, range;
    printf("gamma 30, every ACC frame:\n");
    orbit_estimates(30, zt, &mean, &sd, &range);
    assert_true(sd < 0.02);
    assert_true(range < 0.08);
    assert_true(fabs(mean - zt) < 0.02);
    printf("gamma 30, every 7th ACC frame lost:\n");
    fx.lose_acc_every = 7;
    orbit_estimates(30, zt, &mean, &sd, &range);
    assert_true(sd < 0.02);
    assert_true(range < 0.08);
    assert_true(fabs(mean - zt) < 0.02);
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
    /* a burst: 15 ms without ACC (0.22 rev, beyond the eighth of a revolution a trapezoid may
     * bridge): the block is started again, the estimates stay right */
    uint32_t seq0 = fx.fw.orbit.seq;
    fx.lose_acc_every = 1;
    fx_run(&fx, 0.015);
    fx.lose_acc_every = 0;
    printf("gamma 30, after 15 ms without ACC:\n");
    orbit_estimates(10, zt, &mean, &sd, &range);
    assert_true(range < 0.08);
    assert_true(fabs(mean - zt) < 0.02);
    assert_true(fx.fw.orbit.seq - seq0 >= 10u);
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
}

static void start_and_lock_plant(const vp_params_t *pp)
{
    assert_int_equal(fx_init(&fx, pp, NULL), 0);
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    assert_true(until_locked(3.0) > 0.0);
}

/* runs until the firmware reports the orbit target reached twice in a row; time or -1 */
static double until_orbit(double max_s)
{
    double t0 = fx_time(&fx);
    uint32_t seen = fx.fw.orbit_updates;
    int ok = 0;
    while (fx_time(&fx) - t0 < max_s) {
        fx_tick(&fx);
        assert_int_equal(fx.fw.state, VP_ST_LOCKED);
        if (fx.fw.orbit_updates != seen) {
            seen = fx.fw.orbit_updates;
            printf("  t %.3f update %u: zeta %.3f -> gamma target %.3f\n", fx_time(&fx), seen,
                   (double)fx.fw.zeta_deg, (double)fx.fw.p.gamma_ref_deg);
            ok = fx.fw.orbit_reached ? ok + 1 : 0;
            if (ok >= 2) {
                return fx_time(&fx) - t0;
            }
        }
    }
    return -1.0;
}

static void test_orbit_mode_reaches_target(void **s)
{
    (void)s;
    start_and_lock_plant(NULL);
    fx_run(&fx, 1.5);
    double z0 = true_zeta_deg(8);
    printf("phase mode, gamma 0: true zeta %.3f deg (near-circle)\n", z0);
    assert_true(fabs(z0 - 45.0) < 0.5);
    /* a flatter orbit: zeta 30 deg (on the symmetric baseline gamma = 2 (45 - zeta) = 30) */
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_ORBIT, 0.0f, 30.0f);
    double t = until_orbit(20.0);
    double z = true_zeta_deg(8);
    printf("orbit mode, zeta 30: reached after %.2f s, %u updates, gamma %.2f deg, true zeta "
           "%.3f deg, LOOP flags 0x%02x\n",
           t, fx.fw.orbit_updates, (double)vp_fw_gamma_ref_deg(&fx.fw), z, fx.loop.flags);
    assert_true(t > 0.0);
    assert_true(fabs(z - 30.0) < 0.5);
    assert_true(fabsf(vp_fw_gamma_ref_deg(&fx.fw) - 30.0f) < 3.0f);
    fx_run(&fx, 0.2);
    assert_true(fx.loop.flags & VP_LOOP_F_ORBIT);
    assert_true(fx.loop.flags & VP_LOOP_F_ORBIT_OK);
    assert_false(fx.loop.flags & VP_LOOP_F_ORBIT_SAT);
    /* back to the phase mode: gamma target given, the orbit loop stops */
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_PHASE, 0.0f, 0.0f);
    assert_true(reach(0.0, 0.5, 2.0, 0.5) >= 0.0);
    uint32_t n = fx.fw.orbit_updates;
    fx_run(&fx, 2.0);
    assert_int_equal(fx.fw.orbit_updates, n);
    assert_int_equal(fx.fw.mode, VP_MODE_PHASE);
    assert_false(fx.loop.flags & VP_LOOP_F_ORBIT);
}

/* branch mismatch (k2 +20 %): gamma from the nominal model misses the orbit; the orbit loop
 * finds the gamma that gives it */
static void test_orbit_mode_corrects_mismatch(void **s)
{
    (void)s;
    vp_params_t pp;
    fx_default_plant(&pp);
    pp.k[VP_CH2] *= 1.2;
    start_and_lock_plant(&pp);
    fx_run(&fx, 1.5);
    double z0 = true_zeta_deg(8);
    printf("k2 +20 %%, phase mode gamma 0: true zeta %.3f deg (nominal 45)\n", z0);
    assert_true(fabs(z0 - 45.0) > 3.0);
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_ORBIT, 0.0f, 45.0f);
    double t = until_orbit(20.0);
    double z = true_zeta_deg(8);
    printf("k2 +20 %%, orbit mode zeta 45: reached after %.2f s, gamma %.2f deg, true zeta %.3f "
           "deg\n",
           t, (double)vp_fw_gamma_ref_deg(&fx.fw), z);
    assert_true(t > 0.0);
    assert_true(fabs(z - 45.0) < 0.5);
    assert_true(vp_fw_gamma_ref_deg(&fx.fw) < -5.0f); /* the correction is real */
}

/* bad orbit commands are rejected and counted, nothing changes; the trim limit holds */
static void test_orbit_mode_limits(void **s)
{
    (void)s;
    start_and_lock_plant(NULL);
    uint32_t bad = fx.fw.rx.bad_range;
    /* entering the orbit mode without a target, zeta out of (0, 90) */
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE, VP_MODE_ORBIT, 0.0f, 0.0f);
    fx_run(&fx, 0.01);
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_ORBIT, 0.0f, 0.0f);
    fx_run(&fx, 0.01);
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_ORBIT, 0.0f, 90.0f);
    fx_run(&fx, 0.01);
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_ORBIT, 0.0f, -30.0f);
    fx_run(&fx, 0.01);
    assert_int_equal(fx.fw.rx.bad_range - bad, 4);
    assert_int_equal(fx.fw.mode, VP_MODE_PHASE);
    assert_true(fabsf(vp_fw_gamma_ref_deg(&fx.fw)) < 1e-3f);
    /* a trim limit of 8 deg: zeta 20 needs gamma 50, the loop stops at 8 and says so */
    float v = 8.0f;
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    fx_sdo(&fx, VP_SDO_CCS_DOWNLOAD, (uint16_t)(VP_FW_OD_PARAM + 47u), 0u, u);
    fx_run(&fx, 0.01);
    assert_int_equal(fx.sdo.cs, VP_SDO_SCS_DOWNLOAD_OK);
    assert_true(fx.fw.p.orbit_trim_max_deg == 8.0f);
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_ORBIT, 0.0f, 20.0f);
    fx_run(&fx, 8.0);
    printf("trim limit 8 deg, zeta 20: gamma %.2f deg, LOOP flags 0x%02x\n",
           (double)vp_fw_gamma_ref_deg(&fx.fw), fx.loop.flags);
    assert_true(fabsf(vp_fw_gamma_ref_deg(&fx.fw) - 8.0f) < 1e-3f);
    assert_true(fx.loop.flags & VP_LOOP_F_ORBIT_SAT);
    assert_false(fx.loop.flags & VP_LOOP_F_ORBIT_OK);
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
    /* a new target opens a new trim window around where gamma is: 8 -> at most 16 */
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_ORBIT, 0.0f, 21.0f);
    fx_run(&fx, 6.0);
    assert_true(fx.fw.zeta_ref_deg == 21.0f);
    assert_true(fabsf(vp_fw_gamma_ref_deg(&fx.fw) - 16.0f) < 1e-3f);
    /* in the orbit mode GammaRef without a mode in the same frame is ambiguous: rejected */
    bad = fx.fw.rx.bad_range;
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_GAMMA, VP_MODE_PHASE, 0.0f, 44.0f);
    fx_run(&fx, 0.01);
    assert_int_equal(fx.fw.rx.bad_range - bad, 1);
    assert_int_equal(fx.fw.mode, VP_MODE_ORBIT);
    assert_true(fx.fw.zeta_ref_deg == 21.0f);
    /* gamma belongs to the orbit loop: an SDO write of gamma_ref_deg is refused */
    v = 150.0f;
    memcpy(&u, &v, sizeof u);
    fx_sdo(&fx, VP_SDO_CCS_DOWNLOAD, (uint16_t)(VP_FW_OD_PARAM + 7u), 0u, u);
    fx_run(&fx, 0.01);
    assert_int_equal(fx.sdo.cs, VP_SDO_ABORT);
    assert_int_equal(fx.sdo.data, VP_SDO_ABORT_STATE);
    assert_true(fabsf(vp_fw_gamma_ref_deg(&fx.fw) - 16.0f) < 1e-3f);
    /* the absolute range: trim 120, target zeta 1 (gamma ~88 on the baseline, past the
     * range) stops at orbit_gamma_max_deg 85, the line's fold is never crossed */
    v = 120.0f;
    memcpy(&u, &v, sizeof u);
    fx_sdo(&fx, VP_SDO_CCS_DOWNLOAD, (uint16_t)(VP_FW_OD_PARAM + 47u), 0u, u);
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE | VP_CMD_F_GAMMA, VP_MODE_ORBIT, 0.0f, 1.0f);
    fx_run(&fx, 25.0);
    printf("zeta 1: gamma %.2f deg (range max 85), LOOP flags 0x%02x\n",
           (double)vp_fw_gamma_ref_deg(&fx.fw), fx.loop.flags);
    assert_true(vp_fw_gamma_ref_deg(&fx.fw) <= 85.0f + 1e-3f);
    assert_true(vp_fw_gamma_ref_deg(&fx.fw) > 84.9f);
    assert_true(fx.loop.flags & VP_LOOP_F_ORBIT_SAT);
    assert_int_equal(fx.fw.state, VP_ST_LOCKED);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spinup_and_lock),
        cmocka_unit_test(test_gamma_steps),
        cmocka_unit_test(test_lost_frames_hold_lock),
        cmocka_unit_test(test_encoder_kinds),
        cmocka_unit_test(test_sensor_silence_and_recovery),
        cmocka_unit_test(test_lock_lost_and_stop),
        cmocka_unit_test(test_spinup_timeout),
        cmocka_unit_test(test_start_with_slipped_cranks),
        cmocka_unit_test(test_orbit_estimate_scatter),
        cmocka_unit_test(test_orbit_mode_reaches_target),
        cmocka_unit_test(test_orbit_mode_corrects_mismatch),
        cmocka_unit_test(test_orbit_mode_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
