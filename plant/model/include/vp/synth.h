/* Trajectory synthesis from the steady-state model (paper Section 2.4, Fig. 2): for a target
 * shape (a line at an angle, an ellipse with axis ratio, orientation and sense, a circle with a
 * sense, or the aspect angle zeta) the crank phase offset gamma that realises it best, the
 * predicted orbit, a verdict, and the geometry change (guide angles, strokes) that would reach
 * a target gamma alone cannot. Pure library (libm), no I/O, no heap.
 *
 * The fundamental of the body motion is linear in branch 2's base-motion phasor, which turns
 * with gamma: x1 + j y1 phasors P(gamma) = A e^{j gamma} + B (per axis, relative to the master
 * crank angle phi3). vp_syn_linearise gets A and B from two frequency-domain solutions; the
 * family over gamma is then exact and cheap. The firmware carries the same two phasor pairs as
 * its compact model (firmware/README.md, "Shape targets").
 *
 * Shape distance: an orbit's shape (scale and timing aside) is a point on the Poincare sphere,
 * s = (2 Re(P+ P-), 2 Im(P+ P-), |P+|^2 - |P-|^2) / (|P+|^2 + |P-|^2), with x1 + j y1 =
 * P+ e^{j phi} + P- e^{-j phi}: lines on the equator at longitude 2 theta, the counter-clockwise
 * circle at the north pole. The cost of an orbit for a target is the great-circle angle between
 * them (rad, 0..pi); it is smooth through circles and lines, where the orientation or the sense
 * is undefined. */
#ifndef VP_SYNTH_H
#define VP_SYNTH_H

#include "vp/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* target kinds (the numbers of the protocol's vp_target_t) */
typedef enum {
    VP_SYN_ZETA = 1,    /* aspect angle zeta = atan2(Y, X): angle */
    VP_SYN_LINE = 2,    /* a line at angle (rad from x1, (-pi/2, pi/2]) */
    VP_SYN_ELLIPSE = 3, /* ratio (0, 1), orientation angle, sense */
    VP_SYN_CIRCLE = 4   /* sense */
} vp_syn_kind_t;

typedef struct {
    int kind;     /* vp_syn_kind_t */
    double angle; /* rad: line angle, ellipse major-axis angle, or zeta */
    double ratio; /* ellipse minor / major */
    int sense;    /* +1 counter-clockwise, -1 clockwise (y1 up), 0 either */
} vp_syn_target_t;

/* P(gamma) = A e^{j gamma} + B, fundamental displacement phasors of x1, y1 in m */
typedef struct {
    double ax_re, ax_im, ay_re, ay_im;
    double bx_re, bx_im, by_re, by_im;
    double omega; /* rad/s it holds for */
} vp_syn_lin_t;

typedef struct {
    double gamma; /* rad */
    double X, Y, Delta, zeta;
    double major, minor, ratio, orient; /* m, m, -, rad (-pi/2, pi/2] */
    int sense;                          /* +1 ccw, -1 cw, 0 a line (ratio < 1e-9) */
    double s[3];                        /* Poincare-sphere point (unit) */
} vp_syn_orbit_t;

typedef enum {
    VP_SYN_REACHABLE = 0, /* within the tolerances */
    VP_SYN_BEST = 1,      /* short of it, within the best-effort bounds */
    VP_SYN_UNREACHABLE = 2
} vp_syn_verdict_t;

/* tolerances of "reached" and bounds of "best effort" */
typedef struct {
    double line_ratio;   /* a line: minor / major <= this (0.02) */
    double circle_ratio; /* a circle: ratio >= this (0.98) */
    double ratio_rel;    /* an ellipse: |ratio / target - 1| <= this (0.02) */
    double angle;        /* orientation within this, rad (1 deg) */
    double zeta;         /* zeta within this, rad (0.5 deg) */
    double best_ratio;   /* best effort: axis-ratio distance <= this (0.1) */
    double best_angle;   /* and angle distance <= this, rad (5 deg) */
} vp_syn_tol_t;

typedef struct {
    vp_syn_orbit_t orbit; /* the best orbit */
    double cost;          /* its sphere distance (zeta: |zeta error|), rad */
    double d_ratio;       /* axis ratio minus the target's (line 0, circle 1) */
    double d_angle;       /* orientation (or zeta) minus the target's, rad; 0 where undefined */
    int sense_ok;         /* the sense is the target's (or the target has none) */
    int verdict;          /* vp_syn_verdict_t */
} vp_syn_result_t;

void vp_syn_tol_default(vp_syn_tol_t *t);
/* 0 ok, -1 singular model, -2 bad target (kind, ratio outside (0, 1), sense of a line) */
int vp_syn_target_check(const vp_syn_target_t *t);
/* A, B at omega (p->omega if <= 0) from two frequency solutions; 0 ok, -1 singular */
int vp_syn_linearise(const vp_params_t *p, double omega, vp_syn_lin_t *m);
/* the orbit at gamma */
void vp_syn_orbit_at(const vp_syn_lin_t *m, double gamma, vp_syn_orbit_t *o);
/* the target's sphere point (sense 0: the counter-clockwise one) */
void vp_syn_target_point(const vp_syn_target_t *t, double s[3]);
/* cost of an orbit for a target, rad */
double vp_syn_cost(const vp_syn_orbit_t *o, const vp_syn_target_t *t);
/* the best gamma over the whole circle (0.5 deg scan, then golden section) and the verdict */
void vp_syn_best(const vp_syn_lin_t *m, const vp_syn_target_t *t, const vp_syn_tol_t *tol,
                 vp_syn_result_t *r);
/* distances and verdict of one orbit */
void vp_syn_judge(const vp_syn_orbit_t *o, const vp_syn_target_t *t, const vp_syn_tol_t *tol,
                  vp_syn_result_t *r);

/* a geometry change (paper Table 1: guides rotate the orbit, strokes balance the branches) */
typedef struct {
    double rot;    /* both guides turned by this, rad */
    double stroke; /* r2 / r3 multiplied by this (r2 * sqrt, r3 / sqrt) */
    double theta2, theta3, r2, r3;
    vp_syn_result_t r; /* the best orbit with it */
    int found;
} vp_syn_geom_t;
/* the smallest change of guide rotation (+-90 deg, 1 deg) and stroke ratio (1/4..4) with which
 * the target becomes reachable; found = 0 when none in that range. 0 ok, -1 model error */
int vp_syn_geometry(const vp_params_t *p, const vp_syn_target_t *t, const vp_syn_tol_t *tol,
                    vp_syn_geom_t *g);

#ifdef __cplusplus
}
#endif
#endif
