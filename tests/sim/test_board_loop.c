/*
 * test_board_loop.c -- the firmware core on the simulated board, loop
 * closed through the physics: nine actuators (six joints, three fingers)
 * ticked at the core's rate, the world stepped after each tick. One
 * actuator of each type is driven; the speed cap and the current cap hold.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fw_actuator.h"
#include "sim_board.h"
#include "unit.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)
/* control periods in a span of simulated time (whatever FW_TICK_HZ) */
#define TICKS(seconds) ((int)((seconds) * (double)FW_CFG_TICK_HZ))

typedef struct rig {
    sp_world_t world;
    sb_board_t board[SP_WORLD_NODES];
    fw_actuator_t act[SP_WORLD_NODES];
    uint32_t now_us;
} rig_t;

static rig_t R; /* large: static storage of the test program */

static void rig_start(const double pose_deg[6])
{
    double q[6];
    for (int i = 0; i < 6; i++)
        q[i] = pose_deg[i] * DEG;
    memset(&R, 0, sizeof R);
    ck_assert_int_eq(sp_world_init(&R.world, q, NULL, 25.0, 11u), SP_OK);
    R.now_us = 1000u;
    for (unsigned n = 1; n <= SP_WORLD_NODES; n++) {
        sb_board_t *b = &R.board[n - 1];
        ck_assert_int_eq(sb_board_init(b, &R.world, n, 5u), SP_OK);
        sb_board_set_time(b, R.now_us);
        fw_hal_t hal;
        sb_board_hal(b, &hal);
        fw_actuator_cfg_t cfg;
        ck_assert_int_eq(fw_actuator_config_default(&cfg, (uint8_t)n), FW_OK);
        ck_assert_int_eq(fw_actuator_init(&R.act[n - 1], &cfg, &hal, R.now_us), FW_OK);
        ck_assert_int_eq(fw_actuator_enable(&R.act[n - 1], R.now_us), FW_OK);
    }
}

/* one control period: every node ticks, then the physics advances */
static void rig_tick(void)
{
    for (unsigned n = 0; n < SP_WORLD_NODES; n++) {
        sb_board_set_time(&R.board[n], R.now_us);
        fw_actuator_tick(&R.act[n], R.now_us);
    }
    sp_world_step(&R.world, FW_CFG_TICK_US);
    R.now_us += FW_CFG_TICK_US;
}

static void check_no_faults(void)
{
    for (unsigned n = 0; n < SP_WORLD_NODES; n++)
        ck_assert_msg(fw_actuator_faults(&R.act[n]) == 0u, "node %u faults 0x%x", n + 1u,
                      fw_actuator_faults(&R.act[n]));
}

static const double RESET[6] = {180, 180, 180, 180, 180, 180};

START_TEST(arm_holds_still_at_reset)
{
    rig_start(RESET);
    for (int k = 0; k < TICKS(3.0); k++)
        rig_tick();
    check_no_faults();
    for (unsigned j = 1; j <= 6; j++) {
        sp_plant_t *pl = sp_world_plant(&R.world, j);
        ck_assert_double_eq_tol(pl->pos_rad / DEG, 180.0, 0.05);
        /* the firmware's filtered accelerometer: 1 g */
        float a[3];
        fw_accel_read_m_s2(&R.act[j - 1].accel, a);
        double x = (double)a[0], y = (double)a[1], z = (double)a[2];
        double n = sqrt(x * x + y * y + z * z);
        ck_assert_double_eq_tol(n, SP_ARM_G, 0.05);
    }
}
END_TEST

/* Drive node from its start by delta_deg; the plant's speed (deg/s) never
 * exceeds the type's cap and reaches it during the cruise. */
static void speed_cap_case(unsigned node, double start_deg, double delta_deg, double cap_deg_s,
                           int ticks)
{
    double pose[6];
    memcpy(pose, RESET, sizeof pose);
    if (node <= 6)
        pose[node - 1] = start_deg;
    rig_start(pose);
    fw_actuator_t *a = &R.act[node - 1];
    int32_t target = (int32_t)lround((start_deg + delta_deg) * 1000.0);
    ck_assert_int_eq(fw_actuator_set_target(a, target, R.now_us), FW_OK);
    sp_plant_t *pl = sp_world_plant(&R.world, node);
    double vmax = 0.0;
    for (int k = 0; k < ticks; k++) {
        rig_tick();
        double v = fabs(pl->vel_rad_s) / DEG;
        if (v > vmax)
            vmax = v;
    }
    check_no_faults();
    ck_assert_msg(vmax <= cap_deg_s * 1.02, "node %u: %.2f deg/s over the %.0f cap", node, vmax,
                  cap_deg_s);
    ck_assert_msg(vmax >= cap_deg_s * 0.95, "node %u: only %.2f deg/s", node, vmax);
    /* settles on the target: within 0.2 deg (joints), 5 deg of the finger
     * motor (0.014 mm; its encoder counts 0.7 deg) */
    ck_assert_double_eq_tol(pl->pos_rad / DEG, start_deg + delta_deg, node <= 6 ? 0.2 : 5.0);
}

