/* Firmware core: frame validation, state machine, control tick, periodic frames. */
#include "fw_int.h"

#include <math.h>
#include <string.h>

#define Q16 65536.0f

/* ---- integer phase helpers ------------------------------------------------- */

static int64_t mod_i64(int64_t x, int64_t m)
{
    int64_t r = x % m;
    return (r < 0) ? r + m : r;
}

/* wrap to (-m/2, m/2] */
static int64_t wrap_i64(int64_t x, int64_t m)
{
    int64_t r = mod_i64(x, m);
    return (r > m / 2) ? r - m : r;
}

/* counts (float, |c| < 2^31) to Q16 counts, rounded to the nearest 1/65536 count; goes through
 * int32 so that no float -> int64 (soft double on the M4) conversion is needed */
static int64_t q16_of_counts(float c)
{
    float w = floorf(c);
    int32_t fi = (int32_t)((c - w) * Q16 + 0.5f);
    return (int64_t)(int32_t)w * 65536 + fi;
}

static int64_t floordiv_i64(int64_t x, int64_t m)
{
    int64_t q = x / m;
    return (x % m != 0 && x < 0) ? q - 1 : q;
}

static float clampf(float x, float lo, float hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static int64_t cpr_q16(const vp_fw_t *fw)
{
    return (int64_t)fw->p.counts_per_rev * 65536;
}

static int64_t pos_of(const vp_fw_t *fw, int ch)
{
    return fw->est[ch].pos - (int64_t)fw->p.enc_offset[ch];
}

static bool running(const vp_fw_t *fw)
{
    return fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED || fw->state == VP_ST_STOPPING;
}

float vp_fw_gamma_deg(const vp_fw_t *fw)
{
    return (float)fw->gamma_counts * 360.0f / (float)fw->p.counts_per_rev;
}

float vp_fw_gamma_err_deg(const vp_fw_t *fw)
{
    return fw->gamma_err / VP_FW_DEG;
}

float vp_fw_gamma_ref_deg(const vp_fw_t *fw)
{
    return (float)fw->gamma_ref_q16 / Q16 * 360.0f / (float)fw->p.counts_per_rev;
}

/* ---- parameters ------------------------------------------------------------- */

static int64_t gamma_deg_to_q16(const vp_fw_t *fw, float deg)
{
    int64_t q = q16_of_counts(deg / 360.0f * (float)fw->p.counts_per_rev);
    return wrap_i64(q, cpr_q16(fw));
}

void vp_fw_apply_params(vp_fw_t *fw, const vp_fw_params_t *np)
{
    bool geom = np->counts_per_rev != fw->p.counts_per_rev;
    fw->p = *np;
    fw->dt = (float)np->io_period_us * 1e-6f;
    fw->pll_kp = 2.0f * np->pll_bw;
    fw->pll_ki = 0.25f * fw->pll_kp * fw->pll_kp;
    fw->rad_per_count = VP_FW_TWO_PI / (float)np->counts_per_rev;
    /* the largest plausible encoder step per tick: twice the overspeed limit, plus margin */
    fw->enc_max_step = (uint32_t)(2.0f * np->overspeed * fw->dt / fw->rad_per_count) + 16u;
    fw->gamma_tgt_q16 = gamma_deg_to_q16(fw, np->gamma_ref_deg);
    if (geom) {
        fw->gamma_ref_q16 = wrap_i64(fw->gamma_ref_q16, cpr_q16(fw));
    }
    if (running(fw) && fw->state != VP_ST_STOPPING) {
        fw->omega_target = np->omega_ref;
    }
    for (int ch = 0; ch < 2; ch++) {
        fw->afc[ch].g_omega = -1.0f; /* recompute the compensation */
    }
}

int vp_fw_init(vp_fw_t *fw, const vp_fw_params_t *p)
{
    if (vp_fw_params_check(p, NULL) != 0) {
        return -1;
    }
    memset(fw, 0, sizeof *fw);
    fw->p.counts_per_rev = p->counts_per_rev;
    vp_fw_apply_params(fw, p);
    fw->state = VP_ST_BOOT;
    fw->mode = VP_MODE_PHASE;
    fw->zeta_ref_deg = 45.0f;
    vp_seq_reset(&fw->seq_sync);
    vp_seq_reset(&fw->seq_enc);
    vp_seq_reset(&fw->seq_acc);
    vp_seq_reset(&fw->seq_cmd);
    for (int ch = 0; ch < 2; ch++) {
        vp_fw_est_reset(&fw->est[ch]);
    }
    return 0;
}

/* ---- state machine ---------------------------------------------------------- */

static void enter_fault(vp_fw_t *fw, uint8_t code)
{
    fw->faults = (uint16_t)(fw->faults | (1u << (code - 1u)));
    if (fw->state == VP_ST_FAULT) {
        return;
    }
    fw->state = VP_ST_FAULT;
    fw->fault = code;
    fw->emcy_pending = true;
    fw->enabled = false;
    fw->tau[0] = fw->tau[1] = 0.0f;
    if (code == VP_FLT_SYNC_TIMEOUT || code == VP_FLT_SENSOR_TIMEOUT || code == VP_FLT_ENCODER) {
        /* a gap in (or a break of) the encoder data: the PLL's prediction is stale, start the
         * estimators again from the next sample instead of tracking the gap as motion */
        for (int ch = 0; ch < 2; ch++) {
            vp_fw_est_reset(&fw->est[ch]);
            fw->omega[ch] = 0.0f;
        }
    }
}

static void reset_supervision_clocks(vp_fw_t *fw)
{
    uint32_t now = fw->t_now;
    fw->t_sync = fw->t_enc = fw->t_acc = fw->t_hb = now;
    fw->t_e2e_window = now;
    fw->rej_at_window = vp_rx_stats_rejected(&fw->rx) - fw->rx.bad_id;
}

static void start_loops(vp_fw_t *fw)
{
    /* bumpless: the references start where the cranks are */
    fw->theta_v_q16 = pos_of(fw, VP_FW_CH3) * 65536;
    fw->omega_ramp = fw->omega[VP_FW_CH3];
    fw->gamma_ref_q16 = (int64_t)fw->gamma_counts * 65536;
    fw->gamma_rate = 0.0f;
    fw->gamma_acc = 0.0f;
    fw->integ = 0.0f;
    fw->base_integ[0] = fw->base_integ[1] = 0.0f;
    fw->loop_init = false;
    fw->in_tol = fw->out_tol = false;
}

static void set_state(vp_fw_t *fw, uint8_t st)
{
    if (st == fw->state) {
        return;
    }
    if (st == VP_ST_SPINUP && (fw->state == VP_ST_IDLE)) {
        start_loops(fw);
    }
    if (st == VP_ST_SPINUP) {
        fw->t_spinup = fw->t_now;
    }
    fw->in_tol = fw->out_tol = false;
    fw->state = st;
    fw->enabled = (st == VP_ST_SPINUP || st == VP_ST_LOCKED || st == VP_ST_STOPPING);
    if (!fw->enabled) {
        fw->tau[0] = fw->tau[1] = 0.0f;
    }
}

static void set_gamma_target(vp_fw_t *fw, float deg)
{
    fw->p.gamma_ref_deg = deg;
    fw->gamma_tgt_q16 = gamma_deg_to_q16(fw, deg);
}

static float wrap180(float d)
{ /* to (-180, 180] */
    d = fmodf(d, 360.0f);
    if (d > 180.0f) {
        d -= 360.0f;
    }
    if (d <= -180.0f) {
        d += 360.0f;
    }
    return d;
}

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
    return fw->mode == VP_MODE_ORBIT ? wrap180(fw->p.gamma_ref_deg - fw->orbit_gamma0) : 0.0f;
}

