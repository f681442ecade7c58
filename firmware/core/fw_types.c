/*
 * fw_types.c -- names of the error codes and actuator types.
 */
#include "fw_types.h"

const char *fw_err_str(fw_err_t err)
{
    switch (err) {
    case FW_OK: return "FW_OK";
    case FW_ERR_TOO_HIGH: return "FW_ERR_TOO_HIGH";
    case FW_ERR_TOO_LOW: return "FW_ERR_TOO_LOW";
    case FW_ERR_INVALID: return "FW_ERR_INVALID";
    case FW_ERR_STATE: return "FW_ERR_STATE";
    case FW_ERR_FAULT: return "FW_ERR_FAULT";
    case FW_ERR_MOVING: return "FW_ERR_MOVING";
    case FW_ERR_POSITION: return "FW_ERR_POSITION";
    case FW_ERR_TOO_HOT: return "FW_ERR_TOO_HOT";
    case FW_ERR_AWAY: return "FW_ERR_AWAY";
    case FW_ERR_NO_HAL: return "FW_ERR_NO_HAL";
    case FW_ERR_HAL: return "FW_ERR_HAL";
    case FW_ERR_NVM: return "FW_ERR_NVM";
    case FW_ERR_SENSOR: return "FW_ERR_SENSOR";
    case FW_ERR_BUSY: return "FW_ERR_BUSY";
    default: return "FW_ERR_?";
    }
}

const char *fw_type_name(fw_actuator_type_t type)
{
    switch (type) {
    case FW_TYPE_BIG: return "big";
    case FW_TYPE_SMALL: return "small";
    case FW_TYPE_FINGER: return "finger";
    case FW_TYPE_COUNT:
    default: return "?";
    }
}
