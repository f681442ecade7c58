/*
 * startup.c -- reset and exception entry of the qemu MPS2 AN386 board
 * (Cortex-M4F): vector table, .data/.bss set-up, FPU enable, then main().
 * Any fault prints its name over semihosting and ends the run with status 2.
 */
#include <stddef.h>
#include <stdint.h>

#include "semihost.h"

/* Linker-script symbols (mps2-an386.ld): only their addresses mean anything. */
extern uint32_t board_data_load[], board_data_start[], board_data_end[];
extern uint32_t board_bss_start[], board_bss_end[], board_stack_top[];
int main(void);

void Reset_Handler(void);
void Fault_Handler(void);
void Default_Handler(void);
/* What an image defines of these replaces the default handler. */
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));
void Uart0Rx_Handler(void) __attribute__((weak, alias("Default_Handler")));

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
    /* CPACR: full access to CP10 and CP11 (the FPU), before any float code. */
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= (0xFu << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");

    semihost_exit(main());
}

void Fault_Handler(void)
{
    semihost_puts("qemu-mps2: hard fault\n");
    semihost_exit(2);
}

void Default_Handler(void)
{
    semihost_puts("qemu-mps2: unexpected interrupt\n");
    semihost_exit(2);
}

typedef void (*vector_fn)(void);

/* External interrupts of mps2-an386 in the table (qemu's NVIC has 32). */
#define BOARD_IRQS 32

__attribute__((section(".isr_vector"), used))
static const vector_fn vectors[16 + BOARD_IRQS] = {
    /* The initial stack pointer: the hardware reads word 0 as an address. */
    (vector_fn)(uintptr_t)board_stack_top, /* NOLINT(performance-no-int-to-ptr) */
    Reset_Handler,
    Default_Handler, /* NMI */
    Fault_Handler,   /* HardFault */
    Fault_Handler,   /* MemManage */
    Fault_Handler,   /* BusFault */
    Fault_Handler,   /* UsageFault */
    0, 0, 0, 0,
    Default_Handler, /* SVCall */
    Default_Handler, /* DebugMonitor */
    0,
    Default_Handler, /* PendSV */
    SysTick_Handler,
    Uart0Rx_Handler, /* IRQ 0: UART0 receive */
    [17 ... 16 + BOARD_IRQS - 1] = Default_Handler,
};
