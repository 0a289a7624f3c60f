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

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static fx_t fx;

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
    return 0;
}
