/* cmsdk_uart.c -- see cmsdk_uart.h. */
#include "cmsdk_uart.h"

#define UART_DATA 0x00u
#define UART_STATE 0x04u
#define UART_CTRL 0x08u
#define UART_INTCLEAR 0x0Cu
#define UART_BAUDDIV 0x10u

#define STATE_TX_FULL 0x01u
#define STATE_RX_FULL 0x02u
#define CTRL_TX_EN 0x01u
#define CTRL_RX_EN 0x02u
#define CTRL_RX_INT_EN 0x08u
#define INT_RX 0x02u

static volatile uint32_t *reg(uint32_t base, uint32_t offset)
{
    return (volatile uint32_t *)(uintptr_t)(base + offset); /* NOLINT(performance-no-int-to-ptr) */
}

void cmsdk_uart_init(uint32_t base, uint32_t bauddiv, bool rx_irq)
{
    *reg(base, UART_BAUDDIV) = bauddiv < 16u ? 16u : bauddiv;
    *reg(base, UART_CTRL) = CTRL_TX_EN | CTRL_RX_EN | (rx_irq ? CTRL_RX_INT_EN : 0u);
}

bool cmsdk_uart_put(uint32_t base, uint8_t byte)
{
    if ((*reg(base, UART_STATE) & STATE_TX_FULL) != 0u) {
        return false;
    }
    *reg(base, UART_DATA) = byte;
    return true;
}

bool cmsdk_uart_get(uint32_t base, uint8_t *byte)
{
    if ((*reg(base, UART_STATE) & STATE_RX_FULL) == 0u) {
        return false;
    }
    *byte = (uint8_t)(*reg(base, UART_DATA) & 0xFFu);
    return true;
}

void cmsdk_uart_rx_irq_clear(uint32_t base)
{
    *reg(base, UART_INTCLEAR) = INT_RX;
}
