/*
 * test_phys_plant.c -- one actuator's physics: parameters, current and
 * torque, encoder, friction and back-drive, energy, thermal model, sensors,
 * end stops and a finger stalling on an object.
 */
#include <math.h>
#include <string.h>

#include "arm.h"
#include "plant.h"
#include "unit.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

static sp_plant_params_t params(sp_type_t t)
{
    sp_plant_params_t p;
    ck_assert_int_eq(sp_plant_default_params(t, &p), SP_OK);
    return p;
}

static sp_plant_t make(sp_type_t t, double pos)
{
    sp_plant_params_t p = params(t);
    sp_plant_t pl;
    ck_assert_int_eq(sp_plant_init(&pl, &p, pos, 25.0, 1u), SP_OK);
    return pl;
}

/* The firmware's stand-in in these tests: a PD position loop with the
 * current clamped at the type's cap (the real firmware does more). */
static void pd_to(sp_plant_t *pl, double target, double kp, double kd)
{
    double c = kp * (target - pl->pos_rad) - kd * pl->vel_rad_s;
    double cap = pl->p.current_cap_A;
    if (c > cap)
        c = cap;
    if (c < -cap)
        c = -cap;
    ck_assert_int_eq(sp_plant_set_current(pl, c), SP_OK);
}

/* ---- parameters --------------------------------------------------------- */

START_TEST(defaults_are_valid_and_follow_the_seed)
{
    /* the nodes' caps (jaco2_arm.h): 0x6080 rpm x 6 deg/s, 0x6075 mA */
    const int rpm[3] = JACO2_SPEED_CAP_RPM_BY_KIND, mA[3] = JACO2_CURRENT_CAP_MA_BY_KIND;
    double speed[3], cap[3];
    for (int t = 0; t < 3; t++) {
        speed[t] = rpm[t] * 6.0;
        cap[t] = mA[t] / 1000.0;
    }
    for (int t = 0; t < SP_TYPE_COUNT; t++) {
        sp_plant_params_t p = params((sp_type_t)t);
        ck_assert_int_eq(sp_plant_check_params(&p), SP_OK);
        ck_assert_double_eq_tol(p.speed_cap_rad_s / DEG, speed[t], 1e-9);
        ck_assert_double_eq_tol(p.current_cap_A, cap[t], 1e-12);
        /* the supply lets the motor exceed the speed cap at the cap current
         * (so the firmware, not the supply, limits the speed) */
        double v_need = p.resistance_ohm * 1.25 * p.current_cap_A +
                        p.kt_Nm_A * p.gear_ratio * p.speed_cap_rad_s;
        ck_assert(v_need < p.supply_V);
    }
    ck_assert_str_eq(sp_type_name(SP_TYPE_SMALL), "small");
    ck_assert_str_eq(sp_type_name((sp_type_t)7), "?");
    ck_assert_str_eq(sp_err_str(SP_ERR_RANGE), "SP_ERR_RANGE");
    sp_plant_params_t p;
    ck_assert_int_eq(sp_plant_default_params(SP_TYPE_COUNT, &p), SP_ERR_TYPE);
    ck_assert_int_eq(sp_plant_default_params(SP_TYPE_BIG, NULL), SP_ERR_NULL);
    for (unsigned n = 1; n <= 9; n++) {
        ck_assert_int_eq(sp_plant_params_for_node(n, &p), SP_OK);
        ck_assert_int_eq(sp_plant_check_params(&p), SP_OK);
        ck_assert_int_eq(p.type, n <= 3 ? SP_TYPE_BIG : (n <= 6 ? SP_TYPE_SMALL : SP_TYPE_FINGER));
    }
    ck_assert_int_eq(sp_plant_params_for_node(0, &p), SP_ERR_RANGE);
    ck_assert_int_eq(sp_plant_params_for_node(10, &p), SP_ERR_RANGE);
    /* joint 2's stops lie just beyond the seed's 50..310 deg */
    ck_assert_int_eq(sp_plant_params_for_node(2, &p), SP_OK);
    ck_assert(p.has_stops && p.stop_min_rad < 50 * DEG && p.stop_max_rad > 310 * DEG);
}
END_TEST

