/*
 * node_loop.h -- the one main loop of a JACO2 node: the CiA 402 drive
 * (co_402.h: the firmware core behind its CANopen stack) between an RX queue
 * that the board fills and a TX queue that the loop drains into the board's
 * transmit. Every target runs it: linux-node (SocketCAN), the simulator's
 * nodes (sim/launch/sim_node.c), a microcontroller port.
 *
 * A frame's way:
 *   receive interrupt / socket reader --node_loop_rx()--> RX queue
 *   node_loop_step(): RX queue --> co_402_rx() --> services --> OD --> core
 *                     co_402_process(): core --> OD --> TPDOs, heartbeat, EMCY
 *                     --> TX queue --> hal.can_send() --> bus
 *
 *   static fw_can_frame_t rx[64], tx[32];     // the board chooses the depths
 *   static node_loop_t loop;
 *   node_loop_cfg_t cfg = {.node_id = 3, .hal = &hal, .rx_buf = rx, .rx_cap = 64,
 *                          .tx_buf = tx, .tx_cap = 32};
 *   node_loop_init(&loop, &cfg, now_us);      // boot-up frame already sent
 *   receive interrupt:   node_loop_rx(&loop, &frame);
 *   every control period: node_loop_step(&loop, now_us);
 *   a frame came in:     node_loop_service(&loop, now_us);   // SYNC, SDO answered now
 *
 * The board's HAL (fw_hal.h) is used as given, but for CAN: hal.can_send is
 * the transmit the TX queue drains into (FW_OK: taken; FW_ERR_BUSY: not now,
 * the frame stays first in the queue for the next drain; anything else: the
 * frame is lost, counted in cnt.tx_failed), hal.can_receive is not called
 * (the board pushes what it receives with node_loop_rx, from wherever it
 * receives).
 *
 * Contexts. node_loop_rx is the RX queue's producer: one context (an
 * interrupt, a reader thread, or the main loop itself). Everything else is
 * the main loop's (node_loop_step, node_loop_init, the accessors and the
 * drive's functions on loop->drive). The TX queue's producer (the stack) and
 * consumer (the drain) are both inside node_loop_step.
 *
 * Critical sections: none are needed, so the HAL has none. The only data the
 * two contexts share is the RX queue, lock-free by construction (canq.h: one
 * writer per index, release/acquire ordering); the TX queue and the drive
 * are touched by the main loop only. A board with a second producer (a
 * second receive interrupt) serialises its own pushes or uses its own queue.
 *
 * Overrun. A frame the RX queue cannot take (node_loop_rx returns false) or
 * the TX queue cannot take (after one drain to make room) is counted
 * (canq_lost of either queue, node_loop_counters_t) and reported: at the
 * start of the next step the drive raises EMCY 0x8110 CAN overrun, once per
 * overrun (byte 3: which queue lost frames in that step, 1 receive, 2
 * transmit, 3 both; error register bit 4, communication); the first step
 * without a new loss clears it (EMCY 0x0000). A lost frame is
 * ordinary CAN life for the protocol (heartbeat and RPDO deadlines catch a
 * loss that lasts), so 0x8110 is of the class "limit": nothing stops.
 *
 * The CAN controller's state. Where the board fills hal.can_status, each
 * step gives it to the node first (co_node_can_status(): EMCY 0x8120 while
 * error passive, after a bus-off the drive's hold, 0x1029 sub 1 and EMCY
 * 0x8140 once recovered); a board that leaves it NULL (or whose call fails)
 * gives nothing, and the node reacts to nothing.
 *
 * Pure C11: no OS header, no heap, no global; time is passed in.
 */
#ifndef NODE_LOOP_H
#define NODE_LOOP_H

#include <stdbool.h>
#include <stdint.h>

#include "canq.h"
#include "co_402.h"
#include "fw_hal.h"

/* EMCY 0x8110 byte 3: which queue lost frames (OR-ed). */
#define NODE_LOOP_LOST_RX 0x01u
#define NODE_LOOP_LOST_TX 0x02u

