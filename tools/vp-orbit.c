/*
 * vp-orbit: trajectory synthesis for design work. For a target shape and a machine (INI, preset,
 * --set as vp-sim takes them) the orbit family over gamma from the frequency-domain model, the
 * gamma (and, within limits, the speed) that realises the target best, the predicted orbit, and
 * a verdict: reachable, best effort (how far in axis ratio and angle), or not reachable with
 * gamma alone, with the guide rotation and stroke ratio that would reach it (paper Table 1).
 * A table on stdout, a gnuplot figure of the family with --plot. Library: plant/model synth.c.
 */
#define _POSIX_C_SOURCE 200809L
#include "hal/cli.h"
#include "params_load.h"
#include "vp/freq.h"
#include "vp/synth.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define PROG "vp-orbit"
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define DEG (M_PI / 180.0)
#define SETS_MAX 64

typedef struct {
    const char *preset, *config, *plot, *target;
    const char *sets[SETS_MAX];
    int nsets;
    double step_deg;
    double w_lo, w_hi; /* speed range rad/s (0: the machine's omega only) */
    int geometry;      /* search a geometry change when not reachable */
    int fw;            /* print the compact model as firmware parameters */
} opt_t;

static void usage(FILE *f)
{
    fprintf(f,
            "usage: " PROG " [options] --target SPEC\n\n"
            "Trajectory synthesis from the steady-state (frequency-domain) model: the orbit\n"
            "family over the crank phase offset gamma, the best gamma for a target, the\n"
            "predicted orbit and a verdict (reachable / best effort / not reachable with gamma\n"
            "alone, then the guide rotation and stroke ratio that would reach it).\n\n"
            "Target SPEC (angles in degrees from x1, y1 up; sense ccw, cw or any):\n"
            "  line:ANGLE                 a line at ANGLE (90 vertical, 0 horizontal)\n"
            "  ellipse:RATIO:ANGLE[:SENSE] minor/major RATIO in (0, 1), major axis at ANGLE\n"
            "  circle[:SENSE]             a circle\n"
            "  zeta:ZETA                  aspect angle atan2(Y, X), 0 < ZETA < 90\n\n"
            "Options:\n"
            "  --config FILE.ini    machine parameters (as vp-sim)\n"
            "  --preset NAME        Fig. 2 setting (vp-sim --list-presets)\n"
            "  --set KEY=VALUE      any plant parameter (repeatable), e.g. --set k2=42500\n"
            "  --omega LO:HI        also sweep the crank speed over [LO, HI] rad/s (0.25 steps)\n"
            "  --step DEG           table step of gamma (default 15)\n"
            "  --plot FILE          gnuplot figure of the family: FILE.png or FILE.svg\n"
            "  --no-geometry        no search for a geometry change\n"
            "  --fw                 print the compact model (A, B phasors) as vp-fw --set lines\n"
            "  -h, --help           this text\n\n"
            "Exit status: 0 done (the verdict is on the 'verdict:' line), 1 model or gnuplot\n"
            "failure, 2 bad option, parameter or target.\n");
}

static int bad(const char *msg)
{
    fprintf(stderr, PROG ": %s\n", msg);
    return 2;
}

/* "line:90", "ellipse:0.27:90:ccw", "circle:cw", "zeta:30" */
static int parse_target(const char *spec, vp_syn_target_t *t)
{
    char buf[128], *f[5] = {0};
    int n = 0;
    snprintf(buf, sizeof buf, "%s", spec);
    for (char *s = strtok(buf, ":"); s && n < 5; s = strtok(NULL, ":")) {
        f[n++] = s;
    }
    memset(t, 0, sizeof *t);
    if (n == 0) {
        return -1;
    }
    int want_num = 0, sense_at = -1;
    if (strcasecmp(f[0], "line") == 0) {
        t->kind = VP_SYN_LINE;
        want_num = 1;
    } else if (strcasecmp(f[0], "ellipse") == 0) {
        t->kind = VP_SYN_ELLIPSE;
        want_num = 2;
        sense_at = 3;
    } else if (strcasecmp(f[0], "circle") == 0) {
        t->kind = VP_SYN_CIRCLE;
        sense_at = 1;
    } else if (strcasecmp(f[0], "zeta") == 0) {
        t->kind = VP_SYN_ZETA;
        want_num = 1;
    } else {
        return -1;
    }
    if (n < 1 + want_num || n > 1 + want_num + (sense_at > 0 ? 1 : 0)) {
        return -1;
    }
    double v[2] = {0, 0};
    for (int i = 0; i < want_num; i++) {
        char *end;
        v[i] = strtod(f[1 + i], &end);
        if (*end != '\0' || !isfinite(v[i])) {
            return -1;
        }
    }
    if (t->kind == VP_SYN_ELLIPSE) {
        t->ratio = v[0];
        t->angle = v[1] * DEG;
    } else {
        t->angle = v[0] * DEG;
    }
    if (t->kind == VP_SYN_LINE || t->kind == VP_SYN_ELLIPSE) { /* to (-90, 90] */
        t->angle = fmod(t->angle, M_PI);
        t->angle += t->angle <= -0.5 * M_PI ? M_PI : (t->angle > 0.5 * M_PI ? -M_PI : 0.0);
    }
    if (sense_at > 0 && n > sense_at) {
        const char *s = f[sense_at];
        t->sense = strcasecmp(s, "ccw") == 0 ? 1 : strcasecmp(s, "cw") == 0 ? -1 : 0;
        if (t->sense == 0 && strcasecmp(s, "any") != 0) {
            return -1;
        }
    }
    return vp_syn_target_check(t) == 0 ? 0 : -1;
}