START_TEST(bad_parameters_are_refused)
{
    sp_plant_params_t p = params(SP_TYPE_BIG), b;
    b = p; b.resistance_ohm = -1.0;
    ck_assert_int_eq(sp_plant_check_params(&b), SP_ERR_RANGE);
    b = p; b.stiction_Nm = b.coulomb_Nm * 0.5;
    ck_assert_int_eq(sp_plant_check_params(&b), SP_ERR_RANGE);
    b = p; b.kt_Nm_A = NAN;
    ck_assert_int_eq(sp_plant_check_params(&b), SP_ERR_NOT_FINITE);
    b = p; b.gear_ratio = 0.5;
    ck_assert_int_eq(sp_plant_check_params(&b), SP_ERR_RANGE);
    b = p; b.sensor_weight = 1.5;
    ck_assert_int_eq(sp_plant_check_params(&b), SP_ERR_RANGE);
    b = p; b.encoder_cpr = 0;
    ck_assert_int_eq(sp_plant_check_params(&b), SP_ERR_RANGE);
    b = p; b.has_stops = true; b.stop_min_rad = 1.0; b.stop_max_rad = 1.0;
    ck_assert_int_eq(sp_plant_check_params(&b), SP_ERR_RANGE);
    b = p; b.type = SP_TYPE_COUNT;
    ck_assert_int_eq(sp_plant_check_params(&b), SP_ERR_TYPE);
    ck_assert_int_eq(sp_plant_check_params(NULL), SP_ERR_NULL);
    sp_plant_t pl;
    ck_assert_int_eq(sp_plant_init(&pl, &p, NAN, 25.0, 1), SP_ERR_NOT_FINITE);
    ck_assert_int_eq(sp_plant_init(NULL, &p, 0.0, 25.0, 1), SP_ERR_NULL);
    sp_plant_params_t f = params(SP_TYPE_FINGER);
    ck_assert_int_eq(sp_plant_init(&pl, &f, 8000 * DEG, 25.0, 1), SP_ERR_RANGE);
    ck_assert_int_eq(sp_plant_init(&pl, &p, 1.0, 25.0, 1), SP_OK);
    ck_assert_int_eq(sp_plant_set_current(&pl, INFINITY), SP_ERR_NOT_FINITE);
    ck_assert_int_eq(sp_plant_set_load(&pl, -1.0, 0.0), SP_ERR_RANGE);
    ck_assert_int_eq(sp_plant_set_load(&pl, 0.1, NAN), SP_ERR_NOT_FINITE);
    ck_assert_int_eq(sp_plant_set_object(&pl, true, NAN), SP_ERR_NOT_FINITE);
    ck_assert_int_eq(sp_plant_set_ambient(&pl, NAN), SP_ERR_NOT_FINITE);
}
END_TEST

/* ---- current, torque ---------------------------------------------------- */

START_TEST(current_follows_command_and_makes_torque)
{
    for (int t = 0; t < SP_TYPE_COUNT; t++) {
        /* the output rests against its upper stop, so the current is seen
         * alone; the stop takes the motor's torque */
        sp_plant_params_t p = params((sp_type_t)t);
        p.has_stops = true;
        p.stop_min_rad = 0.5;
        p.stop_max_rad = 1.0;
        sp_plant_t pl;
        ck_assert_int_eq(sp_plant_init(&pl, &p, 1.0, 25.0, 1), SP_OK);
        const double i = 0.8;
        double tq = sp_plant_torque_for_current_Nm(&pl.p, i);
        ck_assert_double_eq_tol(sp_plant_current_for_torque_A(&pl.p, tq), i, 1e-12);
        ck_assert_double_eq_tol(tq, pl.p.gear_ratio * pl.p.kt_Nm_A * i, 1e-12);
        sp_plant_set_current(&pl, i);
        sp_plant_step(&pl, 1000); /* off: no current */
        ck_assert_double_eq(sp_plant_current_A(&pl), 0.0);
        sp_plant_enable(&pl, true);
        sp_plant_step(&pl, 500);  /* one time constant */
        ck_assert_double_eq_tol(sp_plant_current_A(&pl), i * (1 - exp(-1.0)), 1e-9);
        for (int k = 0; k < 20; k++)
            sp_plant_step(&pl, 1000);
        ck_assert_double_eq_tol(sp_plant_current_A(&pl), i, 1e-6);
        ck_assert_double_eq_tol(sp_plant_motor_torque_Nm(&pl), tq, 1e-5);
        ck_assert_double_eq_tol(pl.stop_torque_Nm, -sp_plant_motor_torque_Nm(&pl), 1e-12);
        ck_assert_double_eq(pl.pos_rad, 1.0);
        sp_plant_enable(&pl, false);
        ck_assert_double_eq(sp_plant_current_A(&pl), 0.0);
    }
}
END_TEST

