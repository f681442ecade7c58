/* semihost.c -- see semihost.h. */
#include "semihost.h"

#define SYS_WRITE0        0x04u
#define SYS_GET_CMDLINE   0x15u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static uint32_t semihost_call(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_puts(const char *s)
{
    (void)semihost_call(SYS_WRITE0, s);
}

void semihost_put_i32(int32_t v)
{
    char buf[12];
    char *p = &buf[sizeof buf - 1];
    uint32_t mag = v < 0 ? 0u - (uint32_t)v : (uint32_t)v;
    *p = '\0';
    do {
        *--p = (char)('0' + (mag % 10u));
        mag /= 10u;
    } while (mag != 0u);
    if (v < 0) {
        *--p = '-';
    }
    semihost_puts(p);
}

int semihost_cmdline(char *buf, uint32_t cap)
{
    if (cap < 2u) {
        return -1;
    }
    uint32_t block[2] = {(uint32_t)(uintptr_t)buf, cap - 1u};
    if (semihost_call(SYS_GET_CMDLINE, block) != 0u) {
        return -1;
    }
    buf[block[1] < cap ? block[1] : cap - 1u] = '\0';
    return 0;
}

void semihost_exit(int status)
{
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, (uint32_t)status};
    (void)semihost_call(SYS_EXIT_EXTENDED, block);
    for (;;) {
    }
}
