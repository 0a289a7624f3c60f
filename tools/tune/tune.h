/*
 * vp-tune: closed-loop scenario sets in process (plant node + controller core over in-memory
 * frames, lockstep), figures of merit, a weighted cost, sampling and NLopt search, shards.
 * One scenario file (INI) describes the plant, its variations, the command script, the seeds,
 * the cost weights and the search. See tools/README.md, "vp-tune".
 */
#ifndef VP_TUNE_H
#define VP_TUNE_H

#include "params_text.h"
#include "vp/fw.h"
#include "vp/model.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define TUNE_MAX_VARY 8
#define TUNE_MAX_VALS 64
#define TUNE_MAX_CMD 32
#define TUNE_MAX_GAINS 8
#define TUNE_MAX_SEEDS 100000
#define TUNE_KEY_LEN 64

typedef struct {
    char key[TUNE_KEY_LEN]; /* plant parameter (vp_params_set key) */
    int n;
    double v[TUNE_MAX_VALS];
} tune_vary_t;

enum { TUNE_CMD_START, TUNE_CMD_GAMMA, TUNE_CMD_STOP };
typedef struct {
    double t; /* s */
    int kind;
    double hz, deg;
} tune_cmd_t;

typedef struct {
    char name[TUNE_KEY_LEN];
    uint16_t index; /* object index of the controller parameter */
    double lo, hi;
} tune_gain_t;

/* figures of merit of one run */
enum {
    FOM_LOCK,   /* time to the first LOCKED state, s (duration when never) */
    FOM_RMS,    /* gamma RMS error after lock, plant truth vs the slewed reference, deg */
    FOM_PEAK,   /* its peak, deg */
    FOM_SETTLE, /* longest step settling time (truth within settle_tol of the target), s */
    FOM_OVER,   /* largest step overshoot, deg */
    FOM_TORQUE, /* peak |torque command| after lock, N m */
    FOM_SAT,    /* time with a torque command at the limit, s */
    FOM_FAULT,  /* latched fault bits of the controller (0 none) */
    FOM_COST,   /* the weighted sum */
    FOM_N
};
extern const char *const tune_fom_names[FOM_N];

enum { TUNE_M_NONE, TUNE_M_GRID, TUNE_M_LHS, TUNE_M_NLOPT };

typedef struct {
    char path[512];
    double duration; /* s simulated per run */
    double settle_tol_deg;
    vp_params_t plant;
    vp_fw_params_t fw;
    tune_vary_t vary[TUNE_MAX_VARY];
    int nvary;
    uint64_t seeds[TUNE_MAX_SEEDS];
    int nseeds;
    tune_cmd_t cmd[TUNE_MAX_CMD];
    int ncmd;
    double w[FOM_N]; /* cost weights (FOM_COST unused) */
    /* search */
    int method;
    tune_gain_t gain[TUNE_MAX_GAINS];
    int ngain;
    int samples;   /* LHS samples, or grid points per gain */
    int maxeval;   /* NLopt evaluations */
    double robust; /* 100: worst case; else the percentile of the family's costs */
    uint64_t lhs_seed;
    char algo[32]; /* bobyqa | neldermead */
} tune_scen_t;

/* scenario file; 0 ok, -1 with "file:line: message" */
int tune_scen_load(tune_scen_t *s, const char *path, char *err, size_t errlen);
/* plant variations x seeds */
int tune_nfam(const tune_scen_t *s);
/* plant parameters of family member fam (variation values and seed applied) */
int tune_fam_plant(const tune_scen_t *s, int fam, vp_params_t *p, uint64_t *seed, double *vals);
/* controller parameters with the gains x applied; 0 ok, -1 refused (*bad names the parameter) */
int tune_cand_params(const tune_scen_t *s, const double *x, vp_fw_params_t *p, const char **bad);

/* one closed-loop run: 0 ok, -1 setup failed (message) */
int tune_run(const tune_scen_t *s, const vp_fw_params_t *fw, int fam, double fom[FOM_N], char *err,
             size_t errlen);

/* the run set: candidates (gain vectors) x family; run id = cand * nfam + fam */
typedef struct {
    int ncand, cap;
    double *x;                 /* ncand x ngain */
    char (*bad)[TUNE_KEY_LEN]; /* "" or the parameter the check refused */
} tune_cands_t;

typedef struct {
    double fom[FOM_N];
    int32_t state; /* 0 not run, 1 done, 2 refused */
    int32_t pad;
} tune_res_t;

/* runs ids[0..n) on `workers` forked processes into res (indexed by run id); progress on a
 * terminal. Returns the count finished; *interrupted set on SIGINT (finished rows kept). */
long tune_pool_run(const tune_scen_t *s, const tune_cands_t *c, const long *ids, long n,
                   tune_res_t *res, int workers, int *interrupted);
int tune_cpus(void);

/* output */
void tune_csv_header(const tune_scen_t *s, FILE *o);
void tune_csv_row(const tune_scen_t *s, const tune_cands_t *c, long id, const tune_res_t *r,
                  FILE *o);
/* reads a CSV written by tune_csv_*: rows into res (state 1/2) and, for candidates, their
 * gains; the header must match. 0 ok, -1 with "file:line: message" */
int tune_csv_read(const tune_scen_t *s, tune_cands_t *c, tune_res_t *res, long nruns,
                  const char *path, char *err, size_t errlen);
/* robust cost of candidate k over the family; NAN when not all run; +INF when refused */
double tune_robust(const tune_scen_t *s, const tune_res_t *res, int k, int fom);
void tune_json(const tune_scen_t *s, const tune_cands_t *c, const tune_res_t *res, FILE *o);
int tune_best(const tune_scen_t *s, const tune_cands_t *c, const tune_res_t *res);

/* candidates */
int tune_cands_add(tune_cands_t *c, const tune_scen_t *s, const double *x);
void tune_cands_fixed(tune_cands_t *c, const tune_scen_t *s); /* defaults + grid or LHS */
void tune_defaults_x(const tune_scen_t *s, double *x);
/* candidates of the fixed set (defaults first) */
long tune_fixed_count(const tune_scen_t *s);
/* NLopt from candidate `start`, every evaluation the family on the pool; 0 ok, -1 failed */
int tune_nlopt(const tune_scen_t *s, tune_cands_t *c, tune_res_t *res, int workers, int start,
               int *interrupted);

#endif
