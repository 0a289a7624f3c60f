/* Unit tests of the vibrophase protocol codec (vp_proto): CRC, E2E, every
 * message's round trip and byte layout, every kind of bad frame, rx stats,
 * names, unit helpers and the bus load. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "vp/proto.h"

static void assert_bytes(const vp_can_frame_t *f, const uint8_t *exp, uint8_t dlc)
{
    assert_int_equal(f->dlc, dlc);
    assert_memory_equal(f->data, exp, dlc);
}

/* ---- CRC ------------------------------------------------------------------ */

static void test_crc_check_value(void **st)
{
    (void)st;
    /* CRC-8/SAE-J1850 catalogue check value: "123456789" -> 0x4B. The id
     * contributes its low byte then its high byte: '1' = 0x31, '2' = 0x32. */
    const uint8_t rest[] = "3456789";
    assert_int_equal(vp_crc8(0x3231u, rest, 7), 0x4B);
}

/* the bitwise definition (polynomial 0x1D, init 0xFF, final xor 0xFF), against the table the
 * codec uses: every id low/high byte value and data of every length 0..8 */
static uint8_t crc8_bitwise(uint32_t id, const uint8_t *data, size_t n)
{
    uint8_t b[10];
    b[0] = (uint8_t)(id & 0xFFu);
    b[1] = (uint8_t)((id >> 8) & 0xFFu);
    memcpy(&b[2], data, n);
    uint8_t crc = 0xFFu;
    for (size_t k = 0; k < n + 2u; k++) {
        crc ^= b[k];
        for (int i = 0; i < 8; i++) {
            crc = (uint8_t)((crc & 0x80u) ? ((unsigned)crc << 1u) ^ 0x1Du : (unsigned)crc << 1u);
        }
    }
    return (uint8_t)(crc ^ 0xFFu);
}

static void test_crc_table_vs_bitwise(void **st)
{
    (void)st;
    uint32_t x = 12345u;
    for (unsigned v = 0; v < 256u; v++) {
        for (size_t n = 0; n <= 8u; n++) {
            uint8_t d[8];
            for (size_t i = 0; i < 8u; i++) {
                x = x * 1103515245u + 12345u;
                d[i] = (uint8_t)(x >> 16);
            }
            d[0] = (uint8_t)v;
            const uint32_t id = (v << 3) & 0x7FFu;
            assert_int_equal(vp_crc8(id, d, n), crc8_bitwise(id, d, n));
            assert_int_equal(vp_crc8(v, d, n), crc8_bitwise(v, d, n));
        }
    }
}

static void test_crc_frame_vectors(void **st)
{
    (void)st;
    /* computed independently (table-driven Python implementation) */
    vp_can_frame_t f;
    vp_encode_sync(&(vp_sync_t){.counter = 0, .flags = 0}, &f);
    assert_bytes(&f, (const uint8_t[]){0x00, 0x31}, 2);
    vp_encode_sync(&(vp_sync_t){.counter = 5, .flags = VP_SYNC_F_ACC}, &f);
    assert_bytes(&f, (const uint8_t[]){0x15, 0x95}, 2);

    vp_encode_enc(&(vp_enc_t){.count = {0x123456u, 0xABCDEFu}, .counter = 7, .flags = 0x30}, &f);
    assert_int_equal(f.id, VP_ID_ENC);
    assert_bytes(&f, (const uint8_t[]){0x56, 0x34, 0x12, 0xEF, 0xCD, 0xAB, 0x37, 0x8C}, 8);

    vp_encode_torque(
        &(vp_torque_t){.cnm = {10000, -10000}, .counter = 10, .flags = VP_TQ_F_EN2 | VP_TQ_F_EN3},
        &f);
    assert_int_equal(f.id, VP_ID_TORQUE);
    assert_bytes(&f, (const uint8_t[]){0x10, 0x27, 0xF0, 0xD8, 0x3A, 0xDA}, 6);
}

static void test_e2e_seal_open(void **st)
{
    (void)st;
    vp_can_frame_t f = {.id = 0x123, .dlc = 4, .flags = 0, .data = {1, 2, 0, 0}};
    vp_e2e_seal(&f, 0x1F, 0xA5); /* counter masked to 4 bits, flags to the high nibble */
    assert_int_equal(f.data[2], 0xAF);
    uint8_t c = 0, fl = 0;
    assert_int_equal(vp_e2e_open(&f, 4, &c, &fl), VP_OK);
    assert_int_equal(c, 0x0F);
    assert_int_equal(fl, 0xA0);
    assert_int_equal(vp_e2e_open(&f, 4, NULL, NULL), VP_OK);
    assert_int_equal(vp_e2e_open(&f, 5, &c, &fl), VP_E_DLC);
    f.data[0] ^= 0x01;
    assert_int_equal(vp_e2e_open(&f, 4, &c, &fl), VP_E_CRC);
    f.data[0] ^= 0x01;
    f.id = 0x124; /* the id is protected too */
    assert_int_equal(vp_e2e_open(&f, 4, &c, &fl), VP_E_CRC);
    f.id = 0x123;
    f.flags = VP_CAN_F_RTR;
    assert_int_equal(vp_e2e_open(&f, 4, &c, &fl), VP_E_FORMAT);
}

/* ---- round trips -------------------------------------------------------------- */

static void test_roundtrip_sync(void **st)
{
    (void)st;
    for (uint8_t c = 0; c < 16; c++) {
        const vp_sync_t in = {.counter = c, .flags = VP_SYNC_F_ACC | VP_SYNC_F_LOCKSTEP};
        vp_sync_t out;
        vp_can_frame_t f;
        vp_encode_sync(&in, &f);
        assert_int_equal(f.id, VP_ID_SYNC);
        assert_int_equal(f.dlc, VP_DLC_SYNC);
        assert_int_equal(f.flags, 0);
        assert_int_equal(vp_decode_sync(&f, &out), VP_OK);
        assert_int_equal(out.counter, c);
        assert_int_equal(out.flags, in.flags);
    }
}

static void test_roundtrip_enc(void **st)
{
    (void)st;
    const uint32_t vals[][2] = {{0, 0}, {1, 0xFFFFFFu}, {0x800000u, 0x7FFFFFu}, {0x123456u, 42}};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        const vp_enc_t in = {.count = {vals[i][0], vals[i][1]},
                             .counter = (uint8_t)i,
                             .flags = VP_ENC_F_INDEX2 | VP_ENC_F_FAULT3};
        vp_enc_t out;
        vp_can_frame_t f;
        vp_encode_enc(&in, &f);
        assert_int_equal(vp_decode_enc(&f, &out), VP_OK);
        assert_int_equal(out.count[0], in.count[0]);
        assert_int_equal(out.count[1], in.count[1]);
        assert_int_equal(out.counter, in.counter);
        assert_int_equal(out.flags, in.flags);
    }
    /* only the low 24 bits of a 32-bit counter travel */
    vp_can_frame_t f;
    vp_enc_t out;
    vp_encode_enc(&(vp_enc_t){.count = {0x12345678u, 0xFF000001u}}, &f);
    assert_int_equal(vp_decode_enc(&f, &out), VP_OK);
    assert_int_equal(out.count[0], 0x345678u);
    assert_int_equal(out.count[1], 0x000001u);
}

