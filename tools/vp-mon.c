/*
 * vp-mon: the vibrophase bus decoded, live from a SocketCAN interface or from a candump -l
 * log: per frame its rate, last values with units and E2E rejections; per node its NMT
 * state, the controller's state and faults; alarms highlighted. A terminal view (ncurses),
 * or for scripts one text snapshot (--once), JSON lines (--json) or a CSV trace (--csv).
 * Names, units and factors are the DBC's (tools/mon/mon_table.c), values come from the
 * project's codec.
 */
#define _GNU_SOURCE
#include "hal/can.h"
#include "hal/cli.h"
#include "hal/clock.h"
#include "hal/socketcan.h"
#include "mon/mon_out.h"
#include "vp/canlog.h"

#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void usage(FILE *o)
{
    fprintf(o,
            "usage: vp-mon [-i IFACE] [options]        live, from a SocketCAN interface\n"
            "       vp-mon [options] LOG               from a candump -l log (- = stdin)\n\n"
            "The vibrophase bus decoded (names, units and factors of protocol/vibrophase.dbc,\n"
            "values from the project's codec): per frame its rate against the DBC cycle time,\n"
            "the last values and the E2E rejections a receiver would count (bad CRC or length,\n"
            "repeated, skipped and stale alive counters); per node the NMT state and heartbeat,\n"
            "the controller's state, fault, drives and latched faults, the last EMCY; alarms\n"
            "(a fault, a lost heartbeat, a silent frame, E2E rejections, a rate off) in red.\n"
            "On a terminal a live view (q quits, r resets the counters); otherwise, or with\n"
            "--once, one text snapshot at the end.\n\n"
            "  -i, --iface IFACE   SocketCAN interface (default vcan0 when no LOG is given)\n"
            "  LOG                 candump -l log (vp-plant/vp-fw/vp-loop --log, --blackbox)\n"
            "  -f, --follow        LOG: keep reading as the file grows (a run writing it)\n"
            "      --speed X       LOG: replay at X times the pace of its time stamps\n"
            "      --once          one text snapshot at the end of the LOG, or after --time\n"
            "                      (live; default 1 s), and exit\n"
            "      --json          JSON lines: a snapshot every --interval (log: of log time);\n"
            "                      with --once only the last\n"
            "      --csv FRAME     every accepted FRAME (name or hex id: LOOP, 0x482) as a CSV\n"
            "                      row: t_s and its signals (enum values as numbers)\n"
            "  -t, --time S        stop after S s (live: wall clock; LOG: of log time)\n"
            "      --interval S    seconds between snapshots and redraws (default 1; view 0.25)\n"
            "      --list          the frame and signal table (from the DBC) and exit\n"
            "  -q, --quiet         no summary line on stderr at the end\n"
            "  -h, --help          this text\n\n"
            "Inside tools/vcan-run stdin is not a terminal: the live view there works without\n"
            "keys (^C ends it; tools/vcan-run -I gives it the terminal); or follow a log from\n"
            "the host: vp-mon -f out/bus.log.\n"
            "Rates: log time for a log, the wall clock live; in a lockstep run the expected\n"
            "rates are scaled by the pace of SYNC (the plant waits for the controller).\n"
            "Exit status: 0 ok, 1 interface or file error, 2 bad option or a line that is not\n"
            "candump -l format.\n");
}

typedef struct {
    const char *iface, *log;
    int follow, once, json, list, quiet, csv;
    double speed, time_s, interval_s;
} opts_t;

static int parse_num(const char *opt, const char *s, double max, double *out)
{
    if (hal_cli_parse_positive(s, max, out) != 0) {
        fprintf(stderr, "vp-mon: %s '%s' is not a number in (0, %g]\n", opt, s, max);
        return -1;
    }
    return 0;
}