static const char *sense_str(int s)
{
    return s > 0 ? "ccw" : s < 0 ? "cw" : "-";
}

static void print_target(const vp_syn_target_t *t)
{
    const char *sn = t->sense > 0   ? "counter-clockwise"
                     : t->sense < 0 ? "clockwise"
                                    : "either sense";
    switch (t->kind) {
    case VP_SYN_LINE:
        printf("target: line at %.2f deg\n", t->angle / DEG);
        break;
    case VP_SYN_ELLIPSE:
        printf("target: ellipse, axis ratio %.4f, major axis at %.2f deg, %s\n", t->ratio,
               t->angle / DEG, sn);
        break;
    case VP_SYN_CIRCLE:
        printf("target: circle, %s\n", sn);
        break;
    default:
        printf("target: aspect angle zeta %.2f deg\n", t->angle / DEG);
        break;
    }
}

static void print_orbit(const char *label, const vp_syn_orbit_t *o)
{
    printf("%s gamma %.2f deg: major %.3f mm, minor %.3f mm, axis ratio %.4f, orientation %.2f "
           "deg, sense %s, zeta %.2f deg, Delta %.2f deg\n",
           label, o->gamma / DEG, o->major * 1e3, o->minor * 1e3, o->ratio, o->orient / DEG,
           sense_str(o->sense), o->zeta / DEG, o->Delta / DEG);
}

static const char *verdict_str(int v)
{
    return v == VP_SYN_REACHABLE ? "reachable" : v == VP_SYN_BEST ? "best-effort" : "unreachable";
}

static void print_verdict(const vp_syn_result_t *r, const vp_syn_target_t *t)
{
    printf("verdict: %s (shape distance %.3f deg on the Poincare sphere; axis ratio off by "
           "%+.4f, %s off by %+.3f deg%s)\n",
           verdict_str(r->verdict), r->cost / DEG, r->d_ratio,
           t->kind == VP_SYN_ZETA ? "zeta" : "orientation", r->d_angle / DEG,
           r->sense_ok ? "" : ", wrong sense of rotation");
}

