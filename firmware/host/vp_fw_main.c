/*
 * vp-fw: the firmware on a Linux host. Binds the portable core (vp_fw) to a
 * SocketCAN interface. Steps on the plant's SYNC/ENC (lockstep and real time
 * with the plant as master) or on its own CLOCK_MONOTONIC timer (--timer).
 */
#define _GNU_SOURCE
#include "fwhost.h"
#include "fwhost_ini.h"
#include "hal/can.h"
#include "hal/cli.h"
#include "hal/clock.h"
#include "hal/log.h"
#include "hal/socketcan.h"

#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>

static void usage(FILE *o)
{
    fprintf(
        o, "usage: vp-fw [options]\n"
           "The vibrophase controller (encoder phase/speed estimation, speed and gamma phase\n"
           "lock, orbit mode, supervision) as a CAN node on a Linux host.\n\n"
           "  -i, --iface IF        CAN interface (default vcan0)\n"
           "  -c, --config FILE.ini controller parameters from an INI file ([fw] NAME = VALUE;\n"
           "                        errors name file and line); applied in command-line\n"
           "                        order with --set (later wins)\n"
           "      --print-ini       print the effective parameters as an INI file and exit\n"
           "  -s, --set NAME=VALUE  set a controller parameter before start (repeatable;\n"
           "                        names as listed by --list-params; also writable at run\n"
           "                        time over SDO 0x602, see vpctl)\n"
           "      --list-params     print the parameter table and exit\n"
           "      --timer           step on an own 1 kHz CLOCK_MONOTONIC timer instead of SYNC\n"
           "      --autostart HZ,DEG  START at the first tick with that crank frequency and gamma\n"
           "                        (same path as a vpctl start; for scripted lockstep runs)\n"
           "      --idle-ms MS      bus silence after which time is advanced by the wall clock\n"
           "                        so the supervision sees the loss (default 200)\n"
           "  -l, --log FILE        record the bus as this node sees it (candump -l format)\n"
           "      --blackbox FILE   flight recorder: keep the last 524288 frames (about 100 s of\n"
           "                        the loop) in memory and write them to FILE (candump -l\n"
           "                        format) at exit (SIGINT/SIGTERM; after SIGKILL or a crash\n"
           "                        the file stays empty); no system call per frame\n"
           "      --summary FILE    JSON summary at exit (\"-\" = stdout)\n"
           "  -q, --quiet\n"
           "  -h, --help\n\n"
           "Steps on the plant's SYNC/ENC (lockstep or real time). When ticks have queued up\n"
           "(the process was late), only the newest is worked: the older ones are dropped and\n"
           "counted (summary: stale_ticks), never answered late (not with --timer, which steps\n"
           "with whatever arrived).\n"
           "Stops on SIGINT/SIGTERM. Exit status: 0 ok, 1 CAN failure, 2 bad option/parameter.\n");
}

/* frames read in one go behind a wake-up: a few ticks' bursts */
#define FW_BATCH 64

typedef struct {
    uint64_t frames, fail;
} tx_count_t;

/* the receive side of a batch: one more queued frame (no waiting), recorded */
typedef struct {
    hal_can_t *can;
    hal_canlog_t *lg;
    hal_blackbox_t *bb;
    const fwhost_t *h;
    uint64_t *rx_frames;
} rx_ctx_t;

static void rx_record(rx_ctx_t *c, const vp_can_frame_t *f)
{
    (*c->rx_frames)++;
    if (c->lg) {
        hal_canlog_write(c->lg, c->h->now_us, f);
    }
    hal_blackbox_push(c->bb, c->h->now_us, f);
}

static int rx_next(void *ctx, vp_can_frame_t *f)
{
    rx_ctx_t *c = ctx;
    if (hal_can_recv(c->can, f, 0) != 1) {
        return 0;
    }
    rx_record(c, f);
    return 1;
}

