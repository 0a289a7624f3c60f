/*
 * vp-loop: plant node and firmware in one process over the in-memory bus,
 * lockstep. The same node code (vp_pnode, fwhost + vp_fw) and the same frames
 * as a vp-plant + vp-fw run over vcan, so the two give byte-identical bus logs;
 * no kernel CAN needed, as fast as the machine allows.
 */
#define _GNU_SOURCE
#include "fwhost.h"
#include "hal/cli.h"
#include "hal/clock.h"
#include "hal/log.h"
#include "hal/membus.h"
#include "params_load.h"
#include "vp/pnode.h"

#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>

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

int main(int argc, char **argv)
{
    uint64_t ticks = 10000;
    const char *config = NULL, *preset = NULL, *logpath = NULL, *log_iface = "vcan0",
               *sumpath = NULL;
    const char *sets[128], *fwsets[128];
    int nsets = 0, nfw = 0, autostart = 0, quiet = 0;
    float as_hz = 0, as_deg = 0;
    char err[256];
    enum { O_AUTO = 256, O_LOGIF, O_SUM };
    static const struct option lo[] = {{"ticks", required_argument, 0, 'n'},
                                       {"config", required_argument, 0, 'c'},
                                       {"preset", required_argument, 0, 'p'},
                                       {"set", required_argument, 0, 's'},
                                       {"fw-set", required_argument, 0, 'f'},
                                       {"autostart", required_argument, 0, O_AUTO},
                                       {"log", required_argument, 0, 'l'},
                                       {"log-iface", required_argument, 0, O_LOGIF},
                                       {"summary", required_argument, 0, O_SUM},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    int c;
    opterr = 0; /* hal_cli_bad_option words the message */
    while ((c = getopt_long(argc, argv, "n:c:p:s:f:l:qh", lo, NULL)) != -1) {
        switch (c) {
        case 'n':
            if (hal_cli_parse_u64(optarg, &ticks) != 0 || ticks == 0) {
                fprintf(stderr, "vp-loop: --ticks: '%s' is not a positive count\n", optarg);
                return 2;
            }
            break;
        case 'c':
            config = optarg;
            break;
        case 'p':
            preset = optarg;
            break;
        case 's':
        case 'f':
            if ((c == 's' ? nsets : nfw) >= 128) {
                fprintf(stderr, "vp-loop: too many settings\n");
                return 2;
            }
            if (c == 's') {
                sets[nsets++] = optarg;
            } else {
                fwsets[nfw++] = optarg;
            }
            break;
        case O_AUTO:
            if (fwhost_parse_autostart(optarg, &as_hz, &as_deg, err, sizeof err) != 0) {
                fprintf(stderr, "vp-loop: %s\n", err);
                return 2;
            }
            autostart = 1;
            break;
        case 'l':
            logpath = optarg;
            break;
        case O_LOGIF:
            log_iface = optarg;
            break;
        case O_SUM:
            sumpath = optarg;
            break;
        case 'q':
            quiet = 1;
            break;
        case 'h':
            usage(stdout);
            return 0;
        default:
            return hal_cli_bad_option("vp-loop", "n:c:p:s:f:l:qh", argc, argv);
        }
    }
    vp_params_t p;
    vp_params_default(&p);
    p.drive_mode = VP_DRIVE_TORQUE;
    if (vp_params_build(&p, preset, config, sets, nsets, err, sizeof err) != 0) {
        fprintf(stderr, "vp-loop: %s\n", err);
        return 2;
    }
    static vp_pnode_t pn;
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    if (vp_pnode_init(&pn, &p, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-loop: %s\n", err);
        return 2;
    }
    vp_fw_params_t fp;
    vp_fw_params_default(&fp);
    for (int i = 0; i < nfw; i++) {
        if (fwhost_param_set_kv(&fp, fwsets[i], err, sizeof err) != 0) {
            fprintf(stderr, "vp-loop: %s\n", err);
            return 2;
        }
    }
    static fwhost_t fh;
    if (fwhost_start(&fh, &fp, autostart, as_hz, as_deg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-loop: %s\n", err);
        return 2;
    }

    static hal_membus_t bus;
    hal_membus_init(&bus, log_iface);
    hal_can_t pc, fc;
    if (hal_membus_open(&bus, &pc) != 0 || hal_membus_open(&bus, &fc) != 0) {
        fprintf(stderr, "vp-loop: membus: no free port\n");
        return 1;
    }
    hal_canlog_t lg;
    int have_log = 0;
    if (logpath) {
        if (hal_canlog_open(&lg, logpath, log_iface, err, sizeof err) != 0) {
            fprintf(stderr, "vp-loop: %s\n", err);
            return 1;
        }
        have_log = 1;
    }
    vp_can_frame_t tx[VP_PNODE_TX_MAX], ftx[FWHOST_TX_MAX], f;
    uint64_t lockstep_misses = 0, sent = 0, recvd = 0;
    const uint64_t t0 = hal_clock_now_ns();
    while (pn.tick < ticks) {
        size_t n = vp_pnode_begin_tick(&pn, tx, VP_PNODE_TX_MAX);
        for (size_t k = 0; k < n; k++) {
            hal_can_send(&pc, &tx[k]);
            sent++;
            if (have_log) {
                hal_canlog_write(&lg, pn.t_us, &tx[k]);
            }
        }
        /* firmware side: everything that arrived */
        while (hal_can_recv(&fc, &f, 0) == 1) {
            size_t m = fwhost_on_frame(&fh, &f, ftx, FWHOST_TX_MAX);
            for (size_t k = 0; k < m; k++) {
                hal_can_send(&fc, &ftx[k]);
            }
        }
        int got = 0;
        while (hal_can_recv(&pc, &f, 0) == 1) {
            recvd++;
            if (have_log) {
                hal_canlog_write(&lg, pn.t_us, &f);
            }
            if (vp_pnode_rx(&pn, &f) == 1) {
                got = 1;
            }
        }
        if (!got) {
            lockstep_misses++;
        }
        vp_pnode_end_tick(&pn);
    }
    double wall = (double)(hal_clock_now_ns() - t0) * 1e-9;
    if (have_log && hal_canlog_close(&lg) != 0) {
        fprintf(stderr, "vp-loop: log write failed\n");
        return 1;
    }
    vp_truth_t tr;
    vp_plant_truth(&pn.plant, &tr);
    double g = fmod((tr.phi[VP_CH2] - tr.phi[VP_CH3]) * 180.0 / M_PI, 360.0);
    if (g > 180.0) {
        g -= 360.0;
    }
    if (g <= -180.0) {
        g += 360.0;
    }
    if (sumpath) {
        FILE *o = hal_cli_open_out(sumpath);
        if (o) {
            fprintf(o,
                    "{\"node\":\"loop\",\"ticks\":%" PRIu64 ",\"wall_s\":%.6f,\"ticks_per_s\":%.1f,"
                    "\"plant_tx\":%" PRIu64 ",\"plant_rx\":%" PRIu64 ",\"torque_ok\":%u,"
                    "\"plant_rejected\":%u,\"lockstep_misses\":%" PRIu64 ",\"fw_rx_ok\":%u,"
                    "\"fw_rejected\":%u,\"fw_state\":\"%s\",\"fw_fault\":\"%s\","
                    "\"membus_dropped\":%" PRIu64 ",\"w3_rad_s\":%.4f,\"gamma_true_deg\":%.4f}\n",
                    pn.tick, wall, (double)pn.tick / wall, sent, recvd, pn.rx.ok,
                    vp_rx_stats_rejected(&pn.rx), lockstep_misses, fh.fw.rx.ok,
                    vp_rx_stats_rejected(&fh.fw.rx), vp_state_str(fh.fw.state),
                    vp_fault_str(fh.fw.fault), pc.cnt.rx_dropped + fc.cnt.rx_dropped,
                    tr.dphi[VP_CH3], g);
            hal_cli_close_out(o);
        }
    }
    if (!quiet) {
        fprintf(stderr,
                "vp-loop: %" PRIu64 " ticks (%.3f s simulated) in %.3f s wall; controller %s, "
                "fault %s; %u rejected by the plant, %u by the controller\n",
                pn.tick, (double)pn.t_us * 1e-6, wall, vp_state_str(fh.fw.state),
                vp_fault_str(fh.fw.fault), vp_rx_stats_rejected(&pn.rx),
                vp_rx_stats_rejected(&fh.fw.rx));
    }
    hal_can_close(&pc);
    hal_can_close(&fc);
    return 0;
}
