/*
 * fdcan.h -- register-level driver of one STM32G4 FDCAN instance (classic
 * CAN at 1 Mbit/s, CAN FD with a 5 Mbit/s data phase), behind the node's
 * HAL (fw_hal.h: can_send, can_status) and RX queue (node_loop_rx).
 *
 *   fdcan_cfg_t cfg = {.base = FDCAN1_BASE, .ram = FDCAN1_RAM, .kernel_hz = 85000000,
 *                      .nominal_bps = 1000000, .data_bps = 5000000,
 *                      .rx = push, .rx_ctx = &loop};
 *   fdcan_canopen_filters(node_id, cfg.filters, &cfg.n_filters);
 *   fdcan_init(&can, &cfg);                  // leaves INIT: on the bus
 *   FDCAN1_IT0 interrupt:  fdcan_isr_rx(&can);      // RX FIFO 0 -> cfg.rx
 *   FDCAN1_IT1 interrupt:  fdcan_isr_status(&can);  // EP / EW / BO flags
 *   main loop:             fdcan_send(&can, &frame) (the TX queue's drain),
 *                          fdcan_service(&can) then fdcan_status(&can, &st)
 *
 * Contexts. fdcan_isr_rx is the only code that reads RX FIFO 0 and the only
 * caller of cfg.rx (the node's RX queue producer); fdcan_isr_status alone
 * writes bus_offs; everything else runs in the main loop. The two share no
 * register write: RX FIFO 0's acknowledge and the IR flags of its group
 * belong to the RX interrupt, the EP/EW/BO flags to the status interrupt,
 * the TX FIFO and CCCR to the main loop. No interrupt is masked.
 *
 * Bus-off. The controller sets CCCR.INIT by itself when it goes bus-off.
 * fdcan_service (main loop) then cancels what waits in the TX FIFO and
 * clears INIT: the controller counts 129 occurrences of 11 recessive bits
 * and comes back error active with both counters at 0. While it is off
 * fdcan_send loses frames (FW_ERR_HAL: the node counts them).
 *
 * Register access goes through fdcan_rd/fdcan_wr (fdcan.c): volatile loads
 * and stores on the target; with FDCAN_REG_MODEL defined (the host test,
 * tests/stm32/) calls into a model of the peripheral.
 */
#ifndef FDCAN_H
#define FDCAN_H

#include <stdint.h> /* before stdatomic.h: newlib's needs its types */
#include <stdatomic.h>
#include <stdbool.h>

#include "fw_hal.h"

#define FDCAN_MAX_FILTERS 28u

/* One standard-identifier acceptance filter into RX FIFO 0. */
typedef struct fdcan_filter {
    uint8_t type;    /* FDCAN_SFT_RANGE, _DUAL, _MASK (fdcan_regs.h) */
    uint16_t id1;    /* range: first; dual: one; mask: the identifier */
    uint16_t id2;    /* range: last; dual: the other; mask: the mask */
} fdcan_filter_t;

/* One bit time: prescaler and segments in time quanta (not minus one). */
typedef struct fdcan_timing {
    uint16_t brp;
    uint16_t seg1;   /* propagation + phase 1 */
    uint16_t seg2;   /* phase 2 */
    uint16_t sjw;
} fdcan_timing_t;

typedef struct fdcan_cfg {
    uintptr_t base;          /* FDCAN1_BASE ... */
    uintptr_t ram;           /* its message RAM */
    uint32_t kernel_hz;      /* fdcan_ker_ck */
    uint32_t nominal_bps;    /* arbitration phase (classic frames) */
    uint32_t data_bps;       /* FD data phase with BRS; 0 = classic CAN only */
    bool (*rx)(void *ctx, const fw_can_frame_t *frame);  /* false: the queue was full */
    void *rx_ctx;
    fdcan_filter_t filters[FDCAN_MAX_FILTERS];
    uint8_t n_filters;       /* 0 = accept every standard frame */
} fdcan_cfg_t;

typedef struct fdcan {
    uintptr_t base, ram;
    bool fd;
    bool (*rx)(void *ctx, const fw_can_frame_t *frame);
    void *rx_ctx;
    fdcan_timing_t nominal, data;
    /* RX interrupt's */
    uint32_t rx_frames;      /* handed to rx */
    uint32_t rx_refused;     /* rx returned false (the node counts them too) */
    atomic_uint_least32_t rx_hw_lost;  /* RX FIFO 0 overflowed (RF0L) */
    /* status interrupt's */
    atomic_uint_least32_t bus_offs;    /* IR.BO with PSR.BO: entries into bus-off */
    atomic_uint_least32_t status_irqs;
    /* main loop's */
    uint32_t tx_frames;      /* taken into the TX FIFO */
    uint32_t tx_lost;        /* refused while off the bus or unencodable */
    uint32_t tx_cancelled;   /* dropped from the TX FIFO at a bus-off */
    uint32_t recoveries;     /* INIT cleared after a bus-off */
} fdcan_t;

/* The bit time for kernel_hz and bps with the sample point nearest
 * sample_permille, the fewest prescaler (most quanta) within the field limits
 * of the nominal (data = false) or data phase: 0, or -1 when no integer
 * division gives bps exactly. */
int fdcan_timing(uint32_t kernel_hz, uint32_t bps, uint16_t sample_permille, bool data,
                 fdcan_timing_t *t);

/* The CANopen node's filters: NMT (0x000), SYNC and TIME (0x080, 0x100),
 * its RPDOs (0x200/0x300/0x400/0x500 + id), its SDO (0x600 + id), the
 * heartbeats (0x701-0x77F) and LSS from the master (0x7E5). */
void fdcan_canopen_filters(uint8_t node_id, fdcan_filter_t *out, uint8_t *n);

/* Configures and starts the controller (INIT, CCE, bit timing, FD,
 * filters, TX FIFO mode, interrupts, leaves INIT). FW_OK, FW_ERR_INVALID
 * for a bit rate the clock cannot give or too many filters, FW_ERR_HAL
 * when the controller does not acknowledge INIT. */
fw_err_t fdcan_init(fdcan_t *c, const fdcan_cfg_t *cfg);

/* Main loop: one frame into the TX FIFO. FW_OK, FW_ERR_BUSY (FIFO full),
 * FW_ERR_HAL (off the bus, or an FD frame on a classic-only controller). */
fw_err_t fdcan_send(fdcan_t *c, const fw_can_frame_t *f);

/* Main loop: starts the recovery from a bus-off (see above). */
void fdcan_service(fdcan_t *c);

/* Main loop: the error state from PSR and ECR. Always FW_OK. */
fw_err_t fdcan_status(const fdcan_t *c, fw_can_status_t *st);

/* Interrupt line 0: every frame of RX FIFO 0 to cfg.rx. */
void fdcan_isr_rx(fdcan_t *c);
/* Interrupt line 1: the error state flags (counts bus-offs). */
void fdcan_isr_status(fdcan_t *c);

/* DLC <-> length (classic 0..8; FD 12, 16, 20, 24, 32, 48, 64). */
uint8_t fdcan_len_to_dlc(uint8_t len);
uint8_t fdcan_dlc_to_len(uint8_t dlc);

#endif /* FDCAN_H */
