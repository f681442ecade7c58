/*
 * fw_refplant.h -- the numbers of the reference plant of each actuator type,
 * the plant the core's default gains are tuned on (docs/firmware.md,
 * "Reference plants and default gains"):
 *
 *   dv/dt = k * i - v / tau - load,   dp/dt = v,   torque = kt * i
 *
 * v in mdeg/s, i in mA. Written once, here: fw_config.c derives the default
 * gains from k, and the reference plant itself (sim/physics/ref_plant.h,
 * used by linux-node, the unit tests, the self-test scenario and the
 * benches) takes k, tau and kt from here. These are the project's choices,
 * not the vendor's: k is 10x the default acceleration limit at the current
 * cap, tau a viscous friction time constant, kt what the plant's torque
 * sensor reads per mA.
 *
 * Plain double constants; a float user casts (every value but tau is exact
 * in float).
 */
#ifndef FW_REFPLANT_H
#define FW_REFPLANT_H

/* k: output acceleration per mA of current, mdeg/s^2 per mA. */
#define FW_REF_BIG_K_ACC 1000.0
#define FW_REF_SMALL_K_ACC 1500.0
#define FW_REF_FINGER_K_ACC 300000.0

/* tau: viscous friction time constant, s (every type). */
#define FW_REF_TAU_S 0.2

/* kt: output torque per mA, mNm per mA. */
#define FW_REF_BIG_KT 10.0
#define FW_REF_SMALL_KT 10.0
#define FW_REF_FINGER_KT 0.5

#endif /* FW_REFPLANT_H */
