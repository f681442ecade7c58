/*
 * jaco2_kin.hpp -- kinematics and statics of the JACO2 6-DOF arm.
 *
 * Every number comes from the vendor's advanced specification guide (the
 * seed) through the one source of the arm's numbers (firmware/od/jaco2_arm.py,
 * generated into jaco2_arm.h; make_model() writes none itself): lengths
 * D1..D6 and e2, the 30-degree wrist angle aa, the classic DH table, the
 * conversion between DH angles and the arm's own angles, the module masses
 * m0..m6 and mH, the joint limits and the speed caps. The
 * reasoning behind every choice the seed leaves open (the misprinted alpha of
 * rows 4 and 5, which DH convention, where each centre of mass sits, which
 * frame an accelerometer reads in) is in docs/kinematics.md and
 * docs/decisions.md.
 *
 * Structure (the pinocchio split of model and data):
 *   - Model: the constant description of the arm, made once by make_model().
 *   - Data:  the per-call workspace (fixed-size Eigen types, no heap), filled
 *            by the free functions below.
 *   - Frames are named in Drake's monogram notation: X_BF is the pose of frame
 *     F in the base frame B, p_BF the position of F's origin in B, R_BF its
 *     rotation, J_BT the Jacobian of the tool frame T in B.
 *
 * Frames. B is DH frame 0: origin at the bottom of the base on joint 1's
 * axis, z up along joint 1's axis. Frame i (1..6) is DH frame i, rigid with
 * link i (the link joint i moves); its z axis is the axis of joint i+1. The
 * tool frame T is DH frame 6: its origin is the centre of the hand, its z axis
 * points out of the hand along joint 6's axis.
 *
 * Angles. Every function takes the arm's own joint angles q (radians, the
 * angles the actuators report, see arm_from_dh()/dh_from_arm(), the ONE place
 * where the seed's conversion lives), and every derivative (Jacobian, gravity
 * torque) is with respect to those angles, positive in each actuator's own
 * positive direction. Angles are not wrapped: joints 1, 4, 5, 6 turn over
 * many turns (limits of +-10000 degrees) and trigonometry does not care.
 *
 * Cost: forward_kinematics() is six branch-free sin_cos() and six DH steps
 * written out by columns (the zeros of the quarter- and half-turn alphas
 * left out, only the 3x4 parts written): about 80 ns at -O2 on this
 * project's machine for all seven frames, ~6x orocos KDL on the same chain;
 * tool_jacobian() adds ~12 ns, FK + Jacobian ~20x KDL's
 * (tests/bench/bench_fk.sh, docs/performance.md "Kinematics"). Nothing
 * allocates. Thread safety: treat a Model as constant after make_model() and
 * share it freely; a Data belongs to one caller at a time.
 */
#ifndef JACO2_KIN_HPP
#define JACO2_KIN_HPP

#include <Eigen/Geometry>

#include <array>
#include <cstddef>

