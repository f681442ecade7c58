/*
 * co_node.h -- a CiA 301 CANopen slave: NMT, heartbeat producer and consumer,
 * SDO server (expedited and segmented), 4 TPDOs + 4 RPDOs, SYNC consumer,
 * EMCY producer with error register (0x1001) and history (0x1003), LSS slave
 * (CiA 305: node-ID and bit timing configuration, fast scan; co_lss.h).
 *
 * One co_node_t per node, owned by the caller (no heap, no globals); several
 * nodes may live in one process. Time is passed in as a free-running
 * microsecond counter (now_us, wrapping at 2^32; intervals up to 35 minutes
 * are measured correctly). Frames go out through the send callback of the
 * configuration; frames come in through co_node_rx().
 *
 * The application (the CiA 402 drive, co_402.h) hooks in through co_app_t:
 * it vets writes to its own objects, hears about every write from the bus,
 * and about events (heartbeat loss, RPDO timeout, resets).
 *
 * The node is the wiring of its services, each an object of its own with
 * only what it needs; it owns them, routes each frame by its COB-ID to the
 * one it is for and runs their timers. Who uses whom (no circle):
 *
 *     co_node --> co_sdo  --> co_access --> co_od, co_hb (0x1016), co_app (hooks)
 *        |        co_sync --> co_pdo --> co_access, co_emcy
 *        |        co_pdo, co_hb, co_emcy, co_lss
 *        +------> co_app (events, the LSS store hook)
 *
 * SDO downloads and RPDO values are written through co_access alike. A
 * write to a communication object comes back to the node through
 * co_access_t.comm_written (a function the node gives it), and the node
 * tells the service concerned (PDO parameters, heartbeat, error history).
 *
 * Contract: all functions of one node are called from one context (or the
 * caller serialises them). None blocks; co_node_rx() and co_node_process()
 * cost O(number of PDOs x mapped entries x log(OD size)) at most.
 *
 * Bad input never crashes the node nor changes its state: an SDO error is
 * answered with its abort code; a frame that cannot be answered (wrong length
 * of NMT, SYNC, heartbeat, SDO; a PDO shorter than its mapping) is counted in
 * co_node_t.cnt or the service's counters, the short RPDO also raises EMCY
 * 0x8210.
 */
#ifndef CO_NODE_H
#define CO_NODE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "co_access.h"
#include "co_app.h"
#include "co_emcy.h"
#include "co_hb.h"
#include "co_lss.h"
#include "co_od.h"
#include "co_pdo.h"
#include "co_sdo.h"
#include "co_sync.h"
#include "co_types.h"
#include "fw_hal.h"

/* NMT command specifiers. */
#define CO_NMT_CS_START      0x01u
#define CO_NMT_CS_STOP       0x02u
#define CO_NMT_CS_PREOP      0x80u
#define CO_NMT_CS_RESET_NODE 0x81u
#define CO_NMT_CS_RESET_COMM 0x82u

typedef struct co_node_cfg {
    uint8_t node_id;       /* 1 ... 127 */
    uint8_t kind;          /* CO_OD_KIND_* */
    co_send_fn send;
    void *send_ctx;
    co_app_t app;          /* co_app.h */
    bool fd_bus;           /* the bus carries CAN FD frames (the board's hal.can_fd):
                              PDOs up to 64 bytes, sent as FD frames with BRS */
} co_node_cfg_t;

/* The node's own anomalies, counted (never a silent drop). The services
 * count theirs: node->sdo.cnt, node->pdo.cnt, node->sync.bad_len,
 * node->emcy.dropped. */
typedef struct co_counters {
    uint32_t rx_frames;
    uint32_t rx_ignored;       /* not for this node, or not in this NMT state */
    uint32_t nmt_bad_len;
    uint32_t hb_bad_len;
    uint32_t tx_failed;        /* the send function refused a frame */
} co_counters_t;

