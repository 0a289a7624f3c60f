/*
 * vp-plant: the plant as a CAN node. The model, the node role and its runner are pure
 * libraries (vp_model, vp_pnode, vp_prun); this program binds them to a SocketCAN interface
 * and the monotonic clock, and is the time master of the bus.
 *
 *   lockstep  (default): every tick waits for the firmware's TORQUE answer while
 *             the firmware lives; silent for the peer timeout it is dead (counted,
 *             reported, the drive watchdog cuts torque)
 *   realtime: ticks on absolute CLOCK_MONOTONIC deadlines, at --time-scale of wall
 *             speed; late ticks and overruns are counted and reported
 */
#define _GNU_SOURCE
#include "hal/clock.h"
#include "hal/socketcan.h"
#include "params_load.h"
#include "vp_plant.h"

#include <errno.h>
#include <float.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <string.h>

#define PROG "vp-plant"

static void usage(FILE *o)
{
    fprintf(
        o,
        "usage: vp-plant [options]\n"
        "The vibratory machine (paper's 4-DOF model, crank drives, encoders, accelerometer)\n"
        "as a CAN node: sends SYNC, ACC, ENC each I/O period, applies the TORQUE answers.\n\n"
        "  -i, --iface IF          CAN interface (default vcan0)\n"
        "  -c, --config FILE       plant parameters (INI; see plant/sim/baseline.ini)\n"
        "  -p, --preset NAME       paper preset (vp-sim --list-presets)\n"
        "  -s, --set KEY=VALUE     override one parameter (repeatable; see --list-params)\n"
        "      --list-params       print the parameter table (with the values in effect) and "
        "exit\n"
        "  -n, --ticks N           stop after N ticks (default: run until signalled)\n"
        "  -d, --duration S        stop after S simulated seconds\n"
        "      --realtime          pace ticks on CLOCK_MONOTONIC deadlines (default lockstep)\n"
        "      --time-scale F      real time at F of wall speed, 0 < F <= 10 (default 1; e.g.\n"
        "                          0.2 where the machine cannot keep 1 kHz)\n"
        "      --lockstep-timeout MS  lockstep: a firmware silent this long (wall time, default\n"
        "                          3000, below the firmware's 5000 so that a lost TORQUE\n"
        "                          resumes the run before it gives up on the plant) is dead:\n"
        "                          reported, counted, the drive watchdog cuts torque at once,\n"
        "                          ticks go on at one per period; a slow one is waited for\n"
        "      --reask-ms MS       lockstep: no answer after MS of silence (wall), the tick's\n"
        "                          frames are sent once more, and after every MS more up to\n"
        "                          the lockstep timeout (default 0: never; below the\n"
        "                          lockstep timeout). For links that can lose a frame (a\n"
        "                          serial CAN adapter, netem): the run goes on, counted\n"
        "                          (reasks), but it is no longer the exact run\n"
        "      --wdg-ms MS         drive watchdog: torque off after MS without TORQUE (default "
        "20)\n"
        "  -l, --log FILE          record the bus as this node sees it, candump -l format,\n"
        "                          stamped with simulated time (lockstep) or wall time\n"
        "      --log-iface NAME    interface name written in the log (default: the interface)\n"
        "      --blackbox FILE     flight recorder: keep the last 524288 frames in memory and\n"
        "                          write them to FILE (candump -l, same stamps as --log) at\n"
        "                          exit (not after SIGKILL or a crash); no system call per\n"
        "                          frame\n"
        "      --csv FILE          truth trace (time, crank angles, gamma, speeds, torques, x1, "
        "y1)\n"
        "      --csv-every N       one CSV row every N ticks (default 1)\n"
        "      --summary FILE      JSON summary at exit (\"-\" = stdout): counters, the "
        "firmware's\n"
        "                          last state and fault, gamma RMS/peak while it was LOCKED\n"
        "                          (true crank angles against its gamma reference)\n"
        "      --wait-peer MS      before the first tick, wait up to MS for any frame (firmware\n"
        "                          heartbeat); default 0 = start at once\n"
        "  -q, --quiet             no progress on stderr\n"
        "  -h, --help\n\n"
        "Exit status: 0 ok, 1 runtime failure (CAN error), 2 bad option or parameter.\n");
}

