/*
 * vpctl: command and monitor the vibrophase controller over CAN.
 * One job per subcommand, can-utils style; talks only through frames of the
 * protocol (CMD 0x202, SDO 0x602/0x582, STATUS/ORBIT/LOOP 0x282/0x382/0x482). Commands and
 * parameter writes are sealed with the controller's freshness value, learned from its FRESH
 * 0x2C2 and ACK frames (vpctl_bus.c; protocol/README.md, "Freshness").
 */
#define _GNU_SOURCE
#include "vpctl.h"
#include "fwhost.h"
#include "hal/can.h"
#include "hal/cli.h"
#include "hal/clock.h"
#include "hal/socketcan.h"
#include "vp/fw.h"
#include "vp/proto.h"
#include "vp/vpmath.h"
#include "vpctl_watch.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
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
        "  -t SECONDS  timeout for answers / wait (default 2; wait: 30); for an answer on a\n"
        "              lockstep bus also of bus time (its SYNCs: a loaded machine slows\n"
        "              the bus, not the answer), at most 10 times it of wall time\n"
        "  -h          this help\n\n"
        "start, stop, reset, gamma, orbit, line, circle, ellipse and freq wait for the\n"
        "controller's acknowledgement "
        "(ACK 0x1C2): exit 0 only when it acted on the command (or had nothing to do); a\n"
        "refusal names its reason (in FAULT, out of range, ...), no answer says what is missing\n"
        "(no plant SYNC, no controller heartbeat).\n\n"
        "exit status: 0 ok, 1 no answer / refused / not reached / SDO abort, 2 usage or bad "
        "value\n");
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

/* an object's SDO data as text, by its type (vp_fw_obj_find): integers exact, REAL32 %g */
static void value_text(uint16_t idx, uint32_t u, char *buf, size_t len)
{
    const vp_fw_obj_info_t *o = vp_fw_obj_find(idx);
    const uint16_t type = o ? o->type : VP_FW_TYPE_REAL32;
    if (type == VP_FW_TYPE_UNSIGNED32) {
        snprintf(buf, len, "%lu", (unsigned long)u);
    } else if (type == VP_FW_TYPE_INTEGER32) {
        int32_t i;
        memcpy(&i, &u, sizeof i);
        snprintf(buf, len, "%ld", (long)i);
    } else {
        snprintf(buf, len, "%g", (double)vp_u2f(u));
    }
}

/* VALUE for object idx as its SDO data: an integer for the integer types; 0 ok, 2 bad */
static int value_parse(uint16_t idx, const char *s, const char *name, uint32_t *u)
{
    const vp_fw_obj_info_t *o = vp_fw_obj_find(idx);
    const uint16_t type = o ? o->type : VP_FW_TYPE_REAL32;
    if (type == VP_FW_TYPE_REAL32) {
        float a;
        if (parse_float(s, -1e9f, 1e9f, &a, name) != 0) {
            return 2;
        }
        *u = vp_f2u(a);
        return 0;
    }
    char *end;
    errno = 0;
    const long long v = strtoll(s, &end, 10);
    const long long lo = type == VP_FW_TYPE_INTEGER32 ? INT32_MIN : 0;
    const long long hi = type == VP_FW_TYPE_INTEGER32 ? INT32_MAX : (long long)UINT32_MAX;
    if (errno || end == s || *end || v < lo || v > hi) {
        fprintf(stderr, "vpctl: %s: '%s' is not an integer in [%lld, %lld]\n", name, s, lo, hi);
        return 2;
    }
    if (type == VP_FW_TYPE_INTEGER32) {
        const int32_t i = (int32_t)v;
        memcpy(u, &i, sizeof *u);
    } else {
        *u = (uint32_t)v;
    }
    return 0;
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
    /* shape_kind and shape_sense are UNSIGNED32 objects, ratio and angle REAL32 */
    const uint32_t v[4] = {(uint32_t)kind, vp_f2u(ratio), vp_f2u(angle), (uint32_t)sense};
    for (uint16_t i = 0; i < 4u; i++) {
        if (sdo(VP_SDO_CCS_DOWNLOAD, (uint16_t)(VP_FW_OD_SHAPE_KIND + i), v[i], NULL) != 0) {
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
            char v[32];
            value_text(idx, u, v, sizeof v);
            printf("%-22s 0x%04X %14s  %s\n", n, (unsigned)idx, v,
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
        uint32_t u;
        if (value_parse(idx, av[1], av[0], &u) != 0) {
            return 2;
        }
        return sdo(VP_SDO_CCS_DOWNLOAD, idx, u, NULL) == 0 ? 0 : 1;
    }
    uint32_t u;
    if (sdo(VP_SDO_CCS_UPLOAD, idx, 0, &u) != 0) {
        return 1;
    }
    char v[32];
    value_text(idx, u, v, sizeof v);
    printf("%s\n", v);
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
