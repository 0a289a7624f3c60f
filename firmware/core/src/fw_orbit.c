/*
 * Orbit estimate and orbit loop (firmware/README.md, "Orbit estimate", "Orbit mode").
 *
 * Estimate: a lock-in of the accelerometer at the master crank angle over orbit_revs whole
 * revolutions: X = |A_x|/w^2, Y = |A_y|/w^2, Delta = arg A_y - arg A_x.
 * Loop (orbit mode, while LOCKED): step -> settle -> measure -> correct gamma until the aspect
 * angle zeta = atan2(Y, X) of the fundamental orbit reaches its target. The shape mode uses the
 * same step -> settle -> measure cycle with its own correction (fw_shape.c).
 */
#include "fw_int.h"

/* ---- mode --------------------------------------------------------------------------------- */

int vp_fw_set_orbit_target(vp_fw_t *fw, float zeta_deg)
{
    if (!(zeta_deg > 0.0f && zeta_deg < 90.0f)) {
        return -1;
    }
    /* trim origin: where gamma is when the target is set (the hard bound is the absolute
     * range orbit_gamma_min/max_deg, which no sequence of targets can widen) */
    fw->orbit_gamma0 = fw->p.gamma_ref_deg;
    fw->mode = VP_MODE_ORBIT;
    fw->zeta_ref_deg = zeta_deg;
    fw->orbit_phase = VP_FW_ORB_WAIT;
    fw->orbit_reached = false;
    fw->orbit_sat = false;
    return 0;
}

void vp_fw_set_phase_mode(vp_fw_t *fw)
{
    fw->mode = VP_MODE_PHASE;
    fw->orbit_phase = VP_FW_ORB_WAIT;
    fw->orbit_reached = false;
    fw->orbit_sat = false;
}

float vp_fw_orbit_trim_deg(const vp_fw_t *fw)
{
    return fw->mode == VP_MODE_ORBIT ? vp_wrap180f(fw->p.gamma_ref_deg - fw->orbit_gamma0) : 0.0f;
}

uint8_t vp_fw_target_kind(const vp_fw_t *fw)
{
    if (fw->mode == VP_MODE_SHAPE) {
        return fw->shape.kind;
    }
    return fw->mode == VP_MODE_ORBIT ? (uint8_t)VP_TGT_ZETA : (uint8_t)VP_TGT_NONE;
}

uint8_t vp_fw_shape_loop_flags(const vp_fw_t *fw)
{
    if (fw->mode != VP_MODE_SHAPE) {
        return 0u;
    }
    return (uint8_t)((fw->orbit_reached ? VP_SHAPEQ_F_REACHED : 0u) |
                     (fw->orbit_sat ? VP_SHAPEQ_F_BEST : 0u));
}

/* ---- estimate: lock-in at the master crank angle over whole revolutions -------------------- */

static void orbit_clear_block(vp_fw_orbit_t *o)
{
    o->sx_re = o->sx_im = o->sy_re = o->sy_im = 0.0f;
    o->s2x_re = o->s2x_im = o->s2y_re = o->s2y_im = 0.0f;
    o->omega_sum = o->wsum = 0.0f;
    o->n = o->omega_n = 0u;
    o->sat = false;
}

/* the first sample of a block: the Hann window is zero there */
static void orbit_first(vp_fw_orbit_t *o, int64_t pos, int64_t rev)
{
    o->rev_start = rev;
    o->pos0 = o->prev_pos = pos;
    o->px_re = o->px_im = o->py_re = o->py_im = o->pw = 0.0f;
    o->p2x_re = o->p2x_im = o->p2y_re = o->p2y_im = 0.0f;
}

static float wrap_half_pi(float a)
{
    if (a > 0.5f * VP_PIF) {
        a -= VP_PIF;
    }
    if (a <= -0.5f * VP_PIF) {
        a += VP_PIF;
    }
    return a;
}

/* The block's fundamental as an ellipse. Displacement phasors D = -A / w^2 (um) of x1 and y1
 * at the master angle; x1 + j y1 = P+ e^{j phi} + P- e^{-j phi} with P+ = (Dx + j Dy) / 2,
 * P- = (conj Dx + j conj Dy) / 2: semi-axes |P+| +- |P-|, major axis at (arg P+ + arg P-) / 2,
 * counter-clockwise (y1 up) when |P+| > |P-| and the master turns forward. The 2w content is
 * the 2w displacement (its acceleration / (2w)^2) against the fundamental's. */
