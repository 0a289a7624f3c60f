/* bench_variation: cells, results and options shared by the runner (bench_variation.c) and the
 * grid and its table (bench_variation_grid.c) */
#ifndef BENCH_VARIATION_H
#define BENCH_VARIATION_H

#include "vp/fw.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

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

/* why a cell is infeasible (bits of result_t.why) */
#define WHY_DIFF 1u /* the command difference d + lag d' exceeds 2 tau_max somewhere */
#define WHY_MEAN 2u /* the mean load does not fit what the difference leaves to the common part */

typedef struct {
    double need_d, need_sum; /* N m: max |tau2 - tau3|, mean(tau2 + tau3), ideal drives */
    double need_cmd;         /* N m: max |d + lag d'|, the command difference through the lag */
    double mean_lo, mean_hi; /* N m: the range of mean(tau2 + tau3) the split allows */
    double tau_drive;        /* drive limit N m */
    double tau_fw;           /* controller's limit N m */
    double t_lock;           /* s after START, < 0: never */
    double rms, peak;
    double tau_peak, t_sat, w_pp;
    double t_fault;             /* s after START of the FAULT, < 0: none */
    double base_rms, base_peak; /* baseline controller: the last 3 s, whatever its state */
    double base_tau_peak, base_t_sat;
    int feasible, drives_off, pass;
    int held;     /* infeasible by the estimate, yet held in spec */
    unsigned why; /* WHY_* when infeasible */
    uint8_t state, fault, base_state, base_fault;
    uint8_t tlim_drive; /* TORQUE_LIMIT: the drive the EMCY named, its lack and duration */
    float tlim_lack_nm, tlim_dur_s;
} result_t;

typedef struct {
    int grid, quick, baseline, jobs, events, starts;
    double dur;
    const char *csv;
    const char *trace; /* --trace FILE (--cell only) */
    cell_t one;
    int have_one;
} opts_t;

/* --set NAME=VALUE: controller parameters of the design's runs (not the baseline's) */
#define BENCH_MAX_SET 16
typedef struct {
    uint16_t index;
    float value;
} bench_set_t;

/* the --set parameters into a controller parameter set */
void bench_apply_sets(vp_fw_params_t *fp);
/* --events: plant events while LOCKED on the nine mismatched drives (bench_variation_events.c),
 * each the worst of `starts` STARTs 1/starts of a revolution apart; 0 ok */
int run_events(int starts);

int parse_cell(const char *s, cell_t *c);
/* the cells: one factor at a time (grid 0), or the grid (every combination of the axes, or the
 * quick one) and weak drives */
size_t make_cells(int grid, int quick, cell_t *out, size_t cap);
/* the table, the per-axis summary and the CSV; 0 ok, 2 the CSV cannot be written */
int report(const cell_t *cells, const result_t *res, size_t n, const opts_t *o);

#endif
