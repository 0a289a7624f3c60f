/* bench_plant: simulated seconds per wall second of the full plant (torque drives, current loop,
 * encoders, accelerometer with noise) at the default tick, and the same scenario solved by
 * SUNDIALS CVODE (Adams, fixed-point) at matching accuracy. Not a test: prints figures.
 *
 * Accuracy: both are compared against a reference run of the plant at h/16 (RK4, converged to
 * rounding) at every I/O instant; CVODE's tolerance is the loosest of a scan whose error is not
 * larger than the plant's at the default tick. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "params_text.h"
#include "vp/model.h"
#include "vp/vpmath.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double T_SIM = 20.0;

static void scenario(vp_params_t *p, const char *h_us, const char *integrator)
{
    char err[200];
    vp_params_default(p);
    vp_params_preset(p, "tall-ellipse");
    vp_params_set(p, "drive.mode", "torque", err, sizeof err);
    vp_params_set(p, "drive.torque", "16.25", err, sizeof err);
    vp_params_set(p, "init", "steady", err, sizeof err);
    vp_params_set(p, "h_us", h_us, err, sizeof err);
    vp_params_set(p, "disp.enable", "1", err, sizeof err);
    vp_params_set(p, "integrator", integrator, err, sizeof err);
}

/* record x1, y1 (m) and phi3 (rad, scaled by r) at every I/O instant */
static double plant_run(const char *h_us, const char *integrator, double *rec, long n_io,
                        uint64_t *n_ab)
{
    vp_params_t p;
    scenario(&p, h_us, integrator);
    static vp_plant_t pl;
    char err[200];
    if (vp_plant_start(&pl, &p, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    volatile uint32_t sink = 0;
    double t0 = now();
    for (long k = 0; k < n_io; k++) {
        vp_plant_step_io(&pl);
        vp_sensors_t s;
        vp_plant_sensors(&pl, &s);
        sink += s.enc_count[0] + (uint32_t)s.acc_raw[1];
        if (rec) {
            rec[3 * k] = pl.q[0];
            rec[3 * k + 1] = pl.q[1];
            rec[3 * k + 2] = ((double)pl.rev[1] * 2 * VP_PI + pl.phf[1]) * 0.02;
        }
    }
    double wall = now() - t0;
    (void)sink;
    if (n_ab) {
        *n_ab = pl.n_ab;
    }
    return wall;
}

static double max_err(const double *a, const double *b, long n)
{
    double e = 0;
    for (long i = 0; i < 3 * n; i++) {
        e = fmax(e, fabs(a[i] - b[i]));
    }
    return e;
}

/* ---- CVODE ---- */
typedef struct {
    vp_plant_t *pl;
    double cmd[2];
    long nrhs;
} cv_user_t;

static int cv_rhs(sunrealtype t, N_Vector y, N_Vector yd, void *ud)
{
    (void)t;
    cv_user_t *u = ud;
    u->nrhs++;
    vp_plant_rhs(u->pl, N_VGetArrayPointer(y), u->cmd, N_VGetArrayPointer(yd));
    return 0;
}

static double cvode_run(double rtol, double *rec, long n_io, long *nrhs, long *nsteps)
{
    vp_params_t p;
    scenario(&p, "100", "auto");
    static vp_plant_t pl;
    char err[200];
    vp_plant_start(&pl, &p, err, sizeof err);
    cv_user_t u = {&pl, {pl.tau_cmd[0], pl.tau_cmd[1]}, 0};
    SUNContext ctx;
    SUNContext_Create(NULL, &ctx);
    N_Vector y = N_VNew_Serial(VP_NSTATE, ctx);
    vp_plant_get_state(&pl, N_VGetArrayPointer(y));
    /* absolute tolerances per component scale: 1e-2 m, 1 m/s, 1 rad, 100 rad/s, 10 N m */
    N_Vector atol = N_VNew_Serial(VP_NSTATE, ctx);
    double *a = N_VGetArrayPointer(atol);
    for (int j = 0; j < 4; j++) {
        a[j] = rtol * 1e-2;
    }
    for (int j = 4; j < 8; j++) {
        a[j] = rtol * 1.0;
    }
    for (int j = 8; j < 10; j++) {
        a[j] = rtol * 1.0;
    }
    for (int j = 10; j < 12; j++) {
        a[j] = rtol * 100.0;
    }
    for (int j = 12; j < 14; j++) {
        a[j] = rtol * 10.0;
    }
    void *mem = CVodeCreate(CV_ADAMS, ctx);
    CVodeInit(mem, cv_rhs, 0.0, y);
    CVodeSVtolerances(mem, rtol, atol);
    CVodeSetUserData(mem, &u);
    CVodeSetMaxNumSteps(mem, 1000000);
    SUNNonlinearSolver nls = SUNNonlinSol_FixedPoint(y, 0, ctx);
    CVodeSetNonlinearSolver(mem, nls);
    volatile uint32_t sink = 0;
    uint32_t cpr = vp_params_counts_per_rev(&p);
    double t0 = now();
    for (long k = 0; k < n_io; k++) {
        sunrealtype tret;
        double tout = (double)(k + 1) * p.io_period;
        if (CVode(mem, tout, y, &tret, CV_NORMAL) < 0) {
            fprintf(stderr, "CVode failed at t=%g\n", tout);
            break;
        }
        double *s = N_VGetArrayPointer(y);
        /* same sensor outputs: encoder counts and accelerometer from the state */
        double dy[VP_NSTATE];
        vp_plant_rhs(&pl, s, u.cmd, dy);
        sink += (uint32_t)floor(s[9] / (2 * VP_PI) * cpr) + (uint32_t)lround(dy[5] * 2000.0);
        if (rec) {
            rec[3 * k] = s[0];
            rec[3 * k + 1] = s[1];
            rec[3 * k + 2] = s[9] * 0.02;
        }
    }
    double wall = now() - t0;
    (void)sink;
    long ns = 0;
    CVodeGetNumSteps(mem, &ns);
    *nsteps = ns;
    *nrhs = u.nrhs;
    SUNNonlinSolFree(nls);
    CVodeFree(&mem);
    N_VDestroy(y);
    N_VDestroy(atol);
    SUNContext_Free(&ctx);
    return wall;
}

static void usage(void)
{
    printf("usage: bench_plant [SECONDS]\n"
           "Speed of the full plant (torque drives, current loop, encoders, accelerometer with\n"
           "noise, displacement sensor; tall-ellipse scenario) in simulated seconds per wall\n"
           "second, against SUNDIALS CVODE (Adams, fixed point) at matching accuracy, both\n"
           "checked against an RK4 reference run. Not a test: prints figures (plant/README.md).\n\n"
           "  SECONDS     simulated time per run, 0.1..1000 (default 20)\n"
           "  -h, --help  this text\n\n"
           "Exit status: 0 ok, 1 out of memory, 2 bad argument.\n");
}

int main(int argc, char **argv)
{
    const char *rest = ""; /* what follows the number; "" (nothing, 0.0) is out of range */
    if (argc > 1 && (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)) {
        usage();
        return 0;
    }
    if (argc > 1 && argv[1][0] == '-') {
        fprintf(stderr, "bench_plant: unknown option '%s' (see --help)\n", argv[1]);
        return 2;
    }
    if (argc > 2) {
        fprintf(stderr, "bench_plant: one argument at most, SECONDS (see --help)\n");
        return 2;
    }
    if (argc > 1) {
        char *end;
        T_SIM = strtod(argv[1], &end);
        rest = end == argv[1] ? "?" : end;
    }
    if (*rest || !(T_SIM >= 0.1 && T_SIM <= 1000)) {
        fprintf(stderr, "bench_plant: '%s' is not a simulated time in 0.1..1000 s (see --help)\n",
                argv[1]);
        return 2;
    }
    long n_io = lround(T_SIM / 1e-3);
    double *ref = malloc(3 * n_io * sizeof *ref), *pr = malloc(3 * n_io * sizeof *pr),
           *rk = malloc(3 * n_io * sizeof *rk), *cr = malloc(3 * n_io * sizeof *cr);
    if (!ref || !pr || !rk || !cr) {
        return 1;
    }
    printf("scenario: tall-ellipse, torque drives 16.25 N m, current loop, encoders, accelerometer "
           "(noise), displacement sensor; %.0f s simulated, io 1 ms\n",
           T_SIM);
    /* reference: a different method (plain RK4) at h/32, converged to rounding */
    plant_run("3.125", "rk4", ref, n_io, NULL);
    double best = 1e9, best_rk = 1e9;
    uint64_t n_ab = 0;
    for (int r = 0; r < 5; r++) {
        best = fmin(best, plant_run("100", "auto", r == 0 ? pr : NULL, n_io, &n_ab));
        best_rk = fmin(best_rk, plant_run("100", "rk4", r == 0 ? rk : NULL, n_io, NULL));
    }
    double e_plant = max_err(pr, ref, n_io), e_rk = max_err(rk, ref, n_io);
    double x_plant = T_SIM / best;
    printf("plant: %.1f sim-s/wall-s  (h = 100 us, integrator auto: %.4f %% of the steps Adams-6, "
           "max error vs reference %.3e m)\n",
           x_plant, 100.0 * (double)n_ab / (T_SIM / 100e-6), e_plant);
    printf("plant: %.1f sim-s/wall-s  (h = 100 us, integrator rk4, max error %.3e m) for "
           "comparison\n",
           T_SIM / best_rk, e_rk);
    /* CVODE tolerance scan: the loosest rtol whose error is not larger than the plant's */
    double chosen = -1, e_cv = 0, x_cv = 0, best_rtol = -1, best_e = INFINITY;
    double near_x = 0, near_rtol = -1, near_e = 0; /* fastest run within 10x the plant's error */
    long nrhs = 0, nst = 0;
    for (int k = 0; k <= 18; k++) { /* half-decade steps, 1e-5 down to 1e-14 */
        const double rtol = 1e-5 * pow(10.0, -0.5 * k);
        long a, b;
        const double w = cvode_run(rtol, cr, n_io, &a, &b); /* one timed run, recording */
        double e = max_err(cr, ref, n_io);
        printf("  cvode rtol %.1e: max error %.3e m, %ld steps, %ld rhs, ~%.0f sim-s/wall-s\n",
               rtol, e, b, a, T_SIM / w);
        if (e <= 10 * e_plant && T_SIM / w > near_x) {
            near_x = T_SIM / w;
            near_rtol = rtol;
            near_e = e;
        }
        if (e < best_e) {
            best_e = e;
            best_rtol = rtol;
        }
        if (e <= e_plant) {
            chosen = rtol;
            e_cv = e;
            break;
        }
    }
    int matched = chosen > 0;
    if (!matched) {
        /* CVODE's error floor lies above the plant's error: compare with its most accurate
         * setting, which is still less accurate; the ratio is then a lower bound */
        chosen = best_rtol;
        e_cv = best_e;
        printf("cvode: does not reach the plant's accuracy (%.3e m) at any tolerance; its most "
               "accurate run (rtol %.1e, %.3e m) is used\n",
               e_plant, chosen, e_cv);
    }
    double cbest = 1e9;
    for (int r = 0; r < 3; r++) {
        cbest = fmin(cbest, cvode_run(chosen, NULL, n_io, &nrhs, &nst));
    }
    x_cv = T_SIM / cbest;
    printf("cvode: %.1f sim-s/wall-s  (Adams, rtol %.1e, max error %.3e m, %ld steps, %ld rhs)\n",
           x_cv, chosen, e_cv, nst, nrhs);
    printf("ratio: %s%.1f  (plant sim-s/wall-s over cvode's, plant error %.3e m vs cvode %.3e m)\n",
           matched ? "" : ">= ", x_plant / x_cv, e_plant, e_cv);
    if (near_rtol > 0) { /* a conservative figure: CVODE allowed 10x the plant's error */
        printf("ratio: %.1f against the fastest cvode run within 10x the plant's error (rtol %.1e, "
               "%.3e m, ~%.0f sim-s/wall-s, one run)\n",
               x_plant / near_x, near_rtol, near_e, near_x);
    }
    free(ref);
    free(pr);
    free(rk);
    free(cr);
    return 0;
}
