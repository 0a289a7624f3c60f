/* vp-plant's outputs: the truth CSV, the JSON summary, the closing line. */
#include "vp_plant.h"

#include "vp/vpmath.h"

#include <inttypes.h>

static double gamma_true_deg(const vp_truth_t *t)
{
    return vp_wrap180((t->phi[VP_CH2] - t->phi[VP_CH3]) * 180.0 / VP_PI);
}

void vp_plant_csv_header(FILE *fp)
{
    fprintf(fp, "t_s,phi2_rad,phi3_rad,gamma_true_deg,w2_rad_s,w3_rad_s,tau_cmd2_Nm,"
                "tau_cmd3_Nm,tau_m2_Nm,tau_m3_Nm,tau_load3_Nm,x1_m,y1_m,enable\n");
}

void vp_plant_csv_row(FILE *fp, const vp_pnode_t *pn)
{
    vp_truth_t t;
    vp_plant_truth(&pn->plant, &t);
    fprintf(fp, "%.6f,%.9f,%.9f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.9f,%.9f,%u\n", t.t,
            t.phi[VP_CH2], t.phi[VP_CH3], gamma_true_deg(&t), t.dphi[VP_CH2], t.dphi[VP_CH3],
            t.tau_cmd[VP_CH2], t.tau_cmd[VP_CH3], t.tau_motor[VP_CH2], t.tau_motor[VP_CH3],
            t.tau_load[VP_CH3], t.x1, t.y1, (unsigned)pn->enable_flags);
}

void vp_plant_summary(FILE *fp, void *plant)
{
    const plant_prog_t *vp = plant;
    const vp_pnode_t *pn = &vp->pn;
    const vp_prun_stats_t *rs = &vp->run.st;
    vp_truth_t tr;
    vp_plant_truth(&pn->plant, &tr);
    fprintf(fp,
            "{\"node\":\"plant\",\"mode\":\"%s\",\"ticks\":%" PRIu64 ",\"sim_s\":%.6f,"
            "\"wall_s\":%.6f,\"tx_frames\":%" PRIu64 ",\"tx_fail\":%" PRIu64
            ",\"tx_retries\":%" PRIu64 ",\"reasks\":%" PRIu64 ",\"rx_frames\":%" PRIu64
            ",\"torque_ok\":%u,\"torque_late\":%" PRIu64 ",\"rx_rejected\":%u,"
            "\"rx_bad_id\":%u,\"rx_stale\":%u,\"rx_repeated\":%u,\"rx_bad_crc\":%u,"
            "\"rx_bad_dlc\":%u,\"ignored\":%" PRIu64 ",\"ticks_without_torque\":%" PRIu64
            ",\"wdg_trips\":%" PRIu64 ",\"lockstep_timeouts\":%" PRIu64 ",\"late_ticks\":%" PRIu64
            ",\"overruns\":%" PRIu64 ",\"max_late_us\":%.1f,\"rx_dropped\":%" PRIu64 ",",
            vp->o->realtime ? "realtime" : "lockstep", pn->tick, (double)pn->t_us * 1e-6,
            vp->wall_s, rs->tx_frames, rs->tx_fail, rs->tx_retries, rs->reasks, rs->rx_frames,
            (unsigned)pn->torque_ok, pn->torque_late, vp_rx_stats_rejected(&pn->rx), pn->rx.bad_id,
            pn->rx.stale, pn->rx.repeated, pn->rx.bad_crc, pn->rx.bad_dlc, pn->ignored,
            pn->ticks_without_torque, pn->wdg_trips, rs->lockstep_timeouts, rs->late_ticks,
            rs->overruns, (double)rs->max_late_ns * 1e-3, vp->can.cnt.rx_dropped);
    const vp_gstats_t *g = &vp->gs;
    vp_gstats_json(fp, g, pn);
    fprintf(fp,
            ",\"time_scale\":%.4f,\"ticks_degraded\":%" PRIu64 ",\"fw_state\":\"%s\","
            "\"fw_fault\":\"%s\",\"first_lock_s\":%.3f,\"lock_entries\":%" PRIu64
            ",\"gamma_err_mean_deg\":%.5f,\"drives_final\":\"%s\",\"epochs\":%" PRIu64
            ",\"rebinds\":%" PRIu64 ",\"dup_frames\":%" PRIu64 ",\"echoes\":%" PRIu64
            ",\"dup_ctl\":%" PRIu64 ",\"torque_unauth\":%" PRIu64 ",\"bound_token\":%u}\n",
            vp->run.cfg.time_scale, rs->ticks_degraded,
            pn->have_status ? vp_state_str(pn->status.state) : "none",
            pn->have_status ? vp_fault_str(pn->status.fault) : "none", g->first_lock_s,
            g->lock_entries, vp_gstats_mean(g),
            tr.tau_cmd[VP_CH2] == 0.0 && tr.tau_cmd[VP_CH3] == 0.0 ? "off" : "on", pn->epochs,
            pn->rebinds, pn->dup_frames, pn->echoes, pn->dup_ctl, pn->torque_unauth,
            (unsigned)pn->bound_token);
}

void vp_plant_report(const plant_prog_t *vp)
{
    const vp_pnode_t *pn = &vp->pn;
    const vp_prun_stats_t *rs = &vp->run.st;
    fprintf(stderr,
            "vp-plant: %" PRIu64 " ticks (%.3f s simulated) in %.3f s wall; %" PRIu64
            " lockstep timeouts (firmware lost), %" PRIu64 " late, %" PRIu64
            " overruns, %u rejected\n",
            pn->tick, (double)pn->t_us * 1e-6, vp->wall_s, rs->lockstep_timeouts, rs->late_ticks,
            rs->overruns, vp_rx_stats_rejected(&pn->rx));
}
