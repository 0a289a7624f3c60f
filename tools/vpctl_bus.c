/* vpctl's talk with the controller: see vpctl.h */
#define _GNU_SOURCE
#include "vpctl.h"

#include "fwhost.h"
#include "hal/clock.h"
#include "hal/socketcan.h"
#include "vp/proto.h"
#include "vp/vpmath.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

hal_can_t g_can;
double g_timeout = -1.0;
const char *g_iface = "vcan0";
int g_open;

/* the bus is opened on first use, after the command line has been checked */
int bus(void)
{
    if (g_open) {
        return 0;
    }
    char err[256];
    /* the whole 1 kHz bus comes in; a vpctl the machine leaves unscheduled for a while must
     * still find its ACK queued: 8 MiB, as vp-mon (the default holds about 0.1 s of the bus) */
    hal_socketcan_opts_t so = {.rcvbuf_bytes = 8 << 20};
    if (hal_socketcan_open(&g_can, g_iface, &so, err, sizeof err) != 0) {
        fprintf(stderr, "vpctl: %s\n", err);
        return -1;
    }
    g_open = 1;
    return 0;
}

double now_s(void)
{
    return (double)hal_clock_now_ns() * 1e-9;
}

static const char *cmd_name(uint8_t code)
{
    static const char *const names[] = {"nop", "start", "stop", "reset", "set"};
    return code <= VP_CMD_SET ? names[code] : "?";
}

/* what was heard while waiting for an answer, to say why none came */
typedef struct {
    int sync, fw_alive, fresh, not_ready;
    int lockstep;   /* the newest intact SYNC has the lockstep flag */
    uint64_t ticks; /* intact lockstep SYNCs heard: bus time, in io periods */
    double t0;      /* wall time the command began */
} heard_t;

/* In lockstep the plant waits for the controller and a loaded machine slows the whole bus, not
 * the controller's answer: a command's time (-t, default 2 s) is then bus time as well, up to
 * this many times it in wall time */
#define VPCTL_LOCKSTEP_WALL_FACTOR 10.0

static heard_t heard_begin(void)
{
    heard_t h;
    memset(&h, 0, sizeof h);
    h.t0 = now_s();
    return h;
}

static void no_answer(const char *what, const heard_t *h)
{
    if (h->not_ready) {
        fprintf(stderr,
                "vpctl: %s: not booted: the controller answered NOT_READY until the timeout "
                "(%.1f s; state BOOT, no valid encoder position yet: is the plant sending ENCF or "
                "ENC?)\n",
                what, g_timeout);
    } else if (!h->sync && !h->fw_alive) {
        fprintf(stderr,
                "vpctl: %s: no answer within %.1f s: no SYNC from the plant and nothing from the "
                "controller on %s (the controller steps on the plant's SYNC: is the plant "
                "running?)\n",
                what, g_timeout, g_iface);
    } else if (!h->sync) {
        fprintf(stderr,
                "vpctl: %s: no answer within %.1f s: the plant is not running (no SYNC on %s); "
                "the controller steps on the plant's SYNC\n",
                what, g_timeout, g_iface);
    } else if (!h->fw_alive) {
        fprintf(stderr,
                "vpctl: %s: no answer within %.1f s: no controller on %s (SYNC seen, no "
                "heartbeat 0x%03X)\n",
                what, g_timeout, g_iface, VP_ID_HB(VP_NODE_FW));
    } else {
        fprintf(stderr,
                "vpctl: %s: the controller is running but did not acknowledge within %.1f s "
                "(ACK 0x%03X lost, or a firmware without ACK)\n",
                what, g_timeout, VP_ID_ACK);
    }
}

/* the controller's freshness value (FRESH 0x2C2, ACK), learned from the bus: commands and
 * parameter writes are sealed with it (vp/proto.h, "freshness") */
static vp_fv_t g_fv;
static int g_have_fv;

/* a received frame: what it tells about the bus, and the controller's freshness value */
static void hear(heard_t *h, const vp_can_frame_t *f)
{
    vp_fresh_t fr;
    vp_sync_t sy;
    if (f->id == VP_ID_SYNC) {
        h->sync = 1;
        if (vp_decode_sync(f, &sy) == VP_OK) {
            h->lockstep = (sy.flags & VP_SYNC_F_LOCKSTEP) != 0;
            h->ticks += h->lockstep ? 1u : 0u;
        }
    } else if (f->id == VP_ID_HB(VP_NODE_FW) || f->id == VP_ID_STATUS) {
        h->fw_alive = 1;
    } else if (f->id == VP_ID_FRESH(VP_NODE_FW) && vp_decode_fresh(f, &fr) == VP_OK) {
        h->fw_alive = 1;
        h->fresh = 1;
        g_fv.token = fr.token;
        g_fv.counter = fr.value;
        g_have_fv = 1;
    }
}

