/* The controller core against a small plant, with invariants; see fz_loop.h */
#include "fz_loop.h"

#include "fuzz.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FZ_J 0.05
#define FZ_LAG_S 0.001
#define FZ_B 0.15      /* N m s/rad: about 14 N m at 15 Hz, like the machine's mean load */
#define FZ_RIPPLE 20.0 /* N m at 2 omega */
#define FZ_TWO_PI 6.283185307179586

int fz_loop_init(fz_loop_t *L, const vp_fw_params_t *p)
{
    memset(L, 0, sizeof *L);
    if (vp_fw_init(&L->fw, p) != 0) {
        return -1;
    }
    L->cpr = 16384u;
    L->enc0[0] = 1000u;
    L->enc0[1] = 0xFFFF00u; /* wraps the 24-bit counter soon */
    L->phi[0] = 0.3;
    L->acc_gain[0] = L->acc_gain[1] = 1.0;
    L->p_token = vp_fv_token(7u, VP_NODE_PLANT);
    L->trace = getenv("FZ_TRACE") != NULL; /* one line per tick on stderr */
    return 0;
}

void fz_loop_add(fz_loop_t *L, const vp_can_frame_t *f)
{
    if (L->nextra < FZ_EXTRA_MAX) {
        L->extra[L->nextra++] = *f;
    }
}

void fz_loop_cmd(fz_loop_t *L, uint8_t cmd, uint8_t flags, uint8_t mode, int16_t omega_crads,
                 int16_t gamma_cdeg)
{
    vp_cmd_t c = {cmd, mode, omega_crads, gamma_cdeg, L->cmd_ctr, flags};
    L->cmd_ctr = (uint8_t)((L->cmd_ctr + 1u) & 0x0Fu);
    vp_can_frame_t f;
    vp_encode_cmd_fv(&c, &L->tool_fv, &f);
    fz_loop_add(L, &f);
}

void fz_loop_sdo(fz_loop_t *L, uint8_t cs, uint16_t index, uint8_t sub, uint32_t data)
{
    vp_sdo_t s = {VP_NODE_FW, cs, index, sub, data};
    vp_can_frame_t f;
    if ((cs & 0xE0u) == 0x20u && sub == 0u) {
        vp_encode_sdo_fv(&s, &L->tool_fv, &f);
    } else {
        vp_encode_sdo(&s, true, &f);
    }
    fz_loop_add(L, &f);
}

/* the 24-bit field: the count (ENC), or the count in 1/16 with the place within it (ENCF) */
static uint32_t enc_count(const fz_loop_t *L, int ch)
{
    const double x = L->phi[ch] * (double)L->cpr / FZ_TWO_PI;
    const double c = floor(x);
    const int64_t ci = (int64_t)c + (int64_t)L->enc0[ch];
    if (L->enc_plain) {
        return (uint32_t)((uint64_t)ci & 0xFFFFFFu);
    }
    const uint64_t sixteenth = (uint64_t)floor((x - c) * 16.0) & 15u;
    return (uint32_t)((((uint64_t)ci << VP_ENCF_FRAC_BITS) | sixteenth) & 0xFFFFFFu);
}

