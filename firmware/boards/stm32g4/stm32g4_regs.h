/*
 * stm32g4_regs.h -- the STM32G474 registers the board uses besides FDCAN
 * (fdcan_regs.h): clocks (RCC, PWR), flash interface, independent watchdog,
 * GPIO port A, and the Cortex-M4 system registers. Written from the facts of
 * RM0440 and the Cortex-M4 generic user guide; only what this board touches.
 */
#ifndef STM32G4_REGS_H
#define STM32G4_REGS_H

#include <stdint.h>

#define REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr)) /* NOLINT(performance-no-int-to-ptr) */

/* ---- RCC (0x40021000) ---------------------------------------------------- */
#define RCC_CR REG32(0x40021000u)
#define RCC_CR_HSION (1u << 8)
#define RCC_CR_HSIRDY (1u << 10)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_CFGR REG32(0x40021008u)
#define RCC_CFGR_SW_PLL 3u            /* SW[1:0] */
#define RCC_CFGR_SWS_PLL (3u << 2)    /* SWS[3:2] */
#define RCC_CFGR_HPRE_DIV2 (8u << 4)  /* HPRE[7:4] = 1000: AHB = SYSCLK / 2 */
#define RCC_CFGR_HPRE_MASK (0xFu << 4)
#define RCC_PLLCFGR REG32(0x4002100Cu)
/* PLLSRC[1:0] = 2 HSI16, PLLM[7:4] = M - 1, PLLN[14:8], PLLQEN bit 20,
 * PLLQ[22:21] (0 /2, 1 /4, 2 /6, 3 /8), PLLREN bit 24, PLLR[26:25] (0 /2) */
#define RCC_PLLCFGR_VAL(m, n, q_code, r_code)                                              \
    (2u | (((uint32_t)(m)-1u) << 4) | ((uint32_t)(n) << 8) | (1u << 20) |                    \
     ((uint32_t)(q_code) << 21) | (1u << 24) | ((uint32_t)(r_code) << 25))
#define RCC_AHB2ENR REG32(0x4002104Cu)
#define RCC_AHB2ENR_GPIOAEN (1u << 0)
#define RCC_APB1ENR1 REG32(0x40021058u)
#define RCC_APB1ENR1_FDCANEN (1u << 25)
#define RCC_APB1ENR1_PWREN (1u << 28)
#define RCC_CCIPR REG32(0x40021088u)
#define RCC_CCIPR_FDCANSEL_MASK (3u << 24)
#define RCC_CCIPR_FDCANSEL_PLLQ (1u << 24)
#define RCC_CSR REG32(0x40021094u)
#define RCC_CSR_IWDGRSTF (1u << 29)   /* the last reset was the watchdog's */
#define RCC_CSR_RMVF (1u << 23)       /* clears the reset flags */

/* ---- PWR (0x40007000) ---------------------------------------------------- */
#define PWR_CR5 REG32(0x40007080u)
#define PWR_CR5_R1MODE (1u << 8)      /* 0: range 1 boost (up to 170 MHz) */

/* ---- FLASH interface (0x40022000) ---------------------------------------- */
#define FLASH_ACR REG32(0x40022000u)
#define FLASH_ACR_LATENCY_MASK 0xFu
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)
#define FLASH_ACR_DCRST (1u << 12)
#define FLASH_KEYR REG32(0x40022008u)
#define FLASH_KEY1 0x45670123u
#define FLASH_KEY2 0xCDEF89ABu
#define FLASH_SR REG32(0x40022010u)
#define FLASH_SR_EOP (1u << 0)
#define FLASH_SR_ERRORS 0xC3FAu       /* OPERR PROGERR WRPERR PGAERR SIZERR PGSERR MISERR FASTERR RDERR OPTVERR */
#define FLASH_SR_BSY (1u << 16)
#define FLASH_CR REG32(0x40022014u)
#define FLASH_CR_PG (1u << 0)
#define FLASH_CR_PER (1u << 1)
#define FLASH_CR_PNB(p) ((uint32_t)(p) << 3)  /* page within the bank, 0..127 */
#define FLASH_CR_BKER (1u << 11)              /* 1: bank 2 */
#define FLASH_CR_STRT (1u << 16)
#define FLASH_CR_LOCK (1u << 31)
/* Dual-bank organisation (DBANK = 1, the STM32G474xE default): 2 KiB pages,
 * bank 2 from 0x08040000. */
#define FLASH_BANK2 0x08040000u
#define FLASH_PAGE 2048u

/* ---- IWDG (0x40003000): LSI 32 kHz ---------------------------------------- */
#define IWDG_KR REG32(0x40003000u)
#define IWDG_KEY_START 0xCCCCu
#define IWDG_KEY_UNLOCK 0x5555u
#define IWDG_KEY_RELOAD 0xAAAAu
#define IWDG_PR REG32(0x40003004u)    /* 0 /4, 1 /8, 2 /16, 3 /32 ... */
#define IWDG_RLR REG32(0x40003008u)   /* 12 bits */
#define IWDG_SR REG32(0x4000300Cu)    /* PVU RVU WVU: updates in progress */
#define IWDG_LSI_HZ 32000u

/* ---- GPIO port A (0x48000000) --------------------------------------------- */
#define GPIOA_MODER REG32(0x48000000u)    /* 2 bits per pin: 10 = alternate */
#define GPIOA_OSPEEDR REG32(0x48000008u)  /* 2 bits per pin: 11 = very high */
#define GPIOA_AFRH REG32(0x48000024u)     /* 4 bits per pin 8..15 */
#define GPIO_AF_FDCAN1 9u                 /* PA11 FDCAN1_RX, PA12 FDCAN1_TX */

/* ---- Cortex-M4 system ----------------------------------------------------- */
#define SYST_CSR REG32(0xE000E010u)
#define SYST_RVR REG32(0xE000E014u)
#define SYST_CVR REG32(0xE000E018u)
#define NVIC_ISER0 REG32(0xE000E100u)
#define NVIC_IPR(irq) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (irq))) /* NOLINT(performance-no-int-to-ptr) */
#define SCB_SHPR3 REG32(0xE000ED20u)      /* byte 3: SysTick's priority */
#define SCB_CPACR REG32(0xE000ED88u)

#endif /* STM32G4_REGS_H */
