/* flash_store.c -- nvstore's slots in the STM32G474 flash (flash_store.h). */
#include "flash_store.h"

#include <string.h>

#include "stm32g4_regs.h"

/* Polls of FLASH_SR.BSY before an operation counts as failed: well past the
 * longest page erase at 170 MHz. */
#define FLASH_BUSY_POLLS 20000000u

static uintptr_t slot_addr(unsigned slot) { return FLASH_STORE_SLOT0 + (uintptr_t)slot * FLASH_PAGE; }

static bool unlock(void)
{
    if ((FLASH_CR & FLASH_CR_LOCK) != 0u) {
        FLASH_KEYR = FLASH_KEY1;
        FLASH_KEYR = FLASH_KEY2;
    }
    return (FLASH_CR & FLASH_CR_LOCK) == 0u;
}

static fw_err_t finish(void)
{
    uint32_t n = 0;
    while ((FLASH_SR & FLASH_SR_BSY) != 0u) {
        if (++n > FLASH_BUSY_POLLS) {
            return FW_ERR_HAL;
        }
    }
    const uint32_t sr = FLASH_SR;
    FLASH_SR = sr & (FLASH_SR_ERRORS | FLASH_SR_EOP); /* write 1 to clear */
    return (sr & FLASH_SR_ERRORS) == 0u ? FW_OK : FW_ERR_HAL;
}

/* After an erase the data cache may still hold the old words. */
static void flush_dcache(void)
{
    FLASH_ACR &= ~FLASH_ACR_DCEN;
    FLASH_ACR |= FLASH_ACR_DCRST;
    FLASH_ACR &= ~FLASH_ACR_DCRST;
    FLASH_ACR |= FLASH_ACR_DCEN;
}

static fw_err_t erase(void *ctx, unsigned slot)
{
    (void)ctx;
    if (slot > 1u || !unlock() || finish() != FW_OK) {
        return FW_ERR_HAL;
    }
    FLASH_CR = FLASH_CR_PER | FLASH_CR_BKER | FLASH_CR_PNB(FLASH_STORE_PAGE0 + slot);
    FLASH_CR |= FLASH_CR_STRT;
    const fw_err_t rc = finish();
    FLASH_CR = FLASH_CR_LOCK;
    flush_dcache();
    return rc;
}

static fw_err_t program(void *ctx, unsigned slot, uint32_t off, const void *buf, size_t len)
{
    (void)ctx;
    if (slot > 1u || (off % 8u) != 0u || (len % 8u) != 0u || off + len > FLASH_PAGE || !unlock() ||
        finish() != FW_OK) {
        return FW_ERR_HAL;
    }
    fw_err_t rc = FW_OK;
    FLASH_CR = FLASH_CR_PG;
    const uint8_t *p = buf;
    for (size_t i = 0; i < len && rc == FW_OK; i += 8u) {
        uint32_t w[2];
        memcpy(w, &p[i], sizeof w);
        /* one double word: the low word first, then the high one starts it */
        REG32(slot_addr(slot) + off + i) = w[0];
        REG32(slot_addr(slot) + off + i + 4u) = w[1];
        rc = finish();
    }
    FLASH_CR = FLASH_CR_LOCK;
    return rc;
}

static fw_err_t read(void *ctx, unsigned slot, uint32_t off, void *buf, size_t len)
{
    (void)ctx;
    if (slot > 1u || off + len > FLASH_PAGE) {
        return FW_ERR_HAL;
    }
    memcpy(buf, (const void *)(slot_addr(slot) + off), len); /* NOLINT(performance-no-int-to-ptr) */
    return FW_OK;
}

void flash_store_ops(nvstore_ops_t *ops)
{
    *ops = (nvstore_ops_t){.ctx = NULL, .erase = erase, .program = program, .read = read};
}
