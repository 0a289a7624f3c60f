/*
 * vp-replay: a recorded bus log replayed through the controller (fwhost + core,
 * the code vp-fw runs), open loop. Every frame the controller did not send is fed
 * to it in log order; what it sends is compared, frame by frame, with what the
 * controller of the recording sent. Identical: the run is reproduced exactly
 * (regression data, moteus-style). With other parameters (--set, --config): what
 * this controller would have commanded on the same measurements, and how far that
 * is from the recording. A log line that is not candump format is an error.
 */
#define _GNU_SOURCE
#include "fwhost.h"
#include "fwhost_ini.h"
#include "hal/cli.h"
#include "hal/log.h"
#include "replay_log.h"
#include "vp/canlog.h"

#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* a copy of a stream that cannot be read twice (standard input), rewound */
static FILE *spool(FILE *in)
{
    FILE *t = tmpfile();
    char buf[4096];
    size_t n;
    while (t && (n = fread(buf, 1, sizeof buf, in)) > 0) {
        if (fwrite(buf, 1, n, t) != n) {
            fclose(t);
            return NULL;
        }
    }
    if (t && (ferror(in) || fseek(t, 0, SEEK_SET) != 0)) {
        fclose(t);
        return NULL;
    }
    return t;
}

static void usage(FILE *o)
{
    fprintf(o,
            "usage: vp-replay [options] LOG\n"
            "Replays a candump -l log (vp-fw --log/--blackbox, vp-plant --log/--blackbox,\n"
            "vp-loop --log, candump -l) through the controller, open loop: the frames it did\n"
            "not send are fed in log order, the frames it sends are compared with the recorded\n"
            "ones (TORQUE, STATUS, ORBIT, LOOP, heartbeat, EMCY, SDO answers of node 2).\n\n"
            "  -c, --config FILE.ini  controller parameters (as vp-fw --config)\n"
            "  -s, --set NAME=VALUE   controller parameter (repeatable, as vp-fw --set)\n"
            "      --autostart HZ,DEG the recorded controller was started with --autostart\n"
            "  -o, --out FILE         the replayed run as a candump -l log (received frames and\n"
            "                         the replayed controller's answers, \"-\" = stdout)\n"
            "      --legacy           the recording predates command freshness (issue 11): the\n"
            "                         replayed controller speaks that protocol (CMD and SDO\n"
            "                         writes unsealed, TORQUE with its plain CRC, no FRESH)\n"
            "      --token HEX        the recorded controller's boot token (default: from its\n"
            "                         first FRESH 0x2C2 frame in the log)\n"
            "      --ignore-id ID     frames with this CAN id (hex, e.g. 0x1C2) are neither fed\n"
            "                         nor compared (repeatable): a recording made before the\n"
            "                         controller sent that frame\n"
            "  -q, --quiet            only the exit status\n"
            "  -h, --help\n\n"
            "A recording in which vp-fw dropped stale ticks (summary stale_ticks > 0) does not\n"
            "replay identically: the log holds what arrived, before the drop.\n"
            "Exit status: 0 identical, 1 different, 2 bad option, parameter or log.\n");
}

typedef struct {
    const char *outpath, *logpath;
    int quiet, autostart, legacy, have_token;
    float as_hz, as_deg;
    uint32_t token;
    vp_fw_params_t prm;
    replay_opts_t ro;
} opts_t;

enum { O_AUTO = 256, O_IGNORE, O_LEGACY, O_TOKEN };

/* a hex number of at most max; 0 ok, -1 */
static int parse_hex(const char *s, unsigned long max, unsigned long *v)
{
    char *end;
    errno = 0;
    *v = strtoul(s, &end, 16);
    return (errno || end == s || *end || *v > max || s[0] == '-') ? -1 : 0;
}

/* one option with an argument; 0 ok, 2 bad (message printed) */
static int apply_option(int c, opts_t *o)
{
    char err[256];
    unsigned long v;
    switch (c) {
    case 'c':
        if (fwhost_params_load_ini(&o->prm, optarg, err, sizeof err) != 0) {
            fprintf(stderr, "vp-replay: %s\n", err);
            return 2;
        }
        return 0;
    case 's':
        if (fwhost_param_set_kv(&o->prm, optarg, err, sizeof err) != 0) {
            fprintf(stderr, "vp-replay: %s\n", err);
            return 2;
        }
        return 0;
    case O_AUTO:
        if (fwhost_parse_autostart(optarg, &o->as_hz, &o->as_deg, err, sizeof err) != 0) {
            fprintf(stderr, "vp-replay: %s\n", err);
            return 2;
        }
        o->autostart = 1;
        return 0;
    case O_TOKEN:
        if (parse_hex(optarg, 0xFFFFFFFFul, &v) != 0 || v == 0) {
            fprintf(stderr, "vp-replay: --token '%s': not a 32-bit token in hex (not 0)\n", optarg);
            return 2;
        }
        o->token = (uint32_t)v;
        o->have_token = 1;
        return 0;
    default: /* O_IGNORE */
        if (parse_hex(optarg, 0x7FFu, &v) != 0) {
            fprintf(stderr, "vp-replay: --ignore-id '%s': not an 11-bit CAN id in hex\n", optarg);
            return 2;
        }
        if (o->ro.nignore == REPLAY_IGNORE_MAX) {
            fprintf(stderr, "vp-replay: --ignore-id: at most %d ids\n", REPLAY_IGNORE_MAX);
            return 2;
        }
        o->ro.ignore[o->ro.nignore++] = (uint32_t)v;
        return 0;
    }
}

