/*
 * jaco2_kin.cpp -- the seed's JACO2 model and its kinematics and statics.
 * Derivations and the choices behind the numbers: docs/kinematics.md.
 */
#include "jaco2_kin.hpp"

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "jaco2_arm.h"

namespace jaco2::kin {

/* The arm's model written out as one table (DH rows, frames, masses), in
 * the order of docs/kinematics.md: long, as a table is. */
Model make_model()
{
    Model m{};
    /* Seed, "Robot length values (meters)" (jaco2_arm.h, docs/arm.md). */
    m.D1_m = JACO2_D1_M;  /* base to elbow (base to shoulder axis) */
    m.D2_m = JACO2_D2_M;  /* arm length */
    m.D3_m = JACO2_D3_M;  /* front arm length */
    m.D4_m = JACO2_D4_M;  /* first wrist length */
    m.D5_m = JACO2_D5_M;  /* second wrist length */
    m.D6_m = JACO2_D6_M;  /* wrist to centre of the hand */
    m.e2_m = JACO2_E2_M;  /* joint 3-4 lateral offset */

    /* Seed, "Alternate parameters" (the generator computes them). */
    m.aa_rad = JACO2_WRIST_ANGLE_DEG * kDegToRad;
    m.d4b_m = JACO2_D4B_M;
    m.d5b_m = JACO2_D5B_M;
    m.d6b_m = JACO2_D6B_M;
    m.hand_com_from_joint6_m = JACO2_HAND_COM_FROM_J6_M;

    /* Seed, "Classic DH parameters", read as classic (distal) DH (alpha_i,
     * a_i in the columns the seed heads alpha(i-1), a(i-1)); rows 4 and 5
     * print alpha = 2*pi, it is 2*aa = 60 degrees (docs/decisions.md). The
     * rows and the angle conversion are jaco2_arm.h's. The seed's conversion
     * Q(JACO2) = sign * Q(DH) + offset, solved for the DH angle (sign is +-1):
     * q_dh = sign * q_arm - sign * offset. */
    static const double kAlpha[] = JACO2_DH_ALPHA_RAD_BY_JOINT;
    static const double kA[] = JACO2_DH_A_M_BY_JOINT;
    static const double kD[] = JACO2_DH_D_M_BY_JOINT;
    static const double kSign[] = JACO2_ANGLE_SIGN_BY_JOINT;
    static const double kOffset_deg[] = JACO2_ANGLE_OFFSET_DEG_BY_JOINT;
    for (std::size_t j = 0; j < kNumJoints; ++j) {
        m.dh[j] = DhRow(kAlpha[j], kA[j], kD[j]);
        m.angle_map[j] = {kSign[j], -kSign[j] * kOffset_deg[j] * kDegToRad};
    }

    /* Seed: software position limits and "Maximum Command/sec" (big actuators
     * 1-3: 36 deg/s, small actuators 4-6: 48 deg/s). */
    static const int32_t kMin_mdeg[] = JACO2_POS_MIN_MDEG_BY_NODE;
    static const int32_t kMax_mdeg[] = JACO2_POS_MAX_MDEG_BY_NODE;
    for (std::size_t j = 0; j < 6; ++j)
        m.limits[j] = {kMin_mdeg[j] / 1000.0, kMax_mdeg[j] / 1000.0,
                       j < 3 ? JACO2_BIG_SPEED_CAP_DEG_S : JACO2_SMALL_SPEED_CAP_DEG_S};

    /* Seed: "Software position limitations of fingers" and the fingers'
     * "Maximum Command/sec". */
    const double deg_per_mm = JACO2_FINGER_TRAVEL_DEG / JACO2_FINGER_TRAVEL_MM;
    m.finger = {JACO2_FINGER_POS_MIN_MDEG / 1000.0, JACO2_FINGER_TRAVEL_MM,
                JACO2_FINGER_SPEED_CAP_DEG_S / deg_per_mm, deg_per_mm};

    /* Seed, "Inertial parameters". Each module i is lumped at the centre of
     * its actuator, on joint i's axis (docs/kinematics.md, "Masses"):
     *   W1 on joint 1's axis inside the base,
     *   W2 = origin of frame 1 (shoulder),
     *   W3 = origin of frame 3 (elbow: where the forearm axis meets joint 3's),
     *   W4 on the forearm axis, D3 from the elbow,
     *   W5 on joint 5's axis, sa/s2a*D4 from the origin of frame 4,
     *   W6 on joint 6's axis, sa/s2a*D5 from the origin of frame 5,
     *   the hand's centre of mass 8.5 cm beyond W6 along joint 6's axis. */
    const double w = JACO2_WRIST_SA_S2A;
    m.masses = {{
        {"m0", JACO2_M0_KG, 0, Eigen::Vector3d(0.0, 0.0, 0.5 * m.D1_m)},
        {"m1", JACO2_M1_KG, 0, Eigen::Vector3d(0.0, 0.0, 0.5 * m.D1_m)},
        {"m2", JACO2_M2_KG, 1, Eigen::Vector3d(0.0, 0.0, 0.0)},
        {"m3", JACO2_M3_KG, 3, Eigen::Vector3d(0.0, 0.0, 0.0)},
        {"m4", JACO2_M4_KG, 3, Eigen::Vector3d(0.0, 0.0, -m.D3_m)},
        {"m5", JACO2_M5_KG, 4, Eigen::Vector3d(0.0, 0.0, -w * m.D4_m)},
        {"m6", JACO2_M6_KG, 5, Eigen::Vector3d(0.0, 0.0, -w * m.D5_m)},
        {"mH", JACO2_MH_KG, 6, Eigen::Vector3d(0.0, 0.0, -(m.D6_m - m.hand_com_from_joint6_m))},
    }};

    m.g_B_m_s2 = Eigen::Vector3d(0.0, 0.0, -kStandardGravity_m_s2);
    return m;
}

Vector6d dh_from_arm(const Model &model, const Vector6d &q_arm_rad)
{
    Vector6d q;
    for (Eigen::Index i = 0; i < 6; ++i) {
        const AngleMap &am = model.angle_map[static_cast<std::size_t>(i)];
        q(i) = am.sign * q_arm_rad(i) + am.offset_rad;
    }
    return q;
}

Vector6d arm_from_dh(const Model &model, const Vector6d &q_dh_rad)
{
    Vector6d q;
    for (Eigen::Index i = 0; i < 6; ++i) {
        const AngleMap &am = model.angle_map[static_cast<std::size_t>(i)];
        q(i) = am.sign * (q_dh_rad(i) - am.offset_rad);
    }
    return q;
}

Vector6d rad_from_deg(const Vector6d &q_deg) { return q_deg * kDegToRad; }

Vector6d deg_from_rad(const Vector6d &q_rad) { return q_rad * kRadToDeg; }

int first_joint_outside_limits(const Model &model, const Vector6d &q_arm_deg)
{
    for (Eigen::Index i = 0; i < 6; ++i) {
        const JointLimits &l = model.limits[static_cast<std::size_t>(i)];
        /* Written so that NaN fails the test. */
        if (!(q_arm_deg(i) >= l.min_deg && q_arm_deg(i) <= l.max_deg)) {
            return static_cast<int>(i);
        }
    }
    return -1;
}

namespace {
/* pi/2 in three parts (33, 33 and 53 significant bits): k * kPio2Hi and
 * k * kPio2Mid are exact for |k| < 2^20, so x - k * pi/2 keeps its precision
 * (Cody and Waite's reduction). */
constexpr double kPio2Hi = 1.5707963267341256;
constexpr double kPio2Mid = 6.077100506303966e-11;
constexpr double kPio2Lo = 2.0222662487959506e-21;
constexpr double kTwoOverPi = 0.6366197723675814;
/* Beyond this the reduction above loses digits: the C library takes over. */
constexpr double kReduceMax = 1.0e5;
/* 1.5 * 2^52. Adding it to a double below 2^51 in magnitude rounds that to
 * a whole number k (to nearest, ties to even: what nearbyint() does in the
 * default rounding mode) and leaves k + 2^51 in the low bits of the sum's
 * mantissa, so the low two bits are k mod 4. */
constexpr double kRoundShift = 6755399441055744.0;
static_assert(FLT_EVAL_METHOD == 0, "sin_cos() rounds by adding kRoundShift: doubles must be "
                                    "evaluated as doubles (not x87 extended precision)");
/* |cos alpha| or |sin alpha| below this: alpha is taken as an exact multiple
 * of a quarter turn (pi/2 and pi are not doubles; their cosine and sine come
 * out as 6e-17 and 1.2e-16). Treating them as 0 moves a frame by less than
 * 1e-15 of its size. */
constexpr double kExactTurn = 1.0e-15;

std::uint64_t bits_of(double x)
{
    std::uint64_t b;
    std::memcpy(&b, &x, sizeof b);
    return b;
}

double double_of(std::uint64_t b)
{
    double x;
    std::memcpy(&x, &b, sizeof x);
    return x;
}

/* sin_cos() for |x| < kReduceMax: no branch and no library call, so the six
 * of one pose run side by side in the processor. */
inline void sin_cos_reduced(double x, double &s, double &c)
{
    const double t = x * kTwoOverPi + kRoundShift;
    const double k = t - kRoundShift;
    const std::uint64_t q = bits_of(t); /* low two bits: the quadrant k mod 4 */
    const double r = ((x - k * kPio2Hi) - k * kPio2Mid) - k * kPio2Lo;
    const double r2 = r * r;
    /* Taylor series on |r| <= pi/4: the first term left out is below
     * 5e-17 for sin (r^17/17!) and 3e-18 for cos (r^18/18!). */
    const double ps =
        -1.0 / 6.0 +
        r2 * (1.0 / 120.0 +
              r2 * (-1.0 / 5040.0 +
                    r2 * (1.0 / 362880.0 +
                          r2 * (-1.0 / 39916800.0 +
                                r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0))))));
    const double pc =
        1.0 / 24.0 +
        r2 * (-1.0 / 720.0 +
              r2 * (1.0 / 40320.0 +
                    r2 * (-1.0 / 3628800.0 +
                          r2 * (1.0 / 479001600.0 +
                                r2 * (-1.0 / 87178291200.0 + r2 * (1.0 / 20922789888000.0))))));
    const double sr = r + r * r2 * ps;
    const double cr = (1.0 - 0.5 * r2) + r2 * r2 * pc;
    /* Quadrants 0..3: (sin, cos) = (sr, cr), (cr, -sr), (-sr, -cr), (-cr, sr):
     * swap the two in odd quadrants (a mask), then set the sign bits. */
    const std::uint64_t odd = std::uint64_t{0} - (q & 1U);
    const std::uint64_t bs = bits_of(sr), bc = bits_of(cr);
    s = double_of(((bs & ~odd) | (bc & odd)) ^ ((q & 2U) << 62));
    c = double_of(((bc & ~odd) | (bs & odd)) ^ (((q + 1U) & 2U) << 62));
}