/* the plant's frames of this tick, then the queued ones */
static size_t plant_frames(fz_loop_t *L, vp_can_frame_t *rx)
{
    size_t n = 0;
    if (L->extra_first) {
        for (size_t i = 0; i < L->nextra; i++) {
            rx[n++] = L->extra[i];
        }
    }
    if (L->tick % 100u == 0u) {
        vp_hb_t hb = {VP_NODE_PLANT, L->tick == 0u ? VP_NMT_BOOTUP : VP_NMT_OPERATIONAL};
        vp_encode_hb(&hb, &rx[n++]);
        vp_fresh_t fr = {VP_NODE_PLANT, L->p_token, (uint16_t)L->bound_token, 0u,
                         L->tick == 0u ? VP_FRESH_F_BOOT : 0u};
        vp_encode_fresh(&fr, &rx[n++]);
    }
    const bool acc = (L->tick & 1u) == 0u;
    vp_sync_t s = {L->sync_ctr, (uint8_t)(VP_SYNC_F_LOCKSTEP | (acc ? VP_SYNC_F_ACC : 0u))};
    if (!L->drop_sync) {
        vp_encode_sync(&s, &rx[n++]);
    }
    if (acc && !L->drop_acc) {
        const double g = 9.80665, r = 0.01;
        vp_acc_t a;
        const double k = -L->w[1] * L->w[1] * r / g / 0.00048828125;
        a.raw[0] = vp_sat_i16((float)(k * L->acc_gain[0] * cos(L->phi[1])));
        a.raw[1] = vp_sat_i16((float)(k * L->acc_gain[1] * sin(L->phi[0])));
        a.counter = L->sync_ctr;
        a.flags = 0;
        vp_encode_acc(&a, &rx[n++]);
    }
    if (!L->drop_enc) {
        vp_enc_t e = {{enc_count(L, 0), enc_count(L, 1)},
                      L->sync_ctr,
                      0,
                      L->enc_plain ? 0u : (uint8_t)VP_ENCF_FRAC_BITS};
        vp_encode_enc(&e, &rx[n]);
        if (L->corrupt_enc) {
            rx[n].data[1] ^= 0x24u;
        }
        n++;
    }
    if (!L->extra_first) {
        for (size_t i = 0; i < L->nextra; i++) {
            rx[n++] = L->extra[i];
        }
    }
    return n;
}

/* what the plant and a tool learn from the controller's frames: its boot token (FRESH), the
 * next command counter (FRESH, ACK) */
static void learn(fz_loop_t *L, const vp_can_frame_t *f)
{
    vp_fresh_t fr;
    vp_ack_t a;
    if (vp_decode_fresh(f, &fr) == VP_OK && fr.node == VP_NODE_FW) {
        FZ_CHECK(L->bound_token == 0u || L->bound_token == fr.token,
                 "the controller changed its boot token %08X -> %08X", L->bound_token, fr.token);
        L->bound_token = fr.token;
        L->tool_fv.token = fr.token;
        L->tool_fv.counter = fr.value;
        L->tool_knows_fv = true;
    } else if (vp_decode_ack(f, &a) == VP_OK && L->tool_knows_fv) {
        /* the low byte of the next counter: the tool's counter follows it */
        L->tool_fv.counter = vp_fv_counter_next(L->tool_fv.counter, a.fv_next);
    }
}

static bool running(uint8_t st)
{
    return st == VP_ST_SPINUP || st == VP_ST_LOCKED || st == VP_ST_STOPPING;
}

/* every frame the core sends passes its own decoder */
static void check_decodes(const fz_loop_t *L, const vp_can_frame_t *f)
{
    union {
        vp_fresh_t fr;
        vp_torque_t t;
        vp_status_t s;
        vp_orbit_t o;
        vp_loop_t l;
        vp_shape_t sh;
        vp_shapeq_t sq;
        vp_ack_t a;
        vp_hb_t h;
        vp_emcy_t e;
        vp_sdo_t d;
    } u;
    vp_rc_t rc;
    switch (f->id) {
    case VP_ID_TORQUE: /* sealed for the plant epoch the core believes in */
        rc = L->fw.legacy ? vp_decode_torque(f, &u.t)
                          : vp_decode_torque_fv(f, L->bound_token, L->fw.plant_token, &u.t);
        break;
    case VP_ID_FRESH(VP_NODE_FW):
        rc = vp_decode_fresh(f, &u.fr);
        break;
    case VP_ID_STATUS:
        rc = vp_decode_status(f, &u.s);
        break;
    case VP_ID_ORBIT:
        rc = vp_decode_orbit(f, &u.o);
        break;
    case VP_ID_LOOP:
        rc = vp_decode_loop(f, &u.l);
        break;
    case VP_ID_SHAPE:
        rc = vp_decode_shape(f, &u.sh);
        break;
    case VP_ID_SHAPEQ:
        rc = vp_decode_shapeq(f, &u.sq);
        break;
    case VP_ID_ACK:
        rc = vp_decode_ack(f, &u.a);
        break;
    case VP_ID_HB(VP_NODE_FW):
        rc = vp_decode_hb(f, &u.h);
        break;
    case VP_ID_EMCY(VP_NODE_FW):
        rc = vp_decode_emcy(f, &u.e);
        break;
    case VP_ID_SDO_TX(VP_NODE_FW):
        rc = vp_decode_sdo(f, false, &u.d);
        break;
    default:
        fz_fail("core sent a frame with id %03X, not one of its own", (unsigned)f->id);
    }
    FZ_CHECK(rc == VP_OK, "core sent id %03X that its own decoder refuses (%s)", (unsigned)f->id,
             vp_rc_str(rc));
}

