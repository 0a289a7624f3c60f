/* The sampled-data loop model: ZOH of 1/(J s^2 (T s + 1)) with the configured controllers.
 * Used for the stability check of every parameter set and for the complementary sensitivity
 * T(e^{j w dt}) that compensates the harmonic feedforward's adaptation (fw_afc.c). */
#include "fw_int.h"

#include <string.h>

/* ---- polynomials (coefficient i multiplies z^i) ---------------------------- */
#define PMAX VP_FW_POLY_MAX
typedef vp_fw_poly_t poly_t;

static poly_t pmul(const poly_t *a, const poly_t *b)
{
    poly_t r;
    memset(&r, 0, sizeof r);
    r.n = a->n + b->n;
    for (int i = 0; i <= a->n; i++) {
        for (int j = 0; j <= b->n; j++) {
            r.c[i + j] += a->c[i] * b->c[j];
        }
    }
    return r;
}

static poly_t padd(const poly_t *a, const poly_t *b, float sb)
{
    poly_t r;
    memset(&r, 0, sizeof r);
    r.n = a->n > b->n ? a->n : b->n;
    for (int i = 0; i <= r.n; i++) {
        r.c[i] = (i <= a->n ? a->c[i] : 0.0f) + sb * (i <= b->n ? b->c[i] : 0.0f);
    }
    return r;
}

static poly_t p1(float c0, float c1)
{
    poly_t r;
    memset(&r, 0, sizeof r);
    r.n = 1;
    r.c[0] = c0;
    r.c[1] = c1;
    return r;
}

/* plant: ZOH( 1 / (J s^2 (T s + 1)) ) = Np / Dp */
static void plant_poly(const vp_fw_params_t *p, poly_t *np, poly_t *dp)
{
    float dt = (float)p->io_period_us * 1e-6f;
    float T = p->model_lag;
    float a = (T > 0.0f) ? expf(-dt / T) : 0.0f;
    poly_t zm1 = p1(-1.0f, 1.0f), zp1 = p1(1.0f, 1.0f), zma = p1(-a, 1.0f);
    poly_t zm1_2 = pmul(&zm1, &zm1);
    *dp = pmul(&zm1_2, &zma);
    poly_t t1 = pmul(&zp1, &zma);   /* dt^2/2 (z+1)(z-a) */
    poly_t t2 = pmul(&zm1, &zma);   /* -T dt (z-1)(z-a) */
    poly_t t3 = pmul(&zm1_2, &zma); /* T^2 (z-1)^2 (z-a) */
    poly_t t4 = pmul(&zm1_2, &zm1); /* -T^2 (z-1)^3 */
    poly_t s;
    memset(&s, 0, sizeof s);
    s = padd(&s, &t1, 0.5f * dt * dt);
    s = padd(&s, &t2, -T * dt);
    s = padd(&s, &t3, T * T);
    s = padd(&s, &t4, -T * T);
    for (int i = 0; i <= s.n; i++) {
        s.c[i] /= p->model_J;
    }
    *np = s;
}

/* controller of channel ch: Nc / Dc on the position error in rad */
static void ctl_poly(const vp_fw_params_t *p, int ch, poly_t *nc, poly_t *dc)
{
    float dt = (float)p->io_period_us * 1e-6f;
    memset(nc, 0, sizeof *nc);
    memset(dc, 0, sizeof *dc);
    if (ch == VP_FW_CH3 && p->ctl_mode == VP_FW_CTL_PHASE) {
        /* ki e + kp (e - e[-1]) / dt  =  ((ki + kp/dt) z - kp/dt) / z */
        nc->n = 1;
        nc->c[1] = p->master_ki + p->master_kp / dt;
        nc->c[0] = -p->master_kp / dt;
        dc->n = 1;
        dc->c[1] = 1.0f;
        return;
    }
    /* kp + kd (1 - 1/z)/dt + ki dt / (1 - 1/z)  =  Nc / (z (z - 1)) */
    float kd = p->phase_kd / dt;
    nc->n = 2;
    nc->c[2] = p->phase_kp + kd + p->phase_ki * dt;
    nc->c[1] = -p->phase_kp - 2.0f * kd;
    nc->c[0] = kd;
    dc->n = 2;
    dc->c[2] = 1.0f;
    dc->c[1] = -1.0f;
    float a = vp_fw_lead_a(p, p->phase_lead);
    if (ch == VP_FW_CH2 && p->ctl_mode == VP_FW_CTL_PHASE && a > 0.0f) {
        /* the slave's lead (z - a) / ((1 - a) z) */
        poly_t l = p1(-a / (1.0f - a), 1.0f / (1.0f - a)), z = p1(0.0f, 1.0f);
        *nc = pmul(nc, &l);
        *dc = pmul(dc, &z);
    }
}

