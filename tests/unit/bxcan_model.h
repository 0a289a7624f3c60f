/*
 * A register model of the STM32F4 bxCAN (RM0090 ch. 32) for host tests of the driver. The
 * driver's REG_RD/REG_WR land in reg_model_read/write (STM32F4_REG_MODEL builds), which give
 * the bits the driver uses the reference manual's behaviour:
 *  - MCR.RESET restores the reset values (sleep mode); INRQ -> MSR.INAK, SLEEP -> MSR.SLAK;
 *    leaving initialisation needs an idle bus (bus_idle), and in bus-off with ABOM clear it
 *    arms the recovery that 128 x 11 recessive bits complete (bxcan_model_recessive)
 *  - BTR is written only in initialisation mode; FM1R/FS1R/FFA1R only with FMR.FINIT; a
 *    filter bank's FR1/FR2 only with FINIT or the bank inactive (ignored writes are counted)
 *  - TX mailboxes: TIR/TDTR/TDLR/TDHR writable only while the mailbox is empty (TME); TXRQ
 *    makes it pending; TSR.CODE names the next empty one; RQCPx write-1 clears RQCP, TXOK,
 *    ALST, TERR; ABRQx aborts a pending request; the bus sends pending mailboxes in request
 *    order with TXFP, by identifier without it
 *  - RX FIFO 0: three deep, acceptance filtering by the active banks (32-bit mask and list
 *    modes), FMP count, FULL, FOVR on a fourth frame (RFLM clear: the last one is
 *    overwritten, set: the new one discarded), RFOM releases the output mailbox
 *  - ESR: TEC/REC from the error counters, EWGF >= 96, EPVF > 127, BOFF > 255; LEC writable
 *  - interrupt lines from IER and the flags (TX: TMEIE and RQCP, RX0: FMPIE0 and FMP, FFIE0
 *    and FULL, FOVIE0 and FOVR, SCE: ERRIE and ERRI)
 */
#ifndef BXCAN_MODEL_H
#define BXCAN_MODEL_H

#include "stm32f4/bxcan.h"

#include <stdbool.h>
#include <stdint.h>

#define MODEL_BUS_MAX 256

typedef struct {
    stm32_can_t regs; /* what the driver sees (its stm32_can_t pointer) */
    /* behaviour switches */
    bool inak_stuck; /* INRQ never acknowledged (no clock, no peripheral) */
    bool bus_idle;   /* recessive bus: leaving initialisation completes */
    /* internal state */
    vp_can_frame_t fifo[3];
    unsigned fifo_n;
    uint32_t tx_seq[3]; /* request order of the pending mailboxes */
    uint32_t seq;
    bool tx_pending[3];
    unsigned tec, rec;
    bool boff, recovery_armed;
    unsigned recessive; /* 11-bit recessive sequences seen while recovering */
    /* observations */
    vp_can_frame_t bus[MODEL_BUS_MAX]; /* frames the controller put on the bus */
    unsigned bus_n;
    unsigned ignored_writes; /* writes the hardware would ignore (wrong mode) */
    unsigned inrq_entries;   /* times initialisation mode was entered */
    unsigned reads, writes;
} bxcan_model_t;

void bxcan_model_init(bxcan_model_t *m); /* reset values; the model the hooks act on */
/* the bus transmits up to n pending mailboxes (priority order); returns how many */
unsigned bxcan_model_transmit(bxcan_model_t *m, unsigned n);
/* a frame arrives from the bus; true when a filter accepted it into FIFO 0 */
bool bxcan_model_receive(bxcan_model_t *m, const vp_can_frame_t *f);
void bxcan_model_set_errors(bxcan_model_t *m, unsigned tec, unsigned rec);
void bxcan_model_recessive(bxcan_model_t *m, unsigned sequences);
bool bxcan_model_irq_tx(const bxcan_model_t *m);
bool bxcan_model_irq_rx0(const bxcan_model_t *m);
bool bxcan_model_irq_sce(const bxcan_model_t *m);
/* calls the driver's handlers while their lines are asserted; false if a line stays
 * asserted after 16 calls (a handler that does not acknowledge) */
bool bxcan_model_service(bxcan_model_t *m, bxcan_t *d);

#endif
