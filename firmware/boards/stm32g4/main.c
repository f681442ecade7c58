/*
 * main.c -- the STM32G474 reference board: a JACO2 node on FDCAN1 (classic
 * CAN at 1 Mbit/s, CAN FD data phase 5 Mbit/s), the 1 kHz control period
 * from SysTick, the independent watchdog, the parameters (0x1010/0x1011: the
 * torque zero and the accelerometer calibration) in flash. The actuator
 * behind the HAL is the reference plant of the node's type
 * (sim/physics/ref_plant.h) until a power stage and its sensors are ported:
 * CAN, timer, watchdog and storage are this board's real peripherals.
 * docs/porting.md, "The STM32G4 reference board".
 *
 * Clocks: HSI16 -> PLL (M 4, N 85: VCO 340 MHz) -> R /2: SYSCLK 170 MHz
 * (range 1 boost, 4 flash wait states), Q /4: FDCAN kernel clock 85 MHz.
 *
 * Contexts and priorities (4 priority bits; a lower number preempts):
 *   FDCAN1 IT0 (priority 0x40): RX FIFO 0 -> node_loop_rx (the RX queue's
 *     one producer); a frame waits at most 3 deep in the FIFO, so this one
 *     is the highest.
 *   FDCAN1 IT1 (0x80): error passive / warning / bus-off flags, the bus-off
 *     count.
 *   SysTick (0xC0): counts milliseconds; nothing else.
 *   main loop (thread mode): for every millisecond counted, one control
 *     period (the plant, node_loop_step: RX queue -> stack -> drive -> TX
 *     queue -> TX FIFO; can_status: the bus-off recovery); then feeds the
 *     watchdog, and only then: a stuck loop or a stopped SysTick both stop
 *     the feeding, and 100 ms later the chip resets. WFI between periods.
 */
#include <stdint.h> /* before stdatomic.h: newlib's needs its types */
#include <stdatomic.h>
#include <string.h>

#include "fdcan.h"
#include "fdcan_regs.h"
#include "flash_store.h"
#include "fw_config.h"
#include "node_loop.h"
#include "nvstore.h"
#include "ref_plant.h"
#include "stm32g4_regs.h"

#ifndef STM32_NODE_ID
#define STM32_NODE_ID 1
#endif

#define BOARD_SYSCLK_HZ 170000000u
#define BOARD_FDCAN_HZ 85000000u
#define BOARD_NOMINAL_BPS 1000000u
#define BOARD_DATA_BPS 5000000u
#define BOARD_TICK_CYCLES (BOARD_SYSCLK_HZ / (uint32_t)FW_CFG_TICK_HZ)
/* Most control periods one pass of the loop runs to catch up (a flash erase
 * holds the loop for up to ~22 ms). */
#define BOARD_CATCH_UP_MAX 50u
/* Watchdog: LSI / 32 = 1 kHz, 100 counts: 100 ms. */
#define BOARD_IWDG_PR 3u
#define BOARD_IWDG_RELOAD 99u

#define PRIO_FDCAN_RX 0x40u
#define PRIO_FDCAN_ERR 0x80u
#define PRIO_SYSTICK 0xC0u

void SysTick_Handler(void);
void Fdcan1It0_Handler(void);
void Fdcan1It1_Handler(void);

typedef struct board {
    sp_ref_stage_t stage;              /* first (sp_ref_stage_hal); main loop */
    node_loop_t loop;                 /* main loop; node_loop_rx from FDCAN IT0 */
    fw_can_frame_t rx_buf[64];
    fw_can_frame_t tx_buf[32];
    fdcan_t can;                      /* see fdcan.h for who touches what */
    nvstore_t store;                  /* main loop */
    atomic_uint_least32_t ms;         /* SysTick: milliseconds since start */
    uint32_t ms_done;                 /* main loop: periods run */
    uint32_t periods_lost;            /* main loop: skipped beyond the catch-up */
    bool watchdog_reset;              /* the last reset was the watchdog's */
} board_t;

static board_t board;

/* ---- the HAL --------------------------------------------------------------- */
SP_REF_STAGE_FIRST(board_t, stage);

