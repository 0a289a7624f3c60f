/* E2E primitives (CRC-8 SAE J1850, alive counter), receive statistics and names. */
#include "vp/proto.h"

/* CRC-8 SAE J1850: poly 0x1D, init 0xFF, no reflection, xorout 0xFF. */
/* CRC-8 SAE J1850 (polynomial 0x1D), one table step per byte: crc8_table[x] is the bitwise
 * division of x (8 shifts); tests/unit/test_proto.c checks it against the bitwise form. A
 * table step is ~5 instructions on the Cortex-M4 against ~40 for the bit loop: the E2E check
 * of every received frame and the seal of every sent one were a third of a control tick. */
static const uint8_t crc8_table[256] = {
    0x00u, 0x1Du, 0x3Au, 0x27u, 0x74u, 0x69u, 0x4Eu, 0x53u, 0xE8u, 0xF5u, 0xD2u, 0xCFu, 0x9Cu,
    0x81u, 0xA6u, 0xBBu, 0xCDu, 0xD0u, 0xF7u, 0xEAu, 0xB9u, 0xA4u, 0x83u, 0x9Eu, 0x25u, 0x38u,
    0x1Fu, 0x02u, 0x51u, 0x4Cu, 0x6Bu, 0x76u, 0x87u, 0x9Au, 0xBDu, 0xA0u, 0xF3u, 0xEEu, 0xC9u,
    0xD4u, 0x6Fu, 0x72u, 0x55u, 0x48u, 0x1Bu, 0x06u, 0x21u, 0x3Cu, 0x4Au, 0x57u, 0x70u, 0x6Du,
    0x3Eu, 0x23u, 0x04u, 0x19u, 0xA2u, 0xBFu, 0x98u, 0x85u, 0xD6u, 0xCBu, 0xECu, 0xF1u, 0x13u,
    0x0Eu, 0x29u, 0x34u, 0x67u, 0x7Au, 0x5Du, 0x40u, 0xFBu, 0xE6u, 0xC1u, 0xDCu, 0x8Fu, 0x92u,
    0xB5u, 0xA8u, 0xDEu, 0xC3u, 0xE4u, 0xF9u, 0xAAu, 0xB7u, 0x90u, 0x8Du, 0x36u, 0x2Bu, 0x0Cu,
    0x11u, 0x42u, 0x5Fu, 0x78u, 0x65u, 0x94u, 0x89u, 0xAEu, 0xB3u, 0xE0u, 0xFDu, 0xDAu, 0xC7u,
    0x7Cu, 0x61u, 0x46u, 0x5Bu, 0x08u, 0x15u, 0x32u, 0x2Fu, 0x59u, 0x44u, 0x63u, 0x7Eu, 0x2Du,
    0x30u, 0x17u, 0x0Au, 0xB1u, 0xACu, 0x8Bu, 0x96u, 0xC5u, 0xD8u, 0xFFu, 0xE2u, 0x26u, 0x3Bu,
    0x1Cu, 0x01u, 0x52u, 0x4Fu, 0x68u, 0x75u, 0xCEu, 0xD3u, 0xF4u, 0xE9u, 0xBAu, 0xA7u, 0x80u,
    0x9Du, 0xEBu, 0xF6u, 0xD1u, 0xCCu, 0x9Fu, 0x82u, 0xA5u, 0xB8u, 0x03u, 0x1Eu, 0x39u, 0x24u,
    0x77u, 0x6Au, 0x4Du, 0x50u, 0xA1u, 0xBCu, 0x9Bu, 0x86u, 0xD5u, 0xC8u, 0xEFu, 0xF2u, 0x49u,
    0x54u, 0x73u, 0x6Eu, 0x3Du, 0x20u, 0x07u, 0x1Au, 0x6Cu, 0x71u, 0x56u, 0x4Bu, 0x18u, 0x05u,
    0x22u, 0x3Fu, 0x84u, 0x99u, 0xBEu, 0xA3u, 0xF0u, 0xEDu, 0xCAu, 0xD7u, 0x35u, 0x28u, 0x0Fu,
    0x12u, 0x41u, 0x5Cu, 0x7Bu, 0x66u, 0xDDu, 0xC0u, 0xE7u, 0xFAu, 0xA9u, 0xB4u, 0x93u, 0x8Eu,
    0xF8u, 0xE5u, 0xC2u, 0xDFu, 0x8Cu, 0x91u, 0xB6u, 0xABu, 0x10u, 0x0Du, 0x2Au, 0x37u, 0x64u,
    0x79u, 0x5Eu, 0x43u, 0xB2u, 0xAFu, 0x88u, 0x95u, 0xC6u, 0xDBu, 0xFCu, 0xE1u, 0x5Au, 0x47u,
    0x60u, 0x7Du, 0x2Eu, 0x33u, 0x14u, 0x09u, 0x7Fu, 0x62u, 0x45u, 0x58u, 0x0Bu, 0x16u, 0x31u,
    0x2Cu, 0x97u, 0x8Au, 0xADu, 0xB0u, 0xE3u, 0xFEu, 0xD9u, 0xC4u,
};