static void test_roundtrip_acc_disp_torque(void **st)
{
    (void)st;
    const int16_t vals[][2] = {{0, 0}, {INT16_MIN, INT16_MAX}, {-1, 1}, {12345, -23456}};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        vp_can_frame_t f;
        const vp_acc_t a = {.raw = {vals[i][0], vals[i][1]}, .counter = 15, .flags = VP_ACC_F_SAT};
        vp_acc_t ao;
        vp_encode_acc(&a, &f);
        assert_int_equal(f.id, VP_ID_ACC);
        assert_int_equal(f.dlc, VP_DLC_ACC);
        assert_int_equal(vp_decode_acc(&f, &ao), VP_OK);
        assert_memory_equal(&a, &ao, sizeof a);

        const vp_disp_t d = {.um = {vals[i][0], vals[i][1]}, .counter = 3, .flags = 0};
        vp_disp_t dout;
        vp_encode_disp(&d, &f);
        assert_int_equal(f.id, VP_ID_DISP);
        assert_int_equal(f.dlc, VP_DLC_DISP);
        assert_int_equal(vp_decode_disp(&f, &dout), VP_OK);
        assert_memory_equal(&d, &dout, sizeof d);

        const vp_torque_t t = {.cnm = {vals[i][0], vals[i][1]}, .counter = 9, .flags = VP_TQ_F_EN3};
        vp_torque_t tout;
        vp_encode_torque(&t, &f);
        assert_int_equal(f.id, VP_ID_TORQUE);
        assert_int_equal(vp_decode_torque(&f, &tout), VP_OK);
        assert_memory_equal(&t, &tout, sizeof t);
    }
    vp_can_frame_t f;
    vp_encode_acc(&(vp_acc_t){.raw = {INT16_MIN, -2}, .counter = 1}, &f);
    assert_bytes(&f, (const uint8_t[]){0x00, 0x80, 0xFE, 0xFF, 0x01, f.data[5]}, 6);
}

static void test_roundtrip_status(void **st)
{
    (void)st;
    vp_can_frame_t f;
    for (int s = 0; s <= VP_ST_FAULT; s++) {
        const vp_status_t in = {.state = (uint8_t)s,
                                .fault = (uint8_t)(s + 4u),
                                .gamma_cdeg = (s & 1u) ? 18000 : -18000,
                                .omega_crads = (s & 1u) ? INT16_MAX : INT16_MIN,
                                .counter = (uint8_t)s,
                                .flags = VP_STATUS_F_ENABLED};
        vp_status_t out;
        vp_encode_status(&in, &f);
        assert_int_equal(f.id, VP_ID_STATUS);
        assert_int_equal(f.dlc, VP_DLC_STATUS);
        assert_int_equal(vp_decode_status(&f, &out), VP_OK);
        assert_memory_equal(&in, &out, sizeof in);
    }
    vp_encode_status(&(vp_status_t){.state = 3,
                                    .fault = 0,
                                    .gamma_cdeg = 9000,
                                    .omega_crads = -314,
                                    .counter = 2,
                                    .flags = 0x10},
                     &f);
    assert_bytes(&f, (const uint8_t[]){3, 0, 0x28, 0x23, 0xC6, 0xFE, 0x12, f.data[7]}, 8);
}

static void test_roundtrip_orbit_loop(void **st)
{
    (void)st;
    vp_can_frame_t f;
    const vp_orbit_t o = {
        .x_um = 65535, .y_um = 1, .delta_cdeg = -18000, .counter = 14, .flags = VP_ORBIT_F_VALID};
    vp_orbit_t oo;
    vp_encode_orbit(&o, &f);
    assert_int_equal(f.id, VP_ID_ORBIT);
    assert_int_equal(vp_decode_orbit(&f, &oo), VP_OK);
    assert_memory_equal(&o, &oo, sizeof o);
    assert_bytes(&f, (const uint8_t[]){0xFF, 0xFF, 0x01, 0x00, 0xB0, 0xB9, 0x1E, f.data[7]}, 8);

    const vp_loop_t l = {.gamma_ref_cdeg = 18000,
                         .gamma_err_mdeg = INT16_MIN,
                         .faults = 0x01FF,
                         .counter = 0,
                         .flags = 0};
    vp_loop_t lo;
    vp_encode_loop(&l, &f);
    assert_int_equal(f.id, VP_ID_LOOP);
    assert_int_equal(vp_decode_loop(&f, &lo), VP_OK);
    assert_memory_equal(&l, &lo, sizeof l);
    assert_bytes(&f, (const uint8_t[]){0x50, 0x46, 0x00, 0x80, 0xFF, 0x01, 0x00, f.data[7]}, 8);
}

static void test_roundtrip_shape(void **st)
{
    (void)st;
    vp_can_frame_t f;
    const vp_shape_t a = {.major_um = 8100,
                          .minor_um = 8000,
                          .orient_cdeg = 9000,
                          .counter = 3,
                          .flags = VP_SHAPE_F_VALID | VP_SHAPE_F_ORIENT};
    vp_shape_t aa;
    vp_encode_shape(&a, &f);
    assert_int_equal(f.id, VP_ID_SHAPE);
    assert_int_equal(vp_decode_shape(&f, &aa), VP_OK);
    assert_memory_equal(&a, &aa, sizeof a);
    assert_bytes(&f, (const uint8_t[]){0xA4, 0x1F, 0x40, 0x1F, 0x28, 0x23, 0x33, f.data[7]}, 8);
    vp_encode_shape(&(vp_shape_t){.major_um = 1, .minor_um = 2}, &f); /* minor > major */
    assert_int_equal(vp_decode_shape(&f, &aa), VP_E_RANGE);
    vp_encode_shape(&(vp_shape_t){.orient_cdeg = -9000}, &f); /* (-90, 90] */
    assert_int_equal(vp_decode_shape(&f, &aa), VP_E_RANGE);
    const vp_shapeq_t q = {.ratio_e4 = 10000,
                           .h2_e4 = 65535,
                           .sense = VP_SENSE_CW,
                           .target = VP_TGT_CIRCLE,
                           .counter = 15,
                           .flags = VP_SHAPEQ_F_RATIO | VP_SHAPEQ_F_BEST};
    vp_shapeq_t qq;
    vp_encode_shapeq(&q, &f);
    assert_int_equal(f.id, VP_ID_SHAPEQ);
    assert_int_equal(vp_decode_shapeq(&f, &qq), VP_OK);
    assert_memory_equal(&q, &qq, sizeof q);
    assert_bytes(&f, (const uint8_t[]){0x10, 0x27, 0xFF, 0xFF, 2, 4, 0x9F, f.data[7]}, 8);
    vp_encode_shapeq(&(vp_shapeq_t){.ratio_e4 = 10001}, &f);
    assert_int_equal(vp_decode_shapeq(&f, &qq), VP_E_RANGE);
    vp_encode_shapeq(&(vp_shapeq_t){.sense = 3}, &f);
    assert_int_equal(vp_decode_shapeq(&f, &qq), VP_E_RANGE);
    vp_encode_shapeq(&(vp_shapeq_t){.target = 5}, &f);
    assert_int_equal(vp_decode_shapeq(&f, &qq), VP_E_RANGE);
}

