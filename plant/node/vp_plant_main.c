/*
 * vp-plant: the plant as a CAN node. The model and the node role are pure
 * libraries (vp_model, vp_pnode); this program binds them to a SocketCAN
 * interface and a clock, and is the time master of the bus.
 *
 *   lockstep  (default): every tick waits for the firmware's TORQUE answer
 *             (timeout = a counted fault, the drive watchdog cuts torque)
 *   realtime: ticks on absolute CLOCK_MONOTONIC deadlines; late ticks and
 *             overruns are counted and reported
 */
#define _GNU_SOURCE
#include "hal/can.h"
#include "hal/cli.h"
#include "hal/clock.h"
#include "hal/log.h"
#include "hal/socketcan.h"
#include "params_load.h"
#include "vp/pnode.h"

#include <errno.h>
#include <float.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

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
        "  -s, --set KEY=VALUE     override one parameter (repeatable)\n"
        "  -n, --ticks N           stop after N ticks (default: run until signalled)\n"
        "  -d, --duration S        stop after S simulated seconds\n"
        "      --realtime          pace ticks on CLOCK_MONOTONIC deadlines (default lockstep)\n"
        "      --lockstep-timeout MS  wait at most MS of wall time for a tick's TORQUE (default\n"
        "                          3000): a slow controller is waited for, only a silent one\n"
        "                          is gone; then it is reported and counted, and the ticks\n"
        "                          proceed one per period (the drive watchdog cuts torque)\n"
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
        "      --summary FILE      JSON summary at exit (\"-\" = stdout)\n"
        "      --wait-peer MS      before the first tick, wait up to MS for any frame (firmware\n"
        "                          heartbeat); default 0 = start at once\n"
        "  -q, --quiet             no progress on stderr\n"
        "  -h, --help\n\n"
        "Exit status: 0 ok, 1 runtime failure (CAN error), 2 bad option or parameter.\n");
}

typedef struct {
    uint64_t lockstep_timeouts;
    uint64_t late_ticks;
    uint64_t overruns;
    int64_t max_late_ns;
    uint64_t tx_frames, rx_frames;
    uint64_t tx_fail;
} run_stats_t;

static double wrap180(double d)
{
    d = fmod(d, 360.0);
    if (d > 180.0) {
        d -= 360.0;
    }
    if (d <= -180.0) {
        d += 360.0;
    }
    return d;
}

static void csv_row(FILE *fp, const vp_pnode_t *pn)
{
    vp_truth_t t;
    vp_plant_truth(&pn->plant, &t);
    double g = wrap180((t.phi[VP_CH2] - t.phi[VP_CH3]) * 180.0 / M_PI);
    fprintf(fp, "%.6f,%.9f,%.9f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.9f,%.9f,%u\n", t.t,
            t.phi[VP_CH2], t.phi[VP_CH3], g, t.dphi[VP_CH2], t.dphi[VP_CH3], t.tau_cmd[VP_CH2],
            t.tau_cmd[VP_CH3], t.tau_motor[VP_CH2], t.tau_motor[VP_CH3], t.tau_load[VP_CH3], t.x1,
            t.y1, (unsigned)pn->enable_flags);
}

