/* co_402.c -- CiA 402 drive on top of the firmware core and the CiA 301
 * node (see co_402.h). */
#include "co_402.h"

#include <string.h>

/* ---- EMCY mapping of the core's faults and limits -------------------------- */
typedef struct emcy_map {
    uint32_t bits;
    uint16_t code;
    uint8_t er;
    bool fault;          /* from the fault mask (else the limit mask) */
} emcy_map_t;

/* A sag past a software limit while powered (the reference held at the limit,
 * the load stronger than the current cap): bits of this layer, beside the
 * core's limits (the core's position-limit bits shifted by 16, so that the
 * EMCY's byte 3 is the core's limit code: 0 below min, 1 above max). */
#define SAG_SHIFT 16u
#define SAG_MIN (FW_LIMIT_POS_MIN << SAG_SHIFT)
#define SAG_MAX (FW_LIMIT_POS_MAX << SAG_SHIFT)
_Static_assert((FW_LIMIT_ALL >> SAG_SHIFT) == 0u, "the sag bits overlap the core's limits");
_Static_assert((uint64_t)CO_OD_CMD_TIMEOUT_MAX_MS * 1000u == FW_CFG_CMD_TIMEOUT_MAX_US,
               "0x2040's high limit (jaco2_od.py) differs from the core's maximum");

#define SENSOR_FAULTS FW_FAULT_SENSORS
#define KNOWN_FAULTS (FW_FAULT_OVER_TEMP | FW_FAULT_OVER_CURRENT | SENSOR_FAULTS)

static const emcy_map_t emcy_table[] = {
    {FW_FAULT_OVER_TEMP, CO_EMCY_OVER_TEMP, CO_EMCY_OVER_TEMP_ER, true},
    {FW_FAULT_OVER_CURRENT, CO_EMCY_OVER_CURRENT, CO_EMCY_OVER_CURRENT_ER, true},
    {SENSOR_FAULTS, CO_EMCY_SENSOR, CO_EMCY_SENSOR_ER, true},
    {FW_FAULT_ALL & ~KNOWN_FAULTS, CO_EMCY_GENERIC, CO_EMCY_GENERIC_ER, true},
    {FW_LIMIT_POS_MIN | FW_LIMIT_POS_MAX | FW_LIMIT_OUTSIDE, CO_EMCY_POS_LIMIT,
     CO_EMCY_POS_LIMIT_ER, false},
    {FW_LIMIT_SPEED, CO_EMCY_SPEED_LIMIT, CO_EMCY_SPEED_LIMIT_ER, false},
    {FW_LIMIT_CURRENT, CO_EMCY_CURRENT_LIMIT, CO_EMCY_CURRENT_LIMIT_ER, false},
    {FW_LIMIT_STALL, CO_EMCY_STALL, CO_EMCY_STALL_ER, false},
    {FW_LIMIT_DERATING, CO_EMCY_DERATING, CO_EMCY_DERATING_ER, false},
    {FW_LIMIT_CMD_TIMEOUT, CO_EMCY_CMD_TIMEOUT, CO_EMCY_CMD_TIMEOUT_ER, false},
    {FW_LIMIT_FOLLOWING, CO_EMCY_FOLLOWING, CO_EMCY_FOLLOWING_ER, false},
    {SAG_MIN | SAG_MAX, CO_EMCY_POS_SAG, CO_EMCY_POS_SAG_ER, false},
};
#define N_MAP (sizeof emcy_table / sizeof emcy_table[0])
_Static_assert(N_MAP <= CO_402_N_EMCY, "CO_402_N_EMCY too small");

static uint8_t lowest_code(uint32_t mask)
{
    for (uint8_t i = 0; i < 32u; i++) {
        if ((mask & (1u << i)) != 0u) {
            return i;
        }
    }
    return 0xFF;
}

/* SAG_MIN / SAG_MAX: powered, and the actual position more than
 * CO_402_SAG_MARGIN_MDEG past the software limit (0x607D). */
static uint32_t sag_bits(const co_402_t *d)
{
    if (!fw_actuator_is_enabled(&d->act)) {
        return 0;   /* unpowered outside the range: the core's FW_LIMIT_OUTSIDE */
    }
    int32_t min;
    int32_t max;
    fw_actuator_pos_limits(&d->act, &min, &max);
    int64_t pos = fw_actuator_position_mdeg(&d->act);
    if (pos < (int64_t)min - CO_402_SAG_MARGIN_MDEG) {
        return SAG_MIN;
    }
    if (pos > (int64_t)max + CO_402_SAG_MARGIN_MDEG) {
        return SAG_MAX;
    }
    return 0;
}