/* the family as ellipses for gnuplot: one block per table gamma, then the best, then the target */
static int plot(const opt_t *o, const vp_syn_lin_t *m, const vp_syn_result_t *r,
                const vp_syn_target_t *t)
{
    const char *ext = strrchr(o->plot, '.');
    int svg = ext && strcasecmp(ext, ".svg") == 0;
    if (!ext || (!svg && strcasecmp(ext, ".png") != 0)) {
        return bad("--plot: want FILE.png or FILE.svg");
    }
    char dat[4096];
    snprintf(dat, sizeof dat, "%s.dat", o->plot);
    FILE *f = fopen(dat, "w");
    if (!f) {
        perror(dat);
        return 1;
    }
    int blocks = 0;
    int ng = (int)floor(360.0 / o->step_deg + 1e-9);
    for (int ig = 1; ig <= ng; ig++, blocks++) {
        double g = -180.0 + o->step_deg * ig;
        vp_syn_orbit_t ob;
        vp_syn_orbit_at(m, g * DEG, &ob);
        fprintf(f, "# gamma %.1f\n", g);
        double c = cos(g * DEG), s = sin(g * DEG);
        for (int k = 0; k <= 72; k++) {
            double ph = k * 5.0 * DEG, cp = cos(ph), sp = sin(ph);
            double xr = m->ax_re * c - m->ax_im * s + m->bx_re,
                   xi = m->ax_re * s + m->ax_im * c + m->bx_im;
            double yr = m->ay_re * c - m->ay_im * s + m->by_re,
                   yi = m->ay_re * s + m->ay_im * c + m->by_im;
            fprintf(f, "%.6f %.6f %.1f\n", (xr * cp - xi * sp) * 1e3, (yr * cp - yi * sp) * 1e3, g);
        }
        fprintf(f, "\n\n");
    }
    const vp_syn_orbit_t *b = &r->orbit;
    double c = cos(b->gamma), s = sin(b->gamma);
    for (int k = 0; k <= 144; k++) { /* the best */
        double ph = k * 2.5 * DEG, cp = cos(ph), sp = sin(ph);
        double xr = m->ax_re * c - m->ax_im * s + m->bx_re,
               xi = m->ax_re * s + m->ax_im * c + m->bx_im;
        double yr = m->ay_re * c - m->ay_im * s + m->by_re,
               yi = m->ay_re * s + m->ay_im * c + m->by_im;
        fprintf(f, "%.6f %.6f\n", (xr * cp - xi * sp) * 1e3, (yr * cp - yi * sp) * 1e3);
    }
    fprintf(f, "\n\n");
    double ta = b->major * 1e3, tb = ta, th = 0.0; /* the target, at the best orbit's size */
    if (t->kind == VP_SYN_LINE) {
        tb = 0.0;
        th = t->angle;
    } else if (t->kind == VP_SYN_ELLIPSE) {
        tb = ta * t->ratio;
        th = t->angle;
    } else if (t->kind == VP_SYN_ZETA) {
        ta = b->X * 1e3;
        tb = ta * tan(t->angle);
    }
    for (int k = 0; k <= 144; k++) {
        double ph = k * 2.5 * DEG;
        double u = ta * cos(ph), v = tb * sin(ph);
        fprintf(f, "%.6f %.6f\n", u * cos(th) - v * sin(th), u * sin(th) + v * cos(th));
    }
    if (fclose(f) != 0) {
        perror(dat);
        return 1;
    }
    const char *gp = getenv("GNUPLOT") ? getenv("GNUPLOT") : "gnuplot";
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "%s", gp);
    FILE *g = popen(cmd, "w");
    if (!g) {
        perror(gp);
        return 1;
    }
    fprintf(g, "%s\n",
            svg ? "set terminal svg size 900,900 noenhanced dynamic font 'sans,11' background "
                  "'#ffffff'"
                : "set terminal pngcairo size 900,900 noenhanced font 'sans,11'");
    fprintf(g, "set output '%s'\nset size ratio -1\nset grid\n", o->plot);
    fprintf(g, "set xlabel 'x1 [mm]'\nset ylabel 'y1 [mm]'\nset cblabel 'gamma [deg]'\n");
    fprintf(g,
            "set palette defined (-180 'blue', -90 'cyan', 0 'green', 90 'orange', 180 'red')\n");
    fprintf(g, "set cbrange [-180:180]\nset key top left box opaque\n");
    fprintf(g, "set title 'orbit family over gamma (every %.0f deg), %s'\n", o->step_deg,
            verdict_str(r->verdict));
    fprintf(g,
            "plot for [i=0:%d] '%s' index i using 1:2:3 with lines lc palette lw 1 notitle, \\\n"
            " '%s' index %d using 1:2 with lines lc rgb 'black' lw 3 title 'best: gamma %.2f deg', "
            "\\\n '%s' index %d using 1:2 with lines lc rgb 'magenta' dt 2 lw 2 title 'target'\n",
            blocks - 1, dat, dat, blocks, b->gamma / DEG, dat, blocks + 1);
    int rc = pclose(g);
    remove(dat);
    if (rc != 0) {
        fprintf(stderr, PROG ": gnuplot failed (exit %d) writing %s\n", rc, o->plot);
        return 1;
    }
    return 0;
}

