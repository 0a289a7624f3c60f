/*
 * vp-loop: plant node and firmware in one process over the in-memory bus,
 * lockstep. The same node code (vp_pnode and its runner vp_prun, fwhost + vp_fw)
 * and the same frames as a vp-plant + vp-fw run over vcan, so the two give
 * byte-identical bus logs; no kernel CAN needed, as fast as the machine allows.
 * The controller is the runner's in-process peer: before the plant waits for
 * frames, the controller works everything it was sent.
 */
#define _GNU_SOURCE
#include "fwhost.h"
#include "hal/cli.h"
#include "hal/clock.h"
#include "hal/log.h"
#include "hal/membus.h"
#include "params_load.h"
#include "vp/gstats.h"
#include "vp/prun.h"
#include "vp/vpmath.h"

#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define PROG "vp-loop"

static void usage(FILE *o)
{
    fprintf(o, "usage: vp-loop [options]\n"
               "Plant and firmware in one process over the in-memory CAN bus, in lockstep.\n\n"
               "  -n, --ticks N          ticks to run (default 10000)\n"
               "  -c, --config FILE      plant parameters (INI)\n"
               "  -p, --preset NAME      plant preset\n"
               "  -s, --set KEY=VALUE    plant parameter override (repeatable)\n"
               "  -f, --fw-set NAME=VAL  firmware parameter (repeatable, see vp-fw --list-params)\n"
               "      --autostart HZ,DEG firmware START at the first tick\n"
               "  -l, --log FILE         candump log of the bus (simulated time stamps)\n"
               "      --log-iface NAME   interface name in the log (default vcan0)\n"
               "      --summary FILE     JSON summary (\"-\" = stdout)\n"
               "  -q, --quiet            no summary line on stderr at the end\n"
               "  -h, --help             this text\n\n"
               "At the end one line on stderr: ticks, simulated and wall time, controller\n"
               "state and fault, frames rejected (unless -q).\n"
               "Exit status: 0 ok, 1 I/O error, 2 bad option or parameter.\n");
}

typedef struct {
    uint64_t ticks;
    const char *config, *preset, *logpath, *log_iface, *sumpath;
    hal_cli_list_t sets, fwsets;
    int autostart, quiet;
    float as_hz, as_deg;
} loop_opts_t;

typedef struct {
    vp_pnode_t pn;
    vp_prun_t run;
    fwhost_t fh;
    hal_membus_t bus;
    hal_can_t pc, fc; /* the plant's and the controller's port */
    int ports;
    hal_canrec_t rec;
    vp_gstats_t gs;
    double wall_s;
} loop_t;