static void emcy_update(co_402_t *d, uint32_t sag)
{
    uint32_t faults = fw_actuator_faults(&d->act);
    uint32_t limits = fw_actuator_limits(&d->act) | sag;
    if ((faults | limits | d->emcy_on) == 0u) {
        /* Nothing wanted, nothing raised (the usual tick): every entry is
         * stable, as the loop below would find. */
        memset(d->emcy_stable, 0, sizeof d->emcy_stable);
        return;
    }
    for (unsigned i = 0; i < N_MAP; i++) {
        const emcy_map_t *m = &emcy_table[i];
        uint32_t hit = (m->fault ? faults : limits) & m->bits;
        bool want = hit != 0u;
        bool on = (d->emcy_on & (1u << i)) != 0u;
        if (want == on) {
            d->emcy_stable[i] = 0;
            continue;
        }
        if (!m->fault && ++d->emcy_stable[i] < CO_402_LIMIT_DEBOUNCE_TICKS) {
            continue;
        }
        d->emcy_stable[i] = 0;
        if (want) {
            (void)co_emcy_raise(&d->node.emcy, m->code, m->er,
                                (uint8_t)(lowest_code(hit) % SAG_SHIFT));
            d->emcy_on |= 1u << i;
        } else {
            co_emcy_clear(&d->node.emcy, m->code);
            d->emcy_on &= ~(1u << i);
        }
    }
}

/* ---- helpers ------------------------------------------------------------------ */
uint8_t co_402_kind_of(uint8_t node_id)
{
    if (node_id >= 1u && node_id <= 3u) {
        return CO_OD_KIND_BIG;
    }
    if (node_id >= 4u && node_id <= 6u) {
        return CO_OD_KIND_SMALL;
    }
    if (node_id >= 7u && node_id <= 9u) {
        return CO_OD_KIND_FINGER;
    }
    return 0xFF;
}

static uint32_t abort_of(fw_err_t e)
{
    switch (e) {
    case FW_OK: return 0;
    case FW_ERR_TOO_HIGH: return CO_SDO_AB_VALUE_HIGH;
    case FW_ERR_TOO_LOW: return CO_SDO_AB_VALUE_LOW;
    case FW_ERR_INVALID:
    case FW_ERR_AWAY: return CO_SDO_AB_VALUE_RANGE;
    case FW_ERR_STATE:
    case FW_ERR_FAULT:
    case FW_ERR_MOVING:
    case FW_ERR_POSITION:
    case FW_ERR_TOO_HOT: return CO_SDO_AB_DEVICE_STATE;
    default: return CO_SDO_AB_STORE;
    }
}

static int32_t clamp16(int64_t v)
{
    return v > 32767 ? 32767 : (v < -32768 ? -32768 : (int32_t)v);
}

static int8_t mode(const co_402_t *d) { return (int8_t)d->node.od.ram.modes_of_operation; }

/* Speed cap of the core from 0x6080 (rpm of the output = 6000 mdeg/s). */
static int32_t speed_cap_of_rpm(const co_402_t *d, uint32_t rpm)
{
    int64_t cap = (int64_t)rpm * 6000;
    int64_t type_cap = d->act.type->speed_cap_mdeg_s;
    return (int32_t)(cap > type_cap ? type_cap : cap);
}

static void enable(co_402_t *d)
{
    if (fw_actuator_enable(&d->act, d->now_us) == FW_OK) {
        /* The drive holds where it is: the target object follows. */
        d->node.od.ram.target_position = (uint32_t)fw_actuator_position_mdeg(&d->act);
        d->pp_ack = false;
        d->state = CO_402_OPERATION_ENABLED;
        (void)fw_actuator_set_speed_cap(&d->act, speed_cap_of_rpm(d, d->node.od.ram.max_motor_speed_rpm));
    }
}

static void power_off(co_402_t *d, co_402_state_t next)
{
    fw_actuator_disable(&d->act);
    d->state = next;
}

static void quick_stop(co_402_t *d)
{
    int16_t opt = (int16_t)d->node.od.ram.quick_stop_option;
    if (opt == 0) {
        power_off(d, CO_402_SWITCH_ON_DISABLED);
        return;
    }
    fw_actuator_stop(&d->act);
    d->qs_stay = opt >= 5;
    d->state = CO_402_QUICK_STOP_ACTIVE;
}

/* Communication lost (bus-off): a controlled stop on the ramp, then hold,
 * powered, in quick stop active whatever 0x605A says (the safety rule:
 * lost communication never lets a joint go limp); enable operation takes
 * it back (transition 16). */
static void hold(co_402_t *d)
{
    fw_actuator_stop(&d->act);
    d->qs_stay = true;
    d->state = CO_402_QUICK_STOP_ACTIVE;
}

static bool stopped(const co_402_t *d)
{
    return fw_actuator_ref_velocity_mdeg_s(&d->act) == 0;
}

