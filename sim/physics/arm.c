/*
 * arm.c -- forward kinematics, gravity, load inertia and accelerometers of
 * the arm (see arm.h; the numbers are explained in docs/simulation.md).
 */
#include "arm.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "jaco2_arm.h"

#define PI 3.14159265358979323846

/* The seed's lengths (m) and masses (kg): jaco2_arm.h, generated from
 * firmware/od/jaco2_arm.py (docs/arm.md). */
#define SEED_D1 JACO2_D1_M
#define SEED_D2 JACO2_D2_M
#define SEED_D3 JACO2_D3_M
#define SEED_D4 JACO2_D4_M
#define SEED_D5 JACO2_D5_M
#define SEED_D6 JACO2_D6_M
#define SEED_E2 JACO2_E2_M
#define SEED_M0 JACO2_M0_KG
#define SEED_M1 JACO2_M1_KG
#define SEED_M2 JACO2_M2_KG
#define SEED_M3 JACO2_M3_KG
#define SEED_M4 JACO2_M4_KG
#define SEED_M5 JACO2_M5_KG
#define SEED_M6 JACO2_M6_KG
#define SEED_MH JACO2_MH_KG
/* "From joint 6 to center of mass of the hand: ~8.5 cm" */
#define SEED_HAND_COM JACO2_HAND_COM_FROM_J6_M

/* Radii of gyration (engineering choice, docs/simulation.md): about a
 * third of each module's housing diameter. */
#define GYR_BIG 0.025
#define GYR_SMALL 0.020
#define GYR_HAND 0.040

static void v3(double v[3], double x, double y, double z)
{
    v[0] = x;
    v[1] = y;
    v[2] = z;
}