int main(int argc, char **argv)
{
    const char *iface = "vcan0", *config = NULL, *preset = NULL, *logpath = NULL, *bbpath = NULL;
    const char *log_iface = NULL, *csvpath = NULL, *sumpath = NULL;
    uint64_t max_ticks = 0;
    double duration = 0.0;
    int realtime = 0, quiet = 0, csv_every = 1;
    long ls_timeout_ms = 3000, wdg_ms = 20, wait_peer_ms = 0;
    char err[256];
    const char *sets[128];
    int nsets = 0;

    enum { O_RT = 256, O_LST, O_WDG, O_LOGIF, O_CSV, O_CSVE, O_SUM, O_WAIT, O_BB };
    static const struct option lo[] = {{"iface", required_argument, 0, 'i'},
                                       {"config", required_argument, 0, 'c'},
                                       {"preset", required_argument, 0, 'p'},
                                       {"set", required_argument, 0, 's'},
                                       {"ticks", required_argument, 0, 'n'},
                                       {"duration", required_argument, 0, 'd'},
                                       {"realtime", no_argument, 0, O_RT},
                                       {"lockstep-timeout", required_argument, 0, O_LST},
                                       {"wdg-ms", required_argument, 0, O_WDG},
                                       {"log", required_argument, 0, 'l'},
                                       {"blackbox", required_argument, 0, O_BB},
                                       {"log-iface", required_argument, 0, O_LOGIF},
                                       {"csv", required_argument, 0, O_CSV},
                                       {"csv-every", required_argument, 0, O_CSVE},
                                       {"summary", required_argument, 0, O_SUM},
                                       {"wait-peer", required_argument, 0, O_WAIT},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    int c;
    opterr = 0; /* hal_cli_bad_option words the message */
    while ((c = getopt_long(argc, argv, "i:c:p:s:n:d:l:qh", lo, NULL)) != -1) {
        switch (c) {
        case 'i':
            iface = optarg;
            break;
        case 'c':
            config = optarg;
            break;
        case 'p':
            preset = optarg;
            break;
        case 's':
            if (nsets >= 128) {
                fprintf(stderr, "vp-plant: too many --set\n");
                return 2;
            }
            sets[nsets++] = optarg;
            break;
        case 'n':
            if (hal_cli_parse_u64(optarg, &max_ticks) != 0) {
                fprintf(stderr, "vp-plant: --ticks: '%s' is not a tick count\n", optarg);
                return 2;
            }
            break;
        case 'd':
            if (hal_cli_parse_positive(optarg, DBL_MAX, &duration) != 0) {
                fprintf(stderr, "vp-plant: --duration: '%s' is not a positive time in s\n", optarg);
                return 2;
            }
            break;
        case O_RT:
            realtime = 1;
            break;
        case O_LST:
        case O_WDG:
        case O_WAIT:
        case O_CSVE: {
            long v;
            const long min_v = c == O_WAIT ? 0 : 1;
            if (hal_cli_parse_long(optarg, min_v, 3600000, &v) != 0) {
                /* optind cannot name the option: "--opt=value" is one argv element */
                const char *name = c == O_LST    ? "--lockstep-timeout"
                                   : c == O_WDG  ? "--wdg-ms"
                                   : c == O_WAIT ? "--wait-peer"
                                                 : "--csv-every";
                fprintf(stderr, "vp-plant: %s: '%s' must be an integer %ld..3600000\n", name,
                        optarg, min_v);
                return 2;
            }
            if (c == O_LST) {
                ls_timeout_ms = v;
            } else if (c == O_WDG) {
                wdg_ms = v;
            } else if (c == O_WAIT) {
                wait_peer_ms = v;
            } else {
                csv_every = (int)v;
            }
            break;
        }
        case 'l':
            logpath = optarg;
            break;
        case O_LOGIF:
            log_iface = optarg;
            break;
        case O_BB:
            bbpath = optarg;
            break;
        case O_CSV:
            csvpath = optarg;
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
            return hal_cli_bad_option("vp-plant", "i:c:p:s:n:d:l:qh", argc, argv);
        }
    }
    if (optind < argc) {
        fprintf(stderr, "vp-plant: unexpected argument '%s'\n", argv[optind]);
        return 2;
    }

    vp_params_t p;
    vp_params_default(&p);
    p.drive_mode = VP_DRIVE_TORQUE;
    if (vp_params_build(&p, preset, config, sets, nsets, err, sizeof err) != 0) {
        fprintf(stderr, "vp-plant: %s\n", err);
        return 2;
    }
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    cfg.lockstep = !realtime;
    cfg.wdg_timeout_us = (uint32_t)wdg_ms * 1000u;
    static vp_pnode_t pn;
    if (vp_pnode_init(&pn, &p, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-plant: %s\n", err);
        return 2;
    }
    if (duration > 0.0) {
        uint64_t n = (uint64_t)llround(duration * 1e6 / pn.io_us);
        if (max_ticks == 0 || n < max_ticks) {
            max_ticks = n;
        }
    }

    /* flight recorder: the file opened before the bus is touched, written at exit */
    static hal_blackbox_t bb;
    if (hal_blackbox_open(&bb, bbpath, log_iface ? log_iface : iface, 1u << 19, err, sizeof err) !=
        0) {
        fprintf(stderr, "vp-plant: --blackbox: %s\n", err);
        return 1;
    }
    hal_can_t can;
    hal_socketcan_opts_t so = {0};
    if (hal_socketcan_open(&can, iface, &so, err, sizeof err) != 0) {
        fprintf(stderr, "vp-plant: %s\n", err);
        hal_blackbox_close(&bb);
        return 1;
    }
    hal_canlog_t lg;
    int have_log = 0;
    if (logpath) {
        if (hal_canlog_open(&lg, logpath, log_iface ? log_iface : iface, err, sizeof err) != 0) {
            fprintf(stderr, "vp-plant: %s\n", err);
            hal_blackbox_close(&bb);
            hal_can_close(&can);
            return 1;
        }
        have_log = 1;
    }
    FILE *csv = NULL;
    if (csvpath) {
        csv = hal_cli_open_out(csvpath);
        if (!csv) {
            fprintf(stderr, "vp-plant: %s: %s\n", csvpath, strerror(errno));
            if (have_log) {
                hal_canlog_close(&lg);
            }
            hal_blackbox_close(&bb);
            hal_can_close(&can);
            return 1;
        }
        fprintf(csv, "t_s,phi2_rad,phi3_rad,gamma_true_deg,w2_rad_s,w3_rad_s,tau_cmd2_Nm,"
                     "tau_cmd3_Nm,tau_m2_Nm,tau_m3_Nm,tau_load3_Nm,x1_m,y1_m,enable\n");
    }

    hal_cli_catch_stop_signals();

    run_stats_t rs;
    memset(&rs, 0, sizeof rs);
    vp_can_frame_t tx[VP_PNODE_TX_MAX], f;
    const int64_t ls_timeout_us = ls_timeout_ms * 1000;
    int rc_exit = 0;

    if (wait_peer_ms > 0) {
        uint64_t t0 = hal_clock_now_ns();
        while (!hal_cli_stop_requested()) {
            int64_t left = wait_peer_ms * 1000 - (int64_t)((hal_clock_now_ns() - t0) / 1000u);
            if (left <= 0) {
                break;
            }
            int r = hal_can_recv(&can, &f, left);
            if (r > 0) {
                break; /* a peer is alive; its frame is not part of the run */
            }
            if (r < 0) {
                break;
            }
        }
    }

    const uint64_t t_start = hal_clock_now_ns();
    uint64_t deadline = t_start;
    int degraded = 0; /* lockstep peer missing: wait one period per tick until it answers */

    while (!hal_cli_stop_requested() && (max_ticks == 0 || pn.tick < max_ticks)) {
        if (realtime) {
            int64_t late = hal_clock_sleep_until_ns(deadline);
            if (late > 200000) { /* woke more than 0.2 ms after the deadline */
                rs.late_ticks++;
                if (late > rs.max_late_ns) {
                    rs.max_late_ns = late;
                }
            }
            /* overrun: started a whole period late, i.e. the previous tick's work (or the
             * scheduler) ate this tick's slot; the ticks then follow back to back to catch up */
            if (late >= (int64_t)pn.io_us * 1000) {
                rs.overruns++;
            }
        }
        uint64_t t_log = realtime ? (hal_clock_now_ns() - t_start) / 1000u : pn.t_us;
        size_t n = vp_pnode_begin_tick(&pn, tx, VP_PNODE_TX_MAX);
        /* the tick's burst in one system call */
        uint64_t before = can.cnt.tx_frames;
        if (hal_can_send_batch(&can, tx, n) < 0) {
            rs.tx_fail++;
            if (!quiet) {
                fprintf(stderr, "vp-plant: send: %s\n", can.err);
            }
        }
        size_t nsent = (size_t)(can.cnt.tx_frames - before);
        rs.tx_frames += nsent;
        if (have_log) {
            for (size_t k = 0; k < nsent && k < n; k++) {
                hal_canlog_write(&lg, t_log, &tx[k]);
            }
        }
        for (size_t k = 0; bb.on && k < nsent && k < n; k++) {
            hal_blackbox_push(&bb, t_log, &tx[k]);
        }
        /* receive: lockstep until this tick's TORQUE; realtime until the next deadline */
        /* lockstep: the clock is read only once an unrelated frame interrupts the
         * wait (each read is a system call under User-Mode Linux); the wait is
         * then bounded from that frame on */
        deadline += (uint64_t)pn.io_us * 1000u;
        int got = 0;
        uint64_t wait_t0 = 0;
        while (!hal_cli_stop_requested() && !got) {
            int64_t left_us;
            const int64_t lim = degraded ? (int64_t)pn.io_us : ls_timeout_us;
            if (realtime) {
                uint64_t now = hal_clock_now_ns();
                left_us = now >= deadline ? 0 : (int64_t)((deadline - now) / 1000u);
            } else if (wait_t0) {
                left_us = lim - (int64_t)((hal_clock_now_ns() - wait_t0) / 1000u);
                if (left_us < 0) {
                    left_us = 0;
                }
            } else {
                left_us = lim;
            }
            int r = hal_can_recv(&can, &f, left_us);
            if (r == -EINTR) {
                continue;
            }
            if (r < 0) {
                fprintf(stderr, "vp-plant: receive: %s\n", can.err);
                rc_exit = 1;
                hal_cli_request_stop();
                break;
            }
            if (r == 0) {
                if (realtime) {
                    break;
                }
                if (!degraded) {
                    rs.lockstep_timeouts++;
                    if (!quiet) {
                        fprintf(stderr,
                                "vp-plant: tick %" PRIu64 ": no TORQUE within %ld ms (lockstep "
                                "timeout); continuing at one tick per period until it answers\n",
                                pn.tick, ls_timeout_ms);
                    }
                    degraded = 1;
                }
                break;
            }
            rs.rx_frames++;
            if (have_log || bb.on) {
                uint64_t t_rx = realtime ? (hal_clock_now_ns() - t_start) / 1000u : pn.t_us;
                if (have_log) {
                    hal_canlog_write(&lg, t_rx, &f);
                }
                hal_blackbox_push(&bb, t_rx, &f);
            }
            if (!realtime && !wait_t0) {
                wait_t0 = hal_clock_now_ns();
            }
            /* degraded: any TORQUE, even one that came too late for its tick, shows the peer
             * is back; wait for it with the full lockstep timeout again from now on (with the
             * one-period wait, a peer slower than a period would never catch up) */
            if (degraded && f.id == VP_ID_TORQUE) {
                degraded = 0;
                if (!quiet) {
                    fprintf(stderr, "vp-plant: tick %" PRIu64 ": TORQUE seen, lockstep resumed\n",
                            pn.tick);
                }
            }
            if (vp_pnode_rx(&pn, &f) == 1) {
                if (!realtime) {
                    got = 1;
                }
            }
        }
        vp_pnode_end_tick(&pn);
        if (csv && pn.tick % (uint64_t)csv_every == 0) {
            csv_row(csv, &pn);
        }
    }

    double wall = (double)(hal_clock_now_ns() - t_start) * 1e-9;
    hal_cli_close_out(csv);
    if (have_log && hal_canlog_close(&lg) != 0) {
        fprintf(stderr, "vp-plant: log write failed\n");
        rc_exit = 1;
    }
    if (hal_blackbox_close(&bb) != 0) {
        fprintf(stderr, "vp-plant: --blackbox: write failed\n");
        rc_exit = 1;
    }
    vp_truth_t tr;
    vp_plant_truth(&pn.plant, &tr);
    if (sumpath) {
        FILE *o = hal_cli_open_out(sumpath);
        if (o) {
            fprintf(o,
                    "{\"node\":\"plant\",\"mode\":\"%s\",\"ticks\":%" PRIu64 ",\"sim_s\":%.6f,"
                    "\"wall_s\":%.6f,\"tx_frames\":%" PRIu64 ",\"tx_fail\":%" PRIu64
                    ",\"rx_frames\":%" PRIu64 ",\"torque_ok\":%u,\"rx_rejected\":%u,"
                    "\"rx_bad_id\":%u,\"rx_stale\":%u,\"rx_repeated\":%u,\"rx_bad_crc\":%u,"
                    "\"rx_bad_dlc\":%u,\"ignored\":%" PRIu64 ",\"ticks_without_torque\":%" PRIu64
                    ",\"wdg_trips\":%" PRIu64 ",\"lockstep_timeouts\":%" PRIu64
                    ",\"late_ticks\":%" PRIu64 ",\"overruns\":%" PRIu64
                    ",\"max_late_us\":%.1f,\"rx_dropped\":%" PRIu64 ",\"w3_rad_s\":%.4f,"
                    "\"gamma_true_deg\":%.4f}\n",
                    realtime ? "realtime" : "lockstep", pn.tick, (double)pn.t_us * 1e-6, wall,
                    rs.tx_frames, rs.tx_fail, rs.rx_frames, pn.rx.ok, vp_rx_stats_rejected(&pn.rx),
                    pn.rx.bad_id, pn.rx.stale, pn.rx.repeated, pn.rx.bad_crc, pn.rx.bad_dlc,
                    pn.ignored, pn.ticks_without_torque, pn.wdg_trips, rs.lockstep_timeouts,
                    rs.late_ticks, rs.overruns, (double)rs.max_late_ns * 1e-3, can.cnt.rx_dropped,
                    tr.dphi[VP_CH3], wrap180((tr.phi[VP_CH2] - tr.phi[VP_CH3]) * 180.0 / M_PI));
            hal_cli_close_out(o);
        }
    }
    if (!quiet) {
        fprintf(stderr,
                "vp-plant: %" PRIu64 " ticks (%.3f s simulated) in %.3f s wall; %" PRIu64
                " lockstep timeouts, %" PRIu64 " late, %" PRIu64 " overruns, %u rejected\n",
                pn.tick, (double)pn.t_us * 1e-6, wall, rs.lockstep_timeouts, rs.late_ticks,
                rs.overruns, vp_rx_stats_rejected(&pn.rx));
    }
    hal_can_close(&can);
    return rc_exit;
}
