/*
 * plant.h -- the physics of one simulated actuator: motor, gearbox, friction,
 * winding current, encoder, temperatures, torque sensor, end stops.
 *
 * One sp_plant_t per actuator (six joints, three fingers). Pure C11: no I/O,
 * no heap, no globals; the caller owns every instance and passes the time
 * step in. The same inputs and seed give the same outputs, bit for bit.
 *
 * Coordinates and units (SI inside, everywhere in this module):
 *   - position, velocity, acceleration of the *output* in rad, rad/s,
 *     rad/s^2, signed like the arm's own angles (the seed's positive
 *     direction, Figure 5). A finger's output is the finger motor's shaft:
 *     0 .. 6800 deg of it close the finger over its travel (JACO2_FINGER_TRAVEL_MM).
 *   - torques at the output in N*m, positive in the positive direction;
 *   - current in A (positive current drives the position up), temperatures
 *     in degC, time steps in microseconds.
 *
 * Model (per sub-step h, see docs/simulation.md for the numbers):
 *   J   = N^2 * J_rotor + J_output + J_load                 (reflected inertia)
 *   tau = N * Kt * i  +  tau_ext  -  friction(omega)        (at the output)
 *   friction = b * omega + Coulomb * sign(omega); breakaway (stiction) when
 *   still; friction never reverses a motion (it stops it).
 *   Semi-implicit Euler: omega first (viscous term implicit), then theta.
 *   End stops (mechanical range, an object in a finger) are inelastic: the
 *   output stops there and the stop carries the torque that pushes into it.
 *   Current: the board's current loop follows the command with a first-order
 *   lag, within what the supply voltage allows against the back-EMF:
 *   |R*i + Ke*omega_motor| <= V_supply (Ke = Kt in SI units). With the power
 *   stage off the command is 0, and the bridge's diodes still conduct once
 *   |Ke*omega_motor| > V_supply: a joint back-driven past its no-load speed
 *   is braked by its own winding.
 *   Thermal, two nodes: winding (C_w) --R_wh-- housing (C_h) --R_ha-- ambient,
 *   heated by i^2 * R(T_w), R(T) = R_25 * (1 + alpha_Cu * (T - 25)).
 *   Temperature sensor: between winding and housing,
 *   T_s = T_h + w * (T_w - T_h), plus optional seeded noise.
 *   Torque sensor: between the gearbox output and the load, it reads the
 *   torque the output exerts on the load, J_load * alpha - tau_ext - tau_stop,
 *   plus a fixed offset (and optional seeded noise).
 *   Encoder: on the motor shaft, cpr counts per motor turn, referenced so
 *   that count 0 is output angle 0: counts = floor(theta * N * cpr / 2pi).
 *
 * Costs: sp_plant_step() is O(number of sub-steps), a few dozen flops each;
 * the readouts are O(1) and read what the last step sampled.
 *
 * Contracts: every sp_plant_t pointer must point at an instance that
 * sp_plant_init() accepted (functions returning sp_err_t also answer
 * SP_ERR_NULL where documented; the others do not check). Functions that
 * take a value refuse NaN and infinities with SP_ERR_NOT_FINITE and change
 * nothing then. One instance is not re-entrant; distinct instances are
 * independent (no shared state).
 */
#ifndef SP_PLANT_H
#define SP_PLANT_H

#include <stdbool.h>
#include <stdint.h>

#include "jaco2_arm.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Result of every function that may refuse: 0 is success. */
typedef enum sp_err {
    SP_OK = 0,
    SP_ERR_NULL = -1,    /* a NULL pointer where an object is required */
    SP_ERR_TYPE = -2,    /* actuator type outside sp_type_t */
    SP_ERR_RANGE = -3,   /* a parameter or argument out of its range */
    SP_ERR_NOT_FINITE = -4 /* NaN or infinity given */
} sp_err_t;

/* "SP_OK", "SP_ERR_RANGE", ...; "SP_ERR_?" outside the enum. */
const char *sp_err_str(sp_err_t err);

/* The three actuator types of the arm (same order as the firmware's). */
typedef enum sp_type {
    SP_TYPE_BIG = 0,    /* joints 1-3, 75 mm actuators */
    SP_TYPE_SMALL = 1,  /* joints 4-6, 58 mm actuators */
    SP_TYPE_FINGER = 2, /* fingers 1-3, through the finger motor */
    SP_TYPE_COUNT = 3
} sp_type_t;

/* "big", "small", "finger"; "?" outside the enum. */
const char *sp_type_name(sp_type_t type);

/* Finger travel (seed): 0..JACO2_FINGER_TRAVEL_MM over 0..6800 deg of the finger motor. */
#define SP_FINGER_TRAVEL_MM JACO2_FINGER_TRAVEL_MM
#define SP_FINGER_TRAVEL_DEG JACO2_FINGER_TRAVEL_DEG