/* sin and cos of the six DH angles; the library's for an angle outside the
 * reduction's range (and NaN), which the first loop computed wrongly. */
void sin_cos6(const Vector6d &th, double s[kNumJoints], double c[kNumJoints])
{
    for (std::size_t i = 0; i < kNumJoints; ++i) {
        sin_cos_reduced(th(static_cast<Eigen::Index>(i)), s[i], c[i]);
    }
    for (std::size_t i = 0; i < kNumJoints; ++i) {
        const double x = th(static_cast<Eigen::Index>(i));
        if (!(std::fabs(x) < kReduceMax)) {
            s[i] = std::sin(x);
            c[i] = std::cos(x);
        }
    }
}

/* A 3-vector as three named doubles: the helpers below are written out
 * component by component, so that the compiler keeps every value of the
 * chain in a register (arrays and loops over 3 stayed in memory at -O2). */
struct V3 {
    double x, y, z;
};

/* a u + b v */
inline V3 comb(double a, const V3 &u, double b, const V3 &v)
{
    return {a * u.x + b * v.x, a * u.y + b * v.y, a * u.z + b * v.z};
}

inline V3 scale(double a, const V3 &u) { return {a * u.x, a * u.y, a * u.z}; }

/* p + a u + b v */
inline V3 add_comb(const V3 &p, double a, const V3 &u, double b, const V3 &v)
{
    return {p.x + a * u.x + b * v.x, p.y + a * u.y + b * v.y, p.z + a * u.z + b * v.z};
}

