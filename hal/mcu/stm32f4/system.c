/* STM32F405 clock tree, SysTick, TIM2 counter, IWDG, NVIC (hal/mcu/stm32f4/mcu.h). */
#include "stm32f4/mcu.h"

#define READY_LOOPS 100000u /* polls per ready flag: ~ms at 16 MHz, never forever */

static bool wait_set(REG32 *reg, uint32_t bits, uint32_t want, uint32_t *loops)
{
    for (uint32_t i = 0; i < READY_LOOPS; i++) {
        (*loops)++;
        if ((*reg & bits) == want) {
            return true;
        }
    }
    return false;
}

static void clock_hsi(mcu_clock_t *clk, mcu_clock_src_t src, uint32_t hz)
{
    stm32_rcc_t *rcc = STM32_RCC;
    rcc->CR &= ~(RCC_CR_PLLON | RCC_CR_HSEON);
    clk->src = src;
    clk->sysclk_hz = hz;
    clk->pclk1_hz = src == MCU_CLOCK_EMULATED ? hz / 4u : hz;
    clk->pclk2_hz = src == MCU_CLOCK_EMULATED ? hz / 2u : hz;
}

void mcu_clock_init(mcu_clock_t *clk)
{
    stm32_rcc_t *rcc = STM32_RCC;
    clk->wait_loops = 0;
    /* running from HSI after reset, so HSIRDY must read 1 on the chip */
    if ((rcc->CR & RCC_CR_HSIRDY) == 0u && rcc->CR == 0u && rcc->CFGR == 0u) {
        clock_hsi(clk, MCU_CLOCK_EMULATED, MCU_SYSCLK_HZ);
        return;
    }
    rcc->CR |= RCC_CR_HSEON;
    if (!wait_set(&rcc->CR, RCC_CR_HSERDY, RCC_CR_HSERDY, &clk->wait_loops)) {
        clock_hsi(clk, MCU_CLOCK_HSI, MCU_HSI_HZ);
        return;
    }
    /* VCO in = HSE / M = 1 MHz, VCO = 336 MHz, SYSCLK = VCO / 2, USB/SDIO = VCO / 7 */
    const uint32_t m = MCU_HSE_HZ / 1000000u, n = 336u, p = 2u, q = 7u;
    rcc->PLLCFGR = m | (n << 6) | (((p / 2u) - 1u) << 16) | RCC_PLLCFGR_SRC_HSE | (q << 24);
    /* AHB /1, APB1 /4 (42 MHz, max 42), APB2 /2 (84 MHz, max 84) */
    rcc->CFGR = RCC_CFGR_PPRE1_DIV4 | RCC_CFGR_PPRE2_DIV2;
    rcc->CR |= RCC_CR_PLLON;
    if (!wait_set(&rcc->CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY, &clk->wait_loops)) {
        rcc->CFGR = 0u;
        clock_hsi(clk, MCU_CLOCK_HSI, MCU_HSI_HZ);
        return;
    }
    /* 5 wait states at 168 MHz and 3.3 V, caches and prefetch on, before switching */
    STM32_FLASH->ACR = FLASH_ACR_LATENCY_5WS | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
    rcc->CFGR |= RCC_CFGR_SW_PLL;
    if (!wait_set(&rcc->CFGR, RCC_CFGR_SWS_MASK, RCC_CFGR_SWS_PLL, &clk->wait_loops)) {
        rcc->CFGR = 0u;
        clock_hsi(clk, MCU_CLOCK_HSI, MCU_HSI_HZ);
        return;
    }
    clk->src = MCU_CLOCK_PLL_HSE;
    clk->sysclk_hz = MCU_SYSCLK_HZ;
    clk->pclk1_hz = MCU_SYSCLK_HZ / 4u;
    clk->pclk2_hz = MCU_SYSCLK_HZ / 2u;
}

static volatile uint32_t ms_count;

void SysTick_Handler(void);
void SysTick_Handler(void)
{
    ms_count++;
}

void mcu_tick_init(uint32_t sysclk_hz)
{
    CM_SYSTICK->CTRL = 0u;
    CM_SYSTICK->LOAD = sysclk_hz / 1000u - 1u;
    CM_SYSTICK->VAL = 0u;
    CM_SCB->SHP[11] = 0x40u; /* SysTick below the CAN/UART receive interrupts */
    CM_SYSTICK->CTRL = SYSTICK_CTRL_ENABLE | SYSTICK_CTRL_TICKINT | SYSTICK_CTRL_CLKSOURCE;
}

uint32_t mcu_ms(void)
{
    return ms_count;
}

void mcu_cycles_init(void)
{
    STM32_RCC->APB1ENR |= RCC_APB1ENR_TIM2;
    (void)STM32_RCC->APB1ENR;
    stm32_tim_t *t = STM32_TIM2;
    t->CR1 = 0u;
    t->PSC = 0u;
    t->ARR = 0xFFFFFFFFu;
    t->EGR = TIM_EGR_UG;
    t->CR1 = TIM_CR1_CEN;
}

void mcu_iwdg_start(uint32_t timeout_ms)
{
    if (timeout_ms > 4095u) {
        timeout_ms = 4095u;
    }
    stm32_iwdg_t *w = STM32_IWDG;
    w->KR = IWDG_KEY_START; /* starts LSI and the watchdog; cannot be stopped */
    w->KR = IWDG_KEY_ACCESS;
    w->PR = 3u; /* /32: 1 kHz from the 32 kHz LSI */
    w->RLR = timeout_ms;
    w->KR = IWDG_KEY_RELOAD;
}

bool mcu_reset_by_watchdog(void)
{
    const bool wd = (STM32_RCC->CSR & RCC_CSR_IWDGRSTF) != 0u;
    STM32_RCC->CSR |= RCC_CSR_RMVF;
    return wd;
}

void mcu_irq_enable(int irq, uint8_t prio)
{
    CM_NVIC_IPR[irq] = prio;
    CM_NVIC_ISER[(unsigned)irq >> 5] = 1u << ((unsigned)irq & 31u);
}