START_TEST(supply_voltage_limits_speed)
{
    /* a command far above the cap on a free big actuator: the back-EMF
     * caps the speed near V / (Kt N) and the current falls */
    sp_plant_t pl = make(SP_TYPE_BIG, 0.0);
    sp_plant_enable(&pl, true);
    sp_plant_set_current(&pl, 20.0);
    for (int k = 0; k < 20000; k++)
        sp_plant_step(&pl, 1000);
    double wmax = pl.p.supply_V / (pl.p.kt_Nm_A * pl.p.gear_ratio);
    ck_assert(pl.vel_rad_s < wmax);
    ck_assert(pl.vel_rad_s > 0.8 * wmax);
    double r = sp_plant_resistance_ohm(&pl);
    ck_assert(r * pl.current_A + pl.p.kt_Nm_A * pl.p.gear_ratio * pl.vel_rad_s <=
              pl.p.supply_V + 1e-9);
}
END_TEST

/* ---- encoder -------------------------------------------------------------- */

START_TEST(encoder_quantises_by_one_count)
{
    for (int t = 0; t < SP_TYPE_COUNT; t++) {
        sp_plant_params_t p = params((sp_type_t)t);
        double res = sp_plant_encoder_resolution_rad(&p);
        ck_assert_double_eq_tol(res, 2 * PI / (p.gear_ratio * p.encoder_cpr), 1e-15);
        ck_assert_double_eq_tol(sp_plant_counts_per_rev(&p), p.gear_ratio * p.encoder_cpr, 1e-9);
        for (int k = -50; k <= 50; k++) {
            for (double frac = 0.1; frac < 1.0; frac += 0.4) {
                double x = ((double)k * 997.0 + frac) * res;
                if (p.has_stops && (x < p.stop_min_rad || x > p.stop_max_rad))
                    continue;
                sp_plant_t pl;
                ck_assert_int_eq(sp_plant_init(&pl, &p, x, 25.0, 1), SP_OK);
                int64_t c = sp_plant_encoder_counts(&pl);
                ck_assert_int_eq(c, (int64_t)k * 997); /* floor, also below 0 */
                double back = sp_plant_counts_to_rad(&p, c);
                ck_assert(back <= x && x - back < res);
            }
        }
    }
    /* big: under a thousandth of a degree per count */
    sp_plant_params_t p = params(SP_TYPE_BIG);
    ck_assert(sp_plant_encoder_resolution_rad(&p) < 0.001 * DEG);
}
END_TEST

/* ---- friction, back-drive, energy ------------------------------------------- */

START_TEST(backdrive_through_friction_when_unpowered)
{
    for (int t = 0; t < SP_TYPE_COUNT; t++) {
        const double x0 = t == SP_TYPE_FINGER ? 3400 * DEG : 1.0;
        sp_plant_t pl = make((sp_type_t)t, x0);
        const double j = 0.2 * pl.p.gear_ratio * pl.p.gear_ratio * pl.p.rotor_inertia_kgm2;
        /* below breakaway: stays */
        sp_plant_set_load(&pl, j, 0.9 * pl.p.stiction_Nm);
        for (int k = 0; k < 1000; k++)
            sp_plant_step(&pl, 1000);
        ck_assert_double_eq(pl.pos_rad, x0);
        /* the torque sensor sees the load held by friction */
        ck_assert_double_eq_tol(sp_plant_torque_sensor_Nm(&pl),
                                -0.9 * pl.p.stiction_Nm + pl.p.torque_offset_Nm, 1e-12);
        /* beyond it: the output turns the way the torque pushes, up to the
         * speed where viscous friction takes the rest (chosen below the
         * no-load speed, where the unpowered winding carries no current) */
        const double w_nl = pl.p.supply_V / (pl.p.kt_Nm_A * pl.p.gear_ratio);
        double tq = -(pl.p.stiction_Nm + 0.5 * pl.p.viscous_Nms_rad * w_nl);
        if (t == SP_TYPE_FINGER)
            tq = -3.0 * pl.p.stiction_Nm;
        sp_plant_set_load(&pl, j, tq);
        for (int k = 0; k < 5000; k++)
            sp_plant_step(&pl, 1000);
        ck_assert(pl.pos_rad < x0);
        if (t == SP_TYPE_FINGER) {
            ck_assert(sp_plant_at_stop(&pl)); /* back-driven fully open */
        } else {
            double w_ss = (tq + pl.p.coulomb_Nm) / pl.p.viscous_Nms_rad;
            ck_assert(fabs(w_ss) < w_nl);
            ck_assert_double_eq_tol(pl.vel_rad_s, w_ss, 0.01 * fabs(w_ss));
        }
        ck_assert_double_eq(sp_plant_current_A(&pl), 0.0);
    }
}
END_TEST

