/*
 * co_402.h -- a JACO2 actuator as a CiA 402 servo drive: the firmware core
 * (fw_actuator.h) behind a CiA 301 node (co_node.h).
 *
 *   co_402_t d;                       // owned by the caller (board, simulator)
 *   co_402_init(&d, node_id, &hal, now_us);   // node 1..9; boot-up is sent
 *   every control tick:  co_402_process(&d, now_us);
 *
 * co_402_process() takes the received frames from the HAL (hal.can_receive),
 * runs the actuator's tick, the drive state machine and the EMCY mapping,
 * refreshes the objects the node reports, then the node's timers (heartbeat,
 * TPDOs). Frames go out through hal.can_send. A board that receives frames
 * some other way may call co_402_rx() instead (and leave can_receive NULL).
 * Like the node's services, the drive is an object: its state (co_402_t: the
 * node it owns, the actuator, the state machine), _init, _rx and _process
 * with the time passed in.
 *
 * What the objects mean (units: docs/protocol.md, generated with the object
 * dictionary):
 *   0x6040/0x6041  CiA 402 state machine; a command acts when the controlword
 *                  is received (SDO or RPDO); fault reset on the rising edge
 *                  of bit 7. Statusword bit 10 target reached, 11 internal limit
 *                  active (any limit of the core: position, speed, current,
 *                  stall, derating, command timeout, outside the range),
 *                  12 (CSP: following the target; PP: set-point acknowledge),
 *                  13 following error (the drive holds, see below).
 *   0x6060/0x6061  1 profile position (new set-point on the rising edge of
 *                  bit 4, bit 6 relative, bit 8 halt; speed 0x6081 capped by
 *                  0x6080), 8 cyclic synchronous position (every write of
 *                  0x607A is a new target); 0 written means no mode change.
 *   0x605A         quick stop: 0 output off; 1, 2 stop, then switch on
 *                  disabled; 5, 6 (default 6) stop and stay in quick stop
 *                  active, powered, holding; controlword 0x000F goes back to
 *                  operation enabled from where the stop left the drive (16).
 *   0x605E         fault reaction for faults that leave the output on (heart-
 *                  beat loss with 0x6007 = 1): 0 output off, 1, 2 controlled
 *                  stop then off. The core's faults (over-temperature, over-
 *                  current, sensors) turn the output off in the core's tick.
 *   Following error (the core's limit FW_LIMIT_FOLLOWING): the core stops and
 *   holds, powered; the drive goes from operation enabled to quick stop active
 *   and stays there (whatever 0x605A says) with EMCY 0x8611, statusword bits
 *   7, 11, 13 and 0x603F = 0x8611, until enable operation (16).
 *   0x6007         heartbeat loss: 0 nothing, 1 fault, 2 disable voltage,
 *                  3 (default) quick stop from operation enabled (0x605A);
 *                  in any other state nothing changes. EMCY 0x8130 is sent
 *                  with every option; while the heartbeat stays away 0x603F
 *                  reads 0x8130 and statusword bit 7 (warning) is set; EMCY
 *                  0x0000 when it returns (the drive stays where 0x6007 put it).
 *   0x2040         command timeout, ms (0 off): no controlword or target within
 *                  it while operation enabled: the core's controlled stop, then
 *                  hold (EMCY 0x8A00, bits 7 and 11, 0x603F = 0x8A00); the next
 *                  target resumes.
 *   RPDO timeout (0x140x sub 5): EMCY 0x8250 from the node; in operation
 *                  enabled a controlled stop, then hold; the next target goes on.
 *   0x607D, 0x6080, 0x6073, 0x2030, 0x2040 are handed to the core, which
 *   refuses what its rules refuse; the refusal becomes the SDO abort code.
 *   A powered joint more than CO_402_SAG_MARGIN_MDEG past 0x607D (a load the
 *   current cap cannot hold) raises EMCY 0x8613 (byte 3: 0 below, 1 above)
 *   and statusword bits 7 and 11.
 *
 * Context: all calls from the control loop (not re-entrant). No heap.
 */
#ifndef CO_402_H
#define CO_402_H

#include <stdbool.h>
#include <stdint.h>

#include "co_node.h"
#include "fw_actuator.h"

typedef enum co_402_state {
    CO_402_NOT_READY,
    CO_402_SWITCH_ON_DISABLED,
    CO_402_READY_TO_SWITCH_ON,
    CO_402_SWITCHED_ON,
    CO_402_OPERATION_ENABLED,
    CO_402_QUICK_STOP_ACTIVE,
    CO_402_FAULT_REACTION_ACTIVE,
    CO_402_FAULT
} co_402_state_t;

/* Statusword bits. */
#define CO_402_SW_READY        0x0001u
#define CO_402_SW_SWITCHED_ON  0x0002u
#define CO_402_SW_OP_ENABLED   0x0004u
#define CO_402_SW_FAULT        0x0008u
#define CO_402_SW_VOLTAGE      0x0010u
#define CO_402_SW_QUICK_STOP   0x0020u  /* 0 = quick stop active */
#define CO_402_SW_SO_DISABLED  0x0040u
#define CO_402_SW_WARNING      0x0080u
#define CO_402_SW_REMOTE       0x0200u
#define CO_402_SW_TARGET       0x0400u
#define CO_402_SW_LIMIT        0x0800u
#define CO_402_SW_OMS12        0x1000u
#define CO_402_SW_OMS13        0x2000u

