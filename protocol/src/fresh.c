/* Freshness of commands (vp/proto.h, "freshness"): the FRESH announcement, tokens, and the
 * freshness value folded into the CRC-8 of CMD, SDO downloads and TORQUE. */
#include "vp/proto.h"

#include <string.h>

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static bool bad_format(const vp_can_frame_t *f)
{
    return (f->flags & (VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR)) != 0u;
}

/* ---- FRESH ------------------------------------------------------------------------------ */

void vp_encode_fresh(const vp_fresh_t *m, vp_can_frame_t *f)
{
    memset(f, 0, sizeof *f);
    f->id = VP_ID_FRESH(m->node & 0x3Fu);
    f->dlc = VP_DLC_FRESH;
    put_u32(&f->data[0], m->token);
    f->data[4] = (uint8_t)(m->value & 0xFFu);
    f->data[5] = (uint8_t)(m->value >> 8);
    vp_e2e_seal(f, m->counter, m->flags);
}

vp_rc_t vp_decode_fresh(const vp_can_frame_t *f, vp_fresh_t *m)
{
    if (bad_format(f)) {
        return VP_E_FORMAT;
    }
    if (f->id <= VP_ID_FRESH(0u) || f->id > VP_ID_FRESH(0x3Fu)) {
        return VP_E_ID;
    }
    vp_fresh_t t;
    const vp_rc_t rc = vp_e2e_open(f, VP_DLC_FRESH, &t.counter, &t.flags);
    if (rc != VP_OK) {
        return rc;
    }
    t.node = (uint8_t)(f->id - VP_ID_FRESH(0u));
    t.token = get_u32(&f->data[0]);
    t.value = (uint16_t)(f->data[4] | ((uint16_t)f->data[5] << 8));
    if (t.token == 0u) {
        return VP_E_RANGE;
    }
    *m = t;
    return VP_OK;
}

/* ---- tokens, the freshness CRC ------------------------------------------------------------ */

uint32_t vp_fv_token(uint64_t seed, uint32_t salt)
{
    /* splitmix64 of seed and salt, folded to 32 bits */
    uint64_t z = seed + 0x9E3779B97F4A7C15ull * ((uint64_t)salt + 1u);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    const uint32_t t = (uint32_t)(z ^ (z >> 32));
    return t != 0u ? t : 0x5EC0DE11u;
}

uint8_t vp_crc8_fv(uint32_t id, const uint8_t *data, size_t n, uint32_t a, uint32_t b, uint16_t c)
{
    uint8_t buf[8 + 10];
    if (n > 8u) {
        n = 8u;
    }
    memcpy(buf, data, n);
    put_u32(&buf[n], a);
    put_u32(&buf[n + 4u], b);
    buf[n + 8u] = (uint8_t)(c & 0xFFu);
    buf[n + 9u] = (uint8_t)(c >> 8);
    return vp_crc8(id, buf, n + 10u);
}

uint16_t vp_fv_counter_next(uint16_t known, uint8_t ack_low)
{
    uint16_t n = (uint16_t)((known & 0xFF00u) | ack_low);
    if (ack_low < (uint8_t)(known & 0xFFu)) {
        n = (uint16_t)(n + 0x100u);
    }
    return n;
}

/* ---- CMD ----------------------------------------------------------------------------------- */

static uint8_t cmd_crc(const vp_can_frame_t *f, const vp_fv_t *fv)
{
    return vp_crc8_fv(f->id, f->data, VP_DLC_CMD - 1u, fv->token, 0u, fv->counter);
}

void vp_encode_cmd_fv(const vp_cmd_t *m, const vp_fv_t *fv, vp_can_frame_t *f)
{
    vp_cmd_t c = *m;
    c.counter = (uint8_t)(fv->counter & 0x0Fu);
    vp_encode_cmd(&c, f);
    f->data[VP_DLC_CMD - 1u] = cmd_crc(f, fv);
}

