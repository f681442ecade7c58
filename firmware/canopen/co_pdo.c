/* co_pdo.c -- 4 TPDOs and 4 RPDOs: mapping (checked per CiA 301 when written
 * over SDO; an RPDO may map dummy entries, co_od_dummy()), synchronous and
 * event-driven transmission, RPDO deadline monitoring (see co_pdo.h). */
#include "co_pdo.h"

#include <string.h>

#define PDO_INVALID 0x80000000u
#define TPDO_COMM 0x1800u
#define TPDO_MAP  0x1A00u
#define RPDO_COMM 0x1400u
#define RPDO_MAP  0x1600u
_Static_assert(CO_N_PDO <= 8u, "co_pdo_t's masks hold a bit per PDO");
_Static_assert(CO_OD_PDO_MAX_ENTRIES <= 16u, "co_pdo_cfg_t.ranged holds a bit per entry");

/* On a little-endian machine a mapped value's bytes in the OD's RAM are its
 * bytes in a PDO: tpdo_pack copies them as they lie (co_pdo_cfg_t.wide). */
#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__) && \
    __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define RAM_IS_PDO_ORDER 1
#else
#define RAM_IS_PDO_ORDER 0
#endif

static uint32_t get(const co_pdo_t *p, uint32_t index, uint8_t sub)
{
    return co_od_get_at(p->od, (uint16_t)index, sub);
}

static bool any_rpdo_timed_out(const co_pdo_t *p)
{
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        if (p->rpdo[n].timed_out) {
            return true;
        }
    }
    return false;
}

/* A numeric entry in RAM (what tpdo_pack and rpdo_apply handle). */
static bool packable(const co_od_entry_t *e)
{
    return e->offset != CO_OD_NO_RAM && (e->size == 1u || e->size == 2u || e->size == 4u);
}

/* The most bytes a PDO holds on this bus. */
static size_t max_len(const co_pdo_t *p) { return p->fd_bus ? CO_FRAME_MAX_LEN : 8u; }

/* The shortest CAN FD length that holds len bytes (ISO 11898-1 DLC 9..15:
 * 12, 16, 20, 24, 32, 48, 64). */
static size_t fd_len(size_t len)
{
    if (len <= 8u) {
        return len;
    }
    if (len <= 24u) {
        return (len + 3u) & ~(size_t)3u;
    }
    return len <= 32u ? 32u : len <= 48u ? 48u : 64u;
}

/* Resolves the parameters of one PDO from the OD: the entries, where each
 * lies in the OD's RAM and its size (tpdo_pack reads them, no look-up). */
static void compile(co_pdo_t *p, bool tx, unsigned n)
{
    co_pdo_cfg_t *c = tx ? &p->tpdo[n].cfg : &p->rpdo[n].cfg;
    uint32_t comm = (tx ? TPDO_COMM : RPDO_COMM) + n;
    uint32_t map = (tx ? TPDO_MAP : RPDO_MAP) + n;
    memset(c, 0, sizeof *c);
    c->cob = get(p, comm, 1);
    c->type = (uint8_t)get(p, comm, 2);
    c->inhibit_us = tx ? (uint32_t)(uint16_t)get(p, comm, 3) * 100u : 0u;
    c->event_us = (uint32_t)(uint16_t)get(p, comm, 5) * 1000u;
    c->sync_start = tx ? (uint8_t)get(p, comm, 6) : 0u;
    uint32_t count = get(p, map, 0);
    size_t len = 0;
    for (uint8_t i = 1; i <= count && i <= CO_OD_PDO_MAX_ENTRIES; i++) {
        uint32_t m = get(p, map, i);
        const co_od_entry_t *e = co_od_find((uint16_t)(m >> 16), (uint8_t)(m >> 8), NULL);
        const co_od_entry_t *d = tx ? NULL : co_od_dummy((uint16_t)(m >> 16), (uint8_t)(m >> 8));
        if (d == NULL && (e == NULL || !packable(e))) {
            break;   /* cannot happen after the write checks; an unusable rest is dropped */
        }
        if (d != NULL) {
            e = d;   /* a dummy: its bytes are skipped (RPDOs only, never packed) */
        }
        if (len + e->size > max_len(p)) {
            break;   /* cannot happen after the write checks; an unusable rest is dropped */
        }
        c->map[c->n] = e;
        c->off[c->n] = e->offset;
        c->size[c->n] = e->size;
        if (d == NULL && !co_od_full_range(e, p->od->kind)) {
            c->ranged = (uint16_t)(c->ranged | (1u << c->n));
        }
        if (d != NULL) {
            c->dummy = (uint16_t)(c->dummy | (1u << c->n));
        }
        c->n++;
        len += e->size;
    }
    c->len = (uint8_t)len;
    /* A TPDO's runs (in place of its entries, run k <= entry i): 8 bytes
     * copied per run stay inside the RAM and, 8 past the values (the zeros
     * after them), inside the frame; else it stays entry by entry. */
    c->wide = tx && RAM_IS_PDO_ORDER && len + 8u <= CO_FRAME_MAX_LEN;
    for (unsigned i = 0; c->wide && i < c->n; i++) {
        if ((size_t)c->off[i] + 8u > sizeof p->od->ram) {
            c->wide = false;   /* too near the RAM's end */
        }
    }
    for (unsigned i = 0; c->wide && i < c->n; i++) {
        const unsigned k = c->nrun;
        if (k != 0u && c->off[i] == c->off[k - 1u] + c->size[k - 1u] &&
            c->size[k - 1u] + c->size[i] <= 8u) {
            c->size[k - 1u] = (uint8_t)(c->size[k - 1u] + c->size[i]);   /* the next in RAM */
        } else {
            c->off[k] = c->off[i];
            c->size[k] = c->size[i];
            c->nrun++;
        }
    }
    if (tx) {
        co_frame_t *f = &p->tpdo[n].frame;
        f->id = c->cob & 0x7FFu;
        f->flags = p->fd_bus ? CO_FRAME_FD : 0u;
        f->len = (uint8_t)(p->fd_bus ? fd_len(len) : len);
    }
}

