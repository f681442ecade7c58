/*
 * plant.c -- the physics of one simulated actuator (see plant.h for the
 * model and docs/simulation.md for where every number comes from).
 */
#include "plant.h"

#include <math.h>
#include <stddef.h>

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

/* The copper winding's resistance temperature coefficient (1/K at 20 degC). */
#define CU_TEMPCO 0.00393
/* Reference temperature of resistance_ohm. */
#define R_REF_C 25.0
/* A fixed non-zero state for a zero seed (xorshift64* cannot leave 0). */
#define RNG_ZERO_SEED 0x9E3779B97F4A7C15ull

const char *sp_err_str(sp_err_t err)
{
    switch (err) {
    case SP_OK: return "SP_OK";
    case SP_ERR_NULL: return "SP_ERR_NULL";
    case SP_ERR_TYPE: return "SP_ERR_TYPE";
    case SP_ERR_RANGE: return "SP_ERR_RANGE";
    case SP_ERR_NOT_FINITE: return "SP_ERR_NOT_FINITE";
    }
    return "SP_ERR_?";
}

const char *sp_type_name(sp_type_t type)
{
    switch (type) {
    case SP_TYPE_BIG: return "big";
    case SP_TYPE_SMALL: return "small";
    case SP_TYPE_FINGER: return "finger";
    case SP_TYPE_COUNT: break;
    }
    return "?";
}

/* ---- parameters ----------------------------------------------------------- */

/* One table of numbers per actuator type, each with its source (docs/simulation.md):
 * long, as a table is; nothing in it branches but the type. */
sp_err_t sp_plant_default_params(sp_type_t type, sp_plant_params_t *p)
{
    if (p == NULL)
        return SP_ERR_NULL;
    if ((unsigned)type >= (unsigned)SP_TYPE_COUNT)
        return SP_ERR_TYPE;
    sp_plant_params_t d = {0};
    d.type = type;
    d.tempco_per_K = CU_TEMPCO;
    d.supply_V = 24.0;
    d.current_tau_s = 0.5e-3;
    d.temp_noise_C = 0.0;
    d.torque_noise_Nm = 0.0;
    d.max_substep_us = 1000u;
    d.has_stops = false;
    d.stop_min_rad = -HUGE_VAL;
    d.stop_max_rad = HUGE_VAL;
    switch (type) {
    case SP_TYPE_BIG:
        /* seed: 36 deg/s (6 RPM), 1.5 A (jaco2_arm.h) */
        d.speed_cap_rad_s = JACO2_BIG_SPEED_CAP_DEG_S * DEG;
        d.current_cap_A = JACO2_BIG_CURRENT_CAP_A;
        d.gear_ratio = 160.0;
        d.kt_Nm_A = 0.12;               /* 19.2 N*m/A at the output */
        d.rotor_inertia_kgm2 = 5.0e-6;  /* 0.128 kg*m^2 reflected */
        d.output_inertia_kgm2 = 2.0e-3;
        d.viscous_Nms_rad = 1.5;
        d.coulomb_Nm = 1.0;
        d.stiction_Nm = 1.3;
        d.resistance_ohm = 2.0;
        d.encoder_cpr = 4096u;
        d.r_wh_K_W = 12.0;
        d.r_ha_K_W = 8.0;
        d.c_w_J_K = 7.5;
        d.c_h_J_K = 150.0;
        d.sensor_weight = 2.0 / 3.0;
        d.torque_offset_Nm = 0.75;
        break;
    case SP_TYPE_SMALL:
        /* seed: 48 deg/s (8 RPM), 1.6 A */
        d.speed_cap_rad_s = JACO2_SMALL_SPEED_CAP_DEG_S * DEG;
        d.current_cap_A = JACO2_SMALL_CURRENT_CAP_A;
        d.gear_ratio = 100.0;
        d.kt_Nm_A = 0.05;               /* 5 N*m/A at the output */
        d.rotor_inertia_kgm2 = 3.0e-6;  /* 0.03 kg*m^2 reflected */
        d.output_inertia_kgm2 = 5.0e-4;
        d.viscous_Nms_rad = 0.4;
        d.coulomb_Nm = 0.3;
        d.stiction_Nm = 0.4;
        d.resistance_ohm = 2.4;
        d.encoder_cpr = 4096u;
        d.r_wh_K_W = 9.0;
        d.r_ha_K_W = 9.0;
        d.c_w_J_K = 8.5;
        d.c_h_J_K = 100.0;
        d.sensor_weight = 1.0 - 8.0 / (9.0 * 2.4);
        d.torque_offset_Nm = -0.30;
        break;
    case SP_TYPE_FINGER:
        /* the nodes' cap: 1798 rpm of the finger motor, just below the
         * seed's 30 mm/s; 1.4 A; travel 0..18.9 mm = 0..6800 deg */
        d.speed_cap_rad_s = JACO2_FINGER_SPEED_CAP_DEG_S * DEG;
        d.current_cap_A = JACO2_FINGER_CURRENT_CAP_A;
        d.gear_ratio = 1.0;             /* the output is the finger motor */
        d.kt_Nm_A = 0.012;
        d.rotor_inertia_kgm2 = 1.5e-6;
        d.output_inertia_kgm2 = 0.2e-6; /* lead screw and finger, reflected */
        d.viscous_Nms_rad = 1.0e-5;
        d.coulomb_Nm = 2.0e-3;
        d.stiction_Nm = 2.5e-3;
        d.resistance_ohm = 3.0;
        d.encoder_cpr = 512u;
        d.r_wh_K_W = 10.0;
        d.r_ha_K_W = 10.0;
        d.c_w_J_K = 6.0;
        d.c_h_J_K = 60.0;
        d.sensor_weight = 1.0 - 8.0 / (10.0 * 3.0);
        d.torque_offset_Nm = 1.0e-3;
        d.has_stops = true;             /* fully open / fully closed */
        d.stop_min_rad = -90.0 * DEG;
        d.stop_max_rad = (SP_FINGER_TRAVEL_DEG + 90.0) * DEG;
        break;
    case SP_TYPE_COUNT:
        return SP_ERR_TYPE;
    }
    *p = d;
    return SP_OK;
}

