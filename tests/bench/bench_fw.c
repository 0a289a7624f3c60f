/*
 * bench_fw: closed-loop figures of the firmware core on the default plant and
 * encoder, through the in-process fixture (real vp_pnode/vp_model + vp_fw over
 * encoded frames). Errors are taken from the plant's TRUE crank angles.
 * Runs the phase-lock design (ctl_mode 0) and the textbook baseline (ctl_mode 1:
 * independent PID position loops on a common virtual master angle) and prints
 * both with ratios.
 *
 *   bench_fw                 all figures
 *   bench_fw --callgrind M   run design M (0/1) to lock, then collect vp_fw_step
 *                            instructions over 5000 locked ticks (see fw_callgrind.sh)
 */
#include "fx.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    double lock_s;        /* START to LOCKED */
    double rms0, peak0;   /* locked at gamma = 0 */
    double settle_s[3];   /* -90 -> +90, +90 -> 0 (180 and 90 degree steps), 0 -> 90 */
    double rms90, peak90; /* locked at gamma = +90 */
    double orbit_x, orbit_y, orbit_d;
    int ok;
} res_t;

static fx_t fx;

static void stats(fx_t *f, double ref, double seconds, double *rms, double *peak)
{
    long n = lround(seconds * 1000.0);
    double s2 = 0.0, pk = 0.0;
    for (long i = 0; i < n; i++) {
        fx_tick(f);
        double e = fx_gamma_true_err_deg(f, ref);
        s2 += e * e;
        if (fabs(e) > pk) {
            pk = fabs(e);
        }
    }
    *rms = sqrt(s2 / (double)n);
    *peak = pk;
}

/* time from now until the true gamma error stays within +-band for good (window `win` s) */
static double settle(fx_t *f, double ref, double band, double win)
{
    long n = lround(win * 1000.0);
    double last_out = 0.0;
    for (long i = 0; i < n; i++) {
        fx_tick(f);
        if (fabs(fx_gamma_true_err_deg(f, ref)) > band) {
            last_out = (double)(i + 1) * 1e-3;
        }
        if (getenv("BENCH_TRACE_STEP") && i % 10 == 0 && i < 800) {
            printf("  step t %.3f err %.3f ref %.2f ff %.2f %.2f integ %.2f ufb %.2f %.2f\n",
                   (double)i * 1e-3, fx_gamma_true_err_deg(f, ref), vp_fw_gamma_ref_deg(&f->fw),
                   f->fw.u_ff[0], f->fw.u_ff[1], f->fw.pid[VP_FW_CH2].integ, f->fw.u_fb[0],
                   f->fw.u_fb[1]);
        }
    }
    return last_out >= win - 1e-9 ? -1.0 : last_out;
}

/* "name=value,name=value": parameter overrides through the object dictionary */
static void overrides(vp_fw_t *fw, const char *spec)
{
    char buf[512];
    if (spec == NULL) {
        return;
    }
    snprintf(buf, sizeof buf, "%s", spec);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        char *eq = strchr(tok, '=');
        if (!eq) {
            continue;
        }
        *eq = '\0';
        for (uint16_t i = VP_FW_OD_PARAM; i < VP_FW_OD_PARAM + 0x100u; i++) {
            const char *nm = vp_fw_od_name(i);
            if (nm && strcmp(nm, tok) == 0) {
                uint32_t ab = vp_fw_od_write(fw, i, 0, strtof(eq + 1, NULL));
                if (ab) {
                    fprintf(stderr, "override %s: abort 0x%08x\n", tok, (unsigned)ab);
                }
            }
        }
    }
}