/* The 3x4 part of a pose: the columns x, y, z of its rotation and its
 * origin p. */
struct Frame34 {
    V3 x, y, z, p;
};

/* Writes f into X's 3x4 part (Eigen stores the 4x4 matrix by columns); the
 * last row, 0 0 0 1, is Data's constructor's and never changes. */
inline void store(const Frame34 &f, Eigen::Isometry3d &X)
{
    double *m = X.data();
    m[0] = f.x.x, m[1] = f.x.y, m[2] = f.x.z;
    m[4] = f.y.x, m[5] = f.y.y, m[6] = f.y.z;
    m[8] = f.z.x, m[9] = f.z.y, m[10] = f.z.z;
    m[12] = f.p.x, m[13] = f.p.y, m[14] = f.p.z;
}

/* Frame 1 in frame 0: Rz(theta) Tz(d) Tx(a) Rx(alpha) multiplied out,
 * theta given by its sine st and cosine ct. */
inline Frame34 dh_first(const DhRow &row, double st, double ct)
{
    const double ca = row.cos_alpha(), sa = row.sin_alpha();
    return Frame34{{ct, st, 0.0},
                   {-st * ca, ct * ca, sa},
                   {st * sa, -ct * sa, ca},
                   {row.a_m() * ct, row.a_m() * st, row.d_m()}};
}

