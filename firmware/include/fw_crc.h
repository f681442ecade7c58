/*
 * fw_crc.h -- the one CRC of the firmware: CRC-32 (IEEE 802.3, reflected,
 * polynomial 0xEDB88320, initial and final value 0xFFFFFFFF; "123456789"
 * gives 0xCBF43926). The calibration record (fw_actuator.c) and the
 * storage records (firmware/node/nvstore.h) carry it.
 */
#ifndef FW_CRC_H
#define FW_CRC_H

#include <stddef.h>
#include <stdint.h>

uint32_t fw_crc32(const void *data, size_t len);

#endif /* FW_CRC_H */
