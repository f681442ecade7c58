/* co_access.c -- object access as the bus would (see co_access.h): the
 * generic checks, the communication objects' checks (PDO parameters per
 * CiA 301 included), the application's hooks. */
#include "co_access.h"

#define PDO_INVALID 0x80000000u
#define RPDO_COMM 0x1400u
#define RPDO_MAP  0x1600u
#define TPDO_COMM 0x1800u
#define TPDO_MAP  0x1A00u
#define N_PDO     4u

void co_access_init(co_access_t *a, co_od_t *od, const co_hb_t *hb, const co_app_t *app,
                    struct co_node *owner, void (*comm_written)(void *ctx, const co_od_entry_t *e),
                    void *comm_ctx)
{
    *a = (co_access_t){.od = od, .hb = hb, .app = app, .owner = owner,
                       .comm_written = comm_written, .comm_ctx = comm_ctx};
}

bool co_cob_restricted(uint32_t id)
{
    return CO_COB_RESTRICTED(id);  /* jaco2_od.py RESTRICTED_CAN_IDS */
}

/* ---- PDO parameters --------------------------------------------------------------- */
/* Checks one mapping entry value for a TPDO (tx) or RPDO. */
static uint32_t check_map(uint32_t m, bool tx)
{
    uint16_t index = (uint16_t)(m >> 16);
    uint8_t sub = (uint8_t)(m >> 8);
    uint8_t bits = (uint8_t)m;
    if (index < 0x1000u) {
        /* the data types: a dummy entry (CiA 301), in an RPDO only, INTEGER8 ..
         * UNSIGNED32 (not BOOLEAN, a bit) */
        const co_od_entry_t *d = tx ? NULL : co_od_dummy(index, sub);
        if (d == NULL) {
            return CO_SDO_AB_NO_MAP;
        }
        return bits == (uint32_t)d->size * 8u ? 0u : CO_SDO_AB_PARAM_INCOMPAT;
    }
    const co_od_entry_t *e = co_od_find(index, sub, NULL);
    if (e == NULL) {
        return CO_SDO_AB_NO_OBJECT;
    }
    if ((e->attr & (tx ? CO_OD_ATTR_TPDO : CO_OD_ATTR_RPDO)) == 0u) {
        return CO_SDO_AB_NO_MAP;
    }
    if (bits == 0u || bits != (uint32_t)e->size * 8u) {
        return CO_SDO_AB_PARAM_INCOMPAT;
    }
    return 0;
}

/* A TPDO's SYNC start value the SYNC counter never reaches (the counter on,
 * 0x1019 2..240, and the start value past it) would keep the TPDO off the bus. */
static bool start_past_counter(bool tx, uint32_t start, uint8_t sync_overflow)
{
    return tx && sync_overflow >= 2u && start > sync_overflow;
}

/* A communication parameter (0x14xx, 0x18xx) of a PDO whose COB-ID is cob and
 * (a TPDO) whose SYNC start value is start. */
static uint32_t check_pdo_comm(uint8_t sub, uint32_t v, uint32_t cob, bool tx, uint32_t start,
                               uint8_t sync_overflow)
{
    bool valid = (cob & PDO_INVALID) == 0u;
    switch (sub) {
    case 1:
        if ((v & 0x3FFFF800u) != 0u) {
            return CO_SDO_AB_VALUE_RANGE;       /* 29-bit IDs are not supported */
        }
        if ((v & PDO_INVALID) == 0u) {
            if (valid && (v & 0x7FFu) != (cob & 0x7FFu)) {
                return CO_SDO_AB_VALUE_RANGE;   /* set bit 31 before changing the ID */
            }
            if (co_cob_restricted(v & 0x7FFu)) {
                return CO_SDO_AB_VALUE_RANGE;
            }
            if (start_past_counter(tx, start, sync_overflow)) {
                return CO_SDO_AB_PARAM_INCOMPAT;  /* valid with a start value never reached */
            }
        }
        return 0;
    case 2:
        return (v > 240u && v < 254u) ? CO_SDO_AB_VALUE_RANGE : 0u;  /* RTR types too */
    case 3:
        return valid ? CO_SDO_AB_VALUE_RANGE : 0u;  /* inhibit time: PDO not valid only */
    case 6:
        /* a TPDO's SYNC start value: with the counter on (0x1019 2..240) one the
         * counter reaches; with it off any (unused until 0x1019 is set) */
        return start_past_counter(tx, v, sync_overflow) ? CO_SDO_AB_PARAM_INCOMPAT : 0u;
    default:
        return 0;
    }
}