void sp_arm_model_default(sp_arm_model_t *m)
{
    memset(m, 0, sizeof *m);
    const double aa = JACO2_WRIST_ANGLE_DEG * PI / 180.0;
    const double ca = cos(aa), sa = sin(aa), s2a = sin(2.0 * aa);
    m->D1 = SEED_D1;
    m->D2 = SEED_D2;
    m->D3 = SEED_D3;
    m->D4 = SEED_D4;
    m->D5 = SEED_D5;
    m->D6 = SEED_D6;
    m->e2 = SEED_E2;
    m->aa = aa;
    const double d4b = SEED_D3 + sa / s2a * SEED_D4;
    const double d5b = sa / s2a * SEED_D4 + sa / s2a * SEED_D5;
    const double d6b = sa / s2a * SEED_D5 + SEED_D6;
    const double alpha[SP_ARM_JOINTS] = {PI / 2.0, PI, PI / 2.0, 2.0 * aa, 2.0 * aa, PI};
    const double a[SP_ARM_JOINTS] = {0.0, SEED_D2, 0.0, 0.0, 0.0, 0.0};
    const double d[SP_ARM_JOINTS] = {SEED_D1, 0.0, -SEED_E2, -d4b, -d5b, -d6b};
    const double sign[SP_ARM_JOINTS] = {-1.0, 1.0, 1.0, 1.0, 1.0, 1.0};
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++) {
        m->alpha[i] = alpha[i];
        m->a[i] = a[i];
        m->d[i] = d[i];
        m->sign[i] = sign[i];
    }
    /* Distances from an axis intersection of the wrist to the actuator
     * centres on either side: the 60-degree bends are isosceles, so
     * J4-O4 = O4-J5 = D4 / (2 cos aa) (= sa/s2a * D4), likewise for D5. */
    const double r4 = SEED_D4 / (2.0 * ca);
    const double r5 = SEED_D5 / (2.0 * ca);

    /* actuator centres J_i, on joint i's axis, in DH frame i-1 (the frame
     * of the link that carries actuator i's housing) */
    v3(m->act_pos_m[0], 0.0, 0.0, SEED_D1 / 2.0); /* in the base, mid-height */
    v3(m->act_pos_m[1], 0.0, 0.0, 0.0);           /* shoulder = O1 */
    v3(m->act_pos_m[2], 0.0, 0.0, -SEED_E2);      /* elbow = O3, where the forearm axis
                                                     meets joint 3's (docs/decisions.md) */
    v3(m->act_pos_m[3], 0.0, 0.0, -SEED_D3);      /* end of the forearm */
    v3(m->act_pos_m[4], 0.0, 0.0, -r4);           /* first wrist bend */
    v3(m->act_pos_m[5], 0.0, 0.0, -r5);           /* second wrist bend */

    /* bodies: module i lumped at the centre J_i of actuator i, rigid with
     * link i-1 (a mass on joint i's axis gives joint i no torque whichever
     * side carries it); the hand 8.5 cm beyond J6 along the tool axis. The
     * same table as the host's kinematics (docs/kinematics.md). */
    const double mass[SP_ARM_BODIES] = {SEED_M1, SEED_M2, SEED_M3, SEED_M4,
                                        SEED_M5, SEED_M6, SEED_MH};
    const double gyr[SP_ARM_BODIES] = {GYR_BIG, GYR_BIG, GYR_BIG, GYR_SMALL,
                                       GYR_SMALL, GYR_SMALL, GYR_HAND};
    for (unsigned b = 0; b < SP_ARM_BODIES; b++) {
        m->mass_kg[b] = mass[b];
        m->gyration_m[b] = gyr[b];
        m->frame[b] = b; /* module b+1 rides on link b; the hand on link 6 */
        if (b < SP_ARM_JOINTS)
            memcpy(m->com_m[b], m->act_pos_m[b], sizeof m->com_m[b]);
    }
    m->frame[SP_ARM_HAND] = 6u;
    v3(m->com_m[SP_ARM_HAND], 0.0, 0.0, -(SEED_D6 - SEED_HAND_COM));
    m->base_mass_kg = SEED_M0;

    /* actuator frames A_i (docs/firmware.md, "actuator frame A"): z_A along
     * joint i's axis with a positive Q_i counter-clockwise about it, i.e.
     * z_A = sign_i * z_(i-1); x_A = x_(i-1); y_A = z_A x x_A. For joints 2-6
     * that is DH frame i-1 itself; for joint 1 (Q1 = -q1) frame 0 turned by
     * pi about x0. Kept as data: a board mounted otherwise is one entry. */
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++)
        for (unsigned r = 0; r < 3; r++)
            for (unsigned c = 0; c < 3; c++)
                m->act_rot[i][r][c] = r != c ? 0.0 : (r == 0u ? 1.0 : sign[i]);
    m->g_m_s2 = SP_ARM_G;
}

void sp_arm_dh_from_arm(const double Q[SP_ARM_JOINTS], double q[SP_ARM_JOINTS])
{
    q[0] = -Q[0];
    q[1] = Q[1] - PI / 2.0;
    q[2] = Q[2] + PI / 2.0;
    q[3] = Q[3];
    q[4] = Q[4] - PI;
    q[5] = Q[5] + PI / 2.0;
}

void sp_arm_arm_from_dh(const double q[SP_ARM_JOINTS], double Q[SP_ARM_JOINTS])
{
    Q[0] = -q[0];
    Q[1] = q[1] + PI / 2.0;
    Q[2] = q[2] - PI / 2.0;
    Q[3] = q[3];
    Q[4] = q[4] + PI;
    Q[5] = q[5] - PI / 2.0;
}

/* ---- small vector algebra -------------------------------------------------- */

