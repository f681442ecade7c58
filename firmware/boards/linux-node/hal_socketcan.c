/* hal_socketcan.c -- see hal_socketcan.h. */
#define _GNU_SOURCE /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp): POSIX and Linux APIs */
#include "hal_socketcan.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

int hal_socketcan_open(hal_socketcan_t *h, const char *ifname)
{
    memset(h, 0, sizeof *h);
    h->fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (h->fd < 0) {
        perror("socket(PF_CAN)");
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    (void)snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(h->fd, SIOCGIFINDEX, &ifr) < 0) {
        (void)fprintf(stderr, "%s: ", ifname);
        perror("SIOCGIFINDEX");
        close(h->fd);
        return -1;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(h->fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        perror("bind");
        close(h->fd);
        return -1;
    }
    int fl = fcntl(h->fd, F_GETFL);
    if (fl < 0 || fcntl(h->fd, F_SETFL, fl | O_NONBLOCK) < 0) {
        perror("fcntl");
        close(h->fd);
        return -1;
    }
    return 0;
}

void hal_socketcan_close(hal_socketcan_t *h)
{
    if (h->fd >= 0) {
        close(h->fd);
        h->fd = -1;
    }
}

static fw_err_t can_send(void *ctx, const fw_can_frame_t *f)
{
    hal_socketcan_t *h = ctx;
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id & CAN_SFF_MASK;
    if (f->flags & FW_CAN_FLAG_EXT) {
        cf.can_id = (f->id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    }
    cf.can_dlc = f->len <= 8u ? f->len : 8u;
    memcpy(cf.data, f->data, cf.can_dlc);
    if (write(h->fd, &cf, sizeof cf) != (ssize_t)sizeof cf) {
        h->tx_errors++;
        return FW_ERR_HAL;
    }
    return FW_OK;
}

static int can_receive(void *ctx, fw_can_frame_t *f)
{
    hal_socketcan_t *h = ctx;
    struct can_frame cf;
    ssize_t n = read(h->fd, &cf, sizeof cf);
    if (n < 0) {
        return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : FW_ERR_HAL;
    }
    if (n != (ssize_t)sizeof cf) {
        return FW_ERR_HAL;
    }
    memset(f, 0, sizeof *f);
    f->flags = 0;
    if (cf.can_id & CAN_EFF_FLAG) {
        f->flags |= FW_CAN_FLAG_EXT;
        f->id = cf.can_id & CAN_EFF_MASK;
    } else {
        f->id = cf.can_id & CAN_SFF_MASK;
    }
    if (cf.can_id & CAN_RTR_FLAG) {
        f->flags |= FW_CAN_FLAG_RTR;
    }
    if (cf.can_id & CAN_ERR_FLAG) {
        f->flags |= FW_CAN_FLAG_ERR;
    }
    f->len = cf.can_dlc <= 8 ? cf.can_dlc : 8;
    memcpy(f->data, cf.data, f->len);
    return 1;
}

/* The plant side of the HAL. */
static fw_err_t encoder_read(void *ctx, int32_t *pos)
{
    hal_socketcan_t *h = ctx;
    if (h->plant->encoder_fail) {
        return FW_ERR_SENSOR;
    }
    *pos = (int32_t)h->plant->ref.pos_mdeg;
    return FW_OK;
}

static fw_err_t current_read(void *ctx, int32_t *mA)
{
    hal_socketcan_t *h = ctx;
    *mA = h->plant->on ? h->plant->cmd_mA : 0;
    return FW_OK;
}

static fw_err_t torque_read(void *ctx, int32_t *mNm)
{
    const plant_t *p = ((hal_socketcan_t *)ctx)->plant;
    *mNm = sp_ref_plant_torque_mNm(&p->ref, p->on ? p->cmd_mA : 0);
    return FW_OK;
}

static void output_set(void *ctx, int32_t mA) { ((hal_socketcan_t *)ctx)->plant->cmd_mA = mA; }
static void output_enable(void *ctx, bool on) { ((hal_socketcan_t *)ctx)->plant->on = on; }

void hal_socketcan_fill(fw_hal_t *hal, hal_socketcan_t *h, plant_t *plant)
{
    memset(hal, 0, sizeof *hal);
    h->plant = plant;
    hal->ctx = h;
    hal->can_send = can_send;
    hal->can_receive = can_receive;
    hal->encoder_read = encoder_read;
    hal->current_read = current_read;
    hal->torque_read = torque_read;
    hal->output_set = output_set;
    hal->output_enable = output_enable;
}