void vp_fw_command(vp_fw_t *fw, uint8_t cmd, uint8_t flags, float omega, float gamma_deg)
{
    if (flags & VP_CMD_F_GAMMA) {
        set_gamma_target(fw, gamma_deg);
    }
    bool new_omega = false;
    if (flags & VP_CMD_F_OMEGA) {
        new_omega = omega != fw->p.omega_ref;
        fw->p.omega_ref = omega;
        if (new_omega && fw->state == VP_ST_SPINUP) {
            fw->t_spinup = fw->t_now; /* a new spin-up: its own time limit */
        }
    }
    switch (cmd) {
    case VP_CMD_START:
        if (fw->state == VP_ST_IDLE || fw->state == VP_ST_STOPPING) {
            set_state(fw, VP_ST_SPINUP);
            fw->omega_target = fw->p.omega_ref;
        } else if (fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED) {
            fw->omega_target = fw->p.omega_ref;
            if (new_omega) {
                set_state(fw, VP_ST_SPINUP);
            }
        }
        break;
    case VP_CMD_STOP:
        if (fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED) {
            set_state(fw, VP_ST_STOPPING);
            fw->omega_target = 0.0f;
        }
        break;
    case VP_CMD_RESET:
        if (fw->state == VP_ST_FAULT) {
            fw->fault = VP_FLT_NONE;
            fw->faults = 0u;
            fw->emcy_pending = false;
            fw->state = fw->est[0].valid && fw->est[1].valid ? VP_ST_IDLE : VP_ST_BOOT;
            fw->enabled = false;
            reset_supervision_clocks(fw);
        }
        break;
    case VP_CMD_SET:
        if (fw->state == VP_ST_SPINUP || fw->state == VP_ST_LOCKED) {
            fw->omega_target = fw->p.omega_ref;
            if (new_omega) {
                set_state(fw, VP_ST_SPINUP);
            }
        }
        break;
    default:
        break;
    }
}

static bool cmd_in_range(const vp_fw_t *fw, const vp_cmd_t *c)
{
    float omega = (float)c->omega_crads * 0.01f;
    float gamma = (float)c->gamma_cdeg * 0.01f;
    if ((c->flags & VP_CMD_F_OMEGA) && (omega < 0.0f || omega >= fw->p.overspeed)) {
        return false;
    }
    if ((c->flags & VP_CMD_F_MODE) && c->mode == VP_MODE_ORBIT) {
        /* the GammaRef field is the zeta target; entering the orbit mode needs one */
        if (c->flags & VP_CMD_F_GAMMA) {
            return gamma > 0.0f && gamma < 90.0f;
        }
        return fw->mode == VP_MODE_ORBIT;
    }
    /* GammaRef without a mode in the same frame is ambiguous in the orbit mode */
    if (fw->mode == VP_MODE_ORBIT && (c->flags & VP_CMD_F_GAMMA) && !(c->flags & VP_CMD_F_MODE)) {
        return false;
    }
    return !((c->flags & VP_CMD_F_GAMMA) && (gamma <= -180.0f || gamma > 180.0f));
}

/* what a valid command does in the state it meets (vp_ack_result_t) */
static uint8_t cmd_result(uint8_t cmd, uint8_t state)
{
    switch (cmd) {
    case VP_CMD_START:
        if (state == VP_ST_FAULT) {
            return VP_ACK_REFUSED_STATE;
        }
        return state == VP_ST_BOOT ? VP_ACK_NOT_READY : VP_ACK_APPLIED;
    case VP_CMD_STOP:
        return state == VP_ST_SPINUP || state == VP_ST_LOCKED ? VP_ACK_APPLIED : VP_ACK_NO_CHANGE;
    case VP_CMD_RESET:
        return state == VP_ST_FAULT ? VP_ACK_APPLIED : VP_ACK_NO_CHANGE;
    case VP_CMD_SET:
        return VP_ACK_APPLIED; /* the references are stored in every state */
    default:
        return VP_ACK_NO_CHANGE;
    }
}

static uint8_t handle_cmd(vp_fw_t *fw, const vp_cmd_t *c)
{
    float omega = (float)c->omega_crads * 0.01f;
    float gamma = (float)c->gamma_cdeg * 0.01f;
    uint8_t flags = c->flags;
    const uint8_t result = cmd_result(c->cmd, fw->state);
    if (result == VP_ACK_REFUSED_STATE || result == VP_ACK_NOT_READY) {
        return result; /* nothing of it is applied */
    }
    /* GammaRef is zeta only with Mode ORBIT in the same frame (cmd_in_range rejects the rest) */
    if ((flags & VP_CMD_F_MODE) && c->mode == VP_MODE_ORBIT) {
        if ((flags & VP_CMD_F_GAMMA) && vp_fw_set_orbit_target(fw, gamma) != 0) {
            return VP_ACK_REFUSED_RANGE;
        }
        flags &= (uint8_t)~VP_CMD_F_GAMMA; /* not a gamma target */
    } else if (flags & VP_CMD_F_MODE) {
        vp_fw_set_phase_mode(fw);
    }
    vp_fw_command(fw, c->cmd, flags, omega, gamma);
    return result;
}

