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
#include "fx.h"
#include "vp/vpmath.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define NOMINAL_PEAK_LOAD 48.2 /* N m, crank 2 with ideal drives on the nominal plant */

typedef struct {
    double k2f;     /* k2 = k2f k3 */
    double m1f;     /* m1 factor */
    double Jf;      /* plant drive inertia factor (the controller assumes the nominal J) */
    double lag;     /* plant current-loop lag s (the controller assumes 1 ms) */
    double coulf;   /* Coulomb friction factor */
    unsigned lines; /* encoder lines */
    double tauf;    /* drive torque limit = tauf x NOMINAL_PEAK_LOAD (0: the nominal 60 N m) */
} cell_t;

typedef struct {
    double need_d, need_sum; /* N m: max |tau2 - tau3|, mean(tau2 + tau3), ideal drives */
    double need_cmd;         /* N m: max |d + lag d'|, the command difference through the lag */
    double tau_drive;        /* drive limit N m */
    double tau_fw;           /* controller's limit N m */
    double t_lock;           /* s after START, < 0: never */
    double rms, peak;
    double tau_peak, t_sat, w_pp;
    double base_rms, base_peak; /* baseline controller: the last 3 s, whatever its state */
    int feasible, drives_off, pass;
    uint8_t state, fault, base_fault;
} result_t;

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
    char err[160];
    if (vp_plant_init(&pl, &pp, err, sizeof err) != 0) {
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
    const double cmean = (r->need_sum - dsum / (double)n) / 2.0;
    r->feasible = cmax <= 2.0 * T && cmean >= lo / (double)n && cmean <= hi / (double)n;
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
    r->t_lock = -1;
    while (fx_time(&fx) - t0 < dur) {
        fx_tick(&fx);
        const double t = fx_time(&fx) - t0;
        const double tq = fmax(fabs((double)fx.fw.tau[0]), fabs((double)fx.fw.tau[1]));
        r->tau_peak = fmax(r->tau_peak, tq);
        nsat += tq >= tlim;
        if (r->t_lock < 0 && fx.fw.state == VP_ST_LOCKED) {
            r->t_lock = t;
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
        r->base_fault = fx.fw.fault;
        return 0;
    }
    r->rms = n ? sqrt(s2 / (double)n) : NAN;
    r->peak = n ? pk : NAN;
    r->w_pp = n ? wmax - wmin : NAN;
    r->t_sat = (double)nsat * 1e-3;
    r->state = fx.fw.state;
    r->fault = fx.fw.fault;
    r->drives_off = fx.fw.tau[0] == 0.0f && fx.fw.tau[1] == 0.0f;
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
        if (run_one(c, 1, dur, &b) != 0) {
            return -1;
        }
        r->base_rms = b.base_rms;
        r->base_peak = b.base_peak;
        r->base_fault = b.base_fault;
    }
    if (r->feasible) {
        r->pass = r->t_lock >= 0 && r->t_lock <= 3.0 && r->state == VP_ST_LOCKED &&
                  r->rms <= 0.05 && r->peak <= 0.15;
    } else {
        r->pass = r->state == VP_ST_FAULT && r->fault == VP_FLT_TORQUE_LIMIT && r->drives_off;
    }
    return 0;
}

static void usage(FILE *o)
{
    fprintf(o,
            "usage: bench_variation [--grid] [--no-baseline] [-j N] [--duration S] [--csv FILE]\n"
            "       bench_variation --cell K2F,M1F,JF,LAG_MS,COULF,LINES,TAUF\n"
            "The closed loop on non-nominal plants, in process (plant node + controller core).\n"
            "  --grid         the full grid (2430 cells); default: one factor at a time\n"
            "  --no-baseline  without the textbook baseline controller's run beside each cell\n"
            "  -j N           processes (default 2)\n"
            "  --duration S   simulated seconds per cell (default 6)\n"
            "  --csv FILE     one row per cell\n"
            "  --cell K2F,M1F,JF,LAG_MS,COULF,LINES,TAUF   one cell only (TAUF: drive limit\n"
            "                 as a multiple of the nominal peak load 48.2 N m, 0: 60 N m)\n"
            "Feasible: with ideal drives at 15 Hz and gamma 0, the command difference that\n"
            "delivers tau2 - tau3 = d(t) through the drive lag, d + lag d', stays within\n"
            "2 tau_max (need_c), and the mean load fits what is left to the common part.\n"
            "Pass: a feasible cell locks within 3 s with gamma RMS <= 0.05 deg and peak\n"
            "<= 0.15 deg while LOCKED; an infeasible one ends in FAULT TORQUE_LIMIT with\n"
            "zero torque.\n");
}

/* "K2F,M1F,JF,LAG_MS,COULF,LINES,TAUF": one cell (TAUF 0: the nominal 60 N m drives) */
static int parse_cell(const char *s, cell_t *c)
{
    double v[7];
    const char *q = s;
    for (int k = 0; k < 7; k++) {
        char *end;
        v[k] = strtod(q, &end);
        if (end == q || (k < 6 && *end != ',') || (k == 6 && *end != '\0')) {
            return -1;
        }
        q = end + 1;
    }
    if (!(v[0] > 0 && v[1] > 0 && v[2] > 0 && v[3] >= 0 && v[4] >= 0 && v[5] >= 1 && v[6] >= 0)) {
        return -1;
    }
    *c = (cell_t){v[0], v[1], v[2], v[3] * 1e-3, v[4], (unsigned)v[5], v[6]};
    return 0;
}

