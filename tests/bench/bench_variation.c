/*
 * bench_variation: the closed loop (the plant node and the controller core, in process, in
 * lockstep, the code that runs over vcan) on plants that are not the nominal one.
 *
 * Each cell: START to 15 Hz at gamma 0 from rest, DURATION simulated seconds; figures from the
 * plant's truth: time to LOCKED, gamma RMS / peak while LOCKED, peak torque command, time with
 * a command at its limit, speed ripple while LOCKED, final state and fault. Beside it, the
 * cell's physical need with ideal drives at constant speed and gamma (the paper's model): the
 * largest torque difference |tau2 - tau3| that holding gamma asks for, against what the two
 * drives can give together (2 tau_max): a cell asking more is infeasible for any controller.
 *
 * Grid (--grid): k2/k3 0.8..1.2, m1 +-20 %, drive inertia J +-25 % and current-loop lag
 * 0.5..2 ms against the controller's assumption, Coulomb friction x1/x4, encoder 1024..16384
 * lines, drive torque limit 1.1x..2x the nominal peak load. Processes: -j N.
 */
#define _POSIX_C_SOURCE 200809L
#include "bench_variation.h"
#include "fx.h"
#include "params_text.h"
#include "vp/vpmath.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

static void plant_of(const cell_t *c, vp_params_t *pp)
{
    fx_default_plant(pp);
    pp->k[VP_CH2] = c->k2f * pp->k[VP_CH3];
    pp->m1 *= c->m1f;
    pp->J *= c->Jf;
    pp->lag = c->lag;
    pp->tau_coulomb *= c->coulf;
    if (c->lines) {
        pp->enc_lines = c->lines;
    }
    if (c->tauf > 0) {
        pp->tau_max = c->tauf * NOMINAL_PEAK_LOAD;
    }
}

/* the ideal drives' torques at every physics step (observer of vp_plant_step_io) */
#define NEED_STEPS 20000 /* 2 s at 100 us */
typedef struct {
    double d[NEED_STEPS], s[NEED_STEPS];
    long n;
} need_trace_t;

static void need_observe(const vp_plant_t *pl, void *ctx)
{
    need_trace_t *tr = ctx;
    if (tr->n < NEED_STEPS) {
        vp_truth_t t;
        vp_plant_truth(pl, &t);
        tr->d[tr->n] = t.tau_motor[VP_CH2] - t.tau_motor[VP_CH3];
        tr->s[tr->n] = t.tau_motor[VP_CH2] + t.tau_motor[VP_CH3];
        tr->n++;
    }
}

/* What holding 15 Hz and gamma 0 asks of the drives, from the torques ideal drives deliver in
 * the steady state (the paper's model): tau2 - tau3 = d(t) must hold exactly (gamma), their
 * common part c = tau3 may move (speed ripple) as long as both stay within +-T and the speed
 * comes back each cycle: mean(2 c + d) = mean(tau2 + tau3 needed). The drives clip their
 * command before the current loop's lag, so what must fit is the command that delivers d(t)
 * through the lag, d + lag d' (the plant's lag, any controller). Feasible iff that stays within
 * 2T at every instant and the mean lies within the means of the allowed range of c. (The loads'
 * own change with the ripple is neglected.) */
static int need(const cell_t *c, double T, result_t *r)
{
    vp_params_t pp;
    plant_of(c, &pp);
    pp.drive_mode = VP_DRIVE_IDEAL;
    pp.init = VP_INIT_STEADY;
    pp.omega = 94.2477796;
    pp.gamma = 0.0;
    pp.acc_enable = 0;
    static vp_plant_t pl;
    static need_trace_t tr;
    vp_param_err_t pe;
    if (vp_plant_init(&pl, &pp, &pe) != 0) {
        char err[160];
        vp_param_err_format(&pe, err, sizeof err);
        fprintf(stderr, "bench_variation: %s\n", err);
        return -1;
    }
    for (int k = 0; k < 1000; k++) {
        vp_plant_step_io(&pl); /* transients of the start */
    }
    tr.n = 0;
    while (tr.n < NEED_STEPS) {
        vp_plant_step_io_observe(&pl, need_observe, &tr);
    }
    const double h = pp.h;
    double dmax = 0, cmax = 0, sum = 0, dsum = 0, lo = 0, hi = 0;
    long n = 0;
    for (long k = 1; k + 1 < tr.n; k++) {
        const double d = tr.d[k];
        const double dc = d + pp.lag * (tr.d[k + 1] - tr.d[k - 1]) / (2.0 * h);
        dmax = fmax(dmax, fabs(d));
        cmax = fmax(cmax, fabs(dc));
        sum += tr.s[k];
        dsum += d;
        lo += fmax(-T, -T - dc);
        hi += fmin(T, T - dc);
        n++;
    }
    r->need_d = dmax;
    r->need_cmd = cmax;
    r->need_sum = sum / (double)n;
    /* mean(tau2 + tau3) = 2 mean(c) + mean(d): the range the allowed c leaves it */
    r->mean_lo = 2.0 * lo / (double)n + dsum / (double)n;
    r->mean_hi = 2.0 * hi / (double)n + dsum / (double)n;
    r->why = (cmax > 2.0 * T ? WHY_DIFF : 0u) |
             (r->need_sum < r->mean_lo || r->need_sum > r->mean_hi ? WHY_MEAN : 0u);
    r->feasible = r->why == 0u;
    return 0;
}

