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
            "      --ignore-id ID     frames with this CAN id (hex, e.g. 0x1C2) are neither fed\n"
            "                         nor compared (repeatable): a recording made before the\n"
            "                         controller sent that frame\n"
            "  -q, --quiet            only the exit status\n"
            "  -h, --help\n\n"
            "A recording in which vp-fw dropped stale ticks (summary stale_ticks > 0) does not\n"
            "replay identically: the log holds what arrived, before the drop.\n"
            "Exit status: 0 identical, 1 different, 2 bad option, parameter or log.\n");
}

int main(int argc, char **argv)
{
    const char *outpath = NULL;
    int quiet = 0, autostart = 0;
    float as_hz = 0.0f, as_deg = 0.0f;
    char err[256];
    vp_fw_params_t prm;
    vp_fw_params_default(&prm);
    replay_opts_t ro;
    memset(&ro, 0, sizeof ro);
    enum { O_AUTO = 256, O_IGNORE };
    static const struct option lo[] = {{"config", required_argument, 0, 'c'},
                                       {"set", required_argument, 0, 's'},
                                       {"autostart", required_argument, 0, O_AUTO},
                                       {"ignore-id", required_argument, 0, O_IGNORE},
                                       {"out", required_argument, 0, 'o'},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    int c;
    opterr = 0; /* hal_cli_bad_option words the message */
    while ((c = getopt_long(argc, argv, "c:s:o:qh", lo, NULL)) != -1) {
        switch (c) {
        case 'c':
            if (fwhost_params_load_ini(&prm, optarg, err, sizeof err) != 0) {
                fprintf(stderr, "vp-replay: %s\n", err);
                return 2;
            }
            break;
        case 's':
            if (fwhost_param_set_kv(&prm, optarg, err, sizeof err) != 0) {
                fprintf(stderr, "vp-replay: %s\n", err);
                return 2;
            }
            break;
        case O_AUTO:
            if (fwhost_parse_autostart(optarg, &as_hz, &as_deg, err, sizeof err) != 0) {
                fprintf(stderr, "vp-replay: %s\n", err);
                return 2;
            }
            autostart = 1;
            break;
        case O_IGNORE: {
            unsigned long id;
            char *end;
            errno = 0;
            id = strtoul(optarg, &end, 16);
            if (errno || end == optarg || *end || id > 0x7FFu || optarg[0] == '-') {
                fprintf(stderr, "vp-replay: --ignore-id '%s': not an 11-bit CAN id in hex\n",
                        optarg);
                return 2;
            }
            if (ro.nignore == REPLAY_IGNORE_MAX) {
                fprintf(stderr, "vp-replay: --ignore-id: at most %d ids\n", REPLAY_IGNORE_MAX);
                return 2;
            }
            ro.ignore[ro.nignore++] = (uint32_t)id;
            break;
        }
        case 'o':
            outpath = optarg;
            break;
        case 'q':
            quiet = 1;
            break;
        case 'h':
            usage(stdout);
            return 0;
        default:
            return hal_cli_bad_option("vp-replay", "c:s:o:qh", argc, argv);
        }
    }
    if (optind + 1 != argc) {
        fprintf(stderr, "vp-replay: one LOG file expected (see --help)\n");
        return 2;
    }
    const char *logpath = argv[optind];
    static fwhost_t h;
    if (fwhost_start(&h, &prm, autostart, as_hz, as_deg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-replay: %s\n", err);
        return 2;
    }
    FILE *in = strcmp(logpath, "-") == 0 ? stdin : fopen(logpath, "r");
    if (!in) {
        fprintf(stderr, "vp-replay: %s: %s\n", logpath, strerror(errno));
        return 2;
    }
    hal_canlog_t out;
    int have_out = 0;
    if (outpath) {
        if (hal_canlog_open(&out, outpath, "vcan0", err, sizeof err) != 0) {
            fprintf(stderr, "vp-replay: %s\n", err);
            if (in != stdin) {
                fclose(in);
            }
            return 2;
        }
        have_out = 1;
    }

    ro.out = have_out ? &out : NULL;
    replay_stats_t st;
    int rc = 0;
    if (replay_run(in, logpath, &h, &ro, &st, err, sizeof err) != 0) {
        fprintf(stderr, "vp-replay: %s\n", err);
        rc = 2;
    }
    if (in != stdin) {
        fclose(in);
    }
    if (have_out && hal_canlog_close(&out) != 0) {
        fprintf(stderr, "vp-replay: %s: write failed\n", outpath);
        rc = 2;
    }
    if (rc) {
        return rc;
    }
    const bool identical = replay_identical(&st);
    if (!quiet) {
        printf("vp-replay: %" PRIu64 " lines, %" PRIu64 " frames fed, %" PRIu64
               " recorded answers, %" PRIu64 " replayed, %" PRIu64 " identical",
               st.lines, st.fed, st.recorded, st.replayed, st.matched);
        if (identical) {
            printf(": identical\n");
        } else {
            printf(": DIFFERENT (%" PRIu64 " TORQUE frames differ, by up to %.2f N m)\n",
                   st.torque_diff, st.torque_max_diff);
            if (st.recorded == 0) {
                printf("  the log holds no frame of the controller (node 2)\n");
            } else if (st.first_diff_line) {
                printf("  first difference, line %" PRIu64 ":\n    recorded %s    replayed %s",
                       st.first_diff_line, st.first_rec, st.first_rep);
            } else {
                printf("  the replay sent %" PRIu64 " more frames than recorded\n",
                       st.replayed - st.matched);
            }
        }
    }
    return identical ? 0 : 1;
}
