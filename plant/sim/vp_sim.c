/* vp-sim: open-loop scenarios of the vibrophase plant, CSV log and JSON orbit summary. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "params_load.h"
#include "vp/freq.h"
#include "vp/model.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define RAD2DEG (180.0 / M_PI)

typedef struct {
    double duration;
    long csv_every;
    int periods;
    const char *csv;
    int summary;
    const char *preset;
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
        "  --list-params        list every parameter with unit, default and meaning, and exit\n"
        "  --print-ini          print the effective parameters as an INI file and exit\n"
        "  -q, --quiet          no summary line on stderr at the end\n"
        "  --help               this text\n\n"
        "At the end one line on stderr says what was simulated (unless -q).\n"
        "Exit status: 0 ok, 2 bad option or parameter, 1 I/O error.\n\n"
        "Presets:\n");
    for (const char *const *n = vp_params_preset_names(); *n; n++) {
        fprintf(f, "  %-18s %s\n", *n, vp_params_preset_description(*n));
    }
    fprintf(f, "\nParameters (--set KEY=VALUE or INI):\n");
    size_t np;
    const vp_param_info_t *pi = vp_params_info(&np);
    for (size_t i = 0; i < np; i++) {
        fprintf(f, "  %-16s [%s] %s\n", pi[i].key, pi[i].unit, pi[i].help);
    }
}

static int bad(const char *msg)
{
    fprintf(stderr, "vp-sim: %s\n", msg);
    return 2;
}

/* [sim] in an INI file: vp-sim's own run options */
static int sim_section(void *user, const char *name, const char *value, char *err, size_t errlen)
{
    simopt_t *o = user;
    char *end;
    if (!strcmp(name, "duration")) {
        o->duration = strtod(value, &end);
    } else if (!strcmp(name, "csv_every")) {
        o->csv_every = strtol(value, &end, 10);
    } else if (!strcmp(name, "periods")) {
        o->periods = (int)strtol(value, &end, 10);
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
    size_t np;
    const vp_param_info_t *pi = vp_params_info(&np);
    fprintf(f, "; vibrophase plant parameters (vp-sim --config). SI units unless the key says\n"
               "; otherwise; [section] key = value is the key section.key.\n");
    char cur[32] = "";
    for (int pass = 0; pass < 2; pass++) {
        for (size_t i = 0; i + 1 < np; i++) {
            if ((strchr(pi[i].key, '.') != NULL) != pass) {
                continue;
            }
            const char *dot = strchr(pi[i].key, '.');
            char sec[32] = "";
            if (dot) {
                snprintf(sec, sizeof sec, "%.*s", (int)(dot - pi[i].key), pi[i].key);
            }
            if (strcmp(sec, cur) != 0) {
                fprintf(f, "\n[%s]\n", sec);
                snprintf(cur, sizeof cur, "%s", sec);
            }
            char v[64];
            vp_params_get(p, pi[i].key, v, sizeof v);
            fprintf(f, "%-12s = %-14s ; [%s] %s\n", dot ? dot + 1 : pi[i].key, v, pi[i].unit,
                    pi[i].help);
        }
    }
    fprintf(f, "\n[sim]\nduration     = %-14g ; [s] simulated time\n", o->duration);
    fprintf(f, "csv_every    = %-14ld ; [-] CSV row every N I/O periods\n", o->csv_every);
    fprintf(f, "periods      = %-14d ; [-] crank periods analysed for --summary\n", o->periods);
    fprintf(f, "\n[event]\n; N = t_s key value   (up to 16), e.g.\n; 0 = 5.0 m1 60\n");
    for (int i = 0; i < p->n_events; i++) {
        if (p->events[i].key[0]) {
            fprintf(f, "%d = %g %s %s\n", i, p->events[i].t, p->events[i].key, p->events[i].value);
        }
    }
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

static void json_orbit(FILE *f, const char *name, const vp_orbit_t *o)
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

int main(int argc, char **argv)
{
    static vp_params_t p;
    simopt_t o = {10.0, 1, 10, NULL, 0, NULL, 0};
    char err[300];
    vp_params_default(&p);
    /* pass 1: --help/--list-*, then --config, then --preset */
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return 0;
        }
        if (!strcmp(argv[i], "--list-presets")) {
            for (const char *const *n = vp_params_preset_names(); *n; n++) {
                printf("%-18s %s\n", *n, vp_params_preset_description(*n));
            }
            return 0;
        }
        if (!strcmp(argv[i], "--list-params")) {
            size_t np;
            const vp_param_info_t *pi = vp_params_info(&np);
            for (size_t k = 0; k < np; k++) {
                char v[64] = "";
                vp_params_get(&p, pi[k].key, v, sizeof v);
                printf("%-16s %-14s %-12s %s\n", pi[k].key, v, pi[k].unit, pi[k].help);
            }
            return 0;
        }
    }
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--config")) {
            if (i + 1 >= argc) {
                return bad("--config needs a file");
            }
            if (vp_params_load_ini_ex(&p, argv[i + 1], "sim", sim_section, &o, err, sizeof err)) {
                return bad(err);
            }
        }
    }
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--preset")) {
            if (i + 1 >= argc) {
                return bad("--preset needs a name");
            }
            o.preset = argv[++i];
            if (vp_params_preset(&p, o.preset)) {
                snprintf(err, sizeof err, "unknown preset \"%s\" (see --list-presets)", o.preset);
                return bad(err);
            }
        }
    }
    /* pass 2: everything else in order */
    int print = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define NEEDV()                                                                                    \
    do {                                                                                           \
        if (!v) {                                                                                  \
            snprintf(err, sizeof err, "%s needs a value", a);                                      \
            return bad(err);                                                                       \
        }                                                                                          \
        i++;                                                                                       \
    } while (0)
