/*
 * fw_scenario_host -- the host build of the firmware scenario (fw_scenario.h).
 * Prints the same lines as the Cortex-M4F image under qemu; exits 0 when the
 * scenario broke no rule.
 */
#include <stdio.h>

#include "fw_scenario.h"

#define SCENARIO_TICKS 12000u

static void emit(void *user, const char *line)
{
    (void)user;
    printf("%s\n", line);
}

int main(void)
{
    int broken = fw_scenario_run(SCENARIO_TICKS, emit, NULL);
    return broken == 0 ? 0 : 1;
}
