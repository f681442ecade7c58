/*
 * cmsdk_uart.h -- the CMSDK APB UART of the MPS2 boards (UART0 of
 * mps2-an386 at 0x40004000; receive interrupt IRQ 0, transmit IRQ 1): one
 * byte of buffer each way, no FIFO. qemu connects it to its first -serial.
 *
 * Polled transmit, receive polled or by its interrupt. Every function is a
 * few register accesses and never waits.
 */
#ifndef QEMU_MPS2_CMSDK_UART_H
#define QEMU_MPS2_CMSDK_UART_H

#include <stdbool.h>
#include <stdint.h>

#define CMSDK_UART0_BASE 0x40004000u
#define CMSDK_UART0_RX_IRQ 0u

/* Enables transmit and receive with the baud divider (at least 16; the
 * board's 25 MHz / 217 = 115200 baud; qemu does not pace the bytes), and
 * the receive interrupt when rx_irq. */
void cmsdk_uart_init(uint32_t base, uint32_t bauddiv, bool rx_irq);

/* Writes one byte when the transmit buffer is free: true, else false. */
bool cmsdk_uart_put(uint32_t base, uint8_t byte);

/* Reads one received byte: true, or false when none is waiting. */
bool cmsdk_uart_get(uint32_t base, uint8_t *byte);

/* Clears the receive interrupt (before reading what came, so that a byte
 * arriving after the last read raises it again). */
void cmsdk_uart_rx_irq_clear(uint32_t base);

#endif
