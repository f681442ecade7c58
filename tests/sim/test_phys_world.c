/*
 * test_phys_world.c -- the whole simulated arm stepped together: it holds
 * still where gravity has no moment, falls where it has, its torque
 * sensors read gravity plus their offsets, and it is deterministic.
 */
#include <math.h>
#include <string.h>

#include "world.h"
#include "unit.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

static void deg6(double out[6], const double in[6])
{
    for (int i = 0; i < 6; i++)
        out[i] = in[i] * DEG;
}

/* The test's stand-in for the firmware: a PD loop per joint toward hold[]
 * with the current clamped at each type's cap. */
static void hold_pd(sp_world_t *w, const double hold[6])
{
    for (unsigned j = 1; j <= 6; j++) {
        sp_plant_t *pl = sp_world_plant(w, j);
        double kp = j <= 3 ? 60.0 : 20.0, kd = j <= 3 ? 8.0 : 2.0;
        double c = kp * (hold[j - 1] - pl->pos_rad) - kd * pl->vel_rad_s;
        if (c > pl->p.current_cap_A)
            c = pl->p.current_cap_A;
        if (c < -pl->p.current_cap_A)
            c = -pl->p.current_cap_A;
        sp_plant_set_current(pl, c);
    }
}

START_TEST(reset_pose_holds_still_unpowered)
{
    const double r[6] = {180, 180, 180, 180, 180, 180};
    double q[6];
    deg6(q, r);
    static sp_world_t w;
    ck_assert_int_eq(sp_world_init(&w, q, NULL, 25.0, 7u), SP_OK);
    for (int n = 0; n < 5000; n++)
        sp_world_step(&w, 1000);
    for (unsigned j = 1; j <= 6; j++) {
        sp_plant_t *pl = sp_world_plant(&w, j);
        ck_assert_double_eq(pl->pos_rad, q[j - 1]);
        /* no gravity moment: the torque sensor reads its offset alone */
        ck_assert_double_eq_tol(sp_plant_torque_sensor_Nm(pl), pl->p.torque_offset_Nm, 1e-12);
        double a[3];
        ck_assert_int_eq(sp_world_accel(&w, j, a), SP_OK);
        ck_assert_double_eq_tol(sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), SP_ARM_G, 1e-9);
    }
    double a[3];
    ck_assert_int_eq(sp_world_accel(&w, 1, a), SP_OK);
    ck_assert_double_eq_tol(a[2], -SP_ARM_G, 1e-9); /* joint 1: z_A points down */
    ck_assert_int_eq(sp_world_accel(&w, 7, a), SP_ERR_RANGE);
    ck_assert_ptr_null(sp_world_plant(&w, 10));
    ck_assert_int_eq(sp_world_set_external(&w, 0, 1.0), SP_ERR_RANGE);
    ck_assert_int_eq(sp_world_set_external(&w, 2, NAN), SP_ERR_NOT_FINITE);
}
END_TEST

START_TEST(horizontal_arm_falls_when_unpowered)
{
    const double r[6] = {180, 270, 180, 0, 0, 180};
    double q[6];
    deg6(q, r);
    static sp_world_t w;
    ck_assert_int_eq(sp_world_init(&w, q, NULL, 25.0, 7u), SP_OK);
    ck_assert(w.arm.gravity_Nm[1] > 10.0);
    for (int n = 0; n < 3000; n++)
        sp_world_step(&w, 1000);
    /* joint 2 back-driven down onto its stop (Q2 grows toward 315 deg) */
    sp_plant_t *j2 = sp_world_plant(&w, 2);
    ck_assert_double_eq_tol(j2->pos_rad, j2->p.stop_max_rad, 1e-12);
}
END_TEST

START_TEST(torque_sensors_read_gravity_and_zero_at_seed_pose)
{
    static sp_world_t w;
    const double poses[3][6] = {{0, 180, 180, 0, 0, 180},  /* torque-zero pose */
                                {0, 230, 150, 40, 70, 180},
                                {0, 260, 120, 90, 200, 10}};
    double zero2 = 0.0;
    for (int k = 0; k < 3; k++) {
        double q[6];
        deg6(q, poses[k]);
        ck_assert_int_eq(sp_world_init(&w, q, NULL, 25.0, 7u), SP_OK);
        for (unsigned j = 1; j <= 6; j++)
            sp_plant_enable(sp_world_plant(&w, j), true);
        for (int n = 0; n < 4000; n++) {
            hold_pd(&w, q);
            sp_world_step(&w, 1000);
        }
        for (unsigned j = 1; j <= 6; j++) {
            sp_plant_t *pl = sp_world_plant(&w, j);
            ck_assert_double_eq_tol(pl->vel_rad_s, 0.0, 1e-9);
            /* held still: the sensor carries minus gravity's moment */
            double zeroed = sp_plant_torque_sensor_Nm(pl) - pl->p.torque_offset_Nm;
            ck_assert_double_eq_tol(zeroed, -w.arm.gravity_Nm[j - 1], 1e-6);
            if (k == 0) /* seed's pose: the reading is the offset alone */
                ck_assert_double_eq_tol(zeroed, 0.0, 1e-6);
        }
        /* moving the arm out changes joint 2's reading as gravity predicts */
        double t2 = sp_plant_torque_sensor_Nm(sp_world_plant(&w, 2));
        if (k == 0)
            zero2 = t2;
        else
            ck_assert(fabs(t2 - zero2) > 1.0);
    }
}
END_TEST

START_TEST(same_seed_same_world)
{
    const double r[6] = {180, 200, 160, 30, 120, 270};
    double q[6];
    deg6(q, r);
    static sp_world_t a, b;
    ck_assert_int_eq(sp_world_init(&a, q, NULL, 25.0, 99u), SP_OK);
    ck_assert_int_eq(sp_world_init(&b, q, NULL, 25.0, 99u), SP_OK);
    for (unsigned n = 1; n <= SP_WORLD_NODES; n++) {
        sp_world_plant(&a, n)->p.temp_noise_C = 0.2;
        sp_world_plant(&b, n)->p.temp_noise_C = 0.2;
        sp_plant_enable(sp_world_plant(&a, n), true);
        sp_plant_enable(sp_world_plant(&b, n), true);
    }
    for (int k = 0; k < 2000; k++) {
        for (unsigned n = 1; n <= SP_WORLD_NODES; n++) {
            double c = 0.3 * sin(0.01 * k * n);
            sp_plant_set_current(sp_world_plant(&a, n), c);
            sp_plant_set_current(sp_world_plant(&b, n), c);
        }
        sp_world_step(&a, 1000);
        sp_world_step(&b, 1000);
    }
    ck_assert_int_eq(memcmp(&a.plant, &b.plant, sizeof a.plant), 0);
    ck_assert_int_eq(memcmp(&a.arm, &b.arm, sizeof a.arm), 0);
    /* and it moved */
    ck_assert(fabs(sp_world_plant(&a, 5)->pos_rad - q[4]) > 0.01);
}
END_TEST

static Suite *phys_world_suite(void)
{
    Suite *s = suite_create("phys_world");
    TCase *c = tcase_create("world");
    tcase_set_timeout(c, 60);
    tcase_add_test(c, reset_pose_holds_still_unpowered);
    tcase_add_test(c, horizontal_arm_falls_when_unpowered);
    tcase_add_test(c, torque_sensors_read_gravity_and_zero_at_seed_pose);
    tcase_add_test(c, same_seed_same_world);
    suite_add_tcase(s, c);
    return s;
}

UNIT_MAIN(phys_world_suite)
