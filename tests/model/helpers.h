/* Shared helpers for the plant-model tests. */
#ifndef VP_TEST_HELPERS_H
#define VP_TEST_HELPERS_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "params_text.h"
#include "vp/freq.h"
#include "vp/vpmath.h"

#define RAD2DEG (180.0 / VP_PI)

static inline void must_set(vp_params_t *p, const char *k, const char *v)
{
    char err[256];
    if (vp_params_set(p, k, v, err, sizeof err)) {
        fprintf(stderr, "set %s=%s: %s\n", k, v, err);
        abort();
    }
}

static inline void must_init(vp_plant_t *pl, const vp_params_t *p)
{
    char err[256];
    if (vp_plant_start(pl, p, err, sizeof err)) {
        fprintf(stderr, "init: %s\n", err);
        abort();
    }
}

/* Analyse `periods` crank periods sampled at every physics step (samples = round(T/h)). Fills
 * fundamental (reference phi3 - phi0) and orbit shape. */
static inline void analyse_orbit(vp_plant_t *pl, int periods, vp_freq_orbit_t *o)
{
    double T = 2 * VP_PI / pl->p.omega;
    size_t n = (size_t)floor(periods * T / pl->p.h + 0.5);
    double *xs = malloc(n * sizeof *xs), *ys = malloc(n * sizeof *ys);
    vp_fourier_t f;
    vp_fourier_reset(&f);
    for (size_t i = 0; i < n; i++) {
        vp_truth_t t;
        vp_plant_truth(pl, &t);
        vp_fourier_add(&f, t.phi[VP_CH3] - pl->p.phi0, t.x1, t.y1, 1.0);
        xs[i] = t.x1;
        ys[i] = t.y1;
        vp_plant_step(pl);
    }
    vp_fourier_result(&f, o);
    vp_orbit_shape(xs, ys, n, o);
    free(xs);
    free(ys);
}

#endif
