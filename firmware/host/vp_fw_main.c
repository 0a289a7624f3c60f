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
        o,
        "usage: vp-fw [options]\n"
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
        "      --list-params     print the object dictionary (parameters with type, access,\n"
        "                        default, range, unit and meaning; diagnostics) and exit\n"
        "      --params-md       the same as Markdown tables (firmware/README.md) and exit\n"
        "      --timer           step on an own 1 kHz CLOCK_MONOTONIC timer instead of SYNC\n"
        "      --autostart HZ,DEG  START at the first tick with that crank frequency and gamma\n"
        "                        (same path as a vpctl start; for scripted lockstep runs)\n"
        "      --idle-ms MS      bus silence after which time is advanced by the wall clock\n"
        "                        so the supervision sees the loss (default 200; not in\n"
        "                        lockstep, see --peer-timeout)\n"
        "      --peer-timeout MS lockstep: the plant owns the time, silence is waited for; only\n"
        "                        after MS of it (default 5000) the plant is taken as gone:\n"
        "                        reported, time advanced so that the supervision faults and\n"
        "                        the drives are commanded off\n"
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
    const char *iface, *logpath, *sumpath, *bbpath;
    int timer, quiet, autostart;
    long idle_ms, peer_ms;
    float as_hz, as_deg;
    vp_fw_params_t prm;
} opts_t;

/* what the program holds while it runs, and its counts */
typedef struct {
    hal_can_t can;
    hal_canlog_t lg;
    int have_log;
    hal_blackbox_t bb;
    uint64_t rx_frames;
    uint64_t peer_losses; /* lockstep plant silent for peer_ms: taken as gone */
    uint64_t tx_frames, tx_fail;
} io_t;

/* the receive side of a batch: one more queued frame (no waiting), recorded */
typedef struct {
    io_t *io;
    const fwhost_t *h;
} rx_ctx_t;

static void rx_record(io_t *io, uint64_t t_us, const vp_can_frame_t *f)
{
    io->rx_frames++;
    if (io->have_log) {
        hal_canlog_write(&io->lg, t_us, f);
    }
    hal_blackbox_push(&io->bb, t_us, f);
}

static int rx_next(void *ctx, vp_can_frame_t *f)
{
    rx_ctx_t *c = ctx;
    if (hal_can_recv(&c->io->can, f, 0) != 1) {
        return 0;
    }
    rx_record(c->io, c->h->now_us, f);
    return 1;
}

/* send the step's frames in one batch; record the ones the bus took */
static void transmit(io_t *io, const vp_can_frame_t *tx, size_t n, uint64_t t_us)
{
    if (n == 0) {
        return;
    }
    uint64_t before = io->can.cnt.tx_frames;
    if (hal_can_send_batch(&io->can, tx, n) < 0) {
        io->tx_fail++;
    }
    size_t nsent = (size_t)(io->can.cnt.tx_frames - before);
    io->tx_frames += nsent;
    for (size_t k = 0; k < nsent && k < n; k++) {
        if (io->have_log) {
            hal_canlog_write(&io->lg, t_us, &tx[k]);
        }
        hal_blackbox_push(&io->bb, t_us, &tx[k]);
    }
}

enum { O_LIST = 256, O_TIMER, O_AUTO, O_IDLE, O_SUM, O_PRINT, O_BB, O_MD, O_PEER };

