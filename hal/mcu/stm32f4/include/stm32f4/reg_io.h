/*
 * Register access of the peripheral drivers that have host tests (bxCAN). On the target a
 * plain volatile access; in a host test build (STM32F4_REG_MODEL defined) every access goes
 * to the test's register model, which implements what the reference manual gives for the
 * bits the driver uses (tests/unit/bxcan_model.c).
 */
#ifndef STM32F4_REG_IO_H
#define STM32F4_REG_IO_H

#include <stdint.h>

#ifdef STM32F4_REG_MODEL
uint32_t reg_model_read(const volatile uint32_t *reg);
void reg_model_write(volatile uint32_t *reg, uint32_t v);
#define REG_RD(reg) reg_model_read(&(reg))
#define REG_WR(reg, v) reg_model_write(&(reg), (v))
#else
#define REG_RD(reg) (reg)
#define REG_WR(reg, v) ((reg) = (v))
#endif
/* a short critical section against the driver's own interrupt handlers */
#ifdef STM32F4_REG_MODEL
#define REG_IRQ_SAVE() 0u /* host tests call the handlers explicitly, never concurrently */
#define REG_IRQ_RESTORE(s) ((void)(s))
#else
static inline uint32_t reg_irq_save(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}
#define REG_IRQ_SAVE() reg_irq_save()
#define REG_IRQ_RESTORE(s) __asm__ volatile("msr primask, %0" ::"r"(s) : "memory")
#endif
#define REG_SET(reg, bits) REG_WR(reg, REG_RD(reg) | (bits))
#define REG_CLR(reg, bits) REG_WR(reg, REG_RD(reg) & ~(uint32_t)(bits))

#endif
