/* co_sync.c -- the SYNC consumer (see co_sync.h). */
#include "co_sync.h"

void co_sync_init(co_sync_t *s, const co_od_t *od, co_pdo_t *pdo)
{
    *s = (co_sync_t){.od = od, .pdo = pdo};
}