/* Constant description of one actuator. sp_plant_default_params() fills it
 * from the seed and the documented engineering choices (docs/simulation.md);
 * a caller may change any field and check it with sp_plant_check_params(). */
typedef struct sp_plant_params {
    sp_type_t type;
    /* seed limits (informative for the plant; the firmware enforces them) */
    double speed_cap_rad_s;   /* maximum commanded speed */
    double current_cap_A;     /* maximum repetitive current */
    /* motor and gearbox */
    double gear_ratio;        /* N: motor turns per output turn, >= 1 */
    double kt_Nm_A;           /* motor torque constant = back-EMF V*s/rad */
    double rotor_inertia_kgm2;/* rotor + gearbox input stage, motor side */
    double output_inertia_kgm2; /* gearbox output and flange, output side */
    double viscous_Nms_rad;   /* viscous friction at the output */
    double coulomb_Nm;        /* sliding (Coulomb) friction at the output */
    double stiction_Nm;       /* breakaway friction at the output, >= coulomb */
    /* electrical */
    double resistance_ohm;    /* winding resistance at 25 degC */
    double tempco_per_K;      /* resistance temperature coefficient */
    double supply_V;          /* bus voltage of the power stage */
    double current_tau_s;     /* closed-loop time constant of the current loop */
    /* encoder */
    uint32_t encoder_cpr;     /* counts per motor turn (after quadrature) */
    /* thermal */
    double r_wh_K_W;          /* winding to housing */
    double r_ha_K_W;          /* housing to ambient */
    double c_w_J_K;           /* winding heat capacity */
    double c_h_J_K;           /* housing heat capacity */
    double sensor_weight;     /* 0 = sensor at the housing, 1 = in the winding */
    double temp_noise_C;      /* standard deviation of the sensor noise, >= 0 */
    /* torque sensor */
    double torque_offset_Nm;  /* fixed offset (the torque-zero procedure removes it) */
    double torque_noise_Nm;   /* standard deviation, >= 0 */
    /* mechanical end stops (inclusive range of the output) */
    bool has_stops;
    double stop_min_rad;
    double stop_max_rad;
    /* integration: the step is cut into sub-steps of at most this length */
    uint32_t max_substep_us;
} sp_plant_params_t;

/* One actuator's state. Read it through the functions below; the fields are
 * public so that a test or a board can inspect them, not to be written. */
typedef struct sp_plant {
    sp_plant_params_t p;
    double pos_rad;
    double vel_rad_s;
    double acc_rad_s2;        /* over the last sub-step */
    double current_A;         /* winding current */
    double cmd_A;             /* current command */
    bool enabled;             /* power stage on */
    bool stuck;               /* held by static friction */
    double load_inertia_kgm2; /* from the arm (sp_plant_set_load) */
    double ext_torque_Nm;     /* gravity and other external torque on the load */
    bool has_object;          /* an object stops the output from above */
    double object_rad;
    double stop_torque_Nm;    /* torque the stop/object takes (reaction, signed) */
    double joint_torque_Nm;   /* what the torque sensor sees, offset excluded */
    double t_wind_C;
    double t_house_C;
    double t_amb_C;
    double temp_sample_C;     /* last sensor samples (noise drawn at the step) */
    double torque_sample_Nm;
    double dissipated_J;      /* friction and viscous losses, since init */
    double work_in_J;         /* work of motor and external torque, since init */
    double copper_loss_J;     /* heat produced in the winding, since init */
    uint64_t time_us;         /* simulated time since init */
    uint64_t rng;             /* noise generator state (xorshift64*) */
} sp_plant_t;

/* Defaults of one actuator type. SP_OK or SP_ERR_NULL / SP_ERR_TYPE. */
sp_err_t sp_plant_default_params(sp_type_t type, sp_plant_params_t *p);

/* Defaults of one node of the arm, node_id 1..9 (1-6 joints, 7-9 fingers):
 * the type's defaults plus the node's own mechanical stops (joint 2:
 * 45..315 deg, joint 3: 14..346 deg, 5 deg beyond the seed's software
 * limits; fingers: 0.25 mm beyond 0 and their travel) and its own torque-sensor
 * offset. SP_ERR_NULL, SP_ERR_RANGE for another node_id. */
sp_err_t sp_plant_params_for_node(unsigned node_id, sp_plant_params_t *p);

/* SP_OK, or SP_ERR_NULL, SP_ERR_TYPE, SP_ERR_NOT_FINITE, SP_ERR_RANGE (a
 * non-positive ratio, constant, inertia, resistance, capacity; negative
 * friction or noise; stiction below Coulomb; sensor weight outside [0,1];
 * stop_min >= stop_max; zero encoder resolution or sub-step). */