static void test_roundtrip_cmd(void **st)
{
    (void)st;
    vp_can_frame_t f;
    for (int c = 0; c <= VP_CMD_SET; c++) {
        const vp_cmd_t in = {.cmd = (uint8_t)c,
                             .mode = (uint8_t)(c & 1u),
                             .omega_crads = (int16_t)(c * 1000),
                             .gamma_cdeg = (int16_t)(-4500 * c),
                             .counter = (uint8_t)(c + 11u),
                             .flags = VP_CMD_F_OMEGA | VP_CMD_F_GAMMA | VP_CMD_F_MODE};
        vp_cmd_t out;
        vp_encode_cmd(&in, &f);
        assert_int_equal(f.id, VP_ID_CMD);
        assert_int_equal(vp_decode_cmd(&f, &out), VP_OK);
        assert_memory_equal(&in, &out, sizeof in);
    }
    vp_encode_cmd(&(vp_cmd_t){.cmd = 1, .mode = 0, .omega_crads = 6283, .gamma_cdeg = -9000}, &f);
    assert_bytes(&f, (const uint8_t[]){1, 0, 0x8B, 0x18, 0xD8, 0xDC, 0x00, f.data[7]}, 8);
}

/* field by field: the structure has padding */
static void assert_sdo_equal(const vp_sdo_t *a, const vp_sdo_t *b)
{
    assert_int_equal(a->node, b->node);
    assert_int_equal(a->cs, b->cs);
    assert_int_equal(a->index, b->index);
    assert_int_equal(a->sub, b->sub);
    assert_int_equal(a->data, b->data);
}

static void test_roundtrip_canopen(void **st)
{
    (void)st;
    vp_can_frame_t f;
    const uint8_t states[] = {VP_NMT_BOOTUP, VP_NMT_STOPPED, VP_NMT_OPERATIONAL, VP_NMT_PREOP};
    for (size_t i = 0; i < sizeof states; i++) {
        vp_hb_t out;
        vp_encode_hb(&(vp_hb_t){.node = VP_NODE_FW, .state = states[i]}, &f);
        assert_int_equal(f.id, 0x702);
        assert_int_equal(f.dlc, 1);
        assert_int_equal(f.data[0], states[i]);
        assert_int_equal(vp_decode_hb(&f, &out), VP_OK);
        assert_int_equal(out.node, VP_NODE_FW);
        assert_int_equal(out.state, states[i]);
    }
    vp_hb_t hb;
    vp_encode_hb(&(vp_hb_t){.node = 127, .state = VP_NMT_OPERATIONAL}, &f);
    assert_int_equal(f.id, 0x77F);
    assert_int_equal(vp_decode_hb(&f, &hb), VP_OK);
    assert_int_equal(hb.node, 127);

    const vp_emcy_t e = {.node = VP_NODE_PLANT,
                         .code = VP_EMCY_HEARTBEAT,
                         .reg = 0x11,
                         .vp_fault = VP_FLT_DRIVE_WDG,
                         .info = 0xDEADBEEFu};
    vp_emcy_t eo;
    vp_encode_emcy(&e, &f);
    assert_int_equal(f.id, 0x081);
    assert_bytes(&f, (const uint8_t[]){0x30, 0x81, 0x11, 9, 0xEF, 0xBE, 0xAD, 0xDE}, 8);
    assert_int_equal(vp_decode_emcy(&f, &eo), VP_OK);
    assert_int_equal(eo.node, e.node);
    assert_int_equal(eo.code, e.code);
    assert_int_equal(eo.reg, e.reg);
    assert_int_equal(eo.vp_fault, e.vp_fault);
    assert_int_equal(eo.info, e.info);

    /* TORQUE_LIMIT info: drive, lacked torque 0.1 N m, duration 10 ms; saturating fields */
    vp_tlim_info_t ti = {3, 12.34f, 1.5f}, to;
    uint32_t info = vp_tlim_info_pack(&ti);
    assert_int_equal(info, 3u | (123u << 8) | (150u << 20));
    vp_tlim_info_unpack(info, &to);
    assert_int_equal(to.drive, 3);
    assert_true(fabsf(to.lack_nm - 12.3f) < 1e-4f && fabsf(to.duration_s - 1.5f) < 1e-4f);
    ti = (vp_tlim_info_t){2, 1000.0f, 99.0f};
    assert_int_equal(vp_tlim_info_pack(&ti), 2u | (0xFFFu << 8) | (0xFFFu << 20));
    ti = (vp_tlim_info_t){2, -1.0f, NAN};
    assert_int_equal(vp_tlim_info_pack(&ti), 2u);
    const vp_emcy_t et = {VP_NODE_FW, VP_EMCY_DEVICE, 0x11, VP_FLT_TORQUE_LIMIT, info};
    vp_encode_emcy(&et, &f);
    assert_int_equal(vp_decode_emcy(&f, &eo), VP_OK);
    assert_int_equal(eo.vp_fault, VP_FLT_TORQUE_LIMIT);
    f.data[3] = VP_FLT_LAST + 1; /* beyond the last fault code (DUP_NODE) */
    assert_int_equal(vp_decode_emcy(&f, &eo), VP_E_RANGE);

    const vp_sdo_t s = {.node = VP_NODE_FW,
                        .cs = VP_SDO_CCS_DOWNLOAD,
                        .index = 0x2001,
                        .sub = 3,
                        .data = 0x01020304u};
    vp_sdo_t so;
    vp_encode_sdo(&s, true, &f);
    assert_int_equal(f.id, 0x602);
    assert_bytes(&f, (const uint8_t[]){0x23, 0x01, 0x20, 0x03, 0x04, 0x03, 0x02, 0x01}, 8);
    assert_int_equal(vp_decode_sdo(&f, true, &so), VP_OK);
    assert_sdo_equal(&s, &so);
    assert_int_equal(vp_decode_sdo(&f, false, &so), VP_E_ID); /* a request is no response */
    vp_encode_sdo(&s, false, &f);
    assert_int_equal(f.id, 0x582);
    assert_int_equal(vp_decode_sdo(&f, false, &so), VP_OK);
    assert_sdo_equal(&s, &so);
    assert_int_equal(vp_decode_sdo(&f, true, &so), VP_E_ID);
}

/* ---- bad frames --------------------------------------------------------------------- */

/* decodes any frame with the decoder for its nominal type; used on mutated frames */
typedef vp_rc_t (*decode_fn)(const vp_can_frame_t *f, void *out);

#define DECODER(name, type)                                                                        \
    static vp_rc_t dec_##name(const vp_can_frame_t *f, void *out)                                  \
    {                                                                                              \
        return vp_decode_##name(f, (type *)out);                                                   \
    }