sp_err_t sp_plant_params_for_node(unsigned node_id, sp_plant_params_t *p)
{
    /* torque-sensor offsets per node: fixed, different, within a few
     * percent of each type's rated torque */
    static const double offset_Nm[9] = {0.75, -0.52, 0.61, -0.30, 0.22, -0.17,
                                        1.0e-3, -1.5e-3, 0.8e-3};
    if (p == NULL)
        return SP_ERR_NULL;
    if (node_id < 1u || node_id > 9u)
        return SP_ERR_RANGE;
    sp_type_t t = node_id <= 3u ? SP_TYPE_BIG : (node_id <= 6u ? SP_TYPE_SMALL : SP_TYPE_FINGER);
    sp_err_t e = sp_plant_default_params(t, p);
    if (e != SP_OK)
        return e;
    p->torque_offset_Nm = offset_Nm[node_id - 1u];
    if (node_id == 2u) {
        p->has_stops = true;
        p->stop_min_rad = 45.0 * DEG;
        p->stop_max_rad = 315.0 * DEG;
    } else if (node_id == 3u) {
        p->has_stops = true;
        p->stop_min_rad = 14.0 * DEG;
        p->stop_max_rad = 346.0 * DEG;
    }
    return SP_OK;
}

static bool fin(double x) { return isfinite(x) != 0; }

sp_err_t sp_plant_check_params(const sp_plant_params_t *p)
{
    if (p == NULL)
        return SP_ERR_NULL;
    if ((unsigned)p->type >= (unsigned)SP_TYPE_COUNT)
        return SP_ERR_TYPE;
    const double v[] = {p->speed_cap_rad_s, p->current_cap_A, p->gear_ratio, p->kt_Nm_A,
                        p->rotor_inertia_kgm2, p->output_inertia_kgm2, p->viscous_Nms_rad,
                        p->coulomb_Nm, p->stiction_Nm, p->resistance_ohm, p->tempco_per_K,
                        p->supply_V, p->current_tau_s, p->r_wh_K_W, p->r_ha_K_W, p->c_w_J_K,
                        p->c_h_J_K, p->sensor_weight, p->temp_noise_C, p->torque_offset_Nm,
                        p->torque_noise_Nm};
    for (size_t k = 0; k < sizeof v / sizeof v[0]; k++)
        if (!fin(v[k]))
            return SP_ERR_NOT_FINITE;
    if (p->has_stops && (isnan(p->stop_min_rad) || isnan(p->stop_max_rad)))
        return SP_ERR_NOT_FINITE;
    if (p->speed_cap_rad_s <= 0.0 || p->current_cap_A <= 0.0 || p->gear_ratio < 1.0 ||
        p->kt_Nm_A <= 0.0 || p->rotor_inertia_kgm2 <= 0.0 || p->output_inertia_kgm2 < 0.0 ||
        p->viscous_Nms_rad < 0.0 || p->coulomb_Nm < 0.0 || p->stiction_Nm < p->coulomb_Nm ||
        p->resistance_ohm <= 0.0 || p->tempco_per_K < 0.0 || p->supply_V <= 0.0 ||
        p->current_tau_s <= 0.0 || p->r_wh_K_W <= 0.0 || p->r_ha_K_W <= 0.0 ||
        p->c_w_J_K <= 0.0 || p->c_h_J_K <= 0.0 || p->sensor_weight < 0.0 ||
        p->sensor_weight > 1.0 || p->temp_noise_C < 0.0 || p->torque_noise_Nm < 0.0 ||
        p->encoder_cpr == 0u || p->max_substep_us == 0u)
        return SP_ERR_RANGE;
    if (p->has_stops && !(p->stop_min_rad < p->stop_max_rad))
        return SP_ERR_RANGE;
    return SP_OK;
}