uint8_t vp_crc8(uint32_t id, const uint8_t *data, size_t n)
{
    uint8_t crc = 0xFFu;
    crc = crc8_table[crc ^ (uint8_t)(id & 0xFFu)];
    crc = crc8_table[crc ^ (uint8_t)((id >> 8) & 0xFFu)];
    for (size_t i = 0; i < n; i++) {
        crc = crc8_table[crc ^ data[i]];
    }
    return (uint8_t)(crc ^ 0xFFu);
}

void vp_e2e_seal(vp_can_frame_t *f, uint8_t counter, uint8_t flags)
{
    if (f->dlc < 2u || f->dlc > 8u) {
        return;
    }
    f->data[f->dlc - 2u] = (uint8_t)((counter & 0x0Fu) | (flags & 0xF0u));
    f->data[f->dlc - 1u] = vp_crc8(f->id, f->data, (size_t)f->dlc - 1u);
}

vp_rc_t vp_e2e_open(const vp_can_frame_t *f, uint8_t expected_dlc, uint8_t *counter, uint8_t *flags)
{
    if (f->flags & (VP_CAN_F_EXT | VP_CAN_F_RTR | VP_CAN_F_ERR)) {
        return VP_E_FORMAT;
    }
    if (f->dlc != expected_dlc || f->dlc < 2u || f->dlc > 8u) {
        return VP_E_DLC;
    }
    if (vp_crc8(f->id, f->data, (size_t)f->dlc - 1u) != f->data[f->dlc - 1u]) {
        return VP_E_CRC;
    }
    const uint8_t cf = f->data[f->dlc - 2u];
    if (counter) {
        *counter = (uint8_t)(cf & 0x0Fu);
    }
    if (flags) {
        *flags = (uint8_t)(cf & 0xF0u);
    }
    return VP_OK;
}

vp_rc_t vp_seq_check(vp_seq_t *s, uint8_t counter)
{
    counter &= 0x0Fu;
    if (!s->valid) {
        s->valid = true;
        s->last = counter;
        return VP_OK;
    }
    const uint8_t expected = (uint8_t)((s->last + 1u) & 0x0Fu);
    vp_rc_t rc = VP_OK;
    if (counter == s->last) {
        rc = VP_E_REPEAT;
    } else if (counter != expected) {
        rc = VP_E_SEQ;
    }
    s->last = counter;
    return rc;
}

void vp_seq_reset(vp_seq_t *s)
{
    s->last = 0;
    s->valid = false;
}

vp_rc_t vp_check_fresh(uint8_t frame_counter, uint8_t sync_counter)
{
    return ((frame_counter & 0x0Fu) == (sync_counter & 0x0Fu)) ? VP_OK : VP_E_STALE;
}

void vp_rx_stats_count(vp_rx_stats_t *st, vp_rc_t rc)
{
    switch (rc) {
    case VP_OK:
        st->ok++;
        break;
    case VP_E_ID:
        st->bad_id++;
        break;
    case VP_E_DLC:
        st->bad_dlc++;
        break;
    case VP_E_CRC:
        st->bad_crc++;
        break;
    case VP_E_REPEAT:
        st->repeated++;
        break;
    case VP_E_SEQ:
        st->skipped++;
        break;
    case VP_E_STALE:
        st->stale++;
        break;
    case VP_E_RANGE:
        st->bad_range++;
        break;
    case VP_E_AUTH:
        st->bad_auth++;
        break;
    case VP_E_FORMAT:
    default: /* an unknown code is still a rejection: never drop it silently */
        st->bad_format++;
        break;
    }
}

uint32_t vp_rx_stats_rejected(const vp_rx_stats_t *st)
{
    return st->bad_id + st->bad_dlc + st->bad_crc + st->repeated + st->skipped + st->stale +
           st->bad_range + st->bad_format + st->bad_auth;
}

const char *vp_rc_str(vp_rc_t rc)
{
    switch (rc) {
    case VP_OK:
        return "ok";
    case VP_E_ID:
        return "id";
    case VP_E_DLC:
        return "dlc";
    case VP_E_CRC:
        return "crc";
    case VP_E_REPEAT:
        return "repeat";
    case VP_E_SEQ:
        return "seq";
    case VP_E_STALE:
        return "stale";
    case VP_E_RANGE:
        return "range";
    case VP_E_FORMAT:
        return "format";
    case VP_E_AUTH:
        return "not fresh";
    default:
        return "?";
    }
}

const char *vp_state_str(uint8_t st)
{
    static const char *const names[] = {"BOOT", "IDLE", "SPINUP", "LOCKED", "STOPPING", "FAULT"};
    return (st < sizeof names / sizeof names[0]) ? names[st] : "?";
}

const char *vp_fault_str(uint8_t code)
{
    static const char *const names[] = {"NONE",      "SYNC_TIMEOUT", "SENSOR_TIMEOUT", "E2E_RATE",
                                        "OVERSPEED", "LOCK_LOST",    "PLANT_HB",       "ENCODER",
                                        "PARAM",     "DRIVE_WDG",    "TORQUE_LIMIT",   "DUP_NODE"};
    return (code < sizeof names / sizeof names[0]) ? names[code] : "?";
}