/* energy of a plant on a spring tau = -k x, with no input */
static double spring_energy(const sp_plant_t *pl, double k)
{
    return sp_plant_kinetic_energy_J(pl) + 0.5 * k * pl->pos_rad * pl->pos_rad;
}

static void spring_run(sp_plant_t *pl, double k, int steps, double *e_max_rise, double *e_end)
{
    double e0 = spring_energy(pl, k), prev = e0, rise = 0.0;
    for (int n = 0; n < steps; n++) {
        sp_plant_set_load(pl, 0.0, -k * pl->pos_rad);
        sp_plant_step(pl, 1000);
        double e = spring_energy(pl, k);
        if (e - prev > rise)
            rise = e - prev;
        prev = e;
    }
    *e_max_rise = rise;
    *e_end = prev;
    (void)e0;
}

START_TEST(energy_dissipated_with_no_input)
{
    for (int t = 0; t < SP_TYPE_COUNT; t++) {
        sp_plant_t pl = make((sp_type_t)t, 0.0);
        double j = sp_plant_inertia_kgm2(&pl);
        double k = j * 4.0 * PI * PI; /* 1 Hz */
        /* start displaced: E0 = k x^2 / 2 */
        pl.pos_rad = 20.0 * pl.p.stiction_Nm / k;
        double e0 = spring_energy(&pl, k), rise, end;
        spring_run(&pl, k, 10000, &rise, &end);
        ck_assert(end < e0);                    /* dissipated */
        ck_assert(rise <= 1e-3 * e0);           /* never gains beyond the step error */
        ck_assert(fabs(pl.pos_rad) * k <= pl.p.stiction_Nm * 1.0001); /* ends stuck */
    }
}
END_TEST

START_TEST(energy_conserved_without_friction)
{
    sp_plant_params_t p = params(SP_TYPE_BIG);
    p.coulomb_Nm = p.stiction_Nm = p.viscous_Nms_rad = 0.0;
    sp_plant_t pl;
    /* peak speed 0.1 * 2 pi rad/s, below the no-load speed (no diode
     * braking) */
    ck_assert_int_eq(sp_plant_init(&pl, &p, 0.1, 25.0, 1), SP_OK);
    double k = sp_plant_inertia_kgm2(&pl) * 4.0 * PI * PI;
    double e0 = spring_energy(&pl, k), rise, end;
    spring_run(&pl, k, 10000, &rise, &end); /* ten periods */
    ck_assert_double_eq_tol(end, e0, 0.01 * e0);
}
END_TEST

START_TEST(joint2_falls_under_gravity_energy_non_increasing)
{
    /* the arm at Figure 4 (upper arm horizontal), joint 2 unpowered and
     * free, every other joint held: it falls toward its stop, and kinetic
     * + potential energy of the arm never grows */
    sp_arm_model_t m;
    sp_arm_model_default(&m);
    sp_plant_params_t p;
    ck_assert_int_eq(sp_plant_params_for_node(2, &p), SP_OK);
    double Q[6] = {180 * DEG, 260 * DEG, 90 * DEG, 180 * DEG, 180 * DEG, 0};
    sp_plant_t pl;
    ck_assert_int_eq(sp_plant_init(&pl, &p, Q[1], 25.0, 1), SP_OK);
    sp_arm_state_t s;
    ck_assert_int_eq(sp_arm_eval(&m, Q, NULL, NULL, &s), SP_OK);
    double e0 = s.potential_J, prev = e0, vmax = 0.0;
    for (int n = 0; n < 3000; n++) {
        Q[1] = pl.pos_rad;
        sp_arm_eval(&m, Q, NULL, NULL, &s);
        sp_plant_set_load(&pl, s.inertia_kgm2[1], s.gravity_Nm[1]);
        double e = s.potential_J + sp_plant_kinetic_energy_J(&pl);
        ck_assert(e <= prev + 1e-4);
        prev = e;
        sp_plant_step(&pl, 1000);
        if (pl.vel_rad_s > vmax)
            vmax = pl.vel_rad_s;
    }
    ck_assert(vmax > 0.1);                                /* it did fall */
    ck_assert_double_eq_tol(pl.pos_rad, p.stop_max_rad, 1e-12); /* onto the stop */
    ck_assert(sp_plant_at_stop(&pl));
    ck_assert(prev < e0);
}
END_TEST

