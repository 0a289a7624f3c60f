/* gamma while locked, from the plant's true crank angles. See vp/gstats.h. */
#include "vp/gstats.h"

#include "vp/vpmath.h"

#include <math.h>
#include <string.h>

void vp_gstats_init(vp_gstats_t *g)
{
    memset(g, 0, sizeof *g);
    g->first_lock_s = -1.0;
}

double vp_gstats_gamma_true_deg(const vp_pnode_t *pn)
{
    vp_truth_t t;
    vp_plant_truth(&pn->plant, &t);
    return vp_wrap180((t.phi[VP_CH2] - t.phi[VP_CH3]) * 180.0 / VP_PI);
}

void vp_gstats_tick(vp_gstats_t *g, const vp_pnode_t *pn)
{
    const int locked = pn->have_status && pn->status.state == VP_ST_LOCKED && pn->have_loop;
    if (locked && !g->locked) {
        g->lock_entries++;
        if (g->first_lock_s < 0.0) {
            g->first_lock_s = (double)pn->t_us * 1e-6;
        }
    }
    g->locked = locked;
    if (!locked) {
        return;
    }
    double ref = (double)pn->loop.gamma_ref_cdeg * 0.01;
    double e = vp_wrap180(vp_gstats_gamma_true_deg(pn) - ref);
    g->ticks_locked++;
    g->sum += e;
    g->sum2 += e * e;
    if (fabs(e) > g->peak) {
        g->peak = fabs(e);
    }
}

double vp_gstats_rms(const vp_gstats_t *g)
{
    return g->ticks_locked ? sqrt(g->sum2 / (double)g->ticks_locked) : 0.0;
}

double vp_gstats_mean(const vp_gstats_t *g)
{
    return g->ticks_locked ? g->sum / (double)g->ticks_locked : 0.0;
}

void vp_gstats_json(FILE *fp, const vp_gstats_t *g, const vp_pnode_t *pn)
{
    vp_truth_t t;
    vp_plant_truth(&pn->plant, &t);
    fprintf(
        fp,
        "\"w3_rad_s\":%.4f,\"gamma_true_deg\":%.4f,\"locked_s\":%.3f,\"gamma_err_rms_deg\":%.5f,"
        "\"gamma_err_peak_deg\":%.5f",
        t.dphi[VP_CH3], vp_gstats_gamma_true_deg(pn),
        (double)g->ticks_locked * (double)pn->io_us * 1e-6, vp_gstats_rms(g), g->peak);
}