#define SETP(k, val)                                                                               \
    do {                                                                                           \
        if (vp_params_set(&p, k, val, err, sizeof err))                                            \
            return bad(err);                                                                       \
    } while (0)
        if (!strcmp(a, "--preset") || !strcmp(a, "--config")) {
            i++;
        } else if (!strcmp(a, "--set")) {
            NEEDV();
            const char *eq = strchr(v, '=');
            if (!eq) {
                return bad("--set expects KEY=VALUE");
            }
            char key[128];
            snprintf(key, sizeof key, "%.*s", (int)(eq - v), v);
            SETP(key, eq + 1);
        } else if (!strcmp(a, "--duration")) {
            NEEDV();
            char *end;
            o.duration = strtod(v, &end);
            if (end == v || *end || isnan(o.duration)) {
                snprintf(err, sizeof err, "--duration \"%s\" is not a number (seconds)", v);
                return bad(err);
            }
            if (!isfinite(o.duration) || o.duration <= 0 || o.duration > 1e7) {
                return bad("--duration must be > 0 and <= 1e7 s");
            }
        } else if (!strcmp(a, "--drive")) {
            NEEDV();
            SETP("drive.mode", v);
        } else if (!strcmp(a, "--torque")) {
            NEEDV();
            SETP("drive.torque", v);
            SETP("drive.mode", "torque");
        } else if (!strcmp(a, "--speed")) {
            NEEDV();
            SETP("drive.speed_hz", v);
            SETP("drive.mode", "speed");
        } else if (!strcmp(a, "--csv")) {
            NEEDV();
            o.csv = v;
        } else if (!strcmp(a, "--csv-every")) {
            NEEDV();
            char *end;
            o.csv_every = strtol(v, &end, 10);
            if (*end || o.csv_every < 1) {
                return bad("--csv-every must be an integer >= 1");
            }
        } else if (!strcmp(a, "--periods")) {
            NEEDV();
            char *end;
            o.periods = (int)strtol(v, &end, 10);
            if (*end || o.periods < 1 || o.periods > 100000) {
                return bad("--periods must be 1..100000");
            }
        } else if (!strcmp(a, "--summary")) {
            o.summary = 1;
        } else if (!strcmp(a, "--seed")) {
            NEEDV();
            SETP("seed", v);
        } else if (!strcmp(a, "--event")) {
            NEEDV();
            SETP("event", v);
        } else if (!strcmp(a, "--print-ini")) {
            print = 1;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            o.quiet = 1;
        } else {
            snprintf(err, sizeof err, "unknown option \"%s\" (see --help)", a);
            return bad(err);
        }
    }
    if (o.csv_every < 1) {
        return bad("[sim] csv_every must be >= 1");
    }
    if (!(o.duration > 0) || o.duration > 1e7) {
        return bad("duration must be > 0 and <= 1e7 s");
    }
    if (o.periods < 1) {
        return bad("[sim] periods must be >= 1");
    }
    if (vp_params_validate(&p, err, sizeof err)) {
        return bad(err);
    }
    if (print) {
        print_ini(stdout, &p, &o);
        return 0;
    }

    static vp_plant_t pl;
    if (vp_plant_init(&pl, &p, err, sizeof err)) {
        return bad(err);
    }
    FILE *csv = NULL;
    if (o.csv) {
        csv = strcmp(o.csv, "-") ? fopen(o.csv, "w") : stdout;
        if (!csv) {
            fprintf(stderr, "vp-sim: %s: %s\n", o.csv, strerror(errno));
            return 1;
        }
        csv_header(csv);
    }
    double lsb = vp_params_acc_lsb_g(&p);
    long n_io = lround(o.duration / p.io_period);
    /* analysis window: the last `periods` nominal crank periods, at the physics rate */
    double w_nom = p.drive_mode == VP_DRIVE_SPEED && p.speed_ref > 0 ? p.speed_ref : p.omega;
    /* integer number of periods closest to an integer number of physics steps (>= periods) */
    double spp = 2 * M_PI / w_nom / p.h, best_res = 1e9;
    int best_p = o.periods;
    for (int q = o.periods; q <= 3 * o.periods; q++) {
        double res = fabs(q * spp - floor(q * spp + 0.5));
        if (res < best_res - 1e-9) {
            best_res = res;
            best_p = q;
        }
    }
    size_t nwin = (size_t)llround(best_p * spp);
    long spio = lround(p.io_period / p.h);
    long io_win = (long)((nwin + (size_t)spio - 1) / (size_t)spio);
    if (io_win > n_io) {
        io_win = n_io;
        nwin = (size_t)(n_io * spio);
    }
    analysis_t an = {0};
    if (o.summary) {
        an.cap = nwin;
        an.x = malloc(nwin * sizeof *an.x);
        an.y = malloc(nwin * sizeof *an.y);
        an.phi0_ref = p.phi0;
        vp_fourier_reset(&an.f);
        if (!an.x || !an.y) {
            return 1;
        }
    }
    struct timespec ts0, ts1;
    clock_gettime(CLOCK_MONOTONIC, &ts0);
    for (long k = 0; k < n_io; k++) {
        if (o.summary && k == n_io - io_win) {
            an.active = 1;
            /* skip the excess samples so that the window ends with the run */
            an.cap = nwin;
        }
        vp_plant_step_io_observe(&pl, o.summary ? observe : NULL, &an);
        if (csv && (k + 1) % o.csv_every == 0) {
            vp_truth_t t;
            vp_sensors_t s;
            vp_plant_truth(&pl, &t);
            vp_plant_sensors(&pl, &s);
            csv_row(csv, &t, &s, lsb);
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &ts1);
    double wall = (double)(ts1.tv_sec - ts0.tv_sec) + 1e-9 * (double)(ts1.tv_nsec - ts0.tv_nsec);
    if (csv && csv != stdout && fclose(csv)) {
        fprintf(stderr, "vp-sim: %s: write error\n", o.csv);
        return 1;
    }
    if (csv == stdout) {
        fflush(stdout);
    }
    if (o.summary) {
        vp_orbit_t td;
        memset(&td, 0, sizeof td);
        vp_fourier_result(&an.f, &td);
        vp_orbit_shape(an.x, an.y, an.n, &td);
        double w_mean = p.drive_mode == VP_DRIVE_IDEAL ? p.omega : an.w_sum;
        vp_freq_t fs;
        vp_params_t pf = pl.p; /* parameters in effect at the end (after events) */
        int frc = vp_freq_solve(&pf, w_mean, &fs);
        FILE *f = stdout;
        static const char *const dn[] = {"ideal", "torque", "speed"};
        fprintf(f, "{\"preset\":\"%s\",\"drive\":\"%s\",\"t_end_s\":%.6f,\"speed_hz\":%.6f,",
                o.preset ? o.preset : "default", dn[p.drive_mode], vp_plant_time(&pl),
                w_mean / (2 * M_PI));
        fprintf(f, "\"periods\":%.3f,", (double)an.n * p.h * w_mean / (2 * M_PI));
        json_orbit(f, "time", &td);
        if (frc == 0) {
            fputc(',', f);
            json_orbit(f, "freq", &fs.orbit);
            fprintf(f, ",\"freq_tau_load_Nm\":[%.4f,%.4f],\"freq_p_link_W\":[%.3f,%.3f]",
                    fs.tau_load_mean[0], fs.tau_load_mean[1], fs.p_link[0], fs.p_link[1]);
        }
        fprintf(f, ",\"steps_adams\":%llu,\"steps_rk4\":%llu", (unsigned long long)pl.n_ab,
                (unsigned long long)pl.n_rk4);
        fprintf(f, ",\"wall_s\":%.4f,\"realtime_x\":%.1f}\n", wall,
                wall > 0 ? vp_plant_time(&pl) / wall : 0.0);
        free(an.x);
        free(an.y);
    }
    if (!o.quiet) {
        fprintf(stderr, "vp-sim: %.3f s simulated (preset %s) in %.2f s, %.0fx real time%s%s\n",
                vp_plant_time(&pl), o.preset ? o.preset : "default", wall,
                wall > 0 ? vp_plant_time(&pl) / wall : 0.0, o.csv ? "; CSV: " : "",
                o.csv ? (strcmp(o.csv, "-") ? o.csv : "stdout") : "");
    }
    return 0;
}