DECODER(sync, vp_sync_t)
DECODER(enc, vp_enc_t)
DECODER(acc, vp_acc_t)
DECODER(disp, vp_disp_t)
DECODER(torque, vp_torque_t)
DECODER(status, vp_status_t)
DECODER(orbit, vp_orbit_t)
DECODER(loop, vp_loop_t)
DECODER(cmd, vp_cmd_t)
DECODER(hb, vp_hb_t)
DECODER(emcy, vp_emcy_t)
static vp_rc_t dec_sdo_rx(const vp_can_frame_t *f, void *out)
{
    return vp_decode_sdo(f, true, (vp_sdo_t *)out);
}

/* decode must fail with `want`, leave *out untouched and be counted */
static void expect_reject(decode_fn fn, const vp_can_frame_t *f, vp_rc_t want, vp_rx_stats_t *stats)
{
    union {
        vp_enc_t enc;
        vp_status_t status;
        vp_emcy_t emcy;
        vp_sdo_t sdo;
        uint8_t bytes[32];
    } out, ref;
    memset(&out, 0xA5, sizeof out);
    memset(&ref, 0xA5, sizeof ref);
    const vp_rc_t rc = fn(f, &out);
    vp_rx_stats_count(stats, rc);
    if (rc != want) {
        fail_msg("id 0x%03X: got %s, want %s", (unsigned)f->id, vp_rc_str(rc), vp_rc_str(want));
    }
    assert_memory_equal(&out, &ref, sizeof out);
}

/* ENCF: ENC from an interpolating input, each field in 1/16 count (frac_bits VP_ENCF_FRAC_BITS):
 * ENC's layout, flags and E2E under id 0x1C1; one encoder and one decoder for both, the id telling
 * the unit */
static void test_roundtrip_encf(void **st)
{
    (void)st;
    /* 0, a place within the count (1234 + 9/16), the top (2^20 - 1/16), a bare sixteenth */
    const uint32_t vals[][2] = {
        {0, 0}, {1234u * 16u + 9u, 0xFFFFFFu}, {0xFFFFFFu, 1}, {0x800000u, 0x00000Fu}};
    const uint8_t flags[] = {0,
                             VP_ENC_F_INDEX2 | VP_ENC_F_INDEX3 | VP_ENC_F_FAULT2 | VP_ENC_F_FAULT3,
                             VP_ENC_F_INDEX2 | VP_ENC_F_FAULT3, VP_ENC_F_INDEX3 | VP_ENC_F_FAULT2};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        const vp_enc_t in = {.count = {vals[i][0], vals[i][1]},
                             .counter = (uint8_t)(i * 5u),
                             .flags = flags[i],
                             .frac_bits = VP_ENCF_FRAC_BITS};
        vp_enc_t out;
        vp_can_frame_t f;
        vp_encode_enc(&in, &f);
        assert_int_equal(f.id, VP_ID_ENCF);
        assert_int_equal(f.dlc, VP_DLC_ENCF);
        assert_int_equal(f.flags, 0);
        assert_true(vp_id_is_enc(f.id));
        memset(&out, 0xA5, sizeof out);
        assert_int_equal(vp_decode_enc(&f, &out), VP_OK);
        assert_int_equal(out.count[0], in.count[0]);
        assert_int_equal(out.count[1], in.count[1]);
        assert_int_equal(out.counter, in.counter);
        assert_int_equal(out.flags, in.flags);
        assert_int_equal(out.frac_bits, VP_ENCF_FRAC_BITS);
    }

    /* the layout is ENC's: the same bytes but for the CRC, which covers the id (CRC computed
     * independently, tests/fuzz/make_seeds.py's crc8): Pos2 bits 0..23, Pos3 24..47, counter
     * 48..51, flags 52..55, CRC 56..63 */
    vp_enc_t m = {.count = {0x123456u, 0xABCDEFu},
                  .counter = 7,
                  .flags = VP_ENC_F_INDEX3 | VP_ENC_F_FAULT2,
                  .frac_bits = 0};
    vp_can_frame_t enc, encf;
    vp_encode_enc(&m, &enc);
    m.frac_bits = VP_ENCF_FRAC_BITS;
    vp_encode_enc(&m, &encf);
    assert_int_equal(enc.id, VP_ID_ENC);
    assert_int_equal(encf.id, VP_ID_ENCF);
    assert_bytes(&enc, (const uint8_t[]){0x56, 0x34, 0x12, 0xEF, 0xCD, 0xAB, 0x67, 0x52}, 8);
    assert_bytes(&encf, (const uint8_t[]){0x56, 0x34, 0x12, 0xEF, 0xCD, 0xAB, 0x67, 0x2A}, 8);
    /* the decoder sets frac_bits from the id: 0x181 whole counts, 0x1C1 sixteenths */
    vp_enc_t out;
    memset(&out, 0xA5, sizeof out);
    assert_int_equal(vp_decode_enc(&enc, &out), VP_OK);
    assert_int_equal(out.frac_bits, 0);
    memset(&out, 0xA5, sizeof out);
    assert_int_equal(vp_decode_enc(&encf, &out), VP_OK);
    assert_int_equal(out.frac_bits, VP_ENCF_FRAC_BITS);
    /* only the low 24 bits travel (ENCF: 20 bits of whole counts and the sixteenth) */
    vp_encode_enc(&(vp_enc_t){.count = {0x12345678u, 0xFF000001u}, .frac_bits = VP_ENCF_FRAC_BITS},
                  &encf);
    assert_int_equal(vp_decode_enc(&encf, &out), VP_OK);
    assert_int_equal(out.count[0], 0x345678u);
    assert_int_equal(out.count[1], 0x000001u);

    /* refused, the output untouched and counted: every bit flipped (CRC), wrong lengths (sealed
     * again, so only the length is wrong), ENCF's bytes under ENC's id and the reverse (the CRC:
     * 1/16 counts are never taken for whole counts), another id, RTR/extended/error frames */
    vp_can_frame_t good, g;
    vp_encode_enc(&(vp_enc_t){.count = {0xFFFFFFu, 1234u * 16u + 9u},
                              .counter = 4,
                              .flags = VP_ENC_F_INDEX2,
                              .frac_bits = VP_ENCF_FRAC_BITS},
                  &good);
    vp_rx_stats_t stats = {0};
    for (uint8_t b = 0; b < good.dlc * 8u; b++) {
        g = good;
        g.data[b / 8u] ^= (uint8_t)(1u << (b % 8u));
        expect_reject(dec_enc, &g, VP_E_CRC, &stats);
    }
    const uint8_t dlcs[] = {0, 1, 5, 6, 7};
    for (size_t k = 0; k < sizeof dlcs; k++) {
        g = good;
        g.dlc = dlcs[k];
        vp_e2e_seal(&g, 4, VP_ENC_F_INDEX2);
        expect_reject(dec_enc, &g, VP_E_DLC, &stats);
    }
    g = good;
    g.id = VP_ID_ENC;
    expect_reject(dec_enc, &g, VP_E_CRC, &stats);
    g = enc;
    g.id = VP_ID_ENCF;
    expect_reject(dec_enc, &g, VP_E_CRC, &stats);
    g = good;
    g.id = VP_ID_ACK; /* 0x1C2, the firmware's TPDO5 */
    vp_e2e_seal(&g, 4, VP_ENC_F_INDEX2);
    expect_reject(dec_enc, &g, VP_E_ID, &stats);
    const uint8_t fl[] = {VP_CAN_F_RTR, VP_CAN_F_EXT, VP_CAN_F_ERR};
    for (size_t k = 0; k < sizeof fl; k++) {
        g = good;
        g.flags = fl[k];
        expect_reject(dec_enc, &g, VP_E_FORMAT, &stats);
    }
    assert_int_equal(stats.ok, 0);
    assert_int_equal(stats.bad_crc, 64 + 2);
    assert_int_equal(stats.bad_dlc, 5);
    assert_int_equal(stats.bad_id, 1);
    assert_int_equal(stats.bad_format, 3);
}

