/*
 * vp-fw: the firmware on a Linux host. Binds the portable core (vp_fw) to a
 * SocketCAN interface. Steps on the plant's SYNC/ENC (lockstep and real time
 * with the plant as master) or on its own timer (--timer: scaled, off the
 * plant's clock by a rate offset, as an MCU). The loops are in vp_fw_loop.c.
 */
#define _GNU_SOURCE
#include "fwhost_ini.h"
#include "hal/cli.h"
#include "hal/clock.h"
#include "hal/socketcan.h"
#include "vp_fw.h"

#include <errno.h>
#include <float.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PROG "vp-fw"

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
           "      --list-params     print the object dictionary (parameters with type, access,\n"
           "                        default, range, unit and meaning; diagnostics) and exit\n"
           "      --params-md       the same as Markdown tables (firmware/README.md) and exit\n"
           "      --timer           step on the controller's own timer (CLOCK_MONOTONIC) instead\n"
           "                        of SYNC, as an MCU does: real time on its own clock\n"
           "      --time-scale F    own timer: run at F of wall speed, 0 < F <= 10 (default 1;\n"
           "                        e.g. 0.2 where the machine cannot keep 1 kHz; the plant\n"
           "                        runs with the same --time-scale)\n"
           "      --clock-ppm PPM   own timer: rate offset from the plant's clock, -10000..10000\n"
           "                        (a real MCU's crystal: +-200)\n"
           "      --clock-phase F   own timer: phase of its steps, 0 <= F < 1 of a period\n"
           "                        (default random)\n"
           "      --autostart HZ,DEG  START at the first tick with that crank frequency and gamma\n"
           "                        (same path as a vpctl start; for scripted lockstep runs)\n"
           "      --idle-ms MS      outside lockstep: bus silence after which time is advanced\n"
           "                        by the wall clock so the supervision sees the loss; in\n"
           "                        lockstep: how often the silence is counted (default 200)\n"
           "      --peer-timeout MS lockstep: the plant owns the time, its silence is waited for;\n"
           "                        only after MS of it (wall time, default 5000) the plant is\n"
           "                        dead: reported, the silence becomes time, SYNC_TIMEOUT,\n"
           "                        drives off (summary: peer_losses)\n"
           "  -l, --log FILE        record the bus as this node sees it (candump -l format)\n"
           "      --blackbox FILE   flight recorder: keep the last 524288 frames (about 100 s of\n"
           "                        the loop) in memory and write them to FILE (candump -l\n"
           "                        format) at exit (SIGINT/SIGTERM; after SIGKILL or a crash\n"
           "                        the file stays empty); no system call per frame\n"
           "      --summary FILE    JSON summary at exit (\"-\" = stdout)\n"
           "  -q, --quiet\n"
           "  -h, --help\n\n"
           "Steps on the plant's SYNC/ENC (lockstep or real time). In lockstep simulated time\n"
           "belongs to the plant: its silence never turns into time unless it is dead.\n"
           "When ticks have queued up\n"
           "(the process was late), only the newest is worked: the older ones are dropped and\n"
           "counted (summary: stale_ticks), never answered late (not with --timer, which steps\n"
           "with whatever arrived).\n"
           "Stops on SIGINT/SIGTERM. Exit status: 0 ok, 1 CAN failure, 2 bad option/parameter.\n");
}

enum {
    O_LIST = 256,
    O_TIMER,
    O_AUTO,
    O_IDLE,
    O_SUM,
    O_PRINT,
    O_BB,
    O_PEER,
    O_SCALE,
    O_PPM,
    O_PHASE,
    O_MD
};
#define OPTSTRING "i:c:s:l:qh"
static int argc_g; /* for hal_cli_bad_option */
static char **argv_g;

