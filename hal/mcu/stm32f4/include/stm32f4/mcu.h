/*
 * hal/mcu/stm32f4: the board services of the STM32F405 image -- clock tree, 1 kHz tick,
 * independent watchdog, a free-running counter for cycle budgets, USARTs, fault record.
 * No heap, no OS; everything is statically allocated by the caller or in here.
 */
#ifndef STM32F4_MCU_H
#define STM32F4_MCU_H

#include "stm32f4/regs.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* ---- clock ---------------------------------------------------------------- */
#define MCU_HSE_HZ 8000000u /* board crystal (STM32F4 Discovery; change for another board) */
#define MCU_SYSCLK_HZ 168000000u
#define MCU_HSI_HZ 16000000u

typedef enum {
    MCU_CLOCK_PLL_HSE = 0, /* 168 MHz from the crystal: AHB 168, APB1 42, APB2 84 MHz */
    MCU_CLOCK_HSI,         /* the crystal or the PLL did not start in time: 16 MHz HSI */
    MCU_CLOCK_EMULATED     /* RCC reads all-zero (HSIRDY clear while running: no real RCC,
                            * e.g. QEMU netduinoplus2); the emulator's 168 MHz assumed */
} mcu_clock_src_t;

typedef struct {
    mcu_clock_src_t src;
    uint32_t sysclk_hz, pclk1_hz, pclk2_hz;
    uint32_t wait_loops; /* polls spent waiting for ready flags */
} mcu_clock_t;

/* HSE -> PLL -> 168 MHz with bounded waits (every ready flag has a timeout) */
void mcu_clock_init(mcu_clock_t *clk);

/* ---- time ------------------------------------------------------------------ */
/* SysTick at 1 kHz from the core clock; mcu_ms() counts its interrupts */
void mcu_tick_init(uint32_t sysclk_hz);
uint32_t mcu_ms(void);
/* free-running 32-bit count of TIM2 without prescaler (APB1 timer clock, 84 MHz on the chip;
 * QEMU's model counts virtual nanoseconds, = instructions with -icount shift=0) */
void mcu_cycles_init(void);
static inline uint32_t mcu_cycles(void)
{
    return STM32_TIM2->CNT;
}

/* ---- independent watchdog ------------------------------------------------- */
/* LSI (32 kHz) / 32 -> 1 ms per count; timeout_ms up to 4095 */
void mcu_iwdg_start(uint32_t timeout_ms);
static inline void mcu_iwdg_feed(void)
{
    STM32_IWDG->KR = IWDG_KEY_RELOAD;
}
bool mcu_reset_by_watchdog(void); /* and clears the reset flags */

/* ---- interrupts ------------------------------------------------------------ */
void mcu_irq_enable(int irq, uint8_t prio);
static inline uint32_t mcu_irq_save(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
    return primask;
}
static inline void mcu_irq_restore(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" ::"r"(primask) : "memory");
}
static inline void mcu_wait_for_interrupt(void)
{
    __asm__ volatile("wfi" ::: "memory");
}

/* ---- USART: RX interrupt into a byte ring, TX from a ring drained by polling -- */
#define MCU_UART_RX_SIZE 256u  /* power of two: 1.2 ms at 2 Mbit/s, drained every loop */
#define MCU_UART_TX_SIZE 1024u /* power of two: a tick's answers and a report line */
typedef struct {
    stm32_usart_t *r;
    volatile uint8_t rx[MCU_UART_RX_SIZE];
    volatile uint32_t rx_head, rx_tail; /* head: ISR, tail: main */
    uint8_t tx[MCU_UART_TX_SIZE];
    uint32_t tx_head, tx_tail; /* main only */
    volatile uint32_t rx_overflow, rx_overrun;
    uint32_t tx_overflow;
} mcu_uart_t;

/* USART1 (APB2) or USART2 (APB1), 8N1, pins PA9/PA10 or PA2/PA3 (AF7) */
void mcu_uart_init(mcu_uart_t *u, stm32_usart_t *r, uint32_t pclk_hz, uint32_t baud, int irq);
void mcu_uart_isr(mcu_uart_t *u);
/* 1 byte read, 0 none */
int mcu_uart_getc(mcu_uart_t *u, uint8_t *c);
/* queue bytes (counted in tx_overflow when the ring is full); then mcu_uart_flush */
void mcu_uart_write(mcu_uart_t *u, const void *buf, size_t n);
void mcu_uart_puts(mcu_uart_t *u, const char *s);
void mcu_uart_put_u32(mcu_uart_t *u, uint32_t v);
/* moves queued bytes into the data register while it is empty; never waits */
void mcu_uart_flush(mcu_uart_t *u);
/* for the fault path: everything queued, polled, with a bounded wait */
void mcu_uart_drain(mcu_uart_t *u);
bool mcu_uart_rx_pending(const mcu_uart_t *u);

/* ---- faults ------------------------------------------------------------------ */
#define MCU_FAULT_MAGIC 0x46415554u
enum {
    MCU_FAULT_HARD = 1,
    MCU_FAULT_MEM,
    MCU_FAULT_BUS,
    MCU_FAULT_USAGE,
    MCU_FAULT_NMI,
    MCU_FAULT_UNEXPECTED_IRQ
};
typedef struct {
    uint32_t magic, kind, pc, cfsr, hfsr, bfar, count;
} mcu_fault_record_t;
extern mcu_fault_record_t mcu_fault_record; /* .noinit: kept over the watchdog reset */
/* records the fault, calls mcu_fault_hook, then waits for the watchdog reset */
void mcu_fault(uint32_t kind, uint32_t pc) __attribute__((noreturn));
/* the application's safe stop (weak default: nothing); runs with interrupts off */
void mcu_fault_hook(const mcu_fault_record_t *r);

/* ---- stack --------------------------------------------------------------------- */
uint32_t mcu_stack_size(void);
uint32_t mcu_stack_high_water(void); /* bytes ever used, from the painted pattern */

#endif
