/* vp-sim: open-loop scenarios of the vibrophase plant, CSV log and JSON orbit summary. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hal/cli.h"
#include "hal/clock.h"
#include "params_load.h"
#include "vp/freq.h"
#include "vp/model.h"
#include "vp/vpmath.h"

#define PROG "vp-sim"
#define RAD2DEG (180.0 / VP_PI)

typedef struct {
    double duration;
    long csv_every;
    int periods;
    const char *csv;
    int summary;
    const char *preset;
    int print_ini;
    int quiet;
} simopt_t;

static void usage(FILE *f)
{
    fprintf(
        f,
        "usage: vp-sim [options]\n"
        "Open-loop scenarios of the vibrophase plant (Eq. 1, 3, 4 + crank drives + sensors).\n"
        "Parameters are applied in this order: defaults, --config, --preset, then the other\n"
        "options in command-line order (later wins).\n\n"
        "  --config FILE.ini    read parameters (keys as in --list-params; [drive] x = y is\n"
        "                       drive.x; [sim] duration/csv_every/periods; [event] N = t key v)\n"
        "  --preset NAME        Fig. 2 setting (see --list-presets)\n"
        "  --set KEY=VALUE      set any parameter (repeatable), e.g. --set m1=60\n"
        "  --duration S         simulated time in s (default 10)\n"
        "  --drive MODE         ideal (phi = w t + phi0 imposed) | torque | speed\n"
        "  --torque NM          torque command at each crank, N m (implies --drive torque)\n"
        "  --speed HZ           speed-loop reference, Hz (implies --drive speed)\n"
        "  --csv FILE           write every state and sensor per I/O period (- = stdout)\n"
        "  --csv-every N        write every N-th I/O period (default 1)\n"
        "  --periods N          crank periods analysed at the end for the summary (default 10)\n"
        "  --summary            print one JSON line with the steady-state orbit (time domain\n"
        "                       over the last --periods and the frequency-domain solution)\n"
        "  --seed N             sensor noise seed\n"
        "  --event \"T KEY VAL\"  at time T s set KEY = VAL (repeatable, up to 16)\n"
        "  --list-presets       list presets and exit\n"
        "  --list-params        list every parameter with unit, default, range and meaning, and "
        "exit\n"
        "  --params-md          the same as the Markdown table of plant/README.md, and exit\n"
        "  --print-ini          print the effective parameters as an INI file and exit\n"
        "  -q, --quiet          no summary line on stderr at the end\n"
        "  --help               this text\n\n"
        "At the end one line on stderr says what was simulated (unless -q).\n"
        "Exit status: 0 ok, 2 bad option or parameter, 1 I/O error.\n\n"
        "Presets:\n");
    vp_params_print_presets(f);
    fprintf(f, "\nParameters (--set KEY=VALUE or INI):\n");
    vp_params_print_help(f);
}

static int bad(const char *msg)
{
    char m[512];
    snprintf(m, sizeof m, "%s", msg);
    vp_params_msg_printable(m, sizeof m); /* binary input is quoted, not echoed raw */
    fprintf(stderr, PROG ": %s\n", m);
    return 2;
}

/* [sim] in an INI file: vp-sim's own run options */
static int sim_section(void *user, const char *name, const char *value, char *err, size_t errlen)
{
    simopt_t *o = user;
    char *end;
    errno = 0;
    if (!strcmp(name, "duration")) {
        o->duration = strtod(value, &end);
    } else if (!strcmp(name, "csv_every") || !strcmp(name, "periods")) {
        const long v = strtol(value, &end, 10);
        const long max = !strcmp(name, "periods") ? 100000L : 1000000000L;
        if (end != value && !*end && (errno == ERANGE || v < 1 || v > max)) {
            snprintf(err, errlen, "[sim] %s = %s is out of range: must be 1..%ld", name, value,
                     max);
            return -1;
        }
        if (!strcmp(name, "periods")) {
            o->periods = (int)v;
        } else {
            o->csv_every = v;
        }
    } else {
        snprintf(err, errlen, "[sim] unknown key \"%s\"", name);
        return -1;
    }
    if (end == value || *end) {
        snprintf(err, errlen, "[sim] %s: \"%s\" is not a number", name, value);
        return -1;
    }
    return 0;
}

static void print_ini(FILE *f, const vp_params_t *p, const simopt_t *o)
{
    vp_params_print_ini(f, p);
    fprintf(f, "\n[sim]\nduration     = %-14g ; [s] simulated time\n", o->duration);
    fprintf(f, "csv_every    = %-14ld ; [-] CSV row every N I/O periods\n", o->csv_every);
    fprintf(f, "periods      = %-14d ; [-] crank periods analysed for --summary\n", o->periods);
    vp_params_print_ini_events(f, p);
}