/* ---- noise ------------------------------------------------------------------ */

static uint64_t rng_next(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *s = x;
    return x * 0x2545F4914F6CDD1Dull;
}

/* Uniform in [0, 1). */
static double rng_unit(uint64_t *s) { return (double)(rng_next(s) >> 11) * 0x1.0p-53; }

/* Approximately standard normal (Irwin-Hall, 12 uniforms): bounded at +-6,
 * no libm call, the same on every machine. */
static double rng_gauss(uint64_t *s)
{
    double acc = 0.0;
    for (int k = 0; k < 12; k++)
        acc += rng_unit(s);
    return acc - 6.0;
}

/* ---- life cycle --------------------------------------------------------------- */

static double upper_stop(const sp_plant_t *pl)
{
    double hi = pl->p.has_stops ? pl->p.stop_max_rad : HUGE_VAL;
    if (pl->has_object && pl->object_rad < hi)
        hi = pl->object_rad;
    return hi;
}

static double lower_stop(const sp_plant_t *pl)
{
    return pl->p.has_stops ? pl->p.stop_min_rad : -HUGE_VAL;
}

static double temp_sensor_true(const sp_plant_t *pl)
{
    return pl->t_house_C + pl->p.sensor_weight * (pl->t_wind_C - pl->t_house_C);
}

static void sample_sensors(sp_plant_t *pl)
{
    double tn = rng_gauss(&pl->rng);
    double qn = rng_gauss(&pl->rng);
    pl->temp_sample_C = temp_sensor_true(pl) + pl->p.temp_noise_C * tn;
    pl->torque_sample_Nm = pl->joint_torque_Nm + pl->p.torque_offset_Nm + pl->p.torque_noise_Nm * qn;
}

sp_err_t sp_plant_init(sp_plant_t *pl, const sp_plant_params_t *p, double pos_rad,
                       double ambient_C, uint64_t seed)
{
    if (pl == NULL)
        return SP_ERR_NULL;
    sp_err_t e = sp_plant_check_params(p);
    if (e != SP_OK)
        return e;
    if (!fin(pos_rad) || !fin(ambient_C))
        return SP_ERR_NOT_FINITE;
    if (p->has_stops && (pos_rad < p->stop_min_rad || pos_rad > p->stop_max_rad))
        return SP_ERR_RANGE;
    sp_plant_t z = {0};
    z.p = *p;
    z.pos_rad = pos_rad;
    z.stuck = true;
    z.t_wind_C = ambient_C;
    z.t_house_C = ambient_C;
    z.t_amb_C = ambient_C;
    z.rng = seed != 0u ? seed : RNG_ZERO_SEED;
    *pl = z;
    sample_sensors(pl);
    return SP_OK;
}

void sp_plant_enable(sp_plant_t *pl, bool on)
{
    pl->enabled = on;
    if (!on)
        pl->current_A = 0.0;
}

sp_err_t sp_plant_set_current(sp_plant_t *pl, double cmd_A)
{
    if (!fin(cmd_A))
        return SP_ERR_NOT_FINITE;
    pl->cmd_A = cmd_A;
    return SP_OK;
}

sp_err_t sp_plant_set_load(sp_plant_t *pl, double inertia_kgm2, double torque_Nm)
{
    if (!fin(inertia_kgm2) || !fin(torque_Nm))
        return SP_ERR_NOT_FINITE;
    if (inertia_kgm2 < 0.0)
        return SP_ERR_RANGE;
    pl->load_inertia_kgm2 = inertia_kgm2;
    pl->ext_torque_Nm = torque_Nm;
    return SP_OK;
}

