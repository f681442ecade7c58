/*
 * test_phys_refplant.c -- the reference plant (sim/physics/ref_plant.h):
 * each type's numbers from jaco2_arm.h, the step response of
 * dv/dt = k i - v / tau - load against its closed form, the wall, the frozen
 * output and the torque.
 */
#include <math.h>

#include "ref_plant.h"
#include "unit.h"

static const fw_actuator_type_t types[3] = {FW_TYPE_BIG, FW_TYPE_SMALL, FW_TYPE_FINGER};

START_TEST(each_type_takes_its_numbers)
{
    const double k[3] = {JACO2_BIG_REF_K_ACC, JACO2_SMALL_REF_K_ACC, JACO2_FINGER_REF_K_ACC};
    const double kt[3] = {JACO2_BIG_REF_KT, JACO2_SMALL_REF_KT, JACO2_FINGER_REF_KT};
    for (int t = 0; t < 3; t++) {
        sp_ref_plant_t p;
        sp_ref_plant_init(&p, types[t], 1234.0);
        ck_assert_double_eq(p.k_acc, k[t]);
        ck_assert_double_eq(p.kt_mNm_per_mA, kt[t]);
        ck_assert_double_eq(p.tau_s, JACO2_REF_TAU_S);
        ck_assert_double_eq(p.pos_mdeg, 1234.0);
        ck_assert_double_eq(p.vel_mdeg_s, 0.0);
        ck_assert(!p.frozen && !p.wall_on);
        ck_assert_double_eq(p.load_mdeg_s2, 0.0);
    }
    /* the three types differ (a table written with one row twice fails) */
    ck_assert(k[0] != k[1] && k[1] != k[2]);
}
END_TEST

/* v(t) = (k i - load) tau (1 - exp(-t / tau)), p(t) = p0 + integral of v. */
static void check_step_response(fw_actuator_type_t type, int32_t i_mA, double load)
{
    sp_ref_plant_t p;
    sp_ref_plant_init(&p, type, 0.0);
    p.load_mdeg_s2 = load;
    const double tau = p.tau_s, v_ss = (p.k_acc * (double)i_mA - load) * tau;
    const double dt = 0.001;
    for (int n = 1; n <= 1000; n++) {
        sp_ref_plant_step(&p, i_mA, dt);
        const double t = n * dt;
        const double v = v_ss * (1.0 - exp(-t / tau));
        const double x = v_ss * (t - tau * (1.0 - exp(-t / tau)));
        ck_assert_msg(fabs(p.vel_mdeg_s - v) <= 1e-3 * fabs(v_ss),
                      "t=%g s: v=%g, closed form %g", t, p.vel_mdeg_s, v);
        ck_assert_msg(fabs(p.pos_mdeg - x) <= 1e-3 * fabs(v_ss) * tau,
                      "t=%g s: p=%g, closed form %g", t, p.pos_mdeg, x);
    }
    /* after 5 tau: within 1 % of the steady speed */
    ck_assert(fabs(p.vel_mdeg_s - v_ss) <= 0.01 * fabs(v_ss));
}

START_TEST(step_response_matches_the_closed_form)
{
    check_step_response(FW_TYPE_BIG, 100, 0.0);
    check_step_response(FW_TYPE_SMALL, -250, 0.0);
    check_step_response(FW_TYPE_FINGER, 40, 0.0);
    /* a load the current does not fully hold: the output sinks */
    check_step_response(FW_TYPE_BIG, 100, 300000.0);
}
END_TEST

START_TEST(no_current_coasts_down)
{
    sp_ref_plant_t p;
    sp_ref_plant_init(&p, FW_TYPE_SMALL, 0.0);
    p.vel_mdeg_s = 10000.0;
    for (int n = 0; n < 200; n++) /* one tau */
        sp_ref_plant_step(&p, 0, 0.001);
    ck_assert(fabs(p.vel_mdeg_s - 10000.0 * exp(-1.0)) < 10.0);
    ck_assert(p.pos_mdeg > 0.0 && p.pos_mdeg < 10000.0 * p.tau_s);
}
END_TEST

START_TEST(the_wall_stops_the_output)
{
    sp_ref_plant_t p;
    sp_ref_plant_init(&p, FW_TYPE_BIG, 0.0);
    p.wall_on = true;
    p.wall_mdeg = 500.0;
    for (int n = 0; n < 500; n++) {
        sp_ref_plant_step(&p, 300, 0.001);
        ck_assert(p.pos_mdeg <= 500.0);
    }
    ck_assert_double_eq(p.pos_mdeg, 500.0);
    ck_assert_double_eq(p.vel_mdeg_s, 0.0);
    /* it stops from below only: backing away is free */
    for (int n = 0; n < 100; n++)
        sp_ref_plant_step(&p, -300, 0.001);
    ck_assert(p.pos_mdeg < 400.0 && p.vel_mdeg_s < 0.0);
}
END_TEST

START_TEST(a_frozen_output_does_not_move)
{
    sp_ref_plant_t p;
    sp_ref_plant_init(&p, FW_TYPE_FINGER, 70000.0);
    p.vel_mdeg_s = 5000.0;
    p.frozen = true;
    for (int n = 0; n < 100; n++)
        sp_ref_plant_step(&p, 1400, 0.001);
    ck_assert_double_eq(p.pos_mdeg, 70000.0);
    ck_assert_double_eq(p.vel_mdeg_s, 0.0);
    p.frozen = false;
    sp_ref_plant_step(&p, 1400, 0.001);
    ck_assert(p.pos_mdeg > 70000.0);
}
END_TEST

START_TEST(torque_is_kt_times_current)
{
    for (int t = 0; t < 3; t++) {
        sp_ref_plant_t p;
        sp_ref_plant_init(&p, types[t], 0.0);
        const int32_t i[4] = {0, 1, 777, -1400};
        for (int n = 0; n < 4; n++)
            ck_assert_int_eq(sp_ref_plant_torque_mNm(&p, i[n]),
                             (int32_t)(p.kt_mNm_per_mA * (double)i[n]));
        ck_assert_int_gt(sp_ref_plant_torque_mNm(&p, 1000), 0);
    }
}
END_TEST

static Suite *phys_refplant_suite(void)
{
    Suite *s = suite_create("phys_refplant");
    TCase *c = tcase_create("ref_plant");
    tcase_add_test(c, each_type_takes_its_numbers);
    tcase_add_test(c, step_response_matches_the_closed_form);
    tcase_add_test(c, no_current_coasts_down);
    tcase_add_test(c, the_wall_stops_the_output);
    tcase_add_test(c, a_frozen_output_does_not_move);
    tcase_add_test(c, torque_is_kt_times_current);
    suite_add_tcase(s, c);
    return s;
}

UNIT_MAIN(phys_refplant_suite)