static void test_bad_frames_e2e(void **st)
{
    (void)st;
    vp_can_frame_t good[9];
    vp_encode_sync(&(vp_sync_t){.counter = 1}, &good[0]);
    vp_encode_enc(&(vp_enc_t){.count = {1, 2}, .counter = 1}, &good[1]);
    vp_encode_acc(&(vp_acc_t){.raw = {1, 2}, .counter = 1}, &good[2]);
    vp_encode_disp(&(vp_disp_t){.um = {1, 2}, .counter = 1}, &good[3]);
    vp_encode_torque(&(vp_torque_t){.cnm = {1, 2}, .counter = 1}, &good[4]);
    vp_encode_status(&(vp_status_t){.state = 1, .counter = 1}, &good[5]);
    vp_encode_orbit(&(vp_orbit_t){.x_um = 1, .counter = 1}, &good[6]);
    vp_encode_loop(&(vp_loop_t){.faults = 1, .counter = 1}, &good[7]);
    vp_encode_cmd(&(vp_cmd_t){.cmd = 1, .counter = 1}, &good[8]);
    /* cppcheck-suppress uninitvar ; FP of cppcheck 2.10 on arrays of enum-returning fn ptrs */
    const decode_fn fns[9] = {dec_sync,   dec_enc,   dec_acc,  dec_disp, dec_torque,
                              dec_status, dec_orbit, dec_loop, dec_cmd};
    vp_rx_stats_t stats = {0};
    uint32_t n = 0;
    for (size_t i = 0; i < 9; i++) {
        vp_can_frame_t f;
        /* bad CRC: every single bit of the payload and of the CRC itself */
        for (uint8_t b = 0; b < good[i].dlc * 8u; b++) {
            f = good[i];
            f.data[b / 8u] ^= (uint8_t)(1u << (b % 8u));
            expect_reject(fns[i], &f, VP_E_CRC, &stats);
            n++;
        }
        /* wrong DLC, shorter and longer (CRC recomputed so only the length is wrong) */
        const uint8_t dlcs[] = {0, 1, (uint8_t)(good[i].dlc - 1u), (uint8_t)(good[i].dlc + 1u)};
        for (size_t k = 0; k < sizeof dlcs; k++) {
            if (dlcs[k] > 8u) {
                continue;
            }
            f = good[i];
            f.dlc = dlcs[k];
            vp_e2e_seal(&f, 1, 0);
            expect_reject(fns[i], &f, VP_E_DLC, &stats);
            n++;
        }
        /* unknown / other id, even with a matching CRC */
        f = good[i];
        f.id = 0x7E5;
        vp_e2e_seal(&f, 1, 0);
        expect_reject(fns[i], &f, VP_E_ID, &stats);
        f = good[(i + 1u) % 9u]; /* a different vibrophase frame */
        expect_reject(fns[i], &f, VP_E_ID, &stats);
        n += 2;
        /* RTR, extended, error frames */
        const uint8_t fl[] = {VP_CAN_F_RTR, VP_CAN_F_EXT, VP_CAN_F_ERR};
        for (size_t k = 0; k < sizeof fl; k++) {
            f = good[i];
            f.flags = fl[k];
            expect_reject(fns[i], &f, VP_E_FORMAT, &stats);
            n++;
        }
    }
    assert_int_equal(stats.ok, 0);
    assert_int_equal(vp_rx_stats_rejected(&stats), n);
    assert_true(stats.bad_crc > 0 && stats.bad_dlc > 0 && stats.bad_id == 18 &&
                stats.bad_format == 27);
    assert_int_equal(stats.bad_crc + stats.bad_dlc + stats.bad_id + stats.bad_format, n);
}

static void test_bad_frames_range(void **st)
{
    (void)st;
    vp_rx_stats_t stats = {0};
    vp_can_frame_t f;
    /* the encoders do not validate; a sealed but out-of-range frame has a valid CRC */
    vp_encode_status(&(vp_status_t){.state = 6}, &f);
    expect_reject(dec_status, &f, VP_E_RANGE, &stats);
    vp_encode_status(&(vp_status_t){.state = 0, .fault = 12}, &f);
    expect_reject(dec_status, &f, VP_E_RANGE, &stats);
    vp_encode_status(&(vp_status_t){.gamma_cdeg = 18001}, &f);
    expect_reject(dec_status, &f, VP_E_RANGE, &stats);
    vp_encode_status(&(vp_status_t){.gamma_cdeg = -18001}, &f);
    expect_reject(dec_status, &f, VP_E_RANGE, &stats);
    vp_encode_orbit(&(vp_orbit_t){.delta_cdeg = INT16_MIN}, &f);
    expect_reject(dec_orbit, &f, VP_E_RANGE, &stats);
    vp_encode_loop(&(vp_loop_t){.gamma_ref_cdeg = 18001}, &f);
    expect_reject(dec_loop, &f, VP_E_RANGE, &stats);
    vp_encode_loop(&(vp_loop_t){.faults = 0x0800}, &f); /* no fault code 12 */
    expect_reject(dec_loop, &f, VP_E_RANGE, &stats);
    vp_encode_cmd(&(vp_cmd_t){.cmd = 5}, &f);
    expect_reject(dec_cmd, &f, VP_E_RANGE, &stats);
    vp_encode_cmd(&(vp_cmd_t){.cmd = 0, .mode = 3}, &f);
    expect_reject(dec_cmd, &f, VP_E_RANGE, &stats);
    vp_encode_cmd(&(vp_cmd_t){.cmd = 4, .gamma_cdeg = -18001}, &f);
    expect_reject(dec_cmd, &f, VP_E_RANGE, &stats);
    vp_encode_hb(&(vp_hb_t){.node = 1, .state = 1}, &f);
    expect_reject(dec_hb, &f, VP_E_RANGE, &stats);
    vp_encode_hb(&(vp_hb_t){.node = 1, .state = 0x80}, &f);
    expect_reject(dec_hb, &f, VP_E_RANGE, &stats);
    vp_encode_emcy(&(vp_emcy_t){.node = 2, .vp_fault = 12}, &f);
    expect_reject(dec_emcy, &f, VP_E_RANGE, &stats);
    assert_int_equal(stats.bad_range, 13);
    assert_int_equal(vp_rx_stats_rejected(&stats), 13);

    /* boundaries that are still valid */
    vp_status_t s;
    vp_encode_status(&(vp_status_t){.state = 5, .fault = 9, .gamma_cdeg = -18000}, &f);
    assert_int_equal(vp_decode_status(&f, &s), VP_OK);
}