namespace jaco2::kin {

constexpr std::size_t kNumJoints = 6;
/* Point masses of the model: m0..m6 and the hand mH. */
constexpr std::size_t kNumMasses = 8;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
/* Standard gravity (m/s^2). */
constexpr double kStandardGravity_m_s2 = 9.80665;

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/* One row of the classic DH table: the transform from frame i-1 to frame i is
 * Rz(theta_i) * Tz(d_i) * Tx(a_i) * Rx(alpha_i), theta_i the DH joint angle.
 * The row keeps cos and sin of its constant alpha (forward_kinematics()
 * needs them every call) and what kind of turn alpha is: an alpha within
 * 1e-15 of a multiple of pi/2 (the table's pi/2 and pi) is taken as exact,
 * its cos and sin as 0 and +-1, and forward_kinematics() leaves out the
 * products by 0. Its fields are set only through the constructor, so they
 * cannot disagree. */
class DhRow {
public:
    /* kQuarter: cos alpha = 0, sin alpha = +-1; kHalf: sin alpha = 0,
     * cos alpha = +-1 (a half turn or none); kGeneral: any other alpha. */
    enum class Turn { kGeneral, kQuarter, kHalf };
    DhRow() = default;
    DhRow(double alpha_rad, double a_m, double d_m);
    double alpha_rad() const { return alpha_rad_; }
    double a_m() const { return a_m_; }
    double d_m() const { return d_m_; }
    double cos_alpha() const { return cos_alpha_; }
    double sin_alpha() const { return sin_alpha_; }
    Turn turn() const { return turn_; }

private:
    double alpha_rad_ = 0.0;
    double a_m_ = 0.0;
    double d_m_ = 0.0;
    double cos_alpha_ = 1.0;
    double sin_alpha_ = 0.0;
    Turn turn_ = Turn::kHalf;
};

/* q_dh = sign * q_arm + offset (and q_arm = sign * (q_dh - offset), sign is
 * +1 or -1). This is the seed's table "transformation from DH algorithm to
 * JACO2 physical angles", solved for the DH angle. */
struct AngleMap {
    double sign;
    double offset_rad;
};

/* Software position limits and the speed cap of one joint, in the arm's own
 * angles (degrees, as the seed gives them). */
struct JointLimits {
    double min_deg;
    double max_deg;
    double speed_cap_deg_s;
};

/* Position limits and speed cap of a finger. The seed gives the travel both
 * as 0..18.9 mm and 0..6800 degrees of the finger's motor, and the speed as
 * 30 mm/s; the cap is the nodes' 1798 rpm of the finger motor, the largest
 * whole rpm not above 30 mm/s (29.98 mm/s; docs/decisions.md, docs/arm.md). */
struct FingerLimits {
    double min_mm;
    double max_mm;
    double speed_cap_mm_s;
    double motor_deg_per_mm;
};

/* A lumped mass, rigid with DH frame `frame` (0..6), at p_FC (metres, in that
 * frame). */
struct PointMass {
    const char *name;
    double mass_kg;
    std::size_t frame;
    Eigen::Vector3d p_FC_m;
};

/* The constant description of the arm. make_model() returns the seed's arm;
 * a caller may change g_B_m_s2 (an arm mounted on a wall or upside down)
 * before use, nothing else needs to change. */
struct Model {
    /* The seed's lengths (metres). */
    double D1_m, D2_m, D3_m, D4_m, D5_m, D6_m, e2_m;
    /* The wrist angle aa (30 degrees) and the derived offsets along the wrist
     * axes: d4b = D3 + sa/s2a*D4, d5b = sa/s2a*(D4 + D5), d6b = sa/s2a*D5 + D6. */
    double aa_rad, d4b_m, d5b_m, d6b_m;
    /* Distance from joint 6 to the hand's centre of mass (seed: ~8.5 cm). */
    double hand_com_from_joint6_m;
    std::array<DhRow, kNumJoints> dh;
    std::array<AngleMap, kNumJoints> angle_map;
    std::array<JointLimits, kNumJoints> limits;
    /* The three fingers share one set of limits. */
    FingerLimits finger;
    /* m0 (base), m1..m6 (the modules, one actuator each), mH (the hand). */
    std::array<PointMass, kNumMasses> masses;
    /* Gravity in the base frame (m/s^2); default (0, 0, -9.80665). */
    Eigen::Vector3d g_B_m_s2;
};

/* The per-call workspace. Fields are valid after the call named beside them
 * (each of the later calls needs forward_kinematics() of the same q first).
 * The constructor sets every pose to the identity: forward_kinematics()
 * writes only their 3x4 parts, the last row 0 0 0 1 stays. */
struct Data {
    Data();
    Vector6d q_arm_rad;                        /* forward_kinematics() */
    Vector6d q_dh_rad;                         /* forward_kinematics() */
    /* X_Bi[i]: pose of DH frame i in B, i = 0..6 (X_Bi[0] is the identity). */
    std::array<Eigen::Isometry3d, kNumJoints + 1> X_Bi; /* forward_kinematics() */
    Eigen::Isometry3d X_BT;                    /* forward_kinematics() */
    /* Geometric Jacobian of the tool frame, expressed in B: rows 0..2 the
     * linear velocity of T's origin, rows 3..5 the angular velocity of T;
     * column j for the arm's joint j+1 (d/dq_arm). */
    Matrix6d J_BT;                             /* tool_jacobian() */
    /* Generalized gravity force dV/dq_arm (N.m): the torque each actuator
     * must produce, in its own positive direction, to hold the pose still. */
    Vector6d tau_g_Nm;                         /* gravity_torques() */
    /* What joint i+1's accelerometer reads at rest (m/s^2): the specific
     * force -g, expressed in the joint's actuator frame A (see
     * actuator_rotation_B()). */
    std::array<Eigen::Vector3d, kNumJoints> accel_at_rest_m_s2; /* accelerometers_at_rest() */
};

/* The seed's arm. */
Model make_model();

/* ---- The conversion between the arm's angles and DH angles (ONE place) ---- */

/* DH angles (rad) of the arm's own angles (rad). */
Vector6d dh_from_arm(const Model &model, const Vector6d &q_arm_rad);
/* The arm's own angles (rad) of DH angles (rad). Exact inverse of dh_from_arm. */
Vector6d arm_from_dh(const Model &model, const Vector6d &q_dh_rad);

/* Degrees <-> radians, element-wise. */
Vector6d rad_from_deg(const Vector6d &q_deg);
Vector6d deg_from_rad(const Vector6d &q_rad);

/* Index (0..5) of the first joint whose angle (the arm's own, degrees) lies
 * outside its software limits, or -1 if all are within. NaN is outside. */
int first_joint_outside_limits(const Model &model, const Vector6d &q_arm_deg);

/* ---- Algorithms ---- */

/* Fills data.q_arm_rad, q_dh_rad, X_Bi[0..6] and X_BT for the arm's own
 * angles q_arm_rad. */
void forward_kinematics(const Model &model, Data &data, const Vector6d &q_arm_rad);

/* Fills data.J_BT from data.X_Bi. Precondition: forward_kinematics(). */
void tool_jacobian(const Model &model, Data &data);

/* Fills data.tau_g_Nm from data.X_Bi and model.masses/g_B_m_s2.
 * Precondition: forward_kinematics(). */
void gravity_torques(const Model &model, Data &data);

/* Moment (N.m, in B) of the weight of everything joint j+1 (j = 0..5) carries,
 * about the origin of frame j (a point on that joint's axis). Its component
 * along the joint's axis is -tau_g(j); the rest bends the actuator (the
 * seed's "perpendicular torques"). Precondition: forward_kinematics(). */
Eigen::Vector3d gravity_moment_B(const Model &model, const Data &data, std::size_t j);

/* Orientation in B of the actuator frame A of joint j+1 (j = 0..5), the frame
 * its accelerometer reads in (firmware/include/fw_accel.h): fixed to the
 * actuator's housing, i.e. to link j (DH frame j), with z_A along the
 * joint's axis pointing so that the joint's positive rotation is
 * counter-clockwise about it (z_A = sign * z_j), x_A = x_j, y_A = z_A x x_A.
 * So A = DH frame j for joints 2..6 and DH frame 0 turned by pi about x for
 * joint 1 (Q1 = -q1 DH). Precondition: forward_kinematics(). */
Eigen::Matrix3d actuator_rotation_B(const Model &model, const Data &data, std::size_t j);

/* Fills data.accel_at_rest_m_s2 (arm at rest: the accelerometers see only
 * gravity). Precondition: forward_kinematics(). */
void accelerometers_at_rest(const Model &model, Data &data);

/* Position of mass k (0..kNumMasses-1) in B. Precondition: forward_kinematics(). */
Eigen::Vector3d mass_position_B(const Model &model, const Data &data, std::size_t k);

/* Potential energy of the arm in gravity (J), V = -sum m_k g_B . p_BCk.
 * Precondition: forward_kinematics(). */
double potential_energy_J(const Model &model, const Data &data);

/* sin(x) and cos(x) at once: a reduction by pi/2 in three parts and Taylor
 * series on [-pi/4, pi/4], within 2 ulp of std::sin and std::cos for
 * |x| < 1e5 (tests/host/test_kin.cpp), the C library's beyond. Below 1e5 it
 * has no branch and calls nothing (the quadrant selects by bit masks), so
 * forward_kinematics() runs its six side by side. */
void sin_cos(double x, double &s, double &c);

/* The classic DH transform of one row for the DH joint angle theta. */
Eigen::Isometry3d dh_transform(const DhRow &row, double theta_rad);

} // namespace jaco2::kin

#endif /* JACO2_KIN_HPP */
