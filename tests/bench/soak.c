/*
 * soak: the closed loop (the in-process fixture: real vp_pnode/vp_model plant + vp_fw core over
 * encoded frames, lockstep) run for a long simulated time, locked at 15 Hz. Not a ctest: a
 * benchmark script runs it in the background (tests/bench/soak.sh). Every simulated hour one
 * line: the true gamma error (mean, RMS, peak) of that hour, the state and faults, the
 * controller's and the plant's frame counters, and the process's resident memory. At the end:
 * gamma drift (mean error of the last hour against the first), counters consistent (frames
 * accepted = frames sent, no rejection, nothing dropped), memory flat.
 *
 *   soak [HOURS [GAMMA_DEG]]      default 24 h (86.4 M ticks), gamma 0
 * Exit status: 0 all checks held, 1 a check failed (named on stdout), 2 bad arguments.
 */
#define _POSIX_C_SOURCE 200809L
#include "fx.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static fx_t fx;

/* resident set size in kB (/proc/self/statm), -1 when unknown */
static long rss_kb(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    long res = -1;
    char line[128];
    if (f) {
        if (fgets(line, sizeof line, f) != NULL) {
            char *end = NULL;
            errno = 0;
            (void)strtol(line, &end, 10); /* size */
            if (errno == 0 && end != line) {
                char *p = end;
                long v = strtol(p, &end, 10);
                res = (errno == 0 && end != p) ? v : -1;
            }
        }
        fclose(f);
    }
    return res < 0 ? -1 : res * (sysconf(_SC_PAGESIZE) / 1024);
}

static double wall_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

typedef struct {
    double sum, sum2, peak;
    long n;
} acc_t;

static void acc_add(acc_t *a, double e)
{
    a->sum += e;
    a->sum2 += e * e;
    a->n++;
    if (fabs(e) > a->peak) {
        a->peak = fabs(e);
    }
}

static int parse_args(int argc, char **argv, double *hours, double *gamma)
{
    char *end;
    if (argc > 1) {
        *hours = strtod(argv[1], &end);
        if (*end || !(*hours > 0.0 && *hours <= 1000.0)) {
            fprintf(stderr, "soak: HOURS '%s' not in (0, 1000]\n", argv[1]);
            return -1;
        }
    }
    if (argc > 2) {
        *gamma = strtod(argv[2], &end);
        if (*end || !(*gamma > -180.0 && *gamma <= 180.0)) {
            fprintf(stderr, "soak: GAMMA_DEG '%s' not in (-180, 180]\n", argv[2]);
            return -1;
        }
    }
    return argc > 3 ? -1 : 0;
}

static void print_hour(int h, const acc_t *a, double w0, long rss)
{
    const vp_fw_t *fw = &fx.fw;
    const vp_pnode_t *pn = &fx.pn;
    printf("hour %3d  gamma err mean %+.5f rms %.5f peak %.4f deg  state %s faults 0x%04X  "
           "fw rx ok %u rejected %u tx_dropped %u enc_lost %u sync_lost %u  plant rx ok %u "
           "rejected %u wdg %llu  rss %ld kB  %.0f s wall\n",
           h, a->sum / (double)a->n, sqrt(a->sum2 / (double)a->n), a->peak, vp_state_str(fw->state),
           (unsigned)fw->faults, fw->rx.ok, vp_rx_stats_rejected(&fw->rx), fw->tx_dropped,
           fw->enc_lost, fw->sync_lost, pn->rx.ok, vp_rx_stats_rejected(&pn->rx),
           (unsigned long long)pn->wdg_trips, rss, wall_s() - w0);
    fflush(stdout);
}