START_TEST(big_joint_moves_at_its_speed_cap)
{
    /* joint 2 from upright 60 degrees forward: gravity grows on the way */
    speed_cap_case(2, 180.0, 60.0, JACO2_BIG_SPEED_CAP_DEG_S, TICKS(3.0));
}
END_TEST

START_TEST(small_joint_moves_at_its_speed_cap)
{
    speed_cap_case(5, 180.0, 90.0, JACO2_SMALL_SPEED_CAP_DEG_S, TICKS(3.0));
}
END_TEST

START_TEST(finger_closes_at_its_speed_cap)
{
    speed_cap_case(8, 0.0, 6000.0, JACO2_FINGER_SPEED_CAP_DEG_S, TICKS(1.5));
}
END_TEST

START_TEST(finger_stalls_on_object_at_current_cap)
{
    rig_start(RESET);
    const unsigned node = 7;
    sp_plant_t *pl = sp_world_plant(&R.world, node);
    const double obj = sp_finger_rad_from_mm(9.0);
    ck_assert_int_eq(sp_plant_set_object(pl, true, obj), SP_OK);
    fw_actuator_t *a = &R.act[node - 1];
    ck_assert_int_eq(fw_actuator_set_target(a, JACO2_FINGER_TRAVEL_MDEG, R.now_us), FW_OK);
    double imax = 0.0;
    for (int k = 0; k < TICKS(3.0); k++) {
        rig_tick();
        double i = fabs(sp_plant_current_A(pl));
        if (i > imax)
            imax = i;
    }
    ck_assert_uint_eq(fw_actuator_faults(a), 0u);
    ck_assert_double_eq_tol(pl->pos_rad, obj, 1e-9);          /* position stopped */
    ck_assert_double_eq_tol(sp_plant_current_A(pl), JACO2_FINGER_CURRENT_CAP_A, 0.03); /* current at the cap, held */
    ck_assert(imax <= JACO2_FINGER_CURRENT_CAP_A * 1.01);
    ck_assert(fw_actuator_limits(a) & (FW_LIMIT_CURRENT | FW_LIMIT_STALL));
}
END_TEST

START_TEST(joint_pushed_beyond_its_strength_stays_at_current_cap)
{
    rig_start(RESET);
    /* 31 N*m on joint 3 (its cap gives 28.8): the firmware can only hold
     * the current at 1.5 A and the joint yields, slowly enough that the
     * supply still controls the current (back-driven faster than the
     * no-load speed, the winding would regenerate past any command) */
    ck_assert_int_eq(sp_world_set_external(&R.world, 3, -31.0), SP_OK);
    sp_plant_t *pl = sp_world_plant(&R.world, 3);
    double imax = 0.0;
    int32_t cmd_max = 0;
    bool at_cap = false;
    for (int k = 0; k < TICKS(0.3); k++) {
        rig_tick();
        if (fw_actuator_limits(&R.act[2]) & FW_LIMIT_CURRENT)
            at_cap = true;
        double i = fabs(sp_plant_current_A(pl));
        if (i > imax)
            imax = i;
        if (abs(R.board[2].last_output_mA) > cmd_max)
            cmd_max = abs(R.board[2].last_output_mA);
        if (fw_actuator_faults(&R.act[2]) != 0u)
            break;
    }
    ck_assert_int_le(cmd_max, JACO2_BIG_CURRENT_CAP_MA);
    ck_assert(imax <= JACO2_BIG_CURRENT_CAP_A * 1.01);
    ck_assert(imax >= JACO2_BIG_CURRENT_CAP_A * 0.97);
    ck_assert(at_cap); /* the firmware said so */
    ck_assert(pl->pos_rad < 179.0 * DEG);
    /* yielding, it eventually leaves its following window: the firmware
     * latches that fault, if nothing else */
    ck_assert_uint_eq(fw_actuator_faults(&R.act[2]) & ~FW_FAULT_FOLLOWING, 0u);
}
END_TEST

START_TEST(stalled_finger_heats_into_derating)
{
    /* a finger squeezing an object at 1.4 A heats; at the firmware's
     * 70 degC estimate the derating lowers the cap, and the plant's winding
     * settles below 80 degC: the firmware's estimate (sensor + its I^2
     * model) follows the plant's winding */
    rig_start(RESET);
    const unsigned node = 9;
    sp_plant_t *pl = sp_world_plant(&R.world, node);
    ck_assert_int_eq(sp_plant_set_object(pl, true, sp_finger_rad_from_mm(12.0)), SP_OK);
    fw_actuator_t *a = &R.act[node - 1];
    ck_assert_int_eq(fw_actuator_set_target(a, JACO2_FINGER_TRAVEL_MDEG, R.now_us), FW_OK);
    bool derated = false;
    double tw_max = 0.0, est_err = 0.0;
    for (int k = 0; k < TICKS(150.0); k++) {
        sb_board_set_time(&R.board[node - 1], R.now_us);
        fw_actuator_tick(a, R.now_us); /* the other nodes rest unpowered */
        sp_world_step(&R.world, FW_CFG_TICK_US);
        R.now_us += FW_CFG_TICK_US;
        if (fw_actuator_limits(a) & FW_LIMIT_DERATING)
            derated = true;
        double tw = sp_plant_winding_C(pl);
        if (tw > tw_max)
            tw_max = tw;
        double e = fabs((double)a->thermal.winding_dC / 10.0 - tw);
        if (k > TICKS(1.0) && e > est_err)
            est_err = e;
    }
    ck_assert(derated);
    ck_assert(fw_actuator_derated_cap_mA(a) < JACO2_FINGER_CURRENT_CAP_MA);
    ck_assert(sp_plant_current_A(pl) < 1.3);
    ck_assert(tw_max > 70.0 && tw_max < 80.0);
    ck_assert_msg(est_err < 4.0, "firmware estimate off by %.1f K", est_err);
    ck_assert_uint_eq(fw_actuator_faults(a), 0u);
}
END_TEST

