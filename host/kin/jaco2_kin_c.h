/*
 * jaco2_kin_c.h -- a C interface to the host's arm model (host/kin), for C11
 * code (the simulator's arm physics) that must agree with the host on
 * kinematics, gravity torques and accelerometer readings. Link with
 * build/lib/libjaco2kin.a and the C++ runtime (link with g++, or add
 * -lstdc++ -lm).
 *
 * All angles are the arm's own (what the actuators report), in radians,
 * index 0 = joint 1. Frames and conventions: docs/kinematics.md. The
 * functions keep no state, allocate nothing and may be called from any
 * thread. A NULL output pointer is skipped.
 */
#ifndef JACO2_KIN_C_H
#define JACO2_KIN_C_H

#ifdef __cplusplus
extern "C" {
#endif

/* The arm at rest at q_arm_rad, gravity (0, 0, -9.80665) m/s^2 in the base:
 *   p_BT_m[3], quat_BT_xyzw[4]  pose of the centre of the hand in the base
 *                               frame (quaternion with w >= 0);
 *   tau_g_Nm[6]                 torque each joint holds against gravity, in
 *                               its own positive direction;
 *   accel_m_s2[6][3]            what joint i's accelerometer reads at rest,
 *                               in its actuator frame A (fw_accel.h;
 *                               docs/kinematics.md).
 * Returns 0, or -1 if q_arm_rad is NULL or holds a non-finite angle (the
 * outputs are then untouched). */
int jaco2_kin_at_rest(const double q_arm_rad[6], double p_BT_m[3], double quat_BT_xyzw[4],
                      double tau_g_Nm[6], double accel_m_s2[6][3]);

/* Pose of DH frame i (0..6) in the base: p_BF_m[3] and R_BF[3][3] (rows).
 * Returns 0, or -1 on a NULL input, a non-finite angle or i > 6. */
int jaco2_kin_frame(const double q_arm_rad[6], int i, double p_BF_m[3], double R_BF[3][3]);

#ifdef __cplusplus
}
#endif

#endif /* JACO2_KIN_C_H */
