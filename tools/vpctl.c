/*
 * vpctl: command and monitor the vibrophase controller over CAN.
 * One job per subcommand, can-utils style; talks only through frames of the
 * protocol (CMD 0x202, SDO 0x602/0x582, STATUS/ORBIT/LOOP 0x282/0x382/0x482).
 */
#define _GNU_SOURCE
#include "fwhost.h"
#include "hal/can.h"
#include "hal/cli.h"
#include "hal/clock.h"
#include "hal/socketcan.h"
#include "vp/fw.h"
#include "vp/proto.h"
#include "vp/vpmath.h"
#include "vpctl_watch.h"

#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static void usage(FILE *o)
{
    fprintf(
        o,
        "usage: vpctl [-i IFACE] [-t TIMEOUT_S] COMMAND [ARGS]\n\n"
        "commands:\n"
        "  start [HZ [GAMMA_DEG]]   spin up (default 15 Hz) and lock gamma (default: current ref)\n"
        "  stop                     controlled spin-down, drives off\n"
        "  reset                    clear faults (the only way out of FAULT)\n"
        "  gamma DEG                phase mode: set the gamma reference (slew-limited)\n"
        "  orbit ZETA_DEG           orbit mode: gamma is corrected from the measured orbit until\n"
        "                           its aspect angle atan2(Y, X) is ZETA (0 < ZETA < 90; 45:\n"
        "                           X = Y); 'gamma' returns to the phase mode\n"
        "  line ANGLE_DEG           shape mode: a line at ANGLE from x1 (90 vertical, 0\n"
        "                           horizontal); gamma from the controller's model, then\n"
        "                           corrected from the measured orbit to the best reachable\n"
        "  circle [ccw|cw|any]      shape mode: a circle (sense y1 up; default any)\n"
        "  ellipse RATIO ANGLE_DEG [ccw|cw|any]\n"
        "                           shape mode: minor/major RATIO (0 < RATIO < 1), major axis at\n"
        "                           ANGLE; 'wait orbit' waits for it, 'gamma' leaves the mode\n"
        "  freq HZ                  set the crank frequency reference\n"
        "  status [-n N] [-w]       print STATUS/ORBIT/LOOP (N reports, or watch until ^C)\n"
        "  wait STATE [TOL_DEG [GAMMA_DEG [HOLD_S]]]\n"
        "                           wait until the controller is in STATE (idle, spinup, locked,\n"
        "                           fault, ...) and, if TOL_DEG is given, |gamma error| <= TOL\n"
        "                           (or |gamma - GAMMA| <= TOL), held for HOLD_S without a\n"
        "                           break (an excursion restarts the hold); exit 0 when\n"
        "                           reached, 1 on timeout\n"
        "  wait orbit [HOLD_S]      wait until LOCKED in orbit mode with the orbit at its target\n"
        "                           (shape mode: or settled at the best reachable orbit)\n"
        "  get NAME                 read a controller parameter (SDO upload)\n"
        "  set NAME VALUE           write a controller parameter (SDO download)\n"
        "  params                   read and print every parameter\n\n"
        "options:\n"
        "  -i IFACE    CAN interface (default vcan0)\n"
        "  -t SECONDS  timeout for answers / wait (default 2; wait: 30)\n"
        "  -h          this help\n\n"
        "start, stop, reset, gamma, orbit, line, circle, ellipse and freq wait for the\n"
        "controller's acknowledgement "
        "(ACK 0x1C2): exit 0 only when it acted on the command (or had nothing to do); a\n"
        "refusal names its reason (in FAULT, out of range, ...), no answer says what is missing\n"
        "(no plant SYNC, no controller heartbeat).\n\n"
        "exit status: 0 ok, 1 no answer / refused / not reached / SDO abort, 2 usage or bad "
        "value\n");
}

hal_can_t g_can;
double g_timeout = -1.0;
static uint8_t g_counter;
static const char *g_iface = "vcan0";
static int g_open;

