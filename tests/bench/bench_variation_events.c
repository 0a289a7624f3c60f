/*
 * bench_variation --events: plant events while LOCKED (issue 10) on drives that are not the
 * controller's model: m1 + 20 % at t = 10 s and k2 - 15 % at t = 15 s (plant time, which ends
 * on the hard cell), on the nine drives with inertia J and current-loop lag 0.75, 1, 1.25 x
 * the assumed 0.05 kg m^2 and 1 ms, each the worst of 8 (--starts) STARTs 1/8 of a revolution
 * apart. Per
 * drive: time to LOCKED, the gamma peak from the plant's truth before the events, after the m1
 * step, after the k2 step (to 18 s), stiff episodes, the final state. Pass: LOCKED within 3 s
 * and throughout, both event peaks <= 0.15 deg.
 */
#include "bench_variation.h"
#include "fx.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct {
    double t_lock, peak[3];
    unsigned episodes;
    int held; /* LOCKED from the lock to the end */
    uint8_t state, fault;
} ev_result_t;

static int ev_run(double jf, double lagf, double pre, ev_result_t *r)
{
    static fx_t fx;
    vp_params_t pp;
    fx_default_plant(&pp);
    pp.J *= jf;
    pp.lag *= lagf;
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    bench_apply_sets(&fp);
    if (fx_add_event(&pp, 10.0, "m1", pp.m1 * 1.2) != 0 ||
        fx_add_event(&pp, 15.0, "k2", pp.k[VP_CH2] * 0.85) != 0 || fx_init(&fx, &pp, &fp) != 0) {
        fprintf(stderr, "bench_variation: --events: bad parameters\n");
        return -1;
    }
    memset(r, 0, sizeof *r);
    r->t_lock = -1.0;
    r->held = 1;
    fx_run(&fx, pre);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    const double t0 = fx_time(&fx);
    while (fx_time(&fx) < 18.0) {
        fx_tick(&fx);
        const double t = fx_time(&fx);
        if (r->t_lock < 0.0 && fx.fw.state == VP_ST_LOCKED) {
            r->t_lock = t - t0;
        }
        if (r->t_lock < 0.0) {
            r->held = r->held && t - t0 <= 3.0;
            continue;
        }
        r->held = r->held && fx.fw.state == VP_ST_LOCKED;
        const int w = t < 10.0 ? 0 : (t < 15.0 ? 1 : 2);
        r->peak[w] = fmax(r->peak[w], fabs(fx_gamma_true_err_deg(&fx, 0.0)));
    }
    r->episodes = fx.fw.stiff_events;
    r->state = fx.fw.state;
    r->fault = fx.fw.fault;
    return 0;
}

/* the worst of npre runs whose STARTs lie 1/npre of a crank revolution at 15 Hz apart: the
 * events then meet the crank at npre angles (and the loop in another state each time: the peak
 * after the k2 step moves by ~0.05 deg with the crank angle the step meets) */
int run_events(int npre)
{
    static const double f[3] = {0.75, 1.0, 1.25};
    printf("bench_variation --events: m1 + 20 %% at 10 s, k2 - 15 %% at 15 s while LOCKED, on "
           "drives J and lag x 0.75..1.25 the model's, each the worst of %d STARTs 1/%d rev apart; "
           "gamma peaks from the plant's truth\n",
           npre, npre);
    printf("  J  lag_ms | lock_s  pk_before  pk_m1   pk_k2 | episodes end          | verdict\n");
    int fails = 0;
    double worst[2] = {0.0, 0.0};
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) {
            ev_result_t w = {0}, r;
            w.held = 1;
            for (int k = 0; k < npre; k++) {
                if (ev_run(f[a], f[b], 0.05 + (double)k / (15.0 * npre), &r) != 0) {
                    return 1;
                }
                w.t_lock = k == 0 || r.t_lock < 0.0 ? r.t_lock : fmax(w.t_lock, r.t_lock);
                for (int i = 0; i < 3; i++) {
                    w.peak[i] = fmax(w.peak[i], r.peak[i]);
                }
                w.episodes = w.episodes > r.episodes ? w.episodes : r.episodes;
                w.held = w.held && r.held && r.t_lock >= 0.0;
                if (k == 0 || r.state != VP_ST_LOCKED) {
                    w.state = r.state;
                    w.fault = r.fault;
                }
            }
            const int pass = w.held && w.peak[1] <= 0.15 && w.peak[2] <= 0.15;
            fails += !pass;
            worst[0] = fmax(worst[0], w.peak[1]);
            worst[1] = fmax(worst[1], w.peak[2]);
            printf("%.2f  %.2f  | %6.3f  %7.4f  %7.4f %7.4f | %8u %-6s %-6s | %s\n", f[a], f[b],
                   w.t_lock, w.peak[0], w.peak[1], w.peak[2], w.episodes, vp_state_str(w.state),
                   vp_fault_str(w.fault), pass ? "ok" : "FAIL");
        }
    }
    printf("drives: 9, passed %d, failed %d (worst peak: m1 step %.4f deg, k2 step %.4f deg)\n",
           9 - fails, fails, worst[0], worst[1]);
    return 0;
}