/* ---- controlword ---------------------------------------------------------------- */
static void apply_cw(co_402_t *d, uint16_t cw, bool reset_edge)
{
    bool shutdown = (cw & 0x87u) == 0x06u;
    bool switch_on = (cw & 0x8Fu) == 0x07u;
    bool enable_op = (cw & 0x8Fu) == 0x0Fu;
    bool disable_v = (cw & 0x82u) == 0x00u;
    bool qstop = (cw & 0x86u) == 0x02u;
    switch (d->state) {
    case CO_402_SWITCH_ON_DISABLED:
        if (shutdown) {
            d->state = CO_402_READY_TO_SWITCH_ON;
        }
        break;
    case CO_402_READY_TO_SWITCH_ON:
        if (switch_on || enable_op) {
            d->state = CO_402_SWITCHED_ON;       /* 3 */
            if (enable_op) {
                enable(d);                        /* 3 then 4 */
            }
        } else if (disable_v || qstop) {
            d->state = CO_402_SWITCH_ON_DISABLED; /* 7 */
        }
        break;
    case CO_402_SWITCHED_ON:
        if (enable_op) {
            enable(d);                            /* 4 */
        } else if (shutdown) {
            d->state = CO_402_READY_TO_SWITCH_ON; /* 6 */
        } else if (disable_v || qstop) {
            d->state = CO_402_SWITCH_ON_DISABLED; /* 10 */
        }
        break;
    case CO_402_OPERATION_ENABLED:
        if (switch_on) {
            power_off(d, CO_402_SWITCHED_ON);     /* 5 */
        } else if (shutdown) {
            power_off(d, CO_402_READY_TO_SWITCH_ON); /* 8 */
        } else if (disable_v) {
            power_off(d, CO_402_SWITCH_ON_DISABLED); /* 9 */
        } else if (qstop) {
            quick_stop(d);                        /* 11 */
        }
        break;
    case CO_402_QUICK_STOP_ACTIVE:
        if (disable_v) {
            power_off(d, CO_402_SWITCH_ON_DISABLED); /* 12 */
        } else if (enable_op && d->qs_stay) {
            /* 16: the drive goes on from where the stop left it (the core's
             * target is the stop point; the object follows, no jump). */
            int32_t at = fw_actuator_target_mdeg(&d->act);
            d->node.od.ram.target_position = (uint32_t)at;
            /* ... which ends the core's hold (command timeout, following). */
            if (fw_actuator_set_target(&d->act, at, d->now_us) != FW_OK) {
                d->cnt.targets_refused++;
            }
            d->pp_ack = false;
            d->state = CO_402_OPERATION_ENABLED;
        }
        break;
    case CO_402_FAULT:
        if (reset_edge) {
            d->comm_fault = false;
            if (fw_actuator_fault_reset(&d->act) == FW_OK) {
                d->state = CO_402_SWITCH_ON_DISABLED; /* 15 */
            }
        }
        break;
    default:
        break;
    }
}

static void pp_setpoint(co_402_t *d, uint16_t cw, uint16_t old)
{
    if (mode(d) != CO_402_MODE_PP || d->state != CO_402_OPERATION_ENABLED) {
        d->pp_ack = false;
        return;
    }
    if ((cw & 0x0100u) != 0u) {
        fw_actuator_stop(&d->act);               /* halt */
    }
    if ((cw & 0x10u) == 0u) {
        d->pp_ack = false;
        return;
    }
    if ((old & 0x10u) != 0u) {
        return;                                   /* no rising edge */
    }
    int64_t target = (int32_t)d->node.od.ram.target_position;
    if ((cw & 0x40u) != 0u) {
        target += fw_actuator_position_mdeg(&d->act);   /* relative */
    }
    if (target > INT32_MAX) {
        target = INT32_MAX;
    } else if (target < INT32_MIN) {
        target = INT32_MIN;
    }
    int32_t cap = speed_cap_of_rpm(d, d->node.od.ram.max_motor_speed_rpm);
    int32_t pv = (int32_t)(d->node.od.ram.profile_velocity > (uint32_t)cap ? (uint32_t)cap
                                                                   : d->node.od.ram.profile_velocity);
    (void)fw_actuator_set_speed_cap(&d->act, pv);
    if (fw_actuator_set_target(&d->act, (int32_t)target, d->now_us) == FW_OK) {
        d->pp_ack = true;
    } else {
        d->cnt.targets_refused++;
    }
}