/* ---- run ---- */
typedef struct {
    int active;
    size_t n, cap;
    double *x, *y;
    vp_fourier_t f;
    double phi0_ref, w_sum, t0, phi3_0;
} analysis_t;

static void observe(const vp_plant_t *pl, void *ctx)
{
    analysis_t *a = ctx;
    if (!a->active || a->n >= a->cap) {
        return;
    }
    vp_truth_t t;
    vp_plant_truth(pl, &t);
    if (a->n == 0) {
        a->t0 = t.t;
        a->phi3_0 = t.phi[VP_CH3];
    }
    vp_fourier_add(&a->f, t.phi[VP_CH3] - a->phi0_ref, t.x1, t.y1, 1.0);
    a->x[a->n] = t.x1;
    a->y[a->n] = t.y1;
    a->n++;
    a->w_sum = (t.phi[VP_CH3] - a->phi3_0) / fmax(t.t - a->t0, 1e-12);
}

static void csv_header(FILE *f)
{
    fprintf(f,
            "t[s],x1[m],y1[m],u2[m],u3[m],vx1[m/s],vy1[m/s],vu2[m/s],vu3[m/s],ax1[m/s2],ay1[m/s2],"
            "phi2[rad],phi3[rad],w2[rad/s],w3[rad/s],tau_cmd2[Nm],tau_cmd3[Nm],tau_motor2[Nm],"
            "tau_motor3[Nm],tau_load2[Nm],tau_load3[Nm],tau_fric2[Nm],tau_fric3[Nm],F2[N],F3[N],"
            "s2[m],s3[m],p_link2[W],p_link3[W],enc2[counts],enc3[counts],index2[-],index3[-],"
            "acc_x_raw[lsb],acc_y_raw[lsb],acc_new[-],acc_sat[-],acc_x[g],acc_y[g],disp_x[m],"
            "disp_y[m]\n");
}

static void csv_row(FILE *f, const vp_truth_t *t, const vp_sensors_t *s, double lsb)
{
    fprintf(f,
            "%.7f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.12g,%.12g,%.9g,%.9g,%.6g,"
            "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.7g,%.7g,%.9g,%.9g,%.7g,%.7g,%lu,%lu,%u,%u,%d,%d,"
            "%u,%u,%.6g,%.6g,%.9g,%.9g\n",
            t->t, t->x1, t->y1, t->u2, t->u3, t->vx1, t->vy1, t->vu2, t->vu3, t->ax1, t->ay1,
            t->phi[0], t->phi[1], t->dphi[0], t->dphi[1], t->tau_cmd[0], t->tau_cmd[1],
            t->tau_motor[0], t->tau_motor[1], t->tau_load[0], t->tau_load[1], t->tau_fric[0],
            t->tau_fric[1], t->F[0], t->F[1], t->s[0], t->s[1], t->p_link[0], t->p_link[1],
            (unsigned long)s->enc_count[0], (unsigned long)s->enc_count[1], s->enc_index[0],
            s->enc_index[1], s->acc_raw[0], s->acc_raw[1], s->acc_new, s->acc_sat,
            s->acc_raw[0] * lsb, s->acc_raw[1] * lsb, s->disp[0], s->disp[1]);
}

static void json_orbit(FILE *f, const char *name, const vp_freq_orbit_t *o)
{
    /* Delta is undefined when X or Y vanishes (a line along an axis): null, not noise */
    char delta[32] = "null";
    if (fmin(o->X, o->Y) > 1e-6 * fmax(o->X, o->Y)) {
        snprintf(delta, sizeof delta, "%.4f", o->Delta * RAD2DEG);
    }
    fprintf(f,
            "\"%s\":{\"X_mm\":%.6f,\"Y_mm\":%.6f,\"Delta_deg\":%s,\"ptp_x_mm\":%.6f,"
            "\"ptp_y_mm\":%.6f,\"major_deg\":%.4f,\"axis_ratio\":%.6f,\"psi_deg\":%.4f,"
            "\"rho\":%.6f}", /* -1: X ~ 0 */
            name, o->X * 1e3, o->Y * 1e3, delta, o->ptp_x * 1e3, o->ptp_y * 1e3,
            o->major_angle * RAD2DEG, o->axis_ratio, o->psi * RAD2DEG,
            (isfinite(o->rho) && o->rho < 1e6) ? o->rho : -1.0);
}