/* What the node has seen of its CAN controller (co_node_can_status()). */
typedef struct co_node_can {
    bool seen;             /* a status was given */
    bool off;              /* in a bus-off (or one was counted) not yet recovered */
    uint32_t bus_offs;     /* the controller's bus-off count when last recovered */
    uint32_t recoveries;   /* EMCY 0x8140 raised */
} co_node_can_t;

typedef struct co_node {
    co_od_t od;
    co_node_cfg_t cfg;
    co_nmt_state_t nmt;
    co_access_t access;    /* object access as the bus would (co_access.h) */
    co_sdo_t sdo;          /* the SDO server (co_sdo.h) */
    co_pdo_t pdo;          /* TPDOs and RPDOs (co_pdo.h) */
    co_sync_t sync;        /* the SYNC consumer (co_sync.h) */
    co_hb_t hb;            /* heartbeat producer and consumers (co_hb.h) */
    co_emcy_t emcy;        /* the EMCY producer (co_emcy.h) */
    co_lss_t lss;          /* the LSS slave (co_lss.h) */
    uint32_t now_us;       /* time of the last call */
    co_counters_t cnt;
    co_tx_t tx;            /* cfg.send, counting into cnt.tx_failed */
    co_node_can_t can;     /* the CAN controller's state as last given */
} co_node_t;

/* Initialises the node: objects to factory values, boot-up message sent, NMT
 * state pre-operational. CO_ERR_ARG for node_id outside 1...127, kind outside
 * the kinds, or send NULL (node untouched then). */
co_err_t co_node_init(co_node_t *node, const co_node_cfg_t *cfg, uint32_t now_us);

/* Processes one received frame (any identifier; frames for others are
 * counted as ignored). LSS requests (0x7E5) are served in every NMT state; a
 * node ID configured over LSS becomes the node's at the next NMT reset
 * communication or reset node (the objects' "$NODEID" values follow it;
 * 0x1018:4, the serial number, stays the one of init). */
void co_node_rx(co_node_t *node, const co_frame_t *frame, uint32_t now_us);

/* Runs the timers: heartbeat, event-driven TPDOs, inhibit times, SDO
 * timeout, heartbeat consumer, RPDO deadlines, EMCY queue. Call at least
 * every millisecond (any rate works; timers have the call's granularity). */
void co_node_process(co_node_t *node, uint32_t now_us);

co_nmt_state_t co_node_nmt(const co_node_t *node);

/*
 * The CAN controller's error state (the board's HAL can_status; the node
 * loop gives it every step). CiA 301's reactions:
 *  - error passive: EMCY 0x8120 (error register bit 4; byte 3: 1 the
 *    transmit, 2 the receive counter at 128 or more), cleared (EMCY 0x0000)
 *    when error active again;
 *  - bus-off (the state, or a bus-off count higher than at the last
 *    recovery: one that ended between two calls): communication is lost:
 *    the application hears CO_EV_BUS_OFF (the drive stops and holds), then
 *    0x1029 sub 1 applies (0 pre-operational if operational, 1 no change,
 *    2 stopped);
 *  - back from bus-off: EMCY 0x8140 (byte 3: the bus-offs since the last
 *    recovery, at most 255), cleared at once (an event: 0x1003 keeps it).
 * The first call takes the controller's bus-off count as it is (bus-offs
 * before the node started are not this node's).
 */
void co_node_can_status(co_node_t *node, const fw_can_status_t *st, uint32_t now_us);

/* Reads or writes an entry as the bus would (all checks, hooks, side
 * effects: co_access_read/co_access_write on node->access); returns 0 or the
 * SDO abort code. *len: bytes read. */
uint32_t co_node_read(co_node_t *node, const co_od_entry_t *e, uint8_t *buf, size_t cap,
                      size_t *len);
uint32_t co_node_write(co_node_t *node, const co_od_entry_t *e, const uint8_t *data,
                       size_t len);

/* EMCY: co_emcy_raise(&node->emcy, ...), co_emcy_clear, co_emcy_active,
 * co_emcy_register (co_emcy.h). */

#endif /* CO_NODE_H */
