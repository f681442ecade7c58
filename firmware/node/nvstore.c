/* nvstore.c -- the two-slot record store (nvstore.h). */
#include "nvstore.h"

#include <string.h>

#include "fw_crc.h"

#define MAGIC 0x53564E4Au /* "JNVS" little-endian */
#define CRC_AT (16u + NVSTORE_DATA)

static void put32(uint8_t *p, uint32_t v)
{
    for (unsigned i = 0; i < 4u; i++) {
        p[i] = (uint8_t)(v >> (8u * i));
    }
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void encode(uint8_t rec[NVSTORE_RECORD], const uint8_t *data, uint32_t seq)
{
    memset(rec, 0, NVSTORE_RECORD);
    put32(&rec[0], MAGIC);
    rec[4] = NVSTORE_VERSION;
    rec[6] = (uint8_t)NVSTORE_DATA;
    put32(&rec[8], seq);
    memcpy(&rec[16], data, NVSTORE_DATA);
    put32(&rec[CRC_AT], fw_crc32(rec, CRC_AT));
}

static bool valid(const uint8_t rec[NVSTORE_RECORD])
{
    return get32(&rec[0]) == MAGIC && rec[4] == NVSTORE_VERSION && rec[5] == 0u &&
           rec[6] == (uint8_t)NVSTORE_DATA && rec[7] == 0u &&
           get32(&rec[CRC_AT]) == fw_crc32(rec, CRC_AT);
}

fw_err_t nvstore_open(nvstore_t *s, const nvstore_ops_t *ops)
{
    if (s == NULL || ops == NULL || ops->erase == NULL || ops->program == NULL || ops->read == NULL) {
        return FW_ERR_INVALID;
    }
    memset(s, 0, sizeof *s);
    s->ops = *ops;
    s->slot = -1;
    for (unsigned k = 0; k < 2u; k++) {
        uint8_t rec[NVSTORE_RECORD];
        if (ops->read(ops->ctx, k, 0u, rec, sizeof rec) != FW_OK || !valid(rec)) {
            continue;
        }
        const uint32_t seq = get32(&rec[8]);
        if (s->slot < 0 || (int32_t)(seq - s->seq) > 0) {
            s->slot = (int)k;
            s->seq = seq;
            memcpy(s->data, &rec[16], NVSTORE_DATA);
        }
    }
    return s->slot >= 0 ? FW_OK : FW_ERR_NVM;
}

static bool in_range(uint32_t off, size_t len) { return off <= NVSTORE_DATA && len <= NVSTORE_DATA - off; }

fw_err_t nvstore_read(const nvstore_t *s, uint32_t off, void *buf, size_t len)
{
    if (!in_range(off, len)) {
        return FW_ERR_HAL;
    }
    memcpy(buf, &s->data[off], len);
    return FW_OK;
}

fw_err_t nvstore_write(nvstore_t *s, uint32_t off, const void *buf, size_t len)
{
    if (!in_range(off, len)) {
        return FW_ERR_HAL;
    }
    uint8_t data[NVSTORE_DATA];
    memcpy(data, s->data, sizeof data);
    memcpy(&data[off], buf, len);
    uint8_t rec[NVSTORE_RECORD], back[NVSTORE_RECORD];
    const uint32_t seq = s->seq + 1u;
    encode(rec, data, seq);
    const unsigned target = s->slot == 0 ? 1u : 0u;
    const nvstore_ops_t *o = &s->ops;
    if (o->erase(o->ctx, target) != FW_OK || o->program(o->ctx, target, 0u, rec, sizeof rec) != FW_OK ||
        o->read(o->ctx, target, 0u, back, sizeof back) != FW_OK || memcmp(rec, back, sizeof rec) != 0) {
        s->failed++;
        return FW_ERR_HAL;
    }
    memcpy(s->data, data, sizeof data);
    s->seq = seq;
    s->slot = (int)target;
    s->writes++;
    return FW_OK;
}
