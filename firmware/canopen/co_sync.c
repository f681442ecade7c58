/* co_sync.c -- the SYNC consumer (see co_sync.h). */
#include "co_sync.h"

void co_sync_init(co_sync_t *s, const co_od_t *od, co_pdo_t *pdo)
{
    *s = (co_sync_t){.od = od, .pdo = pdo};
}

bool co_sync_rx(co_sync_t *s, const co_frame_t *f, bool operational, uint32_t now_us)
{
    if (f->len > 1u) {
        s->bad_len++;
        return false;
    }
    if (!operational) {
        return false;
    }
    /* the counter, when the node expects one (0x1019 2..240) and it came */
    uint8_t counter = (f->len == 1u && s->od->ram.sync_overflow >= 2u) ? f->data[0] : 0u;
    co_pdo_sync(s->pdo, counter, now_us);
    return true;
}