static void orbit_shape(vp_fw_orbit_t *o, float k, float w)
{
    vp_fw_shape_t *sh = &o->shape;
    float g = -k / (w * w) * 1e6f;
    sh->dx_re = g * o->sx_re;
    sh->dx_im = g * o->sx_im;
    sh->dy_re = g * o->sy_re;
    sh->dy_im = g * o->sy_im;
    float pr = 0.5f * (sh->dx_re - sh->dy_im), pi = 0.5f * (sh->dx_im + sh->dy_re);
    float mr = 0.5f * (sh->dx_re + sh->dy_im), mi = 0.5f * (sh->dy_re - sh->dx_im);
    float mp = sqrtf(pr * pr + pi * pi), mm = sqrtf(mr * mr + mi * mi);
    sh->major_um = mp + mm;
    sh->minor_um = fabsf(mp - mm);
    sh->ratio = sh->major_um > 0.0f ? sh->minor_um / sh->major_um : 0.0f;
    sh->orient_deg = wrap_half_pi(0.5f * (atan2f(pi, pr) + atan2f(mi, mr))) / VP_RAD_PER_DEGF;
    sh->orient_valid = sh->ratio <= VP_FW_SHAPE_ROUND;
    bool ccw = (mp > mm) == (w > 0.0f);
    sh->sense = sh->ratio < VP_FW_SHAPE_FLAT ? (uint8_t)VP_SENSE_NONE
                : ccw                        ? (uint8_t)VP_SENSE_CCW
                                             : (uint8_t)VP_SENSE_CW;
    float f1 =
        o->sx_re * o->sx_re + o->sx_im * o->sx_im + o->sy_re * o->sy_re + o->sy_im * o->sy_im;
    float f2 = o->s2x_re * o->s2x_re + o->s2x_im * o->s2x_im + o->s2y_re * o->s2y_re +
               o->s2y_im * o->s2y_im;
    sh->h2 = f1 > 0.0f ? 0.25f * sqrtf(f2 / f1) : 0.0f;
}

/* the block's estimate from its windowed sums */
static void orbit_finish(vp_fw_t *fw)
{
    vp_fw_orbit_t *o = &fw->orbit;
    float w = o->omega_sum / (float)o->omega_n;
    o->valid = false;
    if (fabsf(w) > 1.0f && o->wsum > 0.0f) {
        float k = 2.0f / o->wsum;
        float ax = k * sqrtf(o->sx_re * o->sx_re + o->sx_im * o->sx_im);
        float ay = k * sqrtf(o->sy_re * o->sy_re + o->sy_im * o->sy_im);
        float w2 = w * w;
        o->x_um = ax / w2 * 1e6f;
        o->y_um = ay / w2 * 1e6f;
        float d = atan2f(o->sy_im, o->sy_re) - atan2f(o->sx_im, o->sx_re);
        if (d > VP_PIF) {
            d -= VP_FW_TWO_PI;
        }
        if (d <= -VP_PIF) {
            d += VP_FW_TWO_PI;
        }
        o->delta_deg = d / VP_RAD_PER_DEGF;
        /* too slow, clipped, or no motion (dead or stuck sensor): not an orbit */
        o->valid = fabsf(w) >= fw->p.afc_min_omega && !o->sat &&
                   o->x_um + o->y_um >= fw->p.orbit_min_um && isfinite(o->x_um + o->y_um);
        orbit_shape(o, k, w);
    }
    o->shape.valid = o->valid && isfinite(o->shape.major_um + o->shape.h2);
    o->shape.orient_valid = o->shape.orient_valid && o->shape.valid;
    o->seq++;
}

/* one trapezoid step of the windowed lock-in: the sample (ax, ay) at master angle ph3 and
 * position pos, gap counts after the previous one; 1 when the block's span is covered */
