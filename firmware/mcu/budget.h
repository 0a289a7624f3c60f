/*
 * Cycle budget of the control tick on the MCU: every vp_fw_step is timed with the TIM2
 * counter (linked with -Wl,--wrap=vp_fw_step) and accounted by the controller state after
 * the step. Under QEMU with -icount shift=0 one count is one instruction; on the chip one
 * count is one 84 MHz APB1 timer tick (two core cycles at 168 MHz).
 */
#ifndef VP_MCU_BUDGET_H
#define VP_MCU_BUDGET_H

#include "vp/fw.h"

#include <stdint.h>

enum { BUDGET_SPINUP, BUDGET_STEP, BUDGET_LOCKED, BUDGET_OTHER, BUDGET_CLASSES };
#define BUDGET_LIMIT 5000u /* the goal per tick */

typedef struct {
    uint32_t max, max_tick, n, over;
    uint64_t sum;
} budget_class_t;

typedef struct {
    budget_class_t c[BUDGET_CLASSES];
    uint32_t overhead; /* counts of the measurement itself, subtracted */
} budget_t;

extern budget_t vp_mcu_budget;
void budget_init(void);
/* the class of the tick just stepped: SPINUP, STEP (LOCKED while the gamma reference moves),
 * LOCKED (steady), OTHER (BOOT, IDLE, STOPPING, FAULT) */
int budget_class(const vp_fw_t *fw);
const char *budget_class_name(int c);

#endif
