/*
 * vp-fw: the firmware on a Linux host. Binds the portable core (vp_fw) to a
 * SocketCAN interface. Steps on the plant's SYNC/ENC (lockstep and real time
 * with the plant as master) or on its own timer (--timer: scaled, off the
 * plant's clock by a rate offset, as an MCU). The loops are in vp_fw_loop.c.
 */
#define _GNU_SOURCE
#include "fwhost_ini.h"
#include "fwhost_os.h"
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
           "      --eds             the object dictionary as a CiA 306 EDS\n"
           "                        (protocol/vibrophase_fw.eds) and exit\n"
           "      --timer           step on the controller's own timer (CLOCK_MONOTONIC) instead\n"
           "                        of SYNC, as an MCU does: real time on its own clock\n"
           "      --time-scale F    own timer: run at F of wall speed, 0 < F <= 10 (default 1;\n"
           "                        e.g. 0.2 where the machine cannot keep 1 kHz; the plant\n"
           "                        runs with the same --time-scale)\n"
           "      --clock-ppm PPM   own timer: rate offset from the plant's clock, -10000..10000\n"
           "                        (a real MCU's crystal: +-200)\n"
           "      --clock-phase F   own timer: phase of its steps, 0 <= F < 1 of a period\n"
           "                        (default random)\n"
           "      --timer-free      own timer: no SYNC alignment (by default each SYNC's arrival\n"
           "                        slews the timer's phase, at most 1/50 period per SYNC, so\n"
           "                        that the steps fall half a period after the SYNCs, as a\n"
           "                        CiA 402 drive trims its cycle; free, the steps slide through\n"
           "                        the plant's ticks at the rate offset)\n"
           "      --autostart HZ,DEG  START at the first tick with that crank frequency and gamma\n"
           "                        (same path as a vpctl start; for scripted lockstep runs)\n"
           "      --seed N          the boot token from seed N (0..2^64-1) instead of getrandom:\n"
           "                        lockstep logs byte-identical run to run (tests); never on a\n"
           "                        machine (a recording of one boot would replay in the next)\n"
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

typedef struct {
    fw_opts_t *o;
    vp_fw_params_t *prm;
} opt_ctx_t;

