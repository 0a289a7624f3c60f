/*
 * vp-mcu-replay: the controller inputs of a recorded candump log fed to the MCU image (vp-mcu
 * under QEMU) over its slcan link, and at the same time to the host build of the same
 * controller (fwhost + core, as vp-replay). Lockstep: after each input frame the host build's
 * answers are computed and as many answers are awaited from the image, then compared frame by
 * frame. Also compared with the answers in the recording, like vp-replay.
 * The link is a UNIX stream socket (QEMU: -chardev socket,path=P,server=on) or a tty path.
 */
#define _GNU_SOURCE
#include "fwhost.h"
#include "hal/cli.h"
#include "hal/log.h"
#include "hal/slcan.h"
#include "vp/canlog.h"

#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <inttypes.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

static void usage(FILE *o)
{
    fprintf(o, "usage: vp-mcu-replay [options] --link PATH LOG\n"
               "Feeds the controller inputs of a candump -l LOG to the MCU image over slcan and\n"
               "to the host build of the controller; compares the image's answers with the\n"
               "host build's (and both with the recording).\n\n"
               "  -L, --link PATH        UNIX socket (QEMU -chardev socket,server=on) or tty\n"
               "      --autostart HZ,DEG the recorded controller was started with --autostart\n"
               "                         (the START is sent to the image where fwhost injects it)\n"
               "  -o, --out FILE         the image's run as a candump -l log\n"
               "  -t, --timeout-ms MS    wait for each answer of the image (default 10000)\n"
               "      --torque-lsb N     accept TORQUE answers whose torques differ by at most N\n"
               "                         LSB (0.01 N m) from the host build's (default 0)\n"
               "  -q, --quiet            only the exit status\n"
               "  -h, --help\n\n"
               "Exit status: 0 the image answered as the host build (identical, or within\n"
               "--torque-lsb), 1 different (or the image stopped answering), 2 bad option, log\n"
               "or link.\n");
}

typedef struct {
    int fd;
    int timeout_ms;
    hal_slcan_dec_t dec;
    uint8_t buf[4096];
    size_t n, pos;
    uint64_t bad_lines;
} link_t;

