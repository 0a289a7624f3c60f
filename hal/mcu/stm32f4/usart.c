/* STM32F4 USART: RX interrupt into a lock-free byte ring, TX ring drained by polling. */
#include "stm32f4/mcu.h"

#include <string.h>

static void pins(stm32_usart_t *r)
{
    stm32_rcc_t *rcc = STM32_RCC;
    rcc->AHB1ENR |= RCC_AHB1ENR_GPIOA;
    stm32_gpio_t *g = STM32_GPIOA;
    const unsigned tx = r == STM32_USART1 ? 9u : 2u, rx = tx + 1u;
    if (r == STM32_USART1) {
        rcc->APB2ENR |= RCC_APB2ENR_USART1;
    } else {
        rcc->APB1ENR |= RCC_APB1ENR_USART2;
    }
    const unsigned pinv[2] = {tx, rx};
    for (unsigned k = 0; k < 2u; k++) {
        const unsigned p = pinv[k];
        g->MODER = (g->MODER & ~(3u << (2u * p))) | (2u << (2u * p)); /* alternate function */
        g->AFR[p >> 3] = (g->AFR[p >> 3] & ~(0xFu << (4u * (p & 7u)))) | (7u << (4u * (p & 7u)));
    }
}

void mcu_uart_init(mcu_uart_t *u, stm32_usart_t *r, uint32_t pclk_hz, uint32_t baud, int irq)
{
    memset((void *)u, 0, sizeof *u);
    u->r = r;
    pins(r);
    r->CR1 = 0u;
    r->BRR = (pclk_hz + baud / 2u) / baud; /* oversampling by 16: mantissa.fraction */
    r->CR1 = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    mcu_irq_enable(irq, 0x20u);
}

void mcu_uart_isr(mcu_uart_t *u)
{
    stm32_usart_t *r = u->r;
    uint32_t sr = r->SR;
    while (sr & (USART_SR_RXNE | USART_SR_ORE)) {
        const uint8_t c = (uint8_t)r->DR; /* reading DR clears RXNE and ORE */
        if (sr & USART_SR_ORE) {
            u->rx_overrun++;
        }
        const uint32_t h = u->rx_head;
        if (h - u->rx_tail < MCU_UART_RX_SIZE) {
            u->rx[h & (MCU_UART_RX_SIZE - 1u)] = c;
            __asm__ volatile("" ::: "memory"); /* the byte before the index */
            u->rx_head = h + 1u;
        } else {
            u->rx_overflow++;
        }
        sr = r->SR;
    }
}

int mcu_uart_getc(mcu_uart_t *u, uint8_t *c)
{
    const uint32_t t = u->rx_tail;
    if (t == u->rx_head) {
        return 0;
    }
    *c = u->rx[t & (MCU_UART_RX_SIZE - 1u)];
    __asm__ volatile("" ::: "memory");
    u->rx_tail = t + 1u;
    return 1;
}

bool mcu_uart_rx_pending(const mcu_uart_t *u)
{
    return u->rx_tail != u->rx_head;
}

void mcu_uart_write(mcu_uart_t *u, const void *buf, size_t n)
{
    const uint8_t *b = buf;
    for (size_t i = 0; i < n; i++) {
        if (u->tx_head - u->tx_tail >= MCU_UART_TX_SIZE) {
            mcu_uart_flush(u);
            if (u->tx_head - u->tx_tail >= MCU_UART_TX_SIZE) {
                u->tx_overflow += (uint32_t)(n - i);
                return;
            }
        }
        u->tx[u->tx_head++ & (MCU_UART_TX_SIZE - 1u)] = b[i];
    }
}

void mcu_uart_puts(mcu_uart_t *u, const char *s)
{
    mcu_uart_write(u, s, strlen(s));
}

void mcu_uart_put_u32(mcu_uart_t *u, uint32_t v)
{
    char b[10];
    int n = 0;
    do {
        b[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v);
    while (n > 0) {
        mcu_uart_write(u, &b[--n], 1u);
    }
}

void mcu_uart_flush(mcu_uart_t *u)
{
    stm32_usart_t *r = u->r;
    while (u->tx_tail != u->tx_head && (r->SR & USART_SR_TXE)) {
        r->DR = u->tx[u->tx_tail++ & (MCU_UART_TX_SIZE - 1u)];
    }
}

void mcu_uart_drain(mcu_uart_t *u)
{
    for (uint32_t i = 0; i < 1000000u && u->tx_tail != u->tx_head; i++) {
        mcu_uart_flush(u);
    }
}