static size_t make_cells(int grid, cell_t *out, size_t cap)
{
    static const double k2[] = {0.8, 0.9, 1.0, 1.1, 1.2}, m1[] = {0.8, 1.0, 1.2},
                        J[] = {0.75, 1.0, 1.25}, lag[] = {0.5e-3, 1e-3, 2e-3}, cf[] = {1, 4},
                        tf[] = {1.1, 1.5, 2.0};
    static const unsigned ln[] = {1024, 4096, 16384};
    const cell_t nom = {1.0, 1.0, 1.0, 1e-3, 1.0, 4096, 0};
    size_t n = 0;
#define NA(a) (sizeof(a) / sizeof((a)[0]))
    if (grid) {
        /* every combination, the last factor fastest (mixed-radix count) */
        const size_t dims[7] = {NA(k2), NA(m1), NA(J), NA(lag), NA(cf), NA(ln), NA(tf)};
        size_t total = 1;
        for (int k = 0; k < 7; k++) {
            total *= dims[k];
        }
        for (size_t i = 0; i < total && i < cap; i++) {
            size_t ix[7], r = i;
            for (int k = 6; k >= 0; k--) {
                ix[k] = r % dims[k];
                r /= dims[k];
            }
            out[i] = (cell_t){k2[ix[0]], m1[ix[1]], J[ix[2]], lag[ix[3]],
                              cf[ix[4]], ln[ix[5]], tf[ix[6]]};
        }
        n = total;
        return n;
    }
    /* one factor at a time around the nominal cell, then the hard case */
    out[n++] = nom;
    for (size_t i = 0; i < NA(k2); i++) {
        out[n] = nom, out[n++].k2f = k2[i];
    }
    for (size_t i = 0; i < NA(m1); i++) {
        out[n] = nom, out[n++].m1f = m1[i];
    }
    for (size_t i = 0; i < NA(J); i++) {
        out[n] = nom, out[n++].Jf = J[i];
    }
    for (size_t i = 0; i < NA(lag); i++) {
        out[n] = nom, out[n++].lag = lag[i];
    }
    out[n] = nom, out[n++].coulf = 4;
    for (size_t i = 0; i < NA(ln); i++) {
        out[n] = nom, out[n++].lines = ln[i];
    }
    for (size_t i = 0; i < NA(tf); i++) {
        out[n] = nom, out[n++].tauf = tf[i];
    }
    /* the hard cell; the tightest grid corner */
    out[n] = nom, out[n].k2f = 0.85, out[n++].m1f = 1.2;
    out[n] = nom, out[n].k2f = 0.8, out[n].m1f = 1.2, out[n++].tauf = 1.1;
    /* below the grid: drives weaker than the load, where the diagnostic has to speak */
    static const double weak[] = {0.9, 0.8, 0.7, 0.6};
    for (size_t i = 0; i < NA(weak); i++) {
        out[n] = nom, out[n++].tauf = weak[i];
    }
    out[n] = nom, out[n].k2f = 0.8, out[n++].tauf = 0.9;
    out[n] = nom, out[n].k2f = 0.85, out[n].m1f = 1.2, out[n++].tauf = 0.8;
#undef NA
    return n;
}

static void row(FILE *o, const cell_t *c, const result_t *r)
{
    fprintf(o,
            "%5.2f %5.2f %5.2f %4.1f %3.0f %6u %5.1f | %6.1f %6.1f %6.1f %-3s | %6.3f %7.4f %7.4f "
            "%6.1f %5.2f %5.2f %-7s %-12s | %7.4f %7.4f | %s\n",
            c->k2f, c->m1f, c->Jf, c->lag * 1e3, c->coulf, c->lines, r->tau_drive, r->need_d,
            r->need_cmd, 2.0 * r->tau_fw, r->feasible ? "yes" : "NO", r->t_lock, r->rms, r->peak,
            r->tau_peak, r->t_sat, r->w_pp, vp_state_str(r->state), vp_fault_str(r->fault),
            r->base_rms, r->base_peak, r->pass ? "pass" : "FAIL");
}

typedef struct {
    int grid, baseline, jobs;
    double dur;
    const char *csv;
    cell_t one;
    int have_one;
} opts_t;

