/*
 * node_main.c -- the qemu MPS2 AN386 image as a JACO2 node: the whole node
 * (firmware/node's loop: the CANopen stack, the CiA 402 drive, the core) on
 * the Cortex-M4F, its actuator the reference plant of its type
 * (sim/physics/ref_plant.h), its CAN frames in and out as SLCAN lines
 * (firmware/can/slcan.h) on UART0. The host's bridge
 * (build/bin/jaco2-slcan-bridge) puts it on a bus; docs/porting.md,
 * "The Cortex-M4F image as a node", shows how to run it.
 *
 * Contexts (docs/porting.md, "The contexts"):
 *   UART0 receive interrupt (IRQ 0, priority 0x40, the highest): bytes into
 *     the SLCAN line assembler; a frame line into the node's RX queue
 *     (node_loop_rx, its one producer); the answer ('\r', '\a', "z\r") into
 *     the answer queue.
 *   SysTick (1 kHz, priority 0x80): reads the clock (TIMER0, free-running
 *     at 25 MHz) and runs every control period due by then: the plant's
 *     step, then node_loop_step (the RX queue into the stack, the drive, the
 *     TX queue into can_send: each frame as its SLCAN line into the line
 *     queue; FW_ERR_BUSY while the line does not fit). A SysTick that came
 *     late (qemu descheduled: one pending interrupt stands for several
 *     periods) runs the periods it missed, up to BOARD_CATCH_UP_MAX; beyond
 *     that the node's time jumps ahead and the periods are counted lost.
 *   main loop: the two queues onto UART0, whole lines only, answers first;
 *     every 10 000 periods a line of counters on the console; then WFI
 *     until the next interrupt.
 * The queues are single-producer single-consumer and lock-free; no
 * interrupt is ever masked.
 *
 * The node ID: `id=N` on the semihosting command line (qemu's
 * -semihosting-config ...,arg=...), else the build's QEMU_NODE_ID (1);
 * `check` there runs the HAL checks (firmware/selftest/hal_check.h) first
 * and prints their lines.
 */
#include <stdint.h> /* before stdatomic.h: newlib's needs its types */
#include <stdatomic.h>
#include <string.h>

#include "byteq.h"
#include "cmsdk_uart.h"
#include "fw_config.h"
#include "hal_check.h"
#include "node_loop.h"
#include "ref_plant.h"
#include "semihost.h"
#include "slcan.h"

#ifndef QEMU_NODE_ID
#define QEMU_NODE_ID 1
#endif

#define BOARD_SYSCLK_HZ 25000000u            /* mps2-an386: 25 MHz */
#define BOARD_TICK_CYCLES (BOARD_SYSCLK_HZ / (uint32_t)FW_CFG_TICK_HZ)
#define BOARD_UART_BAUDDIV (BOARD_SYSCLK_HZ / 115200u)
#define BOARD_SLCAN_VERSION 0x0101u          /* V0101: hardware 1, software 1 */

/* System control space registers. */
#define SYST_CSR ((volatile uint32_t *)0xE000E010u)
#define SYST_RVR ((volatile uint32_t *)0xE000E014u)
#define SYST_CVR ((volatile uint32_t *)0xE000E018u)
#define NVIC_ISER0 ((volatile uint32_t *)0xE000E100u)
#define NVIC_IPR ((volatile uint8_t *)0xE000E400u)
#define SCB_SHPR3 ((volatile uint32_t *)0xE000ED20u)

/* CMSDK APB timer 0 of mps2-an386: the clock. */
#define TIMER0_CTRL ((volatile uint32_t *)0x40000000u)
#define TIMER0_VALUE ((volatile uint32_t *)0x40000004u)
#define TIMER0_RELOAD ((volatile uint32_t *)0x40000008u)
#define BOARD_CYCLES_PER_US (BOARD_SYSCLK_HZ / 1000000u)
/* Most control periods one SysTick runs to catch up. */
#define BOARD_CATCH_UP_MAX 50u

