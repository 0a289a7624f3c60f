/* E2E primitives (CRC-8 SAE J1850, alive counter), receive statistics and names. */
#include "vp/proto.h"

/* CRC-8 SAE J1850: poly 0x1D, init 0xFF, no reflection, xorout 0xFF. */
static uint8_t crc8_update(uint8_t crc, uint8_t byte)
{
    crc ^= byte;
    for (unsigned i = 0; i < 8u; i++) {
        if (crc & 0x80u) {
            crc = (uint8_t)(((unsigned)crc << 1u) ^ 0x1Du);
        } else {
            crc = (uint8_t)((unsigned)crc << 1u);
        }
    }
    return crc;
}

uint8_t vp_crc8(uint32_t id, const uint8_t *data, size_t n)
{
    uint8_t crc = 0xFFu;
    crc = crc8_update(crc, (uint8_t)(id & 0xFFu));
    crc = crc8_update(crc, (uint8_t)((id >> 8) & 0xFFu));
    for (size_t i = 0; i < n; i++) {
        crc = crc8_update(crc, data[i]);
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
    case VP_E_FORMAT:
    default: /* an unknown code is still a rejection: never drop it silently */
        st->bad_format++;
        break;
    }
}

uint32_t vp_rx_stats_rejected(const vp_rx_stats_t *st)
{
    return st->bad_id + st->bad_dlc + st->bad_crc + st->repeated + st->skipped + st->stale +
           st->bad_range + st->bad_format;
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
                                        "PARAM",     "DRIVE_WDG"};
    return (code < sizeof names / sizeof names[0]) ? names[code] : "?";
}