/* 0 run, 1 done (help), 2 bad command line */
static int parse_options(plant_opts_t *o, int argc, char **argv)
{
    memset(o, 0, sizeof *o);
    o->iface = "vcan0";
    o->csv_every = 1;
    o->peer_timeout_ms = VP_PRUN_PEER_TIMEOUT_US / 1000;
    o->time_scale = 1.0;
    o->wdg_ms = 20;
    const hal_cli_opt_t t[] = {
        /* the bus */
        {"iface", 'i', HAL_OPT_STR, &o->iface, 0, 0, NULL},
        {"wait-peer", 0, HAL_OPT_LONG, &o->wait_peer_ms, 0, 3600000, NULL},
        {"log", 'l', HAL_OPT_STR, &o->logpath, 0, 0, NULL},
        {"log-iface", 0, HAL_OPT_STR, &o->log_iface, 0, 0, NULL},
        {"blackbox", 0, HAL_OPT_STR, &o->bbpath, 0, 0, NULL},
        /* the parameters */
        {"config", 'c', HAL_OPT_STR, &o->config, 0, 0, NULL},
        {"preset", 'p', HAL_OPT_STR, &o->preset, 0, 0, NULL},
        {"set", 's', HAL_OPT_LIST, &o->sets, 0, 0, NULL},
        {"list-params", 0, HAL_OPT_FLAG, &o->list_params, 0, 0, NULL},
        /* the run and its pacing */
        {"ticks", 'n', HAL_OPT_U64, &o->max_ticks, 0, 0, NULL},
        {"duration", 'd', HAL_OPT_POS, &o->duration, 0, DBL_MAX, NULL},
        {"realtime", 0, HAL_OPT_FLAG, &o->realtime, 0, 0, NULL},
        {"time-scale", 0, HAL_OPT_POS, &o->time_scale, 0, 10.0, NULL},
        {"lockstep-timeout", 0, HAL_OPT_LONG, &o->peer_timeout_ms, 1, 3600000, NULL},
        {"peer-timeout-ms", 0, HAL_OPT_LONG, &o->peer_timeout_ms, 1, 3600000, NULL},
        {"reask-ms", 0, HAL_OPT_LONG, &o->reask_ms, 0, 3600000, NULL},
        {"wdg-ms", 0, HAL_OPT_LONG, &o->wdg_ms, 1, 3600000, NULL},
        /* the outputs */
        {"csv", 0, HAL_OPT_STR, &o->csvpath, 0, 0, NULL},
        {"csv-every", 0, HAL_OPT_INT, &o->csv_every, 1, 3600000, NULL},
        {"summary", 0, HAL_OPT_STR, &o->sumpath, 0, 0, NULL},
        {"quiet", 'q', HAL_OPT_FLAG, &o->quiet, 0, 0, NULL},
    };
    int r = hal_cli_getopt(PROG, t, sizeof t / sizeof t[0], 0, NULL, usage, argc, argv, NULL);
    if (r == 0 && o->reask_ms > 0 && o->reask_ms >= o->peer_timeout_ms) {
        fprintf(stderr, PROG ": --reask-ms %ld must be below --lockstep-timeout %ld\n", o->reask_ms,
                o->peer_timeout_ms);
        return 2;
    }
    return r;
}