sp_err_t sp_plant_set_object(sp_plant_t *pl, bool present, double pos_rad)
{
    if (present && !fin(pos_rad))
        return SP_ERR_NOT_FINITE;
    pl->has_object = present;
    pl->object_rad = present ? pos_rad : 0.0;
    return SP_OK;
}

sp_err_t sp_plant_set_ambient(sp_plant_t *pl, double ambient_C)
{
    if (!fin(ambient_C))
        return SP_ERR_NOT_FINITE;
    pl->t_amb_C = ambient_C;
    return SP_OK;
}

/* ---- the step -------------------------------------------------------------- */

static double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

double sp_plant_resistance_ohm(const sp_plant_t *pl)
{
    double r = pl->p.resistance_ohm * (1.0 + pl->p.tempco_per_K * (pl->t_wind_C - R_REF_C));
    /* far below the reference a linear law would go to zero */
    double rmin = 0.1 * pl->p.resistance_ohm;
    return r > rmin ? r : rmin;
}

/* One integration sub-step, in the order the model needs (current, torques,
 * friction, motion, end stops, heat, sensors): one piece, as the order is
 * the model. */
static void substep(sp_plant_t *pl, double h, double k_cur)
{
    const sp_plant_params_t *p = &pl->p;
    const double n = p->gear_ratio;
    const double j = n * n * p->rotor_inertia_kgm2 + p->output_inertia_kgm2 + pl->load_inertia_kgm2;
    const double r = sp_plant_resistance_ohm(pl);

    /* current: the loop follows the command within the supply voltage
     * against the back-EMF; with the power stage off the bridge's
     * free-wheeling diodes still conduct once the back-EMF exceeds the
     * supply (the winding brakes a joint back-driven that fast) */
    {
        double i = pl->enabled ? pl->current_A + (pl->cmd_A - pl->current_A) * k_cur : 0.0;
        const double emf = p->kt_Nm_A * n * pl->vel_rad_s;
        const double imax = (p->supply_V - emf) / r;
        const double imin = (-p->supply_V - emf) / r;
        if (i > imax)
            i = imax;
        if (i < imin)
            i = imin;
        pl->current_A = i;
    }

    /* mechanics at the output */
    const double tau_a = n * p->kt_Nm_A * pl->current_A + pl->ext_torque_Nm;
    const double w0 = pl->vel_rad_s;
    const double damp = 1.0 + h * p->viscous_Nms_rad / j;
    double w;
    if (pl->stuck) {
        if (fabs(tau_a) <= p->stiction_Nm) {
            w = 0.0;
        } else {
            double s = sgn(tau_a);
            w = h * (tau_a - s * p->coulomb_Nm) / j / damp;
            pl->stuck = false;
        }
    } else {
        double s = sgn(w0);
        w = (w0 + h * (tau_a - s * p->coulomb_Nm) / j) / damp;
        if (w * s <= 0.0) { /* friction stops the motion, never reverses it */
            w = 0.0;
            pl->stuck = true;
        }
    }
    double x = pl->pos_rad + h * w;

    /* end stops and the object: inelastic */
    pl->stop_torque_Nm = 0.0;
    const double hi = upper_stop(pl);
    const double lo = lower_stop(pl);
    if (x >= hi) {
        x = hi;
        if (w > 0.0) {
            w = 0.0;
            pl->stuck = true;
        }
        if (w == 0.0 && tau_a > 0.0)
            pl->stop_torque_Nm = -tau_a;
    } else if (x <= lo) {
        x = lo;
        if (w < 0.0) {
            w = 0.0;
            pl->stuck = true;
        }
        if (w == 0.0 && tau_a < 0.0)
            pl->stop_torque_Nm = -tau_a;
    }

    /* bookkeeping: losses, work, acceleration, the joint torque */
    pl->dissipated_J += (p->coulomb_Nm * fabs(w) + p->viscous_Nms_rad * w * w) * h;
    pl->work_in_J += tau_a * w * h;
    pl->acc_rad_s2 = (w - w0) / h;
    pl->vel_rad_s = w;
    pl->pos_rad = x;
    pl->joint_torque_Nm = pl->load_inertia_kgm2 * pl->acc_rad_s2 - pl->ext_torque_Nm - pl->stop_torque_Nm;

    /* two-node thermal model (explicit Euler; h << the time constants) */
    const double pw = pl->current_A * pl->current_A * r;
    const double q_wh = (pl->t_wind_C - pl->t_house_C) / p->r_wh_K_W;
    const double q_ha = (pl->t_house_C - pl->t_amb_C) / p->r_ha_K_W;
    pl->t_wind_C += h * (pw - q_wh) / p->c_w_J_K;
    pl->t_house_C += h * (q_wh - q_ha) / p->c_h_J_K;
    pl->copper_loss_J += pw * h;
}