/* ---- stops and the finger ---------------------------------------------------- */

START_TEST(finger_stalls_on_object_at_cap_current)
{
    sp_plant_t pl = make(SP_TYPE_FINGER, 0.0);
    const double obj = sp_finger_rad_from_mm(10.0);
    ck_assert_int_eq(sp_plant_set_object(&pl, true, obj), SP_OK);
    sp_plant_enable(&pl, true);
    const double target = SP_FINGER_TRAVEL_DEG * DEG; /* fully closed */
    double t_contact = -1.0;
    for (int n = 0; n < 3000; n++) { /* 3 s */
        pd_to(&pl, target, 0.5, 0.002);
        sp_plant_step(&pl, 1000);
        if (t_contact < 0.0 && sp_plant_at_stop(&pl))
            t_contact = n * 1e-3;
    }
    /* reached the object (30 mm/s would take a third of a second; this
     * stand-in controller has no speed cap, so sooner) and stopped there */
    ck_assert(t_contact > 0.0 && t_contact < 1.0);
    ck_assert_double_eq_tol(pl.pos_rad, obj, 1e-12);
    ck_assert_double_eq_tol(sp_finger_mm_from_rad(pl.pos_rad), 10.0, 1e-9);
    ck_assert_double_eq(pl.vel_rad_s, 0.0);
    /* the current rose to the cap and holds */
    ck_assert_double_eq_tol(sp_plant_current_A(&pl), 1.4, 1e-9);
    /* the torque sensor reads the squeeze, the stop takes it */
    double squeeze = sp_plant_torque_for_current_Nm(&pl.p, 1.4);
    ck_assert_double_eq_tol(sp_plant_torque_sensor_Nm(&pl) - pl.p.torque_offset_Nm, squeeze, 1e-9);
    /* and it heats up */
    ck_assert(sp_plant_winding_C(&pl) > 25.5);
    /* removing the object lets it close fully, onto the mechanical stop */
    sp_plant_set_object(&pl, false, 0.0);
    for (int n = 0; n < 3000; n++) {
        pd_to(&pl, target, 5.0, 0.05);
        sp_plant_step(&pl, 1000);
    }
    ck_assert_double_eq_tol(pl.pos_rad / DEG, SP_FINGER_TRAVEL_DEG, 3.0);
}
END_TEST

START_TEST(finger_travel_conversion)
{
    ck_assert_double_eq_tol(sp_finger_mm_from_rad(JACO2_FINGER_TRAVEL_DEG * DEG), JACO2_FINGER_TRAVEL_MM, 1e-12);
    ck_assert_double_eq_tol(sp_finger_rad_from_mm(JACO2_FINGER_TRAVEL_MM) / DEG, JACO2_FINGER_TRAVEL_DEG, 1e-9);
    ck_assert_double_eq_tol(sp_finger_mm_from_rad(JACO2_FINGER_TRAVEL_DEG * DEG / 2.0), JACO2_FINGER_TRAVEL_MM / 2.0,
                            1e-12);
    /* the seed's 30 mm/s is just above the cap, 1798 rpm of the finger motor */
    const double mdeg_s_30 = sp_finger_rad_from_mm(JACO2_FINGER_SPEED_MM_S) / DEG * 1000.0;
    ck_assert_int_eq((int)mdeg_s_30, JACO2_FINGER_30MM_S_MDEG_S);
    ck_assert(mdeg_s_30 >= JACO2_FINGER_SPEED_CAP_MDEG_S && mdeg_s_30 < JACO2_FINGER_SPEED_CAP_MDEG_S + 6000);
}
END_TEST

