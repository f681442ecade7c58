/*
 * arm.h -- the physics of the whole arm: forward kinematics of the seed's
 * classic DH model, gravity loads on each joint, each joint's load inertia,
 * and each actuator's accelerometer reading.
 *
 * Pure C11: no I/O, no heap, no globals. The constant description
 * (sp_arm_model_t) is separate from the per-call results (sp_arm_state_t);
 * every function is O(1) (six joints) and deterministic.
 *
 * Angles. The arm's own angles Q (the seed's angular positions, positive as
 * in its Figure 5) are the inputs, in rad. DH angles q are derived in one
 * place (sp_arm_dh_from_arm), from the seed's conversion "arm = f(DH)":
 *   Q1 = -q1, Q2 = q2 + 90, Q3 = q3 - 90, Q4 = q4, Q5 = q5 + 180,
 *   Q6 = q6 - 90  (degrees).
 * DH (classic/standard): T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), frame 0
 * the base with z up (gravity along -z), frames 1..6 with the table
 *   alpha = (pi/2, pi, pi/2, 2aa, 2aa, pi), aa = 30 deg
 *   a     = (0, D2, 0, 0, 0, 0)
 *   d     = (D1, 0, -e2, -d4b, -d5b, -d6b)
 * (the seed prints alpha = 2*pi for joints 4 and 5: a misprint of 2*aa, the
 * 60-degree wrist; see docs/decisions.md). Joint i turns about z_(i-1).
 *
 * Bodies (the host's table, docs/kinematics.md). Module i (mass m_i,
 * i = 1..6: actuator i with its share of the tubes; m1..m3 are the big
 * actuators, m4..m6 the small) is lumped at the centre J_i of actuator i on
 * joint i's axis, rigid with link i-1; the hand (mH) 8.5 cm beyond J6 along
 * the tool axis, rigid with link 6; m0 (the base) never moves.
 *
 * Actuator frame A_i (the firmware's, docs/firmware.md): rigid with link
 * i-1 (actuator i's housing), origin J_i, z_A along joint i's axis pointing
 * so that a positive arm rotation Q_i is counter-clockwise about +z_A,
 * x_A = x_(i-1), y_A = z_A x x_A. For joints 2-6 these are the axes of DH
 * frame i-1; for joint 1 (Q1 = -q1: clockwise about z0, which points up)
 * z_A points down: frame 0 turned by pi about x0.
 *
 * Torques are in the arm's convention: tau_i is the generalised force on
 * Q_i, positive when it pushes Q_i up; gravity's is -dV/dQ_i.
 *
 * Why the simulator has its own forward chain beside the host's (host/kin):
 * this library is pure C11 (no C++ runtime, no Eigen, no heap), linked into
 * every simulated node and evaluated on every physics step, and it needs
 * what host/kin does not compute: each joint's load inertia, the bodies'
 * positions and the accelerometers with the arm moving (host/kin gives them
 * at rest). The two chains are held equal by tests/sim/test_phys_xkin.cpp:
 * every DH frame 0..6, the tool frame, every actuator frame A_i and centre
 * J_i, the C interface's frames (jaco2_kin_c.h), the bodies, the gravity
 * torques, the accelerometers at rest and the potential energy, at random
 * poses. One point differs, and the test holds it: J_3 (module 3) is O2
 * here and O3 in host/kin, e2 = 9.8 mm apart along joint 3's axis, which no
 * gravity torque sees (the axis stays horizontal).
 */
#ifndef SP_ARM_H
#define SP_ARM_H

#include "plant.h"

#define SP_ARM_JOINTS 6
/* Moving bodies: modules 1..6 and the hand (index 6). */
#define SP_ARM_BODIES 7
#define SP_ARM_HAND 6