/* ---- automatic transitions --------------------------------------------------- */
static void sm_auto(co_402_t *d)
{
    uint32_t faults = fw_actuator_faults(&d->act);
    if ((faults != 0u || d->comm_fault) && d->state != CO_402_FAULT_REACTION_ACTIVE &&
        d->state != CO_402_FAULT) {
        d->state = CO_402_FAULT_REACTION_ACTIVE;  /* 13 */
        d->reaction_stop = false;
        int16_t opt = (int16_t)d->node.od.ram.fault_reaction_option;
        if (faults == 0u && opt != 0 && fw_actuator_is_enabled(&d->act)) {
            fw_actuator_stop(&d->act);            /* the output may stay on: stop first */
            d->reaction_stop = true;
        }
    }
    if (d->state == CO_402_OPERATION_ENABLED &&
        (fw_actuator_limits(&d->act) & FW_LIMIT_FOLLOWING) != 0u) {
        /* The drive could not follow: the core stops and holds it, powered;
         * the drive holds in quick stop active whatever 0x605A says, until
         * the master's enable operation (16). */
        d->qs_stay = true;
        d->state = CO_402_QUICK_STOP_ACTIVE;
    }
    switch (d->state) {
    case CO_402_FAULT_REACTION_ACTIVE:
        if (!d->reaction_stop || stopped(d) || fw_actuator_faults(&d->act) != 0u) {
            power_off(d, CO_402_FAULT);           /* 14 */
        }
        break;
    case CO_402_QUICK_STOP_ACTIVE:
        if (!d->qs_stay && stopped(d)) {
            power_off(d, CO_402_SWITCH_ON_DISABLED); /* 12 */
        }
        break;
    case CO_402_NOT_READY:
        d->state = CO_402_SWITCH_ON_DISABLED;     /* 1 */
        break;
    default:
        break;
    }
    /* Commands act when the controlword is received (SDO or RPDO), not as a
     * level here: a quick stop or power-off caused by 0x6007 must not be
     * undone by the controlword the master last sent. */
}

/* ---- statusword and reported objects ------------------------------------------ */
static uint16_t statusword_of(const co_402_t *d, uint32_t sag, bool hb_loss);

/* Bit 10 (target reached) of the statusword: running, at rest on the target
 * as commanded (a target clipped at a limit is not reached; bit 11 says why). */
static inline uint16_t target_bit(const co_402_t *d)
{
    if (d->state != CO_402_OPERATION_ENABLED && d->state != CO_402_QUICK_STOP_ACTIVE) {
        return 0;
    }
    int64_t err = (int64_t)fw_actuator_target_mdeg(&d->act) - fw_actuator_position_mdeg(&d->act);
    if (err < 0) {
        err = -err;
    }
    return (err <= CO_402_TARGET_WINDOW_MDEG && fw_actuator_target_reached(&d->act) &&
            fw_actuator_effective_target_mdeg(&d->act) == fw_actuator_target_mdeg(&d->act))
               ? CO_402_SW_TARGET
               : 0u;
}

uint16_t co_402_statusword(const co_402_t *d)
{
    return statusword_of(d, sag_bits(d), co_emcy_active(&d->node.emcy, CO_EMCY_HB_LOSS));
}

/* The statusword with the sag bits (sag_bits()) and the heartbeat loss already known. */
static uint16_t statusword_of(const co_402_t *d, uint32_t sag, bool hb_loss)
{
    static const uint16_t base[] = {
        [CO_402_NOT_READY] = 0x0000,
        [CO_402_SWITCH_ON_DISABLED] = CO_402_SW_SO_DISABLED,
        [CO_402_READY_TO_SWITCH_ON] = CO_402_SW_READY | CO_402_SW_QUICK_STOP | CO_402_SW_VOLTAGE,
        [CO_402_SWITCHED_ON] = CO_402_SW_READY | CO_402_SW_SWITCHED_ON | CO_402_SW_QUICK_STOP |
                               CO_402_SW_VOLTAGE,
        [CO_402_OPERATION_ENABLED] = CO_402_SW_READY | CO_402_SW_SWITCHED_ON |
                                     CO_402_SW_OP_ENABLED | CO_402_SW_QUICK_STOP |
                                     CO_402_SW_VOLTAGE,
        [CO_402_QUICK_STOP_ACTIVE] = CO_402_SW_READY | CO_402_SW_SWITCHED_ON |
                                     CO_402_SW_OP_ENABLED | CO_402_SW_VOLTAGE,
        [CO_402_FAULT_REACTION_ACTIVE] = CO_402_SW_READY | CO_402_SW_SWITCHED_ON |
                                         CO_402_SW_OP_ENABLED | CO_402_SW_FAULT,
        [CO_402_FAULT] = CO_402_SW_FAULT,
    };
    uint16_t sw = (uint16_t)(base[d->state] | CO_402_SW_REMOTE);
    uint32_t limits = fw_actuator_limits(&d->act);
    if (limits != 0u) {
        sw |= CO_402_SW_LIMIT;
    }
    if (sag != 0u) {
        sw |= CO_402_SW_LIMIT;
    }
    /* Warning: a limit that stops or weakens the drive, or a communication
     * event (heartbeat lost: the quick stop of 0x6007 holds the drive). */
    if ((limits & (FW_LIMIT_DERATING | FW_LIMIT_STALL | FW_LIMIT_CMD_TIMEOUT |
                   FW_LIMIT_FOLLOWING)) != 0u ||
        sag != 0u || hb_loss) {
        sw |= CO_402_SW_WARNING;
    }
    sw |= target_bit(d);
    if (mode(d) == CO_402_MODE_CSP) {
        if (d->state == CO_402_OPERATION_ENABLED &&
            (limits & (FW_LIMIT_POS_MIN | FW_LIMIT_POS_MAX | FW_LIMIT_OUTSIDE)) == 0u) {
            sw |= CO_402_SW_OMS12;                /* target position followed */
        }
    } else if (d->pp_ack) {
        sw |= CO_402_SW_OMS12;                    /* set-point acknowledge */
    }
    if ((limits & FW_LIMIT_FOLLOWING) != 0u) {
        sw |= CO_402_SW_OMS13;
    }
    return sw;
}