START_TEST(stops_hold_a_driven_joint)
{
    sp_plant_params_t p;
    ck_assert_int_eq(sp_plant_params_for_node(3, &p), SP_OK);
    sp_plant_t pl;
    ck_assert_int_eq(sp_plant_init(&pl, &p, 30 * DEG, 25.0, 1), SP_OK);
    sp_plant_enable(&pl, true);
    sp_plant_set_current(&pl, -0.5);
    for (int n = 0; n < 5000; n++)
        sp_plant_step(&pl, 1000);
    ck_assert_double_eq_tol(pl.pos_rad, p.stop_min_rad, 1e-12);
    ck_assert(sp_plant_at_stop(&pl));
    ck_assert_double_eq_tol(pl.stop_torque_Nm, -sp_plant_motor_torque_Nm(&pl), 1e-12);
}
END_TEST

/* ---- thermal -------------------------------------------------------------------- */

/* Held against a stop at constant current, sub-steps of 10 ms (the rotor
 * is still; the thermal time constants are tens of seconds and more). */
static sp_plant_t held(sp_type_t t, double current)
{
    sp_plant_params_t p = params(t);
    p.has_stops = true;
    p.stop_min_rad = -1.0;
    p.stop_max_rad = 0.0;
    p.max_substep_us = 10000;
    sp_plant_t pl;
    ck_assert_int_eq(sp_plant_init(&pl, &p, 0.0, 25.0, 1), SP_OK);
    sp_plant_enable(&pl, true);
    sp_plant_set_current(&pl, current);
    return pl;
}

START_TEST(thermal_steady_state_is_i2r_rth)
{
    for (int t = 0; t < SP_TYPE_COUNT; t++) {
        sp_plant_t pl = held((sp_type_t)t, 0.6);
        double tau_h = pl.p.c_h_J_K * (pl.p.r_ha_K_W + pl.p.r_wh_K_W);
        int steps = (int)(15.0 * tau_h);
        for (int n = 0; n < steps; n++)
            sp_plant_step(&pl, 1000000); /* 1 s */
        double tw = sp_plant_winding_C(&pl);
        /* steady state: T_w - T_amb = I^2 R(T_w) (R_wh + R_ha), and the
         * housing sits at T_amb + P R_ha */
        double p_w = 0.6 * 0.6 * sp_plant_resistance_ohm(&pl);
        ck_assert_double_eq_tol(tw - 25.0, p_w * (pl.p.r_wh_K_W + pl.p.r_ha_K_W), 0.01);
        ck_assert_double_eq_tol(sp_plant_housing_C(&pl) - 25.0, p_w * pl.p.r_ha_K_W, 0.01);
        ck_assert_double_eq_tol(tw, sp_plant_steady_winding_C(&pl.p, 0.6, 25.0), 0.01);
        /* the sensor sits between housing and winding */
        double ts = sp_plant_temp_sensor_C(&pl);
        ck_assert(ts > sp_plant_housing_C(&pl) && ts < tw);
    }
}
END_TEST

START_TEST(hold_at_cap_reaches_80C_in_minutes_then_cools)
{
    for (int t = 0; t < SP_TYPE_COUNT; t++) {
        sp_plant_params_t p = params((sp_type_t)t);
        sp_plant_t pl = held((sp_type_t)t, p.current_cap_A);
        int t70 = -1, t80 = -1;
        for (int n = 1; n <= 1800 && t80 < 0; n++) {
            sp_plant_step(&pl, 1000000);
            if (t70 < 0 && sp_plant_winding_C(&pl) >= 70.0)
                t70 = n;
            if (sp_plant_winding_C(&pl) >= 80.0)
                t80 = n;
        }
        ck_assert_msg(t80 >= 60 && t80 <= 600, "%s: 80 degC after %d s", sp_type_name(p.type), t80);
        ck_assert(t70 > 0 && t70 < t80);
        /* cooling: current off, the winding falls steadily toward ambient */
        sp_plant_set_current(&pl, 0.0);
        double prev = sp_plant_winding_C(&pl);
        for (int n = 0; n < 3600; n++) {
            sp_plant_step(&pl, 1000000);
            double now = sp_plant_winding_C(&pl);
            ck_assert(now <= prev + 1e-12);
            prev = now;
        }
        ck_assert(prev < 45.0 && prev > 25.0);
    }
}
END_TEST