static int parse_args(int argc, char **argv, opt_t *o)
{
    enum { O_CONFIG = 256, O_PRESET, O_SET, O_OMEGA, O_STEP, O_PLOT, O_NOGEOM, O_TARGET, O_FW };
    static const struct option lo[] = {{"config", required_argument, 0, O_CONFIG},
                                       {"preset", required_argument, 0, O_PRESET},
                                       {"set", required_argument, 0, O_SET},
                                       {"omega", required_argument, 0, O_OMEGA},
                                       {"step", required_argument, 0, O_STEP},
                                       {"plot", required_argument, 0, O_PLOT},
                                       {"no-geometry", no_argument, 0, O_NOGEOM},
                                       {"target", required_argument, 0, O_TARGET},
                                       {"fw", no_argument, 0, O_FW},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    memset(o, 0, sizeof *o);
    o->step_deg = 15.0;
    o->geometry = 1;
    opterr = 0;
    int c;
    char msg[300];
    while ((c = getopt_long(argc, argv, ":h", lo, NULL)) != -1) {
        const char *opt = argv[optind - 1];
        char *end = NULL;
        switch (c) {
        case 'h':
            usage(stdout);
            return 1;
        case O_CONFIG:
            o->config = optarg;
            break;
        case O_PRESET:
            o->preset = optarg;
            break;
        case O_SET:
            if (o->nsets == SETS_MAX) {
                return bad("too many --set");
            }
            o->sets[o->nsets++] = optarg;
            break;
        case O_OMEGA:
            o->w_lo = strtod(optarg, &end);
            if (*end != ':' || (o->w_hi = strtod(end + 1, &end), *end != '\0') ||
                !(o->w_lo > 0.0 && o->w_hi >= o->w_lo && o->w_hi < 1e4)) {
                return bad("--omega: want LO:HI rad/s, 0 < LO <= HI < 10000");
            }
            break;
        case O_STEP:
            o->step_deg = strtod(optarg, &end);
            if (*end != '\0' || !(o->step_deg >= 0.5 && o->step_deg <= 90.0)) {
                return bad("--step: want 0.5 .. 90 deg");
            }
            break;
        case O_PLOT:
            o->plot = optarg;
            break;
        case O_NOGEOM:
            o->geometry = 0;
            break;
        case O_TARGET:
            o->target = optarg;
            break;
        case O_FW:
            o->fw = 1;
            break;
        default:
            snprintf(msg, sizeof msg,
                     c == ':' ? "%s needs a value" : "unknown option \"%s\" (see --help)", opt);
            return bad(msg);
        }
    }
    if (optind < argc) {
        return hal_cli_opt_no_operands(PROG, argc, argv, optind);
    }
    if (!o->target && !o->fw) {
        return bad("--target SPEC expected (see --help)");
    }
    return 0;
}

/* the best (gamma, omega): omega over [w_lo, w_hi] in 0.25 rad/s steps when asked */
static int best_over_speed(const vp_params_t *p, const opt_t *o, const vp_syn_target_t *t,
                           const vp_syn_tol_t *tol, vp_syn_lin_t *m, vp_syn_result_t *r)
{
    if (vp_syn_linearise(p, 0.0, m) != 0) {
        return -1;
    }
    vp_syn_best(m, t, tol, r);
    if (o->w_lo <= 0.0) {
        return 0;
    }
    int nw = (int)floor((o->w_hi - o->w_lo) / 0.25 + 1e-9);
    for (int iw = 0; iw <= nw; iw++) {
        double w = o->w_lo + 0.25 * iw;
        vp_syn_lin_t mw;
        vp_syn_result_t rw;
        if (vp_syn_linearise(p, w, &mw) != 0) {
            return -1;
        }
        vp_syn_best(&mw, t, tol, &rw);
        if (rw.cost < r->cost - 1e-12) {
            *m = mw;
            *r = rw;
        }
    }
    return 0;
}

static void print_family(const opt_t *o, const vp_syn_lin_t *m, const vp_syn_target_t *t)
{
    printf("%9s %9s %9s %7s %9s %5s %8s %8s\n", "gamma_deg", "major_mm", "minor_mm", "ratio",
           "orient", "sense", "zeta", "dist_deg");
    int ng = (int)floor(360.0 / o->step_deg + 1e-9);
    for (int ig = 1; ig <= ng; ig++) {
        double g = -180.0 + o->step_deg * ig;
        vp_syn_orbit_t ob;
        vp_syn_orbit_at(m, g * DEG, &ob);
        printf("%9.1f %9.3f %9.3f %7.4f %9.2f %5s %8.2f %8.2f\n", g, ob.major * 1e3, ob.minor * 1e3,
               ob.ratio, ob.orient / DEG, sense_str(ob.sense), ob.zeta / DEG,
               t ? vp_syn_cost(&ob, t) / DEG : 0.0);
    }
}

int main(int argc, char **argv)
{
    opt_t o;
    int rc = parse_args(argc, argv, &o);
    if (rc != 0) {
        return rc == 1 ? 0 : rc;
    }
    vp_syn_target_t t = {0};
    if (o.target && parse_target(o.target, &t) != 0) {
        char msg[300];
        snprintf(msg, sizeof msg,
                 "--target '%s': want line:ANGLE, ellipse:RATIO:ANGLE[:ccw|cw|any] with 0 < RATIO "
                 "< 1, circle[:ccw|cw|any] or zeta:ZETA with 0 < ZETA < 90 (a line has no sense)",
                 o.target);
        return bad(msg);
    }
    vp_params_t p;
    char err[400];
    vp_params_default(&p);
    if (vp_params_build(&p, o.preset, o.config, o.sets, o.nsets, err, sizeof err) != 0) {
        return bad(err);
    }
    vp_syn_tol_t tol;
    vp_syn_tol_default(&tol);
    vp_syn_lin_t m;
    vp_syn_result_t r;
    memset(&r, 0, sizeof r);
    if (!o.target) {
        if (vp_syn_linearise(&p, 0.0, &m) != 0) {
            fprintf(stderr, PROG ": the model is singular at this speed\n");
            return 1;
        }
    } else if (best_over_speed(&p, &o, &t, &tol, &m, &r) != 0) {
        fprintf(stderr, PROG ": the model is singular at this speed\n");
        return 1;
    }
    if (o.fw) { /* the compact model in the firmware's units: um, relative to phi3 */
        printf("# vp-orbit: compact model P(gamma) = A e^(j gamma) + B at omega %.4f rad/s (um)\n",
               m.omega);
        printf("--set ffm_ax_re=%.3f --set ffm_ax_im=%.3f --set ffm_ay_re=%.3f --set "
               "ffm_ay_im=%.3f --set ffm_bx_re=%.3f --set ffm_bx_im=%.3f --set ffm_by_re=%.3f "
               "--set ffm_by_im=%.3f\n",
               m.ax_re * 1e6, m.ax_im * 1e6, m.ay_re * 1e6, m.ay_im * 1e6, m.bx_re * 1e6,
               m.bx_im * 1e6, m.by_re * 1e6, m.by_im * 1e6);
        if (!o.target) {
            return 0;
        }
    }
    printf("machine: theta2 %.2f deg, theta3 %.2f deg, r2 %.4f m, r3 %.4f m, k2 %.0f, k3 %.0f "
           "N/m, m1 %.2f kg; omega %.3f rad/s (%.3f Hz)\n",
           p.theta[VP_CH2] / DEG, p.theta[VP_CH3] / DEG, p.r[VP_CH2], p.r[VP_CH3], p.k[VP_CH2],
           p.k[VP_CH3], p.m1, m.omega, m.omega / (2.0 * M_PI));
    print_target(&t);
    printf("orbit family over gamma (fundamental; dist = shape distance to the target):\n");
    print_family(&o, &m, &t);
    print_orbit("best:", &r.orbit);
    {
        vp_params_t q = p;
        q.gamma = r.orbit.gamma;
        vp_freq_t fs;
        if (vp_freq_solve(&q, m.omega, &fs) == 0) {
            printf("with harmonics 1..%d: axis ratio %.4f, major axis %.2f deg\n", fs.K,
                   fs.orbit.axis_ratio, fs.orbit.major_angle / DEG);
        }
    }
    print_verdict(&r, &t);
    if (r.verdict != VP_SYN_REACHABLE && o.geometry && t.kind != VP_SYN_ZETA) {
        vp_syn_geom_t g;
        if (vp_syn_geometry(&p, &t, &tol, &g) != 0) {
            fprintf(stderr, PROG ": the model is singular for a geometry tried\n");
            return 1;
        }
        if (g.found) {
            printf("geometry that reaches it: guides turned by %+.0f deg (theta2 %.1f, theta3 %.1f "
                   "deg), stroke ratio r2/r3 x%.3f (r2 %.4f m, r3 %.4f m): --set theta2_deg=%.1f "
                   "--set theta3_deg=%.1f --set r2=%.5f --set r3=%.5f\n",
                   g.rot / DEG, g.theta2 / DEG, g.theta3 / DEG, g.stroke, g.r2, g.r3,
                   g.theta2 / DEG, g.theta3 / DEG, g.r2, g.r3);
            print_orbit("  with it:", &g.r.orbit);
        } else {
            printf("geometry that reaches it: none within guide rotation +-90 deg and stroke "
                   "ratio x1/4..x4\n");
        }
    }
    if (o.plot) {
        return plot(&o, &m, &r, &t);
    }
    return 0;
}