/* send the step's frames in one batch; record the ones the bus took */
static void transmit(hal_can_t *can, const vp_can_frame_t *tx, size_t n, tx_count_t *out,
                     hal_canlog_t *lg, hal_blackbox_t *bb, uint64_t t_us)
{
    uint64_t before = can->cnt.tx_frames;
    if (hal_can_send_batch(can, tx, n) < 0) {
        out->fail++;
    }
    size_t nsent = (size_t)(can->cnt.tx_frames - before);
    out->frames += nsent;
    for (size_t k = 0; k < nsent && k < n; k++) {
        if (lg) {
            hal_canlog_write(lg, t_us, &tx[k]);
        }
        hal_blackbox_push(bb, t_us, &tx[k]);
    }
}

static void list_params(void)
{
    static vp_fw_t fw;
    vp_fw_params_t d;
    vp_fw_params_default(&d);
    vp_fw_init(&fw, &d);
    printf("%-22s %-6s %14s  %s\n", "name", "sdo", "default", "access");
    for (uint16_t base = VP_FW_OD_PARAM; base <= VP_FW_OD_DIAG; base = (uint16_t)(base + 0x100u)) {
        for (uint16_t i = 0; i < 0x100u; i++) {
            uint16_t idx = (uint16_t)(base + i);
            const char *n = vp_fw_od_name(idx);
            float v = 0.0f;
            if (!n) {
                continue;
            }
            vp_fw_od_read(&fw, idx, 0, &v);
            printf("%-22s 0x%04X %14g  %s\n", n, (unsigned)idx, (double)v,
                   base == VP_FW_OD_PARAM ? "rw" : "ro (diagnostic)");
        }
    }
    printf("\nSee firmware/README.md for units and ranges; out-of-range writes are refused.\n");
}