#ifdef __cplusplus
extern "C" {
#endif
/* Standard gravity, m/s^2. */
#define SP_ARM_G 9.80665

/* Constant description of the arm (seed values by sp_arm_model_default). */
typedef struct sp_arm_model {
    /* DH table */
    double alpha[SP_ARM_JOINTS];
    double a[SP_ARM_JOINTS];
    double d[SP_ARM_JOINTS];
    /* the seed's lengths (m) and wrist angle (rad), kept for reference */
    double D1, D2, D3, D4, D5, D6, e2, aa;
    /* bodies: mass (kg), the DH frame the body is fixed to (0..6), the
     * centre of mass in that frame (m), radius of gyration (m) for an
     * isotropic rotational inertia m*k^2 about the centre of mass */
    double mass_kg[SP_ARM_BODIES];
    unsigned frame[SP_ARM_BODIES];
    double com_m[SP_ARM_BODIES][3];
    double gyration_m[SP_ARM_BODIES];
    double base_mass_kg; /* m0, fixed: no joint carries it */
    /* actuator i: centre J_i in DH frame i-1 (m), and the rotation of A_i
     * in DH frame i-1 (columns x_A, y_A, z_A) */
    double act_pos_m[SP_ARM_JOINTS][3];
    double act_rot[SP_ARM_JOINTS][3][3];
    /* +1 or -1: Q_i turns about +z_(i-1) (sign of dq_i/dQ_i) */
    double sign[SP_ARM_JOINTS];
    double g_m_s2;
} sp_arm_model_t;

/* A rigid transform: rotation (row-major 3x3) and translation. */
typedef struct sp_arm_pose {
    double r[3][3];
    double p[3];
} sp_arm_pose_t;

/* Results of one evaluation at a pose (and its rates). */
typedef struct sp_arm_state {
    sp_arm_pose_t frame[SP_ARM_JOINTS + 1]; /* DH frames 0..6 in the base */
    double act_pos_m[SP_ARM_JOINTS][3];     /* J_i in the base */
    double com_m[SP_ARM_BODIES][3];         /* centres of mass in the base */
    double gravity_Nm[SP_ARM_JOINTS];       /* gravity torque on each joint */
    double inertia_kgm2[SP_ARM_JOINTS];     /* load inertia about each axis */
    double accel_m_s2[SP_ARM_JOINTS][3];    /* specific force in A_i */
    double potential_J;                     /* m g z of the moving bodies */
} sp_arm_state_t;

/* The seed's arm: lengths, DH table, masses; centres of mass as documented. */
void sp_arm_model_default(sp_arm_model_t *m);

/* DH angles from the arm's (rad), and back. */
void sp_arm_dh_from_arm(const double arm_rad[SP_ARM_JOINTS], double dh_rad[SP_ARM_JOINTS]);
void sp_arm_arm_from_dh(const double dh_rad[SP_ARM_JOINTS], double arm_rad[SP_ARM_JOINTS]);

/* Forward kinematics: the DH frames 0..6 in the base (frame 6 is the hand's
 * centre, the tool frame). SP_ERR_NULL, SP_ERR_NOT_FINITE. */
sp_err_t sp_arm_fk(const sp_arm_model_t *m, const double arm_rad[SP_ARM_JOINTS],
                   sp_arm_pose_t frames[SP_ARM_JOINTS + 1]);

/* Everything at once: frames, centres of mass, gravity torques, load
 * inertias, potential energy, and the accelerometers from the joint rates
 * vel (rad/s) and accelerations acc (rad/s^2) in the arm's convention
 * (either may be NULL = zero). SP_ERR_NULL, SP_ERR_NOT_FINITE. */
sp_err_t sp_arm_eval(const sp_arm_model_t *m, const double arm_rad[SP_ARM_JOINTS],
                     const double vel[SP_ARM_JOINTS], const double acc[SP_ARM_JOINTS],
                     sp_arm_state_t *out);

/* Rotation of the actuator frame A_i in the base, from a state (i 0..5). */
void sp_arm_actuator_rot(const sp_arm_model_t *m, const sp_arm_state_t *s, unsigned i,
                         double r[3][3]);

#ifdef __cplusplus
}
#endif

#endif /* SP_ARM_H */