START_TEST(resistance_rises_with_temperature)
{
    sp_plant_t pl = held(SP_TYPE_BIG, 1.5);
    double r0 = sp_plant_resistance_ohm(&pl);
    ck_assert_double_eq_tol(r0, pl.p.resistance_ohm, 1e-12);
    for (int n = 0; n < 300; n++)
        sp_plant_step(&pl, 1000000);
    double dt = sp_plant_winding_C(&pl) - 25.0;
    ck_assert_double_eq_tol(sp_plant_resistance_ohm(&pl), r0 * (1 + 0.00393 * dt), 1e-9);
    /* past 2.5 A the big actuator has no thermal steady state */
    ck_assert(isinf(sp_plant_steady_winding_C(&pl.p, 4.0, 25.0)));
}
END_TEST

/* ---- sensors --------------------------------------------------------------------- */

START_TEST(torque_sensor_reads_motion_and_offset)
{
    sp_plant_t pl = make(SP_TYPE_BIG, 0.0);
    const double jl = 0.8;
    sp_plant_set_load(&pl, jl, 0.0);
    sp_plant_enable(&pl, true);
    sp_plant_set_current(&pl, 1.0);
    for (int n = 0; n < 20; n++)
        sp_plant_step(&pl, 1000);
    /* accelerating the load: the sensor carries J_load * alpha (+ offset) */
    double a = sp_plant_acceleration_rad_s2(&pl);
    ck_assert(a > 1.0);
    ck_assert_double_eq_tol(sp_plant_torque_sensor_Nm(&pl), jl * a + pl.p.torque_offset_Nm, 1e-9);
    /* held against gravity at rest: -tau_gravity + offset */
    sp_plant_t h = make(SP_TYPE_BIG, 0.0);
    sp_plant_set_load(&h, jl, -10.0);
    sp_plant_enable(&h, true);
    sp_plant_set_current(&h, sp_plant_current_for_torque_A(&h.p, 10.0));
    for (int n = 0; n < 100; n++)
        sp_plant_step(&h, 1000);
    ck_assert_double_eq_tol(h.vel_rad_s, 0.0, 1e-9);
    ck_assert_double_eq_tol(sp_plant_torque_sensor_Nm(&h), 10.0 + h.p.torque_offset_Nm, 1e-6);
}
END_TEST

START_TEST(sensor_noise_is_seeded)
{
    sp_plant_params_t p = params(SP_TYPE_SMALL);
    p.temp_noise_C = 0.5;
    p.torque_noise_Nm = 0.02;
    sp_plant_t a, b, c;
    ck_assert_int_eq(sp_plant_init(&a, &p, 0.0, 25.0, 42), SP_OK);
    ck_assert_int_eq(sp_plant_init(&b, &p, 0.0, 25.0, 42), SP_OK);
    ck_assert_int_eq(sp_plant_init(&c, &p, 0.0, 25.0, 43), SP_OK);
    double s1 = 0, s2 = 0, diff = 0;
    const int n = 4000;
    for (int k = 0; k < n; k++) {
        sp_plant_step(&a, 1000);
        sp_plant_step(&b, 1000);
        sp_plant_step(&c, 1000);
        ck_assert(sp_plant_temp_sensor_C(&a) == sp_plant_temp_sensor_C(&b));
        ck_assert(sp_plant_torque_sensor_Nm(&a) == sp_plant_torque_sensor_Nm(&b));
        diff += fabs(sp_plant_temp_sensor_C(&a) - sp_plant_temp_sensor_C(&c));
        double e = sp_plant_temp_sensor_C(&a) - 25.0;
        s1 += e;
        s2 += e * e;
    }
    ck_assert(diff > 0.0);
    double mean = s1 / n, sd = sqrt(s2 / n - mean * mean);
    ck_assert_double_eq_tol(mean, 0.0, 0.05);
    ck_assert_double_eq_tol(sd, 0.5, 0.05);
}
END_TEST