static void test_bad_frames_canopen(void **st)
{
    (void)st;
    vp_rx_stats_t stats = {0};
    vp_can_frame_t f;
    vp_encode_hb(&(vp_hb_t){.node = 1, .state = VP_NMT_OPERATIONAL}, &f);
    f.id = 0x700; /* node 0 */
    expect_reject(dec_hb, &f, VP_E_ID, &stats);
    f.id = 0x780;
    expect_reject(dec_hb, &f, VP_E_ID, &stats);
    f.id = 0x701;
    f.dlc = 2;
    expect_reject(dec_hb, &f, VP_E_DLC, &stats);
    f.dlc = 0;
    expect_reject(dec_hb, &f, VP_E_DLC, &stats);
    f.dlc = 1;
    f.flags = VP_CAN_F_RTR; /* CANopen node guarding RTR is not a heartbeat */
    expect_reject(dec_hb, &f, VP_E_FORMAT, &stats);

    vp_encode_emcy(&(vp_emcy_t){.node = 1}, &f);
    f.id = VP_ID_SYNC; /* 0x080 is SYNC, not EMCY of node 0 */
    expect_reject(dec_emcy, &f, VP_E_ID, &stats);
    f.id = 0x100;
    expect_reject(dec_emcy, &f, VP_E_ID, &stats);
    f.id = 0x081;
    f.dlc = 7;
    expect_reject(dec_emcy, &f, VP_E_DLC, &stats);
    f.dlc = 8;
    f.flags = VP_CAN_F_EXT;
    expect_reject(dec_emcy, &f, VP_E_FORMAT, &stats);

    vp_encode_sdo(&(vp_sdo_t){.node = 2, .cs = VP_SDO_CCS_UPLOAD}, true, &f);
    f.dlc = 4;
    expect_reject(dec_sdo_rx, &f, VP_E_DLC, &stats);
    f.dlc = 8;
    f.id = 0x600;
    expect_reject(dec_sdo_rx, &f, VP_E_ID, &stats);
    f.id = 0x602;
    f.flags = VP_CAN_F_ERR;
    expect_reject(dec_sdo_rx, &f, VP_E_FORMAT, &stats);

    assert_int_equal(stats.bad_id, 5);
    assert_int_equal(stats.bad_dlc, 4);
    assert_int_equal(stats.bad_format, 3);
    assert_int_equal(vp_rx_stats_rejected(&stats), 12);
}

/* ---- sequence, freshness, stats ------------------------------------------------------- */

static void test_seq_check(void **st)
{
    (void)st;
    vp_seq_t s;
    vp_seq_reset(&s);
    assert_false(s.valid);
    assert_int_equal(vp_seq_check(&s, 9), VP_OK); /* first one */
    for (uint8_t i = 10; i < 40; i++) {           /* wraps 15 -> 0 */
        assert_int_equal(vp_seq_check(&s, (uint8_t)(i & 15u)), VP_OK);
    }
    assert_int_equal(s.last, 39 & 15);
    assert_int_equal(vp_seq_check(&s, 7), VP_E_REPEAT);
    assert_int_equal(vp_seq_check(&s, 9), VP_E_SEQ); /* one lost */
    assert_int_equal(vp_seq_check(&s, 10), VP_OK);   /* re-synchronised */
    assert_int_equal(vp_seq_check(&s, 9), VP_E_SEQ); /* backwards */
    assert_int_equal(vp_seq_check(&s, 10), VP_OK);
    vp_seq_reset(&s);
    assert_int_equal(vp_seq_check(&s, 3), VP_OK);
}

static void test_check_fresh(void **st)
{
    (void)st;
    assert_int_equal(vp_check_fresh(4, 4), VP_OK);
    assert_int_equal(vp_check_fresh(3, 4), VP_E_STALE);
    assert_int_equal(vp_check_fresh(15, 0), VP_E_STALE);
    assert_int_equal(vp_check_fresh(0x14, 4), VP_OK); /* mod 16 */
}

/* a minimal receiver as a firmware core would run it: SYNC then sensor frames */
typedef struct {
    vp_seq_t seq_sync, seq_enc;
    uint8_t sync_counter;
    vp_rx_stats_t stats;
} rx_t;

static void rx(rx_t *r, const vp_can_frame_t *f)
{
    vp_rc_t rc;
    if (f->id == VP_ID_SYNC) {
        vp_sync_t m;
        rc = vp_decode_sync(f, &m);
        if (rc == VP_OK) {
            rc = vp_seq_check(&r->seq_sync, m.counter);
            r->sync_counter = m.counter;
        }
    } else {
        vp_enc_t m;
        rc = vp_decode_enc(f, &m);
        if (rc == VP_OK) {
            rc = vp_seq_check(&r->seq_enc, m.counter);
        }
        if (rc == VP_OK) {
            rc = vp_check_fresh(m.counter, r->sync_counter);
        }
    }
    vp_rx_stats_count(&r->stats, rc);
}

static void test_receiver_stats(void **st)
{
    (void)st;
    rx_t r = {0};
    vp_can_frame_t f;
    for (uint8_t c = 0; c < 5; c++) {
        vp_encode_sync(&(vp_sync_t){.counter = c}, &f);
        rx(&r, &f);
        vp_encode_enc(&(vp_enc_t){.counter = c}, &f);
        rx(&r, &f);
    }
    assert_int_equal(r.stats.ok, 10);
    vp_encode_enc(&(vp_enc_t){.counter = 4}, &f); /* repeated */
    rx(&r, &f);
    vp_encode_sync(&(vp_sync_t){.counter = 6}, &f); /* SYNC 5 lost */
    rx(&r, &f);
    vp_encode_enc(&(vp_enc_t){.counter = 5}, &f); /* in sequence, but sampled at the lost SYNC */
    rx(&r, &f);
    vp_encode_enc(&(vp_enc_t){.counter = 7}, &f);
    f.data[0] ^= 0x80u; /* corrupted */
    rx(&r, &f);
    f.flags = VP_CAN_F_RTR;
    rx(&r, &f);
    f = (vp_can_frame_t){.id = VP_ID_ENC, .dlc = 7};
    rx(&r, &f);
    assert_int_equal(r.stats.ok, 10);
    assert_int_equal(r.stats.repeated, 1);
    assert_int_equal(r.stats.skipped, 1);
    assert_int_equal(r.stats.stale, 1);
    assert_int_equal(r.stats.bad_crc, 1);
    assert_int_equal(r.stats.bad_format, 1);
    assert_int_equal(r.stats.bad_dlc, 1);
    assert_int_equal(vp_rx_stats_rejected(&r.stats), 6);
}