/* parameters, node and runner from the options; 0 ok, 2 bad parameter */
static int setup(plant_prog_t *vp, const plant_opts_t *o)
{
    char err[256];
    vp_params_t p;
    if (vp_params_build_node(&p, PROG, o->preset, o->config, o->sets.v, o->sets.n) != 0) {
        return 2;
    }
    if (o->list_params) {
        vp_params_print_list(stdout, &p);
        return 1;
    }
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    cfg.lockstep = !o->realtime;
    cfg.wdg_timeout_us = (uint32_t)o->wdg_ms * 1000u;
    if (vp_pnode_init(&vp->pn, &p, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    vp->o = o;
    vp_gstats_init(&vp->gs);
    return 0;
}

static int stop_requested(void *ctx)
{
    (void)ctx;
    return hal_cli_stop_requested();
}

static void record(void *ctx, uint64_t t_us, const vp_can_frame_t *f)
{
    hal_canrec_push(&((plant_prog_t *)ctx)->rec, t_us, f);
}

/* the recorders, the bus and the CSV; 0 ok, 1 failed (with message; cleanup closes) */
static int open_io(plant_prog_t *vp)
{
    const plant_opts_t *o = vp->o;
    char err[256];
    const char *lif = o->log_iface ? o->log_iface : o->iface;
    if (hal_canrec_open(&vp->rec, o->logpath, o->bbpath, lif, 1u << 19, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 1;
    }
    hal_socketcan_opts_t so = {0};
    if (hal_socketcan_open(&vp->can, o->iface, &so, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 1;
    }
    vp->have_can = 1;
    if (o->csvpath) {
        vp->csv = hal_cli_open_out(o->csvpath);
        if (!vp->csv) {
            fprintf(stderr, PROG ": %s: %s\n", o->csvpath, strerror(errno));
            return 1;
        }
        vp_plant_csv_header(vp->csv);
    }
    vp_prun_cfg_t rc;
    vp_prun_cfg_default(&rc);
    rc.pace = o->realtime ? VP_PACE_REALTIME : VP_PACE_LOCKSTEP;
    rc.peer_timeout_us = (uint32_t)o->peer_timeout_ms * 1000u;
    rc.reask_us = (uint32_t)o->reask_ms * 1000u;
    rc.time_scale = o->time_scale;
    const vp_prun_env_t env = {hal_clock_now_ctx,
                               hal_clock_sleep_until_ctx,
                               stop_requested,
                               hal_canrec_on(&vp->rec) ? record : NULL,
                               NULL,
                               vp};
    vp_prun_init(&vp->run, &vp->pn, &vp->can, &rc, &env);
    return 0;
}

/* the one cleanup path: whatever is open is closed; returns the exit status */
static int cleanup(plant_prog_t *vp)
{
    char err[160];
    hal_cli_close_out(vp->csv);
    vp->csv = NULL;
    if (hal_canrec_close(&vp->rec, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        vp->rc = 1;
    }
    if (vp->have_can) {
        hal_can_close(&vp->can);
        vp->have_can = 0;
    }
    return vp->rc;
}

static void after_tick(void *ctx, unsigned ev)
{
    plant_prog_t *vp = ctx;
    const plant_opts_t *o = vp->o;
    if ((ev & VP_PRUN_EV_TX_FAIL) && !o->quiet) {
        fprintf(stderr, PROG ": send: %s\n", vp->can.err);
    }
    if (ev & VP_PRUN_EV_PEER_LOST) {
        fprintf(stderr,
                PROG ": tick %" PRIu64 ": no frame from the firmware for %.1f s in lockstep: it "
                     "is lost (dead, not slow); ticking on at one per period, the drive watchdog "
                     "cuts torque\n",
                vp->run.ev_tick, (double)o->peer_timeout_ms * 1e-3);
    }
    if (ev & VP_PRUN_EV_REASK) {
        fprintf(stderr,
                PROG ": tick %" PRIu64 ": no answer for %.1f s in lockstep: the tick's frames sent "
                     "once more (re-ask %" PRIu64 "; a frame lost on the way?)\n",
                vp->run.ev_tick, (double)o->reask_ms * 1e-3, vp->run.st.reasks);
    }
    if ((ev & VP_PRUN_EV_RESUMED) && !o->quiet) {
        fprintf(stderr, PROG ": tick %" PRIu64 ": TORQUE seen, lockstep resumed\n",
                vp->run.ev_tick);
    }
    if (ev & VP_PRUN_EV_RX_ERROR) {
        fprintf(stderr, PROG ": receive: %s\n", vp->can.err);
        vp->rc = 1;
    }
    if (vp->pn.wdg_tripped && vp->pn.wdg_trips != vp->wdg_reported) {
        vp->wdg_reported = vp->pn.wdg_trips;
        fprintf(stderr,
                PROG ": tick %" PRIu64 ": drive watchdog: no TORQUE for %ld ms, torque off\n",
                vp->run.ev_tick, o->wdg_ms);
    }
    vp_gstats_tick(&vp->gs, &vp->pn);
    if (vp->csv && vp->pn.tick % (uint64_t)o->csv_every == 0) {
        vp_plant_csv_row(vp->csv, &vp->pn);
    }
}

int main(int argc, char **argv)
{
    static plant_opts_t o;
    static plant_prog_t vp;
    int r = parse_options(&o, argc, argv);
    if (r == 0) {
        r = setup(&vp, &o);
    }
    if (r != 0) {
        return r == 1 ? 0 : r;
    }
    uint64_t max_ticks = o.max_ticks;
    if (o.duration > 0.0) {
        uint64_t n = (uint64_t)llround(o.duration * 1e6 / vp.pn.io_us);
        if (max_ticks == 0 || n < max_ticks) {
            max_ticks = n;
        }
    }
    if (open_io(&vp) != 0) {
        vp.rc = 1;
        return cleanup(&vp);
    }
    hal_cli_catch_stop_signals();
    if (o.wait_peer_ms > 0) {
        (void)vp_prun_wait_peer(&vp.run, (uint64_t)o.wait_peer_ms * 1000u);
    }
    (void)vp_prun_run(&vp.run, max_ticks, after_tick, &vp);
    vp.wall_s = vp_prun_wall_s(&vp.run);
    hal_cli_close_out(vp.csv);
    vp.csv = NULL;
    if (o.sumpath && hal_cli_write_file(o.sumpath, vp_plant_summary, &vp) != 0) {
        fprintf(stderr, PROG ": --summary %s: %s\n", o.sumpath, strerror(errno));
        vp.rc = 1;
    }
    if (!o.quiet) {
        vp_plant_report(&vp);
    }
    return cleanup(&vp);
}
