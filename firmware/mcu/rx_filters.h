/*
 * The acceptance filters of the controller on a CAN controller with hardware filters (the
 * image's bxCAN): every frame the controller core or fwhost consumes, nothing else (the
 * controller's own answers and other nodes' traffic never interrupt it).
 */
#ifndef VP_MCU_RX_FILTERS_H
#define VP_MCU_RX_FILTERS_H

#include "hal/can.h"
#include "vp/proto.h"

static const hal_can_filter_t vp_mcu_rx_filters[] = {
    {VP_ID_SYNC, 0x7FEu},               /* 0x080 SYNC and 0x081 the plant's EMCY */
    {VP_ID_ENC, 0x7FFu},                /* 0x181 */
    {VP_ID_ACC, 0x7FFu},                /* 0x281 */
    {VP_ID_DISP, 0x7FFu},               /* 0x381 (a tick frame for the stale-tick rule) */
    {VP_ID_CMD, 0x7FFu},                /* 0x202 */
    {VP_ID_SDO_RX(VP_NODE_FW), 0x7FFu}, /* 0x602 */
    {VP_ID_HB(0), 0x780u},              /* 0x700..0x77F heartbeats */
};
#define VP_MCU_RX_FILTERS (sizeof vp_mcu_rx_filters / sizeof vp_mcu_rx_filters[0])

#endif
