/*
 * co_app.h -- how the application (the CiA 402 drive, co_402.h) hooks into a
 * CiA 301 node: it vets writes to its own objects, hears about every write
 * from the bus (co_access.h calls these two), and about the node's events
 * (co_node.c tells them).
 */
#ifndef CO_APP_H
#define CO_APP_H

#include <stdint.h>

#include "co_od.h"

/* Events told to the application. */
typedef enum co_event {
    CO_EV_NMT_STATE,       /* arg: new co_nmt_state_t */
    CO_EV_RESET_NODE,      /* before the objects go back to factory values */
    CO_EV_RESET_COMM,
    CO_EV_HB_LOSS,         /* arg: node ID whose heartbeat stayed away */
    CO_EV_HB_RESUMED,      /* arg: node ID */
    CO_EV_RPDO_TIMEOUT,    /* arg: RPDO number 0..3 */
    CO_EV_SYNC,            /* a SYNC was processed (after PDOs) */
    CO_EV_BUS_OFF          /* the CAN controller went bus-off: communication lost
                              (told before 0x1029 sub 1 changes the NMT state) */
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
    /* LSS store configuration (co_lss.h): keeps the pending node ID and bit
     * timing index across power cycles; 0 or negative on a storage failure.
     * NULL: the node answers "store not supported". */
    int (*lss_store)(void *ctx, uint8_t node_id, uint8_t bit_timing);
} co_app_t;

#endif /* CO_APP_H */
