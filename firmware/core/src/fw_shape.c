/*
 * Shape mode (firmware/README.md, "Shape targets"): a line at an angle, an ellipse with axis
 * ratio, orientation and sense, or a circle with a sense, reached with gamma alone, or, where the
 * machine cannot reach it, the orbit nearest to it.
 *
 * The fundamental orbit is linear in branch 2's base motion, which turns with gamma: per axis
 * the displacement phasor is P(gamma) = A e^{j gamma} + B (relative to the master angle). The
 * compact model (ffm_* parameters, vp-orbit --fw from the nominal machine) gives the feedforward
 * gamma at once; every orbit estimate taken while LOCKED then refines A and B by recursive least
 * squares (regressor h = [e^{-j gamma}, 1], shared by both axes, forgetting shape_forget), so
 * the folds of the measured family, where the orbit degenerates to a line, are where the
 * measurements put them. The best gamma is the minimum over the whole circle of the shape
 * distance on the Poincare sphere; each correction is limited to orbit_step_max_deg.
 */
#include "fw_int.h"

#define SHAPE_COV_MAX 1e9f /* covariance clamp: no wind-up where the updates do not excite */

/* ---- the target on the Poincare sphere ------------------------------------------------ */

static float sense_sign(uint8_t sense)
{
    return sense == 2u ? -1.0f : 1.0f; /* either: the counter-clockwise one (and its mirror) */
}

static void target_point(vp_fw_shape_loop_t *s)
{
    float chi = 0.0f, psi = s->angle;
    if (s->kind == VP_TGT_CIRCLE) {
        chi = 0.25f * VP_PIF * sense_sign(s->sense);
        psi = 0.0f;
    } else if (s->kind == VP_TGT_ELLIPSE) {
        chi = atanf(s->ratio) * sense_sign(s->sense);
    }
    s->t[0] = cosf(2.0f * chi) * cosf(2.0f * psi);
    s->t[1] = cosf(2.0f * chi) * sinf(2.0f * psi);
    s->t[2] = sinf(2.0f * chi);
}

/* similarity of the orbit with phasors (xr + j xi, yr + j yi) to the target: the cosine of
 * their distance on the sphere (1: the target's shape); either sense: the nearer mirror */
static float similarity(const vp_fw_shape_loop_t *s, float xr, float xi, float yr, float yi)
{
    float pr = 0.5f * (xr - yi), pi = 0.5f * (xi + yr);
    float mr = 0.5f * (xr + yi), mi = 0.5f * (yr - xi);
    float a2 = pr * pr + pi * pi, b2 = mr * mr + mi * mi, s0 = a2 + b2;
    if (!(s0 > 0.0f)) {
        return -1.0f;
    }
    float s1 = 2.0f * (pr * mr - pi * mi), s2 = 2.0f * (pr * mi + pi * mr), s3 = a2 - b2;
    float d = s1 * s->t[0] + s2 * s->t[1];
    float c = d + s3 * s->t[2];
    if (s->sense == 0u && s->kind != VP_TGT_LINE) {
        c = fmaxf(c, d - s3 * s->t[2]);
    }
    return c / s0;
}

static float model_similarity(const vp_fw_shape_loop_t *s, float c, float sn)
{
    float xr = s->a_re[0] * c - s->a_im[0] * sn + s->b_re[0];
    float xi = s->a_re[0] * sn + s->a_im[0] * c + s->b_im[0];
    float yr = s->a_re[1] * c - s->a_im[1] * sn + s->b_re[1];
    float yi = s->a_re[1] * sn + s->a_im[1] * c + s->b_im[1];
    return similarity(s, xr, xi, yr, yi);
}

/* the model's best gamma (deg): a 1 deg scan of the whole circle, then golden section */
static float model_best_deg(const vp_fw_shape_loop_t *s)
{
    const float step = VP_RAD_PER_DEGF;
    const float cs = cosf(step), ss = sinf(step);
    float c = -1.0f, sn = 0.0f; /* gamma = -180 + k deg by rotation */
    float best = -2.0f;
    int kb = 0;
    for (int k = 1; k <= 360; k++) {
        float c2 = c * cs - sn * ss;
        sn = sn * cs + c * ss;
        c = c2;
        float v = model_similarity(s, c, sn);
        if (v > best) {
            best = v;
            kb = k;
        }
    }
    float lo = (float)(kb - 181) * step, hi = (float)(kb - 179) * step;
    const float gr = 0.618034f;
    float g1 = hi - gr * (hi - lo), g2 = lo + gr * (hi - lo);
    float v1 = model_similarity(s, cosf(g1), sinf(g1));
    float v2 = model_similarity(s, cosf(g2), sinf(g2));
    for (int it = 0; it < 24; it++) {
        if (v1 > v2) {
            hi = g2;
            g2 = g1;
            v2 = v1;
            g1 = hi - gr * (hi - lo);
            v1 = model_similarity(s, cosf(g1), sinf(g1));
        } else {
            lo = g1;
            g1 = g2;
            v1 = v2;
            g2 = lo + gr * (hi - lo);
            v2 = model_similarity(s, cosf(g2), sinf(g2));
        }
    }
    return vp_wrap180f(0.5f * (lo + hi) / VP_RAD_PER_DEGF);
}