/* one option; 0 go on, 1 done (exit 0), 2 bad (message printed) */
static int apply_option(int c, opts_t *o, int *print_ini, int argc, char **argv)
{
    char err[256];
    switch (c) {
    case 'c':
        if (fwhost_params_load_ini(&o->prm, optarg, err, sizeof err) != 0) {
            fprintf(stderr, "vp-fw: %s\n", err);
            return 2;
        }
        return 0;
    case 's':
        if (fwhost_param_set_kv(&o->prm, optarg, err, sizeof err) != 0) {
            fprintf(stderr, "vp-fw: %s\n", err);
            return 2;
        }
        return 0;
    case O_AUTO:
        if (fwhost_parse_autostart(optarg, &o->as_hz, &o->as_deg, err, sizeof err) != 0) {
            fprintf(stderr, "vp-fw: %s\n", err);
            return 2;
        }
        o->autostart = 1;
        return 0;
    case O_PEER:
        if (hal_cli_parse_long(optarg, 100, 600000, &o->peer_ms) != 0) {
            fprintf(stderr, "vp-fw: --peer-timeout: '%s' not in [100, 600000]\n", optarg);
            return 2;
        }
        return 0;
    case O_IDLE:
        if (hal_cli_parse_long(optarg, 1, 60000, &o->idle_ms) != 0) {
            fprintf(stderr, "vp-fw: --idle-ms: '%s' not in [1, 60000]\n", optarg);
            return 2;
        }
        return 0;
    case O_PRINT:
        *print_ini = 1;
        return 0;
    case O_LIST:
        fwhost_params_list(stdout);
        return 1;
    case O_MD:
        fwhost_params_print_md(stdout);
        return 1;
    case 'h':
        usage(stdout);
        return 1;
    default:
        return hal_cli_bad_option("vp-fw", "i:c:s:l:qh", argc, argv);
    }
}

