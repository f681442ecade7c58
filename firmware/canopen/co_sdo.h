/*
 * co_sdo.h -- the SDO server of a CiA 301 node: expedited and segmented
 * upload and download on 0x600 + node ID, answered on 0x580 + node ID; every
 * error answered with its CiA 301 abort code.
 *
 * One co_sdo_t per node, inside its co_node_t (node->sdo). It holds only its
 * transfer (state, buffer, timer), its counters, the node's object access
 * (co_access.h: every read and write goes through it) and the node's way out.
 * The node hands it the frames of its request COB-ID. Not re-entrant; no
 * heap; O(log OD size) per call.
 */
#ifndef CO_SDO_H
#define CO_SDO_H

#include <stdint.h>

#include "co_access.h"
#include "co_od.h"
#include "co_types.h"

#ifndef CO_CFG_SDO_BUF
#define CO_CFG_SDO_BUF 64u              /* longest segmented transfer, bytes */
#endif
#if CO_CFG_SDO_BUF < 8u || CO_CFG_SDO_BUF > 1024u
#error "CO_CFG_SDO_BUF must be within 8 ... 1024"
#endif
#ifndef CO_CFG_SDO_TIMEOUT_US
#define CO_CFG_SDO_TIMEOUT_US 1000000u  /* segmented transfer: next segment within */
#endif

typedef enum co_sdo_state {
    CO_SDO_IDLE,
    CO_SDO_DOWNLOAD,       /* segmented download in progress */
    CO_SDO_UPLOAD          /* segmented upload in progress */
} co_sdo_state_t;

/* Anomalies, counted (never a silent drop). */
typedef struct co_sdo_counters {
    uint32_t bad_len;      /* a request not 8 bytes long (not answered) */
    uint32_t aborts;       /* abort frames sent */
    uint32_t timeouts;
    uint32_t interrupted;  /* a request while a segmented transfer was open */
} co_sdo_counters_t;

typedef struct co_sdo {
    co_access_t *access;
    const co_tx_t *tx;
    uint32_t cob_tx;       /* 0x580 + node ID */
    co_sdo_state_t state;
    const co_od_entry_t *entry;
    uint16_t index;
    uint8_t sub;
    uint8_t toggle;
    uint16_t size;         /* bytes announced (download) or to send (upload) */
    uint16_t pos;
    uint32_t last_us;
    uint8_t buf[CO_CFG_SDO_BUF];
    co_sdo_counters_t cnt;
} co_sdo_t;

/* Binds the server to the node's object access and way out; idle, counters
 * zero. */
void co_sdo_init(co_sdo_t *s, co_access_t *access, const co_tx_t *tx, uint8_t node_id);

/* The node's ID changed (LSS, at a reset): the answers go to 0x580 + id. */
void co_sdo_set_node_id(co_sdo_t *s, uint8_t node_id);

/* Communication reset: an open transfer is dropped (not answered). */
void co_sdo_reset(co_sdo_t *s);

/* One request frame (the node's 0x600 + node ID) received at now_us. */
void co_sdo_rx(co_sdo_t *s, const co_frame_t *frame, uint32_t now_us);

/* The transfer's timeout at now_us (abort 0x05040000). */
void co_sdo_timeout(co_sdo_t *s);
static inline void co_sdo_process(co_sdo_t *s, uint32_t now_us)
{
    if (s->state != CO_SDO_IDLE && now_us - s->last_us > CO_CFG_SDO_TIMEOUT_US) {
        co_sdo_timeout(s);
    }
}

#endif /* CO_SDO_H */