void sp_plant_step(sp_plant_t *pl, uint32_t dt_us)
{
    if (dt_us == 0u)
        return;
    const uint32_t maxs = pl->p.max_substep_us;
    const uint32_t nsub = dt_us / maxs + (dt_us % maxs != 0u ? 1u : 0u); /* no overflow */
    const double h = (double)dt_us * 1e-6 / (double)nsub;
    const double k_cur = 1.0 - exp(-h / pl->p.current_tau_s);
    for (uint32_t k = 0; k < nsub; k++)
        substep(pl, h, k_cur);
    pl->time_us += dt_us;
    sample_sensors(pl);
}

/* ---- readouts ------------------------------------------------------------- */

double sp_plant_position_rad(const sp_plant_t *pl) { return pl->pos_rad; }
double sp_plant_velocity_rad_s(const sp_plant_t *pl) { return pl->vel_rad_s; }
double sp_plant_acceleration_rad_s2(const sp_plant_t *pl) { return pl->acc_rad_s2; }

double sp_plant_counts_per_rev(const sp_plant_params_t *p)
{
    return p->gear_ratio * (double)p->encoder_cpr;
}

double sp_plant_encoder_resolution_rad(const sp_plant_params_t *p)
{
    return 2.0 * PI / sp_plant_counts_per_rev(p);
}

int64_t sp_plant_encoder_counts(const sp_plant_t *pl)
{
    return (int64_t)floor(pl->pos_rad * sp_plant_counts_per_rev(&pl->p) / (2.0 * PI));
}

double sp_plant_counts_to_rad(const sp_plant_params_t *p, int64_t counts)
{
    return (double)counts * sp_plant_encoder_resolution_rad(p);
}

double sp_plant_current_A(const sp_plant_t *pl) { return pl->current_A; }

double sp_plant_motor_torque_Nm(const sp_plant_t *pl)
{
    return pl->p.gear_ratio * pl->p.kt_Nm_A * pl->current_A;
}

double sp_plant_current_for_torque_A(const sp_plant_params_t *p, double torque_Nm)
{
    return torque_Nm / (p->gear_ratio * p->kt_Nm_A);
}

double sp_plant_torque_for_current_Nm(const sp_plant_params_t *p, double current_A)
{
    return current_A * p->gear_ratio * p->kt_Nm_A;
}

double sp_plant_torque_sensor_Nm(const sp_plant_t *pl) { return pl->torque_sample_Nm; }
double sp_plant_temp_sensor_C(const sp_plant_t *pl) { return pl->temp_sample_C; }
double sp_plant_winding_C(const sp_plant_t *pl) { return pl->t_wind_C; }
double sp_plant_housing_C(const sp_plant_t *pl) { return pl->t_house_C; }

double sp_plant_steady_winding_C(const sp_plant_params_t *p, double current_A, double ambient_C)
{
    const double rth = p->r_wh_K_W + p->r_ha_K_W;
    const double g = current_A * current_A * p->resistance_ohm * rth;
    const double den = 1.0 - p->tempco_per_K * g;
    if (den <= 0.0)
        return HUGE_VAL;
    return ambient_C + g * (1.0 + p->tempco_per_K * (ambient_C - R_REF_C)) / den;
}

double sp_plant_inertia_kgm2(const sp_plant_t *pl)
{
    const double n = pl->p.gear_ratio;
    return n * n * pl->p.rotor_inertia_kgm2 + pl->p.output_inertia_kgm2 + pl->load_inertia_kgm2;
}

double sp_plant_kinetic_energy_J(const sp_plant_t *pl)
{
    return 0.5 * sp_plant_inertia_kgm2(pl) * pl->vel_rad_s * pl->vel_rad_s;
}

bool sp_plant_at_stop(const sp_plant_t *pl)
{
    return pl->pos_rad >= upper_stop(pl) || pl->pos_rad <= lower_stop(pl);
}

double sp_finger_mm_from_rad(double rad)
{
    return rad / DEG * (SP_FINGER_TRAVEL_MM / SP_FINGER_TRAVEL_DEG);
}

double sp_finger_rad_from_mm(double mm)
{
    return mm * (SP_FINGER_TRAVEL_DEG / SP_FINGER_TRAVEL_MM) * DEG;
}