/* the command line into o; 0 run, 1 done (exit 0), 2 bad option */
static int parse_args(int argc, char **argv, opts_t *o)
{
    static const struct option lo[] = {{"iface", required_argument, 0, 'i'},
                                       {"config", required_argument, 0, 'c'},
                                       {"print-ini", no_argument, 0, O_PRINT},
                                       {"set", required_argument, 0, 's'},
                                       {"list-params", no_argument, 0, O_LIST},
                                       {"params-md", no_argument, 0, O_MD},
                                       {"timer", no_argument, 0, O_TIMER},
                                       {"autostart", required_argument, 0, O_AUTO},
                                       {"idle-ms", required_argument, 0, O_IDLE},
                                       {"peer-timeout", required_argument, 0, O_PEER},
                                       {"log", required_argument, 0, 'l'},
                                       {"blackbox", required_argument, 0, O_BB},
                                       {"summary", required_argument, 0, O_SUM},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    int c, print_ini = 0, rc = 0;
    opterr = 0; /* hal_cli_bad_option words the message */
    while (rc == 0 && (c = getopt_long(argc, argv, "i:c:s:l:qh", lo, NULL)) != -1) {
        if (c == 'i') {
            o->iface = optarg;
        } else if (c == 'l') {
            o->logpath = optarg;
        } else if (c == O_BB) {
            o->bbpath = optarg;
        } else if (c == O_SUM) {
            o->sumpath = optarg;
        } else if (c == 'q') {
            o->quiet = 1;
        } else if (c == O_TIMER) {
            o->timer = 1;
        } else {
            rc = apply_option(c, o, &print_ini, argc, argv);
        }
    }
    if (rc != 0) {
        return rc;
    }
    if (optind < argc) {
        fprintf(stderr, "vp-fw: unexpected argument '%s'\n", argv[optind]);
        return 2;
    }
    if (print_ini) {
        fwhost_params_print_ini(&o->prm, stdout);
        return 1;
    }
    return 0;
}

/* the flight recorder (its file opened now, so that a bad path fails before the bus is
 * touched), the bus, the log; 0 ok, 1 with message (everything opened closed again) */
static int open_io(io_t *io, const opts_t *o)
{
    char err[256];
    if (hal_blackbox_open(&io->bb, o->bbpath, o->iface, 1u << 19, err, sizeof err) != 0) {
        fprintf(stderr, "vp-fw: --blackbox: %s\n", err);
        return 1;
    }
    hal_socketcan_opts_t so = {0};
    if (hal_socketcan_open(&io->can, o->iface, &so, err, sizeof err) != 0) {
        fprintf(stderr, "vp-fw: %s\n", err);
        hal_blackbox_close(&io->bb);
        return 1;
    }
    if (o->logpath) {
        if (hal_canlog_open(&io->lg, o->logpath, o->iface, err, sizeof err) != 0) {
            fprintf(stderr, "vp-fw: %s\n", err);
            hal_blackbox_close(&io->bb);
            hal_can_close(&io->can);
            return 1;
        }
        io->have_log = 1;
    }
    return 0;
}

/* SYNC mode, a frame received: take what has queued up behind it without waiting (a backlog
 * of ticks is history, only the newest is worked: fwhost_gather) and step on each */
static void on_frames(fwhost_t *h, io_t *io, const vp_can_frame_t *f)
{
    vp_can_frame_t b[FW_BATCH], tx[FWHOST_TX_MAX];
    rx_ctx_t rc = {io, h};
    b[0] = *f;
    size_t nb = fwhost_gather(h, b, FW_BATCH, 1, rx_next, &rc);
    for (size_t i = 0; i < nb; i++) {
        size_t n = fwhost_on_frame(h, &b[i], tx, FWHOST_TX_MAX);
        transmit(io, tx, n, h->now_us);
    }
}

/* Nothing from a lockstep plant for peer_ms of wall time: gone. Time is advanced by that much
 * so that the supervision sees it (SYNC timeout: FAULT, drives off); the next SYNC, if one
 * comes, is the plant's time again. Returns the frames to send (in tx). */
static size_t plant_gone(fwhost_t *h, io_t *io, const opts_t *o, vp_can_frame_t *tx)
{
    io->peer_losses++;
    if (!o->quiet) {
        fprintf(stderr,
                "vp-fw: lockstep plant silent for %.1f s (last SYNC at %.3f s): taken as gone, "
                "drives commanded off\n",
                (double)o->peer_ms * 1e-3, (double)h->now_us * 1e-6);
    }
    if (h->tick_open) {
        size_t n = fwhost_close_tick(h, tx, FWHOST_TX_MAX);
        transmit(io, tx, n, h->now_us);
    }
    h->lockstep = false; /* until the next SYNC says so again */
    return fwhost_on_idle(h, (uint64_t)o->peer_ms * 1000u, tx, FWHOST_TX_MAX);
}

/* until a stop is requested or the bus fails; 0 or 1 (receive failure) */
static int run(fwhost_t *h, io_t *io, const opts_t *o)
{
    vp_can_frame_t tx[FWHOST_TX_MAX], f;
    const uint64_t period_ns = (uint64_t)o->prm.io_period_us * 1000u;
    const uint64_t t0 = hal_clock_now_ns();
    uint64_t next_timer = t0 + period_ns;
    while (!hal_cli_stop_requested()) {
        /* no clock reads on the SYNC path: under User-Mode Linux every system call costs tens
         * of microseconds */
        int64_t to_us;
        uint64_t now = o->timer ? hal_clock_now_ns() : 0;
        if (o->timer) {
            to_us = now >= next_timer ? 0 : (int64_t)((next_timer - now) / 1000u);
        } else if (h->lockstep) {
            /* lockstep: the plant owns the time and a slow plant is waited for (a loaded
             * machine, a stalled process); only a long silence means it is gone */
            to_us = o->peer_ms * 1000;
        } else if (h->tick_open) {
            /* the tick's ENC follows its SYNC in the same burst */
            to_us = 2 * (int64_t)o->prm.io_period_us;
        } else {
            to_us = o->idle_ms * 1000;
        }
        int r = hal_can_recv(&io->can, &f, to_us);
        if (r == -EINTR) {
            continue;
        }
        if (r < 0) {
            fprintf(stderr, "vp-fw: receive: %s\n", io->can.err);
            return 1;
        }
        size_t n = 0;
        if (r > 0) {
            rx_record(io, h->now_us, &f);
            if (!o->timer) {
                on_frames(h, io, &f);
                continue;
            }
            if (h->nrx < FWHOST_RX_MAX) {
                h->rx[h->nrx++] = f;
            } else {
                h->rx_overflow++;
            }
        } else if (o->timer) {
            /* own timer: every period, step with what arrived */
            h->now_us = (hal_clock_now_ns() - t0) / 1000u;
            h->seen_sync = true;
            n = fwhost_on_idle(h, 0, tx, FWHOST_TX_MAX);
            next_timer += period_ns;
        } else if (h->lockstep) {
            n = plant_gone(h, io, o, tx);
        } else if (h->tick_open) {
            n = fwhost_close_tick(h, tx, FWHOST_TX_MAX);
        } else {
            /* silent for the whole idle timeout (a few us more, not less) */
            n = fwhost_on_idle(h, (uint64_t)o->idle_ms * 1000u, tx, FWHOST_TX_MAX);
        }
        transmit(io, tx, n, h->now_us);
    }
    return 0;
}

/* the log closed, the flight recorder written; 0 or 1 (write failed) */
static int close_io(io_t *io, const opts_t *o)
{
    int rc = 0;
    if (io->have_log) {
        hal_canlog_close(&io->lg);
    }
    if (io->bb.on) {
        size_t held = hal_canring_count(&io->bb.ring);
        uint64_t lost = hal_canring_lost(&io->bb.ring);
        if (hal_blackbox_close(&io->bb) != 0) {
            fprintf(stderr, "vp-fw: --blackbox: write failed\n");
            rc = 1;
        } else if (!o->quiet) {
            fprintf(stderr,
                    "vp-fw: blackbox: %zu frames written (%" PRIu64 " older ones overwritten)\n",
                    held, lost);
        }
    }
    return rc;
}

static void write_summary(const fwhost_t *h, const io_t *io, const char *path)
{
    const vp_fw_t *fw = &h->fw;
    FILE *o = hal_cli_open_out(path);
    if (!o) {
        return;
    }
    fprintf(o,
            "{\"node\":\"fw\",\"steps\":%" PRIu64 ",\"idle_steps\":%" PRIu64
            ",\"ticks_without_enc\":%" PRIu64 ",\"rx_frames\":%" PRIu64 ",\"rx_overflow\":%" PRIu64
            ",\"stale_ticks\":%" PRIu64 ",\"stale_frames\":%" PRIu64 ",\"tx_frames\":%" PRIu64
            ",\"tx_fail\":%" PRIu64
            ",\"rx_ok\":%u,\"rx_rejected\":%u,\"rx_bad_id\":%u,\"rx_bad_dlc\":%u,"
            "\"rx_bad_crc\":%u,\"rx_repeated\":%u,\"rx_skipped\":%u,\"rx_stale\":%u,"
            "\"rx_bad_range\":%u,\"state\":\"%s\",\"fault\":\"%s\","
            "\"rx_dropped\":%" PRIu64 ",\"peer_losses\":%" PRIu64 "}\n",
            h->steps, h->idle_steps, h->ticks_without_enc, io->rx_frames, h->rx_overflow,
            h->stale_ticks, h->stale_frames, io->tx_frames, io->tx_fail, fw->rx.ok,
            vp_rx_stats_rejected(&fw->rx), fw->rx.bad_id, fw->rx.bad_dlc, fw->rx.bad_crc,
            fw->rx.repeated, fw->rx.skipped, fw->rx.stale, fw->rx.bad_range,
            vp_state_str(fw->state), vp_fault_str(fw->fault), io->can.cnt.rx_dropped,
            io->peer_losses);
    hal_cli_close_out(o);
}

int main(int argc, char **argv)
{
    static opts_t o = {.iface = "vcan0", .idle_ms = 200, .peer_ms = 5000};
    vp_fw_params_default(&o.prm);
    int rc = parse_args(argc, argv, &o);
    if (rc != 0) {
        return rc == 1 ? 0 : 2;
    }
    static fwhost_t h;
    char err[256];
    if (fwhost_start(&h, &o.prm, o.autostart, o.as_hz, o.as_deg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-fw: %s\n", err);
        return 2;
    }
    static io_t io;
    if (open_io(&io, &o) != 0) {
        return 1;
    }
    hal_cli_catch_stop_signals();
    /* readiness line: scripts start the plant once the controller listens */
    fprintf(stderr, "vp-fw: listening on %s (%s)\n", o.iface,
            o.timer ? "own timer" : "stepping on SYNC");
    rc = run(&h, &io, &o);
    if (close_io(&io, &o) != 0) {
        rc = 1;
    }
    if (o.sumpath) {
        write_summary(&h, &io, o.sumpath);
    }
    if (!o.quiet) {
        fprintf(stderr,
                "vp-fw: %" PRIu64 " steps, state %s, fault %s, %u frames rejected, %" PRIu64
                " stale ticks dropped\n",
                h.steps, vp_state_str(h.fw.state), vp_fault_str(h.fw.fault),
                vp_rx_stats_rejected(&h.fw.rx), h.stale_ticks);
    }
    hal_can_close(&io.can);
    return rc;
}