static void cross(const double a[3], const double b[3], double c[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    v3(c, x, y, z);
}

static double dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* out = pose applied to a point given in that frame */
static void apply(const sp_arm_pose_t *t, const double v[3], double out[3])
{
    double o[3];
    for (unsigned r = 0; r < 3; r++)
        o[r] = t->r[r][0] * v[0] + t->r[r][1] * v[1] + t->r[r][2] * v[2] + t->p[r];
    memcpy(out, o, sizeof o);
}

static bool all_finite(const double *v, unsigned n)
{
    for (unsigned k = 0; k < n; k++)
        if (!isfinite(v[k]))
            return false;
    return true;
}

/* ---- kinematics -------------------------------------------------------------- */

static void fk_frames(const sp_arm_model_t *m, const double Q[SP_ARM_JOINTS],
                      sp_arm_pose_t f[SP_ARM_JOINTS + 1])
{
    double q[SP_ARM_JOINTS];
    sp_arm_dh_from_arm(Q, q);
    memset(&f[0], 0, sizeof f[0]);
    f[0].r[0][0] = f[0].r[1][1] = f[0].r[2][2] = 1.0;
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++) {
        /* local transform Rz(q) Tz(d) Tx(a) Rx(alpha):
         *   [ct -st*ca  st*sa  a*ct]
         *   [st  ct*ca -ct*sa  a*st]
         *   [0   sa     ca     d   ] */
        const double ct = cos(q[i]), st = sin(q[i]);
        const double ca = cos(m->alpha[i]), sa = sin(m->alpha[i]);
        const double l[3][3] = {{ct, -st * ca, st * sa}, {st, ct * ca, -ct * sa}, {0.0, sa, ca}};
        const double lp[3] = {m->a[i] * ct, m->a[i] * st, m->d[i]};
        const sp_arm_pose_t *p = &f[i];
        sp_arm_pose_t *n = &f[i + 1];
        for (unsigned r = 0; r < 3; r++) {
            for (unsigned c = 0; c < 3; c++)
                n->r[r][c] = p->r[r][0] * l[0][c] + p->r[r][1] * l[1][c] + p->r[r][2] * l[2][c];
            n->p[r] = p->r[r][0] * lp[0] + p->r[r][1] * lp[1] + p->r[r][2] * lp[2] + p->p[r];
        }
    }
}

sp_err_t sp_arm_fk(const sp_arm_model_t *m, const double Q[SP_ARM_JOINTS],
                   sp_arm_pose_t frames[SP_ARM_JOINTS + 1])
{
    if (m == NULL || Q == NULL || frames == NULL)
        return SP_ERR_NULL;
    if (!all_finite(Q, SP_ARM_JOINTS))
        return SP_ERR_NOT_FINITE;
    fk_frames(m, Q, frames);
    return SP_OK;
}

static void zaxis(const sp_arm_pose_t *f, double z[3]) { v3(z, f->r[0][2], f->r[1][2], f->r[2][2]); }

/* The outward pass over the chain and the inward pass of the loads, as one
 * recursion (docs/simulation.md): one piece, as the two passes share their
 * frames. */