#define PRIO_UART_RX 0x40u
#define PRIO_SYSTICK 0x80u

void SysTick_Handler(void);
void Uart0Rx_Handler(void);

/* The board: everything the interrupts and the main loop share, in one
 * place. Who writes what is in the comment of each member. */
typedef struct board {
    sp_ref_stage_t stage;              /* first (sp_ref_stage_hal); SysTick */
    node_loop_t loop;                  /* SysTick; node_loop_rx from UART RX */
    fw_can_frame_t rx_buf[64];
    fw_can_frame_t tx_buf[32];
    slcan_adapter_t slcan;             /* UART RX; `open` read by SysTick */
    slcan_rx_t line;                   /* UART RX */
    byteq_t lines_out;                 /* SysTick -> main: the node's frames */
    uint8_t lines_buf[2048];
    byteq_t answers;                   /* UART RX -> main: command answers */
    uint8_t answers_buf[256];
    byteq_t *sending;                  /* main: the queue whose line is half out */
    uint32_t clock_last;               /* SysTick: TIMER0 at the last read */
    uint32_t clock_cycles;             /* SysTick: cycles not yet counted in now_us */
    uint32_t now_us;                   /* SysTick: the node's time */
    uint32_t next_step_us;             /* SysTick: when the next period is due */
    atomic_uint_least32_t steps;       /* SysTick: control periods run */
    atomic_uint_least32_t steps_lost;  /* SysTick: periods skipped beyond the catch-up */
    uint32_t answers_lost;             /* UART RX: answers the queue could not take */
} board_t;

static board_t board;

/* ---- the HAL: the reference plant behind a power stage, SLCAN out -------- */

SP_REF_STAGE_FIRST(board_t, stage);

/* The TX queue's drain (SysTick): the frame as its SLCAN line. A closed
 * channel is a controller off the bus: the frame is lost (counted). */
static fw_err_t can_send(void *ctx, const fw_can_frame_t *f)
{
    board_t *b = ctx;
    if (!b->slcan.open || b->slcan.listen_only) {
        return FW_ERR_HAL;
    }
    char line[SLCAN_LINE_MAX];
    size_t n = slcan_encode(f, line, sizeof line);
    if (n == 0u) {
        return FW_ERR_HAL; /* no SLCAN line for it (an FD frame): lost */
    }
    return byteq_put_all(&b->lines_out, line, n) ? FW_OK : FW_ERR_BUSY;
}

static void hal_fill(fw_hal_t *hal, board_t *b)
{
    memset(hal, 0, sizeof *hal);
    hal->ctx = b;
    hal->can_send = can_send;
    sp_ref_stage_hal(hal);
    /* time_us stays NULL: the clock is the SysTick context's (nothing of the
     * node calls it; the node's time is passed into every step). */
}

/* ---- the interrupts ------------------------------------------------------ */

/* The node's time: TIMER0's cycles since the last read, in us. */
static uint32_t clock_now_us(board_t *b)
{
    const uint32_t value = *TIMER0_VALUE; /* counts down */
    b->clock_cycles += b->clock_last - value;
    b->clock_last = value;
    const uint32_t us = b->clock_cycles / BOARD_CYCLES_PER_US;
    b->clock_cycles -= us * BOARD_CYCLES_PER_US;
    b->now_us += us;
    return b->now_us;
}

/* One control period at t_us: the plant, then the node. */
static void control_step(board_t *b, uint32_t t_us)
{
    sp_ref_stage_step(&b->stage, 1.0 / (double)FW_CFG_TICK_HZ);
    node_loop_step(&b->loop, t_us);
    atomic_store(&b->steps, atomic_load(&b->steps) + 1u);
}

