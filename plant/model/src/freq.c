/* Frequency-domain steady state: for each harmonic k of the exact crank-slider motion solve
 * (K + i k w C - (k w)^2 M) Q_k = B_k S_k. Orbit analysis helpers. */
#include <complex.h>
#include <math.h>
#include <string.h>

#include "vp/freq.h"
#include "vp/vpmath.h"

#define TWO_PI (2.0 * VP_PI)
/* the imaginary unit as a double complex (I is a float complex: no promotion on the MCU) */
#define IM ((double complex)I)

static double wrap_pi(double a)
{ /* to (-pi, pi] */
    a = fmod(a, TWO_PI);
    if (a <= -VP_PI) {
        a += TWO_PI;
    }
    if (a > VP_PI) {
        a -= TWO_PI;
    }
    return a;
}

static double wrap_half(double a)
{ /* to (-pi/2, pi/2]; within 1e-6 rad of -pi/2 counts as +pi/2 (a vertical axis is +90 deg,
   * never a printed -90.0000 from rounding a hair past +90) */
    a = fmod(a, VP_PI);
    if (a <= -0.5 * VP_PI) {
        a += VP_PI;
    }
    if (a > 0.5 * VP_PI) {
        a -= VP_PI;
    }
    if (a < -0.5 * VP_PI + 1e-6) {
        a += VP_PI;
    }
    return a;
}

static int solve4(double complex A[4][4], double complex b[4])
{
    for (int c = 0; c < 4; c++) {
        int piv = c;
        for (int r = c + 1; r < 4; r++) {
            if (cabs(A[r][c]) > cabs(A[piv][c])) {
                piv = r;
            }
        }
        if (cabs(A[piv][c]) == 0) {
            return -1;
        }
        if (piv != c) {
            for (int j = 0; j < 4; j++) {
                double complex t = A[c][j];
                A[c][j] = A[piv][j];
                A[piv][j] = t;
            }
            double complex t = b[c];
            b[c] = b[piv];
            b[piv] = t;
        }
        for (int r = c + 1; r < 4; r++) {
            double complex f = A[r][c] / A[c][c];
            for (int j = c; j < 4; j++) {
                A[r][j] -= f * A[c][j];
            }
            b[r] -= f * b[c];
        }
    }
    for (int r = 3; r >= 0; r--) {
        double complex s = b[r];
        for (int j = r + 1; j < 4; j++) {
            s -= A[r][j] * b[j];
        }
        b[r] = s / A[r][r];
    }
    return 0;
}

int vp_freq_solve(const vp_params_t *p, double omega, vp_freq_t *fs)
{
    memset(fs, 0, sizeof *fs);
    if (omega <= 0) {
        omega = p->omega;
    }
    int K = p->harmonics;
    if (K < 1) {
        K = 1;
    }
    if (K > VP_MAX_HARMONICS) {
        K = VP_MAX_HARMONICS;
    }
    fs->K = K;
    fs->omega = omega;
    /* cosine coefficients of s(a) (even in a) by the trapezoid rule on N points */
    enum { N = 512 };
    double complex S[VP_MAX_HARMONICS + 1][2];
    for (int i = 0; i < 2; i++) {
        double sv[N];
        double mean = 0;
        for (int j = 0; j < N; j++) {
            sv[j] = vp_slider_s(p->r[i], p->l[i], TWO_PI * j / N);
            mean += sv[j];
        }
        fs->sbar[i] = mean / N;
        double alpha = p->phi0 + (i == VP_CH2 ? p->gamma : 0.0) - p->theta[i];
        for (int k = 1; k <= K; k++) {
            double ak = 0;
            for (int j = 0; j < N; j++) {
                ak += sv[j] * cos(TWO_PI * (double)((j * k) % N) / N);
            }
            ak *= 2.0 / N;
            S[k][i] = ak * cexp(IM * k * alpha);
            fs->S_re[k][i] = creal(S[k][i]);
            fs->S_im[k][i] = cimag(S[k][i]);
        }
    }
    double ct[2] = {cos(p->theta[0]), cos(p->theta[1])};
    double st[2] = {sin(p->theta[0]), sin(p->theta[1])};
    for (int k = 1; k <= K; k++) {
        double wk = k * omega;
        double complex A[4][4] = {{0}}, b[4] = {0};
        A[0][0] = p->kx + IM * wk * p->cx - wk * wk * p->m1;
        A[1][1] = p->ky + IM * wk * p->cy - wk * wk * p->m1;
        for (int i = 0; i < 2; i++) {
            double complex z = p->k[i] + IM * wk * p->c[i];
            A[0][2 + i] = -z * ct[i];
            A[1][2 + i] = -z * st[i];
            A[2 + i][0] = -wk * wk * p->m2[i] * ct[i];
            A[2 + i][1] = -wk * wk * p->m2[i] * st[i];
            A[2 + i][2 + i] = z - wk * wk * p->m2[i];
            b[0] -= ct[i] * z * S[k][i];
            b[1] -= st[i] * z * S[k][i];
            b[2 + i] = z * S[k][i];
        }
        if (solve4(A, b)) {
            return -1;
        }
        for (int j = 0; j < 4; j++) {
            fs->complex_re[k][j] = creal(b[j]);
            fs->complex_im[k][j] = cimag(b[j]);
        }
        for (int i = 0; i < 2; i++) {
            double complex z = p->k[i] + IM * wk * p->c[i];
            double complex Fk = z * (b[2 + i] - S[k][i]);
            double complex sdk = IM * wk * S[k][i];
            fs->p_link[i] += -0.5 * creal(Fk * conj(sdk));
        }
    }
    for (int i = 0; i < 2; i++) {
        fs->tau_load_mean[i] = -fs->p_link[i] / omega;
    }
    double complex Qx = fs->complex_re[1][0] + IM * fs->complex_im[1][0];
    double complex Qy = fs->complex_re[1][1] + IM * fs->complex_im[1][1];
    vp_orbit_from_fundamental(cabs(Qx), cabs(Qy), carg(Qx), carg(Qy), &fs->orbit);
    /* reconstructed orbit (all harmonics) for the shape measures */
    enum { NP = 1440 };
    double xs[NP], ys[NP];
    for (int j = 0; j < NP; j++) {
        double q[4];
        vp_freq_eval(fs, (TWO_PI * j / NP) / omega, q, NULL);
        xs[j] = q[0];
        ys[j] = q[1];
    }
    vp_orbit_shape(xs, ys, NP, &fs->orbit);
    return 0;
}