static int orbit_accumulate(vp_fw_t *fw, float ax, float ay, float ph3, int64_t pos, int64_t gap)
{
    vp_fw_orbit_t *o = &fw->orbit;
    int64_t rel = pos - o->pos0;
    if (rel < 0) {
        rel = -rel;
    }
    float span = (float)fw->p.counts_per_rev * (float)fw->p.orbit_revs;
    float x = fminf((float)rel / span, 1.0f);
    float w = 1.0f - cosf(VP_FW_TWO_PI * x);
    float cp = cosf(ph3), sp = sinf(ph3);
    float c = w * cp, s = w * sp;
    float c2 = w * (cp * cp - sp * sp), s2 = w * 2.0f * sp * cp;
    float xr = ax * c, xi = -ax * s, yr = ay * c, yi = -ay * s;
    float x2r = ax * c2, x2i = -ax * s2, y2r = ay * c2, y2i = -ay * s2;
    float h = 0.5f * (float)gap; /* half the counts since the previous sample */
    o->sx_re += h * (o->px_re + xr);
    o->sx_im += h * (o->px_im + xi);
    o->sy_re += h * (o->py_re + yr);
    o->sy_im += h * (o->py_im + yi);
    o->s2x_re += h * (o->p2x_re + x2r);
    o->s2x_im += h * (o->p2x_im + x2i);
    o->s2y_re += h * (o->p2y_re + y2r);
    o->s2y_im += h * (o->p2y_im + y2i);
    o->p2x_re = x2r;
    o->p2x_im = x2i;
    o->p2y_re = y2r;
    o->p2y_im = y2i;
    o->wsum += h * (o->pw + w);
    o->px_re = xr;
    o->px_im = xi;
    o->py_re = yr;
    o->py_im = yi;
    o->pw = w;
    o->prev_pos = pos;
    return x >= 1.0f && o->n > 8u;
}

/* Lock-in of the accelerometer at the master's angle, over orbit_revs revolutions of phase.
 * The fundamental is the integral over the phase span of a(phi) w(phi) e^{-j phi}, taken by
 * the trapezoid rule between consecutive samples, with a Hann window w over the span:
 * - the samples do not fill whole revolutions (33.3 per revolution at 15 Hz and 500 Hz): with
 *   a flat window the partial sample at each end leaked the 2w and 3w content into the
 *   fundamental, +-0.17 deg of zeta from block to block; the window and its slope vanish at
 *   both ends;
 * - samples do not come at even intervals (a lost ACC frame, a sensor clock that slips against
 *   the tick: two samples 1 ms apart instead of 2 gave 0.18 deg outliers): each sample weighs
 *   by the phase it covers. */
void vp_fw_orbit_sample(vp_fw_t *fw)
{
    vp_fw_orbit_t *o = &fw->orbit;
    int64_t pos = vp_fw_pos(fw, VP_FW_CH3);
    int64_t rev = vp_fw_floordiv_i64(pos, (int64_t)fw->p.counts_per_rev);
    if (o->wait_rev) { /* a restarted block begins at a revolution boundary */
        if (rev == o->rev_start) {
            return;
        }
        o->wait_rev = false;
    }
    float g = fw->p.acc_lsb_g * VP_G0F;
    float ax = (float)fw->acc.raw[0] * g, ay = (float)fw->acc.raw[1] * g;
    int64_t gap = pos - o->prev_pos;
    if (gap < 0) {
        gap = -gap;
    }
    if (o->n > 0u && gap > (int64_t)(fw->p.counts_per_rev / 8u)) {
        /* an eighth of a revolution without a sample (ACC frames lost, stale ticks dropped):
         * a straight line across it is no longer the orbit; start the block again */
        orbit_clear_block(o);
    }
    if (o->n == 0u) {
        orbit_first(o, pos, rev);
    } else if (orbit_accumulate(fw, ax, ay, vp_fw_phase(fw, VP_FW_CH3), pos, gap)) {
        /* the span is covered: this sample opens the next block */
        orbit_finish(fw);
        orbit_clear_block(o);
        orbit_first(o, pos, rev);
    }
    if (fw->acc.flags & VP_ACC_F_SAT) {
        o->sat = true;
    }
    o->omega_sum += fw->omega[VP_FW_CH3];
    o->omega_n++;
    o->n++;
}

/* a fresh lock-in block (the old one saw the transient), from the next revolution boundary on:
 * the windowed lock-in does not need it for accuracy, but it keeps the blocks aligned to the
 * crank, which makes consecutive estimates comparable */
