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

static bool sent_by_fw(const vp_can_frame_t *f)
{
    if (f->flags & (VP_CAN_F_EXT | VP_CAN_F_ERR)) {
        return false;
    }
    switch (f->id) {
    case VP_ID_TORQUE:
    case VP_ID_STATUS:
    case VP_ID_ORBIT:
    case VP_ID_LOOP:
    case VP_ID_HB(VP_NODE_FW):
    case VP_ID_EMCY(VP_NODE_FW):
    case VP_ID_SDO_TX(VP_NODE_FW):
    case VP_ID_ACK:
        return true;
    default:
        return false;
    }
}

static bool same(const vp_can_frame_t *a, const vp_can_frame_t *b)
{
    return a->id == b->id && a->flags == b->flags && a->dlc == b->dlc &&
           memcmp(a->data, b->data, a->dlc) == 0;
}

/* --ignore-id: frames left out of the replay on both sides */
#define IGNORE_MAX 8
static uint32_t g_ignore[IGNORE_MAX];
static size_t g_nignore;

static bool ignored(const vp_can_frame_t *f)
{
    for (size_t i = 0; i < g_nignore; i++) {
        if (!(f->flags & VP_CAN_F_EXT) && f->id == g_ignore[i]) {
            return true;
        }
    }
    return false;
}

/* the replayed answers waiting to be matched with the recorded ones */
#define PEND_MAX 256

typedef struct {
    vp_can_frame_t f[PEND_MAX];
    size_t head, n;
    uint64_t overflow;
} pending_t;

typedef struct {
    uint64_t lines, fed, recorded, replayed, matched;
    uint64_t first_diff_line;
    char first_rec[VP_CANLOG_LINE_MAX], first_rep[VP_CANLOG_LINE_MAX];
    uint64_t torque_diff;   /* TORQUE frames that differ */
    double torque_max_diff; /* N m, largest |replayed - recorded| of either channel */
} stats_t;

/* the replayed controller's answers: written to the -o log and queued for comparison (a full
 * queue is counted, which makes the replay "different") */
static void queue_replayed(pending_t *pq, stats_t *st, const vp_can_frame_t *tx, size_t n,
                           hal_canlog_t *out, uint64_t t_us)
{
    for (size_t k = 0; k < n; k++) {
        if (ignored(&tx[k])) {
            continue;
        }
        st->replayed++;
        if (out) {
            hal_canlog_write(out, t_us, &tx[k]);
        }
        if (pq->n == PEND_MAX) {
            pq->overflow++;
            continue;
        }
        pq->f[(pq->head + pq->n) % PEND_MAX] = tx[k];
        pq->n++;
    }
}

static void note_diff(stats_t *st, const vp_can_frame_t *rec, const vp_can_frame_t *rep,
                      uint64_t t_us)
{
    if (st->first_diff_line == 0) {
        st->first_diff_line = st->lines;
        vp_canlog_format(st->first_rec, sizeof st->first_rec, t_us, "rec", rec);
        if (rep) {
            vp_canlog_format(st->first_rep, sizeof st->first_rep, t_us, "rep", rep);
        } else {
            snprintf(st->first_rep, sizeof st->first_rep, "(nothing)\n");
        }
    }
    vp_torque_t a, b;
    if (rep && rec->id == VP_ID_TORQUE && rep->id == VP_ID_TORQUE &&
        vp_decode_torque(rec, &a) == VP_OK && vp_decode_torque(rep, &b) == VP_OK) {
        st->torque_diff++;
        for (int i = 0; i < 2; i++) {
            double d = fabs((double)(a.cnm[i] - b.cnm[i])) * 0.01;
            if (d > st->torque_max_diff) {
                st->torque_max_diff = d;
            }
        }
    }
}

int main(int argc, char **argv)
{
    const char *outpath = NULL;
    int quiet = 0, autostart = 0;
    float as_hz = 0.0f, as_deg = 0.0f;
    char err[256];
    vp_fw_params_t prm;
    vp_fw_params_default(&prm);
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
            if (g_nignore == IGNORE_MAX) {
                fprintf(stderr, "vp-replay: --ignore-id: at most %d ids\n", IGNORE_MAX);
                return 2;
            }
            g_ignore[g_nignore++] = (uint32_t)id;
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

    static pending_t pq;
    stats_t st;
    memset(&st, 0, sizeof st);
    char line[256], ifc[32];
    int rc = 0;
    while (fgets(line, sizeof line, in)) {
        st.lines++;
        if (line[0] == '\n' || line[0] == '#') {
            continue;
        }
        uint64_t t_us;
        vp_can_frame_t f;
        if (strchr(line, '\n') == NULL && !feof(in)) {
            fprintf(stderr, "vp-replay: %s:%" PRIu64 ": line too long\n", logpath, st.lines);
            rc = 2;
            break;
        }
        if (vp_canlog_parse(line, &t_us, ifc, sizeof ifc, &f) != 0) {
            fprintf(stderr, "vp-replay: %s:%" PRIu64 ": not a candump -l line: %s", logpath,
                    st.lines, line);
            rc = 2;
            break;
        }
        if (ignored(&f)) {
            continue;
        }
        if (sent_by_fw(&f)) {
            st.recorded++;
            if (pq.n == 0) {
                /* the recorded controller stepped without a frame to step on: a tick whose ENC
                 * never came (closed by its timeout) or bus silence (an idle step; vp-fw stamps
                 * its log with its tick clock, so the gap is in the stamps) */
                vp_can_frame_t tx[FWHOST_TX_MAX];
                size_t n = 0;
                if (h.tick_open) {
                    n = fwhost_close_tick(&h, tx, FWHOST_TX_MAX);
                } else if (h.seen_sync && t_us > h.now_us) {
                    n = fwhost_on_idle(&h, t_us - h.now_us, tx, FWHOST_TX_MAX);
                }
                queue_replayed(&pq, &st, tx, n, have_out ? &out : NULL, t_us);
            }
            if (pq.n == 0) {
                note_diff(&st, &f, NULL, t_us);
                continue;
            }
            const vp_can_frame_t *r = &pq.f[pq.head];
            if (same(&f, r)) {
                st.matched++;
            } else {
                note_diff(&st, &f, r, t_us);
            }
            pq.head = (pq.head + 1u) % PEND_MAX;
            pq.n--;
            continue;
        }
        st.fed++;
        if (have_out) {
            hal_canlog_write(&out, t_us, &f);
        }
        vp_can_frame_t tx[FWHOST_TX_MAX];
        size_t n = fwhost_on_frame(&h, &f, tx, FWHOST_TX_MAX);
        queue_replayed(&pq, &st, tx, n, have_out ? &out : NULL, t_us);
    }
    if (ferror(in)) {
        fprintf(stderr, "vp-replay: %s: read error\n", logpath);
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
    const bool identical = st.recorded > 0 && st.matched == st.recorded &&
                           st.replayed == st.recorded && pq.overflow == 0;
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