/* Modes of operation. */
#define CO_402_MODE_PP  1
#define CO_402_MODE_CSP 8

/* Position window of "target reached" (statusword bit 10), mdeg. */
#ifndef CO_402_TARGET_WINDOW_MDEG
#define CO_402_TARGET_WINDOW_MDEG 500
#endif
/* Ticks a limit must hold (or stay gone) before its EMCY is sent (or
 * cleared): keeps a limit that flickers at its edge from flooding the bus. */
#ifndef CO_402_LIMIT_DEBOUNCE_TICKS
#define CO_402_LIMIT_DEBOUNCE_TICKS 20u
#endif

/* How far past 0x607D a powered joint must be to raise EMCY 0x8613, mdeg. */
#ifndef CO_402_SAG_MARGIN_MDEG
#define CO_402_SAG_MARGIN_MDEG 500
#endif

#define CO_402_N_EMCY 12u

typedef struct co_402_counters {
    uint32_t targets_refused;   /* fw_actuator_set_target refused (CSP/PP) */
    uint32_t rx_errors;         /* hal.can_receive reported an error */
    uint32_t rx_not_classic;    /* extended, RTR or error frames, a length no frame has
                                   (an FD frame goes to the node: its RPDOs take it) */
} co_402_counters_t;

typedef struct co_402 {
    co_node_t node;
    fw_actuator_t act;
    fw_hal_t hal;
    co_402_state_t state;
    uint16_t cw;                /* last controlword processed */
    bool comm_fault;            /* heartbeat loss with 0x6007 = 1 */
    uint16_t comm_fault_code;
    bool reaction_stop;         /* fault reaction: controlled stop in progress */
    bool pp_ack;                /* PP: set-point acknowledged (bit 12) */
    bool qs_stay;               /* quick stop that stays in QSA once stopped */
    bool status_fresh;          /* the OD's statusword and error code are what they
                                   would be now (update_status ran; since then nothing
                                   they show changed but the target): a target written
                                   then updates the one bit it can change */
    uint32_t emcy_on;           /* EMCY table entries raised (bit per entry) */
    uint32_t emcy_want_since[CO_402_N_EMCY];
    uint8_t emcy_stable[CO_402_N_EMCY];
    uint32_t now_us;
    co_402_counters_t cnt;
    /* Where the node's frames go (hal.can_send, or the node loop's TX
     * queue): node.cfg.send and send_ctx. */
} co_402_t;

/* Initialises the actuator (fw_actuator_config_default(node_id)), the node
 * (kind from the node ID) and the objects the core decides (limits, caps).
 * CO_ERR_ARG for a node ID outside 1..9 or a HAL without can_send; other
 * refusals of the core are returned as CO_ERR_ARG too. */
co_err_t co_402_init(co_402_t *d, uint8_t node_id, const fw_hal_t *hal, uint32_t now_us);

/* LSS store configuration (co_lss.h) writes the pending node ID and bit
 * timing index into the HAL's storage (hal.nvm_write; without it the node
 * answers "store not supported") at this offset, after the core's
 * calibration record. A board's main reads them back before co_402_init:
 * true and the values when a valid record is stored. The simulated boards
 * take their node ID from the command line and do not. */
#define CO_402_LSS_NVM_OFFSET 48u
bool co_402_lss_stored(const fw_hal_t *hal, uint8_t *node_id, uint8_t *bit_timing);

/* The same, with the node's frames sent through tx(tx_ctx, frame) instead of
 * hal.can_send (which may then be NULL): the node loop (firmware/node) puts
 * them into its TX queue. tx returns FW_OK, or FW_ERR_HAL when the frame is
 * lost (the node counts it in node.cnt.tx_failed). The boot-up frame goes out
 * through tx before this returns. CO_ERR_ARG for tx NULL too. */
co_err_t co_402_init_tx(co_402_t *d, uint8_t node_id, const fw_hal_t *hal,
                        fw_err_t (*tx)(void *ctx, const fw_can_frame_t *frame), void *tx_ctx,
                        uint32_t now_us);

/* One received frame (when the board does not use hal.can_receive). */
void co_402_rx(co_402_t *d, const fw_can_frame_t *frame, uint32_t now_us);

/* One control tick (see the top of this file). */
void co_402_process(co_402_t *d, uint32_t now_us);

co_402_state_t co_402_state(const co_402_t *d);
/* The statusword as it is reported. */
uint16_t co_402_statusword(const co_402_t *d);
/* Name of a state ("OPERATION ENABLED", ...). */
const char *co_402_state_name(co_402_state_t s);

/* The actuator kind (CO_OD_KIND_*) of a node ID 1..9; 0xFF otherwise. */
uint8_t co_402_kind_of(uint8_t node_id);

#endif /* CO_402_H */
