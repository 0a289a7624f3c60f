/* Cycle budget of vp_fw_step (budget.h). */
#include "budget.h"

#include "stm32f4/mcu.h"

#include <string.h>

budget_t vp_mcu_budget;

size_t __real_vp_fw_step(vp_fw_t *fw, uint32_t now_us, const vp_can_frame_t *rx, size_t nrx,
                         vp_can_frame_t *tx, size_t cap);
size_t __wrap_vp_fw_step(vp_fw_t *fw, uint32_t now_us, const vp_can_frame_t *rx, size_t nrx,
                         vp_can_frame_t *tx, size_t cap);

void budget_init(void)
{
    memset(&vp_mcu_budget, 0, sizeof vp_mcu_budget);
    uint32_t best = 0xFFFFFFFFu;
    for (int i = 0; i < 4; i++) {
        const uint32_t a = mcu_cycles();
        const uint32_t b = mcu_cycles();
        if (b - a < best) {
            best = b - a;
        }
    }
    vp_mcu_budget.overhead = best;
}

int budget_class(const vp_fw_t *fw)
{
    switch (fw->state) {
    case VP_ST_SPINUP:
        return BUDGET_SPINUP;
    case VP_ST_LOCKED:
        return (fw->gamma_ref_q16 != fw->gamma_tgt_q16 || fw->gamma_rate != 0.0f) ? BUDGET_STEP
                                                                                  : BUDGET_LOCKED;
    default:
        return BUDGET_OTHER;
    }
}

const char *budget_class_name(int c)
{
    static const char *const names[BUDGET_CLASSES] = {"spinup", "step", "locked", "other"};
    return c >= 0 && c < BUDGET_CLASSES ? names[c] : "?";
}

size_t __wrap_vp_fw_step(vp_fw_t *fw, uint32_t now_us, const vp_can_frame_t *rx, size_t nrx,
                         vp_can_frame_t *tx, size_t cap)
{
    const uint32_t t0 = mcu_cycles();
    const size_t n = __real_vp_fw_step(fw, now_us, rx, nrx, tx, cap);
    uint32_t dt = mcu_cycles() - t0;
    dt = dt > vp_mcu_budget.overhead ? dt - vp_mcu_budget.overhead : 0u;
    budget_class_t *c = &vp_mcu_budget.c[budget_class(fw)];
    if (dt > c->max) {
        c->max = dt;
        c->max_tick = fw->ticks;
    }
    c->n++;
    c->sum += dt;
    c->over += dt > BUDGET_LIMIT ? 1u : 0u;
    return n;
}
