/* co_od.c -- object dictionary lookup and typed access (see co_od.h). */
#include "co_od.h"

#include <string.h>

#include "co_od_table.h"

size_t co_od_count(void) { return CO_OD_N_ENTRIES; }

const co_od_entry_t *co_od_at(size_t i)
{
    return i < CO_OD_N_ENTRIES ? &co_od_table[i] : NULL;
}

const co_od_entry_t *co_od_find(uint16_t index, uint8_t sub, uint32_t *abort)
{
    size_t lo = 0, hi = CO_OD_N_ENTRIES;
    uint32_t key = ((uint32_t)index << 8) | sub;
    bool index_seen = false;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        const co_od_entry_t *e = &co_od_table[mid];
        uint32_t k = ((uint32_t)e->index << 8) | e->sub;
        if (e->index == index) {
            index_seen = true;
        }
        if (k == key) {
            return e;
        }
        if (k < key) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    if (!index_seen) {
        /* The search may have skipped the index's other entries: look at the
         * neighbours of the insertion point. */
        if (lo < CO_OD_N_ENTRIES && co_od_table[lo].index == index) {
            index_seen = true;
        }
        if (lo > 0 && co_od_table[lo - 1].index == index) {
            index_seen = true;
        }
    }
    if (abort != NULL) {
        *abort = index_seen ? CO_SDO_AB_NO_SUB : CO_SDO_AB_NO_OBJECT;
    }
    return NULL;
}

int64_t co_od_low(const co_od_entry_t *e) { return co_od_ranges[e->range].low; }

int64_t co_od_high(const co_od_entry_t *e, uint8_t kind)
{
    return co_od_ranges[e->range].high[kind < CO_OD_KINDS ? kind : 0];
}

uint32_t co_od_factory(const co_od_entry_t *e, uint8_t kind, uint8_t node_id)
{
    if (e->offset == CO_OD_NO_RAM) {
        return 0;
    }
    uint32_t v = co_od_values[e->value][kind < CO_OD_KINDS ? kind : 0];
    for (size_t i = 0; i < CO_OD_N_NODE_DEFAULTS; i++) {
        const co_od_node_default_t *d = &co_od_node_defaults[i];
        if (d->node_id == node_id && d->index == e->index && d->sub == e->sub) {
            v = d->value;
        }
    }
    if ((e->attr & CO_OD_ATTR_NODEID) != 0u) {
        v += node_id;
    }
    return v;
}

void co_od_reset(co_od_t *od, uint8_t kind, uint8_t node_id, uint16_t first, uint16_t last)
{
    od->kind = kind < CO_OD_KINDS ? kind : 0u;
    od->node_id = node_id;
    for (size_t i = 0; i < CO_OD_N_ENTRIES; i++) {
        const co_od_entry_t *e = &co_od_table[i];
        if (e->index >= first && e->index <= last && e->offset != CO_OD_NO_RAM) {
            co_od_set(od, e, co_od_factory(e, od->kind, node_id));
        }
    }
}

int64_t co_od_get_int(const co_od_t *od, const co_od_entry_t *e)
{
    return co_od_to_int(e, co_od_get(od, e));
}

const co_od_entry_t *co_od_dummy(uint16_t index, uint8_t sub)
{
    static const co_od_entry_t dummies[] = {
        {CO_OD_INTEGER8, 0, CO_OD_INTEGER8, CO_OD_ATTR_RPDO, 1, CO_OD_NO_RAM, 0, 0},
        {CO_OD_INTEGER16, 0, CO_OD_INTEGER16, CO_OD_ATTR_RPDO, 2, CO_OD_NO_RAM, 0, 0},
        {CO_OD_INTEGER32, 0, CO_OD_INTEGER32, CO_OD_ATTR_RPDO, 4, CO_OD_NO_RAM, 0, 0},
        {CO_OD_UNSIGNED8, 0, CO_OD_UNSIGNED8, CO_OD_ATTR_RPDO, 1, CO_OD_NO_RAM, 0, 0},
        {CO_OD_UNSIGNED16, 0, CO_OD_UNSIGNED16, CO_OD_ATTR_RPDO, 2, CO_OD_NO_RAM, 0, 0},
        {CO_OD_UNSIGNED32, 0, CO_OD_UNSIGNED32, CO_OD_ATTR_RPDO, 4, CO_OD_NO_RAM, 0, 0},
    };
    if (sub != 0u || index >= 16u || ((CO_OD_DUMMY_MASK >> index) & 1u) == 0u) {
        return NULL;
    }
    for (size_t i = 0; i < sizeof dummies / sizeof dummies[0]; i++) {
        if (dummies[i].index == index) {
            return &dummies[i];
        }
    }
    return NULL;
}