/* A mapping entry (0x16xx, 0x1Axx) at index map of a PDO whose COB-ID is cob. */
static uint32_t check_pdo_map(const co_od_t *od, uint16_t map, uint8_t sub, uint32_t v,
                              uint32_t cob, bool tx, uint32_t max_bits)
{
    if ((cob & PDO_INVALID) == 0u) {
        return CO_SDO_AB_UNSUPPORTED;               /* set bit 31 of the COB-ID first */
    }
    if (sub == 0u) {
        uint32_t bits = 0;
        for (uint32_t i = 1; i <= v; i++) {
            uint32_t m = co_od_get_at(od, map, (uint8_t)i);
            uint32_t ab = check_map(m, tx);
            if (ab != 0u) {
                return ab;
            }
            bits += m & 0xFFu;
            if (bits > max_bits) {
                return CO_SDO_AB_MAP_LEN;
            }
        }
        return 0;
    }
    if (co_od_get_at(od, map, 0) != 0u) {
        return CO_SDO_AB_UNSUPPORTED;               /* write 0 to sub-index 0 first */
    }
    return v == 0u ? 0u : check_map(v, tx);
}

/* A PDO holds 8 bytes on a classic bus, 64 on a CAN FD bus. */
static uint32_t check_pdo(const co_od_t *od, const co_od_entry_t *e, uint32_t v, bool fd_bus)
{
    uint16_t idx = e->index;
    bool comm = (idx >= RPDO_COMM && idx < RPDO_COMM + N_PDO) ||
                (idx >= TPDO_COMM && idx < TPDO_COMM + N_PDO);
    bool mapping = (idx >= RPDO_MAP && idx < RPDO_MAP + N_PDO) ||
                   (idx >= TPDO_MAP && idx < TPDO_MAP + N_PDO);
    bool tx = idx >= TPDO_COMM;
    unsigned n = idx & 0x3u;
    uint32_t cob = co_od_get_at(od, (uint16_t)((tx ? TPDO_COMM : RPDO_COMM) + n), 1);
    if (comm) {
        uint32_t start = tx ? co_od_get_at(od, (uint16_t)(TPDO_COMM + n), 6) : 0u;
        return check_pdo_comm(e->sub, v, cob, tx, start, od->ram.sync_overflow);
    }
    if (!mapping) {
        return 0;
    }
    return check_pdo_map(od, (uint16_t)((tx ? TPDO_MAP : RPDO_MAP) + n), e->sub, v, cob, tx,
                         fd_bus ? 512u : 64u);
}

/* ---- the other communication objects ------------------------------------------------ */
/* 0x1014: the ID changes only while not valid; a valid one is not restricted. */
static uint32_t check_emcy_cob(uint32_t cur, uint32_t v)
{
    if ((v & 0x7FFFF800u) != 0u) {
        return CO_SDO_AB_VALUE_RANGE;
    }
    if ((v & 0x80000000u) == 0u) {
        if ((cur & 0x80000000u) == 0u && (cur & 0x7FFu) != (v & 0x7FFu)) {
            return CO_SDO_AB_VALUE_RANGE;  /* change the ID while not valid only */
        }
        if (co_cob_restricted(v & 0x7FFu)) {
            return CO_SDO_AB_VALUE_RANGE;
        }
    }
    return 0;
}