static fw_err_t can_send(void *ctx, const fw_can_frame_t *f) { return fdcan_send(&((board_t *)ctx)->can, f); }

static fw_err_t can_status(void *ctx, fw_can_status_t *st)
{
    board_t *b = ctx;
    fdcan_service(&b->can); /* a bus-off: clear INIT, the controller counts the idle bits */
    return fdcan_status(&b->can, st);
}

static fw_err_t nvm_read(void *ctx, uint32_t off, void *buf, size_t len)
{
    return nvstore_read(&((board_t *)ctx)->store, off, buf, len);
}

static fw_err_t nvm_write(void *ctx, uint32_t off, const void *buf, size_t len)
{
    return nvstore_write(&((board_t *)ctx)->store, off, buf, len);
}

static void hal_fill(fw_hal_t *hal, board_t *b)
{
    memset(hal, 0, sizeof *hal);
    hal->ctx = b;
    hal->can_send = can_send;
    hal->can_status = can_status;
    sp_ref_stage_hal(hal);
    hal->nvm_read = nvm_read;
    hal->nvm_write = nvm_write;
}

/* ---- interrupts -------------------------------------------------------------- */
void SysTick_Handler(void) { atomic_fetch_add(&board.ms, 1u); }
void Fdcan1It0_Handler(void) { fdcan_isr_rx(&board.can); }
void Fdcan1It1_Handler(void) { fdcan_isr_status(&board.can); }

static bool rx_push(void *ctx, const fw_can_frame_t *f) { return node_loop_rx(ctx, f); }

/* ---- bring-up ------------------------------------------------------------------ */
static void wait_set(const volatile uint32_t *reg, uint32_t mask, uint32_t want)
{
    while ((*reg & mask) != want) {
    }
}

static void clocks_init(void)
{
    RCC_APB1ENR1 |= RCC_APB1ENR1_PWREN;
    PWR_CR5 &= ~PWR_CR5_R1MODE; /* range 1 boost */
    RCC_CR |= RCC_CR_HSION;
    wait_set(&RCC_CR, RCC_CR_HSIRDY, RCC_CR_HSIRDY);
    RCC_PLLCFGR = RCC_PLLCFGR_VAL(4u, 85u, 1u /* Q /4 */, 0u /* R /2 */);
    RCC_CR |= RCC_CR_PLLON;
    wait_set(&RCC_CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY);
    FLASH_ACR = (FLASH_ACR & ~FLASH_ACR_LATENCY_MASK) | 4u | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN |
                FLASH_ACR_DCEN;
    wait_set(&FLASH_ACR, FLASH_ACR_LATENCY_MASK, 4u);
    /* above 80 MHz: AHB / 2 for the switch, then / 1 (RM0440's sequence) */
    RCC_CFGR = (RCC_CFGR & ~RCC_CFGR_HPRE_MASK) | RCC_CFGR_HPRE_DIV2;
    RCC_CFGR = (RCC_CFGR & ~3u) | RCC_CFGR_SW_PLL;
    wait_set(&RCC_CFGR, RCC_CFGR_SWS_PLL, RCC_CFGR_SWS_PLL);
    for (volatile uint32_t i = 0; i < 200u; i++) {
    }
    RCC_CFGR &= ~RCC_CFGR_HPRE_MASK;
    RCC_CCIPR = (RCC_CCIPR & ~RCC_CCIPR_FDCANSEL_MASK) | RCC_CCIPR_FDCANSEL_PLLQ;
    RCC_AHB2ENR |= RCC_AHB2ENR_GPIOAEN;
    RCC_APB1ENR1 |= RCC_APB1ENR1_FDCANEN;
}

static void pins_init(void)
{
    /* PA11 FDCAN1_RX, PA12 FDCAN1_TX: alternate function 9, very high speed */
    GPIOA_MODER = (GPIOA_MODER & ~((3u << 22) | (3u << 24))) | (2u << 22) | (2u << 24);
    GPIOA_OSPEEDR |= (3u << 22) | (3u << 24);
    GPIOA_AFRH = (GPIOA_AFRH & ~((0xFu << 12) | (0xFu << 16))) | (GPIO_AF_FDCAN1 << 12) |
                 (GPIO_AF_FDCAN1 << 16);
}