static int link_open(link_t *l, const char *path, char *err, size_t errlen)
{
    memset(l, 0, sizeof *l);
    hal_slcan_dec_init(&l->dec);
    struct sockaddr_un sa = {.sun_family = AF_UNIX};
    if (strlen(path) < sizeof sa.sun_path) {
        strcpy(sa.sun_path, path);
        l->fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        for (int i = 0; l->fd >= 0 && i < 100; i++) { /* QEMU may still be starting */
            if (connect(l->fd, (struct sockaddr *)&sa, sizeof sa) == 0) {
                return 0;
            }
            if (errno != ENOENT && errno != ECONNREFUSED) {
                break;
            }
            struct timespec ts = {0, 50000000};
            nanosleep(&ts, NULL);
        }
        if (l->fd >= 0) {
            close(l->fd);
        }
    }
    l->fd = open(path, O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (l->fd < 0) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

static int link_write(link_t *l, const char *s, size_t n)
{
    while (n > 0) {
        ssize_t w = write(l->fd, s, n);
        if (w < 0 && errno == EINTR) {
            continue;
        }
        if (w <= 0) {
            return -1;
        }
        s += w;
        n -= (size_t)w;
    }
    return 0;
}

static int link_send(link_t *l, const vp_can_frame_t *f)
{
    char line[HAL_SLCAN_LINE_MAX];
    const size_t n = hal_slcan_encode(f, line);
    return n ? link_write(l, line, n) : -1;
}

/* the next line from the image: 1 a frame, 0 a command answer (CR, BEL, V...), -1 timeout or
 * link closed */
static int link_line(link_t *l, vp_can_frame_t *f)
{
    for (;;) {
        while (l->pos < l->n) {
            const char *line = NULL;
            switch (hal_slcan_dec_byte(&l->dec, l->buf[l->pos++], f, &line)) {
            case HAL_SLCAN_FRAME:
                return 1;
            case HAL_SLCAN_CMD:
                return 0;
            case HAL_SLCAN_BAD:
                l->bad_lines++;
                break;
            case HAL_SLCAN_NONE:
                break;
            }
        }
        struct pollfd p = {.fd = l->fd, .events = POLLIN};
        int r = poll(&p, 1, l->timeout_ms);
        if (r < 0 && errno == EINTR) {
            continue;
        }
        if (r <= 0) {
            return -1;
        }
        ssize_t n = read(l->fd, l->buf, sizeof l->buf);
        if (n <= 0) {
            return -1;
        }
        l->n = (size_t)n;
        l->pos = 0;
    }
}

static int link_frame(link_t *l, vp_can_frame_t *f)
{
    int r;
    while ((r = link_line(l, f)) == 0) {
    }
    return r;
}

typedef struct {
    uint64_t lines, fed, host_answers, image_answers, same, recorded, rec_same;
    uint64_t resealed;         /* recorded commands re-sealed with the freshness value */
    uint32_t t_token, p_token; /* what the host build seals TORQUE with (boot, plant epoch) */
    uint64_t torque_near;      /* TORQUE answers within the tolerance, not identical */
    uint64_t other_diff;       /* other answers that differ */
    int torque_max_lsb;        /* largest torque difference of a differing TORQUE answer */
    int tol_lsb;
    uint64_t first_line;
    char first_host[VP_CANLOG_LINE_MAX], first_image[VP_CANLOG_LINE_MAX];
    bool lost; /* the image stopped answering */
    /* the host build's answers, to be matched with the recorded ones (as vp-replay) */
    vp_can_frame_t pend[256];
    size_t ph, pn;
} stats_t;

static bool sent_by_fw(const vp_can_frame_t *f)
{
    return !(f->flags & (VP_CAN_F_EXT | VP_CAN_F_ERR)) && vp_id_sender(f->id) == VP_NODE_FW;
}

static bool same(const vp_can_frame_t *a, const vp_can_frame_t *b)
{
    return a->id == b->id && a->flags == b->flags && a->dlc == b->dlc &&
           memcmp(a->data, b->data, a->dlc) == 0;
}

/* two TORQUE answers with the same counter and flags: the larger torque difference of the
 * two channels in LSB (0.01 N m); -1 for anything else */
static int torque_lsb(const stats_t *st, const vp_can_frame_t *a, const vp_can_frame_t *b)
{
    vp_torque_t x, y;
    if (a->id != VP_ID_TORQUE || b->id != VP_ID_TORQUE ||
        vp_decode_torque_fv(a, st->t_token, st->p_token, &x) != VP_OK ||
        vp_decode_torque_fv(b, st->t_token, st->p_token, &y) != VP_OK || x.counter != y.counter ||
        x.flags != y.flags) {
        return -1;
    }
    int m = 0;
    for (int i = 0; i < 2; i++) {
        const int d = abs((int)x.cnm[i] - (int)y.cnm[i]);
        m = d > m ? d : m;
    }
    return m;
}

/* the host build's answers tx[0..n) against as many of the image's */
static void compare(stats_t *st, link_t *l, const vp_can_frame_t *tx, size_t n, uint64_t t_us,
                    hal_canlog_t *out)
{
    for (size_t k = 0; k < n; k++) {
        st->host_answers++;
        if (st->pn < 256u) {
            st->pend[(st->ph + st->pn++) % 256u] = tx[k];
        }
        vp_can_frame_t g;
        if (st->lost || link_frame(l, &g) != 1) {
            st->lost = true;
            continue;
        }
        st->image_answers++;
        if (out) {
            hal_canlog_write(out, t_us, &g);
        }
        if (same(&g, &tx[k])) {
            st->same++;
            continue;
        }
        const int d = torque_lsb(st, &g, &tx[k]);
        if (d < 0) {
            st->other_diff++;
        } else {
            st->torque_max_lsb = d > st->torque_max_lsb ? d : st->torque_max_lsb;
            st->torque_near += d <= st->tol_lsb ? 1u : 0u;
        }
        if (st->first_line == 0) {
            st->first_line = st->lines;
            vp_canlog_format(st->first_host, sizeof st->first_host, t_us, "host", &tx[k]);
            vp_canlog_format(st->first_image, sizeof st->first_image, t_us, "image", &g);
        }
    }
}

/* a recorded answer of the controller against the host build's next one */
static void recorded(stats_t *st, const vp_can_frame_t *f)
{
    st->recorded++;
    /* a recording older than the ACK frame has none: the host build's are skipped */
    while (st->pn > 0 && f->id != VP_ID_ACK && st->pend[st->ph].id == VP_ID_ACK) {
        st->ph = (st->ph + 1u) % 256u;
        st->pn--;
    }
    if (st->pn == 0) {
        return;
    }
    if (same(f, &st->pend[st->ph])) {
        st->rec_same++;
    }
    st->ph = (st->ph + 1u) % 256u;
    st->pn--;
}

/* every controller input of the log: to the host build and to the image */
static int run(FILE *in, const char *logpath, fwhost_t *h, link_t *l, hal_canlog_t *out,
               stats_t *st)
{
    char line[256], ifc[32];
    while (fgets(line, sizeof line, in)) {
        st->lines++;
        if (line[0] == '\n' || line[0] == '#') {
            continue;
        }
        uint64_t t_us;
        vp_can_frame_t f;
        if (vp_canlog_parse(line, &t_us, ifc, sizeof ifc, &f) != 0) {
            fprintf(stderr, "vp-mcu-replay: %s:%" PRIu64 ": not a candump -l line: %s", logpath,
                    st->lines, line);
            return 2;
        }
        if (sent_by_fw(&f)) {
            recorded(st, &f);
            continue;
        }
        if (fwhost_autostart_due(h, &f)) {
            /* fwhost injects its START ahead of this SYNC: the image gets the same frame */
            vp_can_frame_t c;
            vp_cmd_t cmd = h->autostart_cmd;
            cmd.counter = 0;
            vp_encode_cmd_fv(&cmd, &h->fw.fv, &c); /* sealed as fwhost seals it */
            if (link_send(l, &c) != 0) {
                fprintf(stderr, "vp-mcu-replay: link write failed\n");
                return 2;
            }
            if (out) {
                hal_canlog_write(out, t_us, &c);
            }
        }
        /* a recording from before command freshness: its CMD and SDO writes re-sealed with the
         * controller's freshness value (image and host build share the default token), so
         * that both act on them as the recorded controller did */
        vp_can_frame_t g;
        if (vp_fv_reseal(&f, &h->fw.fv, &g) == 1) {
            f = g;
            st->resealed++;
        }
        st->fed++;
        if (link_send(l, &f) != 0) {
            fprintf(stderr, "vp-mcu-replay: link write failed\n");
            return 2;
        }
        if (out) {
            hal_canlog_write(out, t_us, &f);
        }
        vp_can_frame_t tx[FWHOST_TX_MAX];
        const size_t n = fwhost_on_frame(h, &f, tx, FWHOST_TX_MAX);
        st->t_token = h->fw.fv.token;
        st->p_token = h->fw.plant_token;
        compare(st, l, tx, n, t_us, out);
    }
    return ferror(in) ? 2 : 0;
}

/* slcand's setup (close, 1 Mbit/s, open), each answered with CR */
static int link_setup(link_t *l)
{
    static const char *const cmds[] = {"C\r", "S8\r", "O\r"};
    for (int i = 0; i < 3; i++) {
        vp_can_frame_t f;
        if (link_write(l, cmds[i], strlen(cmds[i])) != 0 || link_line(l, &f) != 0 ||
            l->dec.line[0] != '\0') {
            return -1;
        }
    }
    return 0;
}

static void print_result(const stats_t *st, bool identical, bool within)
{
    printf("vp-mcu-replay: %" PRIu64 " lines, %" PRIu64 " frames fed, %" PRIu64
           " host answers, %" PRIu64 " image answers, %" PRIu64 " identical; recording: %" PRIu64
           " of %" PRIu64 " identical",
           st->lines, st->fed, st->host_answers, st->image_answers, st->same, st->rec_same,
           st->recorded);
    if (identical) {
        printf(": identical\n");
        return;
    }
    const uint64_t tq = st->host_answers - st->same - st->other_diff;
    printf(": %s\n  %" PRIu64 " TORQUE answers differ by up to %d LSB (0.01 N m), %" PRIu64
           " other answers differ\n",
           within ? "within tolerance" : "DIFFERENT", tq, st->torque_max_lsb, st->other_diff);
    if (within) {
        return;
    }
    if (st->lost) {
        printf("  the image stopped answering after %" PRIu64 " answers\n", st->image_answers);
    }
    if (st->first_line) {
        printf("  first difference, line %" PRIu64 ":\n    %s    %s", st->first_line,
               st->first_host, st->first_image);
    }
}

typedef struct {
    const char *linkpath, *outpath;
    int quiet, autostart;
    long timeout_ms, tol;
    float hz, deg;
} mr_opts_t;

static int opt_autostart(void *ctx, const char *arg)
{
    char err[256];
    mr_opts_t *o = ctx;
    if (fwhost_parse_autostart(arg, &o->hz, &o->deg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-mcu-replay: %s\n", err);
        return 2;
    }
    o->autostart = 1;
    return 0;
}

/* 0 go on (the log at argv[*first]), 1 done (help), 2 bad */
static int parse_options(mr_opts_t *o, int argc, char **argv, int *first)
{
    *o = (mr_opts_t){.timeout_ms = 10000};
    const hal_cli_opt_t t[] = {
        {"link", 'L', HAL_OPT_STR, &o->linkpath, 0, 0, NULL},
        {"autostart", 0, HAL_OPT_CALL, NULL, 0, 0, opt_autostart},
        {"out", 'o', HAL_OPT_STR, &o->outpath, 0, 0, NULL},
        {"timeout-ms", 't', HAL_OPT_LONG, &o->timeout_ms, 1, 600000, NULL},
        {"torque-lsb", 0, HAL_OPT_LONG, &o->tol, 0, 100, NULL},
        {"quiet", 'q', HAL_OPT_FLAG, &o->quiet, 0, 0, NULL},
    };
    int r = hal_cli_getopt("vp-mcu-replay", t, sizeof t / sizeof t[0], HAL_CLI_OPERANDS, o, usage,
                           argc, argv, first);
    if (r == 0 && (!o->linkpath || *first + 1 != argc)) {
        fprintf(stderr, "vp-mcu-replay: --link PATH and one LOG expected (see --help)\n");
        return 2;
    }
    return r;
}

int main(int argc, char **argv)
{
    mr_opts_t o;
    int first = 0;
    char err[256];
    int r = parse_options(&o, argc, argv, &first);
    if (r != 0) {
        return r == 1 ? 0 : 2;
    }
    const char *linkpath = o.linkpath, *outpath = o.outpath;
    const int quiet = o.quiet, autostart = o.autostart;
    const long timeout_ms = o.timeout_ms, tol = o.tol;
    const float hz = o.hz, deg = o.deg;
    const char *logpath = argv[first];
    vp_fw_params_t prm;
    vp_fw_params_default(&prm);
    static fwhost_t h;
    if (fwhost_start(&h, &prm, autostart, hz, deg, err, sizeof err) != 0) {
        fprintf(stderr, "vp-mcu-replay: %s\n", err);
        return 2;
    }
    FILE *in = strcmp(logpath, "-") == 0 ? stdin : fopen(logpath, "r");
    if (!in) {
        fprintf(stderr, "vp-mcu-replay: %s: %s\n", logpath, strerror(errno));
        return 2;
    }
    static link_t l;
    if (link_open(&l, linkpath, err, sizeof err) != 0) {
        fprintf(stderr, "vp-mcu-replay: link: %s\n", err);
        return 2;
    }
    l.timeout_ms = (int)timeout_ms;
    if (link_setup(&l) != 0) {
        fprintf(stderr, "vp-mcu-replay: the image did not answer the slcan setup (C, S8, O)\n");
        return 2;
    }
    hal_canlog_t out;
    if (outpath && hal_canlog_open(&out, outpath, "slcan0", err, sizeof err) != 0) {
        fprintf(stderr, "vp-mcu-replay: %s\n", err);
        return 2;
    }
    static stats_t st;
    st.tol_lsb = (int)tol;
    int rc = run(in, logpath, &h, &l, outpath ? &out : NULL, &st);
    /* close the channel (the image prints its summary on its console) and wait for the CR */
    if (link_write(&l, "C\r", 2) == 0) {
        vp_can_frame_t g;
        l.timeout_ms = 2000;
        while (link_line(&l, &g) == 1) {
        }
    }
    if (outpath && hal_canlog_close(&out) != 0) {
        rc = 2;
    }
    if (in != stdin) {
        fclose(in);
    }
    close(l.fd);
    if (rc) {
        return rc;
    }
    const bool ok = !st.lost && st.host_answers > 0 && l.bad_lines == 0;
    const bool identical = ok && st.same == st.host_answers;
    const bool within = ok && st.other_diff == 0 && st.same + st.torque_near == st.host_answers;
    if (!quiet) {
        print_result(&st, identical, within);
    }
    return within ? 0 : 1;
}