/* ---- tx helpers --------------------------------------------------------------- */

typedef struct {
    vp_can_frame_t *tx;
    size_t cap, n, reserve;
} txq_t;

static void push(vp_fw_t *fw, txq_t *q, const vp_can_frame_t *f)
{
    if (q->n + q->reserve < q->cap) {
        q->tx[q->n++] = *f;
    } else {
        fw->tx_dropped++;
    }
}

static uint32_t f2u(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static float u2f(uint32_t u)
{
    float v;
    memcpy(&v, &u, sizeof v);
    return v;
}

static void handle_sdo(vp_fw_t *fw, const vp_sdo_t *rq, txq_t *q)
{
    vp_sdo_t rs = {VP_NODE_FW, 0u, rq->index, rq->sub, 0u};
    uint32_t abort = 0u;
    fw->sdo_requests++;
    if (rq->cs == VP_SDO_CCS_UPLOAD) {
        float v = 0.0f;
        abort = vp_fw_od_read(fw, rq->index, rq->sub, &v);
        rs.cs = VP_SDO_SCS_UPLOAD_4;
        rs.data = f2u(v);
    } else if (rq->cs == VP_SDO_CCS_DOWNLOAD || rq->cs == 0x22u) {
        abort = vp_fw_od_write(fw, rq->index, rq->sub, u2f(rq->data));
        rs.cs = VP_SDO_SCS_DOWNLOAD_OK;
    } else if (rq->cs == 0x2Bu || rq->cs == 0x2Fu || rq->cs == 0x27u) {
        abort = (vp_fw_od_name(rq->index) == NULL) ? VP_SDO_ABORT_NO_OBJECT : VP_FW_SDO_ABORT_TYPE;
    } else {
        abort = VP_SDO_ABORT_CS;
    }
    if (abort != 0u) {
        rs.cs = VP_SDO_ABORT;
        rs.data = abort;
    }
    vp_can_frame_t f;
    vp_encode_sdo(&rs, false, &f);
    push(fw, q, &f);
}

/* ---- receive ------------------------------------------------------------------ */

/* the one out-of-range case that has its own answer: GammaRef without Mode in the orbit mode */
static bool cmd_ambiguous(const vp_fw_t *fw, const vp_cmd_t *c)
{
    return fw->mode == VP_MODE_ORBIT && (c->flags & VP_CMD_F_GAMMA) && !(c->flags & VP_CMD_F_MODE);
}

static void send_ack(vp_fw_t *fw, const vp_cmd_t *c, uint8_t result, txq_t *q)
{
    vp_ack_t a = {c->cmd, (uint8_t)(c->counter & 0x0Fu), result, fw->state, fw->fault, fw->ctr_ack,
                  0u};
    vp_can_frame_t f;
    vp_encode_ack(&a, &f);
    push(fw, q, &f);
    fw->ctr_ack = (uint8_t)((fw->ctr_ack + 1u) & 0x0Fu);
}

static void count(vp_fw_t *fw, vp_rc_t rc)
{
    vp_rx_stats_count(&fw->rx, rc);
}

static void rx_frame(vp_fw_t *fw, const vp_can_frame_t *f, txq_t *q)
{
    vp_rc_t rc;
    switch (f->id) {
    case VP_ID_SYNC: {
        vp_sync_t m;
        rc = vp_decode_sync(f, &m);
        if (rc == VP_OK) {
            rc = vp_seq_check(&fw->seq_sync, m.counter);
        }
        if (rc == VP_E_SEQ) {
            /* the time master's tick, valid and fresh, after lost SYNCs: accept it and count
             * the loss (E2E "OK, some data lost"); the tick's time comes from the counter */
            fw->sync_lost += (uint32_t)((m.counter - fw->sync_counter - 1u) & 0x0Fu);
            rc = VP_OK;
        }
        count(fw, rc);
        if (rc != VP_OK) {
            return;
        }
        /* a new tick: sensor frames of an older SYNC become stale */
        fw->sync_pending = true;
        fw->sync_counter = m.counter;
        fw->sync_flags = m.flags;
        fw->enc_fresh = fw->acc_fresh = false;
        fw->have_sync = true;
        fw->t_sync = fw->t_now;
        if (m.flags & VP_SYNC_F_ACC) {
            if (!fw->acc_expected) {
                fw->t_acc = fw->t_now;
            }
            fw->acc_expected = true;
        }
        return;
    }
    case VP_ID_ENC: {
        vp_enc_t m;
        rc = vp_decode_enc(f, &m);
        /* sensor frames carry the counter of the SYNC they were sampled at: freshness
         * against the (sequence-checked) SYNC replaces a sequence check of their own */
        if (rc == VP_OK) {
            rc = fw->sync_pending ? vp_check_fresh(m.counter, fw->sync_counter) : VP_E_STALE;
        }
        if (rc == VP_OK && fw->enc_fresh) {
            rc = VP_E_REPEAT;
        }
        count(fw, rc);
        if (rc != VP_OK) {
            return;
        }
        fw->enc = m;
        fw->enc_fresh = true;
        return;
    }
    case VP_ID_ACC: {
        vp_acc_t m;
        rc = vp_decode_acc(f, &m);
        /* sensor frames carry the counter of the SYNC they were sampled at: freshness
         * against the (sequence-checked) SYNC replaces a sequence check of their own */
        if (rc == VP_OK) {
            rc = fw->sync_pending ? vp_check_fresh(m.counter, fw->sync_counter) : VP_E_STALE;
        }
        if (rc == VP_OK && fw->acc_fresh) {
            rc = VP_E_REPEAT;
        }
        count(fw, rc);
        if (rc != VP_OK) {
            return;
        }
        fw->acc = m;
        fw->acc_fresh = true;
        return;
    }
    case VP_ID_CMD: {
        vp_cmd_t m;
        rc = vp_decode_cmd(f, &m);
        bool repeat = false;
        if (rc == VP_OK) {
            /* CMD is an event frame from any number of tools: the counter cannot
             * form one sequence, so only a duplicate (same counter and payload
             * within VP_FW_CMD_REPEAT_US) is rejected as a repeat */
            if (fw->cmd_seen && fw->t_now - fw->t_cmd < VP_FW_CMD_REPEAT_US &&
                memcmp(fw->cmd_last, f->data, sizeof fw->cmd_last) == 0) {
                rc = VP_E_REPEAT;
                repeat = true;
            }
        }
        uint8_t result = VP_ACK_APPLIED;
        if (rc == VP_OK && !cmd_in_range(fw, &m)) {
            rc = VP_E_RANGE;
            result = cmd_ambiguous(fw, &m) ? VP_ACK_AMBIGUOUS : VP_ACK_REFUSED_RANGE;
        }
        count(fw, rc);
        if (rc == VP_OK) {
            memcpy(fw->cmd_last, f->data, sizeof fw->cmd_last);
            fw->t_cmd = fw->t_now;
            fw->cmd_seen = true;
            result = handle_cmd(fw, &m);
            fw->ack_last = result;
        } else if (repeat) {
            result = fw->ack_last; /* the same answer again: the first ACK may have been lost */
        }
        if (rc == VP_OK || rc == VP_E_RANGE || repeat) {
            send_ack(fw, &m, result, q);
        }
        return;
    }
    case VP_ID_SDO_RX(VP_NODE_FW): {
        vp_sdo_t m;
        rc = vp_decode_sdo(f, true, &m);
        count(fw, rc);
        if (rc == VP_OK) {
            handle_sdo(fw, &m, q);
        }
        return;
    }
    case VP_ID_EMCY(VP_NODE_PLANT): {
        vp_emcy_t m;
        rc = vp_decode_emcy(f, &m);
        count(fw, rc);
        if (rc == VP_OK && m.code != VP_EMCY_NO_ERROR) {
            enter_fault(fw, VP_FLT_DRIVE_WDG);
        }
        return;
    }
    default:
        break;
    }
    if (f->id > VP_ID_HB(0) && f->id <= 0x77Fu) {
        vp_hb_t m;
        rc = vp_decode_hb(f, &m);
        count(fw, rc);
        if (rc == VP_OK && m.node == VP_NODE_PLANT) {
            fw->have_hb = true;
            fw->t_hb = fw->t_now;
        }
        return;
    }
    count(fw, VP_E_ID); /* not for us; not part of the E2E rate */
}

/* ---- orbit estimate: lock-in at the master crank angle over whole revolutions ------ */

static void orbit_clear_block(vp_fw_orbit_t *o)
{
    o->sx_re = o->sx_im = o->sy_re = o->sy_im = 0.0f;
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
        if (d > VP_FW_PI) {
            d -= VP_FW_TWO_PI;
        }
        if (d <= -VP_FW_PI) {
            d += VP_FW_TWO_PI;
        }
        o->delta_deg = d / VP_FW_DEG;
        /* too slow, clipped, or no motion (dead or stuck sensor): not an orbit */
        o->valid = fabsf(w) >= fw->p.afc_min_omega && !o->sat &&
                   o->x_um + o->y_um >= fw->p.orbit_min_um && isfinite(o->x_um + o->y_um);
    }
    o->seq++;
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
static void orbit_sample(vp_fw_t *fw, float ph3)
{
    vp_fw_orbit_t *o = &fw->orbit;
    int64_t pos = pos_of(fw, VP_FW_CH3);
    int64_t rev = floordiv_i64(pos, (int64_t)fw->p.counts_per_rev);
    if (o->wait_rev) { /* a restarted block begins at a revolution boundary */
        if (rev == o->rev_start) {
            return;
        }
        o->wait_rev = false;
    }
    float g = fw->p.acc_lsb_g * 9.80665f;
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
    } else {
        int64_t rel = pos - o->pos0;
        if (rel < 0) {
            rel = -rel;
        }
        float span = (float)fw->p.counts_per_rev * (float)fw->p.orbit_revs;
        float x = fminf((float)rel / span, 1.0f);
        float w = 1.0f - cosf(VP_FW_TWO_PI * x);
        float c = w * cosf(ph3), s = w * sinf(ph3);
        float xr = ax * c, xi = -ax * s, yr = ay * c, yi = -ay * s;
        float h = 0.5f * (float)gap; /* half the counts since the previous sample */
        o->sx_re += h * (o->px_re + xr);
        o->sx_im += h * (o->px_im + xi);
        o->sy_re += h * (o->py_re + yr);
        o->sy_im += h * (o->py_im + yi);
        o->wsum += h * (o->pw + w);
        o->px_re = xr;
        o->px_im = xi;
        o->py_re = yr;
        o->py_im = yi;
        o->pw = w;
        o->prev_pos = pos;
        if (x >= 1.0f && o->n > 8u) { /* the span is covered: this sample opens the next */
            orbit_finish(fw);
            orbit_clear_block(o);
            orbit_first(o, pos, rev);
        }
    }
    if (fw->acc.flags & VP_ACC_F_SAT) {
        o->sat = true;
    }
    o->omega_sum += fw->omega[VP_FW_CH3];
    o->omega_n++;
    o->n++;
}