/* the bus is opened on first use, after the command line has been checked */
int bus(void)
{
    if (g_open) {
        return 0;
    }
    char err[256];
    hal_socketcan_opts_t so = {0};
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
    int sync, fw_alive;
} heard_t;

static void no_answer(const char *what, const heard_t *h)
{
    if (!h->sync && !h->fw_alive) {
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

/* CMD out, then its ACK (same code and counter). 0 applied or no change, 1 refused or no
 * answer (with the reason on stderr). NOT_READY (the controller has no encoder position
 * yet) is sent again until the timeout. */
static int send_cmd_frame(vp_cmd_t *m)
{
    if (bus() != 0) {
        return 1;
    }
    const double deadline = now_s() + g_timeout;
    heard_t h = {0, 0};
    for (;;) {
        vp_can_frame_t f;
        vp_encode_cmd(m, &f);
        if (hal_can_send(&g_can, &f) < 0) {
            fprintf(stderr, "vpctl: send: %s\n", g_can.err);
            return 1;
        }
        int again = 0;
        while (!again) {
            double left = deadline - now_s();
            if (left <= 0) {
                no_answer(cmd_name(m->cmd), &h);
                return 1;
            }
            int r = hal_can_recv(&g_can, &f, (int64_t)(left * 1e6));
            if (r < 0) {
                fprintf(stderr, "vpctl: receive: %s\n", g_can.err);
                return 1;
            }
            if (r == HAL_RECV_NONE) {
                continue;
            }
            if (f.id == VP_ID_SYNC) {
                h.sync = 1;
            } else if (f.id == VP_ID_HB(VP_NODE_FW) || f.id == VP_ID_STATUS) {
                h.fw_alive = 1;
            }
            vp_ack_t a;
            if (f.id != VP_ID_ACK || vp_decode_ack(&f, &a) != VP_OK || a.cmd != m->cmd ||
                a.cmd_counter != (m->counter & 0x0Fu)) {
                continue;
            }
            switch (a.result) {
            case VP_ACK_APPLIED:
            case VP_ACK_NO_CHANGE:
                printf("vpctl: %s: %s (state %s)\n", cmd_name(m->cmd), vp_ack_result_str(a.result),
                       vp_state_str(a.state));
                return 0;
            case VP_ACK_NOT_READY: /* no encoder position yet: again, a little later */
                (void)hal_clock_sleep_until_ns(hal_clock_now_ns() + 20000000u);
                m->counter = (uint8_t)((m->counter + 1u) & 0x0Fu);
                again = 1;
                break;
            case VP_ACK_REFUSED_STATE:
                fprintf(stderr, "vpctl: %s: refused in state %s%s%s%s\n", cmd_name(m->cmd),
                        vp_state_str(a.state), a.fault ? " (fault " : "",
                        a.fault ? vp_fault_str(a.fault) : "",
                        a.state == VP_ST_FAULT ? "): send 'vpctl reset' first" : "");
                return 1;
            default:
                fprintf(stderr, "vpctl: %s: refused: %s (state %s)\n", cmd_name(m->cmd),
                        vp_ack_result_str(a.result), vp_state_str(a.state));
                return 1;
            }
        }
    }
}

/* mode: VP_MODE_* with F_MODE set, or -1 to leave the controller's mode as it is */
static int send_cmd(uint8_t code, int mode, int have_hz, float hz, int have_gamma, float gamma)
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
    m.counter = g_counter;
    if (g_timeout < 0) {
        g_timeout = 2.0;
    }
    return send_cmd_frame(&m);
}

int parse_float(const char *s, float lo, float hi, float *out, const char *what)
{
    char *end;
    float v = strtof(s, &end);
    if (*end || end == s || !isfinite(v) || v < lo || v > hi) {
        fprintf(stderr, "vpctl: %s '%s' must be a number in [%g, %g]\n", what, s, (double)lo,
                (double)hi);
        return -1;
    }
    *out = v;
    return 0;
}

int parse_count(const char *s, long lo, long hi, int *out, const char *what)
{
    long v;
    if (hal_cli_parse_long(s, lo, hi, &v) != 0) {
        fprintf(stderr, "vpctl: %s '%s' must be an integer in [%ld, %ld]\n", what, s, lo, hi);
        return -1;
    }
    *out = (int)v;
    return 0;
}

static int sdo(uint8_t cs, uint16_t index, uint32_t data, uint32_t *out)
{
    vp_sdo_t q = {VP_NODE_FW, cs, index, 0, data}, a;
    vp_can_frame_t f;
    vp_encode_sdo(&q, true, &f);
    if (bus() != 0) {
        return -1;
    }
    if (hal_can_send(&g_can, &f) < 0) {
        fprintf(stderr, "vpctl: send: %s\n", g_can.err);
        return -1;
    }
    double deadline = now_s() + g_timeout;
    for (;;) {
        double left = deadline - now_s();
        if (left <= 0) {
            fprintf(stderr, "vpctl: no SDO answer from node %u within %.1f s\n", VP_NODE_FW,
                    g_timeout);
            return -1;
        }
        int r = hal_can_recv(&g_can, &f, (int64_t)(left * 1e6));
        if (r < 0) {
            fprintf(stderr, "vpctl: receive: %s\n", g_can.err);
            return -1;
        }
        if (r == 0 || f.id != VP_ID_SDO_TX(VP_NODE_FW)) {
            continue;
        }
        if (vp_decode_sdo(&f, false, &a) != VP_OK || a.index != index) {
            continue;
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
}

/* start [HZ [GAMMA_DEG]] */
static int cmd_start(int na, char **av)
{
    float hz = 15.0f, gamma = 0.0f;
    if (na > 2) {
        fprintf(stderr, "vpctl: start [HZ [GAMMA_DEG]]\n");
        return 2;
    }
    if (na >= 1 && parse_float(av[0], 0.0f, 60.0f, &hz, "frequency (Hz)") != 0) {
        return 2;
    }
    if (na == 2 && parse_float(av[1], -180.0f, 180.0f, &gamma, "gamma (deg)") != 0) {
        return 2;
    }
    return send_cmd(VP_CMD_START, na == 2 ? VP_MODE_PHASE : -1, 1, hz, na == 2, gamma);
}

static int cmd_stop(int na, char **av)
{
    (void)na;
    (void)av;
    return send_cmd(VP_CMD_STOP, -1, 0, 0, 0, 0);
}

static int cmd_reset(int na, char **av)
{
    (void)na;
    (void)av;
    return send_cmd(VP_CMD_RESET, -1, 0, 0, 0, 0);
}

/* orbit ZETA, gamma DEG, freq HZ: one value each */
static int one_value(int na, char **av, const char *cmd, float lo, float hi, const char *what,
                     float *v)
{
    if (na != 1) {
        fprintf(stderr, "vpctl: %s needs one value: %s\n", cmd, what);
        return 2;
    }
    return parse_float(av[0], lo, hi, v, what) != 0 ? 2 : 0;
}

static int cmd_orbit(int na, char **av)
{
    float zeta;
    if (one_value(na, av, "orbit", 0.01f, 89.99f, "zeta (deg)", &zeta) != 0) {
        return 2;
    }
    return send_cmd(VP_CMD_SET, VP_MODE_ORBIT, 0, 0, 1, zeta);
}

/* "ccw", "cw", "any" (or absent: any) -> 1, 2, 0; -1 otherwise */
static int parse_sense(const char *s)
{
    if (s == NULL || strcmp(s, "any") == 0) {
        return 0;
    }
    return strcmp(s, "ccw") == 0 ? 1 : strcmp(s, "cw") == 0 ? 2 : -1;
}

/* a shape target staged over SDO (shape_kind, shape_ratio, shape_angle_deg, shape_sense), then
 * made active by CMD SET Mode SHAPE; what the protocol cannot express is refused here (exit 2)
 * and, should it get there, by the controller (SDO abort, ACK REFUSED_RANGE) */
static int shape_send(int kind, float ratio, float angle, int sense)
{
    if (g_timeout < 0) {
        g_timeout = 2.0;
    }
    const float v[4] = {(float)kind, ratio, angle, (float)sense};
    for (uint16_t i = 0; i < 4u; i++) {
        if (sdo(VP_SDO_CCS_DOWNLOAD, (uint16_t)(VP_FW_OD_SHAPE_KIND + i), vp_f2u(v[i]), NULL) !=
            0) {
            return 1;
        }
    }
    return send_cmd(VP_CMD_SET, VP_MODE_SHAPE, 0, 0, 0, 0);
}

static int cmd_line(int na, char **av)
{
    float angle;
    if (na != 1) {
        fprintf(stderr, "vpctl: line needs one value: the angle from x1 (deg, 90 vertical); a "
                        "line has no sense of rotation\n");
        return 2;
    }
    if (parse_float(av[0], -90.0f, 90.0f, &angle, "line angle (deg)") != 0) {
        return 2;
    }
    return shape_send(VP_TGT_LINE, 0.5f, angle, 0);
}

static int cmd_circle(int na, char **av)
{
    int sense = na == 1 ? parse_sense(av[0]) : (na == 0 ? 0 : -1);
    if (sense < 0) {
        fprintf(stderr, "vpctl: circle [ccw|cw|any]\n");
        return 2;
    }
    return shape_send(VP_TGT_CIRCLE, 0.5f, 0.0f, sense);
}

static int cmd_ellipse(int na, char **av)
{
    float ratio, angle;
    int sense = (na == 2 || na == 3) ? parse_sense(na == 3 ? av[2] : NULL) : -1;
    if (sense < 0) {
        fprintf(stderr, "vpctl: ellipse RATIO ANGLE_DEG [ccw|cw|any]\n");
        return 2;
    }
    if (parse_float(av[0], 0.0f, 1.0f, &ratio, "ellipse axis ratio minor/major") != 0 ||
        parse_float(av[1], -90.0f, 90.0f, &angle, "ellipse major-axis angle (deg)") != 0) {
        return 2;
    }
    if (!(ratio > 0.0f && ratio < 1.0f)) {
        fprintf(stderr,
                "vpctl: ellipse axis ratio '%s': 0 is a line, 1 a circle (use line or "
                "circle)\n",
                av[0]);
        return 2;
    }
    return shape_send(VP_TGT_ELLIPSE, ratio, angle, sense);
}

static int cmd_gamma(int na, char **av)
{
    float g;
    if (one_value(na, av, "gamma", -180.0f, 180.0f, "gamma (deg)", &g) != 0) {
        return 2;
    }
    return send_cmd(VP_CMD_SET, VP_MODE_PHASE, 0, 0, 1, g);
}

static int cmd_freq(int na, char **av)
{
    float hz;
    if (one_value(na, av, "freq", 0.0f, 60.0f, "frequency (Hz)", &hz) != 0) {
        return 2;
    }
    return send_cmd(VP_CMD_SET, -1, 1, hz, 0, 0);
}

/* every parameter and diagnostic, read over SDO */
static int cmd_params(int na, char **av)
{
    (void)na;
    (void)av;
    if (g_timeout < 0) {
        g_timeout = 2.0;
    }
    for (uint16_t base = VP_FW_OD_PARAM; base <= VP_FW_OD_DIAG; base = (uint16_t)(base + 0x100u)) {
        for (uint16_t i = 0; i < 0x100u; i++) {
            uint16_t idx = (uint16_t)(base + i);
            const char *n = vp_fw_od_name(idx);
            uint32_t u;
            if (!n) {
                continue;
            }
            if (sdo(VP_SDO_CCS_UPLOAD, idx, 0, &u) != 0) {
                return 1;
            }
            printf("%-22s 0x%04X %14g  %s\n", n, (unsigned)idx, (double)vp_u2f(u),
                   base == VP_FW_OD_PARAM ? "rw" : "ro");
        }
    }
    return 0;
}

/* get NAME, set NAME VALUE */
static int get_set(int na, char **av, int setting)
{
    uint16_t idx;
    if (na != (setting ? 2 : 1)) {
        fprintf(stderr, "vpctl: %s NAME%s\n", setting ? "set" : "get", setting ? " VALUE" : "");
        return 2;
    }
    if (fwhost_param_find(av[0], &idx) != 0) {
        fprintf(stderr, "vpctl: unknown parameter '%s' (vpctl params lists them)\n", av[0]);
        return 2;
    }
    if (g_timeout < 0) {
        g_timeout = 2.0;
    }
    if (setting) {
        float a;
        if (parse_float(av[1], -1e9f, 1e9f, &a, av[0]) != 0) {
            return 2;
        }
        return sdo(VP_SDO_CCS_DOWNLOAD, idx, vp_f2u(a), NULL) == 0 ? 0 : 1;
    }
    uint32_t u;
    if (sdo(VP_SDO_CCS_UPLOAD, idx, 0, &u) != 0) {
        return 1;
    }
    printf("%g\n", (double)vp_u2f(u));
    return 0;
}

static int cmd_get(int na, char **av)
{
    return get_set(na, av, 0);
}

static int cmd_set(int na, char **av)
{
    return get_set(na, av, 1);
}

static const struct {
    const char *name;
    int (*run)(int na, char **av);
} commands[] = {{"start", cmd_start},     {"stop", cmd_stop},     {"reset", cmd_reset},
                {"orbit", cmd_orbit},     {"gamma", cmd_gamma},   {"freq", cmd_freq},
                {"line", cmd_line},       {"circle", cmd_circle}, {"ellipse", cmd_ellipse},
                {"status", vpctl_status}, {"wait", vpctl_wait},   {"get", cmd_get},
                {"set", cmd_set},         {"params", cmd_params}};

/* the options before the command; 0 go on (the command at argv[*first]), 1 done (help), 2 bad */
static int parse_options(int argc, char **argv, int *first)
{
    const hal_cli_opt_t t[] = {
        {"iface", 'i', HAL_OPT_STR, &g_iface, 0, 0, NULL},
        {"timeout", 't', HAL_OPT_POS, &g_timeout, 0, 86400.0, NULL},
    };
    int r = hal_cli_getopt("vpctl", t, sizeof t / sizeof t[0], HAL_CLI_OPERANDS | HAL_CLI_IN_ORDER,
                           NULL, usage, argc, argv, first);
    if (r == 0 && *first >= argc) {
        fprintf(stderr, "vpctl: no command given (see --help)\n");
        return 2;
    }
    return r;
}

int main(int argc, char **argv)
{
    int first = 0;
    int rc = parse_options(argc, argv, &first);
    if (rc != 0) {
        return rc == 1 ? 0 : rc;
    }
    const char *cmd = argv[first];
    g_counter = (uint8_t)((hal_clock_now_ns() / 1000000u) & 0x0Fu);
    rc = -1;
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++) {
        if (strcmp(cmd, commands[i].name) == 0) {
            rc = commands[i].run(argc - first - 1, argv + first + 1);
            break;
        }
    }
    if (rc < 0) {
        fprintf(stderr, "vpctl: unknown command '%s' (see --help)\n", cmd);
        rc = 2;
    }
    if (g_open) {
        hal_can_close(&g_can);
    }
    return rc;
}