/* the textbook baseline (ctl_mode 1) as bench_fw tunes it: independent PID position loops, a
 * triple pole at 200 rad/s, no adaptation, no coupling, no gamma priority */
static void baseline_params(vp_fw_params_t *fp)
{
    fp->ctl_mode = VP_FW_CTL_BASELINE;
    fp->afc_mu = 0.0f;
    fp->couple_ff = 0.0f;
    fp->gamma_priority = 0.0f;
    fp->phase_kd = 30.0f;
    fp->phase_kp = 6000.0f;
    fp->phase_ki = 400000.0f;
    fp->phase_ilim = 60.0f;
}

static bench_set_t sets[BENCH_MAX_SET];
static int n_sets;

/* "NAME=VALUE" of a controller parameter into sets[]; 0 ok, else a message printed */
static int add_set(const char *arg)
{
    const char *eq = strchr(arg, '=');
    char *end = NULL;
    if (eq == NULL || n_sets >= BENCH_MAX_SET) {
        fprintf(stderr, "bench_variation: --set NAME=VALUE (at most %d)\n", BENCH_MAX_SET);
        return -1;
    }
    float v = strtof(eq + 1, &end);
    for (uint16_t i = VP_FW_OD_PARAM; i < VP_FW_OD_PARAM + 0x100u; i++) {
        const char *nm = vp_fw_od_name(i);
        if (nm != NULL && strlen(nm) == (size_t)(eq - arg) &&
            strncmp(nm, arg, (size_t)(eq - arg)) == 0) {
            vp_fw_params_t t;
            vp_fw_params_default(&t);
            if (end == eq + 1 || *end != '\0' || vp_fw_param_set(&t, i, v) != 0) {
                fprintf(stderr, "bench_variation: --set %s: bad value\n", arg);
                return -1;
            }
            sets[n_sets].index = i;
            sets[n_sets++].value = v;
            return 0;
        }
    }
    fprintf(stderr, "bench_variation: --set %s: no such controller parameter\n", arg);
    return -1;
}

void bench_apply_sets(vp_fw_params_t *fp)
{
    for (int i = 0; i < n_sets; i++) {
        (void)vp_fw_param_set(fp, sets[i].index, sets[i].value); /* checked by add_set */
    }
}

static FILE *g_trace; /* --trace: the design's run of --cell, one CSV row per tick */

static void trace_row(const fx_t *fx, double t)
{
    const vp_fw_t *fw = &fx->fw;
    fprintf(g_trace, "%.3f,%s,%.5f,%.5f,%.3f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f,%u\n", t,
            vp_state_str(fw->state), fx_gamma_true_err_deg(fx, 0.0),
            (double)fw->gamma_err * VP_DEG_PER_RAD, (double)fw->tau[0], (double)fw->tau[1],
            (double)fw->u_ff[0], (double)fw->u_ff[1], fx->omega_true[VP_CH3], (double)fw->stiff,
            (double)fw->soft, (unsigned)fw->stiff_events);
}

/* one closed-loop run of the cell from rest; baseline: the figures over the last 3 s whatever
 * the state (it rarely meets the lock criterion), else from the lock instant while LOCKED */