static void test_stats_mapping(void **st)
{
    (void)st;
    vp_rx_stats_t s = {0};
    const vp_rc_t all[] = {VP_OK,    VP_E_ID,    VP_E_DLC,   VP_E_CRC,   VP_E_REPEAT,
                           VP_E_SEQ, VP_E_STALE, VP_E_RANGE, VP_E_FORMAT};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++) {
        for (size_t k = 0; k <= i; k++) {
            vp_rx_stats_count(&s, all[i]);
        }
    }
    assert_int_equal(s.ok, 1);
    assert_int_equal(s.bad_id, 2);
    assert_int_equal(s.bad_dlc, 3);
    assert_int_equal(s.bad_crc, 4);
    assert_int_equal(s.repeated, 5);
    assert_int_equal(s.skipped, 6);
    assert_int_equal(s.stale, 7);
    assert_int_equal(s.bad_range, 8);
    assert_int_equal(s.bad_format, 9);
    assert_int_equal(vp_rx_stats_rejected(&s), 2 + 3 + 4 + 5 + 6 + 7 + 8 + 9);
}

/* ---- names ---------------------------------------------------------------------------- */

static void test_names(void **st)
{
    (void)st;
    assert_string_equal(vp_rc_str(VP_OK), "ok");
    assert_string_equal(vp_rc_str(VP_E_ID), "id");
    assert_string_equal(vp_rc_str(VP_E_DLC), "dlc");
    assert_string_equal(vp_rc_str(VP_E_CRC), "crc");
    assert_string_equal(vp_rc_str(VP_E_REPEAT), "repeat");
    assert_string_equal(vp_rc_str(VP_E_SEQ), "seq");
    assert_string_equal(vp_rc_str(VP_E_STALE), "stale");
    assert_string_equal(vp_rc_str(VP_E_RANGE), "range");
    assert_string_equal(vp_rc_str(VP_E_FORMAT), "format");
    assert_string_equal(vp_rc_str((vp_rc_t)-99), "?");
    assert_string_equal(vp_state_str(VP_ST_BOOT), "BOOT");
    assert_string_equal(vp_state_str(VP_ST_LOCKED), "LOCKED");
    assert_string_equal(vp_state_str(VP_ST_FAULT), "FAULT");
    assert_string_equal(vp_state_str(6), "?");
    assert_string_equal(vp_fault_str(VP_FLT_NONE), "NONE");
    assert_string_equal(vp_fault_str(VP_FLT_SYNC_TIMEOUT), "SYNC_TIMEOUT");
    assert_string_equal(vp_fault_str(VP_FLT_DRIVE_WDG), "DRIVE_WDG");
    assert_string_equal(vp_fault_str(VP_FLT_TORQUE_LIMIT), "TORQUE_LIMIT");
    assert_string_equal(vp_fault_str(VP_FLT_DUP_NODE), "DUP_NODE");
    assert_string_equal(vp_fault_str(12), "?");
    assert_string_equal(vp_rc_str(VP_E_AUTH), "not fresh");
}

/* ---- unit helpers ----------------------------------------------------------------------- */

static void test_sat(void **st)
{
    (void)st;
    assert_int_equal(vp_sat_i16(0.0f), 0);
    assert_int_equal(vp_sat_i16(1.5f), 2);
    assert_int_equal(vp_sat_i16(-1.5f), -2);
    assert_int_equal(vp_sat_i16(0.49f), 0);
    assert_int_equal(vp_sat_i16(0.49999997f), 0);
    assert_int_equal(vp_sat_i16(-2.6f), -3);
    assert_int_equal(vp_sat_i16(32766.6f), 32767);
    assert_int_equal(vp_sat_i16(1e9f), INT16_MAX);
    assert_int_equal(vp_sat_i16(-1e9f), INT16_MIN);
    assert_int_equal(vp_sat_i16(-32768.4f), INT16_MIN);
    assert_int_equal(vp_sat_i16(__builtin_nanf("")), 0);
    assert_int_equal(vp_sat_u16(-3.0f), 0);
    assert_int_equal(vp_sat_u16(0.5f), 1);
    assert_int_equal(vp_sat_u16(65534.4f), 65534);
    assert_int_equal(vp_sat_u16(1e9f), UINT16_MAX);
    assert_int_equal(vp_sat_u16(__builtin_nanf("")), 0);
}

/* ---- bus load --------------------------------------------------------------------------- */

static void test_bits_worst(void **st)
{
    (void)st;
    assert_int_equal(vp_frame_bits_worst(8), 135);
    assert_int_equal(vp_frame_bits_worst(6), 115);
    assert_int_equal(vp_frame_bits_worst(2), 75);
    assert_int_equal(vp_frame_bits_worst(1), 65);
    assert_int_equal(vp_frame_bits_worst(0), 55);
    assert_int_equal(vp_frame_bits_worst(15), 135); /* classic CAN: DLC > 8 means 8 bytes */
}

static const vp_frame_desc_t *find(const vp_frame_desc_t *set, size_t n, uint32_t id)
{
    for (size_t i = 0; i < n; i++) {
        if (set[i].id == id) {
            return &set[i];
        }
    }
    return NULL;
}

static void test_frame_set_default(void **st)
{
    (void)st;
    vp_frame_desc_t set[VP_FRAME_SET_MAX];
    const size_t n = vp_frame_set_default(VP_PERIOD_IO_US, set, VP_FRAME_SET_MAX);
    assert_true(n <= VP_FRAME_SET_MAX);
    assert_int_equal(n, 23);
    assert_int_equal(vp_frame_set_default(VP_PERIOD_IO_US, NULL, 0), n);
    const double pct = vp_bus_load_pct(set, n, 1000000u);
    /* 399300 bit/s (vp-busload -v): SHAPE, SHAPEQ, FRESH of both nodes; ENCF in ENC's place,
     * the same size (ENC listed, not counted: a plant sends one of them per tick) */
    assert_true(pct > 39.92 && pct < 39.94);

    const struct {
        uint32_t id;
        uint8_t dlc;
        uint32_t period;
    } exp[] = {{VP_ID_SYNC, 2, 1000},
               {VP_ID_ENCF, 8, 1000},
               {VP_ID_ACC, 6, 2000},
               {VP_ID_TORQUE, 6, 1000},
               {VP_ID_STATUS, 8, 20000},
               {VP_ID_ORBIT, 8, 100000},
               {VP_ID_LOOP, 8, 100000},
               {VP_ID_SHAPE, 8, 100000},
               {VP_ID_SHAPEQ, 8, 100000},
               {0x701, 1, 100000},
               {0x702, 1, 100000},
               {0x703, 1, 100000},
               {0x2C1, 8, 100000},
               {0x2C2, 8, 100000},
               {VP_ID_ENC, 8, 0},
               {VP_ID_CMD, 8, 0},
               {VP_ID_ACK, 8, 0},
               {0x081, 8, 0},
               {0x082, 8, 0},
               {0x601, 8, 0},
               {0x581, 8, 0},
               {0x602, 8, 0},
               {0x582, 8, 0}};
    for (size_t i = 0; i < sizeof exp / sizeof exp[0]; i++) {
        const vp_frame_desc_t *d = find(set, n, exp[i].id);
        assert_non_null(d);
        assert_non_null(d->name);
        assert_int_equal(d->dlc, exp[i].dlc);
        assert_int_equal(d->period_us, exp[i].period);
    }
    /* cyclic ones first */
    bool sporadic = false;
    for (size_t i = 0; i < n; i++) {
        if (set[i].period_us == 0) {
            sporadic = true;
        } else {
            assert_false(sporadic);
        }
    }

    /* partial fill */
    vp_frame_desc_t few[3];
    memset(few, 0, sizeof few);
    assert_int_equal(vp_frame_set_default(VP_PERIOD_IO_US, few, 2), n);
    assert_int_equal(few[0].id, set[0].id);
    assert_int_equal(few[1].id, set[1].id);
    assert_null(few[2].name);

    /* 500 us I/O period: the I/O frames double */
    vp_frame_set_default(500, set, VP_FRAME_SET_MAX);
    assert_int_equal(find(set, n, VP_ID_ACC)->period_us, 1000);
    const double pct2 = vp_bus_load_pct(set, n, 1000000u);
    assert_true(pct2 > 78.17 && pct2 < 78.19); /* 2*382500 + 14100 + 2700 (FRESH) bit/s */
    assert_true(vp_bus_load_pct(set, n, 0u) == 0.0);
    assert_true(vp_bus_load_pct(set, 0, 1000000u) == 0.0);
}

