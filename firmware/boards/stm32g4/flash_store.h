/*
 * flash_store.h -- the two storage slots of nvstore.h (firmware/node) in the
 * STM32G474's flash: the last two pages of bank 2 (0x0807F000 and
 * 0x0807F800, 2 KiB each; the linker script keeps code out of them). The
 * code runs from bank 1, so an erase (up to about 22 ms) or a programming
 * does not stall instruction fetches or the interrupts; the main loop waits
 * for it (nvm_write is called from the node loop, which refuses 0x1010 while
 * the drive is operation enabled).
 */
#ifndef FLASH_STORE_H
#define FLASH_STORE_H

#include "nvstore.h"

#define FLASH_STORE_SLOT0 0x0807F000u
#define FLASH_STORE_PAGE0 126u /* page of bank 2 */

/* The operations (ctx unused). */
void flash_store_ops(nvstore_ops_t *ops);

#endif /* FLASH_STORE_H */