/* ---- the model ---------------------------------------------------------------------------- */

static void model_prior(vp_fw_t *fw)
{
    vp_fw_shape_loop_t *s = &fw->shape;
    const vp_fw_params_t *p = &fw->p;
    s->a_re[0] = p->ffm_ax_re;
    s->a_im[0] = p->ffm_ax_im;
    s->a_re[1] = p->ffm_ay_re;
    s->a_im[1] = p->ffm_ay_im;
    s->b_re[0] = p->ffm_bx_re;
    s->b_im[0] = p->ffm_bx_im;
    s->b_re[1] = p->ffm_by_re;
    s->b_im[1] = p->ffm_by_im;
    s->p00 = s->p11 = p->shape_prior;
    s->p01_re = s->p01_im = 0.0f;
    s->omega = 0.0f;
    s->model_ok = true;
}

/* one RLS step with the measured phasors at gamma g (rad): h = [e^{-j g}, 1], y = h^H theta */
static void model_update(vp_fw_shape_loop_t *s, float g, const float y_re[2], const float y_im[2],
                         float lambda)
{
    float c = cosf(g), sn = sinf(g);
    /* P h, h = (c - j sn, 1) */
    float u0r = s->p00 * c + s->p01_re, u0i = -s->p00 * sn + s->p01_im;
    float u1r = s->p01_re * c - s->p01_im * sn + s->p11, u1i = -(s->p01_re * sn + s->p01_im * c);
    /* h^H P h = p00 + p11 + 2 Re(p01 e^{j g}) */
    float den = lambda + s->p00 + s->p11 + 2.0f * (s->p01_re * c - s->p01_im * sn);
    float k0r = u0r / den, k0i = u0i / den, k1r = u1r / den, k1i = u1i / den;
    for (int ax = 0; ax < 2; ax++) {
        float er = y_re[ax] - (s->a_re[ax] * c - s->a_im[ax] * sn + s->b_re[ax]);
        float ei = y_im[ax] - (s->a_re[ax] * sn + s->a_im[ax] * c + s->b_im[ax]);
        s->a_re[ax] += k0r * er - k0i * ei;
        s->a_im[ax] += k0r * ei + k0i * er;
        s->b_re[ax] += k1r * er - k1i * ei;
        s->b_im[ax] += k1r * ei + k1i * er;
    }
    /* P = (P - k h^H P) / lambda, h^H P = (P h)^H = conj(u) */
    float p00 = (s->p00 - (k0r * u0r + k0i * u0i)) / lambda;
    float p11 = (s->p11 - (k1r * u1r + k1i * u1i)) / lambda;
    float q_re = (s->p01_re - (k0r * u1r + k0i * u1i)) / lambda;
    float q_im = (s->p01_im - (k0i * u1r - k0r * u1i)) / lambda;
    float tr = p00 + p11;
    float sc = tr > SHAPE_COV_MAX ? SHAPE_COV_MAX / tr : 1.0f;
    s->p00 = fmaxf(p00, 0.0f) * sc;
    s->p11 = fmaxf(p11, 0.0f) * sc;
    s->p01_re = q_re * sc;
    s->p01_im = q_im * sc;
}

/* ---- target and loop ----------------------------------------------------------------------- */

int vp_fw_set_shape_target(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t k = p->shape_kind;
    bool ok = k == VP_TGT_LINE || k == VP_TGT_ELLIPSE || k == VP_TGT_CIRCLE;
    ok = ok && !(k == VP_TGT_LINE && p->shape_sense != 0u); /* a line has no sense */
    ok = ok && !(k == VP_TGT_ELLIPSE && !(p->shape_ratio > 0.0f && p->shape_ratio < 1.0f));
    if (!ok) {
        return -1;
    }
    vp_fw_shape_loop_t *s = &fw->shape;
    s->kind = (uint8_t)k;
    s->sense = (uint8_t)p->shape_sense;
    s->ratio = p->shape_ratio;
    s->angle = p->shape_angle_deg * VP_RAD_PER_DEGF;
    target_point(s);
    if (!s->model_ok) {
        model_prior(fw);
    }
    fw->mode = VP_MODE_SHAPE;
    fw->orbit_phase = VP_FW_ORB_WAIT;
    fw->orbit_reached = false;
    fw->orbit_sat = false;
    s->cost_deg = 0.0f;
    s->probe = 0u;
    s->gamma_best_deg = model_best_deg(s);
    if (isfinite(s->gamma_best_deg)) {
        vp_fw_set_gamma_target(fw, s->gamma_best_deg); /* feedforward: no rate limit of its own */
    }
    return 0;
}

