/* fw_crc.c -- CRC-32 (fw_crc.h), bit by bit: no table in flash. */
#include "fw_crc.h"

uint32_t fw_crc32(const void *data, size_t len)
{
    const uint8_t *p = data;
    uint32_t c = 0xFFFFFFFFu;
    for (size_t k = 0; k < len; k++) {
        c ^= p[k];
        for (unsigned b = 0; b < 8u; b++) {
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
        }
    }
    return ~c;
}
