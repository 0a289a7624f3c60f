/*
 * vpctl status and vpctl wait: the controller's state, gamma and orbit from its STATUS, LOOP
 * and ORBIT frames (vp/proto.h); only listening, never sending.
 */
#define _GNU_SOURCE
#include "vpctl_watch.h"

#include "vp/proto.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

typedef struct {
    vp_status_t st;
    vp_orbit_t orb;
    vp_loop_t lp;
    vp_shape_t sh;
    vp_shapeq_t sq;
    int have_st, have_orb, have_lp, have_sh, have_sq;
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
    if (f.id == VP_ID_SHAPE && vp_decode_shape(&f, &m->sh) == VP_OK) {
        m->have_sh = 1;
    }
    if (f.id == VP_ID_SHAPEQ && vp_decode_shapeq(&f, &m->sq) == VP_OK) {
        m->have_sq = 1;
    }
    return 0;
}

/* the orbit as an ellipse (SHAPE, SHAPEQ), each figure only where it is defined */
static void print_shape(const mon_t *m)
{
    static const char *const sense[] = {"none", "ccw", "cw"};
    if (m->have_sh && (m->sh.flags & VP_SHAPE_F_VALID)) {
        printf(" major=%.3f mm minor=%.3f mm", m->sh.major_um * 1e-3, m->sh.minor_um * 1e-3);
        if (m->sh.flags & VP_SHAPE_F_ORIENT) {
            printf(" orient=%.2f deg", m->sh.orient_cdeg * 0.01);
        } else {
            printf(" orient=n/a");
        }
    }
    if (m->have_sq && (m->sq.flags & VP_SHAPEQ_F_RATIO)) {
        printf(" ratio=%.4f sense=%s h2=%.4f", m->sq.ratio_e4 * 1e-4,
               sense[m->sq.sense <= VP_SENSE_CW ? m->sq.sense : 0], m->sq.h2_e4 * 1e-4);
    }
}