sp_err_t sp_arm_eval(const sp_arm_model_t *m, const double Q[SP_ARM_JOINTS],
                     const double vel[SP_ARM_JOINTS], const double acc[SP_ARM_JOINTS],
                     sp_arm_state_t *s)
{
    if (m == NULL || Q == NULL || s == NULL)
        return SP_ERR_NULL;
    if (!all_finite(Q, SP_ARM_JOINTS) || (vel != NULL && !all_finite(vel, SP_ARM_JOINTS)) ||
        (acc != NULL && !all_finite(acc, SP_ARM_JOINTS)))
        return SP_ERR_NOT_FINITE;
    fk_frames(m, Q, s->frame);

    /* centres of mass, potential energy (the base's m0 at the height of
     * actuator 1 included: a constant, so that V is the whole arm's) */
    s->potential_J = m->base_mass_kg * m->g_m_s2 * m->act_pos_m[0][2];
    for (unsigned b = 0; b < SP_ARM_BODIES; b++) {
        apply(&s->frame[m->frame[b]], m->com_m[b], s->com_m[b]);
        s->potential_J += m->mass_kg[b] * m->g_m_s2 * s->com_m[b][2];
    }

    /* gravity torque and load inertia of joint i (about z_(i-1) through
     * O_(i-1)), from every body distal to it */
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++) {
        double z[3];
        zaxis(&s->frame[i], z);
        const double *o = s->frame[i].p;
        double tau = 0.0, inertia = 0.0;
        for (unsigned b = 0; b < SP_ARM_BODIES; b++) {
            if (m->frame[b] < i + 1u)
                continue;
            double r[3] = {s->com_m[b][0] - o[0], s->com_m[b][1] - o[1], s->com_m[b][2] - o[2]};
            const double fg[3] = {0.0, 0.0, -m->mass_kg[b] * m->g_m_s2};
            double t[3];
            cross(r, fg, t);
            tau += dot(t, z);
            const double along = dot(r, z);
            double perp2 = dot(r, r) - along * along;
            if (perp2 < 0.0)
                perp2 = 0.0;
            inertia += m->mass_kg[b] * (perp2 + m->gyration_m[b] * m->gyration_m[b]);
        }
        s->gravity_Nm[i] = m->sign[i] * tau;
        s->inertia_kgm2[i] = inertia;
    }

    /* accelerometers: angular velocity / acceleration of each link and the
     * acceleration of each frame origin, propagated from the base; the
     * accelerometer of joint i rides on link i-1 at J_i */
    double w[3] = {0.0, 0.0, 0.0}, al[3] = {0.0, 0.0, 0.0}, ao[3] = {0.0, 0.0, 0.0};
    for (unsigned i = 0; i < SP_ARM_JOINTS; i++) {
        /* the sensor of joint i+1, on link i (w, al, ao are link i's) */
        double jp[3];
        apply(&s->frame[i], m->act_pos_m[i], jp);
        memcpy(s->act_pos_m[i], jp, sizeof jp);
        const double rj[3] = {jp[0] - s->frame[i].p[0], jp[1] - s->frame[i].p[1],
                              jp[2] - s->frame[i].p[2]};
        double aj[3], wj[3], wwj[3];
        cross(al, rj, aj);
        cross(w, rj, wj);
        cross(w, wj, wwj);
        /* specific force = acceleration - gravity, gravity = (0, 0, -g) */
        const double f[3] = {ao[0] + aj[0] + wwj[0], ao[1] + aj[1] + wwj[1],
                             ao[2] + aj[2] + wwj[2] + m->g_m_s2};
        double ra[3][3];
        sp_arm_actuator_rot(m, s, i, ra);
        for (unsigned c = 0; c < 3; c++)
            s->accel_m_s2[i][c] = ra[0][c] * f[0] + ra[1][c] * f[1] + ra[2][c] * f[2];

        /* joint i+1 turns link i+1 about z_i through O_i */
        const double qd = vel != NULL ? m->sign[i] * vel[i] : 0.0;
        const double qdd = acc != NULL ? m->sign[i] * acc[i] : 0.0;
        double z[3], t[3];
        zaxis(&s->frame[i], z);
        cross(w, z, t); /* w_i x z_i */
        for (unsigned k = 0; k < 3; k++) {
            al[k] += qdd * z[k] + qd * t[k];
            w[k] += qd * z[k];
        }
        /* origin O_(i+1), a point of link i+1 */
        const double r[3] = {s->frame[i + 1].p[0] - s->frame[i].p[0],
                             s->frame[i + 1].p[1] - s->frame[i].p[1],
                             s->frame[i + 1].p[2] - s->frame[i].p[2]};
        double ar[3], wr[3], wwr[3];
        cross(al, r, ar);
        cross(w, r, wr);
        cross(w, wr, wwr);
        for (unsigned k = 0; k < 3; k++)
            ao[k] += ar[k] + wwr[k];
    }
    return SP_OK;
}

void sp_arm_actuator_rot(const sp_arm_model_t *m, const sp_arm_state_t *s, unsigned i,
                         double r[3][3])
{
    const sp_arm_pose_t *f = &s->frame[i];
    for (unsigned a = 0; a < 3; a++)
        for (unsigned c = 0; c < 3; c++)
            r[a][c] = f->r[a][0] * m->act_rot[i][0][c] + f->r[a][1] * m->act_rot[i][1][c] +
                      f->r[a][2] * m->act_rot[i][2][c];
}