/* The masks of co_pdo_t from the PDOs' parameters. */
static void classify(co_pdo_t *p)
{
    p->tx_sync = 0;
    p->tx_event = 0;
    p->rx_watch = 0;
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        const co_pdo_cfg_t *t = &p->tpdo[n].cfg;
        const co_pdo_cfg_t *r = &p->rpdo[n].cfg;
        if ((t->cob & PDO_INVALID) == 0u && t->type <= 240u) {
            p->tx_sync |= (uint8_t)(1u << n);
        }
        if ((t->cob & PDO_INVALID) == 0u && t->type >= 254u) {
            p->tx_event |= (uint8_t)(1u << n);
        }
        if ((r->cob & PDO_INVALID) == 0u && r->event_us != 0u) {
            p->rx_watch |= (uint8_t)(1u << n);
        }
    }
}

void co_pdo_init(co_pdo_t *p, const co_od_t *od, co_access_t *access, co_emcy_t *emcy,
                 const co_tx_t *tx)
{
    memset(p, 0, sizeof *p);
    p->od = od;
    p->access = access;
    p->emcy = emcy;
    p->tx = tx;
}

void co_pdo_reset(co_pdo_t *p)
{
    memset(p->tpdo, 0, sizeof p->tpdo);
    memset(p->rpdo, 0, sizeof p->rpdo);
    p->rx_pending = 0;
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        compile(p, true, n);
        compile(p, false, n);
    }
    classify(p);
}

void co_pdo_start(co_pdo_t *p)
{
    for (unsigned n = 0; n < CO_N_PDO; n++) {
        p->tpdo[n].sync_count = 0;
        p->tpdo[n].started = false;
        p->tpdo[n].pending = true;   /* event-driven TPDOs go out on entering operational */
        p->tpdo[n].sent_once = false;
        p->rpdo[n].monitoring = false;
    }
    p->rx_pending = 0;
}

void co_pdo_written(co_pdo_t *p, const co_od_entry_t *e)
{
    unsigned n = e->index & 0x3u;
    if (e->index >= TPDO_COMM) {
        memset(&p->tpdo[n], 0, sizeof p->tpdo[n]);
        compile(p, true, n);
        p->tpdo[n].pending = true;
    } else {
        bool was = p->rpdo[n].timed_out;
        memset(&p->rpdo[n], 0, sizeof p->rpdo[n]);
        p->rx_pending &= (uint8_t)~(1u << n);
        compile(p, false, n);
        if (was && !any_rpdo_timed_out(p)) {
            co_emcy_clear(p->emcy, CO_EMCY_RPDO_TIMEOUT);
        }
    }
    classify(p);
}

/* The mapped values into out, little-endian (co_od_read's encoding; the
 * entries are numeric, in RAM and fit the PDO: compile() saw to it), from
 * the RAM at the offsets compile() resolved, and zeros past them to at least
 * 8 bytes: run by run when wide (out has room for 8 bytes past the values),
 * else entry by entry. */
