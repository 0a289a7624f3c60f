/* vp-tune: one closed-loop run (the plant node role and fwhost + the controller core exchange
 * encoded frames in memory, lockstep, as vp-loop does), and its figures of merit. */
#define _GNU_SOURCE
#include "fwhost.h"
#include "tune.h"
#include "vp/pnode.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int tune_nfam(const tune_scen_t *s)
{
    int n = s->nseeds;
    for (int i = 0; i < s->nvary; i++) {
        n *= s->vary[i].n;
    }
    return n;
}

int tune_fam_plant(const tune_scen_t *s, int fam, vp_params_t *p, uint64_t *seed, double *vals)
{
    *p = s->plant;
    *seed = s->seeds[fam % s->nseeds];
    p->seed = *seed;
    int r = fam / s->nseeds;
    for (int i = s->nvary - 1; i >= 0; i--) {
        const tune_vary_t *v = &s->vary[i];
        vals[i] = v->v[r % v->n];
        r /= v->n;
        char b[64], m[256];
        snprintf(b, sizeof b, "%.17g", vals[i]);
        if (vp_params_set(p, v->key, b, m, sizeof m) != 0) {
            return -1;
        }
    }
    return 0;
}

int tune_cand_params(const tune_scen_t *s, const double *x, vp_fw_params_t *p, const char **bad)
{
    *p = s->fw;
    for (int i = 0; i < s->ngain; i++) {
        if (vp_fw_param_set(p, s->gain[i].index, (float)x[i]) != 0) {
            *bad = s->gain[i].name;
            return -1;
        }
    }
    return vp_fw_params_check(p, bad);
}

static double wrap180(double d)
{
    d = fmod(d, 360.0);
    if (d > 180.0) {
        d -= 360.0;
    } else if (d <= -180.0) {
        d += 360.0;
    }
    return d;
}

typedef struct {
    double sum2, n2, peak, tau_peak, sat_ticks;
    double step_t, step_tgt, step_dir, step_last_out, over, settle;
    int in_step;
    double t_lock;
} acc_t;

static void step_close(acc_t *a)
{
    if (a->in_step) {
        double st = a->step_last_out > a->step_t ? a->step_last_out - a->step_t : 0;
        a->settle = fmax(a->settle, st);
        a->in_step = 0;
    }
}

static void apply_cmd(const tune_cmd_t *c, fwhost_t *fh, vp_pnode_t *pn, uint8_t *ctr, acc_t *a,
                      double g_now)
{
    vp_cmd_t m;
    memset(&m, 0, sizeof m);
    m.cmd = c->kind == TUNE_CMD_START   ? VP_CMD_START
            : c->kind == TUNE_CMD_GAMMA ? VP_CMD_SET
                                        : VP_CMD_STOP;
    m.mode = VP_MODE_PHASE;
    m.flags = c->kind == TUNE_CMD_START   ? (VP_CMD_F_OMEGA | VP_CMD_F_GAMMA | VP_CMD_F_MODE)
              : c->kind == TUNE_CMD_GAMMA ? VP_CMD_F_GAMMA
                                          : 0;
    m.omega_crads = vp_sat_i16((float)(c->hz * 2 * M_PI * 100.0));
    m.gamma_cdeg = vp_sat_i16((float)(c->deg * 100.0));
    m.counter = *ctr;
    *ctr = (uint8_t)((*ctr + 1u) & 0x0Fu);
    vp_can_frame_t f, tx[FWHOST_TX_MAX];
    vp_encode_cmd_fv(&m, &fh->fw.fv, &f); /* sealed as a tool seals it (this boot's value) */
    size_t n = fwhost_on_frame(fh, &f, tx, FWHOST_TX_MAX);
    for (size_t k = 0; k < n; k++) {
        vp_pnode_rx(pn, &tx[k]);
    }
    step_close(a);
    if (c->kind == TUNE_CMD_GAMMA) {
        a->in_step = 1;
        a->step_t = c->t;
        a->step_tgt = c->deg;
        a->step_dir = wrap180(c->deg - g_now) >= 0 ? 1 : -1;
        a->step_last_out = c->t;
    }
}

