/*
 * startup.c -- reset and exception entry of the STM32G474 board: vector
 * table (16 system exceptions and the 102 interrupts of the G474), .data and
 * .bss set-up, FPU on, then main(). An unexpected interrupt or a fault spins:
 * the independent watchdog (main.c) then resets the chip, and the reset
 * cause (RCC_CSR.IWDGRSTF) is kept for the next boot to report.
 */
#include <stddef.h>
#include <stdint.h>

#include "stm32g4_regs.h"

extern uint32_t board_data_load[], board_data_start[], board_data_end[];
extern uint32_t board_bss_start[], board_bss_end[], board_stack_top[];
int main(void);

void Reset_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));
void Fdcan1It0_Handler(void) __attribute__((weak, alias("Default_Handler")));
void Fdcan1It1_Handler(void) __attribute__((weak, alias("Default_Handler")));

static size_t words_between(const uint32_t *begin, const uint32_t *end)
{
    return (size_t)(((uintptr_t)end - (uintptr_t)begin) / sizeof(uint32_t));
}

void Reset_Handler(void)
{
    const size_t n_data = words_between(board_data_start, board_data_end);
    for (size_t i = 0; i < n_data; i++) {
        board_data_start[i] = board_data_load[i];
    }
    const size_t n_bss = words_between(board_bss_start, board_bss_end);
    for (size_t i = 0; i < n_bss; i++) {
        board_bss_start[i] = 0u;
    }
    SCB_CPACR |= (0xFu << 20); /* CP10, CP11: the FPU, before any float code */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    (void)main();
    for (;;) {
        /* main does not return; if it did, the watchdog resets */
    }
}

void Default_Handler(void)
{
    for (;;) {
        /* the watchdog resets the chip */
    }
}

typedef void (*vector_fn)(void);

#define BOARD_IRQS 102

__attribute__((section(".isr_vector"), used))
static const vector_fn vectors[16 + BOARD_IRQS] = {
    (vector_fn)(uintptr_t)board_stack_top, /* NOLINT(performance-no-int-to-ptr) */
    Reset_Handler,
    [2 ... 14] = Default_Handler, /* NMI, faults, SVCall, PendSV ... */
    [15] = SysTick_Handler,
    [16 ... 16 + 20] = Default_Handler,
    [16 + 21] = Fdcan1It0_Handler, /* FDCAN1 interrupt 0: RX FIFO 0 */
    [16 + 22] = Fdcan1It1_Handler, /* FDCAN1 interrupt 1: error state */
    [16 + 23 ... 16 + BOARD_IRQS - 1] = Default_Handler,
};