/* Frame i from frame i-1 (f): f * Rz(theta) Tz(d) Tx(a) Rx(alpha) by
 * columns, without the zeros and ones of a 4x4 product:
 *   x' = ct x + st y,   u = ct y - st x          (Rz(theta))
 *   p' = p + d z + a x'                          (Tz(d), Tx(a))
 *   y' = ca u + sa z,   z' = ca z - sa u         (Rx(alpha))
 * and with alpha a quarter turn (ca = 0, sa = +-1) y' = sa z, z' = -sa u,
 * a half turn or none (sa = 0, ca = +-1) y' = ca u, z' = ca z: 18 or 24
 * multiplications for the rotation and 6 for the origin, against 27 + 9 of
 * the product of two general poses (and those of building the DH transform).
 * The row's turn() is the same at every call: its branch is predicted. */
inline Frame34 dh_step(const Frame34 &f, const DhRow &row, double st, double ct)
{
    Frame34 n;
    n.x = comb(ct, f.x, st, f.y);
    const V3 u = comb(ct, f.y, -st, f.x);
    n.p = add_comb(f.p, row.d_m(), f.z, row.a_m(), n.x);
    const double ca = row.cos_alpha(), sa = row.sin_alpha();
    switch (row.turn()) {
    case DhRow::Turn::kQuarter:
        n.y = scale(sa, f.z);
        n.z = scale(-sa, u);
        break;
    case DhRow::Turn::kHalf:
        n.y = scale(ca, u);
        n.z = scale(ca, f.z);
        break;
    case DhRow::Turn::kGeneral:
    default:
        n.y = comb(ca, u, sa, f.z);
        n.z = comb(ca, f.z, -sa, u);
        break;
    }
    return n;
}

const Frame34 kIdentity34{{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}};

} // namespace

void sin_cos(double x, double &s, double &c)
{
    if (!(std::fabs(x) < kReduceMax)) { /* and NaN */
        s = std::sin(x);
        c = std::cos(x);
        return;
    }
    sin_cos_reduced(x, s, c);
}

DhRow::DhRow(double alpha_rad, double a_m, double d_m)
    : alpha_rad_(alpha_rad), a_m_(a_m), d_m_(d_m), cos_alpha_(std::cos(alpha_rad)),
      sin_alpha_(std::sin(alpha_rad)), turn_(Turn::kGeneral)
{
    if (std::fabs(cos_alpha_) < kExactTurn) {
        cos_alpha_ = 0.0;
        sin_alpha_ = sin_alpha_ > 0.0 ? 1.0 : -1.0;
        turn_ = Turn::kQuarter;
    } else if (std::fabs(sin_alpha_) < kExactTurn) {
        sin_alpha_ = 0.0;
        cos_alpha_ = cos_alpha_ > 0.0 ? 1.0 : -1.0;
        turn_ = Turn::kHalf;
    }
}

Eigen::Isometry3d dh_transform(const DhRow &row, double theta_rad)
{
    double st, ct;
    sin_cos(theta_rad, st, ct);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    store(dh_first(row, st, ct), X);
    return X;
}

Data::Data()
{
    q_arm_rad.setZero();
    q_dh_rad.setZero();
    for (Eigen::Isometry3d &X : X_Bi) {
        X.setIdentity();
    }
    X_BT.setIdentity();
    J_BT.setZero();
    tau_g_Nm.setZero();
    for (Eigen::Vector3d &a : accel_at_rest_m_s2) {
        a.setZero();
    }
}

