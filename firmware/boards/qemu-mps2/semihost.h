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
/* The command line qemu passes (-semihosting-config ...,arg=A,arg=B: "A B")
 * into buf (NUL-terminated, at most cap - 1 characters): 0, or -1 when
 * there is none. */
int semihost_cmdline(char *buf, uint32_t cap);
/* Ends the run; qemu exits with `status` (SYS_EXIT_EXTENDED). Never returns. */
__attribute__((noreturn)) void semihost_exit(int status);

#endif /* SEMIHOST_H */
