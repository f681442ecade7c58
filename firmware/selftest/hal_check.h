/*
 * hal_check.h -- the HAL conformance checks a board runs on itself
 * (docs/porting.md, step "Check the HAL"): one actuator's fw_hal_t against
 * the rules of fw_hal.h, with the actuator at rest on the bench.
 *
 *   fw_hal_check_result_t r = fw_hal_check(&hal, node_index, emit, user);
 *   // one line per check through emit: "ok   ...", "FAIL ...", "skip ..."
 *
 * What it checks (each a line of its own):
 *   - the mandatory functions are there (encoder, current, output_set,
 *     output_enable);
 *   - every read that is there returns FW_OK, three times running;
 *   - with the output off, and on at 0 mA, the measured current stays
 *     within FW_HAL_CHECK_CURRENT_TOL_PERMILLE of the type's cap (at least
 *     FW_HAL_CHECK_CURRENT_TOL_MIN_MA);
 *   - the position is within the node's range, with one turn to spare;
 *   - the temperature is within -40 ... +150 degC;
 *   - the accelerometer is neither silent (all axes 0) nor saturated;
 *   - time_us never goes backwards, and (if it advances) every read returns
 *     within FW_HAL_CHECK_READ_MAX_US;
 *   - the storage reads back what was written, and is left as it was found.
 * What it leaves alone: CAN (the node loop's own tests, and a bus, cover it).
 *
 * Safety: the output is enabled only with a 0 mA command, and left off at
 * the end. A joint that gravity moves when unpowered must be supported or
 * unloaded while the check runs (the core is not running).
 *
 * Portable C11: no heap, no global, no OS header. Returns the counts.
 */
#ifndef FW_HAL_CHECK_H
#define FW_HAL_CHECK_H

#include <stdint.h>

#include "fw_hal.h"

#define FW_HAL_CHECK_CURRENT_TOL_PERMILLE 20 /* of the type's current cap */
#define FW_HAL_CHECK_CURRENT_TOL_MIN_MA 20
#define FW_HAL_CHECK_READ_MAX_US 200u

typedef void (*fw_hal_check_emit_fn)(void *user, const char *line);

typedef struct fw_hal_check_result {
    unsigned passed, failed, skipped;
} fw_hal_check_result_t;

/* Runs every check on the HAL of the actuator of node_index (1..9); emit may
 * be NULL. An unknown node index fails the first check and stops. */
fw_hal_check_result_t fw_hal_check(const fw_hal_t *hal, uint8_t node_index,
                                   fw_hal_check_emit_fn emit, void *user);

#endif /* FW_HAL_CHECK_H */