static int run_one(const cell_t *c, int baseline, double dur, result_t *r)
{
    static fx_t fx;
    vp_params_t pp;
    plant_of(c, &pp);
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    if (baseline) {
        baseline_params(&fp);
    }
    if (!baseline) {
        bench_apply_sets(&fp);
    }
    fp.tau_max = (float)(pp.tau_max * 58.0 / 60.0); /* the margin of the default set */
    if (fx_init(&fx, &pp, &fp) != 0) {
        fprintf(stderr, "bench_variation: bad cell parameters\n");
        return -1;
    }
    fx_run(&fx, 0.05);
    fx_cmd(&fx, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, 94.2477796f, 0.0f);
    const double t0 = fx_time(&fx);
    double s2 = 0, wmin = 1e9, wmax = -1e9, pk = 0;
    long n = 0, nsat = 0;
    const double tlim = fx.fw.p.tau_max - 1e-3;
    r->t_lock = r->t_fault = -1;
    while (fx_time(&fx) - t0 < dur) {
        fx_tick(&fx);
        const double t = fx_time(&fx) - t0;
        const double tq = fmax(fabs((double)fx.fw.tau[0]), fabs((double)fx.fw.tau[1]));
        r->tau_peak = fmax(r->tau_peak, tq);
        nsat += tq >= tlim;
        if (g_trace && !baseline) {
            trace_row(&fx, t);
        }
        if (r->t_lock < 0 && fx.fw.state == VP_ST_LOCKED) {
            r->t_lock = t;
        }
        if (r->t_fault < 0 && fx.fw.state == VP_ST_FAULT) {
            r->t_fault = t;
        }
        const int in = baseline ? t >= dur - 3.0 : r->t_lock >= 0 && fx.fw.state == VP_ST_LOCKED;
        if (in) {
            const double e = fx_gamma_true_err_deg(&fx, 0.0);
            s2 += e * e;
            n++;
            pk = fmax(pk, fabs(e));
            wmin = fmin(wmin, fx.omega_true[VP_CH3]);
            wmax = fmax(wmax, fx.omega_true[VP_CH3]);
        }
    }
    if (baseline) {
        r->base_rms = n ? sqrt(s2 / (double)n) : NAN;
        r->base_peak = n ? pk : NAN;
        r->base_state = fx.fw.state;
        r->base_fault = fx.fw.fault;
        r->base_tau_peak = r->tau_peak;
        r->base_t_sat = (double)nsat * 1e-3;
        return 0;
    }
    r->rms = n ? sqrt(s2 / (double)n) : NAN;
    r->peak = n ? pk : NAN;
    r->w_pp = n ? wmax - wmin : NAN;
    r->t_sat = (double)nsat * 1e-3;
    r->state = fx.fw.state;
    r->fault = fx.fw.fault;
    /* drives safe: the controller commands zero and the plant's drives got zero, disabled */
    r->drives_off = fx.fw.tau[0] == 0.0f && fx.fw.tau[1] == 0.0f && fx.torque_seen &&
                    fx.torque.flags == 0 && fx.torque.cnm[0] == 0 && fx.torque.cnm[1] == 0;
    if (fx.fw.fault == VP_FLT_TORQUE_LIMIT && fx.emcy.vp_fault == VP_FLT_TORQUE_LIMIT) {
        vp_tlim_info_t ti;
        vp_tlim_info_unpack(fx.emcy.info, &ti);
        r->tlim_drive = ti.drive;
        r->tlim_lack_nm = ti.lack_nm;
        r->tlim_dur_s = ti.duration_s;
    }
    return 0;
}

static int run(const cell_t *c, int with_baseline, double dur, result_t *r)
{
    memset(r, 0, sizeof *r);
    vp_params_t pp;
    plant_of(c, &pp);
    r->tau_drive = pp.tau_max;
    r->tau_fw = (float)(pp.tau_max * 58.0 / 60.0);
    r->base_rms = r->base_peak = NAN;
    if (need(c, r->tau_fw, r) != 0 || run_one(c, 0, dur, r) != 0) {
        return -1;
    }
    if (with_baseline) {
        result_t b = *r;
        b.tau_peak = 0.0;
        if (run_one(c, 1, dur, &b) != 0) {
            return -1;
        }
        r->base_rms = b.base_rms;
        r->base_peak = b.base_peak;
        r->base_state = b.base_state;
        r->base_fault = b.base_fault;
        r->base_tau_peak = b.base_tau_peak;
        r->base_t_sat = b.base_t_sat;
    }
    const int held = r->t_lock >= 0 && r->t_lock <= 3.0 && r->state == VP_ST_LOCKED &&
                     r->rms <= 0.05 && r->peak <= 0.15;
    if (r->feasible) {
        r->pass = held;
    } else {
        /* the estimate neglects the loads' change with the speed ripple: a cell it calls
         * infeasible that the controller holds in spec anyway is counted apart ("held") */
        r->held = held;
        r->pass = held || (r->state == VP_ST_FAULT && r->fault == VP_FLT_TORQUE_LIMIT &&
                           r->drives_off && r->tlim_drive != 0u);
    }
    return 0;
}