static void orbit_restart_block(vp_fw_t *fw)
{
    vp_fw_orbit_t *o = &fw->orbit;
    orbit_clear_block(o);
    o->rev_start = vp_fw_floordiv_i64(vp_fw_pos(fw, VP_FW_CH3), (int64_t)fw->p.counts_per_rev);
    o->wait_rev = true;
}

/* ---- loop (VP_MODE_ORBIT): step, settle, measure, correct ---------------------------------- */

/* The gamma after a step dg: the trim window around the origin, the absolute range, then one
 * step at most from where gamma is (so a tightened limit is approached, never jumped to);
 * fw->orbit_sat when a limit cut the step. */
static float orbit_next_gamma(vp_fw_t *fw, float dg)
{
    const vp_fw_params_t *p = &fw->p;
    float cur = p->gamma_ref_deg;
    float want = cur + dg;
    float lo = fmaxf(fw->orbit_gamma0 - p->orbit_trim_max_deg, p->orbit_gamma_min_deg);
    float hi = fminf(fw->orbit_gamma0 + p->orbit_trim_max_deg, p->orbit_gamma_max_deg);
    if (lo > hi) { /* origin outside the absolute range: the range wins */
        lo = hi = vp_fw_clampf(fw->orbit_gamma0, p->orbit_gamma_min_deg, p->orbit_gamma_max_deg);
    }
    float lim = vp_fw_clampf(want, lo, hi);
    fw->orbit_sat = lim != want;
    return cur + vp_fw_clampf(lim - cur, -p->orbit_step_max_deg, p->orbit_step_max_deg);
}

/* a completed, usable estimate: zeta against the target gives the next gamma step */
static void orbit_correct(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    fw->zeta_deg = atan2f(fw->orbit.y_um, fw->orbit.x_um) / VP_RAD_PER_DEGF;
    float err = fw->zeta_ref_deg - fw->zeta_deg;
    fw->orbit_reached = fabsf(err) <= p->orbit_tol_deg;
    fw->orbit_updates++;
    /* within the deadband no step (every step costs a settle; noise would only dither); between
     * the deadband and the tolerance the orbit counts as reached and is still centred */
    float dg = fabsf(err) <= p->orbit_deadband_deg ? 0.0f : p->orbit_gain * err;
    float g = orbit_next_gamma(fw, dg);
    if (!isfinite(g)) {
        return;
    }
    g = vp_wrap180f(g);
    if (g != p->gamma_ref_deg) {
        vp_fw_set_gamma_target(fw, g);
        fw->orbit_phase = VP_FW_ORB_WAIT;
    }
}

/* Runs while LOCKED. After the gamma reference has stood still for orbit_settle_us a fresh
 * estimate over orbit_revs revolutions is taken; its aspect angle zeta = atan2(Y, X) against
 * the target gives the next gamma step, orbit_gain * error, at most orbit_step_max_deg, and
 * the trim from the gamma the target was set at is held within orbit_trim_max_deg. */
void vp_fw_orbit_loop(vp_fw_t *fw)
{
    if (fw->mode == VP_MODE_PHASE || fw->state != VP_ST_LOCKED) {
        fw->orbit_phase = VP_FW_ORB_WAIT;
        fw->orbit_reached = false; /* speed change, stop, fault: the orbit is not the one seen */
        return;
    }
    if (fw->gamma_ref_q16 != fw->gamma_tgt_q16 || fw->omega_ramp != fw->omega_target ||
        (uint32_t)(fw->t_now - fw->t_gamma_moved) < fw->p.orbit_settle_us) {
        fw->orbit_phase = VP_FW_ORB_WAIT;
        return;
    }
    if (fw->orbit_phase == VP_FW_ORB_WAIT) {
        orbit_restart_block(fw);
        fw->orbit_seq = fw->orbit.seq;
        fw->orbit_phase = VP_FW_ORB_MEASURE;
        return;
    }
    if (fw->orbit.seq == fw->orbit_seq) {
        return; /* block not complete yet */
    }
    fw->orbit_seq = fw->orbit.seq;
    if (!fw->orbit.valid) {
        return; /* no usable estimate (too slow, clipped, no motion): held */
    }
    if (fw->mode == VP_MODE_SHAPE) {
        vp_fw_shape_correct(fw);
    } else {
        orbit_correct(fw);
    }
}
