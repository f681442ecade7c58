/*
 * co_access.h -- access to a node's object dictionary "as the bus would": the
 * one way in of every write from the bus, SDO download and RPDO alike.
 *
 * A write passes the generic checks (access, length, the entry's range), then
 * the owner's check: for the communication objects 0x1000-0x1FFF this file's
 * (0x1003, 0x1005, 0x1014, the PDO parameters 0x1400-0x1BFF, 0x1016 through
 * the heartbeat's), for the rest the application's check_write hook. Once
 * stored, a communication object is told to the node (comm_written: the
 * service that uses it reconfigures itself) and every object to the
 * application's written hook.
 *
 * One co_access_t per node, inside its co_node_t (node->access). It holds the
 * node's objects, its heartbeat consumers (read only), the application's
 * hooks and the node's reaction to communication writes; it calls no other
 * service. Not re-entrant; no heap.
 */
#ifndef CO_ACCESS_H
#define CO_ACCESS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "co_app.h"
#include "co_hb.h"
#include "co_od.h"

typedef struct co_access {
    co_od_t *od;
    const co_hb_t *hb;             /* 0x1016: one node watched twice */
    const co_app_t *app;           /* check_write, written */
    struct co_node *owner;         /* handed to the application's hooks */
    /* A communication object was stored (the node's wiring reconfigures
     * the service using it); may be NULL. */
    void (*comm_written)(void *ctx, const co_od_entry_t *e);
    void *comm_ctx;
    bool fd_bus;                   /* CAN FD bus: PDO mappings up to 64 bytes (else 8) */
} co_access_t;

/* Binds to the node's objects, heartbeat, application and wiring (app and
 * owner outlive the object). */
void co_access_init(co_access_t *a, co_od_t *od, const co_hb_t *hb, const co_app_t *app,
                    struct co_node *owner, void (*comm_written)(void *ctx, const co_od_entry_t *e),
                    void *comm_ctx);

/* Reads an entry into buf (cap bytes); 0 or the SDO abort code; *len: bytes
 * read. */
uint32_t co_access_read(const co_access_t *a, const co_od_entry_t *e, uint8_t *buf, size_t cap,
                        size_t *len);

/* Writes len bytes to an entry with every check and reaction (SDO); 0 or the
 * SDO abort code (nothing stored then). */
uint32_t co_access_write(co_access_t *a, const co_od_entry_t *e, const uint8_t *data, size_t len);

/* An RPDO's two passes (all or nothing): co_access_check_mapped vets one
 * mapped value (range unless ranged is false: the entry's range is its
 * type's whole range, co_od_full_range(); the application's check for 0x2000
 * and up; 0 or the abort code), co_access_store_mapped stores a vetted one
 * and tells the application. */
static inline uint32_t co_access_check_mapped(co_access_t *a, const co_od_entry_t *e, uint32_t v,
                                              bool ranged)
{
    uint32_t ab = ranged ? co_od_check_range(a->od, e, v) : 0u;
    if (ab == 0u && a->app->check_write != NULL && e->index >= 0x2000u) {
        ab = a->app->check_write(a->app->ctx, a->owner, e, v);
    }
    return ab;
}

static inline void co_access_store_mapped(co_access_t *a, const co_od_entry_t *e, uint32_t v)
{
    co_od_set(a->od, e, v);
    if (a->app->written != NULL) {
        a->app->written(a->app->ctx, a->owner, e);
    }
}

/* Restricted CAN-IDs (CiA 301 7.3.5; jaco2_od.py RESTRICTED_CAN_IDS): no
 * COB-ID the node accepts (0x1005, 0x1014, PDO sub 1) may use one. */
bool co_cob_restricted(uint32_t id);

#endif /* CO_ACCESS_H */
