/*
 * nvstore.h -- the node's parameter storage (the HAL's nvm_read/nvm_write
 * area, FW_HAL_NVM_MIN_SIZE bytes) kept in two slots of erasable storage
 * (two flash pages, two halves of a file), each write a whole record:
 *
 *   bytes 0..3   magic "JNVS"      8..11  sequence number (one more per write)
 *         4..5   version (1)       12..15 0
 *         6..7   data length (64)  16..79 the data, 80..83 CRC-32 of 0..79,
 *                                  84..87 0 (the record is a multiple of 8)
 *
 * A write goes into the slot not holding the newest record: erase, program,
 * read back and compare; only then is it the newest. Power lost at any point
 * leaves the previous record whole in the other slot. Opening picks the
 * valid record (magic, version, length, CRC) with the higher sequence
 * number; with none valid the data reads as zeros (every record the node
 * keeps in it, fw_actuator's calibration and co_402's LSS configuration, is
 * then refused by its own check: the defaults apply).
 *
 * Portable C11 (no OS header, no heap): the board gives the three storage
 * operations. One context (the main loop) uses a store.
 */
#ifndef NVSTORE_H
#define NVSTORE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "fw_hal.h"

#define NVSTORE_DATA FW_HAL_NVM_MIN_SIZE
#define NVSTORE_RECORD (24u + NVSTORE_DATA) /* bytes programmed per write */
#define NVSTORE_VERSION 1u

typedef struct nvstore_ops {
    void *ctx;
    /* slot is 0 or 1; an erased slot reads 0xFF. program: len a multiple
     * of 8 at an offset that is one. Each FW_OK or FW_ERR_HAL. */
    fw_err_t (*erase)(void *ctx, unsigned slot);
    fw_err_t (*program)(void *ctx, unsigned slot, uint32_t off, const void *buf, size_t len);
    fw_err_t (*read)(void *ctx, unsigned slot, uint32_t off, void *buf, size_t len);
} nvstore_ops_t;

typedef struct nvstore {
    nvstore_ops_t ops;
    uint8_t data[NVSTORE_DATA];  /* the newest record's data */
    uint32_t seq;                /* its sequence number */
    int slot;                    /* its slot, -1 when none was valid */
    uint32_t writes;             /* records written and verified */
    uint32_t failed;             /* writes that failed (erase, program or verify) */
} nvstore_t;

/* Reads both slots and takes the newest valid record. FW_OK with one,
 * FW_ERR_NVM with none (the data is zeros, the store usable),
 * FW_ERR_INVALID for a NULL argument or operation. */
fw_err_t nvstore_open(nvstore_t *s, const nvstore_ops_t *ops);

/* The HAL's nvm_read / nvm_write on the data: FW_OK, or FW_ERR_HAL for a
 * range outside NVSTORE_DATA or a failed write (the data is then as before
 * the write, in memory and in storage). */
fw_err_t nvstore_read(const nvstore_t *s, uint32_t off, void *buf, size_t len);
fw_err_t nvstore_write(nvstore_t *s, uint32_t off, const void *buf, size_t len);

#endif /* NVSTORE_H */
