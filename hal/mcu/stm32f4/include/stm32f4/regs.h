/*
 * STM32F405/407 register definitions used by hal/mcu/stm32f4 (own definitions, from the
 * reference manual RM0090; no CMSIS: Debian ships no CMSIS device headers). Only the
 * peripherals and bits the HAL uses. Every block is a struct whose layout is checked
 * against the manual's offsets, so that the host register model of the bxCAN tests
 * (tests/unit/test_bxcan.c) has exactly the peripheral's layout.
 */
#ifndef STM32F4_REGS_H
#define STM32F4_REGS_H

#include <stddef.h>
#include <stdint.h>

#define REG32 volatile uint32_t

/* ---- RCC (0x4002 3800) ------------------------------------------------- */
typedef struct {
    REG32 CR, PLLCFGR, CFGR, CIR, AHB1RSTR, AHB2RSTR, AHB3RSTR, rsv0, APB1RSTR, APB2RSTR, rsv1[2];
    REG32 AHB1ENR, AHB2ENR, AHB3ENR, rsv2, APB1ENR, APB2ENR, rsv3[2];
    REG32 AHB1LPENR, AHB2LPENR, AHB3LPENR, rsv4, APB1LPENR, APB2LPENR, rsv5[2];
    REG32 BDCR, CSR;
} stm32_rcc_t;
_Static_assert(offsetof(stm32_rcc_t, AHB1ENR) == 0x30, "RCC layout");
_Static_assert(offsetof(stm32_rcc_t, APB1ENR) == 0x40, "RCC layout");
_Static_assert(offsetof(stm32_rcc_t, CSR) == 0x74, "RCC layout");
#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_PLLCFGR_SRC_HSE (1u << 22)
#define RCC_CFGR_SW_PLL 2u
#define RCC_CFGR_SWS_MASK (3u << 2)
#define RCC_CFGR_SWS_PLL (2u << 2)
#define RCC_CFGR_PPRE1_DIV4 (5u << 10)
#define RCC_CFGR_PPRE2_DIV2 (4u << 13)
#define RCC_AHB1ENR_GPIOA (1u << 0)
#define RCC_AHB1ENR_GPIOB (1u << 1)
#define RCC_APB1ENR_TIM2 (1u << 0)
#define RCC_APB1ENR_USART2 (1u << 17)
#define RCC_APB1ENR_CAN1 (1u << 25)
#define RCC_APB2ENR_USART1 (1u << 4)
#define RCC_CSR_LSION (1u << 0)
#define RCC_CSR_IWDGRSTF (1u << 29)
#define RCC_CSR_RMVF (1u << 24)

/* ---- FLASH interface (0x4002 3C00) ------------------------------------ */
typedef struct {
    REG32 ACR, KEYR, OPTKEYR, SR, CR, OPTCR;
} stm32_flash_t;
#define FLASH_ACR_LATENCY_5WS 5u
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)

/* ---- GPIO ---------------------------------------------------------------- */
typedef struct {
    REG32 MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR, AFR[2];
} stm32_gpio_t;
_Static_assert(offsetof(stm32_gpio_t, AFR) == 0x20, "GPIO layout");

/* ---- USART --------------------------------------------------------------- */
typedef struct {
    REG32 SR, DR, BRR, CR1, CR2, CR3, GTPR;
} stm32_usart_t;
#define USART_SR_ORE (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_UE (1u << 13)

/* ---- IWDG (0x4000 3000) -------------------------------------------------- */
typedef struct {
    REG32 KR, PR, RLR, SR;
} stm32_iwdg_t;
#define IWDG_KEY_RELOAD 0xAAAAu
#define IWDG_KEY_ACCESS 0x5555u
#define IWDG_KEY_START 0xCCCCu

/* ---- general-purpose timer (TIM2..TIM5) --------------------------------- */
typedef struct {
    REG32 CR1, CR2, SMCR, DIER, SR, EGR, CCMR1, CCMR2, CCER, CNT, PSC, ARR;
} stm32_tim_t;
_Static_assert(offsetof(stm32_tim_t, CNT) == 0x24, "TIM layout");
#define TIM_CR1_CEN (1u << 0)
#define TIM_EGR_UG (1u << 0)

