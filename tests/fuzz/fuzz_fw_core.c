/*
 * Fuzz harness: the controller core (firmware/core) fed arbitrary frame sequences against a
 * small plant (fz_loop.c, which checks the invariants on every step). The input is a script:
 *   (op & 0x7F) % 12:
 *             0-3  run 1 + next byte ticks (x8 when op bit 7)
 *             4    CMD: cmd, flags, mode, omega (i16), gamma (i16), sealed as a tool seals it
 *                  (mode bit 7: sealed for another boot or a used counter, as a recording is)
 *             5    START at 40..165 rad/s with a gamma: the common way into the running states
 *             6    SDO write of a parameter (index byte, value float), 7 SDO read (any index)
 *             8    a raw frame (id, dlc, format flags, 8 bytes) before or after the plant's
 *             9    wire faults for the next tick: drop SYNC / ENC / ACC, corrupt ENC
 *             10   a heartbeat or EMCY of another node, 11 SDO with any specifier/sub-index
 * At most 4000 ticks per input.
 */
#include "fuzz.h"
#include "fz_loop.h"

#include <string.h>

#define FZ_TICKS_MAX 4000u

static void op_raw(fz_loop_t *L, fz_in_t *in)
{
    vp_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = fz_u16(in) & 0x7FFu;
    f.dlc = (uint8_t)(fz_u8(in) % 9u);
    const uint8_t fl = fz_u8(in);
    f.flags = fl & 0x07u;
    for (int k = 0; k < 8; k++) {
        f.data[k] = fz_u8(in);
    }
    if (fl & 0x80u) { /* intact E2E, so that the checks behind the CRC are reached */
        f.flags = 0;
        vp_e2e_seal(&f, f.data[6], f.data[6]);
    }
    L->extra_first = (fl & 0x40u) != 0u;
    fz_loop_add(L, &f);
}

static void op_node(fz_loop_t *L, fz_in_t *in)
{
    const uint8_t sel = fz_u8(in);
    const uint8_t node = (uint8_t)(1u + fz_u8(in) % 0x7Fu);
    vp_can_frame_t f;
    if (sel & 1u) {
        static const uint8_t st[] = {VP_NMT_BOOTUP, VP_NMT_STOPPED, VP_NMT_OPERATIONAL,
                                     VP_NMT_PREOP};
        vp_hb_t hb = {node, st[(sel >> 1) & 3u]};
        vp_encode_hb(&hb, &f);
    } else {
        vp_emcy_t e = {node, fz_u16(in), fz_u8(in), (uint8_t)(fz_u8(in) % 10u), fz_u32(in)};
        vp_encode_emcy(&e, &f);
    }
    fz_loop_add(L, &f);
}

static void op_faults(fz_loop_t *L, fz_in_t *in)
{
    const uint8_t m = fz_u8(in);
    L->drop_sync = (m & 1u) != 0u;
    L->drop_enc = (m & 2u) != 0u;
    L->drop_acc = (m & 4u) != 0u;
    L->corrupt_enc = (m & 8u) != 0u;
    if (m & 16u) { /* the plant's input switched between ENCF and ENC (it stays so) */
        L->enc_plain = !L->enc_plain;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fz_loop_t L;
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    p.enc_offset[0] = 1000;
    p.enc_offset[1] = 0xFFFF00;
    if (fz_loop_init(&L, &p) != 0) {
        fz_fail("default parameters refused");
    }
    fz_in_t in;
    fz_in_init(&in, data, size);
    while (!in.end && L.tick < FZ_TICKS_MAX) {
        const uint8_t op = fz_u8(&in);
        unsigned ticks = 0;
        switch ((op & 0x7Fu) % 12u) {
        case 0:
        case 1:
        case 2:
        case 3:
            ticks = 1u + fz_u8(&in);
            ticks *= (op & 0x80u) ? 8u : 1u;
            break;
        case 4: {
            const uint8_t cmd = fz_u8(&in), fl = fz_u8(&in), mode = fz_u8(&in);
            const int16_t om = (int16_t)fz_u16(&in), ga = (int16_t)fz_u16(&in);
            if (mode & 0x80u) { /* a recorded one: another boot's token or a used counter */
                const vp_fv_t fresh = L.tool_fv;
                L.tool_fv.token ^= (mode & 0x40u) ? 0x00010000u : 0u;
                L.tool_fv.counter = (uint16_t)(L.tool_fv.counter - 1u - (mode & 0x0Fu));
                fz_loop_cmd(&L, (uint8_t)(cmd % 6u), fl, (uint8_t)(mode % 3u), om, ga);
                L.tool_fv = fresh;
            } else {
                fz_loop_cmd(&L, (uint8_t)(cmd % 6u), fl, (uint8_t)(mode % 3u), om, ga);
            }
            break;
        }
        case 5: {
            if (L.fw.state == VP_ST_BOOT) {
                fz_loop_tick(&L); /* a START needs a position */
            }
            const int16_t om = (int16_t)(4000 + 50 * (fz_u8(&in) % 250u));
            const int16_t ga = (int16_t)((int)fz_u16(&in) % 36000 - 17999);
            fz_loop_cmd(&L, VP_CMD_START, VP_CMD_F_OMEGA | VP_CMD_F_GAMMA, VP_MODE_PHASE, om, ga);
            ticks = 30;
            break;
        }
        case 6: {
            const uint16_t idx = (uint16_t)(VP_FW_OD_PARAM + fz_u8(&in) % 0x40u);
            const float v = fz_float(&in);
            uint32_t u;
            memcpy(&u, &v, sizeof u);
            fz_loop_sdo(&L, VP_SDO_CCS_DOWNLOAD, idx, 0, u);
            break;
        }
        case 7:
            fz_loop_sdo(&L, VP_SDO_CCS_UPLOAD, fz_u16(&in), 0, 0);
            break;
        case 8:
            op_raw(&L, &in);
            break;
        case 9:
            op_faults(&L, &in);
            ticks = 1;
            break;
        case 10:
            op_node(&L, &in);
            break;
        default:
            fz_loop_sdo(&L, fz_u8(&in), fz_u16(&in), fz_u8(&in), fz_u32(&in));
            break;
        }
        for (unsigned k = 0; k < ticks && L.tick < FZ_TICKS_MAX; k++) {
            fz_loop_tick(&L);
        }
    }
    fz_loop_tick(&L); /* what was queued last */
    return 0;
}