static int run(unsigned mode, res_t *r, int callgrind)
{
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    fp.ctl_mode = mode;
    if (mode == VP_FW_CTL_BASELINE) {
        /* best textbook tuning found on this plant: triple pole at 200 rad/s (the sampled-data
         * loop check refuses from ~230 rad/s on); same PID on both cranks */
        fp.afc_mu = 0.0f;
        fp.couple_ff = 0.0f;
        fp.phase_kd = 30.0f;
        fp.phase_kp = 6000.0f;
        fp.phase_ki = 400000.0f;
        fp.phase_ilim = 60.0f;
    }
    memset(r, 0, sizeof *r);
    if (fx_init(&fx, NULL, &fp) != 0) {
        fprintf(stderr, "fixture init failed\n");
        return -1;
    }
    overrides(&fx.fw, getenv(mode == VP_FW_CTL_BASELINE ? "BENCH_SET_BASE" : "BENCH_SET"));
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    double t0 = fx_time(&fx);
    r->lock_s = -1.0;
    int trace = getenv("BENCH_TRACE") != NULL;
    for (int i = 0; i < 6000; i++) {
        fx_tick(&fx);
        if (trace && i % 50 == 0) {
            printf("t %.3f st %u flt %u w3 %.2f w2 %.2f g %.3f gerr %.3f gtrue %.3f tau %.2f %.2f "
                   "ff %.2f %.2f bi %.2f %.2f ep %.4f %.4f\n",
                   fx_time(&fx), fx.fw.state, fx.fw.fault, fx.fw.omega[1], fx.fw.omega[0],
                   vp_fw_gamma_deg(&fx.fw), vp_fw_gamma_err_deg(&fx.fw), fx.gamma_true_deg,
                   fx.fw.tau[0], fx.fw.tau[1], fx.fw.u_ff[0], fx.fw.u_ff[1], fx.fw.pid[0].integ,
                   fx.fw.pid[1].integ, fx.fw.e_prev[0], fx.fw.e_prev[1]);
        }
        if (fx.fw.state == VP_ST_LOCKED) {
            r->lock_s = fx_time(&fx) - t0;
            break;
        }
        if (fx.fw.state == VP_ST_FAULT) {
            fprintf(stderr, "mode %u: fault %u (bits 0x%x) at t %.3f\n", mode, fx.fw.fault,
                    fx.fw.faults, fx_time(&fx));
            break;
        }
    }
    if (fx.fw.state == VP_ST_FAULT) {
        return -1;
    }
    fx_run(&fx, 2.0); /* let the feedforward converge */
    if (callgrind) {
        fx.collect = true;
        fx_run(&fx, 5.0);
        fx.collect = false;
        printf("callgrind: mode %u collected %lu vp_fw_step calls (locked, 15 Hz)\n", mode,
               fx.n_collected);
        return 0;
    }
    stats(&fx, 0.0, 3.0, &r->rms0, &r->peak0);
    r->orbit_x = fx.fw.orbit.x_um;
    r->orbit_y = fx.fw.orbit.y_um;
    r->orbit_d = fx.fw.orbit.delta_deg;
    fx_cmd(&fx, VP_CMD_SET, VP_CMD_F_GAMMA, 0.0f, -90.0f);
    (void)settle(&fx, -90.0, 0.5, 2.0);
    fx_cmd(&fx, VP_CMD_SET, VP_CMD_F_GAMMA, 0.0f, 90.0f);
    r->settle_s[0] = settle(&fx, 90.0, 0.5, 2.0);
    stats(&fx, 90.0, 2.0, &r->rms90, &r->peak90);
    fx_cmd(&fx, VP_CMD_SET, VP_CMD_F_GAMMA, 0.0f, 0.0f);
    r->settle_s[1] = settle(&fx, 0.0, 0.5, 2.0);
    fx_cmd(&fx, VP_CMD_SET, VP_CMD_F_GAMMA, 0.0f, 90.0f);
    r->settle_s[2] = settle(&fx, 90.0, 0.5, 2.0);
    r->ok = fx.fw.state == VP_ST_LOCKED;
    return 0;
}

