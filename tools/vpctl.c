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
        "  freq HZ                  set the crank frequency reference\n"
        "  status [-n N] [-w]       print STATUS/ORBIT/LOOP (N reports, or watch until ^C)\n"
        "  wait STATE [TOL_DEG [GAMMA_DEG [HOLD_S]]]\n"
        "                           wait until the controller is in STATE (idle, spinup, locked,\n"
        "                           fault, ...) and, if TOL_DEG is given, |gamma error| <= TOL\n"
        "                           (or |gamma - GAMMA| <= TOL), held for HOLD_S without a\n"
        "                           break (an excursion restarts the hold); exit 0 when\n"
        "                           reached, 1 on timeout\n"
        "  wait orbit [HOLD_S]      wait until LOCKED in orbit mode with the orbit at its target\n"
        "  get NAME                 read a controller parameter (SDO upload)\n"
        "  set NAME VALUE           write a controller parameter (SDO download)\n"
        "  params                   read and print every parameter\n\n"
        "options:\n"
        "  -i IFACE    CAN interface (default vcan0)\n"
        "  -t SECONDS  timeout for answers / wait (default 2; wait: 30)\n"
        "  -h          this help\n\n"
        "start, stop, reset, gamma, orbit and freq wait for the controller's acknowledgement\n"
        "(ACK 0x1C2): exit 0 only when it acted on the command (or had nothing to do); a\n"
        "refusal names its reason (in FAULT, out of range, ...), no answer says what is missing\n"
        "(no plant SYNC, no controller heartbeat).\n\n"
        "exit status: 0 ok, 1 no answer / refused / not reached / SDO abort, 2 usage or bad "
        "value\n");
}

static hal_can_t g_can;
static double g_timeout = -1.0;
static uint8_t g_counter;
static const char *g_iface = "vcan0";
static int g_open;

/* the bus is opened on first use, after the command line has been checked */
static int bus(void)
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

static double now_s(void)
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

static int parse_float(const char *s, float lo, float hi, float *out, const char *what)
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

static int parse_count(const char *s, long lo, long hi, int *out, const char *what)
{
    long v;
    if (hal_cli_parse_long(s, lo, hi, &v) != 0) {
        fprintf(stderr, "vpctl: %s '%s' must be an integer in [%ld, %ld]\n", what, s, lo, hi);
        return -1;
    }
    *out = (int)v;
    return 0;
}

typedef struct {
    vp_status_t st;
    vp_orbit_t orb;
    vp_loop_t lp;
    int have_st, have_orb, have_lp;
} mon_t;

/* receive one frame and update the monitor; returns 1 when a STATUS arrived */
static int monitor_once(mon_t *m, double deadline)
{
    vp_can_frame_t f;
    if (bus() != 0) {
        return -2;
    }
    double left = deadline - now_s();
    if (left <= 0) {
        return -1;
    }
    int r = hal_can_recv(&g_can, &f, (int64_t)(left * 1e6));
    if (r < 0) {
        fprintf(stderr, "vpctl: receive: %s\n", g_can.err);
        return -2;
    }
    if (r == 0) {
        return -1;
    }
    if (f.id == VP_ID_STATUS && vp_decode_status(&f, &m->st) == VP_OK) {
        m->have_st = 1;
        return 1;
    }
    if (f.id == VP_ID_ORBIT && vp_decode_orbit(&f, &m->orb) == VP_OK) {
        m->have_orb = 1;
    }
    if (f.id == VP_ID_LOOP && vp_decode_loop(&f, &m->lp) == VP_OK) {
        m->have_lp = 1;
    }
    return 0;
}