START_TEST(torque_zero_at_seed_pose_then_gravity_reads)
{
    /* at the seed's torque-zero pose the joints' torque sensors read only
     * their offsets; the firmware's zero procedure removes them; moving
     * the arm out, joint 2's reading follows the gravity the kinematics
     * predicts (the holding torque dV/dQ = -gravity) */
    const double zero_pose[6] = {0, 180, 180, 0, 0, 180};
    rig_start(zero_pose);
    for (int k = 0; k < TICKS(0.5); k++)
        rig_tick();
    for (unsigned j = 1; j <= 6; j++) {
        fw_actuator_t *a = &R.act[j - 1];
        int32_t before = fw_actuator_torque_mNm(a);
        int32_t off = (int32_t)lround(sp_world_plant(&R.world, j)->p.torque_offset_Nm * 1000.0);
        ck_assert_int_le(abs(before - off), 5);          /* the offset alone */
        ck_assert_int_eq(fw_actuator_zero_torque(a), FW_OK);
        for (int k = 0; k < TICKS(0.05); k++)
            rig_tick();
        ck_assert_int_le(abs(fw_actuator_torque_mNm(a)), 5); /* zero after the procedure */
    }
    /* off the pose the firmware refuses to zero */
    fw_actuator_t *a2 = &R.act[1];
    ck_assert_int_eq(fw_actuator_set_target(a2, 230000, R.now_us), FW_OK);
    for (int k = 0; k < TICKS(4.0); k++)
        rig_tick();
    check_no_faults();
    ck_assert_int_eq(fw_actuator_zero_torque(a2), FW_ERR_POSITION);
    double expect_mNm = -R.world.arm.gravity_Nm[1] * 1000.0;
    ck_assert(fabs(expect_mNm) > 5000.0); /* 50 deg out: several N*m */
    ck_assert_msg(fabs((double)fw_actuator_torque_mNm(a2) - expect_mNm) < 0.02 * fabs(expect_mNm),
                  "joint 2 reads %d mNm, gravity predicts %.0f", fw_actuator_torque_mNm(a2),
                  expect_mNm);
}
END_TEST

START_TEST(move_past_joint2_limit_stops_at_limit)
{
    /* target 330 deg on joint 2 (seed: 50..310): the firmware clips it,
     * the arm stops at 310 deg, short of the mechanical stop at 315 */
    rig_start(RESET);
    fw_actuator_t *a = &R.act[1];
    ck_assert_int_eq(fw_actuator_set_target(a, 330000, R.now_us), FW_OK);
    sp_plant_t *pl = sp_world_plant(&R.world, 2);
    double xmax = 0.0;
    for (int k = 0; k < TICKS(6.0); k++) {
        rig_tick();
        if (pl->pos_rad > xmax)
            xmax = pl->pos_rad;
    }
    check_no_faults();
    ck_assert_double_eq_tol(pl->pos_rad / DEG, 310.0, 0.2);
    ck_assert(xmax / DEG < 310.5);
    ck_assert(!sp_plant_at_stop(pl));
    ck_assert(fw_actuator_limits(a) & FW_LIMIT_POS_MAX);
    ck_assert(fabs(R.world.arm.gravity_Nm[1]) > 5.0); /* held against gravity there */
}
END_TEST

static Suite *board_loop_suite(void)
{
    Suite *s = suite_create("board_loop");
    TCase *c = tcase_create("loop");
    tcase_set_timeout(c, 120);
    tcase_add_test(c, arm_holds_still_at_reset);
    tcase_add_test(c, big_joint_moves_at_its_speed_cap);
    tcase_add_test(c, small_joint_moves_at_its_speed_cap);
    tcase_add_test(c, finger_closes_at_its_speed_cap);
    tcase_add_test(c, finger_stalls_on_object_at_current_cap);
    tcase_add_test(c, joint_pushed_beyond_its_strength_stays_at_current_cap);
    tcase_add_test(c, stalled_finger_heats_into_derating);
    tcase_add_test(c, torque_zero_at_seed_pose_then_gravity_reads);
    tcase_add_test(c, move_past_joint2_limit_stops_at_limit);
    suite_add_tcase(s, c);
    return s;
}

UNIT_MAIN(board_loop_suite)
