/*
 * fw_config.c -- the per-type and per-node tables of the vendor's
 * specification (constant data) and their look-up functions.
 */
#include "fw_config.h"

#include <stddef.h>

#include "jaco2_arm.h"

/* The caps and limits are the arm's numbers (JACO2_* of jaco2_arm.h,
 * generated from firmware/od/jaco2_arm.py; docs/arm.md). The finger's speed
 * cap is the largest whole rpm of the finger motor not above 30 mm/s, the
 * same value as 0x6080 (docs/decisions.md). The acceleration limits follow
 * from the speed caps: default cap / 0.25 s, highest cap / 0.05 s. */

/* Reference plants (docs/firmware.md, jaco2_arm.h): acceleration per mA
 * of current, in mdeg/s^2 per mA. The default gains place the velocity loop
 * at 150 rad/s and its integral zero at 30 rad/s on these plants; the
 * position loop at 20 /s; the feed-forward is the inverse plant gain. */
#define BIG_ACC_PER_MA ((float)JACO2_BIG_REF_K_ACC)
#define SMALL_ACC_PER_MA ((float)JACO2_SMALL_REF_K_ACC)
#define FINGER_ACC_PER_MA ((float)JACO2_FINGER_REF_K_ACC)
#define VEL_BW_RAD_S 150.0f
#define VEL_ZERO_RAD_S 30.0f
#define POS_GAIN_1_S 20.0f

static const fw_type_params_t type_table[FW_TYPE_COUNT] = {
    [FW_TYPE_BIG] = {
        .type = FW_TYPE_BIG,
        .speed_cap_mdeg_s = JACO2_BIG_SPEED_CAP_MDEG_S,
        .current_cap_mA = JACO2_BIG_CURRENT_CAP_MA,
        .temp_max_dC = FW_CFG_TEMP_MAX_DC,
        .accel_default_mdeg_s2 = JACO2_BIG_SPEED_CAP_MDEG_S * 4,
        .accel_max_mdeg_s2 = JACO2_BIG_SPEED_CAP_MDEG_S * 20,
        .following_window_mdeg = 5000,
        .stall_window_mdeg = 1000,
        .still_speed_mdeg_s = 500,
        .torque_range_mNm = 60000,
        .kp_pos_1_s = POS_GAIN_1_S,
        .kv_mA_per_mdeg_s = VEL_BW_RAD_S / BIG_ACC_PER_MA,
        .ki_mA_per_mdeg = VEL_BW_RAD_S * VEL_ZERO_RAD_S / BIG_ACC_PER_MA,
        .kff_mA_per_mdeg_s2 = 1.0f / BIG_ACC_PER_MA,
    },
    [FW_TYPE_SMALL] = {
        .type = FW_TYPE_SMALL,
        .speed_cap_mdeg_s = JACO2_SMALL_SPEED_CAP_MDEG_S,
        .current_cap_mA = JACO2_SMALL_CURRENT_CAP_MA,
        .temp_max_dC = FW_CFG_TEMP_MAX_DC,
        .accel_default_mdeg_s2 = JACO2_SMALL_SPEED_CAP_MDEG_S * 4,
        .accel_max_mdeg_s2 = JACO2_SMALL_SPEED_CAP_MDEG_S * 20,
        .following_window_mdeg = 5000,
        .stall_window_mdeg = 1000,
        .still_speed_mdeg_s = 500,
        .torque_range_mNm = 30000,
        .kp_pos_1_s = POS_GAIN_1_S,
        .kv_mA_per_mdeg_s = VEL_BW_RAD_S / SMALL_ACC_PER_MA,
        .ki_mA_per_mdeg = VEL_BW_RAD_S * VEL_ZERO_RAD_S / SMALL_ACC_PER_MA,
        .kff_mA_per_mdeg_s2 = 1.0f / SMALL_ACC_PER_MA,
    },
    [FW_TYPE_FINGER] = {
        .type = FW_TYPE_FINGER,
        .speed_cap_mdeg_s = JACO2_FINGER_SPEED_CAP_MDEG_S,
        .current_cap_mA = JACO2_FINGER_CURRENT_CAP_MA,
        .temp_max_dC = FW_CFG_TEMP_MAX_DC,
        .accel_default_mdeg_s2 = JACO2_FINGER_SPEED_CAP_MDEG_S * 4,
        .accel_max_mdeg_s2 = JACO2_FINGER_SPEED_CAP_MDEG_S * 20,
        .following_window_mdeg = 1000000,
        .stall_window_mdeg = 200000,
        .still_speed_mdeg_s = 50000,
        .torque_range_mNm = 10000,
        .kp_pos_1_s = POS_GAIN_1_S,
        .kv_mA_per_mdeg_s = VEL_BW_RAD_S / FINGER_ACC_PER_MA,
        .ki_mA_per_mdeg = VEL_BW_RAD_S * VEL_ZERO_RAD_S / FINGER_ACC_PER_MA,
        .kff_mA_per_mdeg_s2 = 1.0f / FINGER_ACC_PER_MA,
    },
};

/* The seed's software position limits (mdeg), node 1..9. */
static const int32_t seed_min[FW_NODE_INDEX_MAX] = JACO2_POS_MIN_MDEG_BY_NODE;
static const int32_t seed_max[FW_NODE_INDEX_MAX] = JACO2_POS_MAX_MDEG_BY_NODE;

/* The seed's torque-zero pose (mdeg): [*, 180, 180, 0, 0, 180], with
 * [180, 180, 180, 180, 180, 180] also "good". */
static const int32_t zero_pose[FW_NODE_INDEX_MAX][2] = JACO2_TORQUE_ZERO_POSE_MDEG_BY_NODE;
static const uint8_t zero_pose_count[FW_NODE_INDEX_MAX] = JACO2_TORQUE_ZERO_POSE_COUNT_BY_NODE;

const fw_type_params_t *fw_config_type_params(fw_actuator_type_t type)
{
    FW_ASSERT((unsigned)type < (unsigned)FW_TYPE_COUNT);
    return &type_table[type];
}

static bool node_valid(uint8_t node_index)
{
    return node_index >= FW_NODE_INDEX_MIN && node_index <= FW_NODE_INDEX_MAX;
}

fw_err_t fw_config_node_type(uint8_t node_index, fw_actuator_type_t *type)
{
    FW_ASSERT(type != NULL);
    if (!node_valid(node_index)) {
        return FW_ERR_INVALID;
    }
    if (node_index <= 3u) {
        *type = FW_TYPE_BIG;
    } else if (node_index <= 6u) {
        *type = FW_TYPE_SMALL;
    } else {
        *type = FW_TYPE_FINGER;
    }
    return FW_OK;
}

fw_err_t fw_config_seed_limits(uint8_t node_index, int32_t *min_mdeg, int32_t *max_mdeg)
{
    FW_ASSERT(min_mdeg != NULL && max_mdeg != NULL);
    if (!node_valid(node_index)) {
        return FW_ERR_INVALID;
    }
    *min_mdeg = seed_min[node_index - 1u];
    *max_mdeg = seed_max[node_index - 1u];
    return FW_OK;
}

fw_err_t fw_config_torque_zero_pose(uint8_t node_index, int32_t pose_mdeg[2], uint8_t *count)
{
    FW_ASSERT(pose_mdeg != NULL && count != NULL);
    if (!node_valid(node_index)) {
        return FW_ERR_INVALID;
    }
    pose_mdeg[0] = zero_pose[node_index - 1u][0];
    pose_mdeg[1] = zero_pose[node_index - 1u][1];
    *count = zero_pose_count[node_index - 1u];
    return FW_OK;
}