/* Schur-Cohn: 1 when all roots lie strictly inside the unit circle */
static int schur_stable(poly_t q)
{
    while (q.n > 0 && q.c[q.n] == 0.0f) {
        q.n--;
    }
    while (q.n > 0) {
        float an = q.c[q.n], a0 = q.c[0];
        if (!(fabsf(a0) < fabsf(an))) {
            return 0;
        }
        poly_t r;
        memset(&r, 0, sizeof r);
        r.n = q.n - 1;
        float mx = 0.0f;
        for (int i = 0; i <= r.n; i++) {
            r.c[i] = an * q.c[i + 1] - a0 * q.c[q.n - 1 - i];
            if (fabsf(r.c[i]) > mx) {
                mx = fabsf(r.c[i]);
            }
        }
        if (!(mx > 0.0f)) {
            return 0;
        }
        for (int i = 0; i <= r.n; i++) {
            r.c[i] /= mx;
        }
        q = r;
    }
    return 1;
}

int vp_fw_loop_check(const vp_fw_params_t *p)
{
    if (!(p->model_J > 0.0f) || p->io_period_us == 0u) {
        return -1;
    }
    poly_t np, dp;
    plant_poly(p, &np, &dp);
    for (int ch = 0; ch < 2; ch++) {
        poly_t nc, dc;
        ctl_poly(p, ch, &nc, &dc);
        poly_t a = pmul(&dp, &dc), b = pmul(&np, &nc);
        poly_t chr = padd(&a, &b, 1.0f);
        if (!schur_stable(chr)) {
            return -1;
        }
    }
    return 0;
}

static vp_cpx_t peval(const poly_t *q, vp_cpx_t z)
{
    vp_cpx_t r = {q->c[q->n], 0.0f};
    for (int i = q->n - 1; i >= 0; i--) {
        vp_cpx_t t = {r.re * z.re - r.im * z.im + q->c[i], r.re * z.im + r.im * z.re};
        r = t;
    }
    return r;
}

/* T = Np Nc / (Dp Dc + Np Nc) at z = e^{j w dt} */
static vp_cpx_t loop_T_at(const poly_t *np, const poly_t *dp, const poly_t *nc, const poly_t *dc,
                          float w, float dt)
{
    vp_cpx_t z = {cosf(w * dt), sinf(w * dt)};
    vp_cpx_t num = vp_cpx_mul(peval(np, z), peval(nc, z));
    vp_cpx_t den = vp_cpx_mul(peval(dp, z), peval(dc, z));
    den.re += num.re;
    den.im += num.im;
    return vp_cpx_div(num, den);
}

vp_cpx_t vp_fw_loop_T(const vp_fw_params_t *p, int ch, float w)
{
    float dt = (float)p->io_period_us * 1e-6f;
    poly_t np, dp, nc, dc;
    plant_poly(p, &np, &dp);
    ctl_poly(p, ch, &nc, &dc);
    return loop_T_at(&np, &dp, &nc, &dc, w, dt);
}

void vp_fw_loop_polys(const vp_fw_params_t *p, int ch, vp_fw_poly_t q[4])
{
    plant_poly(p, &q[0], &q[1]);
    ctl_poly(p, ch, &q[2], &q[3]);
}

vp_cpx_t vp_fw_loop_T_polys(const vp_fw_params_t *p, const vp_fw_poly_t q[4], float w)
{
    return loop_T_at(&q[0], &q[1], &q[2], &q[3], w, (float)p->io_period_us * 1e-6f);
}

void vp_fw_loop_T_harmonics(const vp_fw_params_t *p, int ch, float omega, int nh, vp_cpx_t *T)
{
    /* the polynomials once for all harmonics: each T is bit for bit vp_fw_loop_T's */
    float dt = (float)p->io_period_us * 1e-6f;
    poly_t np, dp, nc, dc;
    plant_poly(p, &np, &dp);
    ctl_poly(p, ch, &nc, &dc);
    for (int k = 0; k < nh; k++) {
        T[k] = loop_T_at(&np, &dp, &nc, &dc, (float)(k + 1) * omega, dt);
    }
}