/* a fresh lock-in block (the old one saw the transient), from the next revolution boundary on
 * (with the windowed lock-in not needed for accuracy; it keeps the blocks aligned to the
 * crank, which makes consecutive estimates comparable) */
static void orbit_restart_block(vp_fw_t *fw)
{
    vp_fw_orbit_t *o = &fw->orbit;
    orbit_clear_block(o);
    o->rev_start = floordiv_i64(pos_of(fw, VP_FW_CH3), (int64_t)fw->p.counts_per_rev);
    o->wait_rev = true;
}

/* ---- orbit loop (VP_MODE_ORBIT): step, settle, measure, correct ------------------- */
/* Runs while LOCKED. After the gamma reference has stood still for orbit_settle_us a fresh
 * estimate over orbit_revs revolutions is taken; its aspect angle zeta = atan2(Y, X) against
 * the target gives the next gamma step, orbit_gain * error, at most orbit_step_max_deg, and
 * the trim from the gamma the target was set at is held within orbit_trim_max_deg. */
static void orbit_loop(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    if (fw->mode != VP_MODE_ORBIT || fw->state != VP_ST_LOCKED) {
        fw->orbit_phase = VP_FW_ORB_WAIT;
        fw->orbit_reached = false; /* speed change, stop, fault: the orbit is not the one seen */
        return;
    }
    if (fw->gamma_ref_q16 != fw->gamma_tgt_q16 || fw->omega_ramp != fw->omega_target ||
        (uint32_t)(fw->t_now - fw->t_gamma_moved) < p->orbit_settle_us) {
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
        return; /* no usable estimate (too slow): gamma held */
    }
    fw->zeta_deg = atan2f(fw->orbit.y_um, fw->orbit.x_um) / VP_FW_DEG;
    float err = fw->zeta_ref_deg - fw->zeta_deg;
    fw->orbit_reached = fabsf(err) <= p->orbit_tol_deg;
    fw->orbit_updates++;
    /* within the deadband no step (every step costs a settle; noise would only dither); between
     * the deadband and the tolerance the orbit counts as reached and is still centred */
    float dg = fabsf(err) <= p->orbit_deadband_deg ? 0.0f : p->orbit_gain * err;
    /* the new gamma: trim window around the origin, absolute range, then one step at most
     * from where gamma is (so a tightened limit is approached, never jumped to) */
    float cur = p->gamma_ref_deg;
    float want = cur + dg;
    float lo = fmaxf(fw->orbit_gamma0 - p->orbit_trim_max_deg, p->orbit_gamma_min_deg);
    float hi = fminf(fw->orbit_gamma0 + p->orbit_trim_max_deg, p->orbit_gamma_max_deg);
    if (lo > hi) { /* origin outside the absolute range: the range wins */
        lo = hi = clampf(fw->orbit_gamma0, p->orbit_gamma_min_deg, p->orbit_gamma_max_deg);
    }
    float lim = clampf(want, lo, hi);
    fw->orbit_sat = lim != want;
    float g = cur + clampf(lim - cur, -p->orbit_step_max_deg, p->orbit_step_max_deg);
    if (!isfinite(g)) {
        return;
    }
    g = wrap180(g);
    if (g != cur) {
        set_gamma_target(fw, g);
        fw->orbit_phase = VP_FW_ORB_WAIT;
    }
}

