/* vp-tune: candidates (defaults, grid, Latin hypercube) and the NLopt search. */
#define _GNU_SOURCE
#include "tune.h"

#include <math.h>
#include <nlopt.h>
#include <stdlib.h>
#include <string.h>

void tune_defaults_x(const tune_scen_t *s, double *x)
{
    static vp_fw_t tmp;
    vp_fw_init(&tmp, &s->fw);
    for (int i = 0; i < s->ngain; i++) {
        float v = 0;
        vp_fw_od_read(&tmp, s->gain[i].index, 0, &v);
        x[i] = v;
    }
}

int tune_cands_add(tune_cands_t *c, const tune_scen_t *s, const double *x)
{
    if (c->ncand >= c->cap) {
        return -1; /* the result array was sized for cap candidates */
    }
    int k = c->ncand++;
    memcpy(&c->x[(size_t)k * (size_t)s->ngain], x, sizeof(double) * (size_t)s->ngain);
    vp_fw_params_t p;
    const char *bad = NULL;
    c->bad[k][0] = 0;
    if (tune_cand_params(s, x, &p, &bad) != 0) {
        snprintf(c->bad[k], sizeof c->bad[k], "%s", bad ? bad : "check");
    }
    return k;
}

static uint64_t splitmix(uint64_t *st)
{
    uint64_t z = (*st += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double u01(uint64_t *st)
{
    return (double)(splitmix(st) >> 11) * (1.0 / 9007199254740992.0);
}

static void lhs(tune_cands_t *c, const tune_scen_t *s)
{
    int n = s->samples;
    uint64_t st = s->lhs_seed;
    int *perm = malloc(sizeof(int) * (size_t)n * TUNE_MAX_GAINS);
    for (int d = 0; d < s->ngain; d++) {
        int *p = &perm[(size_t)d * (size_t)n];
        for (int i = 0; i < n; i++) {
            p[i] = i;
        }
        for (int i = n - 1; i > 0; i--) {
            int j = (int)(splitmix(&st) % (uint64_t)(i + 1));
            int t = p[i];
            p[i] = p[j];
            p[j] = t;
        }
    }
    for (int i = 0; i < n; i++) {
        double x[TUNE_MAX_GAINS];
        for (int d = 0; d < s->ngain; d++) {
            const tune_gain_t *g = &s->gain[d];
            x[d] = g->lo +
                   (g->hi - g->lo) * ((perm[(size_t)d * (size_t)n + (size_t)i] + u01(&st)) / n);
        }
        tune_cands_add(c, s, x);
    }
    free(perm);
}

static void grid(tune_cands_t *c, const tune_scen_t *s)
{
    long total = 1;
    for (int d = 0; d < s->ngain; d++) {
        total *= s->samples;
    }
    for (long i = 0; i < total; i++) {
        double x[TUNE_MAX_GAINS];
        long r = i;
        for (int d = s->ngain - 1; d >= 0; d--) {
            const tune_gain_t *g = &s->gain[d];
            int j = (int)(r % s->samples);
            r /= s->samples;
            x[d] = s->samples == 1 ? 0.5 * (g->lo + g->hi)
                                   : g->lo + (g->hi - g->lo) * j / (s->samples - 1);
        }
        tune_cands_add(c, s, x);
    }
}

long tune_fixed_count(const tune_scen_t *s)
{
    long n = 1;
    if (s->method == TUNE_M_GRID) {
        for (int d = 0; d < s->ngain; d++) {
            n *= s->samples;
        }
        return 1 + n;
    }
    return 1 + (s->method == TUNE_M_LHS || s->method == TUNE_M_NLOPT ? s->samples : 0);
}

void tune_cands_fixed(tune_cands_t *c, const tune_scen_t *s)
{
    double x[TUNE_MAX_GAINS];
    tune_defaults_x(s, x);
    tune_cands_add(c, s, x);
    if (s->method == TUNE_M_GRID) {
        grid(c, s);
    } else if (s->method == TUNE_M_LHS || s->method == TUNE_M_NLOPT) {
        lhs(c, s);
    }
}

typedef struct {
    const tune_scen_t *s;
    tune_cands_t *c;
    tune_res_t *res;
    int workers;
    int interrupted;
    nlopt_opt opt;
} opt_t;

static double objective(unsigned n, const double *u, double *grad, void *data)
{
    (void)grad;
    opt_t *o = data;
    const tune_scen_t *s = o->s;
    double x[TUNE_MAX_GAINS];
    for (unsigned d = 0; d < n; d++) {
        x[d] = s->gain[d].lo + (s->gain[d].hi - s->gain[d].lo) * u[d];
    }
    int k = tune_cands_add(o->c, s, x);
    if (k < 0 || o->interrupted) {
        return HUGE_VAL;
    }
    int nfam = tune_nfam(s);
    if (o->c->bad[k][0]) {
        for (int i = 0; i < nfam; i++) {
            o->res[(long)k * nfam + i].state = 2; /* refused: recorded, not run */
        }
        return 1e9;
    }
    long *ids = malloc(sizeof(long) * (size_t)nfam);
    for (int i = 0; i < nfam; i++) {
        ids[i] = (long)k * nfam + i;
    }
    tune_pool_run(s, o->c, ids, nfam, o->res, o->workers, &o->interrupted);
    free(ids);
    if (o->interrupted) {
        nlopt_force_stop(o->opt);
        return HUGE_VAL;
    }
    double v = tune_robust(s, o->res, k, FOM_COST);
    return isfinite(v) ? v : 1e9;
}

int tune_nlopt(const tune_scen_t *s, tune_cands_t *c, tune_res_t *res, int workers, int start,
               int *interrupted)
{
    unsigned n = (unsigned)s->ngain;
    int bob = strcmp(s->algo, "bobyqa") == 0 && n >= 2;
    nlopt_opt opt = nlopt_create(bob ? NLOPT_LN_BOBYQA : NLOPT_LN_NELDERMEAD, n);
    double lo[TUNE_MAX_GAINS], hi[TUNE_MAX_GAINS], u[TUNE_MAX_GAINS], step[TUNE_MAX_GAINS], f;
    for (unsigned d = 0; d < n; d++) {
        const tune_gain_t *g = &s->gain[d];
        lo[d] = 0;
        hi[d] = 1;
        u[d] = (c->x[(size_t)start * n + d] - g->lo) / (g->hi - g->lo);
        u[d] = u[d] < 0 ? 0 : u[d] > 1 ? 1 : u[d];
        step[d] = 0.15;
    }
    opt_t o = {s, c, res, workers, 0, opt};
    nlopt_set_lower_bounds(opt, lo);
    nlopt_set_upper_bounds(opt, hi);
    nlopt_set_initial_step(opt, step);
    nlopt_set_min_objective(opt, objective, &o);
    nlopt_set_maxeval(opt, s->maxeval);
    nlopt_set_xtol_rel(opt, 1e-3);
    nlopt_result r = nlopt_optimize(opt, u, &f);
    nlopt_destroy(opt);
    *interrupted = o.interrupted;
    return r < 0 && r != NLOPT_FORCED_STOP && r != NLOPT_ROUNDOFF_LIMITED ? -1 : 0;
}
