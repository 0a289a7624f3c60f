/* Natural frequencies of the linear mechanical part: roots of det(K + sC + s^2 M) (Durand-Kerner
 * on the degree-8 characteristic polynomial), and the largest rate the integrator sees. */
#include <complex.h>
#include <math.h>
#include <string.h>

#include "vp/params.h"

/* ---- eigenvalues of the linear mechanical part: roots of det(K + sC + s^2 M) ---- */
static double complex det4(double complex a[4][4])
{
    double complex d = 1;
    for (int c = 0; c < 4; c++) {
        int piv = c;
        for (int r = c + 1; r < 4; r++) {
            if (cabs(a[r][c]) > cabs(a[piv][c])) {
                piv = r;
            }
        }
        if (a[piv][c] == 0) {
            return 0;
        }
        if (piv != c) {
            for (int j = 0; j < 4; j++) {
                double complex t = a[c][j];
                a[c][j] = a[piv][j];
                a[piv][j] = t;
            }
            d = -d;
        }
        d *= a[c][c];
        for (int r = c + 1; r < 4; r++) {
            double complex f = a[r][c] / a[c][c];
            for (int j = c; j < 4; j++) {
                a[r][j] -= f * a[c][j];
            }
        }
    }
    return d;
}

static void mck(const vp_params_t *p, double M[4][4], double C[4][4], double K[4][4])
{
    memset(M, 0, 16 * sizeof(double));
    memset(C, 0, 16 * sizeof(double));
    memset(K, 0, 16 * sizeof(double));
    M[0][0] = M[1][1] = p->m1;
    K[0][0] = p->kx;
    K[1][1] = p->ky;
    C[0][0] = p->cx;
    C[1][1] = p->cy;
    for (int i = 0; i < 2; i++) {
        double ct = cos(p->theta[i]), st = sin(p->theta[i]);
        M[2 + i][0] = p->m2[i] * ct;
        M[2 + i][1] = p->m2[i] * st;
        M[2 + i][2 + i] = p->m2[i];
        K[0][2 + i] = -p->k[i] * ct;
        K[1][2 + i] = -p->k[i] * st;
        K[2 + i][2 + i] = p->k[i];
        C[0][2 + i] = -p->c[i] * ct;
        C[1][2 + i] = -p->c[i] * st;
        C[2 + i][2 + i] = p->c[i];
    }
}

double vp_params_max_eigen(const vp_params_t *p, double *slowest_decay)
{
    double M[4][4], C[4][4], K[4][4];
    mck(p, M, C, K);
    double lead = p->m1 * p->m1 * p->m2[0] * p->m2[1];
    double R = sqrt(fmax(fmax(p->kx, p->ky) / p->m1, fmax(p->k[0] / p->m2[0], p->k[1] / p->m2[1])));
    R += (p->cx + p->cy) / p->m1 + p->c[0] / p->m2[0] + p->c[1] / p->m2[1];
    double complex z[8];
    for (int i = 0; i < 8; i++) {
        z[i] = R * cpow(0.4 + 0.9 * (double complex)I, i);
    }
    for (int it = 0; it < 500; it++) {
        double change = 0;
        for (int i = 0; i < 8; i++) {
            double complex a[4][4];
            for (int r = 0; r < 4; r++) {
                for (int c = 0; c < 4; c++) {
                    a[r][c] = K[r][c] + z[i] * (C[r][c] + z[i] * M[r][c]);
                }
            }
            double complex num = det4(a), den = lead;
            for (int j = 0; j < 8; j++) {
                if (j != i) {
                    den *= z[i] - z[j];
                }
            }
            double complex dz = den != 0 ? num / den : 0;
            z[i] -= dz;
            change = fmax(change, cabs(dz) / (cabs(z[i]) + 1e-300));
        }
        if (change < 1e-14) {
            break;
        }
    }
    double mx = 0, slow = INFINITY;
    for (int i = 0; i < 8; i++) {
        if (!isfinite(creal(z[i])) || !isfinite(cimag(z[i]))) {
            mx = NAN; /* no bound (fmax would skip a NaN root and call the system slow) */
            break;
        }
        mx = fmax(mx, cabs(z[i]));
        slow = fmin(slow, -creal(z[i]));
    }
    if (slowest_decay) {
        *slowest_decay = slow;
    }
    return mx;
}

double vp_params_lambda_max(const vp_params_t *p, int coulomb)
{
    double lmax = vp_params_max_eigen(p, NULL);
    if (p->drive_mode != VP_DRIVE_IDEAL) {
        double lc = coulomb ? 1.5 * p->tau_coulomb / (p->w_eps * p->J) : 0.0; /* sat slope */
        double lv = p->b_visc / p->J;
        double lk = p->drive_mode == VP_DRIVE_SPEED ? p->speed_kp / p->J : 0.0;
        for (int i = 0; i < 2; i++) { /* link stiffness seen through the crank */
            double g = p->r[i] * (1 + p->r[i] / sqrt(p->l[i] * p->l[i] - p->r[i] * p->r[i]));
            lmax = fmax(lmax, sqrt(p->k[i] * g * g / p->J));
            lmax = fmax(lmax, p->c[i] * g * g / p->J);
        }
        lmax = fmax(lmax, lc + lv + lk);
    }
    return lmax;
}
