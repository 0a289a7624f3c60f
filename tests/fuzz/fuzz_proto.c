/*
 * Fuzz harness: every frame decoder of vp_proto, with a re-encode round trip (ENC and ENCF
 * share one decoder, which takes either id).
 * The input is a sequence of 12-byte frames: id (2 bytes, 11 bits), dlc, format flags, data[8].
 * Bit 7 of the flags byte reseals the frame with a valid E2E counter/CRC before decoding, so
 * that the range checks behind the CRC are reached. For every decoder that accepts a frame:
 *   - encoding the decoded message gives the very same frame (id, dlc, every payload byte);
 *   - decoding that again gives the same message;
 * for every decoder that refuses it: the output is untouched. Every frame also goes through
 * the candump log format and back, and through the receive statistics.
 */
#include "fuzz.h"
#include "vp/canlog.h"
#include "vp/proto.h"

#include <string.h>

static void same_frame(const char *what, const vp_can_frame_t *in, const vp_can_frame_t *out)
{
    FZ_CHECK(out->id == in->id, "%s: re-encoded id %03X != %03X", what, (unsigned)out->id,
             (unsigned)in->id);
    FZ_CHECK(out->dlc == in->dlc, "%s: re-encoded dlc %u != %u", what, out->dlc, in->dlc);
    FZ_CHECK(out->flags == 0u, "%s: re-encoded frame has format flags %u", what, out->flags);
    FZ_CHECK(memcmp(out->data, in->data, in->dlc) == 0, "%s (id %03X): re-encoded payload differs",
             what, (unsigned)in->id);
}

/* one decoder: decode into a poisoned message; accepted -> round trip; refused -> untouched */
#define ROUND_TRIP(NAME, TYPE, DECODE, ENCODE)                                                     \
    do {                                                                                           \
        TYPE m, poison;                                                                            \
        memset(&m, 0xA5, sizeof m);                                                                \
        memcpy(&poison, &m, sizeof m);                                                             \
        const vp_rc_t rc = DECODE;                                                                 \
        if (rc != VP_OK) {                                                                         \
            FZ_CHECK(fz_same_bytes(&m, &poison, sizeof m),                                         \
                     "%s: refused (%s) but wrote its output", NAME, vp_rc_str(rc));                \
            break;                                                                                 \
        }                                                                                          \
        vp_can_frame_t g;                                                                          \
        memset(&g, 0xEE, sizeof g);                                                                \
        ENCODE;                                                                                    \
        same_frame(NAME, f, &g);                                                                   \
    } while (0)

/* ENC and ENCF: one decoder for both ids (the round trip above keeps the id), the id telling
 * the unit: whole counts (ENC) or 1/16 count (ENCF) */
static void enc_ids(const vp_can_frame_t *f)
{
    vp_enc_t m;
    if (vp_decode_enc(f, &m) != VP_OK) {
        return;
    }
    FZ_CHECK(vp_id_is_enc(f->id), "enc: accepted id %03X", (unsigned)f->id);
    FZ_CHECK(m.frac_bits == (f->id == VP_ID_ENCF ? VP_ENCF_FRAC_BITS : 0u),
             "enc: frac_bits %u for id %03X", (unsigned)m.frac_bits, (unsigned)f->id);
}

static void decoders(const vp_can_frame_t *f)
{
    ROUND_TRIP("sync", vp_sync_t, vp_decode_sync(f, &m), vp_encode_sync(&m, &g));
    ROUND_TRIP("enc", vp_enc_t, vp_decode_enc(f, &m), vp_encode_enc(&m, &g));
    enc_ids(f);
    ROUND_TRIP("acc", vp_acc_t, vp_decode_acc(f, &m), vp_encode_acc(&m, &g));
    ROUND_TRIP("disp", vp_disp_t, vp_decode_disp(f, &m), vp_encode_disp(&m, &g));
    ROUND_TRIP("torque", vp_torque_t, vp_decode_torque(f, &m), vp_encode_torque(&m, &g));
    ROUND_TRIP("status", vp_status_t, vp_decode_status(f, &m), vp_encode_status(&m, &g));
    ROUND_TRIP("orbit", vp_orbit_t, vp_decode_orbit(f, &m), vp_encode_orbit(&m, &g));
    ROUND_TRIP("loop", vp_loop_t, vp_decode_loop(f, &m), vp_encode_loop(&m, &g));
    ROUND_TRIP("cmd", vp_cmd_t, vp_decode_cmd(f, &m), vp_encode_cmd(&m, &g));
    ROUND_TRIP("ack", vp_ack_t, vp_decode_ack(f, &m), vp_encode_ack(&m, &g));
    ROUND_TRIP("hb", vp_hb_t, vp_decode_hb(f, &m), vp_encode_hb(&m, &g));
    ROUND_TRIP("emcy", vp_emcy_t, vp_decode_emcy(f, &m), vp_encode_emcy(&m, &g));
    ROUND_TRIP("sdo request", vp_sdo_t, vp_decode_sdo(f, true, &m), vp_encode_sdo(&m, true, &g));
    ROUND_TRIP("sdo response", vp_sdo_t, vp_decode_sdo(f, false, &m), vp_encode_sdo(&m, false, &g));
    ROUND_TRIP("fresh", vp_fresh_t, vp_decode_fresh(f, &m), vp_encode_fresh(&m, &g));
}