sp_err_t sp_plant_check_params(const sp_plant_params_t *p);

/* Start at rest at pos_rad, all temperatures at ambient_C, power stage
 * off, no load, no object. seed feeds the sensor noise (any value; 0 is
 * replaced by a fixed constant). Refuses what check_params refuses, a
 * non-finite position or ambient, or a position outside the stops. */
sp_err_t sp_plant_init(sp_plant_t *pl, const sp_plant_params_t *p, double pos_rad,
                       double ambient_C, uint64_t seed);

/* Power stage on/off. Off: no current is driven (0 at once) and the output
 * is free (back-drive through friction), up to the speed where the
 * back-EMF exceeds the supply and the diodes conduct. */
void sp_plant_enable(sp_plant_t *pl, bool on);

/* Current command in A (the board's current loop follows it). A non-finite
 * value is refused with SP_ERR_NOT_FINITE and the command is unchanged. */
sp_err_t sp_plant_set_current(sp_plant_t *pl, double cmd_A);

/* What the arm puts on the output: the load's inertia about the axis
 * (>= 0) and the external torque (gravity, contact), both for the next
 * steps. SP_ERR_RANGE for a negative inertia, SP_ERR_NOT_FINITE. */
sp_err_t sp_plant_set_load(sp_plant_t *pl, double inertia_kgm2, double torque_Nm);

/* An object that stops the output at pos_rad (from below: a closing
 * finger). present = false removes it. SP_ERR_NOT_FINITE for a NaN. */
sp_err_t sp_plant_set_object(sp_plant_t *pl, bool present, double pos_rad);

/* Ambient temperature from now on. SP_ERR_NOT_FINITE. */
sp_err_t sp_plant_set_ambient(sp_plant_t *pl, double ambient_C);

/* Advance by dt_us (0 does nothing). Deterministic. */
void sp_plant_step(sp_plant_t *pl, uint32_t dt_us);

/* ---- readouts (O(1), const) -------------------------------------------- */

double sp_plant_position_rad(const sp_plant_t *pl);
double sp_plant_velocity_rad_s(const sp_plant_t *pl);
double sp_plant_acceleration_rad_s2(const sp_plant_t *pl);

/* Encoder count (motor shaft, floor-quantised, 0 at output angle 0). */
int64_t sp_plant_encoder_counts(const sp_plant_t *pl);
/* Counts per output turn (N * cpr) and the angle of one count in rad. */
double sp_plant_counts_per_rev(const sp_plant_params_t *p);
double sp_plant_encoder_resolution_rad(const sp_plant_params_t *p);
/* The output angle an encoder count stands for (rad). */
double sp_plant_counts_to_rad(const sp_plant_params_t *p, int64_t counts);

/* The current the board measures (A): the winding current. */
double sp_plant_current_A(const sp_plant_t *pl);
/* Motor torque at the output, N * Kt * i (N*m). */
double sp_plant_motor_torque_Nm(const sp_plant_t *pl);
/* The inverse: the current that makes torque_Nm at the output, and the
 * torque a current makes (no friction). */
double sp_plant_current_for_torque_A(const sp_plant_params_t *p, double torque_Nm);
double sp_plant_torque_for_current_Nm(const sp_plant_params_t *p, double current_A);

/* Torque sensor sample: joint torque + offset (+ noise). */
double sp_plant_torque_sensor_Nm(const sp_plant_t *pl);
/* Temperature sensor sample (degC), and the two model nodes. */
double sp_plant_temp_sensor_C(const sp_plant_t *pl);
double sp_plant_winding_C(const sp_plant_t *pl);
double sp_plant_housing_C(const sp_plant_t *pl);
/* Winding resistance at the present winding temperature (ohm). */
double sp_plant_resistance_ohm(const sp_plant_t *pl);
/* Steady-state winding temperature for a constant current (degC), solving
 * dT = i^2 R(T) (R_wh + R_ha); +infinity when no steady state exists
 * (thermal runaway: alpha * i^2 * R_25 * R_th >= 1). */
double sp_plant_steady_winding_C(const sp_plant_params_t *p, double current_A,
                                 double ambient_C);

/* Kinetic energy of the reflected inertia and the load, 1/2 J omega^2 (J). */
double sp_plant_kinetic_energy_J(const sp_plant_t *pl);
/* Total inertia at the output now (kg*m^2). */
double sp_plant_inertia_kgm2(const sp_plant_t *pl);
/* True when the output rests against an end stop or the object. */
bool sp_plant_at_stop(const sp_plant_t *pl);

/* Finger conversions: finger motor angle (rad) <-> finger travel (mm). */
double sp_finger_mm_from_rad(double rad);
double sp_finger_rad_from_mm(double mm);

#ifdef __cplusplus
}
#endif

#endif /* SP_PLANT_H */
