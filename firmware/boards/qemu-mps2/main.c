/*
 * main.c -- the qemu MPS2 AN386 image: proves the firmware core builds and
 * runs on a Cortex-M4F. Prints over semihosting; the exit status is the result.
 */
#include "semihost.h"

int main(void)
{
    volatile float x = 1.5f;
    volatile float y = x * 2.0f;
    semihost_puts("qemu-mps2: Cortex-M4F up, FPU ");
    semihost_puts(y == 3.0f ? "ok\n" : "WRONG\n");
    return y == 3.0f ? 0 : 1;
}