START_TEST(long_steps_are_cut_into_substeps)
{
    /* one step of an hour (close to the 2^32 us limit) equals many small
     * ones for a plant resting on its stop and heating */
    sp_plant_t a = make(SP_TYPE_FINGER, 0.0), b = make(SP_TYPE_FINGER, 0.0);
    a.p.max_substep_us = b.p.max_substep_us = 100000u;
    sp_plant_set_object(&a, true, 0.0);
    sp_plant_set_object(&b, true, 0.0);
    sp_plant_enable(&a, true);
    sp_plant_enable(&b, true);
    sp_plant_set_current(&a, 0.5);
    sp_plant_set_current(&b, 0.5);
    sp_plant_step(&a, 4294900000u); /* dt + sub-step would overflow 32 bits */
    for (int k = 0; k < 4294; k++)
        sp_plant_step(&b, 1000000u);
    sp_plant_step(&b, 900000u);
    ck_assert_double_eq_tol(sp_plant_winding_C(&a), sp_plant_winding_C(&b), 1e-6);
    ck_assert(sp_plant_winding_C(&a) > 30.0);
    ck_assert_uint_eq(a.time_us, 4294900000u);
}
END_TEST

START_TEST(unpowered_winding_brakes_beyond_no_load_speed)
{
    /* a big joint back-driven hard with the power stage off: once the
     * back-EMF exceeds the supply the diodes conduct and the winding
     * brakes, holding the speed near the no-load speed V / (Kt N) */
    sp_plant_t pl = make(SP_TYPE_BIG, 0.0);
    const double w_nl = pl.p.supply_V / (pl.p.kt_Nm_A * pl.p.gear_ratio);
    sp_plant_set_load(&pl, 1.0, -15.0); /* a horizontal upper arm's gravity */
    double i_max = 0.0;
    for (int k = 0; k < 3000; k++) {
        sp_plant_step(&pl, 1000);
        if (pl.current_A > i_max)
            i_max = pl.current_A;
    }
    /* without the diodes it would reach (15 - 1) / 1.5 = 9.3 rad/s; with
     * them, 15 - tau_c - b w - N Kt (N Kt w - V) / R = 0 */
    const double nk = pl.p.gear_ratio * pl.p.kt_Nm_A, r = sp_plant_resistance_ohm(&pl);
    const double w_ss = (15.0 - pl.p.coulomb_Nm + nk * pl.p.supply_V / r) /
                        (pl.p.viscous_Nms_rad + nk * nk / r);
    ck_assert(w_ss > w_nl && w_ss < 1.2 * w_nl);
    ck_assert_double_eq_tol(-pl.vel_rad_s, w_ss, 0.001 * w_ss);
    /* the braking current opposes the motion */
    ck_assert_double_eq_tol(pl.current_A, (nk * w_ss - pl.p.supply_V) / r, 0.01);
    ck_assert(i_max > 0.3);
    ck_assert(!pl.enabled);
}
END_TEST

static Suite *phys_plant_suite(void)
{
    Suite *s = suite_create("phys_plant");
    TCase *c = tcase_create("plant");
    tcase_set_timeout(c, 60);
    tcase_add_test(c, defaults_are_valid_and_follow_the_seed);
    tcase_add_test(c, bad_parameters_are_refused);
    tcase_add_test(c, current_follows_command_and_makes_torque);
    tcase_add_test(c, supply_voltage_limits_speed);
    tcase_add_test(c, encoder_quantises_by_one_count);
    tcase_add_test(c, backdrive_through_friction_when_unpowered);
    tcase_add_test(c, energy_dissipated_with_no_input);
    tcase_add_test(c, energy_conserved_without_friction);
    tcase_add_test(c, joint2_falls_under_gravity_energy_non_increasing);
    tcase_add_test(c, finger_stalls_on_object_at_cap_current);
    tcase_add_test(c, finger_travel_conversion);
    tcase_add_test(c, stops_hold_a_driven_joint);
    tcase_add_test(c, thermal_steady_state_is_i2r_rth);
    tcase_add_test(c, hold_at_cap_reaches_80C_in_minutes_then_cools);
    tcase_add_test(c, resistance_rises_with_temperature);
    tcase_add_test(c, torque_sensor_reads_motion_and_offset);
    tcase_add_test(c, sensor_noise_is_seeded);
    tcase_add_test(c, long_steps_are_cut_into_substeps);
    tcase_add_test(c, unpowered_winding_brakes_beyond_no_load_speed);
    suite_add_tcase(s, c);
    return s;
}

UNIT_MAIN(phys_plant_suite)