static void check_torque(fz_loop_t *L, const vp_can_frame_t *f)
{
    const vp_fw_t *fw = &L->fw;
    vp_torque_t t;
    bool authentic;
    if (L->fw.legacy) {
        authentic = vp_decode_torque(f, &t) == VP_OK;
    } else {
        authentic = vp_decode_torque_fv(f, L->bound_token, L->p_token, &t) == VP_OK;
        (void)vp_decode_torque_fv(f, L->bound_token, L->fw.plant_token, &t);
    }
    const float lim = fw->p.tau_max * 100.0f + 0.5f;
    for (int i = 0; i < 2; i++) {
        FZ_CHECK(fabsf((float)t.cnm[i]) <= lim,
                 "TORQUE %.2f N m on channel %d beyond tau_max %.3g (state %s)", t.cnm[i] * 0.01,
                 i + 2, (double)fw->p.tau_max, vp_state_str(fw->state));
    }
    if (!running(fw->state)) {
        FZ_CHECK(t.cnm[0] == 0 && t.cnm[1] == 0 && (t.flags & (VP_TQ_F_EN2 | VP_TQ_F_EN3)) == 0,
                 "TORQUE %d/%d cNm flags %02X in state %s", t.cnm[0], t.cnm[1], t.flags,
                 vp_state_str(fw->state));
    }
    if (authentic && t.counter == L->sync_ctr) { /* the plant's rule: this tick's answer */
        L->enable_flags = t.flags;
        L->tau_cmd[0] = (t.flags & VP_TQ_F_EN2) ? t.cnm[0] * 0.01 : 0.0;
        L->tau_cmd[1] = (t.flags & VP_TQ_F_EN3) ? t.cnm[1] * 0.01 : 0.0;
        L->last_torque_tick = (uint32_t)L->tick;
    }
    L->torque_frames++;
    L->torque_nonzero += (t.cnm[0] != 0 || t.cnm[1] != 0);
}

static void check_core(const vp_fw_t *fw)
{
    for (int i = 0; i < 2; i++) {
        FZ_CHECK(isfinite(fw->tau[i]) && isfinite(fw->omega[i]),
                 "core state not finite: tau %g omega %g", (double)fw->tau[i],
                 (double)fw->omega[i]);
    }
    FZ_CHECK(isfinite(fw->gamma_err), "gamma error not finite");
    FZ_CHECK(fw->state <= VP_ST_FAULT, "state %u", fw->state);
    FZ_CHECK(running(fw->state) || !fw->enabled, "drives enabled in state %s",
             vp_state_str(fw->state));
}

static void plant_advance(fz_loop_t *L)
{
    if (L->tick - L->last_torque_tick > 20u) { /* drive watchdog */
        L->tau_cmd[0] = L->tau_cmd[1] = 0.0;
    }
    const int sub = 10;
    const double h = 1e-3 / sub;
    for (int k = 0; k < sub; k++) {
        for (int i = 0; i < 2; i++) {
            L->tau_act[i] += (L->tau_cmd[i] - L->tau_act[i]) * (h / FZ_LAG_S);
            const double load = FZ_B * L->w[i] + FZ_RIPPLE * sin(2.0 * L->phi[i]) * (L->w[i] > 1.0);
            L->w[i] += h * (L->tau_act[i] - load) / FZ_J;
            if (L->w[i] > 400.0) { /* a drive's speed limit: keeps the plant bounded */
                L->w[i] = 400.0;
            } else if (L->w[i] < -400.0) {
                L->w[i] = -400.0;
            }
            L->phi[i] += h * L->w[i];
        }
    }
    for (int i = 0; i < 2; i++) {
        if (L->phi[i] > 1e6 || L->phi[i] < -1e6) {
            L->phi[i] = fmod(L->phi[i], FZ_TWO_PI);
        }
    }
}