/* What a command may change at once: the statusword and the error code
 * (the measured values change only at the core's tick). sag: sag_bits(). */
static void update_status(co_402_t *d, uint32_t sag)
{
    co_od_ram_t *r = &d->node.od.ram;
    const fw_actuator_t *a = &d->act;
    const bool hb_loss = co_emcy_active(&d->node.emcy, CO_EMCY_HB_LOSS);
    r->statusword = statusword_of(d, sag, hb_loss);
    r->modes_display = r->modes_of_operation;
    uint32_t faults = fw_actuator_faults(a);
    uint16_t code = 0;
    if (faults != 0u) {
        for (unsigned i = 0; i < N_MAP; i++) {
            if (emcy_table[i].fault && (faults & emcy_table[i].bits) != 0u) {
                code = emcy_table[i].code;
                break;
            }
        }
    } else if (d->comm_fault) {
        code = d->comm_fault_code;
    } else if ((fw_actuator_limits(a) & FW_LIMIT_FOLLOWING) != 0u) {
        code = CO_EMCY_FOLLOWING;   /* stopped and holding: it could not follow */
    } else if (hb_loss) {
        code = CO_EMCY_HB_LOSS;     /* the reason of a quick stop by 0x6007 */
    } else if ((fw_actuator_limits(a) & FW_LIMIT_CMD_TIMEOUT) != 0u) {
        code = CO_EMCY_CMD_TIMEOUT; /* stopped and holding: no new target */
    }
    r->error_code = code;
    d->status_fresh = true;
}

/* Every reported object from the drive; returns the sag bits it used. */
static uint32_t update_od(co_402_t *d)
{
    co_od_ram_t *r = &d->node.od.ram;
    const fw_actuator_t *a = &d->act;
    uint32_t sag = sag_bits(d);
    update_status(d, sag);
    r->position_demand = (uint32_t)fw_actuator_reference_mdeg(a);
    r->position_actual = (uint32_t)fw_actuator_position_mdeg(a);
    r->velocity_actual = (uint32_t)fw_actuator_velocity_mdeg_s(a);
    uint32_t rated = r->rated_current_mA != 0u ? r->rated_current_mA : 1u;
    uint32_t rated_t = r->rated_torque_mNm != 0u ? r->rated_torque_mNm : 1u;
    r->current_actual_permille = (uint16_t)clamp16((int64_t)fw_actuator_current_mA(a) * 1000 / (int64_t)rated);
    r->torque_actual_permille = (uint16_t)clamp16((int64_t)fw_actuator_torque_mNm(a) * 1000 / (int64_t)rated_t);
    r->temperature_dC = (uint16_t)fw_actuator_winding_temp_dC(a);
    r->derated_cap_permille = (uint16_t)clamp16((int64_t)fw_actuator_derated_cap_mA(a) * 1000 / (int64_t)rated);
    int32_t acc[3];
    fw_actuator_accel_mm_s2(a, acc);
    r->accel_x = (uint16_t)clamp16(acc[0]);
    r->accel_y = (uint16_t)clamp16(acc[1]);
    r->accel_z = (uint16_t)clamp16(acc[2]);
    return sag;
}

