/*
 * co_node.h -- a CiA 301 CANopen slave: NMT, heartbeat producer and consumer,
 * SDO server (expedited and segmented), 4 TPDOs + 4 RPDOs, SYNC consumer,
 * EMCY producer with error register (0x1001) and history (0x1003).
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
 * Contract: all functions of one node are called from one context (or the
 * caller serialises them). None blocks; co_node_rx() and co_node_process()
 * cost O(number of PDOs x mapped entries x log(OD size)) at most.
 *
 * Bad input never crashes the node nor changes its state: an SDO error is
 * answered with its abort code; a frame that cannot be answered (wrong length
 * of NMT, SYNC, heartbeat, SDO; a PDO shorter than its mapping) is counted in
 * co_node_t.cnt, the short RPDO also raises EMCY 0x8210.
 */
#ifndef CO_NODE_H
#define CO_NODE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "co_emcy.h"
#include "co_hb.h"
#include "co_od.h"
#include "co_types.h"

/* ---- configuration ---------------------------------------------------------- */
#ifndef CO_CFG_SDO_BUF
#define CO_CFG_SDO_BUF 64u              /* longest segmented transfer, bytes */
#endif
#if CO_CFG_SDO_BUF < 8u || CO_CFG_SDO_BUF > 1024u
#error "CO_CFG_SDO_BUF must be within 8 ... 1024"
#endif
#ifndef CO_CFG_SDO_TIMEOUT_US
#define CO_CFG_SDO_TIMEOUT_US 1000000u  /* segmented transfer: next segment within */
#endif

#define CO_N_PDO 4u


/* NMT command specifiers. */
#define CO_NMT_CS_START      0x01u
#define CO_NMT_CS_STOP       0x02u
#define CO_NMT_CS_PREOP      0x80u
#define CO_NMT_CS_RESET_NODE 0x81u
#define CO_NMT_CS_RESET_COMM 0x82u


/* Events told to the application. */
typedef enum co_event {
    CO_EV_NMT_STATE,       /* arg: new co_nmt_state_t */
    CO_EV_RESET_NODE,      /* before the objects go back to factory values */
    CO_EV_RESET_COMM,
    CO_EV_HB_LOSS,         /* arg: node ID whose heartbeat stayed away */
    CO_EV_HB_RESUMED,      /* arg: node ID */
    CO_EV_RPDO_TIMEOUT,    /* arg: RPDO number 0..3 */
    CO_EV_SYNC             /* a SYNC was processed (after PDOs) */
} co_event_t;

struct co_node;


typedef struct co_app {
    void *ctx;
    /* Vets a write from the bus (SDO or RPDO) to an entry after the generic
     * checks passed (access, length, range); returns 0 or an SDO abort code.
     * May be NULL. Not called for the communication objects 0x1000-0x1FFF. */
    uint32_t (*check_write)(void *ctx, struct co_node *node, const co_od_entry_t *e,
                            uint32_t value);
    /* After a write from the bus was stored. May be NULL. */
    void (*written)(void *ctx, struct co_node *node, const co_od_entry_t *e);
    /* An event; may be NULL. */
    void (*event)(void *ctx, struct co_node *node, co_event_t ev, uint32_t arg);
} co_app_t;

typedef struct co_node_cfg {
    uint8_t node_id;       /* 1 ... 127 */
    uint8_t kind;          /* CO_OD_KIND_* */
    co_send_fn send;
    void *send_ctx;
    co_app_t app;
} co_node_cfg_t;

/* Anomalies, counted (never a silent drop). */
typedef struct co_counters {
    uint32_t rx_frames;
    uint32_t rx_ignored;       /* not for this node, or not in this NMT state */
    uint32_t nmt_bad_len;
    uint32_t sync_bad_len;
    uint32_t hb_bad_len;
    uint32_t sdo_bad_len;
    uint32_t sdo_aborts;       /* abort frames sent */
    uint32_t sdo_timeouts;
    uint32_t sdo_interrupted;  /* a request while a segmented transfer was open */
    uint32_t rpdo_short;
    uint32_t rpdo_long;
    uint32_t rpdo_refused;     /* a mapped value refused by the range or the app */
    uint32_t tx_failed;        /* (EMCY's own anomalies: node->emcy.dropped) */
} co_counters_t;