void forward_kinematics(const Model &model, Data &data, const Vector6d &q_arm_rad)
{
    data.q_arm_rad = q_arm_rad;
    data.q_dh_rad = dh_from_arm(model, q_arm_rad);
    /* One sin_cos per joint, all six first (they do not depend on each
     * other), then the chain; only the 3x4 parts are written. */
    double s[kNumJoints], c[kNumJoints];
    sin_cos6(data.q_dh_rad, s, c);
    store(kIdentity34, data.X_Bi[0]);
    Frame34 f = dh_first(model.dh[0], s[0], c[0]);
    store(f, data.X_Bi[1]);
    for (std::size_t i = 1; i < kNumJoints; ++i) {
        f = dh_step(f, model.dh[i], s[i], c[i]);
        store(f, data.X_Bi[i + 1]);
    }
    store(f, data.X_BT);
}

void tool_jacobian(const Model &model, Data &data)
{
    const Eigen::Vector3d p_BT = data.X_BT.translation();
    for (std::size_t j = 0; j < kNumJoints; ++j) {
        /* Joint j+1 turns about the z axis of frame j, in its own positive
         * direction sign * z. */
        const Eigen::Vector3d axis_B =
            model.angle_map[j].sign * data.X_Bi[j].linear().col(2);
        const Eigen::Vector3d p_Bj = data.X_Bi[j].translation();
        const Eigen::Index c = static_cast<Eigen::Index>(j);
        data.J_BT.block<3, 1>(0, c) = axis_B.cross(p_BT - p_Bj);
        data.J_BT.block<3, 1>(3, c) = axis_B;
    }
}

Eigen::Vector3d mass_position_B(const Model &model, const Data &data, std::size_t k)
{
    const PointMass &pm = model.masses[k];
    return data.X_Bi[pm.frame] * pm.p_FC_m;
}

void gravity_torques(const Model &model, Data &data)
{
    /* dV/dq_j = -sum over the masses moved by joint j+1 of
     *           m_k g_B . (axis_j x (p_BCk - p_Bj)). */
    for (std::size_t j = 0; j < kNumJoints; ++j) {
        const Eigen::Vector3d axis_B =
            model.angle_map[j].sign * data.X_Bi[j].linear().col(2);
        const Eigen::Vector3d p_Bj = data.X_Bi[j].translation();
        double tau = 0.0;
        for (std::size_t k = 0; k < kNumMasses; ++k) {
            /* A mass rigid with frame f moves with joints 1..f. */
            if (model.masses[k].frame <= j) {
                continue;
            }
            const Eigen::Vector3d r = mass_position_B(model, data, k) - p_Bj;
            tau -= model.masses[k].mass_kg * model.g_B_m_s2.dot(axis_B.cross(r));
        }
        data.tau_g_Nm(static_cast<Eigen::Index>(j)) = tau;
    }
}

Eigen::Vector3d gravity_moment_B(const Model &model, const Data &data, std::size_t j)
{
    const Eigen::Vector3d p_Bj = data.X_Bi[j].translation();
    Eigen::Vector3d M = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < kNumMasses; ++k) {
        if (model.masses[k].frame <= j) {
            continue;
        }
        M += (mass_position_B(model, data, k) - p_Bj).cross(model.masses[k].mass_kg * model.g_B_m_s2);
    }
    return M;
}

Eigen::Matrix3d actuator_rotation_B(const Model &model, const Data &data, std::size_t j)
{
    const double s = model.angle_map[j].sign;
    const Eigen::Matrix3d R = data.X_Bi[j].linear();
    Eigen::Matrix3d R_BA;
    R_BA.col(0) = R.col(0);
    R_BA.col(1) = s * R.col(1);
    R_BA.col(2) = s * R.col(2);
    return R_BA;
}

void accelerometers_at_rest(const Model &model, Data &data)
{
    const Eigen::Vector3d f_B = -model.g_B_m_s2;
    for (std::size_t j = 0; j < kNumJoints; ++j) {
        data.accel_at_rest_m_s2[j] = actuator_rotation_B(model, data, j).transpose() * f_B;
    }
}

double potential_energy_J(const Model &model, const Data &data)
{
    double v = 0.0;
    for (std::size_t k = 0; k < kNumMasses; ++k) {
        v -= model.masses[k].mass_kg * model.g_B_m_s2.dot(mass_position_B(model, data, k));
    }
    return v;
}

} // namespace jaco2::kin