/* ---- control tick ------------------------------------------------------------------ */

static void afc_eval(vp_fw_t *fw, int ch, const float *ck, const float *sk, bool adapt)
{
    vp_fw_afc_t *a = &fw->afc[ch];
    uint32_t nh = fw->p.afc_nh;
    float ff = 0.0f;
    if (adapt) {
        float mu2 = 2.0f * fw->p.afc_mu * fw->u_fb[ch];
        for (uint32_t k = 0; k < nh; k++) {
            /* U = 2 u_fb e^{-jk phi}; C += mu U / T */
            float ure = mu2 * ck[k], uim = -mu2 * sk[k];
            a->c_re[k] += ure * a->g_re[k] - uim * a->g_im[k];
            a->c_im[k] += ure * a->g_im[k] + uim * a->g_re[k];
            float m2 = a->c_re[k] * a->c_re[k] + a->c_im[k] * a->c_im[k];
            float lim = fw->p.afc_max;
            if (m2 > lim * lim) {
                float s = lim / sqrtf(m2);
                a->c_re[k] *= s;
                a->c_im[k] *= s;
            }
        }
    }
    for (uint32_t k = 0; k < nh; k++) {
        ff += a->c_re[k] * ck[k] - a->c_im[k] * sk[k]; /* Re(C e^{jk phi}) */
    }
    fw->u_ff[ch] = ff;
}

