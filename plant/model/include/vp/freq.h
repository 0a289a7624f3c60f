/* Steady-state (frequency-domain) solution of Eq. (3)-(4) with the exact Eq. (1) base motion,
 * and orbit analysis shared by the time-domain tools. Pure library, no I/O, no heap. */
#ifndef VP_FREQ_H
#define VP_FREQ_H

#include "vp/model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Geometric description of an orbit. */
typedef struct {
    double X, Y;         /* fundamental amplitudes m: x1 ~ X cos(w t + psix) */
    double psix, psiy;   /* rad */
    double Delta;        /* psiy - psix wrapped to (-pi, pi] */
    double rho;          /* Y / X */
    double a, b;         /* semi-axes of the fundamental ellipse m (a >= b) */
    double psi;          /* fundamental major-axis angle rad in (-pi/2, pi/2] (Section 2.4) */
    double ptp_x, ptp_y; /* peak-to-peak x1, y1 m (harmonics included) */
    double major_angle;  /* orbit major-axis angle rad in (-pi/2, pi/2], harmonics included */
    double axis_ratio;   /* orbit minor/major width ratio, harmonics included */
} vp_freq_orbit_t;

typedef struct {
    int K; /* harmonics 1..K */
    double omega;
    double complex_re[VP_MAX_HARMONICS + 1][4]; /* Q_k = re + i im for q = [x1 y1 u2 u3] */
    double complex_im[VP_MAX_HARMONICS + 1][4];
    double S_re[VP_MAX_HARMONICS + 1][2]; /* base-motion harmonics S_k of s_i - sbar_i */
    double S_im[VP_MAX_HARMONICS + 1][2];
    double sbar[2];
    double p_link[2];        /* mean power from crank into each link W */
    double tau_load_mean[2]; /* mean reaction torque F ds/dphi N m (= -p_link / omega) */
    vp_freq_orbit_t orbit;   /* from the fundamental + reconstructed orbit */
} vp_freq_t;

/* Solve for all harmonics 1..p->harmonics at omega (p->omega if omega <= 0). 0 ok, -1 singular. */
int vp_freq_solve(const vp_params_t *p, double omega, vp_freq_t *fs);
/* Evaluate the steady state at time t (phi3 = omega t + phi0): q[4], dq[4] (may be NULL). */
void vp_freq_eval(const vp_freq_t *fs, double t, double q[4], double dq[4]);
/* Fundamental-ellipse quantities from X, Y, psix, psiy (fills X..psi of o). */
void vp_orbit_from_fundamental(double X, double Y, double psix, double psiy, vp_freq_orbit_t *o);
/* Orbit shape from samples (n points over an integer number of periods): ptp, major angle,
 * axis ratio (support-function widths, harmonics included). */
void vp_orbit_shape(const double *x, const double *y, size_t n, vp_freq_orbit_t *o);

/* Running fundamental-Fourier analyser for time-domain data; reference angle is phi3 - phi0
 * (= omega t for ideal drives). Use trapezoid weights over an integer number of periods. */
typedef struct {
    double cx_re, cx_im, cy_re, cy_im, wsum;
} vp_fourier_t;
void vp_fourier_reset(vp_fourier_t *f);
void vp_fourier_add(vp_fourier_t *f, double ref_angle, double x, double y, double weight);
void vp_fourier_result(const vp_fourier_t *f, vp_freq_orbit_t *o);

#ifdef __cplusplus
}
#endif
#endif
