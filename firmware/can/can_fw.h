/*
 * can_fw.h -- a frame of the firmware (fw_can_frame_t, fw_hal.h) as the
 * frame the transport carries (struct canfd_frame of <linux/can.h>, sent
 * and received through canbus.h), and back. The one conversion every
 * board on a Linux bus uses (linux-node, the simulator's nodes).
 *
 * Pure functions, no I/O.
 */
#ifndef JACO2_CAN_CAN_FW_H
#define JACO2_CAN_CAN_FW_H

#include <stddef.h>
#include <linux/can.h>

#include "canbus.h"
#include "fw_hal.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Fills *out from the firmware's frame and returns its size for
 * canbus_send(): CANFD_MTU when FW_CAN_FLAG_FD is set (BRS, ESI carried
 * over), else CAN_MTU (EXT and RTR carried over). len is copied as it is
 * (at most 64 bytes of data), so that canbus_send() refuses a frame the
 * bus cannot carry instead of a shortened one going out.
 */
size_t can_fw_to_frame(const fw_can_frame_t *in, struct canfd_frame *out);

/*
 * Fills *out from a received frame of `size` bytes (CAN_MTU or CANFD_MTU,
 * as canbus_recv() returns it): EXT, RTR and ERR from the identifier's
 * flags, FD from the size, BRS and ESI from an FD frame's flags; len at
 * most 8 for a classic frame, 64 for an FD frame.
 */
void can_fw_from_frame(const struct canfd_frame *in, size_t size, fw_can_frame_t *out);

/*
 * The transport's word on the controller (canbus_err_state()) as the HAL's
 * can_status gives it: FW_OK and *out, or FW_ERR_HAL while the transport
 * has not said (an older simulated bus). Counters above 0xFFFF are cut.
 */
fw_err_t can_fw_status(const canbus_t *bus, fw_can_status_t *out);

#ifdef __cplusplus
}
#endif
#endif /* JACO2_CAN_CAN_FW_H */
