/*
 * STM32F405 startup: vector table, .data copy, .bss clear, FPU on, stack painting, and
 * the fault handlers. No C library start files (-nostartfiles), no heap.
 */
#include "stm32f4/mcu.h"
#include "stm32f4/regs.h"

#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack;
int main(void);

#define STACK_PAINT 0xC5C5C5C5u

mcu_fault_record_t mcu_fault_record __attribute__((section(".noinit")));

void Reset_Handler(void);
void Default_Handler(void);
void NMI_Handler(void);
void HardFault_Handler(void);
void MemManage_Handler(void);
void BusFault_Handler(void);
void UsageFault_Handler(void);
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));
void SVC_Handler(void) __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler(void) __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler(void) __attribute__((weak, alias("Default_Handler")));
void CAN1_TX_IRQHandler(void) __attribute__((weak, alias("Default_Handler")));
void CAN1_RX0_IRQHandler(void) __attribute__((weak, alias("Default_Handler")));
void CAN1_SCE_IRQHandler(void) __attribute__((weak, alias("Default_Handler")));
void USART1_IRQHandler(void) __attribute__((weak, alias("Default_Handler")));
void USART2_IRQHandler(void) __attribute__((weak, alias("Default_Handler")));

typedef void (*vector_t)(void);
#define NIRQ 82 /* STM32F405/407 */

/* the vector table: SP, 15 core exceptions, the device interrupts */
__attribute__((section(".isr_vector"), used)) static const vector_t vectors[16 + NIRQ] = {
    [0] = (vector_t)(uintptr_t)&_estack,
    [1] = Reset_Handler,
    [2] = NMI_Handler,
    [3] = HardFault_Handler,
    [4] = MemManage_Handler,
    [5] = BusFault_Handler,
    [6] = UsageFault_Handler,
    [11] = SVC_Handler,
    [12] = DebugMon_Handler,
    [14] = PendSV_Handler,
    [15] = SysTick_Handler,
    [16 + IRQ_CAN1_TX] = CAN1_TX_IRQHandler,
    [16 + IRQ_CAN1_RX0] = CAN1_RX0_IRQHandler,
    [16 + IRQ_CAN1_SCE] = CAN1_SCE_IRQHandler,
    [16 + IRQ_USART1] = USART1_IRQHandler,
    [16 + IRQ_USART2] = USART2_IRQHandler,
};

static uint32_t current_sp(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

void Reset_Handler(void)
{
    /* FPU: full access for CP10/CP11, before any floating-point instruction */
    CM_CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    uint32_t *src = &_sidata;
    for (uint32_t *dst = &_sdata; dst < &_edata;) {
        *dst++ = *src++;
    }
    for (uint32_t *dst = &_sbss; dst < &_ebss;) {
        *dst++ = 0u;
    }
    /* paint the unused stack (below the present frame, with a margin) */
    const uint32_t limit = current_sp() - 64u;
    for (uint32_t *p = &_sstack; (uint32_t)(uintptr_t)p < limit;) {
        *p++ = STACK_PAINT;
    }
    /* the configurable faults get their own handlers; divide by zero traps */
    CM_SCB->SHCSR |= SCB_SHCSR_FAULTS_ENA;
    CM_SCB->CCR |= SCB_CCR_DIV_0_TRP;
    (void)main();
    for (;;) {
        __asm__ volatile("wfi");
    }
}

uint32_t mcu_stack_size(void)
{
    return (uint32_t)((uintptr_t)&_estack - (uintptr_t)&_sstack);
}

uint32_t mcu_stack_high_water(void)
{
    const uint32_t *p = &_sstack;
    while (p < &_estack && *p == STACK_PAINT) {
        p++;
    }
    return (uint32_t)((uintptr_t)&_estack - (uintptr_t)p);
}

void Default_Handler(void)
{
    mcu_fault(MCU_FAULT_UNEXPECTED_IRQ, 0u);
}

void NMI_Handler(void)
{
    mcu_fault(MCU_FAULT_NMI, 0u);
}

/* the fault handlers find the stacked exception frame (MSP or PSP by EXC_RETURN bit 2)
 * and pass its PC on */
void mcu_fault_entry(const uint32_t *frame, uint32_t kind);
void mcu_fault_entry(const uint32_t *frame, uint32_t kind)
{
    mcu_fault(kind, frame[6]);
}

#define FAULT_TRAMPOLINE(name, kind)                                                               \
    __attribute__((naked)) void name(void)                                                         \
    {                                                                                              \
        __asm__ volatile("tst lr, #4\n\t"                                                          \
                         "ite eq\n\t"                                                              \
                         "mrseq r0, msp\n\t"                                                       \
                         "mrsne r0, psp\n\t"                                                       \
                         "mov r1, %0\n\t"                                                          \
                         "b mcu_fault_entry\n\t" ::"i"(kind));                                     \
    }
FAULT_TRAMPOLINE(HardFault_Handler, MCU_FAULT_HARD)
FAULT_TRAMPOLINE(MemManage_Handler, MCU_FAULT_MEM)
FAULT_TRAMPOLINE(BusFault_Handler, MCU_FAULT_BUS)
FAULT_TRAMPOLINE(UsageFault_Handler, MCU_FAULT_USAGE)

void mcu_fault(uint32_t kind, uint32_t pc)
{
    __asm__ volatile("cpsid i" ::: "memory");
    if (mcu_fault_record.magic != MCU_FAULT_MAGIC) {
        mcu_fault_record.count = 0u; /* power-on: the section holds garbage */
    }
    mcu_fault_record.magic = MCU_FAULT_MAGIC;
    mcu_fault_record.kind = kind;
    mcu_fault_record.pc = pc;
    mcu_fault_record.cfsr = CM_SCB->CFSR;
    mcu_fault_record.hfsr = CM_SCB->HFSR;
    mcu_fault_record.bfar = CM_SCB->BFAR;
    mcu_fault_record.count++;
    /* the application leaves the drives at zero torque (polled, no interrupts) */
    mcu_fault_hook(&mcu_fault_record);
    /* no watchdog feed from here on: the independent watchdog resets the chip */
    for (;;) {
        __asm__ volatile("wfi");
    }
}

__attribute__((weak)) void mcu_fault_hook(const mcu_fault_record_t *r)
{
    (void)r;
}
