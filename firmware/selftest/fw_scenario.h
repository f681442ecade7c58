/*
 * fw_scenario.h -- one deterministic run of the firmware core, the same on
 * every target: the nine actuators (joints 1-6, fingers 1-3), each on a small
 * plant of its own, driven through a move past the upper position limit and
 * back. The run emits one line per actuator with its final state and a hash
 * of every tick's output; the host build and the Cortex-M4F build (qemu
 * mps2-an386) must emit the same lines (tests/tools/suite_arm.sh compares).
 *
 * Portable C11, no heap, no globals, no OS: the caller passes the line sink.
 */
#ifndef FW_SCENARIO_H
#define FW_SCENARIO_H

#include <stdint.h>

/* Receives one NUL-terminated line (no newline) per call. */
typedef void (*fw_scenario_emit_fn)(void *user, const char *line);

/* Runs the scenario for `ticks` control ticks per actuator and emits one line
 * per actuator, then a summary line. Returns the number of actuators whose
 * run broke a rule the scenario checks itself (position outside the limits,
 * speed above the cap, current above the cap, a fault latched): 0 on success. */
int fw_scenario_run(uint32_t ticks, fw_scenario_emit_fn emit, void *user);

#endif /* FW_SCENARIO_H */