/* --config FILE and --set NAME=VALUE, applied in command-line order */
static int opt_config(void *ctx, const char *arg)
{
    char err[256];
    if (fwhost_params_load_ini(((opt_ctx_t *)ctx)->prm, arg, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    return 0;
}

static int opt_set(void *ctx, const char *arg)
{
    char err[256];
    if (fwhost_param_set_kv(((opt_ctx_t *)ctx)->prm, arg, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    return 0;
}

static int opt_list(void *ctx, const char *arg)
{
    (void)ctx;
    (void)arg;
    fwhost_params_list(stdout);
    return 1;
}

static int opt_md(void *ctx, const char *arg)
{
    (void)ctx;
    (void)arg;
    fwhost_params_print_md(stdout);
    return 1;
}

static int opt_eds(void *ctx, const char *arg)
{
    (void)ctx;
    (void)arg;
    fwhost_params_print_eds(stdout);
    return 1;
}

static int opt_seed(void *ctx, const char *arg)
{
    char err[256];
    fw_opts_t *o = ((opt_ctx_t *)ctx)->o;
    if (fwhost_parse_seed(arg, &o->seed, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": --seed: %s\n", err);
        return 2;
    }
    o->have_seed = 1;
    return 0;
}

static int opt_autostart(void *ctx, const char *arg)
{
    char err[256];
    fw_opts_t *o = ((opt_ctx_t *)ctx)->o;
    if (fwhost_parse_autostart(arg, &o->as_hz, &o->as_deg, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 2;
    }
    o->autostart = 1;
    return 0;
}

/* 0 run, 1 done (printed), 2 bad command line */
static int parse_options(fw_opts_t *o, vp_fw_params_t *prm, int argc, char **argv)
{
    memset(o, 0, sizeof *o);
    o->iface = "vcan0";
    o->idle_ms = 200;
    o->peer_timeout_ms = FWHOST_PEER_TIMEOUT_US / 1000;
    o->time_scale = 1.0;
    o->clock_phase = -1.0;
    opt_ctx_t ctx = {o, prm};
    const hal_cli_opt_t t[] = {
        {"iface", 'i', HAL_OPT_STR, &o->iface, 0, 0, NULL},
        {"config", 'c', HAL_OPT_CALL, NULL, 0, 0, opt_config},
        {"print-ini", 0, HAL_OPT_FLAG, &o->print_ini, 0, 0, NULL},
        {"set", 's', HAL_OPT_CALL, NULL, 0, 0, opt_set},
        {"list-params", 0, HAL_OPT_CALL0, NULL, 0, 0, opt_list},
        {"params-md", 0, HAL_OPT_CALL0, NULL, 0, 0, opt_md},
        {"eds", 0, HAL_OPT_CALL0, NULL, 0, 0, opt_eds},
        {"timer", 0, HAL_OPT_FLAG, &o->timer, 0, 0, NULL},
        {"time-scale", 0, HAL_OPT_POS, &o->time_scale, 0, 10.0, NULL},
        {"clock-ppm", 0, HAL_OPT_NUM, &o->clock_ppm, -10000.0, 10000.0, NULL},
        {"clock-phase", 0, HAL_OPT_NUM, &o->clock_phase, 0.0, 0.999999, NULL},
        {"timer-free", 0, HAL_OPT_FLAG, &o->timer_free, 0, 0, NULL},
        {"autostart", 0, HAL_OPT_CALL, NULL, 0, 0, opt_autostart},
        {"seed", 0, HAL_OPT_CALL, NULL, 0, 0, opt_seed},
        {"idle-ms", 0, HAL_OPT_LONG, &o->idle_ms, 1, 60000, NULL},
        {"peer-timeout", 0, HAL_OPT_LONG, &o->peer_timeout_ms, 100, 3600000, NULL},
        {"peer-timeout-ms", 0, HAL_OPT_LONG, &o->peer_timeout_ms, 100, 3600000, NULL},
        {"log", 'l', HAL_OPT_STR, &o->logpath, 0, 0, NULL},
        {"blackbox", 0, HAL_OPT_STR, &o->bbpath, 0, 0, NULL},
        {"summary", 0, HAL_OPT_STR, &o->sumpath, 0, 0, NULL},
        {"quiet", 'q', HAL_OPT_FLAG, &o->quiet, 0, 0, NULL},
    };
    int r = hal_cli_getopt(PROG, t, sizeof t / sizeof t[0], 0, &ctx, usage, argc, argv, NULL);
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
    /* this boot's token: drawn now, so that no recording of an earlier boot is fresh */
    uint32_t token;
    if (o.have_seed) {
        token = vp_fv_token(o.seed, VP_NODE_FW);
    } else if (fwhost_random_token(&token, err, sizeof err) != 0) {
        fprintf(stderr, PROG ": %s\n", err);
        return 1;
    }
    vp_fw_set_boot_token(&p.h.fw, token);
    if (open_io(&p) != 0) {
        p.rc = 1;
        return cleanup(&p);
    }
    hal_cli_catch_stop_signals();
    /* readiness line: scripts start the plant once the controller listens */
    fprintf(stderr, PROG ": listening on %s (%s, boot token 0x%08X%s)\n", o.iface,
            o.timer ? "own timer" : "stepping on SYNC", (unsigned)token,
            o.have_seed ? " from --seed" : "");
    if (o.timer) {
        fwhost_timer_init(&p.timer, hal_clock_now_ns(), p.h.io_us, o.time_scale, o.clock_ppm,
                          timer_phase(&o));
        p.timer.align = !o.timer_free;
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