/* the pacing options; 0 taken, 2 bad */
static int pace_option(fw_opts_t *o, int c, const char *arg)
{
    char *end;
    double v = strtod(arg, &end);
    int ok = end != arg && !*end && isfinite(v);
    switch (c) {
    case O_IDLE:
        return hal_cli_parse_long(arg, 1, 60000, &o->idle_ms) == 0
                   ? 0
                   : hal_cli_opt_bad(PROG, "--idle-ms", arg, "not in [1, 60000]");
    case O_PEER:
        return hal_cli_parse_long(arg, 100, 3600000, &o->peer_timeout_ms) == 0
                   ? 0
                   : hal_cli_opt_bad(PROG, "--peer-timeout", arg, "not in [100, 3600000]");
    case O_SCALE:
        o->time_scale = v;
        return ok && v > 0.0 && v <= 10.0
                   ? 0
                   : hal_cli_opt_bad(PROG, "--time-scale", arg, "must be a number > 0 and <= 10");
    case O_PPM:
        o->clock_ppm = v;
        return ok && fabs(v) <= 10000.0
                   ? 0
                   : hal_cli_opt_bad(PROG, "--clock-ppm", arg, "must be a number -10000..10000");
    default: /* O_PHASE */
        o->clock_phase = v;
        return ok && v >= 0.0 && v < 1.0
                   ? 0
                   : hal_cli_opt_bad(PROG, "--clock-phase", arg, "must be a number 0 <= F < 1");
    }
}

/* one option; 0 taken, 1 done (printed), 2 bad */
static int option(fw_opts_t *o, vp_fw_params_t *prm, int c, const char *arg)
{
    char err[256];
    switch (c) {
    case 'c':
    case 's':
        if ((c == 'c' ? fwhost_params_load_ini(prm, arg, err, sizeof err)
                      : fwhost_param_set_kv(prm, arg, err, sizeof err)) != 0) {
            fprintf(stderr, PROG ": %s\n", err);
            return 2;
        }
        return 0;
    case O_PRINT:
        o->print_ini = 1;
        return 0;
    case 'i':
        o->iface = arg;
        return 0;
    case O_LIST:
        fwhost_params_list(stdout);
        return 1;
    case O_MD:
        fwhost_params_print_md(stdout);
        return 1;
    case O_TIMER:
        o->timer = 1;
        return 0;
    case O_AUTO:
        if (fwhost_parse_autostart(arg, &o->as_hz, &o->as_deg, err, sizeof err) != 0) {
            fprintf(stderr, PROG ": %s\n", err);
            return 2;
        }
        o->autostart = 1;
        return 0;
    case O_IDLE:
    case O_PEER:
    case O_SCALE:
    case O_PPM:
    case O_PHASE:
        return pace_option(o, c, arg);
    case 'l':
        o->logpath = arg;
        return 0;
    case O_BB:
        o->bbpath = arg;
        return 0;
    case O_SUM:
        o->sumpath = arg;
        return 0;
    case 'q':
        o->quiet = 1;
        return 0;
    case 'h':
        usage(stdout);
        return 1;
    default:
        return hal_cli_bad_option(PROG, OPTSTRING, argc_g, argv_g);
    }
}