static void print_status(const mon_t *m)
{
    printf("state=%s fault=%s drives=%s gamma=%.2f deg omega=%.2f rad/s (%.3f Hz)",
           vp_state_str(m->st.state), vp_fault_str(m->st.fault),
           (m->st.flags & VP_STATUS_F_ENABLED) ? "on" : "off", m->st.gamma_cdeg * 0.01,
           m->st.omega_crads * 0.01, m->st.omega_crads * 0.01 / (2.0 * M_PI));
    if (m->have_lp) {
        printf(" gamma_ref=%.2f deg gamma_err=%.3f deg faults=0x%04X", m->lp.gamma_ref_cdeg * 0.01,
               m->lp.gamma_err_mdeg * 0.001, (unsigned)m->lp.faults);
    }
    if (m->have_orb) {
        printf(" X=%.3f mm Y=%.3f mm", m->orb.x_um * 1e-3, m->orb.y_um * 1e-3);
        /* the phase between X and Y means nothing for a line along an axis (one amplitude in
         * the noise): n/a below 1 % of the other, as vp-sim's summary does */
        unsigned lo = m->orb.x_um < m->orb.y_um ? m->orb.x_um : m->orb.y_um;
        unsigned hi = m->orb.x_um < m->orb.y_um ? m->orb.y_um : m->orb.x_um;
        if ((m->orb.flags & VP_ORBIT_F_NODELTA) || 100u * lo < hi) {
            printf(" delta=n/a");
        } else {
            printf(" delta=%.2f deg", m->orb.delta_cdeg * 0.01);
        }
        printf(" zeta=%.2f deg%s", atan2((double)m->orb.y_um, (double)m->orb.x_um) * 180.0 / M_PI,
               (m->orb.flags & VP_ORBIT_F_VALID) ? "" : " (orbit not valid)");
    }
    if (m->have_lp && (m->lp.flags & VP_LOOP_F_ORBIT)) {
        printf(" mode=orbit%s%s", (m->lp.flags & VP_LOOP_F_ORBIT_OK) ? " orbit=reached" : "",
               (m->lp.flags & VP_LOOP_F_ORBIT_SAT) ? " orbit=trim-limit" : "");
    }
    printf("\n");
    fflush(stdout);
}