/* one frame before the deadline: 1 received, 0 deadline passed, -1 error (message printed) */
static int recv_until(vp_can_frame_t *f, double deadline)
{
    for (;;) {
        double left = deadline - now_s();
        if (left <= 0) {
            return 0;
        }
        int r = hal_can_recv(&g_can, f, (int64_t)(left * 1e6));
        if (r < 0) {
            fprintf(stderr, "vpctl: receive: %s\n", g_can.err);
            return -1;
        }
        if (r != HAL_RECV_NONE) {
            return 1;
        }
    }
}

/* one frame within the command's time, heard: 1 received, 0 time up, -1 error (printed). The
 * time is g_timeout of wall time; on a lockstep bus also g_timeout of bus time (its SYNCs), at
 * most VPCTL_LOCKSTEP_WALL_FACTOR x g_timeout of wall time */
static int recv_heard(vp_can_frame_t *f, heard_t *h)
{
    for (;;) {
        double deadline = h->t0 + g_timeout;
        if (h->lockstep && now_s() >= deadline) {
            const double bus_s = (double)h->ticks * VP_PERIOD_IO_US * 1e-6;
            if (bus_s >= g_timeout || now_s() >= h->t0 + VPCTL_LOCKSTEP_WALL_FACTOR * g_timeout) {
                return 0;
            }
            deadline = now_s() + 0.1;
        }
        const int r = recv_until(f, deadline);
        if (r == 1) {
            hear(h, f);
        }
        if (r != 0 || !h->lockstep) {
            return r;
        }
    }
}

/* the freshness value, from the controller's next FRESH (every 100 ms) unless known. 0 ok */
static int learn_fv(const char *what, heard_t *h)
{
    vp_can_frame_t f;
    int r = 1;
    while (!g_have_fv && (r = recv_heard(&f, h)) == 1) {
        /* hear() takes the value from FRESH */
    }
    if (g_have_fv) {
        return 0;
    }
    if (r == 0) {
        if (h->fw_alive && !h->fresh) {
            fprintf(stderr,
                    "vpctl: %s: the controller announced no freshness value (FRESH 0x%03X) "
                    "within %.1f s: a controller of the protocol before it?\n",
                    what, VP_ID_FRESH(VP_NODE_FW), g_timeout);
        } else {
            no_answer(what, h);
        }
    }
    return -1;
}

/* our CMD sealed with `used` will not be taken: the controller's counter or token moved on
 * (another tool's command, a restart) */
static int fv_moved(const vp_fv_t *used)
{
    return g_fv.token != used->token ||
           (g_fv.counter != used->counter && g_fv.counter != (uint16_t)(used->counter + 1u));
}

/* the answer to our CMD: 0 done, 1 refused (message printed), 2 send again */
static int ack_result(vp_cmd_t *m, const vp_ack_t *a)
{
    switch (a->result) {
    case VP_ACK_APPLIED:
    case VP_ACK_NO_CHANGE:
        printf("vpctl: %s: %s (state %s)\n", cmd_name(m->cmd), vp_ack_result_str(a->result),
               vp_state_str(a->state));
        return 0;
    case VP_ACK_NOT_READY: /* no encoder position yet: again, a little later */
        (void)hal_clock_sleep_until_ns(hal_clock_now_ns() + 20000000u);
        return 2;
    case VP_ACK_NOT_FRESH: /* sealed with an old value: learn it again */
        g_have_fv = 0;
        return 2;
    case VP_ACK_REFUSED_STATE:
        fprintf(stderr, "vpctl: %s: refused in state %s%s%s%s\n", cmd_name(m->cmd),
                vp_state_str(a->state), a->fault ? " (fault " : "",
                a->fault ? vp_fault_str(a->fault) : "",
                a->state == VP_ST_FAULT ? "): send 'vpctl reset' first" : "");
        return 1;
    default:
        fprintf(stderr, "vpctl: %s: refused: %s (state %s)\n", cmd_name(m->cmd),
                vp_ack_result_str(a->result), vp_state_str(a->state));
        return 1;
    }
}

/* CMD out, sealed with the freshness value, then its ACK (same code and counter). 0 applied or
 * no change, 1 refused or no answer (with the reason on stderr). NOT_READY (the controller has
 * no encoder position yet) is sent again until the timeout; so is a CMD whose freshness value
 * another tool used first (FRESH shows the counter moved). */