/* one table row; negative values mean "never" (not within the window / never LOCKED) */
static void row(const char *name, double ours, double base, int prec)
{
    char o[24], b[24], r[24];
    if (ours < 0.0) {
        snprintf(o, sizeof o, "never");
    } else {
        snprintf(o, sizeof o, "%.*f", prec, ours);
    }
    if (base < 0.0) {
        snprintf(b, sizeof b, "never");
    } else {
        snprintf(b, sizeof b, "%.*f", prec, base);
    }
    if (ours > 0.0 && base > 0.0) {
        snprintf(r, sizeof r, "%.1f", base / ours);
    } else {
        snprintf(r, sizeof r, "-");
    }
    printf("%-44s %12s %12s %8s\n", name, o, b, r);
}

static void usage(void)
{
    printf("usage: bench_fw [--callgrind DESIGN]\n"
           "Closed-loop figures of the firmware core on the default plant, in process (real\n"
           "plant node and controller over encoded frames), errors from the plant's true crank\n"
           "angles: the phase-lock design (0) beside the textbook baseline (1, independent PID\n"
           "position loops), with ratios. Takes about a minute. Not a test: prints figures.\n\n"
           "  --callgrind DESIGN  run design 0 or 1 to lock, then collect vp_fw_step over 5000\n"
           "                      locked ticks (for tests/bench/fw_callgrind.sh)\n"
           "  -h, --help          this text\n\n"
           "Exit status: 0 ok, 1 a design did not lock, 2 bad option.\n");
}

int main(int argc, char **argv)
{
    if (argc == 2 && (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)) {
        usage();
        return 0;
    }
    if (argc > 1 && !(argc == 3 && strcmp(argv[1], "--callgrind") == 0)) {
        fprintf(stderr, "bench_fw: unknown option '%s' (see --help)\n", argv[1]);
        return 2;
    }
    if (argc >= 3 && strcmp(argv[1], "--callgrind") == 0) {
        char *end;
        unsigned long mode = strtoul(argv[2], &end, 10);
        if (end == argv[2] || *end || (mode != VP_FW_CTL_PHASE && mode != VP_FW_CTL_BASELINE)) {
            fprintf(stderr, "bench_fw: --callgrind '%s': design 0 (phase) or 1 (baseline)\n",
                    argv[2]);
            return 2;
        }
        res_t r;
        return run((unsigned)mode, &r, 1) == 0 ? 0 : 1;
    }
    res_t a, b;
    int ra = run(VP_FW_CTL_PHASE, &a, 0);
    int rb = run(VP_FW_CTL_BASELINE, &b, 0);
    printf("bench_fw: default plant (torque drives, J 0.05, lag 1 ms, 60 N m), 16384 counts/rev,\n"
           "          15 Hz, errors from the plant's true crank angles\n");
    printf("%-44s %12s %12s %8s\n", "figure", "phase+AFC", "baseline", "ratio");
    row("locked gamma=0: RMS error [deg]", a.rms0, b.rms0, 4);
    row("locked gamma=0: peak error [deg]", a.peak0, b.peak0, 4);
    row("locked gamma=+90: RMS error [deg]", a.rms90, b.rms90, 4);
    row("locked gamma=+90: peak error [deg]", a.peak90, b.peak90, 4);
    row("settle -90 -> +90 (180 deg) to +-0.5 deg [s]", a.settle_s[0], b.settle_s[0], 3);
    row("settle +90 -> 0 (90 deg) to +-0.5 deg [s]", a.settle_s[1], b.settle_s[1], 3);
    row("settle 0 -> +90 (90 deg) to +-0.5 deg [s]", a.settle_s[2], b.settle_s[2], 3);
    row("spin-up from rest to LOCKED [s]", a.lock_s, b.lock_s, 3);
    printf("orbit estimate at gamma=0 (phase design): X %.0f um, Y %.0f um, Delta %.1f deg\n",
           a.orbit_x, a.orbit_y, a.orbit_d);
    printf("(ratio = baseline / phase+AFC; never: not within +-0.5 deg for good inside 2 s, or\n"
           " never LOCKED = |gamma err| <= lock_tol_deg for 200 ms; goals: <= 0.05 deg RMS,\n"
           " <= 0.15 deg peak, <= 0.3 s for a 90 deg step, <= 3 s spin-up to lock)\n");
    return (ra == 0 && rb == 0) ? 0 : 1;
}