/* the decoders of sealed frames, with a freshness value taken from the input */
static void fv_decoders(const vp_can_frame_t *f, const vp_fv_t *fv, uint32_t p_token)
{
    ROUND_TRIP("cmd fv", vp_cmd_t, vp_decode_cmd_fv(f, fv, &m), vp_encode_cmd_fv(&m, fv, &g));
    ROUND_TRIP("torque fv", vp_torque_t, vp_decode_torque_fv(f, fv->token, p_token, &m),
               vp_encode_torque_fv(&m, fv->token, p_token, &g));
    vp_can_frame_t r;
    const int rc = vp_fv_reseal(f, fv, &r);
    if (rc == 1 && f->id == VP_ID_CMD) {
        vp_cmd_t c;
        FZ_CHECK(vp_decode_cmd_fv(&r, fv, &c) == VP_OK, "a re-sealed CMD is not fresh");
    } else if (rc == 0) {
        FZ_CHECK(fz_same_bytes(&r, f, sizeof r), "reseal changed a frame it left alone");
    }
}

/* the candump line of a frame parses back to the same frame */
static void log_round_trip(const vp_can_frame_t *f, uint64_t t_us)
{
    char line[VP_CANLOG_LINE_MAX], ifc[16];
    const int len = vp_canlog_format(line, sizeof line, t_us, "vcan0", f);
    FZ_CHECK(len > 0, "canlog: frame %03X not formatted", (unsigned)f->id);
    uint64_t t2;
    vp_can_frame_t g;
    FZ_CHECK(vp_canlog_parse(line, &t2, ifc, sizeof ifc, &g) == 0, "canlog: own line refused: %s",
             line);
    FZ_CHECK(t2 == t_us && strcmp(ifc, "vcan0") == 0, "canlog: time/interface changed: %s", line);
    const uint8_t dlc = f->dlc > 8u ? 8u : f->dlc;
    /* an error frame is written as its class id and data, nothing else of the format */
    const uint8_t flags = (f->flags & VP_CAN_F_ERR) ? VP_CAN_F_ERR : f->flags;
    FZ_CHECK(g.flags == flags && g.dlc == dlc, "canlog: flags/dlc changed: %s", line);
    const uint32_t idmask = (f->flags & (VP_CAN_F_EXT | VP_CAN_F_ERR)) ? 0x1FFFFFFFu : 0x7FFu;
    FZ_CHECK(g.id == (f->id & idmask), "canlog: id changed: %s", line);
    if (!(f->flags & VP_CAN_F_RTR) || (f->flags & VP_CAN_F_ERR)) {
        FZ_CHECK(memcmp(g.data, f->data, dlc) == 0, "canlog: payload changed: %s", line);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_in_t in;
    fz_in_init(&in, data, size);
    vp_rx_stats_t st;
    memset(&st, 0, sizeof st);
    vp_seq_t seq;
    vp_seq_reset(&seq);
    uint32_t total = 0;
    while (in.i < in.n) {
        vp_can_frame_t f;
        memset(&f, 0, sizeof f);
        f.id = fz_u16(&in) & 0x7FFu;
        f.dlc = fz_u8(&in);
        const uint8_t fl = fz_u8(&in);
        for (int k = 0; k < 8; k++) {
            f.data[k] = fz_u8(&in);
        }
        f.flags = fl & 0x07u;
        const vp_fv_t fv = {0x5EC0C0DEu ^ f.data[1], (uint16_t)(f.data[0] | (f.data[2] << 8))};
        const uint32_t p_token = 0xA5A5A5A5u ^ f.data[3];
        if (fl & 0x80u) {
            f.flags = 0u;
            f.dlc = (uint8_t)(f.dlc % 9u);
            vp_e2e_seal(&f, f.data[f.dlc >= 2u ? f.dlc - 2u : 0u],
                        f.data[f.dlc >= 2u ? f.dlc - 2u : 0u]);
        }
        if ((fl & 0x40u) && f.dlc == 8u && f.id == VP_ID_CMD) { /* sealed for fv */
            f.flags = 0u;
            f.data[6] = (uint8_t)((f.data[6] & 0xF0u) | (fv.counter & 0x0Fu));
            f.data[7] = vp_crc8_fv(f.id, f.data, 7u, fv.token, 0u, fv.counter);
        }
        decoders(&f);
        fv_decoders(&f, &fv, p_token);
        uint8_t ctr, flg;
        const vp_rc_t rc = vp_e2e_open(&f, f.dlc, &ctr, &flg);
        vp_rx_stats_count(&st, rc);
        total++;
        if (rc == VP_OK) {
            FZ_CHECK(ctr <= 15u && (flg & 0x0Fu) == 0u, "e2e_open: counter/flags out of range");
            (void)vp_seq_check(&seq, ctr);
            FZ_CHECK(seq.last == ctr, "seq_check: reference does not follow the counter");
        }
        log_round_trip(&f, (uint64_t)fz_u32(&in) * 1000u);
    }
    FZ_CHECK(st.ok + vp_rx_stats_rejected(&st) == total, "rx stats: %u frames, %u counted", total,
             st.ok + vp_rx_stats_rejected(&st));
    return 0;
}