/* ---- hooks of the node ---------------------------------------------------------- */
static uint32_t check_write(void *ctx, co_node_t *node, const co_od_entry_t *e, uint32_t v)
{
    co_402_t *d = ctx;
    (void)node;
    if (e->index == 0x607A) {
        return 0;   /* the target, every cycle in CSP: any value (the core clips it) */
    }
    int64_t sv;   /* the value as its type reads it, where a case needs it */
    switch (e->index) {
    case 0x6060:
        /* 0: "no mode change" (a master's PDO that carries no mode). */
        sv = co_od_to_int(e, v);
        return (sv == 0 || sv == CO_402_MODE_PP || sv == CO_402_MODE_CSP) ? 0u
                                                                           : CO_SDO_AB_VALUE_RANGE;
    case 0x605A:
        sv = co_od_to_int(e, v);
        return (sv == 3 || sv == 4) ? CO_SDO_AB_VALUE_RANGE : 0u;
    case 0x607D: {
        sv = co_od_to_int(e, v);
        d->status_fresh = false;   /* the limits: the sag bits */
        const co_od_entry_t *fe = co_od_find(0x607D, e->sub, NULL);
        int32_t factory = (int32_t)co_od_factory(fe, d->node.od.kind, d->node.od.node_id);
        int32_t min = (int32_t)d->node.od.ram.pos_limit_min;
        int32_t max = (int32_t)d->node.od.ram.pos_limit_max;
        if (e->sub == 1u) {
            if (sv < factory) {
                return CO_SDO_AB_VALUE_LOW;       /* widening past the factory value */
            }
            if (sv >= max) {
                return CO_SDO_AB_MAX_LT_MIN;
            }
            min = (int32_t)sv;
        } else {
            if (sv > factory) {
                return CO_SDO_AB_VALUE_HIGH;
            }
            if (sv <= min) {
                return CO_SDO_AB_MAX_LT_MIN;
            }
            max = (int32_t)sv;
        }
        fw_err_t rc = fw_actuator_set_pos_limits(&d->act, min, max);
        return rc == FW_ERR_INVALID ? CO_SDO_AB_MAX_LT_MIN : abort_of(rc);
    }
    case 0x6080:
        return abort_of(fw_actuator_set_speed_cap(&d->act, speed_cap_of_rpm(d, v)));
    case 0x6073: {
        int64_t mA = (int64_t)d->node.od.ram.rated_current_mA * v / 1000;
        return abort_of(fw_actuator_set_current_cap(&d->act, (int32_t)mA));
    }
    case 0x2030:
        return abort_of(fw_actuator_zero_torque(&d->act));
    case 0x1010:
        /* CiA 301: a wrong signature is refused with 0x08000020; a flash
         * erase may hold the loop for milliseconds: not while driving. */
        if (e->sub != 1u || v != CO_OD_STORE_SIGNATURE) {
            return CO_SDO_AB_STORE;
        }
        if (d->state == CO_402_OPERATION_ENABLED) {
            return CO_SDO_AB_DEVICE_STATE;
        }
        return abort_of(fw_actuator_calib_save(&d->act));
    case 0x1011:
        if (e->sub != 1u || v != CO_OD_RESTORE_SIGNATURE) {
            return CO_SDO_AB_STORE;
        }
        if (d->state == CO_402_OPERATION_ENABLED) {
            return CO_SDO_AB_DEVICE_STATE;
        }
        return abort_of(fw_actuator_calib_clear(&d->act));
    case 0x2040:
        return abort_of(fw_actuator_set_cmd_timeout(&d->act, v * 1000u, d->now_us));
    default:
        return 0;
    }
}

static void written(void *ctx, co_node_t *node, const co_od_entry_t *e)
{
    co_402_t *d = ctx;
    if (e->index == 0x607A) {   /* a target: every cycle in CSP, first */
        if (mode(d) == CO_402_MODE_CSP && d->state == CO_402_OPERATION_ENABLED) {
            if (fw_actuator_set_target(&d->act, (int32_t)node->od.ram.target_position, d->now_us) != FW_OK) {
                d->cnt.targets_refused++;
            }
        }
        if (d->status_fresh) {
            /* a target changes no measured value, and of the status only bit 10 */
            node->od.ram.statusword =
                (uint16_t)((node->od.ram.statusword & ~CO_402_SW_TARGET) | target_bit(d));
        } else {
            update_status(d, sag_bits(d));
        }
        return;
    }
    switch (e->index) {
    case 0x6040: {
        uint16_t cw = node->od.ram.controlword;
        uint16_t old = d->cw;
        bool edge = (cw & 0x80u) != 0u && (old & 0x80u) == 0u;
        d->cw = cw;
        fw_actuator_command_refresh(&d->act, d->now_us);   /* 0x2040: the master is there */
        apply_cw(d, cw, edge);
        pp_setpoint(d, cw, old);
        break;
    }
    case 0x6060:
        if (node->od.ram.modes_of_operation == 0u) {
            node->od.ram.modes_of_operation = node->od.ram.modes_display;   /* no mode change */
            break;
        }
        if (node->od.ram.modes_display == node->od.ram.modes_of_operation) {
            break;   /* the same mode again (an RPDO that carries it): nothing changes */
        }
        node->od.ram.modes_display = node->od.ram.modes_of_operation;
        d->pp_ack = false;
        if (mode(d) == CO_402_MODE_CSP) {
            (void)fw_actuator_set_speed_cap(&d->act, speed_cap_of_rpm(d, node->od.ram.max_motor_speed_rpm));
        }
        break;
    case 0x1010:
    case 0x1011:
        /* done (check_write); read back: 1, "on command" */
        node->od.ram.store_all = 1u;
        node->od.ram.restore_all = 1u;
        break;
    default:
        break;
    }
    (void)update_od(d);
}