static inline void tpdo_pack(const co_pdo_t *p, const co_pdo_cfg_t *c, uint8_t *restrict out)
{
    const uint8_t *ram = (const uint8_t *)&p->od->ram;
    if (c->wide) {
        const unsigned n = c->nrun;   /* locals: out may alias c (a byte pointer) */
        const uint16_t *off = c->off;
        const uint8_t *len = c->size;
        /* 8 bytes as they lie for each run: the next run overwrites what
         * one copied too many, the zeros the last one's */
        for (unsigned i = 0; i < n; i++) {
            memcpy(out, ram + off[i], 8u);
            out += len[i];
        }
        memset(out, 0, 8u);
        return;
    }
    const unsigned n = c->n;
    const uint16_t *off = c->off;
    const uint8_t *size = c->size;
    memset(out, 0, 8u);
    for (unsigned i = 0; i < n; i++) {
        const uint8_t *v = ram + off[i];
        const unsigned sz = size[i];
        if (sz == 4u) {
            uint32_t w;
            memcpy(&w, v, sizeof w);
            out[0] = (uint8_t)w;
            out[1] = (uint8_t)(w >> 8);
            out[2] = (uint8_t)(w >> 16);
            out[3] = (uint8_t)(w >> 24);
        } else if (sz == 2u) {
            uint16_t h;
            memcpy(&h, v, sizeof h);
            out[0] = (uint8_t)h;
            out[1] = (uint8_t)(h >> 8);
        } else {
            out[0] = v[0];
        }
        out += sz;
    }
}

static void tpdo_sent(co_tpdo_t *t, uint32_t now_us)
{
    t->last_tx_us = now_us;
    t->sent_once = true;
    t->pending = false;
}

/* Whether the values now (tpdo_pack()) differ from those TPDO t sent last
 * (its frame holds them, zeros past them). */
static inline bool tpdo_differs(const co_tpdo_t *t, const uint8_t *now)
{
    if (t->cfg.len <= 8u) {
        return memcmp(now, t->frame.data, 8u) != 0;   /* a fixed size: no library call */
    }
    return memcmp(now, t->frame.data, t->cfg.len) != 0;
}

/* Sends TPDO t with the values now (tpdo_pack()). */
static void tpdo_send(const co_pdo_t *p, co_tpdo_t *t, const uint8_t *now, uint32_t now_us)
{
    if (t->cfg.len <= 8u) {
        memcpy(t->frame.data, now, 8u);
    } else {
        memcpy(t->frame.data, now, t->cfg.len);
    }
    co_tx_send(p->tx, &t->frame);
    tpdo_sent(t, now_us);
}