/* ---- bxCAN (CAN1 0x4000 6400) -------------------------------------------- */
typedef struct {
    REG32 TIR, TDTR, TDLR, TDHR;
} stm32_can_txmb_t;
typedef struct {
    REG32 RIR, RDTR, RDLR, RDHR;
} stm32_can_rxmb_t;
typedef struct {
    REG32 FR1, FR2;
} stm32_can_filter_t;
#define CAN_FILTER_BANKS 28
typedef struct {
    REG32 MCR, MSR, TSR, RF0R, RF1R, IER, ESR, BTR;
    REG32 rsv0[88];
    stm32_can_txmb_t TX[3];
    stm32_can_rxmb_t RX[2];
    REG32 rsv1[12];
    REG32 FMR, FM1R, rsv2, FS1R, rsv3, FFA1R, rsv4, FA1R;
    REG32 rsv5[8];
    stm32_can_filter_t FB[CAN_FILTER_BANKS];
} stm32_can_t;
_Static_assert(offsetof(stm32_can_t, TX) == 0x180, "bxCAN layout");
_Static_assert(offsetof(stm32_can_t, RX) == 0x1B0, "bxCAN layout");
_Static_assert(offsetof(stm32_can_t, FMR) == 0x200, "bxCAN layout");
_Static_assert(offsetof(stm32_can_t, FA1R) == 0x21C, "bxCAN layout");
_Static_assert(offsetof(stm32_can_t, FB) == 0x240, "bxCAN layout");
_Static_assert(sizeof(stm32_can_t) == 0x320, "bxCAN layout");
#define CAN_MCR_INRQ (1u << 0)
#define CAN_MCR_SLEEP (1u << 1)
#define CAN_MCR_TXFP (1u << 2)
#define CAN_MCR_RFLM (1u << 3)
#define CAN_MCR_NART (1u << 4)
#define CAN_MCR_ABOM (1u << 6)
#define CAN_MCR_RESET (1u << 15)
#define CAN_MCR_DBF (1u << 16)
#define CAN_MSR_INAK (1u << 0)
#define CAN_MSR_SLAK (1u << 1)
#define CAN_MSR_ERRI (1u << 2)
#define CAN_TSR_RQCP(m) (1u << (8u * (m)))
#define CAN_TSR_TXOK(m) (2u << (8u * (m)))
#define CAN_TSR_ALST(m) (4u << (8u * (m)))
#define CAN_TSR_TERR(m) (8u << (8u * (m)))
#define CAN_TSR_ABRQ(m) (0x80u << (8u * (m)))
#define CAN_TSR_CODE_SHIFT 24
#define CAN_TSR_TME(m) (1u << (26u + (m)))
#define CAN_TSR_TME_ALL (7u << 26)
#define CAN_RFR_FMP_MASK 3u
#define CAN_RFR_FULL (1u << 3)
#define CAN_RFR_FOVR (1u << 4)
#define CAN_RFR_RFOM (1u << 5)
#define CAN_IER_TMEIE (1u << 0)
#define CAN_IER_FMPIE0 (1u << 1)
#define CAN_IER_FOVIE0 (1u << 3)
#define CAN_IER_EPVIE (1u << 9)
#define CAN_IER_BOFIE (1u << 10)
#define CAN_IER_ERRIE (1u << 15)
#define CAN_ESR_EWGF (1u << 0)
#define CAN_ESR_EPVF (1u << 1)
#define CAN_ESR_BOFF (1u << 2)
#define CAN_ESR_LEC_SHIFT 4
#define CAN_ESR_LEC_MASK (7u << 4)
#define CAN_ESR_TEC(v) (((v) >> 16) & 0xFFu)
#define CAN_ESR_REC(v) (((v) >> 24) & 0xFFu)
#define CAN_BTR_BRP_MAX 1024u
#define CAN_BTR_TS1_SHIFT 16
#define CAN_BTR_TS2_SHIFT 20
#define CAN_BTR_SJW_SHIFT 24
#define CAN_BTR_LBKM (1u << 30)
#define CAN_BTR_SILM (1u << 31)
#define CAN_TIR_TXRQ (1u << 0)
#define CAN_IR_RTR (1u << 1)
#define CAN_IR_IDE (1u << 2)
#define CAN_IR_EXID_SHIFT 3
#define CAN_IR_STID_SHIFT 21
#define CAN_DTR_DLC_MASK 0xFu
#define CAN_FMR_FINIT (1u << 0)
#define CAN_FMR_CAN2SB_SHIFT 8
#define CAN_FMR_CAN2SB_MASK (0x3Fu << 8)

/* ---- Cortex-M4 core ------------------------------------------------------- */
typedef struct {
    REG32 CTRL, LOAD, VAL, CALIB;
} cm_systick_t;
#define SYSTICK_CTRL_ENABLE (1u << 0)
#define SYSTICK_CTRL_TICKINT (1u << 1)
#define SYSTICK_CTRL_CLKSOURCE (1u << 2)
typedef struct {
    REG32 CPUID, ICSR, VTOR, AIRCR, SCR, CCR;
    volatile uint8_t SHP[12];
    REG32 SHCSR, CFSR, HFSR, DFSR, MMFAR, BFAR, AFSR;
} cm_scb_t;
_Static_assert(offsetof(cm_scb_t, CFSR) == 0x28, "SCB layout");
#define SCB_AIRCR_VECTKEY (0x05FAu << 16)
#define SCB_AIRCR_SYSRESETREQ (1u << 2)
#define SCB_SHCSR_FAULTS_ENA (7u << 16) /* MEMFAULTENA, BUSFAULTENA, USGFAULTENA */
#define SCB_CCR_DIV_0_TRP (1u << 4)

#define CM_NVIC_ISER ((REG32 *)0xE000E100u)
#define CM_NVIC_IPR ((volatile uint8_t *)0xE000E400u)
#define CM_CPACR (*(REG32 *)0xE000ED88u)
#define CM_FPCCR (*(REG32 *)0xE000EF34u)

/* ---- addresses ------------------------------------------------------------ */
#define STM32_TIM2 ((stm32_tim_t *)0x40000000u)
#define STM32_IWDG ((stm32_iwdg_t *)0x40003000u)
#define STM32_USART2 ((stm32_usart_t *)0x40004400u)
#define STM32_CAN1 ((stm32_can_t *)0x40006400u)
#define STM32_USART1 ((stm32_usart_t *)0x40011000u)
#define STM32_GPIOA ((stm32_gpio_t *)0x40020000u)
#define STM32_GPIOB ((stm32_gpio_t *)0x40020400u)
#define STM32_RCC ((stm32_rcc_t *)0x40023800u)
#define STM32_FLASH ((stm32_flash_t *)0x40023C00u)
#define CM_SYSTICK ((cm_systick_t *)0xE000E010u)
#define CM_SCB ((cm_scb_t *)0xE000ED00u)

/* interrupt numbers (NVIC) */
#define IRQ_CAN1_TX 19
#define IRQ_CAN1_RX0 20
#define IRQ_CAN1_SCE 22
#define IRQ_USART1 37
#define IRQ_USART2 38

#endif