/* where TORQUE (frame i of n) goes: last, or with tx_torque_first ahead of the higher ids queued
 * after the step's FRESH and boot-up heartbeat (fw_tx.c) */
static bool tx_barrier(const vp_can_frame_t *f)
{
    return f->id == VP_ID_FRESH(VP_NODE_FW) ||
           (f->id == VP_ID_HB(VP_NODE_FW) && f->dlc == 1u && f->data[0] == VP_NMT_BOOTUP);
}

static void check_torque_place(const fz_loop_t *L, const vp_can_frame_t *tx, size_t n, size_t i)
{
    if (L->fw.p.tx_torque_first == 0u) {
        FZ_CHECK(i == n - 1u, "TORQUE is frame %zu of %zu, not the last", i + 1u, n);
        return;
    }
    for (size_t k = i + 1u; k < n; k++) {
        FZ_CHECK(tx[k].id > VP_ID_TORQUE && !tx_barrier(&tx[k]),
                 "frame %zu (0x%03X) of %zu behind TORQUE (frame %zu)", k + 1u, (unsigned)tx[k].id,
                 n, i + 1u);
    }
    FZ_CHECK(i == 0u || tx[i - 1u].id < VP_ID_TORQUE || tx_barrier(&tx[i - 1u]),
             "TORQUE (frame %zu of %zu) behind 0x%03X", i + 1u, n, (unsigned)tx[i - 1u].id);
}

void fz_loop_tick(fz_loop_t *L)
{
    vp_can_frame_t rx[8 + FZ_EXTRA_MAX];
    /* our SYNC is accepted unless it repeats the counter the core saw last (a foreign SYNC of
     * an earlier tick may have taken it) */
    bool expect_torque =
        !L->drop_sync && !(L->fw.seq_sync.valid && L->fw.seq_sync.last == L->sync_ctr);
    for (size_t i = 0; i < L->nextra; i++) {
        expect_torque &= L->extra[i].id != VP_ID_SYNC;
    }
    const size_t nrx = plant_frames(L, rx);
    vp_can_frame_t tx[VP_FW_TX_MAX + 4];
    memset(tx, 0, sizeof tx);
    const size_t n = vp_fw_step(&L->fw, L->now_us, rx, nrx, tx, VP_FW_TX_MAX);
    FZ_CHECK(n <= VP_FW_TX_MAX, "%zu frames from a step with room for %d", n, VP_FW_TX_MAX);
    memcpy(L->tx, tx, n * sizeof tx[0]);
    L->ntx = n;
    size_t ntq = 0;
    for (size_t i = 0; i < n; i++) {
        learn(L, &tx[i]);
        check_decodes(L, &tx[i]);
        if (tx[i].id == VP_ID_TORQUE) {
            ntq++;
            check_torque_place(L, tx, n, i);
            check_torque(L, &tx[i]);
        }
    }
    FZ_CHECK(ntq <= 1u, "%zu TORQUE frames in one step", ntq);
    if (expect_torque) {
        FZ_CHECK(ntq == 1u, "no TORQUE for an intact SYNC in sequence (state %s)",
                 vp_state_str(L->fw.state));
    }
    check_core(&L->fw);
    if (L->trace) {
        fprintf(stderr, "tick %llu state %s tau %.2f %.2f tau_max %.2f w %.1f %.1f ntx %zu\n",
                (unsigned long long)L->tick, vp_state_str(L->fw.state), (double)L->fw.tau[0],
                (double)L->fw.tau[1], (double)L->fw.p.tau_max, L->w[0], L->w[1], n);
    }
    if (running(L->fw.state)) {
        L->running_ticks++;
    }
    if (L->fw.state > L->max_state_seen) {
        L->max_state_seen = L->fw.state;
    }
    plant_advance(L);
    L->sync_ctr = (uint8_t)((L->sync_ctr + 1u) & 0x0Fu);
    L->tick++;
    L->now_us += 1000u;
    L->nextra = 0;
    L->extra_first = false;
    L->drop_sync = L->drop_enc = L->drop_acc = L->corrupt_enc = false;
}