/* ---- command line: four passes over the options (getopt_long, re-initialised) ---- */
enum {
    O_CONFIG = 256,
    O_PRESET,
    O_SET,
    O_DURATION,
    O_DRIVE,
    O_TORQUE,
    O_SPEED,
    O_CSV,
    O_CSVE,
    O_PERIODS,
    O_SUMMARY,
    O_SEED,
    O_EVENT,
    O_LPRE,
    O_LPAR,
    O_MD,
    O_PRINT,
    O_HELP,
    O_QUIET
};
static const struct option sim_lo[] = {
    {"config", required_argument, 0, O_CONFIG},  {"preset", required_argument, 0, O_PRESET},
    {"set", required_argument, 0, O_SET},        {"duration", required_argument, 0, O_DURATION},
    {"drive", required_argument, 0, O_DRIVE},    {"torque", required_argument, 0, O_TORQUE},
    {"speed", required_argument, 0, O_SPEED},    {"csv", required_argument, 0, O_CSV},
    {"csv-every", required_argument, 0, O_CSVE}, {"periods", required_argument, 0, O_PERIODS},
    {"summary", no_argument, 0, O_SUMMARY},      {"seed", required_argument, 0, O_SEED},
    {"event", required_argument, 0, O_EVENT},    {"list-presets", no_argument, 0, O_LPRE},
    {"list-params", no_argument, 0, O_LPAR},     {"params-md", no_argument, 0, O_MD},
    {"print-ini", no_argument, 0, O_PRINT},      {"help", no_argument, 0, O_HELP},
    {"quiet", no_argument, 0, O_QUIET},          {0, 0, 0, 0}};

/* pass 1: the options that print and exit; 1 printed, 0 none */
static int pass_print(int c, const vp_params_t *p)
{
    switch (c) {
    case O_HELP:
    case 'h':
        usage(stdout);
        return 1;
    case O_LPRE: {
        size_t n;
        const vp_preset_t *ps = vp_params_presets(&n);
        for (size_t i = 0; i < n; i++) {
            printf("%-18s %s\n", ps[i].name, ps[i].description);
        }
        return 1;
    }
    case O_LPAR:
        vp_params_print_list(stdout, p);
        return 1;
    case O_MD:
        vp_params_print_markdown(stdout);
        return 1;
    default:
        return 0;
    }
}

static int set_param(vp_params_t *p, const char *k, const char *v)
{
    char err[300];
    return vp_params_set(p, k, v, err, sizeof err) ? bad(err) : 0;
}

static int set_kv(vp_params_t *p, const char *kv)
{
    const char *eq = strchr(kv, '=');
    char key[128];
    if (!eq) {
        return bad("--set expects KEY=VALUE");
    }
    snprintf(key, sizeof key, "%.*s", (int)(eq - kv), kv);
    return set_param(p, key, eq + 1);
}

/* a number option of pass 4; 0 ok, 2 bad */
static int number_option(simopt_t *o, int c, const char *v)
{
    char *end;
    if (c == O_DURATION) {
        o->duration = strtod(v, &end);
        if (end == v || *end || isnan(o->duration)) {
            char err[160];
            snprintf(err, sizeof err, "--duration \"%s\" is not a number (seconds)", v);
            return bad(err);
        }
        if (!isfinite(o->duration) || o->duration <= 0 || o->duration > 1e7) {
            return bad("--duration must be > 0 and <= 1e7 s");
        }
    } else if (c == O_CSVE) {
        errno = 0;
        o->csv_every = strtol(v, &end, 10);
        if (end == v || *end || errno || o->csv_every < 1 || o->csv_every > 1000000000L) {
            return bad("--csv-every must be an integer 1..1000000000");
        }
    } else {
        errno = 0;
        const long np = strtol(v, &end, 10);
        o->periods = np >= 1 && np <= 100000 ? (int)np : 0;
        if (end == v || *end || errno || o->periods == 0) {
            return bad("--periods must be 1..100000");
        }
    }
    return 0;
}

/* pass 4: everything but --config and --preset, in command-line order; 0 ok, 2 bad */
static int pass_rest(int c, const char *v, vp_params_t *p, simopt_t *o)
{
    int r;
    switch (c) {
    case O_SET:
        return set_kv(p, v);
    case O_DURATION:
    case O_CSVE:
    case O_PERIODS:
        return number_option(o, c, v);
    case O_DRIVE:
        return set_param(p, "drive.mode", v);
    case O_TORQUE:
        r = set_param(p, "drive.torque", v);
        return r ? r : set_param(p, "drive.mode", "torque");
    case O_SPEED:
        r = set_param(p, "drive.speed_hz", v);
        return r ? r : set_param(p, "drive.mode", "speed");
    case O_CSV:
        o->csv = v;
        return 0;
    case O_SUMMARY:
        o->summary = 1;
        return 0;
    case O_SEED:
        return set_param(p, "seed", v);
    case O_EVENT:
        return set_param(p, "event", v);
    case O_PRINT:
        o->print_ini = 1;
        return 0;
    case O_QUIET:
    case 'q':
        o->quiet = 1;
        return 0;
    default:
        return 0;
    }
}