/* the command line into o; 0 run, 1 done (exit 0), 2 bad */
static int parse_args(int argc, char **argv, opts_t *o)
{
    static const struct option lo[] = {{"config", required_argument, 0, 'c'},
                                       {"set", required_argument, 0, 's'},
                                       {"autostart", required_argument, 0, O_AUTO},
                                       {"ignore-id", required_argument, 0, O_IGNORE},
                                       {"legacy", no_argument, 0, O_LEGACY},
                                       {"token", required_argument, 0, O_TOKEN},
                                       {"out", required_argument, 0, 'o'},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    int c, rc = 0;
    opterr = 0; /* hal_cli_bad_option words the message */
    while (rc == 0 && (c = getopt_long(argc, argv, "c:s:o:qh", lo, NULL)) != -1) {
        if (c == 'o') {
            o->outpath = optarg;
        } else if (c == 'q') {
            o->quiet = 1;
        } else if (c == O_LEGACY) {
            o->legacy = 1;
        } else if (c == 'h') {
            usage(stdout);
            return 1;
        } else if (c == 'c' || c == 's' || c == O_AUTO || c == O_TOKEN || c == O_IGNORE) {
            rc = apply_option(c, o);
        } else {
            return hal_cli_bad_option("vp-replay", "c:s:o:qh", argc, argv);
        }
    }
    if (rc != 0) {
        return rc;
    }
    if (optind + 1 != argc) {
        fprintf(stderr, "vp-replay: one LOG file expected (see --help)\n");
        return 2;
    }
    o->logpath = argv[optind];
    return 0;
}

static void print_result(const replay_stats_t *st, const opts_t *o)
{
    printf("vp-replay: %" PRIu64 " lines, %" PRIu64 " frames fed, %" PRIu64
           " recorded answers, %" PRIu64 " replayed, %" PRIu64 " identical",
           st->lines, st->fed, st->recorded, st->replayed, st->matched);
    if (replay_identical(st)) {
        printf(": identical\n");
        return;
    }
    printf(": DIFFERENT (%" PRIu64 " TORQUE frames differ, by up to %.2f N m)\n", st->torque_diff,
           st->torque_max_diff);
    if (!o->legacy && !o->have_token && st->recorded > 0) {
        printf("  the log holds no FRESH 0x%03X: a recording from before command "
               "freshness? replay it with --legacy\n",
               VP_ID_FRESH(VP_NODE_FW));
    }
    if (st->recorded == 0) {
        printf("  the log holds no frame of the controller (node 2)\n");
    } else if (st->first_diff_line) {
        printf("  first difference, line %" PRIu64 ":\n    recorded %s    replayed %s",
               st->first_diff_line, st->first_rec, st->first_rep);
    } else {
        printf("  the replay sent %" PRIu64 " more frames than recorded\n",
               st->replayed - st->matched);
    }
}

/* the log, its token and the -o log opened; 0 ok, 2 with message */
static int open_inputs(opts_t *o, fwhost_t *h, FILE **in, hal_canlog_t *out, int *have_out)
{
    char err[256];
    *in = strcmp(o->logpath, "-") == 0 ? stdin : fopen(o->logpath, "r");
    if (!*in) {
        fprintf(stderr, "vp-replay: %s: %s\n", o->logpath, strerror(errno));
        return 2;
    }
    if (*in == stdin && !o->legacy && !o->have_token && (*in = spool(stdin)) == NULL) {
        fprintf(stderr, "vp-replay: -: cannot keep a copy of standard input: %s\n",
                strerror(errno));
        return 2;
    }
    if (o->legacy) {
        vp_fw_set_legacy(&h->fw, true);
    } else {
        /* the recorded controller's boot token: its CMD and SDO writes were sealed with it */
        if (!o->have_token) {
            o->have_token = replay_find_token(*in, &o->token) == 0;
        }
        vp_fw_set_boot_token(&h->fw, o->have_token ? o->token : 0u);
    }
    *have_out = 0;
    if (o->outpath) {
        if (hal_canlog_open(out, o->outpath, "vcan0", err, sizeof err) != 0) {
            fprintf(stderr, "vp-replay: %s\n", err);
            if (*in != stdin) {
                fclose(*in);
            }
            return 2;
        }
        *have_out = 1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    static opts_t o;
    vp_fw_params_default(&o.prm);
    int rc = parse_args(argc, argv, &o);
    if (rc != 0) {
        return rc == 1 ? 0 : 2;
    }
    static fwhost_t h;
    char err[256];
    if (fwhost_start(&h, &o.prm, o.autostart, o.as_hz, o.as_deg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-replay: %s\n", err);
        return 2;
    }
    FILE *in;
    static hal_canlog_t out; /* o.ro.out points here: static as o is */
    int have_out;
    if (open_inputs(&o, &h, &in, &out, &have_out) != 0) {
        return 2;
    }
    o.ro.out = have_out ? &out : NULL;
    replay_stats_t st;
    if (replay_run(in, o.logpath, &h, &o.ro, &st, err, sizeof err) != 0) {
        fprintf(stderr, "vp-replay: %s\n", err);
        rc = 2;
    }
    if (in != stdin) {
        fclose(in);
    }
    if (have_out && hal_canlog_close(&out) != 0) {
        fprintf(stderr, "vp-replay: %s: write failed\n", o.outpath);
        rc = 2;
    }
    if (rc) {
        return rc;
    }
    if (!o.quiet) {
        print_result(&st, &o);
    }
    return replay_identical(&st) ? 0 : 1;
}
