/* arm_sizeof.c -- objects whose sizes are those of the core's types on the
 * Cortex-M4F (built by firmware/firmware.mk into build/arm/probe/; read with
 * `arm-none-eabi-nm -S` by tests/tools/doc_sizes.py). Never linked. */
#include "fw_actuator.h"

const fw_actuator_t doc_sizeof_fw_actuator_t;
const fw_actuator_cfg_t doc_sizeof_fw_actuator_cfg_t;
