/*
 * fdcan_model.h -- a model of one STM32G4 FDCAN instance's registers and
 * message RAM on the host, behind the driver's register access
 * (firmware/boards/stm32g4/fdcan.c built with FDCAN_REG_MODEL). It keeps
 * the rules the driver must follow and counts what breaks them
 * (fm_violations): configuration registers written outside INIT+CCE, a TX
 * add request for a buffer other than the FIFO's put index, an RX
 * acknowledge of another element than the get index.
 *
 * What it models of the peripheral (RM0440): CCCR.INIT/CCE (CCE only with
 * INIT, cleared with it); IR write-1-to-clear, IE, ILS groups and ILE to
 * the two interrupt lines; the TX FIFO (3 buffers, TXFQS, TXBAR, TXBRP,
 * TXBTO, TXBCR/TXBCF while in INIT) and RX FIFO 0 (3 elements, RXF0S,
 * RXF0A, RF0N/RF0F/RF0L); the standard filter list and RXGFC's global
 * rules; ECR/PSR from the error counters the test sets, IR.EP/EW/BO on each
 * change, INIT set by a bus-off, and the recovery: after the driver cleared
 * INIT, 129 x 11 recessive bits, then error active with both counters 0.
 * One instance (a test program's global).
 */
#ifndef FDCAN_MODEL_H
#define FDCAN_MODEL_H

#include <stdbool.h>
#include <stdint.h>

#include "fw_hal.h"

#define FM_LOG_MAX 64u

void fm_reset(void);
uintptr_t fm_base(void);
uintptr_t fm_ram(void);

/* Register as the bus would read it (for the test's checks). */
uint32_t fm_reg(uint32_t off);

/* Everything pending in the TX FIFO goes on the bus, oldest first, when the
 * controller is on it (INIT clear, not bus-off): into the log. */
void fm_run(void);
unsigned fm_sent(void);
const fw_can_frame_t *fm_sent_frame(unsigned i);

/* A frame from the bus: true when it landed in RX FIFO 0 (accepted by the
 * filters and room in the FIFO); false when filtered out, the FIFO was full
 * (RF0L), or the controller is in INIT. */
bool fm_receive(const fw_can_frame_t *f);

/* The error counters now (tec > 255: bus-off). */
void fm_set_errors(unsigned tec, unsigned rec);
/* n recessive bits on the bus (the bus-off recovery counts them). */
void fm_idle_bits(unsigned n);

/* Interrupt line 0 or 1 asserted now (IR & IE, by ILS, enabled by ILE). */
bool fm_line(unsigned line);

/* Rule breaks counted since fm_reset. */
unsigned fm_violations(void);

#endif /* FDCAN_MODEL_H */
