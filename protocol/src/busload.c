/* Worst-case bus load of the cyclic frame set. */
#include "vp/proto.h"

uint32_t vp_frame_bits_worst(uint8_t dlc)
{
    const uint32_t n = (dlc > 8u) ? 8u : dlc;
    /* 34 + 8n bits are subject to stuffing (SOF..CRC); worst case one stuff
     * bit per 4 after the first: floor((34 + 8n - 1) / 4). The 13 fixed-form
     * bits (CRC delim, ACK, EOF) plus 3 bits of interframe space make 47. */
    return 47u + 8u * n + (34u + 8u * n - 1u) / 4u;
}

size_t vp_frame_set_default(uint32_t io_period_us, vp_frame_desc_t *out, size_t cap)
{
    const uint32_t io = (io_period_us != 0u) ? io_period_us : VP_PERIOD_IO_US;
    const vp_frame_desc_t set[] = {
        {"SYNC", VP_ID_SYNC, VP_DLC_SYNC, io},
        {"ENCF", VP_ID_ENCF, VP_DLC_ENCF, io},
        {"ACC", VP_ID_ACC, VP_DLC_ACC, io * VP_ACC_DIV},
        {"TORQUE", VP_ID_TORQUE, VP_DLC_TORQUE, io},
        {"STATUS", VP_ID_STATUS, VP_DLC_STATUS, VP_PERIOD_STATUS_US},
        {"ORBIT", VP_ID_ORBIT, VP_DLC_ORBIT, VP_PERIOD_ORBIT_US},
        {"LOOP", VP_ID_LOOP, VP_DLC_LOOP, VP_PERIOD_ORBIT_US},
        {"SHAPE", VP_ID_SHAPE, VP_DLC_SHAPE, VP_PERIOD_ORBIT_US},
        {"SHAPEQ", VP_ID_SHAPEQ, VP_DLC_SHAPEQ, VP_PERIOD_ORBIT_US},
        {"HB_PLANT", VP_ID_HB(VP_NODE_PLANT), VP_DLC_HB, VP_PERIOD_HB_US},
        {"HB_FW", VP_ID_HB(VP_NODE_FW), VP_DLC_HB, VP_PERIOD_HB_US},
        {"HB_TOOL", VP_ID_HB(VP_NODE_TOOL), VP_DLC_HB, VP_PERIOD_HB_US},
        {"FRESH_PLANT", VP_ID_FRESH(VP_NODE_PLANT), VP_DLC_FRESH, VP_PERIOD_HB_US},
        {"FRESH_FW", VP_ID_FRESH(VP_NODE_FW), VP_DLC_FRESH, VP_PERIOD_HB_US},
        /* sporadic: listed, not part of the cyclic load (ENC: what a plain counter input sends
         * instead of ENCF, the same size) */
        {"ENC", VP_ID_ENC, VP_DLC_ENC, 0u},
        {"CMD", VP_ID_CMD, VP_DLC_CMD, 0u},
        {"ACK", VP_ID_ACK, VP_DLC_ACK, 0u},
        {"EMCY_PLANT", VP_ID_EMCY(VP_NODE_PLANT), VP_DLC_EMCY, 0u},
        {"EMCY_FW", VP_ID_EMCY(VP_NODE_FW), VP_DLC_EMCY, 0u},
        {"SDO_REQ_PLANT", VP_ID_SDO_RX(VP_NODE_PLANT), VP_DLC_SDO, 0u},
        {"SDO_RSP_PLANT", VP_ID_SDO_TX(VP_NODE_PLANT), VP_DLC_SDO, 0u},
        {"SDO_REQ_FW", VP_ID_SDO_RX(VP_NODE_FW), VP_DLC_SDO, 0u},
        {"SDO_RSP_FW", VP_ID_SDO_TX(VP_NODE_FW), VP_DLC_SDO, 0u},
    };
    const size_t n = sizeof set / sizeof set[0];
    for (size_t i = 0; out != NULL && i < n && i < cap; i++) {
        out[i] = set[i];
    }
    return n;
}

int vp_id_known(uint32_t id)
{
    if (id == VP_ID_NMT || (id >= VP_ID_HB(1) && id <= VP_ID_HB(127)) ||
        (id >= VP_ID_EMCY(1) && id <= VP_ID_EMCY(127)) ||
        (id >= VP_ID_SDO_TX(1) && id <= VP_ID_SDO_TX(127)) ||
        (id >= VP_ID_SDO_RX(1) && id <= VP_ID_SDO_RX(127))) {
        return 1;
    }
    vp_frame_desc_t set[VP_FRAME_SET_MAX];
    const size_t n = vp_frame_set_default(0u, set, VP_FRAME_SET_MAX);
    for (size_t i = 0; i < n && i < VP_FRAME_SET_MAX; i++) {
        if (set[i].id == id) {
            return 1;
        }
    }
    return 0;
}

unsigned vp_id_sender(uint32_t id)
{
    switch (id) {
    case VP_ID_SYNC:
    case VP_ID_ENC:
    case VP_ID_ENCF:
    case VP_ID_ACC:
    case VP_ID_DISP:
    case VP_ID_HB(VP_NODE_PLANT):
    case VP_ID_EMCY(VP_NODE_PLANT):
    case VP_ID_FRESH(VP_NODE_PLANT):
    case VP_ID_SDO_TX(VP_NODE_PLANT):
        return VP_NODE_PLANT;
    case VP_ID_TORQUE:
    case VP_ID_STATUS:
    case VP_ID_ORBIT:
    case VP_ID_LOOP:
    case VP_ID_SHAPE:
    case VP_ID_SHAPEQ:
    case VP_ID_ACK:
    case VP_ID_HB(VP_NODE_FW):
    case VP_ID_EMCY(VP_NODE_FW):
    case VP_ID_FRESH(VP_NODE_FW):
    case VP_ID_SDO_TX(VP_NODE_FW):
        return VP_NODE_FW;
    case VP_ID_CMD:
    case VP_ID_SDO_RX(VP_NODE_PLANT):
    case VP_ID_SDO_RX(VP_NODE_FW):
    case VP_ID_HB(VP_NODE_TOOL):
        return VP_NODE_TOOL;
    default:
        return 0u;
    }
}

double vp_bus_load_pct(const vp_frame_desc_t *set, size_t n, uint32_t bitrate)
{
    if (bitrate == 0u) {
        return 0.0;
    }
    double bits_per_s = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (set[i].period_us != 0u) {
            bits_per_s += (double)vp_frame_bits_worst(set[i].dlc) * 1e6 / (double)set[i].period_us;
        }
    }
    return 100.0 * bits_per_s / (double)bitrate;
}