void SysTick_Handler(void)
{
    board_t *b = &board;
    const uint32_t now = clock_now_us(b);
    uint32_t n = 0;
    /* every period due by now (wrap-safe: the difference as signed) */
    while ((int32_t)(now - b->next_step_us) >= 0 && n < BOARD_CATCH_UP_MAX) {
        control_step(b, b->next_step_us);
        b->next_step_us += FW_CFG_TICK_US;
        n++;
    }
    if ((int32_t)(now - b->next_step_us) >= 0) {
        const uint32_t behind = (now - b->next_step_us) / FW_CFG_TICK_US + 1u;
        atomic_store(&b->steps_lost, atomic_load(&b->steps_lost) + behind);
        b->next_step_us += behind * FW_CFG_TICK_US;
    }
}

/* One received byte: a complete line is a frame for the node or a command. */
static void slcan_byte(board_t *b, uint8_t byte)
{
    slcan_rx_result_t r = slcan_rx_byte(&b->line, byte);
    if (r == SLCAN_RX_MORE) {
        return;
    }
    char answer[8];
    size_t n = 1;
    answer[0] = '\a';
    if (r == SLCAN_RX_TOO_LONG) {
        b->slcan.refused++;
    } else {
        fw_can_frame_t f;
        if (slcan_adapter_line(&b->slcan, b->line.line, b->line.len, &f, answer, &n) &&
            !node_loop_rx(&b->loop, &f)) {
            b->slcan.flags |= SLCAN_F_OVERRUN | SLCAN_F_RX_FULL;
        }
    }
    if (!byteq_put_all(&b->answers, answer, n)) {
        b->answers_lost++;
    }
}

void Uart0Rx_Handler(void)
{
    uint8_t byte;
    cmsdk_uart_rx_irq_clear(CMSDK_UART0_BASE);
    while (cmsdk_uart_get(CMSDK_UART0_BASE, &byte)) {
        slcan_byte(&board, byte);
    }
}

/* ---- the main loop ------------------------------------------------------- */

/* Both queues onto UART0 until it is busy or they are empty; a line once
 * begun is finished before the other queue's next one. */
static void uart_drain(board_t *b)
{
    for (;;) {
        uint8_t byte;
        if (b->sending == NULL) {
            if (byteq_peek(&b->answers, &byte)) {
                b->sending = &b->answers;
            } else if (byteq_peek(&b->lines_out, &byte)) {
                b->sending = &b->lines_out;
            } else {
                return;
            }
        } else if (!byteq_peek(b->sending, &byte)) {
            b->sending = NULL; /* cannot happen: lines are published whole */
            continue;
        }
        if (!cmsdk_uart_put(CMSDK_UART0_BASE, byte)) {
            return; /* the next interrupt wakes us */
        }
        byteq_drop(b->sending);
        if (byte == '\r' || byte == '\a') {
            b->sending = NULL;
        }
    }
}

/* What the semihosting command line asks for: `id=N` (N 1..9, else the
 * build's QEMU_NODE_ID) and `check` (run the HAL checks first). */
typedef struct board_args {
    uint8_t id;
    bool check;
} board_args_t;

static board_args_t board_args(void)
{
    board_args_t a = {.id = QEMU_NODE_ID, .check = false};
    char cmd[128];
    if (semihost_cmdline(cmd, sizeof cmd) != 0) {
        return a;
    }
    for (const char *p = cmd; *p != '\0'; p++) {
        if (p != cmd && p[-1] != ' ') {
            continue; /* only at the start of a word */
        }
        if (strncmp(p, "id=", 3) == 0 && p[3] >= '1' && p[3] <= '9' &&
            (p[4] == '\0' || p[4] == ' ')) {
            a.id = (uint8_t)(p[3] - '0');
        } else if (strncmp(p, "check", 5) == 0 && (p[5] == '\0' || p[5] == ' ')) {
            a.check = true;
        }
    }
    return a;
}

static void emit_line(void *user, const char *line)
{
    (void)user;
    semihost_puts("qemu-mps2 node: hal check: ");
    semihost_puts(line);
    semihost_puts("\n");
}