/* the budget (tools/busload.cmake, tools.busload): the default set at 1 ms within 40 % */
static void test_bus_load_budget(void **st)
{
    (void)st;
    vp_frame_desc_t set[VP_FRAME_SET_MAX];
    const size_t n = vp_frame_set_default(VP_PERIOD_IO_US, set, VP_FRAME_SET_MAX);
    const double pct = vp_bus_load_pct(set, n, 1000000u);
    if (!(pct <= 40.0)) {
        fail_msg("the default frame set: %.2f %% of the bus (worst case), beyond the 40 %% budget",
                 pct);
    }
}

/* vp_id_known: every frame of the set, NMT and the per-node ranges; nothing else */
/* own-frame echoes: a copy of one of the last VP_ECHO_N frames sent, byte for byte; not one
 * older, not the same id with another length, format or data */
static void test_echo(void **s)
{
    (void)s;
    vp_echo_t e;
    memset(&e, 0, sizeof e);
    vp_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = VP_ID_TORQUE;
    f.dlc = 8;
    assert_false(vp_echo_is(&e, &f)); /* nothing sent yet, not even an all-zero frame */
    for (unsigned i = 0; i < VP_ECHO_N + 4u; i++) {
        f.data[0] = (uint8_t)i;
        vp_echo_sent(&e, &f);
    }
    for (unsigned i = 0; i < VP_ECHO_N + 4u; i++) {
        f.data[0] = (uint8_t)i;
        assert_int_equal(vp_echo_is(&e, &f), i >= 4u); /* the first 4 were pushed out */
    }
    vp_can_frame_t g = f;
    g.dlc = 7;
    assert_false(vp_echo_is(&e, &g));
    g = f;
    g.flags = VP_CAN_F_EXT;
    assert_false(vp_echo_is(&e, &g));
    g = f;
    g.data[7] = 0x5A;
    assert_false(vp_echo_is(&e, &g));
    g = f;
    g.id = VP_ID_STATUS;
    assert_false(vp_echo_is(&e, &g));
    g = f;
    g.dlc = 200; /* a length no frame has: never an echo */
    vp_echo_sent(&e, &g);
    assert_false(vp_echo_is(&e, &g));
}

static void test_id_known(void **state)
{
    (void)state;
    vp_frame_desc_t set[VP_FRAME_SET_MAX];
    const size_t n = vp_frame_set_default(0u, set, VP_FRAME_SET_MAX);
    for (size_t i = 0; i < n; i++) {
        assert_int_equal(vp_id_known(set[i].id), 1);
    }
    assert_int_equal(vp_id_known(VP_ID_NMT), 1);
    assert_int_equal(vp_id_known(VP_ID_HB(127)), 1);
    assert_int_equal(vp_id_known(VP_ID_EMCY(5)), 1);
    assert_int_equal(vp_id_known(VP_ID_SDO_RX(9)), 1);
    assert_int_equal(vp_id_known(VP_ID_SHAPE), 1);
    /* ENCF cyclic, ENC listed (a plain counter input's frame): both known, both the plant's
     * (DUP_NODE: the sender of each frame); the firmware's TPDO5 beside ENCF is ACK */
    assert_int_equal(vp_id_known(VP_ID_ENCF), 1);
    assert_int_equal(vp_id_known(VP_ID_ENC), 1);
    assert_int_equal(vp_id_sender(VP_ID_ENCF), VP_NODE_PLANT);
    assert_int_equal(vp_id_sender(VP_ID_ENC), VP_NODE_PLANT);
    assert_int_equal(vp_id_sender(VP_ID_ACK), VP_NODE_FW);
    assert_true(vp_id_is_enc(VP_ID_ENC) && vp_id_is_enc(VP_ID_ENCF));
    assert_false(vp_id_is_enc(VP_ID_ACK) || vp_id_is_enc(VP_ID_TORQUE) || vp_id_is_enc(0x1C0u));
    assert_int_equal(vp_id_sender(VP_ID_TORQUE), VP_NODE_FW);
    assert_int_equal(vp_id_sender(VP_ID_CMD), VP_NODE_TOOL);
    assert_int_equal(vp_id_sender(0x123u), 0u);
    const uint32_t unknown[] = {0x001u, 0x123u, 0x700u, 0x780u, 0x7FFu, 0x800u};
    for (size_t i = 0; i < sizeof unknown / sizeof unknown[0]; i++) {
        assert_int_equal(vp_id_known(unknown[i]), 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_id_known),
        cmocka_unit_test(test_echo),
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_crc_frame_vectors),
        cmocka_unit_test(test_crc_table_vs_bitwise),
        cmocka_unit_test(test_e2e_seal_open),
        cmocka_unit_test(test_roundtrip_sync),
        cmocka_unit_test(test_roundtrip_enc),
        cmocka_unit_test(test_roundtrip_encf),
        cmocka_unit_test(test_roundtrip_acc_disp_torque),
        cmocka_unit_test(test_roundtrip_status),
        cmocka_unit_test(test_roundtrip_orbit_loop),
        cmocka_unit_test(test_roundtrip_shape),
        cmocka_unit_test(test_roundtrip_cmd),
        cmocka_unit_test(test_roundtrip_canopen),
        cmocka_unit_test(test_bad_frames_e2e),
        cmocka_unit_test(test_bad_frames_range),
        cmocka_unit_test(test_bad_frames_canopen),
        cmocka_unit_test(test_seq_check),
        cmocka_unit_test(test_check_fresh),
        cmocka_unit_test(test_receiver_stats),
        cmocka_unit_test(test_stats_mapping),
        cmocka_unit_test(test_names),
        cmocka_unit_test(test_sat),
        cmocka_unit_test(test_bits_worst),
        cmocka_unit_test(test_frame_set_default),
        cmocka_unit_test(test_bus_load_budget),
    };
    return cmocka_run_group_tests_name("proto", tests, NULL, NULL);
}
