/* file_store.c -- nvstore's slots in a file (file_store.h). */
#define _GNU_SOURCE /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp): pread, pwrite, fdatasync */
#include "file_store.h"

#include <fcntl.h>
#include <string.h>
#include <unistd.h>

_Static_assert(NVSTORE_RECORD <= FILE_STORE_SLOT, "a record must fit a slot");

static off_t at(unsigned slot, uint32_t off) { return (off_t)slot * FILE_STORE_SLOT + (off_t)off; }

static fw_err_t fs_erase(void *ctx, unsigned slot)
{
    uint8_t ff[FILE_STORE_SLOT];
    memset(ff, 0xFF, sizeof ff);
    const int fd = *(const int *)ctx;
    return slot < 2u && pwrite(fd, ff, sizeof ff, at(slot, 0)) == (ssize_t)sizeof ff ? FW_OK : FW_ERR_HAL;
}

static fw_err_t fs_program(void *ctx, unsigned slot, uint32_t off, const void *buf, size_t len)
{
    const int fd = *(const int *)ctx;
    if (slot >= 2u || off + len > FILE_STORE_SLOT || pwrite(fd, buf, len, at(slot, off)) != (ssize_t)len) {
        return FW_ERR_HAL;
    }
    return fdatasync(fd) == 0 ? FW_OK : FW_ERR_HAL;
}

static fw_err_t fs_read(void *ctx, unsigned slot, uint32_t off, void *buf, size_t len)
{
    const int fd = *(const int *)ctx;
    if (slot >= 2u || off + len > FILE_STORE_SLOT) {
        return FW_ERR_HAL;
    }
    memset(buf, 0xFF, len);
    return pread(fd, buf, len, at(slot, off)) >= 0 ? FW_OK : FW_ERR_HAL;
}

int file_store_open(nvstore_t *store, int *fd, const char *path)
{
    *fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (*fd < 0) {
        return -1;
    }
    const nvstore_ops_t ops = {.ctx = fd, .erase = fs_erase, .program = fs_program, .read = fs_read};
    (void)nvstore_open(store, &ops);
    return 0;
}
