/*
 * The loop's quality from the plant's side: the true crank phase offset gamma (the model's
 * crank angles, never the controller's estimate) against the controller's gamma reference,
 * while the controller reports LOCKED. Fed after every tick with the node, whose STATUS and LOOP
 * views (vp_pnode_t.status, .loop) say when it is locked and what it aims at. Pure.
 */
#ifndef VP_GSTATS_H
#define VP_GSTATS_H

#include "vp/pnode.h"

#include <stdio.h>

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint64_t ticks_locked;
    uint64_t lock_entries; /* times the controller entered LOCKED */
    double sum, sum2;      /* gamma error (true - reference, deg) */
    double peak;           /* largest |error| while locked, deg */
    double first_lock_s;   /* simulated time of the first LOCKED tick, -1 none */
    int locked;
} vp_gstats_t;

void vp_gstats_init(vp_gstats_t *g);
/* after a tick: counts it when the controller's last STATUS said LOCKED */
void vp_gstats_tick(vp_gstats_t *g, const vp_pnode_t *pn);
double vp_gstats_rms(const vp_gstats_t *g);
double vp_gstats_mean(const vp_gstats_t *g);
/* the true gamma of the plant now, deg in (-180, 180] */
double vp_gstats_gamma_true_deg(const vp_pnode_t *pn);
/* the summaries' common fields, JSON without braces: "w3_rad_s", "gamma_true_deg" (the plant
 * now), "locked_s", "gamma_err_rms_deg", "gamma_err_peak_deg" (while locked) */
void vp_gstats_json(FILE *fp, const vp_gstats_t *g, const vp_pnode_t *pn);

#ifdef __cplusplus
}
#endif
#endif