static int send_cmd_frame(vp_cmd_t *m)
{
    if (bus() != 0) {
        return 1;
    }
    heard_t h = heard_begin();
    for (int sends = 0; sends < 100; sends++) {
        if (learn_fv(cmd_name(m->cmd), &h) != 0) {
            return 1;
        }
        const vp_fv_t used = g_fv;
        vp_can_frame_t f;
        vp_encode_cmd_fv(m, &used, &f);
        if (hal_can_send(&g_can, &f) < 0) {
            fprintf(stderr, "vpctl: send: %s\n", g_can.err);
            return 1;
        }
        int again = 0, r;
        while (!again && (r = recv_heard(&f, &h)) == 1) {
            vp_ack_t a;
            if (f.id == VP_ID_FRESH(VP_NODE_FW) && fv_moved(&used)) {
                again = 1;
                continue;
            }
            if (f.id != VP_ID_ACK || vp_decode_ack(&f, &a) != VP_OK || a.cmd != m->cmd ||
                a.cmd_counter != (used.counter & 0x0Fu)) {
                continue;
            }
            if (a.result != VP_ACK_NOT_FRESH) {
                g_fv.counter = vp_fv_counter_next(used.counter, a.fv_next);
            }
            h.not_ready = a.result == VP_ACK_NOT_READY;
            const int res = ack_result(m, &a);
            if (res != 2) {
                return res;
            }
            again = 1;
        }
        if (!again) {
            if (r == 0) {
                no_answer(cmd_name(m->cmd), &h);
            }
            return 1;
        }
    }
    fprintf(stderr, "vpctl: %s: not taken after 100 sends\n", cmd_name(m->cmd));
    return 1;
}

/* mode: VP_MODE_* with F_MODE set, or -1 to leave the controller's mode as it is */
int send_cmd(uint8_t code, int mode, int have_hz, float hz, int have_gamma, float gamma)
{
    vp_cmd_t m;
    memset(&m, 0, sizeof m);
    m.cmd = code;
    if (mode >= 0) {
        m.mode = (uint8_t)mode;
        m.flags |= VP_CMD_F_MODE;
    }
    if (have_hz) {
        m.omega_crads = vp_sat_i16(2.0f * (float)M_PI * hz * 100.0f);
        m.flags |= VP_CMD_F_OMEGA;
    }
    if (have_gamma) {
        m.gamma_cdeg = vp_sat_i16(gamma * 100.0f);
        m.flags |= VP_CMD_F_GAMMA;
    }
    if (g_timeout < 0) {
        g_timeout = 2.0;
    }
    return send_cmd_frame(&m);
}

/* one SDO request and its answer; a download (write) is sealed with the freshness value. 0 ok,
 * -1 no answer or error, -2 abort (printed), -3 abort "not fresh" (not printed) */
static int sdo_once(uint8_t cs, uint16_t index, uint32_t data, uint32_t *out, heard_t *h)
{
    const int download = (cs & 0xE0u) == 0x20u;
    vp_sdo_t q = {VP_NODE_FW, cs, index, 0, data}, a;
    vp_can_frame_t f;
    if (download && learn_fv("set", h) != 0) {
        return -1;
    }
    const vp_fv_t used = g_fv;
    if (download) {
        vp_encode_sdo_fv(&q, &used, &f);
    } else {
        vp_encode_sdo(&q, true, &f);
    }
    if (hal_can_send(&g_can, &f) < 0) {
        fprintf(stderr, "vpctl: send: %s\n", g_can.err);
        return -1;
    }
    int r;
    while ((r = recv_heard(&f, h)) == 1) {
        if (f.id != VP_ID_SDO_TX(VP_NODE_FW) || vp_decode_sdo(&f, false, &a) != VP_OK ||
            a.index != index) {
            continue;
        }
        if (a.cs == VP_SDO_ABORT && a.data == VP_SDO_ABORT_AUTH && download) {
            g_have_fv = 0; /* sealed with an old value: learn it again */
            return -3;
        }
        if (download) {
            g_fv.counter = (uint16_t)(used.counter + 1u); /* a sealed write uses its counter */
        }
        if (a.cs == VP_SDO_ABORT) {
            fprintf(stderr, "vpctl: SDO abort 0x%08X (%s)\n", (unsigned)a.data,
                    fwhost_sdo_abort_str(a.data));
            return -2;
        }
        if (out) {
            *out = a.data;
        }
        return 0;
    }
    if (r == 0) {
        fprintf(stderr, "vpctl: no SDO answer from node %u within %.1f s\n", VP_NODE_FW, g_timeout);
    }
    return -1;
}

int sdo(uint8_t cs, uint16_t index, uint32_t data, uint32_t *out)
{
    if (bus() != 0) {
        return -1;
    }
    heard_t h = heard_begin();
    int rc = -3;
    for (int tries = 0; tries < 3 && rc == -3; tries++) {
        rc = sdo_once(cs, index, data, out, &h);
    }
    if (rc == -3) {
        fprintf(stderr, "vpctl: SDO write refused as not fresh three times (abort 0x%08X)\n",
                (unsigned)VP_SDO_ABORT_AUTH);
        return -2;
    }
    return rc;
}
