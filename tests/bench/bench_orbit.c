/*
 * bench_orbit: the firmware's orbit estimate (SHAPE/SHAPEQ: semi-axes, orientation, axis ratio,
 * sense, 2w content) against the plant's true x1, y1, at the default sensor noise (accelerometer
 * noise density, 16 bit, 500 Hz), default plant with torque drives, locked at the Fig. 2 gammas.
 * The truth is a Hann-windowed lock-in of the plant's x1, y1 at its true master angle over the
 * span of the estimates compared; each estimate (orbit_revs = 4 revolutions) is compared with it.
 *
 *   bench_orbit [N]    N estimates per gamma (default 20)
 */
#include "fx.h"
#include "vp/synth.h"
#include "vp/vpmath.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static fx_t fx;

/* ---- shape loop: settling time after a target change, mismatched plants --------------------- */

static void sdo_w(uint16_t index, float v)
{
    fx_sdo(&fx, VP_SDO_CCS_DOWNLOAD, index, 0, vp_f2u(v));
    fx_tick(&fx);
}

static void shape_target(unsigned kind, float ratio, float angle, unsigned sense)
{
    sdo_w(VP_FW_OD_SHAPE_KIND, (float)kind);
    sdo_w(VP_FW_OD_SHAPE_KIND + 1u, ratio);
    sdo_w(VP_FW_OD_SHAPE_KIND + 2u, angle);
    sdo_w(VP_FW_OD_SHAPE_KIND + 3u, (float)sense);
    fx_cmd_mode(&fx, VP_CMD_SET, VP_CMD_F_MODE, VP_MODE_SHAPE, 0.0f, 0.0f);
}

/* from the CMD to the first orbit update that reports the target reached or settled short of
 * it (LOOP F_OrbitOk / F_OrbitSat); -1 after 40 s */
static double shape_settle(void)
{
    double t0 = fx_time(&fx);
    uint32_t seen = fx.fw.shape.updates;
    while (fx_time(&fx) - t0 < 40.0 && fx.fw.state != VP_ST_FAULT) {
        fx_tick(&fx);
        if (fx.fw.shape.updates != seen) {
            seen = fx.fw.shape.updates;
            if (fx.fw.orbit_reached || fx.fw.orbit_sat) {
                return fx_time(&fx) - t0;
            }
        }
    }
    return -1.0;
}

static int lock(const vp_params_t *p)
{
    if (fx_init(&fx, p, NULL) != 0) {
        return -1;
    }
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2478f, 0.0f);
    fx_run(&fx, 6.0);
    return fx.fw.state == VP_ST_LOCKED ? 0 : -1;
}

static void bench_loop(void)
{
    printf("\nshape loop, default plant: settling time after a target change (CMD to the orbit "
           "update reporting it reached), targets switched while running\n");
    printf("%-26s %8s %10s\n", "target", "settle_s", "gamma_deg");
    if (lock(NULL) != 0) {
        printf("not locked\n");
        return;
    }
    static const struct {
        unsigned kind;
        float ratio, angle;
        unsigned sense;
        const char *name;
    } t[] = {{2u, 0.0f, 90.0f, 0u, "vertical line"},   {4u, 0.0f, 0.0f, 1u, "circle ccw"},
             {2u, 0.0f, 0.0f, 0u, "horizontal line"},  {3u, 0.26795f, 90.0f, 1u, "tall ellipse"},
             {3u, 0.26795f, 0.0f, 1u, "wide ellipse"}, {4u, 0.0f, 0.0f, 2u, "circle cw"},
             {2u, 0.0f, 90.0f, 0u, "vertical line"}};
    double worst = 0.0;
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++) {
        shape_target(t[i].kind, t[i].ratio, t[i].angle, t[i].sense);
        double ts = shape_settle();
        worst = ts < 0.0 || ts > worst ? (ts < 0.0 ? 1e9 : ts) : worst;
        printf("%-26s %8.3f %10.3f%s\n", t[i].name, ts, (double)fx.fw.p.gamma_ref_deg,
               fx.fw.orbit_reached ? "" : "  (not reached)");
        fx_run(&fx, 0.5);
    }
    printf("worst settling time %.3f s (goal <= 3 s)\n", worst);
    printf("\nmismatched plants: loop settled vs the best of the true model (frequency model swept "
           "over gamma) vs the nominal open-loop gamma on the true plant\n");
    printf("%-30s %-7s %8s | %9s %8s | %9s %8s | %9s %8s\n", "plant", "target", "settle_s",
           "loop_g", "ratio", "best_g", "ratio", "nom_g", "ratio");
    for (int c = 0; c < 5; c++) {
        vp_params_t p;
        fx_default_plant(&p);
        const char *name = "";
        switch (c) {
        case 0:
            p.k[VP_CH2] = 0.95 * p.k[VP_CH3];
            p.m1 *= 1.2;
            name = "k2 0.95 k3, m1 +20 %";
            break;
        case 1:
            p.k[VP_CH2] *= 1.2;
            name = "k2 +20 %";
            break;
        case 2:
            p.m2[VP_CH3] *= 1.1;
            name = "m3 +10 %";
            break;
        case 3:
            p.c[VP_CH2] *= 1.5;
            p.kx *= 0.8;
            name = "c2 +50 %, kx -20 %";
            break;
        default:
            p.k[VP_CH2] = 0.85 * p.k[VP_CH3];
            p.m1 *= 1.2;
            name = "k2 0.85 k3, m1 +20 %";
            break;
        }
        for (int k = 0; k < 2; k++) {
            vp_syn_target_t st = {k ? VP_SYN_LINE : VP_SYN_CIRCLE, k ? 0.5 * VP_PI : 0.0, 0.0,
                                  k ? 0 : 1};
            vp_syn_tol_t tol;
            vp_syn_tol_default(&tol);
            vp_syn_lin_t m, mn;
            vp_params_t nom;
            fx_default_plant(&nom);
            vp_syn_result_t best, rn;
            vp_syn_orbit_t on;
            (void)vp_syn_linearise(&p, 0.0, &m);
            (void)vp_syn_linearise(&nom, 0.0, &mn);
            vp_syn_best(&m, &st, &tol, &best);
            vp_syn_best(&mn, &st, &tol, &rn);
            vp_syn_orbit_at(&m, rn.orbit.gamma, &on);
            if (lock(&p) != 0) {
                printf("%-30s %-7s does not lock (SPINUP) on this main\n", name,
                       k ? "line 90" : "circle");
                continue;
            }
            shape_target(k ? 2u : 4u, 0.0f, 90.0f, k ? 0u : 1u);
            double ts = shape_settle();
            fx_run(&fx, 1.0);
            fx_truth_start(&fx, 12.0);
            while (!fx.truth.done) {
                fx_tick(&fx);
            }
            fx_shape_t tr;
            fx_truth_shape(&fx, &tr);
            printf("%-30s %-7s %8.3f | %9.3f %8.4f | %9.3f %8.4f | %9.3f %8.4f\n", name,
                   k ? "line 90" : "circle", ts, (double)fx.fw.p.gamma_ref_deg, tr.ratio,
                   best.orbit.gamma * 180.0 / VP_PI, best.orbit.ratio,
                   rn.orbit.gamma * 180.0 / VP_PI, on.ratio);
        }
    }
}