static void control(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    float dt = fw->dt;
    /* time since the last control tick: more than one period when samples were lost (the
     * virtual master, ramps, rates and integrators follow real time, not the call count) */
    const float el = dt * (float)fw->n_elapsed;
    float rpc = fw->rad_per_count;
    /* references: acceleration-limited speed, slew-limited gamma (shortest way round) */
    float dw = p->accel_max * el;
    float w0 = fw->omega_ramp;
    fw->omega_ramp += clampf(fw->omega_target - fw->omega_ramp, -dw, dw);
    float alpha_ref = (fw->omega_ramp - w0) / el;
    fw->theta_v_q16 += q16_of_counts(fw->omega_ramp * el / rpc);
    int64_t cq = cpr_q16(fw);
    {
        /* second-order profile: rate limit gamma_slew, acceleration limit gamma_acc, braking
         * distance respected so the reference arrives without overshoot */
        float vmax = p->gamma_slew_dps * VP_FW_DEG / rpc;                           /* counts/s */
        float amax = p->gamma_acc_dps2 * VP_FW_DEG / rpc;                           /* counts/s^2 */
        float d = (float)wrap_i64(fw->gamma_tgt_q16 - fw->gamma_ref_q16, cq) / Q16; /* counts */
        float v = fw->gamma_rate;
        float v_des = sqrtf(2.0f * amax * fabsf(d) * 0.98f);
        v_des = (v_des > vmax ? vmax : v_des) * (d >= 0.0f ? 1.0f : -1.0f);
        float v_new = v + clampf(v_des - v, -amax * dt, amax * dt);
        int64_t stepq = q16_of_counts(v_new * dt);
        int64_t dq = wrap_i64(fw->gamma_tgt_q16 - fw->gamma_ref_q16, cq);
        if ((dq >= 0 && stepq >= dq) || (dq <= 0 && stepq <= dq) ||
            (fabsf(d) < 0.5f && fabsf(v_new) <= amax * dt)) {
            stepq = dq;
            v_new = 0.0f;
        }
        fw->gamma_ref_q16 = wrap_i64(fw->gamma_ref_q16 + stepq, cq);
        fw->gamma_acc = (v_new - v) / dt * rpc;
        fw->gamma_rate = v_new;
        if (stepq != 0) {
            fw->t_gamma_moved = fw->t_now;
        }
    }
    /* errors in rad */
    int64_t p3q = pos_of(fw, VP_FW_CH3) * 65536;
    int64_t e3q = fw->theta_v_q16 - p3q;
    int64_t emax = q16_of_counts(p->master_emax / rpc);
    if (e3q > emax) { /* anti-windup of the master's integrated speed error */
        fw->theta_v_q16 = p3q + emax;
        e3q = emax;
    } else if (e3q < -emax) {
        fw->theta_v_q16 = p3q - emax;
        e3q = -emax;
    }
    float e[2];
    e[VP_FW_CH3] = (float)e3q / Q16 * rpc;
    e[VP_FW_CH2] =
        (float)wrap_i64(fw->gamma_ref_q16 - ((int64_t)fw->gamma_counts * 65536), cq) / Q16 * rpc;
    if (p->ctl_mode == VP_FW_CTL_BASELINE) {
        /* slave follows the virtual master angle + gamma_ref, not the measured master */
        int64_t r2 = fw->theta_v_q16 + fw->gamma_ref_q16;
        e[VP_FW_CH2] = (float)wrap_i64(r2 - (pos_of(fw, VP_FW_CH2) * 65536), cq) / Q16 * rpc;
    }
    fw->gamma_err =
        (float)wrap_i64(fw->gamma_ref_q16 - ((int64_t)fw->gamma_counts * 65536), cq) / Q16 * rpc;
    /* slip guard: a large error outside LOCKED (START with the cranks at different speeds, a
     * drive that could not follow) means the slave has slipped. The wrapped error would flip
     * sign at 180 deg and the loop would push the wrong way (a slip limit cycle, or overspeed):
     * restart the reference from the measured gamma instead, so the error stays small and the
     * rate term pulls the slave to the master's speed; the profile then brings gamma home. */
    if (p->ctl_mode == VP_FW_CTL_PHASE && fw->state != VP_ST_LOCKED &&
        fabsf(fw->gamma_err) > p->slip_reseed_deg * VP_FW_DEG) {
        fw->gamma_ref_q16 = (int64_t)fw->gamma_counts * 65536;
        fw->gamma_rate = 0.0f;
        fw->gamma_acc = 0.0f;
        fw->t_gamma_moved = fw->t_now;
        fw->integ = 0.0f;
        fw->gamma_err = 0.0f;
        e[VP_FW_CH2] = 0.0f;
        fw->e_prev[VP_FW_CH2] = 0.0f;
        fw->slip_reseeds++;
    }
    if (!fw->loop_init) {
        fw->e_prev[0] = e[0];
        fw->e_prev[1] = e[1];
        fw->loop_init = true;
    }
    const float de[2] = {(e[0] - fw->e_prev[0]) / el, (e[1] - fw->e_prev[1]) / el};
    fw->e_prev[0] = e[0];
    fw->e_prev[1] = e[1];
    float tmax = p->tau_max;
    float acc_ff = p->model_J * alpha_ref;
    if (p->ctl_mode == VP_FW_CTL_BASELINE) {
        for (int ch = 0; ch < 2; ch++) {
            float u = p->phase_kp * e[ch] + p->phase_kd * de[ch] + fw->base_integ[ch];
            float t = u + acc_ff;
            /* conditional integration (anti-windup) */
            if (!((t >= tmax && e[ch] > 0.0f) || (t <= -tmax && e[ch] < 0.0f))) {
                fw->base_integ[ch] = clampf(fw->base_integ[ch] + p->phase_ki * e[ch] * el,
                                            -p->phase_ilim, p->phase_ilim);
            }
            fw->u_fb[ch] = u;
            fw->u_ff[ch] = 0.0f;
            fw->tau[ch] = clampf(t, -tmax, tmax);
        }
        return;
    }
    /* master: speed PI (the I term is the stiffness on the virtual angle) */
    fw->u_fb[VP_FW_CH3] = p->master_ki * e[VP_FW_CH3] + p->master_kp * de[VP_FW_CH3];
    /* slave: PID on the gamma error */
    float eg = e[VP_FW_CH2];
    fw->u_fb[VP_FW_CH2] = p->phase_kp * eg + p->phase_kd * de[VP_FW_CH2] + fw->integ;
    /* harmonic feedforward at each crank's own angle */
    float wabs = fabsf(fw->omega[VP_FW_CH3]);
    bool adapt = p->afc_mu > 0.0f && wabs >= p->afc_min_omega &&
                 (uint32_t)(fw->t_now - fw->t_gamma_moved) >= p->afc_hold_us;
    for (int ch = 0; ch < 2; ch++) {
        float ph = (float)mod_i64(pos_of(fw, ch), (int64_t)p->counts_per_rev) * rpc;
        float ck[VP_FW_NH], sk[VP_FW_NH];
        ck[0] = cosf(ph);
        sk[0] = sinf(ph);
        for (int k = 1; k < VP_FW_NH; k++) {
            ck[k] = ck[k - 1] * ck[0] - sk[k - 1] * sk[0];
            sk[k] = sk[k - 1] * ck[0] + ck[k - 1] * sk[0];
        }
        vp_fw_afc_t *a = &fw->afc[ch];
        if (adapt && fabsf(wabs - a->g_omega) > 0.02f * wabs) {
            vp_fw_afc_update_comp(a, p, ch, wabs);
        }
        afc_eval(fw, ch, ck, sk, adapt);
    }
    float t3 = fw->u_fb[VP_FW_CH3] + fw->u_ff[VP_FW_CH3] + acc_ff;
    fw->tau[VP_FW_CH3] = clampf(t3, -tmax, tmax);
    /* cross-coupling: the part of the master torque that accelerates the master (its feedback
     * and reference acceleration, not its own load compensation) drives the slave too */
    float couple = p->couple_ff * (fw->u_fb[VP_FW_CH3] + acc_ff) + p->model_J * fw->gamma_acc;
    float t2 = fw->u_fb[VP_FW_CH2] + fw->u_ff[VP_FW_CH2] + couple;
    if (!((t2 >= tmax && eg > 0.0f) || (t2 <= -tmax && eg < 0.0f))) {
        fw->integ = clampf(fw->integ + p->phase_ki * eg * el, -p->phase_ilim, p->phase_ilim);
    }
    fw->tau[VP_FW_CH2] = clampf(t2, -tmax, tmax);
}