/* the shape mode: SHAPEQ names a shape target */
static int shape_mode(const mon_t *m)
{
    return m->have_sq && m->sq.target >= VP_TGT_LINE;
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
    print_shape(m);
    if (m->have_lp && (m->lp.flags & VP_LOOP_F_ORBIT) && shape_mode(m)) {
        static const char *const tgt[] = {"none", "zeta", "line", "ellipse", "circle"};
        printf(" mode=shape target=%s%s%s", tgt[m->sq.target <= VP_TGT_LAST ? m->sq.target : 0],
               (m->lp.flags & VP_LOOP_F_ORBIT_OK) ? " orbit=reached" : "",
               (m->lp.flags & VP_LOOP_F_ORBIT_SAT) ? " orbit=best-effort" : "");
    } else if (m->have_lp && (m->lp.flags & VP_LOOP_F_ORBIT)) {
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

/* vpctl status [-n N] [-w] */
int vpctl_status(int na, char **av)
{
    int count = 1, watch = 0, got = 0;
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
    double deadline = now_s() + g_timeout;
    while (watch || got < count) {
        int r = monitor_once(&m, watch ? now_s() + g_timeout : deadline);
        if (r == 1) {
            print_status(&m);
            got++;
            deadline = now_s() + g_timeout;
        } else if (r < 0) {
            if (r == -1) {
                fprintf(stderr, "vpctl: no STATUS from the controller within %.1f s\n", g_timeout);
            }
            return 1;
        }
    }
    return 0;
}

/* what vpctl wait waits for */
typedef struct {
    const char *name;
    int want, orbit, have_g;
    float tol, gtarget, hold;
} wait_goal_t;

/* wait STATE [TOL_DEG [GAMMA_DEG [HOLD_S]]] | wait orbit [HOLD_S]; 0 ok, 2 bad */
static int wait_args(int na, char **av, wait_goal_t *g)
{
    if (na < 1 || na > 4) {
        fprintf(stderr, "vpctl: wait STATE [TOL_DEG [GAMMA_DEG [HOLD_S]]]\n");
        return 2;
    }
    *g = (wait_goal_t){.name = av[0], .tol = -1.0f};
    g->orbit = strcasecmp(av[0], "orbit") == 0;
    g->want = g->orbit ? VP_ST_LOCKED : parse_state(av[0]);
    if (g->want < 0) {
        fprintf(stderr,
                "vpctl: unknown state '%s' (boot idle spinup locked stopping fault orbit)\n",
                av[0]);
        return 2;
    }
    if (g->orbit) {
        if (na > 2) {
            fprintf(stderr, "vpctl: wait orbit [HOLD_S]\n");
            return 2;
        }
        return na == 2 && parse_float(av[1], 0.0f, 3600.0f, &g->hold, "hold time (s)") != 0 ? 2 : 0;
    }
    if (na >= 2 && parse_float(av[1], 0.0f, 180.0f, &g->tol, "tolerance (deg)") != 0) {
        return 2;
    }
    if (na >= 3) {
        if (parse_float(av[2], -180.0f, 180.0f, &g->gtarget, "gamma (deg)") != 0) {
            return 2;
        }
        g->have_g = 1;
    }
    if (na >= 4 && parse_float(av[3], 0.0f, 3600.0f, &g->hold, "hold time (s)") != 0) {
        return 2;
    }
    return 0;
}

/* the last STATUS (and LOOP) meet the goal */
static int wait_met(const wait_goal_t *g, const mon_t *m)
{
    int in = m->st.state == g->want;
    if (in && g->orbit) {
        /* the shape mode: settled at the best reachable orbit counts too */
        in = m->have_lp && (m->lp.flags & VP_LOOP_F_ORBIT) &&
             ((m->lp.flags & VP_LOOP_F_ORBIT_OK) ||
              (shape_mode(m) && (m->lp.flags & VP_LOOP_F_ORBIT_SAT)));
    }
    if (in && g->tol >= 0) {
        double e = g->have_g ? fmod(m->st.gamma_cdeg * 0.01 - g->gtarget + 540.0, 360.0) - 180.0
                             : (m->have_lp ? m->lp.gamma_err_mdeg * 0.001 : 1e9);
        in = fabs(e) <= g->tol;
    }
    return in;
}

int vpctl_wait(int na, char **av)
{
    wait_goal_t g;
    if (wait_args(na, av, &g) != 0) {
        return 2;
    }
    if (g_timeout < 0) {
        g_timeout = 30.0;
    }
    mon_t m;
    memset(&m, 0, sizeof m);
    double deadline = now_s() + g_timeout, hold_end = 0.0;
    int reached = 0, excursions = 0;
    for (;;) {
        int r = monitor_once(&m, reached ? hold_end : deadline);
        if (r < 0) {
            if (reached && r == -1) {
                return 0; /* held for the whole hold time */
            }
            break;
        }
        if (r != 1) {
            continue;
        }
        int in = wait_met(&g, &m);
        if (!reached && in) {
            print_status(&m);
            reached = 1;
            if (g.hold <= 0.0f) {
                return 0;
            }
            hold_end = now_s() + g.hold;
        } else if (reached && !in) {
            /* left the band before the hold time was over (an overshoot, a ripple peak): the
             * hold starts again when it is back, until the deadline */
            reached = 0;
            excursions++;
        }
    }
    if (excursions > 0) {
        fprintf(stderr,
                "vpctl: '%s' reached %d times but never held %.1f s within %.1f s; last: ", g.name,
                excursions, (double)g.hold, g_timeout);
        print_status(&m);
    } else if (!reached) {
        fprintf(stderr, "vpctl: '%s' not reached within %.1f s; last: ", g.name, g_timeout);
        if (m.have_st) {
            print_status(&m);
        } else {
            fprintf(stderr, "no STATUS received\n");
        }
    }
    return 1;
}