static uint32_t check_comm(const co_access_t *a, const co_od_entry_t *e, uint32_t v)
{
    switch (e->index) {
    case 0x1003:
        return v == 0u ? 0u : CO_SDO_AB_VALUE_RANGE;
    case 0x1005:  /* a consumer only, 11-bit IDs; not an ID CiA 301 restricts */
        return ((v & 0x7FFFF800u) != 0u || co_cob_restricted(v & 0x7FFu)) ? CO_SDO_AB_VALUE_RANGE
                                                                          : 0u;
    case 0x1014:
        return check_emcy_cob(a->od->ram.cob_id_emcy, v);
    case 0x1019:  /* 0 (no counter) or 2..240 (the range check: 240) */
        if (v == 1u) {
            return CO_SDO_AB_VALUE_RANGE;
        }
        /* a counter every valid TPDO's SYNC start value lies within (an invalid
         * one's is checked when it is made valid) */
        for (uint16_t n = 0; v != 0u && n < N_PDO; n++) {
            uint16_t comm = (uint16_t)(TPDO_COMM + n);
            if ((co_od_get_at(a->od, comm, 1) & PDO_INVALID) == 0u &&
                start_past_counter(true, co_od_get_at(a->od, comm, 6), (uint8_t)v)) {
                return CO_SDO_AB_PARAM_INCOMPAT;
            }
        }
        return 0;
    case 0x1016:
        return co_hb_check_write(a->hb, e->sub, v);
    default:
        break;
    }
    if (e->index >= RPDO_COMM && e->index <= 0x1BFFu) {
        return check_pdo(a->od, e, v, a->fd_bus);
    }
    return 0;
}

/* ---- access ------------------------------------------------------------------------- */
static bool is_comm(const co_od_entry_t *e) { return e->index >= 0x1000u && e->index <= 0x1FFFu; }
/* 0x1010 store, 0x1011 restore: communication objects whose writes the
 * application checks and carries out (it owns the storage). */
static bool is_app_comm(const co_od_entry_t *e) { return e->index == 0x1010u || e->index == 0x1011u; }

uint32_t co_access_read(const co_access_t *a, const co_od_entry_t *e, uint8_t *buf, size_t cap,
                        size_t *len)
{
    *len = 0;
    if ((e->attr & CO_OD_ATTR_R) == 0u) {
        return CO_SDO_AB_WRITE_ONLY;
    }
    size_t n = co_od_read(a->od, e, buf, cap);
    if (n == 0u) {
        return CO_SDO_AB_GENERAL;
    }
    *len = n;
    return 0;
}

uint32_t co_access_write(co_access_t *a, const co_od_entry_t *e, const uint8_t *data, size_t len)
{
    if ((e->attr & CO_OD_ATTR_W) == 0u || e->offset == CO_OD_NO_RAM) {
        return CO_SDO_AB_READ_ONLY;
    }
    if (len > e->size) {
        return CO_SDO_AB_LEN_HIGH;
    }
    if (len < e->size) {
        return CO_SDO_AB_LEN_LOW;
    }
    uint32_t v = co_od_decode(data, len);
    uint32_t ab = co_od_check_range(a->od, e, v);
    if (ab == 0u) {
        if (is_comm(e) && !is_app_comm(e)) {
            ab = check_comm(a, e, v);
        } else if (a->app->check_write != NULL) {
            ab = a->app->check_write(a->app->ctx, a->owner, e, v);
        }
    }
    if (ab != 0u) {
        return ab;
    }
    co_od_set(a->od, e, v);
    if (is_comm(e) && a->comm_written != NULL) {
        a->comm_written(a->comm_ctx, e);
    }
    if (a->app->written != NULL) {
        a->app->written(a->app->ctx, a->owner, e);
    }
    return 0;
}