/* The stored calibration (0x1010), if the board has storage and it holds
 * a valid record; else the defaults stay (nothing stored, or 0x1011). */
static void load_calibration(co_402_t *d)
{
    if (d->hal.nvm_read != NULL) {
        (void)fw_actuator_calib_load(&d->act);
    }
}

static void on_event(void *ctx, co_node_t *node, co_event_t ev, uint32_t arg)
{
    co_402_t *d = ctx;
    (void)arg;
    d->status_fresh = false;   /* an event may change what the status shows */
    if (ev == CO_EV_SYNC) {
        return;   /* every cycle: nothing more to do (the cases below are rare) */
    }
    switch (ev) {
    case CO_EV_HB_LOSS: {
        int16_t opt = (int16_t)node->od.ram.abort_connection_option;
        if (opt == 1) {
            d->comm_fault = true;
            d->comm_fault_code = CO_EMCY_HB_LOSS;
        } else if (opt == 2) {
            if (d->state == CO_402_READY_TO_SWITCH_ON || d->state == CO_402_SWITCHED_ON ||
                d->state == CO_402_OPERATION_ENABLED || d->state == CO_402_QUICK_STOP_ACTIVE) {
                power_off(d, CO_402_SWITCH_ON_DISABLED);
            }
        } else if (opt == 3 && d->state == CO_402_OPERATION_ENABLED) {
            quick_stop(d);
        }
        break;
    }
    case CO_EV_BUS_OFF:
        if (d->state == CO_402_OPERATION_ENABLED) {
            hold(d);
        }
        break;
    case CO_EV_RPDO_TIMEOUT:
        /* The master's PDOs stay away: a controlled stop, then hold, powered;
         * the next target goes on (EMCY 0x8250 from the node). */
        if (d->state == CO_402_OPERATION_ENABLED) {
            fw_actuator_stop(&d->act);
        }
        break;
    case CO_EV_RESET_NODE: {
        /* The application restarts: a fresh actuator with the factory
         * configuration (the objects go back to their factory values too),
         * drive switched off. */
        fw_actuator_cfg_t cfg;
        fw_actuator_disable(&d->act);
        if (fw_actuator_config_default(&cfg, node->od.node_id) != FW_OK) {
            cfg = d->act.cfg;
        }
        (void)fw_actuator_init(&d->act, &cfg, &d->hal, d->now_us);   /* 0x6080: at enable */
        load_calibration(d);
        d->state = CO_402_SWITCH_ON_DISABLED;
        d->cw = 0;
        d->comm_fault = false;
        d->pp_ack = false;
        d->emcy_on = 0;
        memset(d->emcy_stable, 0, sizeof d->emcy_stable);
        break;
    }
    default:
        break;
    }
}

/* ---- LSS store configuration: 8 bytes of the HAL's storage after the core's
 * calibration record: "LSS", version 1, node ID, bit timing index, and the two
 * complemented as a check. ---------------------------------------------------------- */
_Static_assert(CO_402_LSS_NVM_OFFSET + 8u <= FW_HAL_NVM_MIN_SIZE, "the LSS record must fit the HAL's storage");

static void lss_record(uint8_t rec[8], uint8_t node_id, uint8_t bit_timing)
{
    const uint8_t r[8] = {'L', 'S', 'S', 1u, node_id, bit_timing, (uint8_t)~node_id,
                          (uint8_t)~bit_timing};
    memcpy(rec, r, sizeof r);
}

static int lss_store(void *ctx, uint8_t node_id, uint8_t bit_timing)
{
    co_402_t *d = ctx;
    uint8_t rec[8];
    lss_record(rec, node_id, bit_timing);
    return d->hal.nvm_write(d->hal.ctx, CO_402_LSS_NVM_OFFSET, rec, sizeof rec) == FW_OK ? 0 : -1;
}