uint32_t co_od_get_at(const co_od_t *od, uint16_t index, uint8_t sub)
{
    const co_od_entry_t *e = co_od_find(index, sub, NULL);
    return e != NULL ? co_od_get(od, e) : 0u;
}

bool co_od_set_at(co_od_t *od, uint16_t index, uint8_t sub, uint32_t value)
{
    const co_od_entry_t *e = co_od_find(index, sub, NULL);
    if (e == NULL || e->offset == CO_OD_NO_RAM) {
        return false;
    }
    co_od_set(od, e, value);
    return true;
}

uint32_t co_od_check_range(const co_od_t *od, const co_od_entry_t *e, uint32_t value)
{
    int64_t v = co_od_to_int(e, value);
    if (e->size < 4 && e->type != CO_OD_INTEGER8 && e->type != CO_OD_INTEGER16 &&
        (value >> (8u * e->size)) != 0u) {
        return CO_SDO_AB_VALUE_HIGH;
    }
    if (v < co_od_low(e)) {
        return CO_SDO_AB_VALUE_LOW;
    }
    if (v > co_od_high(e, od->kind)) {
        return CO_SDO_AB_VALUE_HIGH;
    }
    return 0;
}

bool co_od_full_range(const co_od_entry_t *e, uint8_t kind)
{
    int64_t lo;
    int64_t hi;
    switch (e->type) {
    case CO_OD_INTEGER8: lo = INT8_MIN; hi = INT8_MAX; break;
    case CO_OD_INTEGER16: lo = INT16_MIN; hi = INT16_MAX; break;
    case CO_OD_INTEGER32: lo = INT32_MIN; hi = INT32_MAX; break;
    case CO_OD_UNSIGNED8:
    case CO_OD_BOOLEAN: lo = 0; hi = UINT8_MAX; break;
    case CO_OD_UNSIGNED16: lo = 0; hi = UINT16_MAX; break;
    case CO_OD_UNSIGNED32: lo = 0; hi = UINT32_MAX; break;
    default: return false;
    }
    /* the size check of co_od_check_range: a value of size bytes passes */
    return (e->size == 4u || (e->size == 1u && hi <= UINT8_MAX) ||
            (e->size == 2u && hi <= UINT16_MAX)) &&
           co_od_low(e) <= lo && co_od_high(e, kind) >= hi;
}

size_t co_od_read(const co_od_t *od, const co_od_entry_t *e, uint8_t *buf, size_t cap)
{
    if (e->offset == CO_OD_NO_RAM) {
        const char *s = co_od_strings[e->value][od->kind < CO_OD_KINDS ? od->kind : 0];
        if (s == NULL) {
            return 0;
        }
        size_t n = strlen(s);
        if (n > cap) {
            return 0;
        }
        for (size_t i = 0; i < n; i++) {
            buf[i] = (uint8_t)s[i];   /* a VISIBLE_STRING travels without its terminator */
        }
        return n;
    }
    if (e->size > cap) {
        return 0;
    }
    uint32_t v = co_od_get(od, e);
    for (size_t i = 0; i < e->size; i++) {
        buf[i] = (uint8_t)(v >> (8u * i));
    }
    return e->size;
}

uint32_t co_od_decode(const uint8_t *buf, size_t len)
{
    uint32_t v = 0;
    for (size_t i = 0; i < len && i < 4; i++) {
        v |= (uint32_t)buf[i] << (8u * i);
    }
    return v;
}