int main(int argc, char **argv)
{
    if (argc > 1 && (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)) {
        printf("usage: bench_orbit [N]\n\n"
               "The firmware's orbit estimate (SHAPE, SHAPEQ: semi-axes, orientation, axis ratio,\n"
               "sense, 2w content) against the plant's true x1, y1 at the default sensor noise,\n"
               "default plant with torque drives, locked at gamma -90, -60, 0, 60, 90.\n\n"
               "  N           estimates (4 revolutions each) per gamma, 1..1000 (default 20)\n"
               "  -h, --help  this text\n");
        return 0;
    }
    char *end = NULL;
    long n = argc > 1 ? strtol(argv[1], &end, 10) : 20;
    if (argc > 2 || (argc > 1 && (*end != '\0' || n < 1 || n > 1000))) {
        fprintf(stderr, "bench_orbit: '%s': N must be an integer 1..1000\n", argv[argc - 1]);
        return 2;
    }
    static const double gam[] = {-90.0, -60.0, 0.0, 60.0, 90.0};
    printf("bench_orbit: default plant, torque drives, default accelerometer noise; %d estimates "
           "of 4 revolutions per gamma; errors against the plant's true x1, y1\n",
           (int)n);
    printf("%7s %9s %9s %8s %8s %6s | %9s %9s %9s %9s %9s %5s\n", "gamma", "major_um", "minor_um",
           "ratio", "orient", "h2", "major_%", "minor_um", "ratio", "orient_d", "h2", "sense");
    printf("%7s %9s %9s %8s %8s %6s | %9s %9s %9s %9s %9s %5s\n", "deg", "truth", "truth", "truth",
           "truth", "truth", "max|err|", "max|err|", "max|err|", "max|err|", "max|err|", "ok");
    for (size_t g = 0; g < sizeof gam / sizeof gam[0]; g++) {
        if (fx_init(&fx, NULL, NULL) != 0) {
            return 1;
        }
        fx_run(&fx, 0.05);
        fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2478f, (float)gam[g]);
        fx_run(&fx, 6.0);
        if (fx.fw.state != VP_ST_LOCKED) {
            printf("%7.1f not locked\n", gam[g]);
            continue;
        }
        fx_truth_start(&fx, 4.0 * n + 8.0);
        uint32_t seq = fx.fw.orbit.seq;
        vp_fw_shape_t est[1000];
        int got = 0;
        while (!fx.truth.done) {
            fx_tick(&fx);
            if (fx.fw.orbit.seq != seq) {
                seq = fx.fw.orbit.seq;
                if (got < n) {
                    est[got++] = fx.fw.orbit.shape;
                }
            }
        }
        fx_shape_t t;
        fx_truth_shape(&fx, &t);
        double e[5] = {0};
        int sense_ok = 1;
        for (int i = 0; i < got; i++) {
            const vp_fw_shape_t *s = &est[i];
            e[0] = fmax(e[0], fabs(s->major_um / t.major_um - 1.0) * 100.0);
            e[1] = fmax(e[1], fabs(s->minor_um - t.minor_um));
            e[2] = fmax(e[2], fabs(s->ratio - t.ratio));
            if (s->orient_valid) {
                e[3] = fmax(e[3], fabs(fmod(s->orient_deg - t.orient_deg + 270.0, 180.0) - 90.0));
            }
            e[4] = fmax(e[4], fabs(s->h2 - t.h2));
            sense_ok &= s->sense == t.sense || (t.ratio < 0.02 && s->sense == VP_SENSE_NONE);
        }
        printf("%7.1f %9.1f %9.1f %8.5f %8.3f %6.4f | %9.4f %9.2f %9.5f %9.4f %9.5f %5s\n", gam[g],
               t.major_um, t.minor_um, t.ratio, t.orient_deg, t.h2, e[0], e[1], e[2], e[3], e[4],
               sense_ok ? "yes" : "NO");
    }
    bench_loop();
    return 0;
}