static int parse_state(const char *s)
{
    for (int i = 0; i <= VP_ST_FAULT; i++) {
        if (strcasecmp(s, vp_state_str((uint8_t)i)) == 0) {
            return i;
        }
    }
    return -1;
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

int main(int argc, char **argv)
{
    int c;
    static const struct option lo[] = {{"iface", required_argument, 0, 'i'},
                                       {"timeout", required_argument, 0, 't'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    opterr = 0; /* hal_cli_bad_option words the message */
    while ((c = getopt_long(argc, argv, "+i:t:h", lo, NULL)) != -1) {
        switch (c) {
        case 'i':
            g_iface = optarg;
            break;
        case 't':
            if (hal_cli_parse_positive(optarg, 86400.0, &g_timeout) != 0) {
                fprintf(stderr, "vpctl: -t '%s': positive seconds expected\n", optarg);
                return 2;
            }
            break;
        case 'h':
            usage(stdout);
            return 0;
        default:
            return hal_cli_bad_option("vpctl", "+i:t:h", argc, argv);
        }
    }
    if (optind >= argc) {
        fprintf(stderr, "vpctl: no command given (see --help)\n");
        return 2;
    }
    const char *cmd = argv[optind];
    int na = argc - optind - 1;
    char **av = argv + optind + 1;
    g_counter = (uint8_t)((hal_clock_now_ns() / 1000000u) & 0x0Fu);
    int rc = 0;
    float a = 0, b = 0;

    if (strcmp(cmd, "start") == 0) {
        float hz = 15.0f;
        int hg = 0;
        if (na >= 1 && parse_float(av[0], 0.0f, 60.0f, &hz, "frequency (Hz)") != 0) {
            return 2;
        }
        if (na >= 2) {
            if (parse_float(av[1], -180.0f, 180.0f, &b, "gamma (deg)") != 0) {
                return 2;
            }
            hg = 1;
        }
        rc = send_cmd(VP_CMD_START, hg ? VP_MODE_PHASE : -1, 1, hz, hg, b);
    } else if (strcmp(cmd, "stop") == 0) {
        rc = send_cmd(VP_CMD_STOP, -1, 0, 0, 0, 0);
    } else if (strcmp(cmd, "reset") == 0) {
        rc = send_cmd(VP_CMD_RESET, -1, 0, 0, 0, 0);
    } else if (strcmp(cmd, "orbit") == 0) {
        if (na != 1) {
            fprintf(stderr, "vpctl: orbit needs one value: the aspect angle zeta (deg)\n");
            return 2;
        }
        if (parse_float(av[0], 0.01f, 89.99f, &a, "zeta (deg)") != 0) {
            return 2;
        }
        rc = send_cmd(VP_CMD_SET, VP_MODE_ORBIT, 0, 0, 1, a);
    } else if (strcmp(cmd, "gamma") == 0 || strcmp(cmd, "freq") == 0) {
        if (na != 1) {
            fprintf(stderr, "vpctl: %s needs one value\n", cmd);
            return 2;
        }
        if (cmd[0] == 'g') {
            if (parse_float(av[0], -180.0f, 180.0f, &a, "gamma (deg)") != 0) {
                return 2;
            }
            rc = send_cmd(VP_CMD_SET, VP_MODE_PHASE, 0, 0, 1, a);
        } else {
            if (parse_float(av[0], 0.0f, 60.0f, &a, "frequency (Hz)") != 0) {
                return 2;
            }
            rc = send_cmd(VP_CMD_SET, -1, 1, a, 0, 0);
        }
    } else if (strcmp(cmd, "status") == 0) {
        int count = 1, watch = 0;
        for (int i = 0; i < na; i++) {
            if (strcmp(av[i], "-w") == 0) {
                watch = 1;
            } else if (strcmp(av[i], "-n") == 0 && i + 1 < na) {
                if (parse_count(av[++i], 1, 1000000, &count, "status -n") != 0) {
                    return 2;
                }
            } else {
                fprintf(stderr, "vpctl: status: unknown argument '%s'\n", av[i]);
                return 2;
            }
        }
        if (g_timeout < 0) {
            g_timeout = 2.0;
        }
        mon_t m;
        memset(&m, 0, sizeof m);
        int got = 0;
        double deadline = now_s() + g_timeout;
        while (watch || got < count) {
            int r = monitor_once(&m, watch ? now_s() + g_timeout : deadline);
            if (r == 1) {
                print_status(&m);
                got++;
                deadline = now_s() + g_timeout;
            } else if (r < 0) {
                if (r == -1) {
                    fprintf(stderr, "vpctl: no STATUS from the controller within %.1f s\n",
                            g_timeout);
                }
                rc = 1;
                break;
            }
        }
    } else if (strcmp(cmd, "wait") == 0) {
        if (na < 1 || na > 4) {
            fprintf(stderr, "vpctl: wait STATE [TOL_DEG [GAMMA_DEG [HOLD_S]]]\n");
            return 2;
        }
        const int orbit = strcasecmp(av[0], "orbit") == 0;
        int want = orbit ? VP_ST_LOCKED : parse_state(av[0]);
        if (want < 0) {
            fprintf(stderr,
                    "vpctl: unknown state '%s' (boot idle spinup locked stopping fault orbit)\n",
                    av[0]);
            return 2;
        }
        float tol = -1.0f, gtarget = 0.0f, hold = 0.0f;
        int have_g = 0;
        if (orbit) {
            if (na > 2) {
                fprintf(stderr, "vpctl: wait orbit [HOLD_S]\n");
                return 2;
            }
            if (na == 2 && parse_float(av[1], 0.0f, 3600.0f, &hold, "hold time (s)") != 0) {
                return 2;
            }
        } else if (na >= 2 && parse_float(av[1], 0.0f, 180.0f, &tol, "tolerance (deg)") != 0) {
            return 2;
        }
        if (!orbit && na >= 3) {
            if (parse_float(av[2], -180.0f, 180.0f, &gtarget, "gamma (deg)") != 0) {
                return 2;
            }
            have_g = 1;
        }
        if (!orbit && na >= 4 && parse_float(av[3], 0.0f, 3600.0f, &hold, "hold time (s)") != 0) {
            return 2;
        }
        if (g_timeout < 0) {
            g_timeout = 30.0;
        }
        mon_t m;
        memset(&m, 0, sizeof m);
        double deadline = now_s() + g_timeout, hold_end = 0.0;
        int reached = 0, excursions = 0;
        rc = 1;
        for (;;) {
            int r = monitor_once(&m, reached ? hold_end : deadline);
            if (r < 0) {
                if (reached && r == -1) {
                    rc = 0; /* held for the whole hold time */
                }
                break;
            }
            if (r != 1) {
                continue;
            }
            int in = m.st.state == want;
            if (in && orbit) {
                in = m.have_lp && (m.lp.flags & VP_LOOP_F_ORBIT) &&
                     (m.lp.flags & VP_LOOP_F_ORBIT_OK);
            }
            if (in && tol >= 0) {
                double e = have_g ? fmod(m.st.gamma_cdeg * 0.01 - gtarget + 540.0, 360.0) - 180.0
                                  : (m.have_lp ? m.lp.gamma_err_mdeg * 0.001 : 1e9);
                in = fabs(e) <= tol;
            }
            if (!reached && in) {
                print_status(&m);
                reached = 1;
                if (hold <= 0.0f) {
                    rc = 0;
                    break;
                }
                hold_end = now_s() + hold;
            } else if (reached && !in) {
                /* left the band before the hold time was over (an overshoot, a ripple
                 * peak): the hold starts again when it is back, until the deadline */
                reached = 0;
                excursions++;
            }
        }
        if (rc && excursions > 0) {
            fprintf(stderr,
                    "vpctl: '%s' reached %d times but never held %.1f s within %.1f s; last: ",
                    av[0], excursions, (double)hold, g_timeout);
            print_status(&m);
        } else if (rc && !reached) {
            fprintf(stderr, "vpctl: '%s' not reached within %.1f s; last: ", av[0], g_timeout);
            if (m.have_st) {
                print_status(&m);
            } else {
                fprintf(stderr, "no STATUS received\n");
            }
        }
    } else if (strcmp(cmd, "get") == 0 || strcmp(cmd, "set") == 0 || strcmp(cmd, "params") == 0) {
        if (g_timeout < 0) {
            g_timeout = 2.0;
        }
        if (strcmp(cmd, "params") == 0) {
            for (uint16_t base = VP_FW_OD_PARAM; base <= VP_FW_OD_DIAG && rc == 0;
                 base = (uint16_t)(base + 0x100u)) {
                for (uint16_t i = 0; i < 0x100u; i++) {
                    uint16_t idx = (uint16_t)(base + i);
                    const char *n = vp_fw_od_name(idx);
                    uint32_t u;
                    if (!n) {
                        continue;
                    }
                    if (sdo(VP_SDO_CCS_UPLOAD, idx, 0, &u) != 0) {
                        rc = 1;
                        break;
                    }
                    printf("%-22s 0x%04X %14g  %s\n", n, (unsigned)idx, (double)vp_u2f(u),
                           base == VP_FW_OD_PARAM ? "rw" : "ro");
                }
            }
        } else {
            int setting = cmd[0] == 's';
            uint16_t idx;
            if (na != (setting ? 2 : 1)) {
                fprintf(stderr, "vpctl: %s NAME%s\n", cmd, setting ? " VALUE" : "");
                return 2;
            }
            if (fwhost_param_find(av[0], &idx) != 0) {
                fprintf(stderr, "vpctl: unknown parameter '%s' (vpctl params lists them)\n", av[0]);
                return 2;
            }
            if (setting) {
                if (parse_float(av[1], -1e9f, 1e9f, &a, av[0]) != 0) {
                    return 2;
                }
                rc = sdo(VP_SDO_CCS_DOWNLOAD, idx, vp_f2u(a), NULL) == 0 ? 0 : 1;
            } else {
                uint32_t u;
                int r = sdo(VP_SDO_CCS_UPLOAD, idx, 0, &u);
                if (r == 0) {
                    printf("%g\n", (double)vp_u2f(u));
                }
                rc = r == 0 ? 0 : 1;
            }
        }
    } else {
        fprintf(stderr, "vpctl: unknown command '%s' (see --help)\n", cmd);
        rc = 2;
    }
    if (g_open) {
        hal_can_close(&g_can);
    }
    return rc;
}