static void supervise_tick(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    if (fw->state != VP_ST_BOOT) {
        if (!fw->enc_fresh && (uint32_t)(now - fw->t_enc) > p->sensor_timeout_us) {
            enter_fault(fw, VP_FLT_SENSOR_TIMEOUT);
        }
        if (p->acc_timeout_us > 0u && fw->acc_expected &&
            (uint32_t)(now - fw->t_acc) > p->acc_timeout_us) {
            enter_fault(fw, VP_FLT_SENSOR_TIMEOUT);
        }
    }
    if (fw->enc_fresh && (fw->enc.flags & (VP_ENC_F_FAULT2 | VP_ENC_F_FAULT3))) {
        enter_fault(fw, VP_FLT_ENCODER);
    }
    if (fabsf(fw->omega[0]) > p->overspeed || fabsf(fw->omega[1]) > p->overspeed) {
        enter_fault(fw, VP_FLT_OVERSPEED);
    }
    float gerr = fabsf(fw->gamma_err) / VP_FW_DEG;
    if (fw->state == VP_ST_LOCKED) {
        if (gerr > p->lock_lost_deg) {
            if (!fw->out_tol) {
                fw->out_tol = true;
                fw->t_out_tol = now;
            } else if ((uint32_t)(now - fw->t_out_tol) >= p->lock_lost_us) {
                enter_fault(fw, VP_FLT_LOCK_LOST);
            }
        } else {
            fw->out_tol = false;
        }
    }
    /* a spin-up that does not converge (torque limit, a trapped resonance, a slip cycle) must
     * not run the drives at their limit for ever */
    if (fw->state == VP_ST_SPINUP && p->spinup_timeout_us > 0u &&
        (uint32_t)(now - fw->t_spinup) >= p->spinup_timeout_us) {
        enter_fault(fw, VP_FLT_LOCK_LOST);
    }
    if (fw->state == VP_ST_SPINUP) {
        bool ok = fw->omega_ramp == fw->omega_target &&
                  fabsf(fw->omega[VP_FW_CH3] - fw->omega_target) <= p->omega_tol &&
                  fw->gamma_ref_q16 == fw->gamma_tgt_q16 && gerr <= p->lock_tol_deg;
        if (!ok) {
            fw->in_tol = false;
        } else if (!fw->in_tol) {
            fw->in_tol = true;
            fw->t_in_tol = now;
        } else if ((uint32_t)(now - fw->t_in_tol) >= p->lock_time_us) {
            set_state(fw, VP_ST_LOCKED);
        }
    }
    if (fw->state == VP_ST_STOPPING && fw->omega_ramp == 0.0f &&
        fabsf(fw->omega[0]) < p->stop_omega && fabsf(fw->omega[1]) < p->stop_omega) {
        set_state(fw, VP_ST_IDLE);
    }
}

static void tick(vp_fw_t *fw)
{
    fw->ticks++;
    if (fw->enc_fresh) {
        /* ticks since the last sample (time from the SYNC counter): a lost or late sample is
         * bridged by PLL prediction, so the next one is not read as a speed spike */
        uint32_t n = 1u;
        if (fw->est[0].valid && fw->est[1].valid && fw->p.io_period_us > 0u) {
            n = ((uint32_t)(fw->t_now - fw->t_enc) + fw->p.io_period_us / 2u) / fw->p.io_period_us;
            if (n < 1u) {
                n = 1u;
            }
            if (n > 64u) { /* far too long: start again (supervision faults long before) */
                vp_fw_est_reset(&fw->est[0]);
                vp_fw_est_reset(&fw->est[1]);
                n = 1u;
            }
        }
        fw->enc_lost += n - 1u;
        fw->n_elapsed = n;
        fw->t_enc = fw->t_now;
        bool jump = false;
        for (int ch = 0; ch < 2; ch++) {
            for (uint32_t k = 1u; k < n; k++) {
                vp_fw_est_predict(&fw->est[ch], fw->dt);
            }
            if (vp_fw_est_update(&fw->est[ch], fw->enc.count[ch], fw->p.count_bits, fw->pll_kp,
                                 fw->pll_ki, fw->dt, fw->enc_max_step * n)) {
                fw->enc_jumps++;
                jump = true;
            }
            fw->omega[ch] = fw->est[ch].vel * fw->rad_per_count;
        }
        /* a jump is not crank motion: with the drives on it is an encoder fault, otherwise the
         * estimators have simply been re-seeded on the new counts */
        if (jump && fw->enabled) {
            enter_fault(fw, VP_FLT_ENCODER);
        }
        fw->gamma_counts = (int32_t)wrap_i64(pos_of(fw, VP_FW_CH2) - pos_of(fw, VP_FW_CH3),
                                             (int64_t)fw->p.counts_per_rev);
        if (fw->state == VP_ST_BOOT) {
            set_state(fw, VP_ST_IDLE);
        }
        if (fw->acc_fresh) {
            fw->t_acc = fw->t_now;
            float ph3 = (float)mod_i64(pos_of(fw, VP_FW_CH3), (int64_t)fw->p.counts_per_rev) *
                        fw->rad_per_count;
            orbit_sample(fw, ph3);
        }
        if (running(fw)) {
            control(fw);
        }
        orbit_loop(fw);
    } else if (fw->acc_fresh) {
        fw->t_acc = fw->t_now;
    }
    supervise_tick(fw);
}