static void observe(acc_t *a, const vp_pnode_t *pn, const fwhost_t *fh, double t, double tau_lim,
                    double tol)
{
    const vp_plant_t *pl = &pn->plant;
    double g = wrap180((pl->phf[VP_CH2] - pl->phf[VP_CH3]) * (180.0 / M_PI));
    if (a->t_lock < 0 && fh->fw.state == VP_ST_LOCKED) {
        a->t_lock = t;
    }
    if (a->t_lock >= 0) {
        double e = wrap180((double)vp_fw_gamma_ref_deg(&fh->fw) - g);
        a->sum2 += e * e;
        a->n2 += 1;
        a->peak = fmax(a->peak, fabs(e));
    }
    for (int ch = 0; ch < 2; ch++) {
        double tau = fabs(pn->tau_cmd[ch]);
        if (a->t_lock >= 0) {
            a->tau_peak = fmax(a->tau_peak, tau); /* the spin-up runs at the limit anyway */
        }
        if (tau >= tau_lim) {
            a->sat_ticks += 1;
            break;
        }
    }
    if (a->in_step) {
        double d = wrap180(g - a->step_tgt);
        a->over = fmax(a->over, d * a->step_dir);
        if (fabs(d) > tol) {
            a->step_last_out = t;
        }
    }
}

static int setup(const tune_scen_t *s, const vp_fw_params_t *fw, int fam, vp_pnode_t *pn,
                 fwhost_t *fh, char *err, size_t errlen)
{
    vp_params_t p;
    uint64_t seed;
    double vals[TUNE_MAX_VARY];
    if (tune_fam_plant(s, fam, &p, &seed, vals) != 0) {
        snprintf(err, errlen, "plant variation %d refused", fam);
        return -1;
    }
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    cfg.lockstep = true;
    if (vp_pnode_init(pn, &p, &cfg, err, errlen) != 0) {
        return -1;
    }
    if (fwhost_init(fh, fw) != 0) {
        snprintf(err, errlen, "controller parameters refused");
        return -1;
    }
    return 0;
}

int tune_run(const tune_scen_t *s, const vp_fw_params_t *fw, int fam, double fom[FOM_N], char *err,
             size_t errlen)
{
    static vp_pnode_t pn;
    static fwhost_t fh;
    if (setup(s, fw, fam, &pn, &fh, err, errlen) != 0) {
        return -1;
    }
    acc_t a;
    memset(&a, 0, sizeof a);
    a.t_lock = -1;
    double tau_lim = 0.999 * fmin((double)fw->tau_max, pn.plant.p.tau_max);
    uint64_t ticks = (uint64_t)llround(s->duration * 1e6 / pn.io_us);
    uint8_t ctr = 0;
    int ci = 0;
    vp_can_frame_t tx[VP_PNODE_TX_MAX], ftx[FWHOST_TX_MAX];
    while (pn.tick < ticks) {
        double t = (double)pn.t_us * 1e-6;
        while (ci < s->ncmd && s->cmd[ci].t <= t + 1e-9 &&
               (s->cmd[ci].kind != TUNE_CMD_START || fh.fw.state == VP_ST_IDLE)) {
            double g = wrap180((pn.plant.phf[VP_CH2] - pn.plant.phf[VP_CH3]) * (180.0 / M_PI));
            apply_cmd(&s->cmd[ci++], &fh, &pn, &ctr, &a, g);
        }
        size_t n = vp_pnode_begin_tick(&pn, tx, VP_PNODE_TX_MAX);
        for (size_t k = 0; k < n; k++) {
            size_t m = fwhost_on_frame(&fh, &tx[k], ftx, FWHOST_TX_MAX);
            for (size_t j = 0; j < m; j++) {
                vp_pnode_rx(&pn, &ftx[j]);
            }
        }
        vp_pnode_end_tick(&pn);
        observe(&a, &pn, &fh, (double)pn.t_us * 1e-6, tau_lim, s->settle_tol_deg);
    }
    step_close(&a);
    double dt = pn.io_us * 1e-6;
    fom[FOM_LOCK] = a.t_lock >= 0 ? a.t_lock : s->duration;
    fom[FOM_RMS] = a.n2 > 0 ? sqrt(a.sum2 / a.n2) : 180.0;
    fom[FOM_PEAK] = a.n2 > 0 ? a.peak : 180.0;
    fom[FOM_SETTLE] = a.settle;
    fom[FOM_OVER] = a.over;
    fom[FOM_TORQUE] = a.tau_peak;
    fom[FOM_SAT] = a.sat_ticks * dt;
    fom[FOM_FAULT] = fh.fw.faults;
    double c = 0;
    for (int i = 0; i < FOM_COST; i++) {
        c += s->w[i] * (i == FOM_FAULT ? (fom[i] != 0) : fom[i]);
    }
    fom[FOM_COST] = c;
    return 0;
}
