/* can_fw.c -- the firmware's frame and the transport's (can_fw.h). */
#include "can_fw.h"

#include <string.h>

size_t can_fw_to_frame(const fw_can_frame_t *in, struct canfd_frame *out)
{
    memset(out, 0, sizeof(*out));
    if (in->flags & FW_CAN_FLAG_EXT)
        out->can_id = (in->id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    else
        out->can_id = in->id & CAN_SFF_MASK;
    out->len = in->len;
    memcpy(out->data, in->data, in->len <= CANFD_MAX_DLEN ? in->len : CANFD_MAX_DLEN);
    if (!(in->flags & FW_CAN_FLAG_FD)) {
        if (in->flags & FW_CAN_FLAG_RTR)
            out->can_id |= CAN_RTR_FLAG;
        return CAN_MTU;
    }
    if (in->flags & FW_CAN_FLAG_BRS)
        out->flags |= CANFD_BRS;
    if (in->flags & FW_CAN_FLAG_ESI)
        out->flags |= CANFD_ESI;
    return CANFD_MTU;
}

void can_fw_from_frame(const struct canfd_frame *in, size_t size, fw_can_frame_t *out)
{
    memset(out, 0, sizeof(*out));
    if (in->can_id & CAN_EFF_FLAG) {
        out->flags |= FW_CAN_FLAG_EXT;
        out->id = in->can_id & CAN_EFF_MASK;
    } else {
        out->id = in->can_id & CAN_SFF_MASK;
    }
    if (in->can_id & CAN_RTR_FLAG)
        out->flags |= FW_CAN_FLAG_RTR;
    if (in->can_id & CAN_ERR_FLAG)
        out->flags |= FW_CAN_FLAG_ERR;
    uint8_t max = CAN_MAX_DLEN;
    if (size == CANFD_MTU) {
        out->flags |= FW_CAN_FLAG_FD;
        if (in->flags & CANFD_BRS)
            out->flags |= FW_CAN_FLAG_BRS;
        if (in->flags & CANFD_ESI)
            out->flags |= FW_CAN_FLAG_ESI;
        max = CANFD_MAX_DLEN;
    }
    out->len = in->len <= max ? in->len : max;
    memcpy(out->data, in->data, out->len);
}

fw_err_t can_fw_status(const canbus_t *bus, fw_can_status_t *out)
{
    struct canbus_errstate e;
    canbus_err_state(bus, &e);
    if (!e.known)
        return FW_ERR_HAL;
    out->state = e.state == CANBUS_ERR_BUS_OFF  ? (uint8_t)FW_CAN_BUS_OFF
                 : e.state == CANBUS_ERR_PASSIVE ? (uint8_t)FW_CAN_ERROR_PASSIVE
                                                 : (uint8_t)FW_CAN_ERROR_ACTIVE;
    out->tec = (uint16_t)(e.tec > 0xFFFFu ? 0xFFFFu : e.tec);
    out->rec = (uint16_t)(e.rec > 0xFFFFu ? 0xFFFFu : e.rec);
    out->bus_off_count = e.bus_off_count;
    return FW_OK;
}