/* 0 run, 1 done (help, list), 2 usage error */
static int parse_opts(int argc, char **argv, opts_t *o)
{
    enum { O_SPEED = 256, O_ONCE, O_JSON, O_CSV, O_INTERVAL, O_LIST };
    static const struct option lo[] = {{"iface", required_argument, 0, 'i'},
                                       {"follow", no_argument, 0, 'f'},
                                       {"speed", required_argument, 0, O_SPEED},
                                       {"once", no_argument, 0, O_ONCE},
                                       {"json", no_argument, 0, O_JSON},
                                       {"csv", required_argument, 0, O_CSV},
                                       {"time", required_argument, 0, 't'},
                                       {"interval", required_argument, 0, O_INTERVAL},
                                       {"list", no_argument, 0, O_LIST},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    memset(o, 0, sizeof *o);
    o->csv = -1;
    opterr = 0;
    int c;
    while ((c = getopt_long(argc, argv, "i:ft:qh", lo, NULL)) != -1) {
        switch (c) {
        case 'i':
            o->iface = optarg;
            break;
        case 'f':
            o->follow = 1;
            break;
        case O_SPEED:
            if (parse_num("--speed", optarg, 1e6, &o->speed) != 0) {
                return 2;
            }
            break;
        case O_ONCE:
            o->once = 1;
            break;
        case O_JSON:
            o->json = 1;
            break;
        case O_CSV:
            o->csv = mon_msg_lookup(optarg);
            if (o->csv < 0) {
                fprintf(stderr, "vp-mon: --csv '%s': no such frame (see --list)\n", optarg);
                return 2;
            }
            break;
        case 't':
            if (parse_num("--time", optarg, 1e7, &o->time_s) != 0) {
                return 2;
            }
            break;
        case O_INTERVAL:
            if (parse_num("--interval", optarg, 3600, &o->interval_s) != 0) {
                return 2;
            }
            break;
        case O_LIST:
            o->list = 1;
            break;
        case 'q':
            o->quiet = 1;
            break;
        case 'h':
            usage(stdout);
            return 1;
        default:
            return hal_cli_bad_option("vp-mon", "i:ft:qh", argc, argv);
        }
    }
    if (optind < argc) {
        o->log = argv[optind++];
    }
    if (optind < argc) {
        fprintf(stderr, "vp-mon: one LOG at most ('%s' too; see --help)\n", argv[optind]);
        return 2;
    }
    if (o->log && o->iface) {
        fprintf(stderr, "vp-mon: either -i IFACE or a LOG, not both (see --help)\n");
        return 2;
    }
    if ((o->follow || o->speed > 0) && !o->log) {
        fprintf(stderr, "vp-mon: %s is for a LOG (see --help)\n", o->follow ? "-f" : "--speed");
        return 2;
    }
    if (o->csv >= 0 && (o->json || o->once)) {
        fprintf(stderr, "vp-mon: --csv goes alone, not with --json or --once\n");
        return 2;
    }
    if (o->list) {
        mon_print_list(stdout);
        return 1;
    }
    if (!o->log && !o->iface) {
        o->iface = "vcan0";
    }
    return 0;
}

/* ---- sources ------------------------------------------------------------------ */

typedef struct {
    hal_can_t can;
    int live;
    FILE *in;
    const char *path;
    uint64_t line_no;
    char part[512]; /* a line not yet complete (follow) */
    size_t npart;
    uint64_t wall0_ns;
} src_t;

static int src_open(src_t *s, const opts_t *o)
{
    char err[256];
    memset(s, 0, sizeof *s);
    s->wall0_ns = hal_clock_now_ns();
    if (!o->log) {
        /* a monitor that is not scheduled for a while (one CPU under User-Mode Linux, two
         * lockstep nodes running flat out) must not lose frames: 8 MiB of queue */
        hal_socketcan_opts_t so = {.rcvbuf_bytes = 8 << 20};
        if (hal_socketcan_open(&s->can, o->iface ? o->iface : "vcan0", &so, err, sizeof err) != 0) {
            fprintf(stderr, "vp-mon: %s\n", err);
            return 1;
        }
        s->live = 1;
        return 0;
    }
    s->path = o->log;
    s->in = strcmp(o->log, "-") == 0 ? stdin : fopen(o->log, "r");
    if (!s->in) {
        fprintf(stderr, "vp-mon: %s: %s\n", o->log, strerror(errno));
        return 1;
    }
    return 0;
}

static void src_close(src_t *s)
{
    if (s->live) {
        hal_can_close(&s->can);
    } else if (s->in && s->in != stdin) {
        fclose(s->in);
    }
}

static uint64_t wall_us(const src_t *s)
{
    return (hal_clock_now_ns() - s->wall0_ns) / 1000u;
}

/* 1 a frame, 0 nothing within timeout_us (live, follow), -1 end of the log, -2 read error,
 * -3 a line that is not candump -l format (reported) */
static int src_next(src_t *s, int follow, int64_t timeout_us, vp_can_frame_t *f, uint64_t *t_us)
{
    if (s->live) {
        int r = hal_can_recv(&s->can, f, timeout_us);
        if (r == -EINTR) {
            return 0;
        }
        if (r < 0) {
            fprintf(stderr, "vp-mon: receive: %s\n", s->can.err);
            return -2;
        }
        *t_us = wall_us(s);
        return r == HAL_RECV_FRAME ? 1 : 0;
    }
    for (;;) {
        int ch = getc(s->in);
        if (ch == EOF) {
            if (ferror(s->in)) {
                fprintf(stderr, "vp-mon: %s: read error\n", s->path);
                return -2;
            }
            if (!follow) {
                if (s->npart == 0) {
                    return -1;
                }
                ch = '\n'; /* a last line without its newline */
            } else {
                clearerr(s->in);
                usleep((useconds_t)(timeout_us > 50000 ? 50000 : timeout_us > 0 ? timeout_us : 0));
                return 0;
            }
        }
        if (ch != '\n') {
            if (s->npart + 1 < sizeof s->part) {
                s->part[s->npart++] = (char)ch;
            }
            continue;
        }
        s->part[s->npart] = '\0';
        s->npart = 0;
        s->line_no++;
        char ifc[32];
        if (s->part[0] == '\0' || s->part[0] == '#') {
            continue;
        }
        if (vp_canlog_parse(s->part, t_us, ifc, sizeof ifc, f) != 0) {
            fprintf(stderr, "vp-mon: %s:%" PRIu64 ": not a candump -l line: %.60s\n", s->path,
                    s->line_no, s->part);
            return -3;
        }
        return 1;
    }
}

/* ---- the run --------------------------------------------------------------------- */

typedef struct {
    mon_t m;
    const char *source;
    int tui, rc;
    uint64_t t_start;  /* bus time of the first frame */
    uint64_t next_out; /* next snapshot (bus or wall time, us) */
    uint64_t wall_last_frame, t_last_frame;
    int ended, eof;
} run_t;

static uint64_t interval_us(const opts_t *o, int tui)
{
    double s = o->interval_s > 0 ? o->interval_s : tui ? 0.25 : 1.0;
    return (uint64_t)(s * 1e6);
}

/* a snapshot when its time has come; the clock is the bus's for a log read as fast as it
 * goes, the wall's otherwise */
static int output_due(run_t *r, const opts_t *o, const src_t *s, uint64_t bus_t)
{
    int by_wall = s->live || o->follow || o->speed > 0 || r->tui;
    uint64_t now = by_wall ? wall_us(s) : bus_t;
    if (now < r->next_out) {
        return 0;
    }
    r->next_out = now + interval_us(o, r->tui);
    return 1;
}

static void show(run_t *r, const opts_t *o, const char *status)
{
    if (r->tui) {
        int key = mon_tui_draw(&r->m, r->source, status);
        if (key == 'q' || key == 'Q') {
            hal_cli_request_stop();
        } else if (key == 'r' || key == 'R') {
            mon_reset(&r->m);
        }
    } else if (o->json && !o->once) {
        mon_print_json(stdout, &r->m, r->source);
    }
}

/* waits for the pace of --speed: the log's time stamp t_us is due at wall t0 + t / speed */
static void pace(run_t *r, const opts_t *o, const src_t *s, uint64_t t_us)
{
    if (o->speed <= 0) {
        return;
    }
    uint64_t due = (uint64_t)((double)(t_us - r->t_start) / o->speed);
    while (wall_us(s) < due && !hal_cli_stop_requested()) {
        if (r->tui && output_due(r, o, s, t_us)) {
            show(r, o, "replaying");
        }
        uint64_t left = due - wall_us(s);
        usleep((useconds_t)(left > 20000 ? 20000 : left));
    }
}

static void one_frame(run_t *r, const opts_t *o, const src_t *s, const vp_can_frame_t *f,
                      uint64_t t_us)
{
    if (!r->m.started) {
        r->t_start = t_us;
    }
    pace(r, o, s, t_us);
    mon_feed(&r->m, t_us, f);
    r->wall_last_frame = wall_us(s);
    r->t_last_frame = t_us;
    if (o->csv >= 0 && mon_msg_index(f->id) == o->csv && !(f->flags & VP_CAN_F_RTR)) {
        const mon_stat_t *st = &r->m.st[o->csv];
        if (st->have && st->t_good == t_us && st->last.dlc == f->dlc &&
            memcmp(st->last.data, f->data, f->dlc) == 0) {
            mon_csv_row(stdout, &r->m, (size_t)o->csv);
        }
    }
}

static int time_up(const run_t *r, const opts_t *o, const src_t *s)
{
    double lim = o->time_s > 0 ? o->time_s : (o->once && s->live ? 1.0 : 0.0);
    if (lim <= 0) {
        return 0;
    }
    uint64_t span = s->live ? wall_us(s) : (r->m.started ? r->m.t_now - r->t_start : 0);
    return (double)span >= lim * 1e6;
}

static void loop(run_t *r, const opts_t *o, src_t *s)
{
    while (!hal_cli_stop_requested() && !r->ended) {
        vp_can_frame_t f;
        uint64_t t = 0;
        int got = src_next(s, o->follow, (int64_t)interval_us(o, r->tui) / 4, &f, &t);
        if (s->live) {
            r->m.dropped = s->can.cnt.rx_dropped;
        }
        if (got == 1) {
            one_frame(r, o, s, &f, t);
        } else if (got == -1) {
            r->ended = r->eof = 1;
        } else if (got < 0) {
            r->rc = got == -3 ? 2 : 1;
            return;
        } else if (s->live) {
            mon_tick_clock(&r->m, wall_us(s));
        } else if (r->m.started && wall_us(s) - r->wall_last_frame > 500000u &&
                   !mon_lockstep(&r->m)) {
            /* a followed log that stopped growing: the bus has gone quiet */
            mon_tick_clock(&r->m, r->t_last_frame + wall_us(s) - r->wall_last_frame);
        }
        if (time_up(r, o, s)) {
            r->ended = 1;
        }
        if (o->csv < 0 && output_due(r, o, s, r->m.t_now)) {
            show(r, o, s->live ? "live" : o->follow ? "following the log" : "reading");
        }
    }
}

static void summary(const run_t *r)
{
    size_t n;
    mon_msgs(&n);
    uint32_t crc = 0, rep = 0, skip = 0, stale = 0, other = 0;
    for (size_t i = 0; i < n; i++) {
        const mon_stat_t *s = &r->m.st[i];
        crc += s->bad_crc;
        rep += s->repeated;
        skip += s->skipped;
        stale += s->stale;
        other += s->bad_dlc + s->bad_format + s->bad_range;
    }
    mon_alarms_t a;
    mon_alarms(&r->m, &a);
    fprintf(stderr,
            "vp-mon: %" PRIu64 " frames (%" PRIu64 " unknown) over %.3f s; E2E: %u bad CRC, %u "
            "repeated, %u skipped, %u stale, %u length/format/range; %zu alarm%s%s%s\n",
            r->m.frames, r->m.unknown, (double)(r->m.t_now - r->m.t_first) * 1e-6, crc, rep, skip,
            stale, other, a.n, a.n == 1 ? "" : "s", a.n ? ", first: " : "", a.n ? a.text[0] : "");
}

int main(int argc, char **argv)
{
    opts_t o;
    int prc = parse_opts(argc, argv, &o);
    if (prc) {
        return prc == 1 ? 0 : prc;
    }
    static run_t r;
    mon_init(&r.m);
    r.m.live = !o.log;
    r.source = o.log ? o.log : o.iface;
    r.tui = !o.once && !o.json && o.csv < 0 && isatty(STDOUT_FILENO);
    src_t s;
    if (src_open(&s, &o) != 0) {
        return 1;
    }
    char err[256];
    if (r.tui && mon_tui_open(err, sizeof err) != 0) {
        fprintf(stderr, "vp-mon: %s\n", err);
        src_close(&s);
        return 1;
    }
    if (o.csv >= 0) {
        mon_csv_header(stdout, (size_t)o.csv);
    }
    hal_cli_catch_stop_signals();
    loop(&r, &o, &s);
    if (r.tui) {
        while (r.rc == 0 && r.eof && !hal_cli_stop_requested()) { /* the end of a log: until q */
            show(&r, &o, "end of the log");
            usleep(100000);
        }
        mon_tui_close();
    }
    src_close(&s);
    if (r.rc == 0 && o.csv < 0 && !r.tui) {
        if (o.json) {
            mon_print_json(stdout, &r.m, r.source);
        } else {
            mon_print_text(stdout, &r.m, r.source);
        }
    }
    if (!o.quiet && r.rc != 2) {
        summary(&r);
    }
    return r.rc;
}