typedef struct node_loop_cfg {
    uint8_t node_id;             /* 1 ... 9 */
    const fw_hal_t *hal;         /* the board's HAL; copied; can_send mandatory */
    fw_can_frame_t *rx_buf;      /* RX queue storage: rx_cap slots, a power of two */
    uint32_t rx_cap;
    fw_can_frame_t *tx_buf;      /* TX queue storage: tx_cap slots, a power of two */
    uint32_t tx_cap;
} node_loop_cfg_t;

typedef struct node_loop_counters {
    uint32_t rx_frames;          /* taken from the RX queue into the stack */
    uint32_t tx_frames;          /* taken by hal.can_send */
    uint32_t tx_failed;          /* hal.can_send lost them (FW_ERR_HAL, ...) */
    uint32_t tx_busy;            /* drains stopped by FW_ERR_BUSY (frames kept) */
    uint32_t overruns;           /* EMCY 0x8110 raised */
} node_loop_counters_t;

typedef struct node_loop {
    co_402_t drive;              /* the node: loop->drive.node, loop->drive.act */
    fw_hal_t board;              /* the board's HAL as given */
    canq_t rxq;
    canq_t txq;
    uint32_t rx_lost_seen;       /* canq_lost of each queue when last reported */
    uint32_t tx_lost_seen;
    bool overrun;                /* EMCY 0x8110 active */
    node_loop_counters_t cnt;
} node_loop_t;

/* Binds the queues, starts the drive (co_402_init_tx: the boot-up frame goes
 * into the TX queue) and drains the TX queue once. CO_ERR_ARG for a NULL
 * argument, a HAL without can_send, a queue capacity that is not a power of
 * two within 1 ... CANQ_MAX_CAP, or what co_402_init refuses. */
co_err_t node_loop_init(node_loop_t *loop, const node_loop_cfg_t *cfg, uint32_t now_us);

/* The RX queue's producer: one received frame in (any kind; the stack counts
 * what it does not take). true, or false when the queue was full (the frame
 * is lost, counted and reported by the next step). O(1), lock-free: may run
 * in the receive interrupt. */
bool node_loop_rx(node_loop_t *loop, const fw_can_frame_t *frame);

/* Free slots of the RX queue now (a socket reader may stop there and leave
 * the rest in its socket). Either context. */
uint32_t node_loop_rx_free(const node_loop_t *loop);

/* Consumer side: drops every frame waiting in the RX queue (a board that
 * takes its transceiver off the bus). Main loop. */
void node_loop_rx_flush(node_loop_t *loop);

/* One control period at now_us: reports the frames lost since the last step
 * (EMCY 0x8110), hands every frame waiting in the RX queue to the stack
 * (co_402_rx), runs the drive's tick (co_402_process: the core, the state
 * machine, the node's timers and TPDOs), and drains the TX queue into
 * hal.can_send. Cost: the drive's tick plus O(frames in + frames out). */
void node_loop_step(node_loop_t *loop, uint32_t now_us);

/* Between two steps, at now_us (not earlier than the last step's time): hands
 * every frame waiting in the RX queue to the stack now and drains the TX
 * queue, without the drive's tick. A board calls it as soon as it has pushed
 * a received frame (its main loop woken by the reception): a SYNC is
 * answered on reception (CiA 301: the synchronous TPDOs, sampled from the
 * drive's values of the last step, go out now, and the synchronous RPDOs
 * received before it are applied now), an SDO request or NMT command at
 * once, instead of at the next control period. Main loop. */
void node_loop_service(node_loop_t *loop, uint32_t now_us);

/* How long after now_us (the time of the last step) the board may wait
 * before it runs the next step, running the steps it skipped then, each at
 * its own time (a simulated plant catches up): 0 while every step must run on
 * time (NMT operational: PDOs and their deadlines; the drive powered or
 * stopping; an overrun being reported); else the time until the node's next
 * heartbeat is due, at most max_us. Only what the node sends of its own
 * accord (a heartbeat, an EMCY of an unpowered drive) can be late by it; a
 * board that wakes at every received frame (node_loop_service) still answers
 * at once. Main loop. */
uint32_t node_loop_idle_us(const node_loop_t *loop, uint32_t now_us, uint32_t max_us);

/* Drains the TX queue into hal.can_send (node_loop_step does it at its end;
 * a board may call it between steps). Main loop. */
void node_loop_tx_drain(node_loop_t *loop);

#endif /* NODE_LOOP_H */
