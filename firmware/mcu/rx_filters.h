/*
 * The acceptance filters of the controller on a CAN controller with hardware filters (the
 * image's bxCAN): every frame the controller core or fwhost consumes, and the controller's own
 * ids (the duplicate-node check); other nodes' traffic never interrupts it.
 */
#ifndef VP_MCU_RX_FILTERS_H
#define VP_MCU_RX_FILTERS_H

#include "hal/can.h"
#include "vp/proto.h"

/* a bxCAN never receives its own transmissions: a match on one of the controller's own ids is
 * another sender (FAULT DUP_NODE) */
static const hal_can_filter_t vp_mcu_rx_filters[] = {
    {VP_ID_SYNC, 0x7FCu},               /* 0x080 SYNC, 0x081 the plant's EMCY, 0x082 own EMCY */
    {VP_ID_ENC, 0x7FCu},                /* 0x181 ENC, 0x182 own TORQUE */
    {VP_ID_ACC, 0x7FCu},                /* 0x281 ACC, 0x282 own STATUS */
    {VP_ID_DISP, 0x7FCu},               /* 0x381 (a tick frame for the stale-tick rule), ORBIT */
    {VP_ID_LOOP, 0x7FFu},               /* 0x482 own LOOP */
    {VP_ID_ENCF, 0x7FCu},               /* 0x1C1 ENCF (interpolating input), 0x1C2 own ACK */
    {VP_ID_FRESH(0), 0x7FCu},           /* 0x2C1 the plant's epoch token, 0x2C2 own FRESH */
    {VP_ID_CMD, 0x7FFu},                /* 0x202 */
    {VP_ID_SDO_RX(VP_NODE_FW), 0x7FFu}, /* 0x602 */
    {VP_ID_SDO_TX(VP_NODE_FW), 0x7FFu}, /* 0x582 own SDO answers */
    {VP_ID_HB(0), 0x780u},              /* 0x700..0x77F heartbeats */
};
#define VP_MCU_RX_FILTERS (sizeof vp_mcu_rx_filters / sizeof vp_mcu_rx_filters[0])

#endif