bool co_402_lss_stored(const fw_hal_t *hal, uint8_t *node_id, uint8_t *bit_timing)
{
    uint8_t rec[8], want[8];
    if (hal == NULL || hal->nvm_read == NULL ||
        hal->nvm_read(hal->ctx, CO_402_LSS_NVM_OFFSET, rec, sizeof rec) != FW_OK) {
        return false;
    }
    lss_record(want, rec[4], rec[5]);
    if (memcmp(rec, want, sizeof rec) != 0) {
        return false;
    }
    *node_id = rec[4];
    *bit_timing = rec[5];
    return true;
}

/* ---- public ---------------------------------------------------------------------- */
co_err_t co_402_init(co_402_t *d, uint8_t node_id, const fw_hal_t *hal, uint32_t now_us)
{
    if (hal == NULL) {
        return CO_ERR_ARG;
    }
    return co_402_init_tx(d, node_id, hal, hal->can_send, hal->ctx, now_us);
}

co_err_t co_402_init_tx(co_402_t *d, uint8_t node_id, const fw_hal_t *hal,
                        fw_err_t (*tx)(void *ctx, const fw_can_frame_t *frame), void *tx_ctx,
                        uint32_t now_us)
{
    uint8_t kind = co_402_kind_of(node_id);
    if (d == NULL || hal == NULL || tx == NULL || kind == 0xFFu) {
        return CO_ERR_ARG;
    }
    memset(d, 0, sizeof *d);
    d->hal = *hal;
    d->now_us = now_us;
    fw_actuator_cfg_t cfg;
    if (fw_actuator_config_default(&cfg, node_id) != FW_OK ||
        fw_actuator_init(&d->act, &cfg, hal, now_us) != FW_OK) {
        return CO_ERR_ARG;
    }
    load_calibration(d);
    co_node_cfg_t ncfg = {
        /* the node's frames are the HAL's (co_frame_t): they go out as they are */
        .node_id = node_id, .kind = kind, .send = tx, .send_ctx = tx_ctx,
        .app = {.ctx = d, .check_write = check_write, .written = written, .event = on_event,
                .lss_store = hal->nvm_write != NULL ? lss_store : NULL},
        .fd_bus = hal->can_fd != NULL && hal->can_fd(hal->ctx),
    };
    d->state = CO_402_NOT_READY;
    co_err_t rc = co_node_init(&d->node, &ncfg, now_us);
    if (rc != CO_OK) {
        return rc;
    }
    /* The core's caps follow the factory values of the objects. */
    (void)fw_actuator_set_speed_cap(&d->act, speed_cap_of_rpm(d, d->node.od.ram.max_motor_speed_rpm));
    d->state = CO_402_SWITCH_ON_DISABLED;
    (void)update_od(d);
    return CO_OK;
}

void co_402_rx(co_402_t *d, const fw_can_frame_t *f, uint32_t now_us)
{
    d->now_us = now_us;
    bool fd = (f->flags & FW_CAN_FLAG_FD) != 0u;
    if ((f->flags & (FW_CAN_FLAG_EXT | FW_CAN_FLAG_RTR | FW_CAN_FLAG_ERR)) != 0u ||
        f->len > (fd ? FW_CAN_FD_MAX_LEN : 8u)) {
        d->cnt.rx_not_classic++;
        return;
    }
    co_node_rx(&d->node, f, now_us);   /* the HAL's frame is the stack's (co_frame_t) */
}

void co_402_process(co_402_t *d, uint32_t now_us)
{
    d->now_us = now_us;
    if (d->hal.can_receive != NULL) {
        fw_can_frame_t f;
        for (int i = 0; i < 64; i++) {
            int got = d->hal.can_receive(d->hal.ctx, &f);
            if (got < 0) {
                d->cnt.rx_errors++;
                break;
            }
            if (got == 0) {
                break;
            }
            co_402_rx(d, &f, now_us);
        }
    }
    d->status_fresh = false;   /* the tick changes what the status shows (update_od) */
    fw_actuator_tick(&d->act, now_us);
    sm_auto(d);
    emcy_update(d, update_od(d));
    co_node_process(&d->node, now_us);
}

co_402_state_t co_402_state(const co_402_t *d) { return d->state; }

const char *co_402_state_name(co_402_state_t s)
{
    switch (s) {
    case CO_402_NOT_READY: return "NOT READY TO SWITCH ON";
    case CO_402_SWITCH_ON_DISABLED: return "SWITCH ON DISABLED";
    case CO_402_READY_TO_SWITCH_ON: return "READY TO SWITCH ON";
    case CO_402_SWITCHED_ON: return "SWITCHED ON";
    case CO_402_OPERATION_ENABLED: return "OPERATION ENABLED";
    case CO_402_QUICK_STOP_ACTIVE: return "QUICK STOP ACTIVE";
    case CO_402_FAULT_REACTION_ACTIVE: return "FAULT REACTION ACTIVE";
    case CO_402_FAULT: return "FAULT";
    default: return "?";
    }
}
