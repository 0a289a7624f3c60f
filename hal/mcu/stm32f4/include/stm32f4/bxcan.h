/*
 * bxCAN driver (STM32F4 CAN1) behind hal/can.h.
 *  - bit timing computed from the APB1 clock (42 MHz: 500 kbit/s and 1 Mbit/s at 85.7 %)
 *  - acceptance filters from hal_can_set_filters (one 32-bit mask bank per filter, FIFO 0);
 *    a filter with id and mask <= 0x7FF matches standard frames only (IDE compared)
 *  - TX: a software queue over the three mailboxes, sent in request order (TXFP), refilled
 *    from the TX interrupt
 *  - RX: FIFO 0 interrupt into a lock-free single-producer ring; ring overflow and FIFO
 *    overrun are counted
 *  - errors: TEC/REC, last error code, error state from ESR; bus-off: pending frames are
 *    dropped (counted), then recovery after recovery_ms by leaving and re-entering
 *    operation (hardware waits for 128 x 11 recessive bits), the delay doubling up to
 *    recovery_max_ms while bus-off repeats within a second of recovering
 * All waits on the peripheral are bounded (BXCAN_WAIT_LOOPS polls).
 */
#ifndef STM32F4_BXCAN_H
#define STM32F4_BXCAN_H

#include "hal/can.h"
#include "stm32f4/regs.h"

#include <stdbool.h>
#include <stdint.h>

#define BXCAN_WAIT_LOOPS 100000u
#define BXCAN_RX_RING 64u  /* frames, power of two */
#define BXCAN_TX_QUEUE 32u /* frames, power of two, beyond the three mailboxes */
#define BXCAN_BANKS 14u    /* CAN1's share of the 28 banks (CAN2SB = 14, the reset value) */

typedef struct {
    uint32_t brp;      /* prescaler 1..1024 */
    uint32_t bs1, bs2; /* time quanta after the sync segment: 1..16, 1..8 */
    uint32_t sjw;      /* 1..4 */
    uint32_t btr;      /* the BTR register value (mode bits clear) */
    uint32_t sample_permille;
} bxcan_timing_t;

/* exact bit rates only; among them the sample point nearest sample_permille, then the most
 * time quanta per bit. 0 ok, -1 when the clock cannot make the bit rate exactly */
int bxcan_timing(uint32_t pclk_hz, uint32_t bitrate, uint32_t sample_permille, bxcan_timing_t *t);

typedef struct {
    uint32_t pclk_hz;
    uint32_t bitrate;
    uint32_t sample_permille; /* 0: 875 (CANopen) */
    bool loopback, silent;    /* test modes (LBKM, SILM) */
    uint32_t recovery_ms;     /* 0: 100 */
    uint32_t recovery_max_ms; /* 0: 1600 */
} bxcan_cfg_t;

typedef struct {
    uint32_t rx_overflow;  /* the RX ring was full: frame dropped */
    uint32_t fifo_overrun; /* FOVR0: the hardware FIFO lost a frame */
    uint32_t tx_queue_full;
    uint32_t tx_aborted;    /* dropped at bus-off */
    uint32_t tx_lost_arb;   /* ALST seen */
    uint32_t tx_error;      /* TERR seen */
    uint32_t bus_off;       /* bus-off entries */
    uint32_t recoveries;    /* recovery sequences started */
    uint32_t tec, rec, lec; /* last read of the error counters and last error code */
} bxcan_stats_t;

typedef struct {
    hal_can_t can; /* hal_can_send/recv/set_filters/state on &drv.can */
    stm32_can_t *r;
    bxcan_cfg_t cfg;
    bxcan_timing_t timing;
    vp_can_frame_t rx[BXCAN_RX_RING];
    volatile uint32_t rx_head, rx_tail; /* head: RX interrupt, tail: main */
    vp_can_frame_t txq[BXCAN_TX_QUEUE];
    volatile uint32_t tx_head, tx_tail; /* head: main, tail: TX refill (interrupts masked) */
    bxcan_stats_t st;
    bool started, bus_off, recovering;
    uint32_t t_bus_off, t_recovered, recovery_delay_ms;
} bxcan_t;

/* resets the peripheral and configures it (leaves sleep, init mode, timing, accept-all filter,
 * operation). 0 ok; -ETIMEDOUT when an acknowledge never came (no peripheral, no clock, or the
 * bus never idle): the port is then STOPPED and send fails. Interrupt enables are set; the
 * caller enables the NVIC lines and calls the ISRs below. */
int bxcan_open(bxcan_t *d, stm32_can_t *regs, const bxcan_cfg_t *cfg);
void bxcan_isr_rx0(bxcan_t *d);
void bxcan_isr_tx(bxcan_t *d);
void bxcan_isr_sce(bxcan_t *d);
/* from the main loop every tick: error state, bus-off entry and the recovery policy */
void bxcan_poll(bxcan_t *d, uint32_t now_ms);

#endif