static void usage(FILE *o)
{
    fprintf(o,
            "usage: bench_variation [--grid | --quick] [--no-baseline] [-j N] [--duration S]\n"
            "                       [--csv FILE] [--set NAME=VALUE ...]\n"
            "       bench_variation --cell K2F,M1F,JF,LAG_MS,COULF,LINES,TAUF\n"
            "       bench_variation --events [--starts N] [--set NAME=VALUE ...]\n"
            "The closed loop on non-nominal plants, in process (plant node + controller core).\n"
            "  --grid         every combination of the axes (k2/k3 0.8..1.2, m1 0.8..1.2, J\n"
            "                 0.75..1.25, lag 0.5..2 ms, Coulomb x1/x4, 1024..16384 lines, drive\n"
            "                 limit 1.1..2x the nominal peak load: 2430 cells) and weak drives\n"
            "                 0.6..0.9x over k2/k3 and m1 (60); default: one factor at a time\n"
            "  --quick        the grid with k2/k3 x m1 x lag x drive limit in full but only five\n"
            "                 combinations of J, Coulomb and lines (675), and the weak drives\n"
            "  --events       plant events while LOCKED (m1 + 20 %% at 10 s, k2 - 15 %% at 15 s)\n"
            "                 on the nine drives J, lag x 0.75/1/1.25 the model's: gamma peaks\n"
            "  --starts N     --events: each drive the worst of N STARTs 1/N rev apart (default\n"
            "                 8, 1..64)\n"
            "  --no-baseline  without the textbook baseline controller's run beside each cell\n"
            "  -j N           processes (default 2)\n"
            "  --duration S   simulated seconds per cell (default 6)\n"
            "  --csv FILE     one row per cell\n"
            "  --trace FILE   --cell: the controller's run tick by tick as CSV (t_s, state,\n"
            "                 gamma error from the truth and as estimated deg, torque commands\n"
            "                 and their AFC parts N m, master speed rad/s, stiff and soft factor,\n"
            "                 stiff episodes)\n"
            "  --set NAME=VALUE  a controller parameter (fw_params.def) for the design's runs,\n"
            "                 e.g. the earlier behaviour of a feature (repeatable, up to 16)\n"
            "  --cell K2F,M1F,JF,LAG_MS,COULF,LINES,TAUF   one cell only (TAUF: drive limit\n"
            "                 as a multiple of the nominal peak load 48.2 N m, 0: 60 N m)\n"
            "Feasible: with ideal drives at 15 Hz and gamma 0, the command difference that\n"
            "delivers tau2 - tau3 = d(t) through the drive lag, d + lag d', stays within\n"
            "2 tau_max (need_c; else why: diff), and the mean load fits what is left to the\n"
            "common part (mean_lo..mean_hi; else why: mean).\n"
            "Pass: a feasible cell locks within 3 s with gamma RMS <= 0.05 deg and peak\n"
            "<= 0.15 deg while LOCKED; an infeasible one ends in FAULT TORQUE_LIMIT, its EMCY\n"
            "naming the drive, with zero torque commanded and the drives disabled.\n");
}