/* the end: every check, named; 0 all held */
static int verdict(const acc_t *first, const acc_t *last, long rss_first, long rss_last,
                   uint64_t plant_tx, double hours)
{
    const vp_fw_t *fw = &fx.fw;
    const double drift = last->sum / (double)last->n - first->sum / (double)first->n;
    int bad = 0;
    printf("\nsoak %.1f h simulated (%llu ticks): gamma drift (mean error, last hour - first) "
           "%+.6f deg; peak %.4f deg; memory %ld -> %ld kB\n",
           hours, (unsigned long long)fx.pn.tick, drift, last->peak, rss_first, rss_last);
    if (fabs(drift) > 0.001) {
        printf("FAIL: gamma drifted %.6f deg\n", drift);
        bad = 1;
    }
    if (fw->state != VP_ST_LOCKED || fw->faults != 0u) {
        printf("FAIL: state %s, faults 0x%04X\n", vp_state_str(fw->state), (unsigned)fw->faults);
        bad = 1;
    }
    if (vp_rx_stats_rejected(&fw->rx) != 0u || vp_rx_stats_rejected(&fx.pn.rx) != 0u ||
        fw->tx_dropped != 0u || fw->enc_lost != 0u || fw->sync_lost != 0u) {
        printf("FAIL: frames rejected, dropped or lost\n");
        bad = 1;
    }
    /* every frame the plant sent was accepted, every frame of the controller taken by the
     * plant (32-bit counters wrap: compared mod 2^32) */
    (void)plant_tx;
    const vp_pnode_t *pn = &fx.pn;
    if (fw->rx.ok != (uint32_t)fx.n_to_fw ||
        (uint32_t)(pn->rx.ok + vp_rx_stats_rejected(&pn->rx) + (uint32_t)pn->ignored) !=
            (uint32_t)fx.n_to_plant) {
        printf("FAIL: counters: controller accepted %u of %llu frames; plant counted %u + %u "
               "ignored of %llu\n",
               fw->rx.ok, fx.n_to_fw, pn->rx.ok, (unsigned)pn->ignored, fx.n_to_plant);
        bad = 1;
    } else {
        printf("counters: controller accepted all %llu plant frames, plant all %llu controller "
               "frames (%u ok, %llu known foreign)\n",
               fx.n_to_fw, fx.n_to_plant, pn->rx.ok, (unsigned long long)pn->ignored);
    }
    if (rss_last > rss_first + 64) {
        printf("FAIL: memory grew %ld -> %ld kB\n", rss_first, rss_last);
        bad = 1;
    }
    printf("%s\n", bad ? "soak: FAILED" : "soak: ok (drift, counters, memory)");
    return bad;
}

int main(int argc, char **argv)
{
    double hours = 24.0, gamma = 0.0;
    if (parse_args(argc, argv, &hours, &gamma) != 0) {
        fprintf(stderr, "usage: soak [HOURS [GAMMA_DEG]]\n");
        return 2;
    }
    if (fx_init(&fx, NULL, NULL) != 0) {
        fprintf(stderr, "soak: fixture init failed\n");
        return 1;
    }
    const double w0 = wall_s();
    fx_run(&fx, 0.05); /* a position first (BOOT -> IDLE) */
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, (float)gamma);
    fx_run(&fx, 5.0); /* spin-up and lock, not part of the figures */
    const long per_hour = 3600000L;
    const int n_hours = (int)ceil(hours);
    acc_t first = {0}, a = {0};
    long rss_first = -1, rss = -1;
    uint64_t plant_tx = 0;
    /* the plant's frames per tick, counted as the fixture passes them (SYNC, ACC, ENC, HB) */
    for (int h = 1; h <= n_hours; h++) {
        memset(&a, 0, sizeof a);
        const long ticks =
            (h == n_hours) ? (long)lround((hours - (double)(h - 1)) * 3.6e6) : per_hour;
        for (long k = 0; k < ticks; k++) {
            fx_tick(&fx);
            acc_add(&a, fx_gamma_true_err_deg(&fx, gamma));
        }
        rss = rss_kb();
        if (h == 1) {
            first = a;
            rss_first = rss;
        }
        print_hour(h, &a, w0, rss);
    }
    return verdict(&first, &a, rss_first, rss, plant_tx, hours);
}