/* one pass over argv; 0 go on, 1 done (printed), 2 bad */
static int pass(int n, int argc, char **argv, vp_params_t *p, simopt_t *o)
{
    char err[300];
    int c;
    optind = 0; /* GNU: re-initialise the scan */
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":hq", sim_lo, NULL)) != -1) {
        const char *opt = argv[optind - 1];
        if (c == '?' || c == ':') {
            if (n < 4) {
                continue;
            }
            snprintf(err, sizeof err,
                     c == ':' ? "%s needs a value" : "unknown option \"%s\" (see --help)", opt);
            return bad(err);
        }
        int r = 0;
        if (n == 1) {
            r = pass_print(c, p);
        } else if (n == 2 && c == O_CONFIG) {
            if (vp_params_load_ini_ex(p, optarg, "sim", sim_section, o, err, sizeof err)) {
                return bad(err);
            }
        } else if (n == 3 && c == O_PRESET) {
            o->preset = optarg;
            if (vp_params_preset(p, o->preset)) {
                snprintf(err, sizeof err, "unknown preset \"%s\" (see --list-presets)", optarg);
                return bad(err);
            }
        } else if (n == 4) {
            r = pass_rest(c, optarg, p, o);
        }
        if (r != 0) {
            return r;
        }
    }
    return optind < argc ? hal_cli_opt_no_operands(PROG, argc, argv, optind) : 0;
}

/* the options in their order of application, then the whole checked; 0 run, 1 done, 2 bad */
static int sim_options(int argc, char **argv, vp_params_t *p, simopt_t *o)
{
    char err[300];
    for (int n = 1; n <= 4; n++) {
        int r = pass(n, argc, argv, p, o);
        if (r != 0) {
            return r;
        }
    }
    if (o->csv_every < 1) {
        return bad("[sim] csv_every must be >= 1");
    }
    if (!(o->duration > 0) || o->duration > 1e7) {
        return bad("duration must be > 0 and <= 1e7 s");
    }
    if (o->periods < 1) {
        return bad("[sim] periods must be >= 1");
    }
    if (vp_params_validate(p, err, sizeof err)) {
        return bad(err);
    }
    if (o->print_ini) {
        print_ini(stdout, p, o);
        return 1;
    }
    return 0;
}

/* the analysis window: the last `periods` nominal crank periods at the physics rate, chosen as
 * the integer number of periods (>= periods) closest to an integer number of physics steps */
static void analysis_window(const vp_params_t *p, const simopt_t *o, long n_io, size_t *nwin,
                            long *io_win)
{
    double w_nom = p->drive_mode == VP_DRIVE_SPEED && p->speed_ref > 0 ? p->speed_ref : p->omega;
    double spp = 2 * VP_PI / w_nom / p->h, best_res = 1e9;
    int best_p = o->periods;
    for (int q = o->periods; q <= 3 * o->periods; q++) {
        double res = fabs(q * spp - floor(q * spp + 0.5));
        if (res < best_res - 1e-9) {
            best_res = res;
            best_p = q;
        }
    }
    *nwin = (size_t)llround(best_p * spp);
    long spio = lround(p->io_period / p->h);
    *io_win = (long)((*nwin + (size_t)spio - 1) / (size_t)spio);
    if (*io_win > n_io) {
        *io_win = n_io;
        *nwin = (size_t)(n_io * spio);
    }
}