typedef enum co_sdo_state {
    CO_SDO_IDLE,
    CO_SDO_DOWNLOAD,       /* segmented download in progress */
    CO_SDO_UPLOAD          /* segmented upload in progress */
} co_sdo_state_t;

typedef struct co_sdo_server {
    co_sdo_state_t state;
    const co_od_entry_t *entry;
    uint16_t index;
    uint8_t sub;
    uint8_t toggle;
    uint16_t size;         /* bytes announced (download) or to send (upload) */
    uint16_t pos;
    uint32_t last_us;
    uint8_t buf[CO_CFG_SDO_BUF];
} co_sdo_server_t;

/* A PDO's parameters as the OD holds them, resolved when they change (so a
 * tick needs no look-up). */
typedef struct co_pdo_cfg {
    uint32_t cob;          /* 0x14xx/0x18xx sub 1 */
    uint8_t type;          /* sub 2 */
    uint16_t inhibit;      /* sub 3 (TPDO), 100 us */
    uint16_t event_ms;     /* sub 5 */
    uint8_t n;             /* mapped entries resolved */
    uint8_t len;           /* their bytes */
    const co_od_entry_t *map[CO_OD_PDO_MAX_ENTRIES];
} co_pdo_cfg_t;

typedef struct co_tpdo {
    co_pdo_cfg_t cfg;
    uint8_t sync_count;
    bool pending;          /* an event waits for the inhibit time / the next SYNC */
    bool sent_once;
    uint8_t last_len;
    uint8_t last[8];
    uint32_t last_tx_us;
} co_tpdo_t;

typedef struct co_rpdo {
    co_pdo_cfg_t cfg;
    bool sync_pending;     /* received, to be applied on the next SYNC */
    uint8_t sync_len;
    uint8_t sync_data[8];
    bool monitoring;       /* event timer armed by a first reception */
    bool timed_out;
    uint32_t last_rx_us;
} co_rpdo_t;

typedef struct co_node {
    co_od_t od;
    co_node_cfg_t cfg;
    co_nmt_state_t nmt;
    co_sdo_server_t sdo;
    co_tpdo_t tpdo[CO_N_PDO];
    co_rpdo_t rpdo[CO_N_PDO];
    co_hb_t hb;            /* heartbeat producer and consumers (co_hb.h) */
    co_emcy_t emcy;        /* the EMCY producer (co_emcy.h) */
    uint32_t now_us;       /* time of the last call */
    co_counters_t cnt;
    co_tx_t tx;            /* cfg.send, counting into cnt.tx_failed */
} co_node_t;

/* Initialises the node: objects to factory values, boot-up message sent, NMT
 * state pre-operational. CO_ERR_ARG for node_id outside 1...127, kind outside
 * the kinds, or send NULL (node untouched then). */
co_err_t co_node_init(co_node_t *node, const co_node_cfg_t *cfg, uint32_t now_us);

/* Processes one received frame (any identifier; frames for others are
 * counted as ignored). */
void co_node_rx(co_node_t *node, const co_frame_t *frame, uint32_t now_us);

/* Runs the timers: heartbeat, event-driven TPDOs, inhibit times, SDO
 * timeout, heartbeat consumer, RPDO deadlines, EMCY queue. Call at least
 * every millisecond (any rate works; timers have the call's granularity). */
void co_node_process(co_node_t *node, uint32_t now_us);

co_nmt_state_t co_node_nmt(const co_node_t *node);

/* Reads or writes an entry as the bus would (all checks, hooks, side
 * effects); returns 0 or the SDO abort code. *len: bytes read. */
uint32_t co_node_read(co_node_t *node, const co_od_entry_t *e, uint8_t *buf, size_t cap,
                      size_t *len);
uint32_t co_node_write(co_node_t *node, const co_od_entry_t *e, const uint8_t *data,
                       size_t len);

/* EMCY: co_emcy_raise(&node->emcy, ...), co_emcy_clear, co_emcy_active,
 * co_emcy_register (co_emcy.h). */

#endif /* CO_NODE_H */