/* A mapped value: little-endian, 1, 2 or 4 bytes (compile()). */
static inline uint32_t rpdo_value(const uint8_t *b, unsigned size)
{
    uint32_t v = b[0];
    if (size >= 2u) {
        v |= (uint32_t)b[1] << 8;
    }
    if (size == 4u) {
        v |= (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
    }
    return v;
}

/* A mapping of one value and no dummy (a CSP target): checked, then
 * stored, as rpdo_apply's passes would (inline: every SYNC in CSP). */
static inline void rpdo_apply_one(co_pdo_t *p, const co_pdo_cfg_t *cfg, const uint8_t *data)
{
    const co_od_entry_t *e = cfg->map[0];
    uint32_t v = rpdo_value(data, cfg->size[0]);
    if (co_access_check_mapped(p->access, e, v, (cfg->ranged & 1u) != 0u) != 0u) {
        p->cnt.rpdo_refused++;
        return;
    }
    co_access_store_mapped(p->access, e, v);
}

static void rpdo_apply(co_pdo_t *p, unsigned n, const uint8_t *data)
{
    const co_pdo_cfg_t *cfg = &p->rpdo[n].cfg;
    const uint8_t count = cfg->n;
    if (count == 1u && cfg->dummy == 0u) {
        rpdo_apply_one(p, cfg, data);
        return;
    }
    /* The entries copied: the application's hook runs between the two
     * passes (and may change the mapping). */
    const co_od_entry_t *map[CO_OD_PDO_MAX_ENTRIES];
    uint32_t vals[CO_OD_PDO_MAX_ENTRIES];
    size_t pos = 0;
    /* All or nothing: every value is checked before any is stored. */
    for (uint8_t i = 0; i < count; i++) {
        const co_od_entry_t *e = cfg->map[i];
        const unsigned size = cfg->size[i];
        uint32_t v = rpdo_value(&data[pos], size);
        pos += size;
        if ((cfg->dummy & (1u << i)) != 0u) {
            map[i] = NULL;   /* another node's bytes */
            continue;
        }
        if (co_access_check_mapped(p->access, e, v, (cfg->ranged & (1u << i)) != 0u) != 0u) {
            p->cnt.rpdo_refused++;
            return;
        }
        map[i] = e;
        vals[i] = v;
    }
    for (uint8_t i = 0; i < count; i++) {
        if (map[i] != NULL) {
            co_access_store_mapped(p->access, map[i], vals[i]);
        }
    }
}

void co_pdo_rx_frame(co_pdo_t *p, unsigned n, const co_frame_t *f, uint32_t now_us)
{
    co_rpdo_t *r = &p->rpdo[n];
    size_t need = r->cfg.len;
    if (f->len < need) {
        p->cnt.rpdo_short++;
        (void)co_emcy_raise(p->emcy, CO_EMCY_PDO_LENGTH, CO_EMCY_PDO_LENGTH_ER, (uint8_t)(n + 1u));
        return;   /* not applied: nothing moves */
    }
    if (f->len > (co_frame_is_fd(f) ? fd_len(need) : need)) {
        p->cnt.rpdo_long++;   /* not an FD frame's padding to its length */
    }
    co_emcy_clear(p->emcy, CO_EMCY_PDO_LENGTH);
    if (r->timed_out) {
        r->timed_out = false;
        if (!any_rpdo_timed_out(p)) {
            co_emcy_clear(p->emcy, CO_EMCY_RPDO_TIMEOUT);
        }
    }
    if (!co_pdo_rx_store(p, n, f, need, now_us)) {
        rpdo_apply(p, n, f->data);
    }
}

void co_pdo_sync(co_pdo_t *p, uint8_t counter, uint32_t now_us)
{
    /* the masks change only with the parameters (classify()), never here */
    co_tpdo_t *t = p->tpdo;
    for (unsigned m = p->tx_sync; m != 0u; t++, m >>= 1) {
        if ((m & 1u) == 0u) {
            continue;   /* not valid, or not synchronous */
        }
        if (t->cfg.type == 0u) {
            uint8_t now[CO_FRAME_MAX_LEN];
            tpdo_pack(p, &t->cfg, now);
            if (tpdo_differs(t, now) || !t->sent_once) {
                tpdo_send(p, t, now, now_us);
            }
        } else {
            if (counter != 0u && t->cfg.sync_start != 0u && !t->started) {
                if (counter != t->cfg.sync_start) {
                    continue;   /* its first SYNC is yet to come */
                }
                t->started = true;
                t->sync_count = (uint8_t)(t->cfg.type - 1u);   /* so that it goes now */
            }
            if (++t->sync_count >= t->cfg.type) {
                t->sync_count = 0;
                tpdo_pack(p, &t->cfg, t->frame.data);   /* sent whatever it holds */
                co_tx_send(p->tx, &t->frame);
                tpdo_sent(t, now_us);
            }
        }
    }
    for (unsigned n = 0; p->rx_pending != 0u && n < CO_N_PDO; n++) {
        if ((p->rx_pending & (1u << n)) != 0u) {
            p->rx_pending &= (uint8_t)~(1u << n);
            const co_rpdo_t *r = &p->rpdo[n];
            if (r->cfg.n == 1u && r->cfg.dummy == 0u) {
                rpdo_apply_one(p, &r->cfg, r->sync_data);
            } else {
                rpdo_apply(p, n, r->sync_data);
            }
        }
    }
}

unsigned co_pdo_process(co_pdo_t *p, uint32_t now_us)
{
    unsigned timed_out = 0;
    co_tpdo_t *t = p->tpdo;
    for (unsigned m = p->tx_event; m != 0u; t++, m >>= 1) {
        if ((m & 1u) == 0u) {
            continue;   /* not valid, or not event-driven */
        }
        uint32_t since = now_us - t->last_tx_us;
        if (t->sent_once && since < t->cfg.inhibit_us) {
            continue;   /* inhibited: what changed goes when the time is over */
        }
        uint8_t now[CO_FRAME_MAX_LEN];
        tpdo_pack(p, &t->cfg, now);
        bool due = !t->sent_once || t->pending || (t->cfg.event_us != 0u && since >= t->cfg.event_us);
        if (due || tpdo_differs(t, now)) {
            tpdo_send(p, t, now, now_us);
        }
    }
    for (unsigned n = 0, m = p->rx_watch; m != 0u; n++, m >>= 1) {
        co_rpdo_t *r = &p->rpdo[n];
        if ((m & 1u) == 0u || !r->monitoring || r->timed_out) {
            continue;   /* not valid, no deadline, or not armed */
        }
        if (now_us - r->last_rx_us > r->cfg.event_us) {
            r->timed_out = true;
            (void)co_emcy_raise(p->emcy, CO_EMCY_RPDO_TIMEOUT, CO_EMCY_RPDO_TIMEOUT_ER,
                                (uint8_t)(n + 1u));
            timed_out |= 1u << n;
        }
    }
    return timed_out;
}