static int opt_autostart(void *ctx, const char *arg)
{
    char err[160];
    loop_opts_t *o = ctx;
    if (fwhost_parse_autostart(arg, &o->as_hz, &o->as_deg, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    o->autostart = 1;
    return 0;
}

/* 0 run, 1 done (help), 2 bad command line */
static int parse_options(loop_opts_t *o, int argc, char **argv)
{
    memset(o, 0, sizeof *o);
    o->ticks = 10000;
    o->log_iface = "vcan0";
    const hal_cli_opt_t t[] = {
        {"ticks", 'n', HAL_OPT_U64, &o->ticks, 0, 0, NULL},
        {"config", 'c', HAL_OPT_STR, &o->config, 0, 0, NULL},
        {"preset", 'p', HAL_OPT_STR, &o->preset, 0, 0, NULL},
        {"set", 's', HAL_OPT_LIST, &o->sets, 0, 0, NULL},
        {"fw-set", 'f', HAL_OPT_LIST, &o->fwsets, 0, 0, NULL},
        {"autostart", 0, HAL_OPT_CALL, NULL, 0, 0, opt_autostart},
        {"log", 'l', HAL_OPT_STR, &o->logpath, 0, 0, NULL},
        {"log-iface", 0, HAL_OPT_STR, &o->log_iface, 0, 0, NULL},
        {"summary", 0, HAL_OPT_STR, &o->sumpath, 0, 0, NULL},
        {"quiet", 'q', HAL_OPT_FLAG, &o->quiet, 0, 0, NULL},
    };
    int r = hal_cli_getopt(PROG, t, sizeof t / sizeof t[0], 0, o, usage, argc, argv, NULL);
    if (r == 0 && o->ticks == 0) {
        return hal_cli_opt_bad(PROG, "--ticks", "0", "is not a positive count");
    }
    return r;
}

/* the plant node and the controller from the options; 0 ok, 2 bad parameter */
static int setup(loop_t *lp, const loop_opts_t *o)
{
    char err[256];
    vp_params_t p;
    if (vp_params_build_node(&p, PROG, o->preset, o->config, o->sets.v, o->sets.n) != 0) {
        return 2;
    }
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    if (vp_pnode_init(&lp->pn, &p, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    for (int i = 0; i < o->fwsets.n; i++) {
        if (fwhost_param_set_kv(&fp, o->fwsets.v[i], err, sizeof err) != 0) {
            fprintf(stderr, PROG ": %s\n", err);
            return 2;
        }
    }
    if (fwhost_start(&lp->fh, &fp, o->autostart, o->as_hz, o->as_deg, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    return 0;
}

static void record(void *ctx, uint64_t t_us, const vp_can_frame_t *f)
{
    hal_canrec_push(&((loop_t *)ctx)->rec, t_us, f);
}

/* the controller, in process: everything that arrived, answered at once */
static void controller(void *ctx)
{
    loop_t *lp = ctx;
    vp_can_frame_t f, tx[FWHOST_TX_MAX];
    while (hal_can_recv(&lp->fc, &f, 0) == 1) {
        size_t m = fwhost_on_frame(&lp->fh, &f, tx, FWHOST_TX_MAX);
        for (size_t k = 0; k < m; k++) {
            hal_can_send(&lp->fc, &tx[k]);
        }
    }
}

static void summary(FILE *fp, void *ctx)
{
    const loop_t *lp = ctx;
    const vp_pnode_t *pn = &lp->pn;
    const vp_fw_t *fw = &lp->fh.fw;
    fprintf(fp,
            "{\"node\":\"loop\",\"ticks\":%" PRIu64 ",\"wall_s\":%.6f,\"ticks_per_s\":%.1f,"
            "\"plant_tx\":%" PRIu64 ",\"plant_rx\":%" PRIu64 ",\"torque_ok\":%u,"
            "\"plant_rejected\":%u,\"lockstep_misses\":%" PRIu64 ",\"fw_rx_ok\":%u,"
            "\"fw_rejected\":%u,\"fw_state\":\"%s\",\"fw_fault\":\"%s\","
            "\"membus_dropped\":%" PRIu64 ",",
            pn->tick, lp->wall_s, (double)pn->tick / lp->wall_s, lp->run.st.tx_frames,
            lp->run.st.rx_frames, (unsigned)pn->torque_ok, vp_rx_stats_rejected(&pn->rx),
            pn->ticks_without_torque, fw->rx.ok, vp_rx_stats_rejected(&fw->rx),
            vp_state_str(fw->state), vp_fault_str(fw->fault),
            lp->pc.cnt.rx_dropped + lp->fc.cnt.rx_dropped);
    vp_gstats_json(fp, &lp->gs, pn);
    fprintf(fp, "}\n");
}

static void after_tick(void *ctx, unsigned ev)
{
    loop_t *lp = ctx;
    (void)ev;
    vp_gstats_tick(&lp->gs, &lp->pn);
}

/* the one cleanup path; returns rc, or 1 when closing failed */
static int cleanup(loop_t *lp, int rc)
{
    char err[160];
    if (hal_canrec_close(&lp->rec, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        rc = 1;
    }
    if (lp->ports) {
        hal_can_close(&lp->pc);
        hal_can_close(&lp->fc);
        lp->ports = 0;
    }
    return rc;
}

int main(int argc, char **argv)
{
    static loop_opts_t o;
    static loop_t lp;
    char err[256];
    int r = parse_options(&o, argc, argv);
    if (r == 0) {
        r = setup(&lp, &o);
    }
    if (r != 0) {
        return r == 1 ? 0 : r;
    }
    hal_membus_init(&lp.bus, o.log_iface);
    if (hal_membus_open(&lp.bus, &lp.pc) != 0 || hal_membus_open(&lp.bus, &lp.fc) != 0) {
        fprintf(stderr, PROG ": membus: no free port\n");
        return 1;
    }
    lp.ports = 1;
    if (hal_canrec_open(&lp.rec, o.logpath, NULL, o.log_iface, 0, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return cleanup(&lp, 1);
    }
    const vp_prun_env_t env = {hal_clock_now_ctx,
                               hal_clock_sleep_until_ctx,
                               NULL,
                               hal_canrec_on(&lp.rec) ? record : NULL,
                               controller,
                               &lp};
    vp_prun_init(&lp.run, &lp.pn, &lp.pc, NULL, &env);
    vp_gstats_init(&lp.gs);
    if (vp_prun_run(&lp.run, o.ticks, after_tick, &lp) != 0) {
        fprintf(stderr, PROG ": membus: %s\n", lp.pc.err);
        return cleanup(&lp, 1);
    }
    lp.wall_s = vp_prun_wall_s(&lp.run);
    r = cleanup(&lp, 0);
    if (r == 0 && o.sumpath && hal_cli_write_file(o.sumpath, summary, &lp) != 0) {
        r = 1;
    }
    if (!o.quiet) {
        fprintf(stderr,
                PROG ": %" PRIu64 " ticks (%.3f s simulated) in %.3f s wall; controller %s, "
                     "fault %s; %u rejected by the plant, %u by the controller\n",
                lp.pn.tick, (double)lp.pn.t_us * 1e-6, lp.wall_s, vp_state_str(lp.fh.fw.state),
                vp_fault_str(lp.fh.fw.fault), vp_rx_stats_rejected(&lp.pn.rx),
                vp_rx_stats_rejected(&lp.fh.fw.rx));
    }
    return r;
}