/* 0 run, 1 done (printed), 2 bad command line */
static int parse_options(fw_opts_t *o, vp_fw_params_t *prm, int argc, char **argv)
{
    static const struct option lo[] = {{"iface", required_argument, 0, 'i'},
                                       {"config", required_argument, 0, 'c'},
                                       {"print-ini", no_argument, 0, O_PRINT},
                                       {"set", required_argument, 0, 's'},
                                       {"list-params", no_argument, 0, O_LIST},
                                       {"params-md", no_argument, 0, O_MD},
                                       {"timer", no_argument, 0, O_TIMER},
                                       {"time-scale", required_argument, 0, O_SCALE},
                                       {"clock-ppm", required_argument, 0, O_PPM},
                                       {"clock-phase", required_argument, 0, O_PHASE},
                                       {"autostart", required_argument, 0, O_AUTO},
                                       {"idle-ms", required_argument, 0, O_IDLE},
                                       {"peer-timeout", required_argument, 0, O_PEER},
                                       {"peer-timeout-ms", required_argument, 0, O_PEER},
                                       {"log", required_argument, 0, 'l'},
                                       {"blackbox", required_argument, 0, O_BB},
                                       {"summary", required_argument, 0, O_SUM},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    memset(o, 0, sizeof *o);
    o->iface = "vcan0";
    o->idle_ms = 200;
    o->peer_timeout_ms = FWHOST_PEER_TIMEOUT_US / 1000;
    o->time_scale = 1.0;
    o->clock_phase = -1.0;
    int c;
    argc_g = argc;
    argv_g = argv;
    opterr = 0; /* hal_cli_bad_option words the message */
    while ((c = getopt_long(argc, argv, OPTSTRING, lo, NULL)) != -1) {
        int r = option(o, prm, c, optarg);
        if (r != 0) {
            return r;
        }
    }
    int r = hal_cli_opt_no_operands(PROG, argc, argv, optind);
    if (r == 0 && o->print_ini) {
        fwhost_params_print_ini(prm, stdout);
        return 1;
    }
    return r;
}

/* the recorders and the bus; 0 ok, 1 failed (with message; cleanup closes) */
static int open_io(fw_prog_t *p)
{
    const fw_opts_t *o = p->o;
    char err[256];
    /* the recorders' files first, so that a bad path fails before the bus is touched */
    if (hal_canrec_open(&p->rec, o->logpath, o->bbpath, o->iface, 1u << 19, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 1;
    }
    hal_socketcan_opts_t so = {0};
    if (hal_socketcan_open(&p->can, o->iface, &so, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 1;
    }
    p->have_can = 1;
    return 0;
}

/* the one cleanup path: whatever is open is closed; returns the exit status */
static int cleanup(fw_prog_t *p)
{
    char err[160];
    size_t held = hal_canring_count(&p->rec.bb.ring);
    uint64_t lost = hal_canring_lost(&p->rec.bb.ring);
    int bb = p->rec.bb.on;
    if (hal_canrec_close(&p->rec, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        p->rc = 1;
    } else if (bb && !p->o->quiet) {
        fprintf(stderr,
                PROG ": blackbox: %zu frames written (%" PRIu64 " older ones overwritten)\n", held,
                lost);
    }
    if (p->have_can) {
        hal_can_close(&p->can);
        p->have_can = 0;
    }
    return p->rc;
}

/* the own timer's phase: given, or random */
static double timer_phase(const fw_opts_t *o)
{
    if (o->clock_phase >= 0.0) {
        return o->clock_phase;
    }
    uint64_t x = hal_clock_now_ns() ^ ((uint64_t)getpid() << 32);
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdull;
    x ^= x >> 33;
    return (double)(x >> 11) * 0x1.0p-53;
}

int main(int argc, char **argv)
{
    static fw_opts_t o;
    static fw_prog_t p;
    char err[256];
    vp_fw_params_t prm;
    vp_fw_params_default(&prm);
    int r = parse_options(&o, &prm, argc, argv);
    if (r != 0) {
        return r == 1 ? 0 : r;
    }
    p.o = &o;
    if (fwhost_start(&p.h, &prm, o.autostart, o.as_hz, o.as_deg, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    p.h.peer_timeout_us = (uint64_t)o.peer_timeout_ms * 1000u;
    if (open_io(&p) != 0) {
        p.rc = 1;
        return cleanup(&p);
    }
    hal_cli_catch_stop_signals();
    /* readiness line: scripts start the plant once the controller listens */
    fprintf(stderr, PROG ": listening on %s (%s)\n", o.iface,
            o.timer ? "own timer" : "stepping on SYNC");
    if (o.timer) {
        fwhost_timer_init(&p.timer, hal_clock_now_ns(), p.h.io_us, o.time_scale, o.clock_ppm,
                          timer_phase(&o));
        vp_fw_run_timer(&p);
    } else {
        vp_fw_run_sync(&p);
    }
    if (o.sumpath && hal_cli_write_file(o.sumpath, vp_fw_summary, &p) != 0) {
        fprintf(stderr, PROG ": --summary %s: %s\n", o.sumpath, strerror(errno));
        p.rc = 1;
    }
    if (!o.quiet) {
        vp_fw_report(&p);
    }
    return cleanup(&p);
}
