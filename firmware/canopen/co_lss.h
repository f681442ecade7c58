/*
 * co_lss.h -- the LSS slave of a JACO2 node (CiA 305, Layer Setting
 * Services): requests on 0x7E5, answers on 0x7E4, in every NMT state.
 *
 *   switch state global (0x04)             waiting <-> configuration, no answer
 *   switch state selective (0x40..0x43)    by the LSS address (0x1018:1..4),
 *                                          answer 0x44 when all four match
 *   configure node-ID (0x11)               a pending ID, active at the next NMT
 *                                          reset communication or reset node;
 *                                          error 1 for an ID of another kind
 *   configure bit timing (0x13)            table 0 (CiA 305) indexes of the
 *                                          rates the node accepts, else error 1
 *   activate bit timing (0x15)             recorded, nothing to switch (the
 *                                          bus's rate is set by the bus), no answer
 *   store configuration (0x17)             through the store hook; error 1
 *                                          without one, 2 when it fails
 *   inquire identity, node-ID (0x5A..0x5E) the LSS address, the active node ID
 *   identify remote slave (0x46..0x4B)     answer 0x4F when the address is in
 *                                          the ranges
 *   identify non-configured (0x4C)         never answered: a JACO2 node always
 *                                          has a node ID
 *   fast scan (0x51)                       every node in LSS waiting takes part
 *                                          (answer 0x4F); the one found goes
 *                                          into configuration
 *
 * The LSS address is taken from 0x1018 once, at co_lss_init: it is the
 * board's identity and does not change with the node ID. The node IDs a node
 * may take are those of its kind (CO_OD_KIND_NODE_MASKS).
 *
 * A frame that is not 8 bytes long, an unknown command specifier, or fast
 * scan arguments out of range are counted (co_lss_t.cnt) and never answered;
 * a request the present LSS state does not serve (configure while waiting,
 * selective switching while in configuration) is counted as not for this
 * node and not answered, as CiA 305 wants.
 *
 * One co_lss_t per node, inside its co_node_t (node->lss). It holds only the
 * node's objects (read: kind, node ID), the way out, the store hook and its
 * own state. Not re-entrant; no heap; O(1) per frame.
 */
#ifndef CO_LSS_H
#define CO_LSS_H

#include <stdbool.h>
#include <stdint.h>

#include "co_od.h"
#include "co_types.h"

#define CO_LSS_COB_RX 0x7E5u     /* master -> slave */
#define CO_LSS_COB_TX 0x7E4u     /* slave -> master */

/* Command specifiers. */
#define CO_LSS_SWITCH_GLOBAL     0x04u
#define CO_LSS_CONF_NODE_ID      0x11u
#define CO_LSS_CONF_BIT_TIMING   0x13u
#define CO_LSS_ACTIVATE_BIT_TIMING 0x15u
#define CO_LSS_STORE             0x17u
#define CO_LSS_SEL_VENDOR        0x40u   /* ... 0x43 serial number */
#define CO_LSS_SEL_SERIAL        0x43u
#define CO_LSS_SEL_ANSWER        0x44u
#define CO_LSS_IDENT_VENDOR      0x46u   /* ... 0x4B serial number high */
#define CO_LSS_IDENT_SERIAL_HIGH 0x4Bu
#define CO_LSS_IDENT_NON_CONF    0x4Cu
#define CO_LSS_IDENT_ANSWER      0x4Fu
#define CO_LSS_FAST_SCAN         0x51u
#define CO_LSS_INQ_VENDOR        0x5Au   /* ... 0x5D serial number */
#define CO_LSS_INQ_SERIAL        0x5Du
#define CO_LSS_INQ_NODE_ID       0x5Eu

/* Error codes of the configure and store answers (byte 1). */
#define CO_LSS_OK                0u
#define CO_LSS_ERR_RANGE         1u      /* node-ID out of range, bit timing or store not supported */
#define CO_LSS_ERR_MEDIA         2u      /* store: storage media access error */

/* Stores the pending node ID and bit timing index; returns 0 or negative
 * when the storage failed. */
typedef int (*co_lss_store_fn)(void *ctx, uint8_t node_id, uint8_t bit_timing);

typedef struct co_lss_counters {
    uint32_t bad_len;       /* not 8 bytes long */
    uint32_t unknown_cs;    /* unknown command specifier */
    uint32_t bad_arg;       /* fast scan: bit checked, LSS sub or next out of range */
    uint32_t not_for_us;    /* a request the present LSS state does not serve */
} co_lss_counters_t;

typedef struct co_lss {
    const co_od_t *od;
    const co_tx_t *tx;
    co_lss_store_fn store;  /* NULL: store configuration not supported */
    void *store_ctx;
    uint32_t addr[4];       /* LSS address: vendor, product, revision, serial */
    bool configuration;     /* LSS state: configuration (else waiting) */
    uint8_t pending_id;     /* configure node-ID: active at the next reset */
    uint8_t pending_bt;     /* configure bit timing: table index */
    uint8_t active_bt;      /* activate bit timing: the index last activated */
    uint8_t selective;      /* switch state selective: parts matched in order */
    uint8_t identify;       /* identify remote slave: parts matched in order */
    uint8_t fs_pos;         /* fast scan: the LSS sub expected next */
    co_lss_counters_t cnt;
} co_lss_t;

/* Binds the slave to the node's objects (od: kind, node ID and 0x1018 as
 * they are now, the LSS address) and way out; LSS waiting, the pending ID
 * the node's own, bit timing index 0 (1 Mbit/s). store may be NULL. */
void co_lss_init(co_lss_t *l, const co_od_t *od, const co_tx_t *tx, co_lss_store_fn store,
                 void *store_ctx);

/* One frame on CO_LSS_COB_RX. */
void co_lss_rx(co_lss_t *l, const co_frame_t *frame);

/* Whether node ID id is one the node's kind may take. */
bool co_lss_id_ok(const co_lss_t *l, uint8_t id);

/* The node ID for the next reset (the pending one). */
static inline uint8_t co_lss_pending_id(const co_lss_t *l) { return l->pending_id; }

#endif /* CO_LSS_H */