static void supervise_step(vp_fw_t *fw)
{
    const vp_fw_params_t *p = &fw->p;
    uint32_t now = fw->t_now;
    if (fw->state == VP_ST_BOOT || fw->state == VP_ST_FAULT) {
        return;
    }
    if (fw->have_sync && (uint32_t)(now - fw->t_sync) > p->sync_timeout_us) {
        enter_fault(fw, VP_FLT_SYNC_TIMEOUT);
    }
    if (fw->have_hb && (uint32_t)(now - fw->t_hb) > p->hb_timeout_us) {
        enter_fault(fw, VP_FLT_PLANT_HB);
    }
    if ((uint32_t)(now - fw->t_e2e_window) >= p->e2e_window_us) {
        uint32_t rej = vp_rx_stats_rejected(&fw->rx) - fw->rx.bad_id;
        if (rej - fw->rej_at_window > p->e2e_max_rej) {
            enter_fault(fw, VP_FLT_E2E_RATE);
        }
        fw->rej_at_window = rej;
        fw->t_e2e_window = now;
    }
}

static bool due(uint32_t now, uint32_t *next, uint32_t period)
{
    if ((int32_t)(now - *next) < 0) {
        return false;
    }
    *next += period;
    if ((int32_t)(now - *next) >= 0) {
        *next = now + period;
    }
    return true;
}

static uint16_t emcy_code(uint8_t fault)
{
    switch (fault) {
    case VP_FLT_SYNC_TIMEOUT:
    case VP_FLT_SENSOR_TIMEOUT:
        return VP_EMCY_COMM;
    case VP_FLT_E2E_RATE:
        return VP_EMCY_PROTOCOL;
    case VP_FLT_PLANT_HB:
        return VP_EMCY_HEARTBEAT;
    default:
        return VP_EMCY_DEVICE;
    }
}

size_t vp_fw_step(vp_fw_t *fw, uint32_t now_us, const vp_can_frame_t *rx, size_t nrx,
                  vp_can_frame_t *tx, size_t cap)
{
    txq_t q = {tx, cap, 0u, 0u};
    vp_can_frame_t f;
    fw->t_now = now_us;
    if (!fw->booted) {
        vp_hb_t hb = {VP_NODE_FW, VP_NMT_BOOTUP};
        vp_encode_hb(&hb, &f);
        push(fw, &q, &f);
        fw->booted = true;
        fw->t_hb_tx = now_us + VP_PERIOD_HB_US;
        fw->t_status = now_us;
        fw->t_orbit = now_us;
        reset_supervision_clocks(fw);
    }
    /* one slot is kept for TORQUE as soon as a SYNC is among the frames */
    for (size_t i = 0; i < nrx; i++) {
        if (rx[i].id == VP_ID_SYNC) {
            q.reserve = 1u;
        }
    }
    for (size_t i = 0; i < nrx; i++) {
        rx_frame(fw, &rx[i], &q);
    }
    if (fw->sync_pending) {
        tick(fw);
    }
    supervise_step(fw);

    if (fw->emcy_pending) {
        vp_emcy_t em = {VP_NODE_FW, emcy_code(fw->fault), 0x11u, fw->fault, (uint32_t)fw->faults};
        vp_encode_emcy(&em, &f);
        push(fw, &q, &f);
        fw->emcy_pending = false;
    }
    if (due(now_us, &fw->t_hb_tx, VP_PERIOD_HB_US)) {
        vp_hb_t hb = {VP_NODE_FW, VP_NMT_OPERATIONAL};
        vp_encode_hb(&hb, &f);
        push(fw, &q, &f);
    }
    if (due(now_us, &fw->t_status, VP_PERIOD_STATUS_US)) {
        vp_status_t st;
        st.state = fw->state;
        st.fault = fw->fault;
        st.gamma_cdeg = vp_sat_i16(vp_fw_gamma_deg(fw) * 100.0f);
        st.omega_crads = vp_sat_i16(fw->omega[VP_FW_CH3] * 100.0f);
        st.counter = fw->ctr_status;
        st.flags = fw->enabled ? VP_STATUS_F_ENABLED : 0u;
        fw->ctr_status = (uint8_t)((fw->ctr_status + 1u) & 0x0Fu);
        vp_encode_status(&st, &f);
        push(fw, &q, &f);
    }
    if (due(now_us, &fw->t_orbit, VP_PERIOD_ORBIT_US)) {
        vp_orbit_t ob;
        ob.x_um = vp_sat_u16(fw->orbit.x_um);
        ob.y_um = vp_sat_u16(fw->orbit.y_um);
        ob.delta_cdeg = vp_sat_i16(fw->orbit.delta_deg * 100.0f);
        ob.counter = fw->ctr_orbit;
        ob.flags = fw->orbit.valid ? VP_ORBIT_F_VALID : 0u;
        fw->ctr_orbit = (uint8_t)((fw->ctr_orbit + 1u) & 0x0Fu);
        vp_encode_orbit(&ob, &f);
        push(fw, &q, &f);
        vp_loop_t lp;
        lp.gamma_ref_cdeg = vp_sat_i16(vp_fw_gamma_ref_deg(fw) * 100.0f);
        lp.gamma_err_mdeg = vp_sat_i16(vp_fw_gamma_err_deg(fw) * 1000.0f);
        lp.faults = fw->faults;
        lp.counter = fw->ctr_loop;
        lp.flags = 0u;
        if (fw->mode == VP_MODE_ORBIT) {
            lp.flags = (uint8_t)(VP_LOOP_F_ORBIT | (fw->orbit_reached ? VP_LOOP_F_ORBIT_OK : 0u) |
                                 (fw->orbit_sat ? VP_LOOP_F_ORBIT_SAT : 0u));
        }
        fw->ctr_loop = (uint8_t)((fw->ctr_loop + 1u) & 0x0Fu);
        vp_encode_loop(&lp, &f);
        push(fw, &q, &f);
    }
    if (fw->sync_pending) {
        vp_torque_t t;
        bool en = fw->enabled && fw->state != VP_ST_FAULT;
        t.cnm[0] = en ? vp_sat_i16(fw->tau[0] / VP_TORQUE_LSB_NM) : 0;
        t.cnm[1] = en ? vp_sat_i16(fw->tau[1] / VP_TORQUE_LSB_NM) : 0;
        t.counter = fw->sync_counter;
        t.flags = en ? (uint8_t)(VP_TQ_F_EN2 | VP_TQ_F_EN3) : 0u;
        vp_encode_torque(&t, &f);
        q.reserve = 0u;
        push(fw, &q, &f);
        fw->sync_pending = false;
    }
    return q.n;
}