/* 0 ok, 1 --help shown, 2 bad option (message printed) */
static int parse_args(int argc, char **argv, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->baseline = 1;
    o->jobs = 2;
    o->dur = 6.0;
    for (int i = 1; i < argc; i++) {
        char *end = NULL;
        if (strcmp(argv[i], "--grid") == 0) {
            o->grid = 1;
        } else if (strcmp(argv[i], "--no-baseline") == 0) {
            o->baseline = 0;
        } else if (strcmp(argv[i], "-j") == 0 && i + 1 < argc) {
            o->jobs = (int)strtol(argv[++i], &end, 10);
            o->jobs = *end == '\0' ? o->jobs : 0; /* refused below */
        } else if (strcmp(argv[i], "--duration") == 0 && i + 1 < argc) {
            o->dur = strtod(argv[++i], &end);
            o->dur = *end == '\0' ? o->dur : -1.0;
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
    if (o->jobs < 1 || o->jobs > 64 || !(o->dur >= 4.0 && o->dur <= 600.0)) {
        fprintf(stderr, "bench_variation: -j 1..64, --duration 4..600\n");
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
            _exit(0);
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

static void csv_row(FILE *co, const cell_t *c, const result_t *r)
{
    fprintf(co,
            "%g,%g,%g,%g,%g,%u,%.2f,%.2f,%.2f,%.2f,%d,%.3f,%.5f,%.5f,%.2f,%.3f,%.3f,%s,%s,%.5f,"
            "%.5f,%d\n",
            c->k2f, c->m1f, c->Jf, c->lag * 1e3, c->coulf, c->lines, r->tau_drive, r->need_d,
            r->need_cmd, 2.0 * r->tau_fw, r->feasible, r->t_lock, r->rms, r->peak, r->tau_peak,
            r->t_sat, r->w_pp, vp_state_str(r->state), vp_fault_str(r->fault), r->base_rms,
            r->base_peak, r->pass);
}

/* the table (the grid: failures only) and the summary; 0 ok, 2 the CSV cannot be written */
static int report(const cell_t *cells, const result_t *res, size_t n, const opts_t *o)
{
    FILE *co = o->csv ? fopen(o->csv, "w") : NULL;
    if (o->csv && !co) {
        fprintf(stderr, "bench_variation: %s: %s\n", o->csv, strerror(errno));
        return 2;
    }
    printf(
        "bench_variation: %zu cells, %.0f s each from rest to 15 Hz, gamma 0; gamma errors from "
        "the plant's truth\n  phase+AFC (defaults): time to LOCKED, RMS / peak while LOCKED from "
        "the lock instant, peak torque,\n  time at the limit, master speed p-p, end state; "
        "baseline (textbook PID pair, bench_fw's tuning):\n  RMS / peak over the last 3 s\n",
        n, o->dur);
    if (!o->grid) {
        printf("k2/k3    m1     J  lag Cf  lines  tauD | need_d need_c   2tau feas | lock_s     "
               "rms    peak tau_pk sat_s  w_pp state   fault        | b_rms  b_peak  | verdict\n");
    }
    if (co) {
        fprintf(co,
                "k2f,m1f,Jf,lag_ms,coulf,lines,tau_drive,need_d,need_cmd,two_tau,feasible,t_lock,"
                "rms_deg,peak_deg,tau_peak,t_sat,w_pp,state,fault,base_rms_deg,base_peak_deg,"
                "pass\n");
    }
    unsigned nf = 0, nfp = 0, ni = 0, nip = 0;
    double worst_rms = 0, worst_peak = 0, worst_lock = 0, base_rms = 0, base_peak = 0;
    for (size_t i = 0; i < n; i++) {
        const result_t *r = &res[i];
        if (!o->grid || !r->pass) {
            row(stdout, &cells[i], r);
        }
        if (co) {
            csv_row(co, &cells[i], r);
        }
        if (!r->feasible) {
            ni++;
            nip += (unsigned)r->pass;
            continue;
        }
        nf++;
        nfp += (unsigned)r->pass;
        if (r->t_lock >= 0) {
            worst_rms = fmax(worst_rms, r->rms);
            worst_peak = fmax(worst_peak, r->peak);
            worst_lock = fmax(worst_lock, r->t_lock);
        }
        if (o->baseline && isfinite(r->base_rms)) {
            base_rms = fmax(base_rms, r->base_rms);
            base_peak = fmax(base_peak, r->base_peak);
        }
    }
    if (co) {
        fclose(co);
    }
    printf("feasible cells: %u, passed %u (worst while locked: lock %.3f s, RMS %.4f deg, peak "
           "%.4f deg)\ninfeasible cells (no split of 2 tau_max carries d + lag d', or the mean "
           "load): %u, ended in FAULT TORQUE_LIMIT with zero torque: %u\n",
           nf, nfp, worst_lock, worst_rms, worst_peak, ni, nip);
    if (o->baseline) {
        printf("baseline on the feasible cells, last 3 s: worst RMS %.4f deg, peak %.4f deg\n",
               base_rms, base_peak);
    }
    return 0;
}

int main(int argc, char **argv)
{
    opts_t o;
    int rc = parse_args(argc, argv, &o);
    if (rc != 0) {
        return rc == 1 ? 0 : 2;
    }
    static cell_t cells[4096];
    static result_t res[4096];
    size_t n = 1;
    if (o.have_one) {
        cells[0] = o.one;
    } else {
        n = make_cells(o.grid, cells, sizeof cells / sizeof cells[0]);
    }
    if (run_cells(cells, n, &o, res) != 0) {
        return 1;
    }
    return report(cells, res, n, &o);
}