/* the measured orbit within the tolerances of "reached" (lines minor/major <= 0.02 at the angle
 * within 1 deg, circle >= 0.98, ellipse ratio within 2 % and orientation within 1 deg, sense) */
static bool shape_within(const vp_fw_shape_loop_t *s, const vp_fw_shape_t *m)
{
    float da = fabsf(vp_wrap180f(2.0f * (m->orient_deg - s->angle / VP_RAD_PER_DEGF))) * 0.5f;
    bool sense = s->sense == 0u || m->sense == s->sense;
    switch (s->kind) {
    case VP_TGT_LINE:
        return m->ratio <= 0.02f && da <= 1.0f;
    case VP_TGT_CIRCLE:
        return m->ratio >= 0.98f && sense;
    default:
        return fabsf(m->ratio / s->ratio - 1.0f) <= 0.02f && da <= 1.0f && sense;
    }
}

/* the model's covariance opened again (probing: the points about to be taken decide) */
static void model_open(vp_fw_shape_loop_t *s, float prior)
{
    s->p00 = s->p11 = prior;
    s->p01_re = s->p01_im = 0.0f;
}

/* gamma to g (deg), then settle and measure again */
static void shape_goto(vp_fw_t *fw, float g)
{
    vp_fw_set_gamma_target(fw, vp_wrap180f(g));
    fw->orbit_phase = VP_FW_ORB_WAIT;
}

/* A completed, usable estimate in the shape mode: into the model, then the next gamma.
 * The model is global (P = A e^{j gamma} + B holds for the linear model over the whole circle)
 * but the machine's family is not exactly of that form (drive ripple, the crank-slider), so once
 * the model's step is within shape_probe_deg and the orbit is still short of the target, gamma
 * is probed at +- shape_probe_deg around the present one with the covariance opened: the three
 * points make a local model whose best is the machine's. Settled when the model's step is
 * within shape_deadband_deg: at the target (F_Reached) or at the best of it (F_Best). */
void vp_fw_shape_correct(vp_fw_t *fw)
{
    vp_fw_shape_loop_t *s = &fw->shape;
    const vp_fw_shape_t *m = &fw->orbit.shape;
    const vp_fw_params_t *p = &fw->p;
    float w = fw->omega[VP_FW_CH3];
    if (s->omega > 0.0f && fabsf(w - s->omega) > 0.02f * s->omega) {
        model_prior(fw); /* measured at another speed: the family is another one */
        s->probe = 0u;
    }
    float y_re[2] = {m->dx_re, m->dy_re}, y_im[2] = {m->dx_im, m->dy_im};
    float g = p->gamma_ref_deg;
    model_update(s, g * VP_RAD_PER_DEGF, y_re, y_im, p->shape_forget);
    s->omega = w;
    s->updates++;
    fw->orbit_updates++;
    float sim = similarity(s, m->dx_re, m->dx_im, m->dy_re, m->dy_im);
    s->cost_deg =
        2.0f * asinf(fminf(1.0f, sqrtf(fmaxf(0.0f, 0.5f * (1.0f - sim))))) / VP_RAD_PER_DEGF;
    bool within = shape_within(s, m);
    if (s->probe == 1u) { /* the other side */
        s->probe = 2u;
        shape_goto(fw, s->center_deg - p->shape_probe_deg);
        return;
    }
    float best = model_best_deg(s);
    if (!isfinite(best)) {
        return;
    }
    s->gamma_best_deg = best;
    float dg = vp_wrap180f(best - g);
    if (s->probe == 2u) { /* probed: to the local model's best */
        s->probe = 0u;
        shape_goto(fw, g + vp_fw_clampf(dg, -p->orbit_step_max_deg, p->orbit_step_max_deg));
        return;
    }
    fw->orbit_reached = within;
    if (fabsf(dg) <= p->shape_deadband_deg) { /* settled: at the target or the best of it */
        fw->orbit_sat = !within;
        return;
    }
    fw->orbit_sat = false;
    if (!within && p->shape_probe_deg > 0.0f && fabsf(dg) <= p->shape_probe_deg) {
        s->probe = 1u; /* short of the target near the model's best: a local model */
        s->center_deg = g;
        model_open(s, p->shape_prior);
        model_update(s, g * VP_RAD_PER_DEGF, y_re, y_im, 1.0f);
        shape_goto(fw, g + p->shape_probe_deg);
        return;
    }
    shape_goto(fw, g + vp_fw_clampf(dg, -p->orbit_step_max_deg, p->orbit_step_max_deg));
}

/* a parameter write that changes the compact model: the on-line model starts from it again */
void vp_fw_shape_model_reset(vp_fw_t *fw)
{
    fw->shape.model_ok = false;
    if (fw->mode == VP_MODE_SHAPE) {
        model_prior(fw);
    }
}