static void summary(const vp_plant_t *pl, const analysis_t *an, const simopt_t *o, double wall)
{
    const vp_params_t *p = &pl->p;
    vp_freq_orbit_t td;
    memset(&td, 0, sizeof td);
    vp_fourier_result(&an->f, &td);
    vp_orbit_shape(an->x, an->y, an->n, &td);
    double w_mean = p->drive_mode == VP_DRIVE_IDEAL ? p->omega : an->w_sum;
    vp_freq_t fs;
    vp_params_t pf = pl->p; /* parameters in effect at the end (after events) */
    int frc = vp_freq_solve(&pf, w_mean, &fs);
    FILE *f = stdout;
    static const char *const dn[] = {"ideal", "torque", "speed"};
    fprintf(f, "{\"preset\":\"%s\",\"drive\":\"%s\",\"t_end_s\":%.6f,\"speed_hz\":%.6f,",
            o->preset ? o->preset : "default", dn[p->drive_mode], vp_plant_time(pl),
            w_mean / (2 * VP_PI));
    fprintf(f, "\"periods\":%.3f,", (double)an->n * p->h * w_mean / (2 * VP_PI));
    json_orbit(f, "time", &td);
    if (frc == 0) {
        fputc(',', f);
        json_orbit(f, "freq", &fs.orbit);
        fprintf(f, ",\"freq_tau_load_Nm\":[%.4f,%.4f],\"freq_p_link_W\":[%.3f,%.3f]",
                fs.tau_load_mean[0], fs.tau_load_mean[1], fs.p_link[0], fs.p_link[1]);
    }
    fprintf(f, ",\"steps_adams\":%llu,\"steps_rk4\":%llu", (unsigned long long)pl->n_ab,
            (unsigned long long)pl->n_rk4);
    fprintf(f, ",\"wall_s\":%.4f,\"realtime_x\":%.1f}\n", wall,
            wall > 0 ? vp_plant_time(pl) / wall : 0.0);
}

/* the run: I/O periods, CSV rows, the analysis window; 0 ok, 1 I/O error */
static int sim_run(vp_plant_t *pl, const simopt_t *o, FILE *csv)
{
    const vp_params_t *p = &pl->p;
    double lsb = vp_params_acc_lsb_g(p);
    long n_io = lround(o->duration / p->io_period), io_win;
    size_t nwin;
    analysis_window(p, o, n_io, &nwin, &io_win);
    static analysis_t an;
    if (o->summary) {
        an.cap = nwin;
        an.x = malloc(nwin * sizeof *an.x);
        an.y = malloc(nwin * sizeof *an.y);
        an.phi0_ref = p->phi0;
        vp_fourier_reset(&an.f);
        if (!an.x || !an.y) {
            return 1;
        }
    }
    uint64_t t0 = hal_clock_now_ns();
    for (long k = 0; k < n_io; k++) {
        if (o->summary && k == n_io - io_win) {
            an.active = 1;
            an.cap = nwin; /* skip the excess samples so that the window ends with the run */
        }
        vp_plant_step_io_observe(pl, o->summary ? observe : NULL, &an);
        if (csv && (k + 1) % o->csv_every == 0) {
            vp_truth_t t;
            vp_sensors_t s;
            vp_plant_truth(pl, &t);
            vp_plant_sensors(pl, &s);
            csv_row(csv, &t, &s, lsb);
        }
    }
    double wall = (double)(hal_clock_now_ns() - t0) * 1e-9;
    int rc = 0;
    if (csv && (fflush(csv) != 0 || ferror(csv))) {
        fprintf(stderr, PROG ": %s: write error\n", o->csv);
        rc = 1;
    }
    if (o->summary && rc == 0) {
        summary(pl, &an, o, wall);
    }
    if (!o->quiet && rc == 0) {
        fprintf(stderr, PROG ": %.3f s simulated (preset %s) in %.2f s, %.0fx real time%s%s\n",
                vp_plant_time(pl), o->preset ? o->preset : "default", wall,
                wall > 0 ? vp_plant_time(pl) / wall : 0.0, o->csv ? "; CSV: " : "",
                o->csv ? (strcmp(o->csv, "-") ? o->csv : "stdout") : "");
    }
    free(an.x);
    free(an.y);
    return rc;
}

int main(int argc, char **argv)
{
    static vp_params_t p;
    static vp_plant_t pl;
    simopt_t o = {10.0, 1, 10, NULL, 0, NULL, 0, 0};
    char err[300];
    vp_params_default(&p);
    int r = sim_options(argc, argv, &p, &o);
    if (r != 0) {
        return r == 1 ? 0 : r;
    }
    if (vp_plant_start(&pl, &p, err, sizeof err)) {
        return bad(err);
    }
    FILE *csv = NULL;
    if (o.csv) {
        csv = hal_cli_open_out(o.csv);
        if (!csv) {
            fprintf(stderr, PROG ": %s: %s\n", o.csv, strerror(errno));
            return 1;
        }
        csv_header(csv);
    }
    r = sim_run(&pl, &o, csv);
    if (hal_cli_close_out(csv) != 0 && r == 0) {
        fprintf(stderr, PROG ": %s: write error\n", o.csv);
        r = 1;
    }
    return r;
}
