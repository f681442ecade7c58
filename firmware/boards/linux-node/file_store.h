/*
 * file_store.h -- jaco2-node's parameter storage (--store FILE): the two
 * slots of nvstore.h (firmware/node) as the two halves of a file, so that
 * what 0x1010 saved (the torque zero, the accelerometer calibration) is
 * there after the process restarts, as a board's flash is after a reset.
 * An erase writes 0xFF over a slot, a program writes the bytes, a read past
 * the file's end reads 0xFF (a new file is two erased slots).
 */
#ifndef FILE_STORE_H
#define FILE_STORE_H

#include "nvstore.h"

#define FILE_STORE_SLOT 128u /* bytes per slot: one record (NVSTORE_RECORD) fits */

/* Opens (creates) path and the store on it: 0, or -1 with errno (the file
 * could not be opened). A file without a valid record opens too (the
 * defaults apply). */
int file_store_open(nvstore_t *store, int *fd, const char *path);

#endif /* FILE_STORE_H */