void vp_freq_eval(const vp_freq_t *fs, double t, double q[4], double dq[4])
{
    for (int j = 0; j < 4; j++) {
        q[j] = 0;
        if (dq) {
            dq[j] = 0;
        }
    }
    for (int k = 1; k <= fs->K; k++) {
        double wk = k * fs->omega;
        double c = cos(wk * t), s = sin(wk * t);
        for (int j = 0; j < 4; j++) {
            double re = fs->complex_re[k][j], im = fs->complex_im[k][j];
            q[j] += re * c - im * s;
            if (dq) {
                dq[j] += wk * (-re * s - im * c);
            }
        }
    }
}

void vp_orbit_from_fundamental(double X, double Y, double psix, double psiy, vp_freq_orbit_t *o)
{
    o->X = X;
    o->Y = Y;
    o->psix = psix;
    o->psiy = psiy;
    o->Delta = wrap_pi(psiy - psix);
    o->rho = X > 0 ? Y / X : (double)INFINITY;
    double cd = cos(o->Delta);
    double S = X * X + Y * Y;
    double D = sqrt((X * X - Y * Y) * (X * X - Y * Y) + 4 * X * X * Y * Y * cd * cd);
    o->a = sqrt(0.5 * (S + D));
    o->b = sqrt(fmax(0.0, 0.5 * (S - D)));
    o->psi = wrap_half(0.5 * atan2(2 * X * Y * cd, X * X - Y * Y));
}

static double width(const double *x, const double *y, size_t n, double a)
{
    double c = cos(a), s = sin(a);
    double mx = -INFINITY, mn = INFINITY;
    for (size_t i = 0; i < n; i++) {
        double v = x[i] * c + y[i] * s;
        if (v > mx) {
            mx = v;
        }
        if (v < mn) {
            mn = v;
        }
    }
    return mx - mn;
}

void vp_orbit_shape(const double *x, const double *y, size_t n, vp_freq_orbit_t *o)
{
    if (n == 0) {
        return;
    }
    double xmn = x[0], xmx = x[0], ymn = y[0], ymx = y[0];
    for (size_t i = 1; i < n; i++) {
        xmn = fmin(xmn, x[i]);
        xmx = fmax(xmx, x[i]);
        ymn = fmin(ymn, y[i]);
        ymx = fmax(ymx, y[i]);
    }
    o->ptp_x = xmx - xmn;
    o->ptp_y = ymx - ymn;
    /* direction of the largest width (support function), coarse scan then golden section */
    const int NA = 360;
    double best = -1, ba = 0;
    for (int j = 0; j < NA; j++) {
        double a = VP_PI * j / NA;
        double w = width(x, y, n, a);
        if (w > best) {
            best = w;
            ba = a;
        }
    }
    double lo = ba - VP_PI / NA, hi = ba + VP_PI / NA;
    const double gr = 0.6180339887498949;
    double a1 = hi - gr * (hi - lo), a2 = lo + gr * (hi - lo);
    double w1 = width(x, y, n, a1), w2 = width(x, y, n, a2);
    for (int it = 0; it < 40; it++) {
        if (w1 > w2) {
            hi = a2;
            a2 = a1;
            w2 = w1;
            a1 = hi - gr * (hi - lo);
            w1 = width(x, y, n, a1);
        } else {
            lo = a1;
            a1 = a2;
            w1 = w2;
            a2 = lo + gr * (hi - lo);
            w2 = width(x, y, n, a2);
        }
    }
    double am = 0.5 * (lo + hi);
    double wmax = width(x, y, n, am);
    if (best > wmax) {
        wmax = best;
        am = ba;
    }
    o->major_angle = wrap_half(am);
    o->axis_ratio = wmax > 0 ? width(x, y, n, am + 0.5 * VP_PI) / wmax : 0.0;
}

void vp_fourier_reset(vp_fourier_t *f)
{
    memset(f, 0, sizeof *f);
}

void vp_fourier_add(vp_fourier_t *f, double ref_angle, double x, double y, double weight)
{
    double c = cos(ref_angle), s = sin(ref_angle);
    /* X e^{i psi} = (2 / W) sum w x e^{-i ref} */
    f->cx_re += weight * x * c;
    f->cx_im -= weight * x * s;
    f->cy_re += weight * y * c;
    f->cy_im -= weight * y * s;
    f->wsum += weight;
}

void vp_fourier_result(const vp_fourier_t *f, vp_freq_orbit_t *o)
{
    double k = f->wsum > 0 ? 2.0 / f->wsum : 0.0;
    double xr = k * f->cx_re, xi = k * f->cx_im, yr = k * f->cy_re, yi = k * f->cy_im;
    vp_orbit_from_fundamental(hypot(xr, xi), hypot(yr, yi), atan2(xi, xr), atan2(yi, yr), o);
}
