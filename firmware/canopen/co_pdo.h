/*
 * co_pdo.h -- the PDOs of a CiA 301 node: CO_N_PDO TPDOs and CO_N_PDO RPDOs,
 * their parameters resolved from the OD (0x1400-0x1BFF; the writes to them
 * are checked by co_access.c), synchronous and event-driven transmission with
 * inhibit and event times, RPDO deadline monitoring.
 *
 * One co_pdo_t per node, inside its co_node_t (node->pdo). It holds only the
 * PDOs' state, its counters, the node's objects (TPDOs read them), the node's
 * object access (an RPDO's values go through it, all or nothing), the EMCY
 * producer (0x8210 a short RPDO, 0x8250 an RPDO timeout) and the node's way
 * out. It reports RPDO timeouts to the caller (co_pdo_process) and leaves the
 * NMT state to the node: rx, sync and process are called when operational.
 * On a CAN FD bus (fd_bus, set by the node after co_pdo_init) a mapping may
 * hold 64 bytes and every TPDO goes out as an FD frame with BRS, its length
 * the mapped one rounded up to an FD length (zero padding); an RPDO is taken
 * in either format (an FD frame padded to the FD length of its mapping is not
 * long). An RPDO's mapping may hold CiA 301 dummy entries (co_od_dummy(): the
 * bytes of a PDO shared by several nodes that are another node's).
 * Not re-entrant; no heap; O(CO_N_PDO x mapped entries) per call.
 */
#ifndef CO_PDO_H
#define CO_PDO_H

#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "co_access.h"
#include "co_emcy.h"
#include "co_od.h"
#include "co_types.h"

#define CO_N_PDO 4u

/* A PDO's parameters as the OD holds them, resolved when they change (so a
 * tick needs no look-up). */
typedef struct co_pdo_cfg {
    uint32_t cob;          /* 0x14xx/0x18xx sub 1 */
    uint8_t type;          /* sub 2 */
    uint32_t inhibit_us;   /* sub 3 (TPDO, 100 us) in us */
    uint32_t event_us;     /* sub 5 (ms) in us */
    uint8_t sync_start;    /* sub 6 (TPDO): the SYNC counter value it starts at, 0 = none */
    uint8_t n;             /* mapped entries resolved */
    uint8_t len;           /* their bytes */
    const co_od_entry_t *map[CO_OD_PDO_MAX_ENTRIES];
    /* Entry i: offset in the OD's RAM and bytes (1, 2, 4), packed with no
     * look-up. A wide TPDO holds runs here instead: nrun of them, each the
     * entries that lie one after another in RAM in the mapping's order, up
     * to 8 bytes (a run is one copy). */
    uint16_t off[CO_OD_PDO_MAX_ENTRIES];
    uint8_t size[CO_OD_PDO_MAX_ENTRIES];
    uint8_t nrun;
    uint16_t ranged;       /* bit i: entry i's range is narrower than its type's
                              (an RPDO checks its value; else no check can refuse it) */
    uint16_t dummy;        /* bit i: entry i is a dummy (RPDOs: another node's bytes) */
    bool wide;             /* TPDO packed as runs, 8 bytes copied per run (co_pdo.c, tpdo_pack) */
} co_pdo_cfg_t;

typedef struct co_tpdo {
    co_pdo_cfg_t cfg;
    uint8_t sync_count;
    bool started;          /* types 1-240 with a SYNC start value: its SYNC came */
    bool pending;          /* an event waits for the inhibit time / the next SYNC */
    bool sent_once;
    /* The PDO's frame: identifier, length and format from the parameters
     * (compile()), the values last sent, zeros past them. */
    co_frame_t frame;
    uint32_t last_tx_us;
} co_tpdo_t;

typedef struct co_rpdo {
    co_pdo_cfg_t cfg;
    uint8_t sync_len;
    uint8_t sync_data[CO_FRAME_MAX_LEN];
    bool monitoring;       /* event timer armed by a first reception */
    bool timed_out;
    uint32_t last_rx_us;
} co_rpdo_t;

/* Anomalies, counted (never a silent drop). */
typedef struct co_pdo_counters {
    uint32_t rpdo_short;   /* shorter than its mapping: not applied, EMCY 0x8210 */
    uint32_t rpdo_long;    /* longer than its mapping: applied */
    uint32_t rpdo_refused; /* a mapped value refused by the range or the app */
} co_pdo_counters_t;

typedef struct co_pdo {
    const co_od_t *od;
    co_access_t *access;
    co_emcy_t *emcy;
    const co_tx_t *tx;
    co_tpdo_t tpdo[CO_N_PDO];
    co_rpdo_t rpdo[CO_N_PDO];
    co_pdo_counters_t cnt;
    /* Which PDOs a SYNC or a tick looks at (bit n = PDO n), from their
     * parameters when they change: a tick skips the others at no cost. */
    uint8_t tx_sync;       /* TPDOs valid, transmission type 0..240 */
    uint8_t tx_event;      /* TPDOs valid, type 254/255 */
    uint8_t rx_watch;      /* RPDOs valid with an event timer (deadline) */
    uint8_t rx_pending;    /* synchronous RPDOs received, to be applied on the next SYNC */
    bool fd_bus;           /* CAN FD bus: mappings up to 64 bytes, every PDO an FD
                              frame with BRS (docs/protocol.md, "CAN FD") */
} co_pdo_t;

