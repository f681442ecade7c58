/*
 * main.c -- the qemu MPS2 AN386 image: runs the firmware core on a
 * Cortex-M4F. Checks the FPU, then runs the core's deterministic scenario
 * (firmware/selftest/fw_scenario.h: nine actuators, a move past the upper
 * limit and back) and prints its lines over semihosting. The exit status is
 * the result; tests/tools/suite_arm.sh compares the lines with the host build.
 */
#include "fw_scenario.h"
#include "semihost.h"

#define SCENARIO_TICKS 12000u

static void emit(void *user, const char *line)
{
    (void)user;
    semihost_puts(line);
    semihost_puts("\n");
}

int main(void)
{
    volatile float x = 1.5f;
    volatile float y = x * 2.0f;
    if (y != 3.0f) {
        semihost_puts("qemu-mps2: FPU WRONG\n");
        return 1;
    }
    semihost_puts("qemu-mps2: Cortex-M4F up, FPU ok\n");
    int broken = fw_scenario_run(SCENARIO_TICKS, emit, (void *)0);
    return broken == 0 ? 0 : 1;
}