/* docs/porting.md, step 3: the HAL checks on this board, before the node runs. */
static void hal_check(const fw_hal_t *hal, uint8_t id)
{
    fw_hal_check_result_t r = fw_hal_check(hal, id, emit_line, NULL);
    semihost_puts("qemu-mps2 node: hal check: ");
    semihost_put_i32((int32_t)r.passed);
    semihost_puts(" passed, ");
    semihost_put_i32((int32_t)r.failed);
    semihost_puts(" failed, ");
    semihost_put_i32((int32_t)r.skipped);
    semihost_puts(" skipped\n");
}

/* Every BOARD_REPORT_STEPS periods, one line on the console (main loop; the
 * counters are atomics or the queues' own). */
#define BOARD_REPORT_STEPS 10000u

static void report(board_t *b, uint32_t *reported)
{
    const uint32_t steps = atomic_load(&b->steps);
    if (steps - *reported < BOARD_REPORT_STEPS) {
        return;
    }
    *reported = steps;
    semihost_puts("qemu-mps2 node: ");
    semihost_put_i32((int32_t)steps);
    semihost_puts(" control periods, ");
    semihost_put_i32((int32_t)atomic_load(&b->steps_lost));
    semihost_puts(" skipped; frames lost: RX queue ");
    semihost_put_i32((int32_t)canq_lost(&b->loop.rxq));
    semihost_puts(", TX queue ");
    semihost_put_i32((int32_t)canq_lost(&b->loop.txq));
    semihost_puts("\n");
}

/* The clock from 0 at the first period's start, then the interrupts. */
static void start_interrupts(board_t *b)
{
    b->now_us = 0;
    b->next_step_us = FW_CFG_TICK_US;
    *TIMER0_RELOAD = 0xFFFFFFFFu;
    *TIMER0_VALUE = 0xFFFFFFFFu;
    *TIMER0_CTRL = 0x1u; /* enable, no interrupt */
    b->clock_last = *TIMER0_VALUE;
    cmsdk_uart_init(CMSDK_UART0_BASE, BOARD_UART_BAUDDIV, true);
    NVIC_IPR[CMSDK_UART0_RX_IRQ] = PRIO_UART_RX;
    *NVIC_ISER0 = 1u << CMSDK_UART0_RX_IRQ;
    *SCB_SHPR3 = (*SCB_SHPR3 & 0x00FFFFFFu) | (PRIO_SYSTICK << 24);
    *SYST_RVR = BOARD_TICK_CYCLES - 1u;
    *SYST_CVR = 0u;
    *SYST_CSR = 0x7u; /* processor clock, interrupt, enable */
}

int main(void)
{
    board_t *b = &board;
    const board_args_t args = board_args();
    const uint8_t id = args.id;
    fw_actuator_type_t type = FW_TYPE_BIG;
    (void)fw_config_node_type(id, &type);
    sp_ref_plant_init(&b->stage.plant, type, id >= 7u ? 0.0 : 180000.0);
    const char serial[4] = {'J', 'C', '0', (char)('0' + id)};
    slcan_adapter_init(&b->slcan, BOARD_SLCAN_VERSION, serial);
    slcan_rx_init(&b->line);
    byteq_init(&b->lines_out, b->lines_buf, sizeof b->lines_buf);
    byteq_init(&b->answers, b->answers_buf, sizeof b->answers_buf);

    fw_hal_t hal;
    hal_fill(&hal, b);
    if (args.check) {
        hal_check(&hal, id);
    }
    node_loop_cfg_t cfg = {.node_id = id, .hal = &hal, .rx_buf = b->rx_buf, .rx_cap = 64,
                           .tx_buf = b->tx_buf, .tx_cap = 32};
    if (node_loop_init(&b->loop, &cfg, 0u) != CO_OK) {
        semihost_puts("qemu-mps2 node: node_loop_init refused the configuration\n");
        return 1;
    }
    semihost_puts("qemu-mps2 node: node ");
    semihost_put_i32(id);
    semihost_puts(" up (SysTick 1 kHz, SLCAN on UART0)\n");
    start_interrupts(b);
    uint32_t reported = 0;
    for (;;) {
        uart_drain(b);
        report(b, &reported);
        __asm__ volatile("wfi");
    }
}