int main(int argc, char **argv)
{
    const char *iface = "vcan0", *logpath = NULL, *sumpath = NULL, *bbpath = NULL;
    int timer = 0, quiet = 0;
    long idle_ms = 200;
    int autostart = 0;
    float as_hz = 0.0f, as_deg = 0.0f;
    char err[256];
    vp_fw_params_t prm;
    vp_fw_params_default(&prm);

    enum { O_LIST = 256, O_TIMER, O_AUTO, O_IDLE, O_SUM, O_PRINT, O_BB };
    static const struct option lo[] = {{"iface", required_argument, 0, 'i'},
                                       {"config", required_argument, 0, 'c'},
                                       {"print-ini", no_argument, 0, O_PRINT},
                                       {"set", required_argument, 0, 's'},
                                       {"list-params", no_argument, 0, O_LIST},
                                       {"timer", no_argument, 0, O_TIMER},
                                       {"autostart", required_argument, 0, O_AUTO},
                                       {"idle-ms", required_argument, 0, O_IDLE},
                                       {"log", required_argument, 0, 'l'},
                                       {"blackbox", required_argument, 0, O_BB},
                                       {"summary", required_argument, 0, O_SUM},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    int c;
    int print_ini = 0;
    opterr = 0; /* hal_cli_bad_option words the message */
    while ((c = getopt_long(argc, argv, "i:c:s:l:qh", lo, NULL)) != -1) {
        switch (c) {
        case 'c':
            if (fwhost_params_load_ini(&prm, optarg, err, sizeof err) != 0) {
                fprintf(stderr, "vp-fw: %s\n", err);
                return 2;
            }
            break;
        case O_PRINT:
            print_ini = 1;
            break;
        case 'i':
            iface = optarg;
            break;
        case 's':
            if (fwhost_param_set_kv(&prm, optarg, err, sizeof err) != 0) {
                fprintf(stderr, "vp-fw: %s\n", err);
                return 2;
            }
            break;
        case O_LIST:
            list_params();
            return 0;
        case O_TIMER:
            timer = 1;
            break;
        case O_AUTO:
            if (fwhost_parse_autostart(optarg, &as_hz, &as_deg, err, sizeof err) != 0) {
                fprintf(stderr, "vp-fw: %s\n", err);
                return 2;
            }
            autostart = 1;
            break;
        case O_IDLE:
            if (hal_cli_parse_long(optarg, 1, 60000, &idle_ms) != 0) {
                fprintf(stderr, "vp-fw: --idle-ms: '%s' not in [1, 60000]\n", optarg);
                return 2;
            }
            break;
        case 'l':
            logpath = optarg;
            break;
        case O_BB:
            bbpath = optarg;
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
            return hal_cli_bad_option("vp-fw", "i:c:s:l:qh", argc, argv);
        }
    }
    if (optind < argc) {
        fprintf(stderr, "vp-fw: unexpected argument '%s'\n", argv[optind]);
        return 2;
    }
    if (print_ini) {
        fwhost_params_print_ini(&prm, stdout);
        return 0;
    }
    static fwhost_t h;
    if (fwhost_start(&h, &prm, autostart, as_hz, as_deg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-fw: %s\n", err);
        return 2;
    }

    /* the flight recorder: its file is opened now, so that a bad path fails before the bus
     * is touched, and written at exit */
    static hal_blackbox_t bb;
    if (hal_blackbox_open(&bb, bbpath, iface, 1u << 19, err, sizeof err) != 0) {
        fprintf(stderr, "vp-fw: --blackbox: %s\n", err);
        return 1;
    }
    hal_can_t can;
    hal_socketcan_opts_t so = {0};
    if (hal_socketcan_open(&can, iface, &so, err, sizeof err) != 0) {
        fprintf(stderr, "vp-fw: %s\n", err);
        hal_blackbox_close(&bb);
        return 1;
    }
    hal_canlog_t lg;
    int have_log = 0;
    if (logpath) {
        if (hal_canlog_open(&lg, logpath, iface, err, sizeof err) != 0) {
            fprintf(stderr, "vp-fw: %s\n", err);
            hal_blackbox_close(&bb);
            hal_can_close(&can);
            return 1;
        }
        have_log = 1;
    }
    hal_cli_catch_stop_signals();
    /* readiness line: scripts start the plant once the controller listens */
    fprintf(stderr, "vp-fw: listening on %s (%s)\n", iface,
            timer ? "own timer" : "stepping on SYNC");

    vp_can_frame_t tx[FWHOST_TX_MAX], f;
    uint64_t rx_frames = 0;
    tx_count_t out = {0, 0};
    const uint64_t t0 = hal_clock_now_ns();
    uint64_t next_timer = t0 + (uint64_t)prm.io_period_us * 1000u;
    int rc_exit = 0;

    while (!hal_cli_stop_requested()) {
        /* no clock reads on the SYNC path: under User-Mode Linux every system
         * call costs tens of microseconds */
        int64_t to_us;
        uint64_t now = timer ? hal_clock_now_ns() : 0;
        if (timer) {
            to_us = now >= next_timer ? 0 : (int64_t)((next_timer - now) / 1000u);
        } else if (h.tick_open) {
            /* the tick's ENC follows its SYNC in the same burst; in lockstep the
             * plant waits for us, so only a lost ENC ends the wait (generously:
             * scheduling under User-Mode Linux can stall for tens of ms) */
            to_us = h.lockstep ? 200000 : 2 * (int64_t)prm.io_period_us;
        } else {
            to_us = idle_ms * 1000;
        }
        int r = hal_can_recv(&can, &f, to_us);
        if (r < 0) {
            if (r == -EINTR) {
                continue;
            }
            fprintf(stderr, "vp-fw: receive: %s\n", can.err);
            rc_exit = 1;
            break;
        }
        size_t n = 0;
        if (timer) {
            now = hal_clock_now_ns();
        }
        if (r > 0) {
            rx_ctx_t rc = {&can, have_log ? &lg : NULL, &bb, &h, &rx_frames};
            rx_record(&rc, &f);
            if (timer) {
                if (h.nrx < FWHOST_RX_MAX) {
                    h.rx[h.nrx++] = f;
                } else {
                    h.rx_overflow++;
                }
            } else {
                /* take what has queued up behind this frame, without waiting: a backlog of
                 * ticks is history, only the newest is worked (fwhost_gather) */
                vp_can_frame_t b[FW_BATCH];
                b[0] = f;
                size_t nb = fwhost_gather(&h, b, FW_BATCH, 1, rx_next, &rc);
                for (size_t i = 0; i < nb; i++) {
                    n = fwhost_on_frame(&h, &b[i], tx, FWHOST_TX_MAX);
                    if (n > 0) {
                        transmit(&can, tx, n, &out, have_log ? &lg : NULL, &bb, h.now_us);
                    }
                }
                continue;
            }
        } else if (timer) {
            /* own timer: every period, step with what arrived */
            h.now_us = (now - t0) / 1000u;
            h.seen_sync = true;
            n = fwhost_on_idle(&h, 0, tx, FWHOST_TX_MAX);
            next_timer += (uint64_t)prm.io_period_us * 1000u;
        } else if (h.tick_open) {
            n = fwhost_close_tick(&h, tx, FWHOST_TX_MAX);
        } else {
            /* silent for the whole idle timeout (a few us more, not less) */
            n = fwhost_on_idle(&h, (uint64_t)idle_ms * 1000u, tx, FWHOST_TX_MAX);
        }
        if (n > 0) {
            transmit(&can, tx, n, &out, have_log ? &lg : NULL, &bb, h.now_us);
        }
    }
    if (have_log) {
        hal_canlog_close(&lg);
    }
    if (bb.on) {
        size_t held = hal_canring_count(&bb.ring);
        uint64_t lost = hal_canring_lost(&bb.ring);
        if (hal_blackbox_close(&bb) != 0) {
            fprintf(stderr, "vp-fw: --blackbox: write failed\n");
            rc_exit = 1;
        } else if (!quiet) {
            fprintf(stderr,
                    "vp-fw: blackbox: %zu frames written (%" PRIu64 " older ones overwritten)\n",
                    held, lost);
        }
    }
    const vp_fw_t *fw = &h.fw;
    if (sumpath) {
        FILE *o = hal_cli_open_out(sumpath);
        if (o) {
            fprintf(o,
                    "{\"node\":\"fw\",\"steps\":%" PRIu64 ",\"idle_steps\":%" PRIu64
                    ",\"ticks_without_enc\":%" PRIu64 ",\"rx_frames\":%" PRIu64
                    ",\"rx_overflow\":%" PRIu64 ",\"stale_ticks\":%" PRIu64
                    ",\"stale_frames\":%" PRIu64 ",\"tx_frames\":%" PRIu64 ",\"tx_fail\":%" PRIu64
                    ",\"rx_ok\":%u,\"rx_rejected\":%u,\"rx_bad_id\":%u,\"rx_bad_dlc\":%u,"
                    "\"rx_bad_crc\":%u,\"rx_repeated\":%u,\"rx_skipped\":%u,\"rx_stale\":%u,"
                    "\"rx_bad_range\":%u,\"state\":\"%s\",\"fault\":\"%s\","
                    "\"rx_dropped\":%" PRIu64 "}\n",
                    h.steps, h.idle_steps, h.ticks_without_enc, rx_frames, h.rx_overflow,
                    h.stale_ticks, h.stale_frames, out.frames, out.fail, fw->rx.ok,
                    vp_rx_stats_rejected(&fw->rx), fw->rx.bad_id, fw->rx.bad_dlc, fw->rx.bad_crc,
                    fw->rx.repeated, fw->rx.skipped, fw->rx.stale, fw->rx.bad_range,
                    vp_state_str(fw->state), vp_fault_str(fw->fault), can.cnt.rx_dropped);
            hal_cli_close_out(o);
        }
    }
    if (!quiet) {
        fprintf(stderr,
                "vp-fw: %" PRIu64 " steps, state %s, fault %s, %u frames rejected, %" PRIu64
                " stale ticks dropped\n",
                h.steps, vp_state_str(fw->state), vp_fault_str(fw->fault),
                vp_rx_stats_rejected(&fw->rx), h.stale_ticks);
    }
    hal_can_close(&can);
    return rc_exit;
}
