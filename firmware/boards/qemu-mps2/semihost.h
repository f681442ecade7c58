/*
 * semihost.h -- the qemu board's console: ARM semihosting calls (bkpt 0xAB).
 * Only valid under a debugger or qemu with -semihosting; on a bare board a
 * semihosting call halts the core.
 */
#ifndef SEMIHOST_H
#define SEMIHOST_H

#include <stdint.h>

/* Writes a NUL-terminated string to the host's console. */
void semihost_puts(const char *s);
/* Writes a signed decimal integer. */
void semihost_put_i32(int32_t v);
/* Ends the run; qemu exits with `status` (SYS_EXIT_EXTENDED). Never returns. */
__attribute__((noreturn)) void semihost_exit(int status);

#endif /* SEMIHOST_H */