static void watchdog_init(void)
{
    IWDG_KR = IWDG_KEY_START; /* starts the LSI too; cannot be stopped */
    IWDG_KR = IWDG_KEY_UNLOCK;
    IWDG_PR = BOARD_IWDG_PR;
    IWDG_RLR = BOARD_IWDG_RELOAD;
    wait_set(&IWDG_SR, 7u, 0u);
    IWDG_KR = IWDG_KEY_RELOAD;
}

static void interrupts_init(void)
{
    NVIC_IPR(FDCAN1_IT0_IRQ) = PRIO_FDCAN_RX;
    NVIC_IPR(FDCAN1_IT1_IRQ) = PRIO_FDCAN_ERR;
    NVIC_ISER0 = (1u << FDCAN1_IT0_IRQ) | (1u << FDCAN1_IT1_IRQ);
    SCB_SHPR3 = (SCB_SHPR3 & 0x00FFFFFFu) | (PRIO_SYSTICK << 24);
    SYST_RVR = BOARD_TICK_CYCLES - 1u;
    SYST_CVR = 0u;
    SYST_CSR = 0x7u; /* processor clock, interrupt, enable */
}

static bool can_init(board_t *b, uint8_t id)
{
    fdcan_cfg_t cfg = {.base = FDCAN1_BASE, .ram = FDCAN1_RAM, .kernel_hz = BOARD_FDCAN_HZ,
                       .nominal_bps = BOARD_NOMINAL_BPS, .data_bps = BOARD_DATA_BPS,
                       .rx = rx_push, .rx_ctx = &b->loop};
    fdcan_canopen_filters(id, cfg.filters, &cfg.n_filters);
    return fdcan_init(&b->can, &cfg) == FW_OK;
}

/* ---- the loop -------------------------------------------------------------------- */
static void run_periods(board_t *b)
{
    const uint32_t ms = atomic_load(&b->ms);
    if (ms == b->ms_done) {
        return; /* no tick since the last pass: the watchdog is not fed */
    }
    uint32_t n = 0;
    while (b->ms_done != ms && n < BOARD_CATCH_UP_MAX) {
        b->ms_done++;
        sp_ref_stage_step(&b->stage, 1.0 / (double)FW_CFG_TICK_HZ);
        node_loop_step(&b->loop, b->ms_done * (uint32_t)FW_CFG_TICK_US);
        n++;
    }
    if (b->ms_done != ms) {
        b->periods_lost += ms - b->ms_done;
        b->ms_done = ms;
    }
    IWDG_KR = IWDG_KEY_RELOAD;
}

int main(void)
{
    board_t *b = &board;
    b->watchdog_reset = (RCC_CSR & RCC_CSR_IWDGRSTF) != 0u;
    RCC_CSR |= RCC_CSR_RMVF;
    watchdog_init();
    clocks_init();
    pins_init();
    const uint8_t id = STM32_NODE_ID;
    fw_actuator_type_t type = FW_TYPE_BIG;
    (void)fw_config_node_type(id, &type);
    sp_ref_plant_init(&b->stage.plant, type, id >= 7u ? 0.0 : 180000.0);
    nvstore_ops_t ops;
    flash_store_ops(&ops);
    (void)nvstore_open(&b->store, &ops); /* none valid: the defaults */

    fw_hal_t hal;
    hal_fill(&hal, b);
    node_loop_cfg_t cfg = {.node_id = id, .hal = &hal, .rx_buf = b->rx_buf, .rx_cap = 64,
                           .tx_buf = b->tx_buf, .tx_cap = 32};
    /* the controller first (its interrupts are not enabled yet), then the
     * node: the boot-up frame goes out through the TX FIFO */
    if (!can_init(b, id) || node_loop_init(&b->loop, &cfg, 0u) != CO_OK) {
        for (;;) {
            /* no node without its controller: the watchdog resets and retries */
        }
    }
    interrupts_init();
    for (;;) {
        run_periods(b);
        __asm__ volatile("wfi");
    }
}