/* 0 ok, 1 --help shown, 2 bad option (message printed) */
static int parse_args(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->baseline = 1;
    o->jobs = 2;
    o->dur = 6.0;
    o->starts = 8;
    for (int i = 1; i < argc; i++) {
        char *end = NULL;
        if (strcmp(argv[i], "--grid") == 0) {
            o->grid = 1;
        } else if (strcmp(argv[i], "--quick") == 0) {
            o->grid = o->quick = 1;
        } else if (strcmp(argv[i], "--events") == 0) {
            o->events = 1;
        } else if (strcmp(argv[i], "--starts") == 0 && i + 1 < argc) {
            o->starts = (int)strtol(argv[++i], &end, 10);
            o->starts = *end == '\0' ? o->starts : 0; /* refused below */
        } else if (strcmp(argv[i], "--no-baseline") == 0) {
            o->baseline = 0;
        } else if (strcmp(argv[i], "-j") == 0 && i + 1 < argc) {
            o->jobs = (int)strtol(argv[++i], &end, 10);
            o->jobs = *end == '\0' ? o->jobs : 0; /* refused below */
        } else if (strcmp(argv[i], "--duration") == 0 && i + 1 < argc) {
            o->dur = strtod(argv[++i], &end);
            o->dur = *end == '\0' ? o->dur : -1.0;
        } else if (strcmp(argv[i], "--set") == 0 && i + 1 < argc) {
            if (add_set(argv[++i]) != 0) {
                return 2;
            }
        } else if (strcmp(argv[i], "--trace") == 0 && i + 1 < argc) {
            o->trace = argv[++i];
        } else if (strcmp(argv[i], "--csv") == 0 && i + 1 < argc) {
            o->csv = argv[++i];
        } else if (strcmp(argv[i], "--cell") == 0 && i + 1 < argc) {
            if (parse_cell(argv[++i], &o->one) != 0) {
                fprintf(stderr,
                        "bench_variation: --cell '%s': K2F,M1F,JF,LAG_MS,COULF,LINES,TAUF\n",
                        argv[i]);
                return 2;
            }
            o->have_one = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return 1;
        } else {
            fprintf(stderr, "bench_variation: unknown option '%s' (see --help)\n", argv[i]);
            return 2;
        }
    }
    if (o->jobs < 1 || o->jobs > 64 || !(o->dur >= 4.0 && o->dur <= 600.0) || o->starts < 1 ||
        o->starts > 64) {
        fprintf(stderr, "bench_variation: -j 1..64, --duration 4..600, --starts 1..64\n");
        return 2;
    }
    return 0;
}

/* every cell in o->jobs processes (worker w runs cells w, w + jobs, ...), results through a
 * shared file; 0 ok */
static int run_cells(const cell_t *cells, size_t n, const opts_t *o, result_t *res)
{
    char tmpl[] = "/tmp/bench_variation.XXXXXX";
    int fd = mkstemp(tmpl);
    if (fd < 0) {
        perror("mkstemp");
        return 1;
    }
    unlink(tmpl);
    if (ftruncate(fd, (off_t)(n * sizeof(result_t))) != 0) {
        perror("ftruncate");
        close(fd);
        return 1;
    }
    for (int w = 0; w < o->jobs; w++) {
        pid_t pid = fork();
        if (pid == 0) {
            for (size_t i = (size_t)w; i < n; i += (size_t)o->jobs) {
                result_t r;
                if (run(&cells[i], o->baseline, o->dur, &r) != 0 ||
                    pwrite(fd, &r, sizeof r, (off_t)(i * sizeof r)) != (ssize_t)sizeof r) {
                    _exit(1);
                }
            }
            _exit(g_trace && fflush(g_trace) != 0 ? 1 : 0);
        }
        if (pid < 0) {
            perror("fork");
            close(fd);
            return 1;
        }
    }
    int bad = 0, st;
    while (wait(&st) > 0) {
        bad |= !WIFEXITED(st) || WEXITSTATUS(st) != 0;
    }
    if (bad || pread(fd, res, n * sizeof(result_t), 0) != (ssize_t)(n * sizeof(result_t))) {
        fprintf(stderr, "bench_variation: a worker failed\n");
        close(fd);
        return 1;
    }
    close(fd);
    return 0;
}

int main(int argc, char **argv)
{
    opts_t o;
    int rc = parse_args(argc, argv, &o);
    if (rc != 0) {
        return rc == 1 ? 0 : 2;
    }
    if (o.trace && !o.have_one) {
        fprintf(stderr, "bench_variation: --trace goes with --cell\n");
        return 2;
    }
    if (o.trace) {
        g_trace = fopen(o.trace, "w");
        if (!g_trace) {
            fprintf(stderr, "bench_variation: --trace %s: %s\n", o.trace, strerror(errno));
            return 2;
        }
        fputs("t_s,state,gerr_true_deg,gerr_est_deg,tau2_nm,tau3_nm,ff2_nm,ff3_nm,w3_rad_s,"
              "stiff,soft,episodes\n",
              g_trace);
        fflush(g_trace);
    }
    if (o.events) {
        return run_events(o.starts);
    }
    static cell_t cells[4096];
    static result_t res[4096];
    size_t n = 1;
    if (o.have_one) {
        cells[0] = o.one;
    } else {
        n = make_cells(o.grid, o.quick, cells, sizeof cells / sizeof cells[0]);
    }
    rc = run_cells(cells, n, &o, res) != 0 ? 1 : report(cells, res, n, &o);
    if (g_trace && fclose(g_trace) != 0) {
        fprintf(stderr, "bench_variation: --trace %s: %s\n", o.trace, strerror(errno));
        rc = rc ? rc : 1;
    }
    return rc;
}