/* Binds the PDOs to the node's objects, access, EMCY producer and way out;
 * counters zero. Call co_pdo_reset before use. */
void co_pdo_init(co_pdo_t *p, const co_od_t *od, co_access_t *access, co_emcy_t *emcy,
                 const co_tx_t *tx);

/* Communication reset: every PDO's state cleared, its parameters from the OD. */
void co_pdo_reset(co_pdo_t *p);

/* Entering operational: event-driven TPDOs go out, RPDO monitoring waits for
 * a first reception. */
void co_pdo_start(co_pdo_t *p);

/* A PDO communication or mapping entry (0x1400-0x1BFF) was written: that PDO
 * starts again from its parameters. */
void co_pdo_written(co_pdo_t *p, const co_od_entry_t *e);

/* The valid RPDO received on identifier id, if any (inline: every frame
 * a node takes in looks). */
static inline bool co_pdo_rpdo_of(const co_pdo_t *p, uint32_t id, unsigned *n)
{
    for (unsigned i = 0; i < CO_N_PDO; i++) {
        uint32_t cob = p->rpdo[i].cfg.cob;
        if ((cob & 0x80000000u) == 0u && (cob & 0x7FFu) == id) {   /* bit 31: not valid */
            *n = i;
            return true;
        }
    }
    return false;
}

/* RPDO n's frame f, at now_us, taken (its length checked, EMCY 0x8210 and an
 * RPDO timeout cleared: co_pdo_rx_frame): its event timer restarts; a
 * synchronous one (types 0-240) is kept for the next SYNC -- a fixed 8-byte
 * copy for a mapping of up to 8 bytes, no library call -- and true returned;
 * false: an event-driven one, for the caller to apply now. need is the
 * mapping's length, r->cfg.len (co_pdo_rx passes the frame's, which it found
 * equal to it and at most 8: the compiler then drops the test). The one store
 * of both co_pdo_rx's fast path and co_pdo_rx_frame. */
static inline bool co_pdo_rx_store(co_pdo_t *p, unsigned n, const co_frame_t *f, size_t need,
                                   uint32_t now_us)
{
    co_rpdo_t *r = &p->rpdo[n];
    r->last_rx_us = now_us;
    r->monitoring = true;
    if (r->cfg.type > 240u) {
        return false;
    }
    if (need <= 8u) {
        memcpy(r->sync_data, f->data, 8u);
    } else {
        memcpy(r->sync_data, f->data, need);
    }
    r->sync_len = f->len;
    p->rx_pending |= (uint8_t)(1u << n);
    return true;
}

/* RPDO n received at now_us (applied now, or at the next SYNC when
 * synchronous). Inline: a cycle's RPDO -- synchronous, of its mapping's
 * length on a classic bus, with nothing to clear -- is stored here
 * (co_pdo_rx_store), as co_pdo_rx_frame would; co_pdo_rx_frame takes every
 * other.
 * "Nothing to clear": no EMCY active (so no 0x8210 to clear) and the RPDO
 * not timed out. The second is not implied by the first: an RPDO timeout
 * raised while CO_CFG_EMCY_ACTIVE errors were active found no room in the
 * active list (CO_ERR_FULL), and the application may clear 0x8250 itself
 * (co_node.h); either way no EMCY may be active while timed_out holds.
 * Taken here, such an RPDO would stay timed out with its deadline disarmed
 * for good (co_pdo_process skips it: a second loss would stop nothing);
 * co_pdo_rx_frame ends the timeout (test_co_pdo: timeout_with_the_emcy_list_full). */
void co_pdo_rx_frame(co_pdo_t *p, unsigned n, const co_frame_t *frame, uint32_t now_us);
static inline void co_pdo_rx(co_pdo_t *p, unsigned n, const co_frame_t *frame, uint32_t now_us)
{
    const co_rpdo_t *r = &p->rpdo[n];
    if (frame->len == r->cfg.len && frame->len <= 8u && r->cfg.type <= 240u && !r->timed_out &&
        !co_emcy_any(p->emcy)) {
        (void)co_pdo_rx_store(p, n, frame, frame->len, now_us);
        return;
    }
    co_pdo_rx_frame(p, n, frame, now_us);
}

/* A SYNC at now_us, its counter (1-240; 0: a SYNC without one, or the node's
 * 0x1019 is 0): synchronous TPDOs sent, received synchronous RPDOs applied.
 * A TPDO of type n with a SYNC start value s (CiA 301) is sent first at the
 * SYNC whose counter is s, then at every n-th; with no counter, or s 0, at
 * every n-th SYNC from the start. */
void co_pdo_sync(co_pdo_t *p, uint8_t counter, uint32_t now_us);

/* Event-driven TPDOs and RPDO deadlines at now_us; returns the RPDOs that
 * timed out now (bit n = RPDO n; EMCY 0x8250 raised). */
unsigned co_pdo_process(co_pdo_t *p, uint32_t now_us);

#endif /* CO_PDO_H */