vp_rc_t vp_decode_cmd_fv(const vp_can_frame_t *f, const vp_fv_t *fv, vp_cmd_t *m)
{
    if (bad_format(f)) {
        return VP_E_FORMAT;
    }
    if (f->id != VP_ID_CMD) {
        return VP_E_ID;
    }
    if (f->dlc != VP_DLC_CMD) {
        return VP_E_DLC;
    }
    if ((f->data[VP_DLC_CMD - 2u] & 0x0Fu) != (fv->counter & 0x0Fu) ||
        f->data[VP_DLC_CMD - 1u] != cmd_crc(f, fv)) {
        return VP_E_AUTH;
    }
    /* the plain decoder for the fields: the frame with its plain CRC */
    vp_can_frame_t g = *f;
    g.data[VP_DLC_CMD - 1u] = vp_crc8(g.id, g.data, VP_DLC_CMD - 1u);
    return vp_decode_cmd(&g, m);
}

/* ---- SDO download ------------------------------------------------------------------------- */

uint8_t vp_sdo_auth(const vp_sdo_t *m, const vp_fv_t *fv)
{
    const uint8_t b[7] = {m->cs,
                          (uint8_t)(m->index & 0xFFu),
                          (uint8_t)(m->index >> 8),
                          (uint8_t)(m->data & 0xFFu),
                          (uint8_t)((m->data >> 8) & 0xFFu),
                          (uint8_t)((m->data >> 16) & 0xFFu),
                          (uint8_t)(m->data >> 24)};
    const uint8_t c =
        vp_crc8_fv(VP_ID_SDO_RX(m->node & 0x7Fu), b, sizeof b, fv->token, 0u, fv->counter);
    return c != 0u ? c : 1u; /* 0 is the sub-index of an unsealed download */
}

void vp_encode_sdo_fv(const vp_sdo_t *m, const vp_fv_t *fv, vp_can_frame_t *f)
{
    vp_sdo_t s = *m;
    s.sub = vp_sdo_auth(m, fv);
    vp_encode_sdo(&s, true, f);
}

/* ---- TORQUE ---------------------------------------------------------------------------------- */

void vp_encode_torque_fv(const vp_torque_t *m, uint32_t t_token, uint32_t p_token,
                         vp_can_frame_t *f)
{
    vp_encode_torque(m, f);
    f->data[VP_DLC_TORQUE - 1u] =
        vp_crc8_fv(f->id, f->data, VP_DLC_TORQUE - 1u, t_token, p_token, 0u);
}

vp_rc_t vp_decode_torque_fv(const vp_can_frame_t *f, uint32_t t_token, uint32_t p_token,
                            vp_torque_t *m)
{
    if (bad_format(f)) {
        return VP_E_FORMAT;
    }
    if (f->id != VP_ID_TORQUE) {
        return VP_E_ID;
    }
    if (f->dlc != VP_DLC_TORQUE) {
        return VP_E_DLC;
    }
    if (f->data[VP_DLC_TORQUE - 1u] !=
        vp_crc8_fv(f->id, f->data, VP_DLC_TORQUE - 1u, t_token, p_token, 0u)) {
        return VP_E_AUTH;
    }
    vp_can_frame_t g = *f;
    g.data[VP_DLC_TORQUE - 1u] = vp_crc8(g.id, g.data, VP_DLC_TORQUE - 1u);
    return vp_decode_torque(&g, m);
}

/* ---- re-sealing a recording ------------------------------------------------------------------ */

int vp_fv_reseal(const vp_can_frame_t *in, const vp_fv_t *fv, vp_can_frame_t *out)
{
    *out = *in;
    if (bad_format(in)) {
        return 0;
    }
    if (in->id == VP_ID_CMD) {
        vp_cmd_t c;
        if (vp_decode_cmd(in, &c) != VP_OK) {
            return -1;
        }
        vp_encode_cmd_fv(&c, fv, out);
        return 1;
    }
    vp_sdo_t s;
    if (vp_decode_sdo(in, true, &s) == VP_OK && (s.cs & 0xE0u) == 0x20u && s.sub == 0u) {
        vp_encode_sdo_fv(&s, fv, out);
        return 1;
    }
    return 0;
}
