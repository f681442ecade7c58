/* hal_socketcan.c -- see hal_socketcan.h. */
#define _GNU_SOURCE /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp): POSIX and Linux APIs */
#include "hal_socketcan.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "can_fw.h"

int hal_socketcan_open(hal_socketcan_t *h, const char *spec)
{
    memset(h, 0, sizeof *h);
    /* CAN FD where the spec asks for it (socketcan-fd:IFNAME) or the
     * simulated bus carries it (docs/decisions.md, "CAN FD"); sends never
     * wait on the bus. */
    const struct canbus_opts o = {.name = "jaco2-node", .nonblock = 1};
    char err[256];
    h->bus = canbus_open(spec, &o, err, sizeof err);
    if (h->bus == NULL) {
        int e = errno;
        (void)fprintf(stderr, "jaco2-node: %s\n", err);
        if (e == EAFNOSUPPORT) {
            (void)fprintf(stderr, "jaco2-node: without SocketCAN, give it the simulated bus "
                          "(--bus sim:PATH, a jaco2-bus serving PATH), or run the simulated "
                          "arm (build/bin/jaco2-sim; docs/vcan.md)\n");
        }
        return -1;
    }
    return 0;
}

void hal_socketcan_close(hal_socketcan_t *h)
{
    canbus_close(h->bus);
    h->bus = NULL;
}

static fw_err_t can_send(void *ctx, const fw_can_frame_t *f)
{
    hal_socketcan_t *h = ctx;
    struct canfd_frame cf;
    size_t size = can_fw_to_frame(f, &cf);
    if (canbus_send(h->bus, &cf, size) != 0) {
        h->tx_errors++;
        return FW_ERR_HAL;
    }
    return FW_OK;
}

static int can_receive(void *ctx, fw_can_frame_t *f)
{
    hal_socketcan_t *h = ctx;
    struct canfd_frame cf;
    int n = canbus_recv(h->bus, &cf, 0, NULL);
    if (n == 0) {
        return 0;
    }
    if (n < 0 || n == CANBUS_TICK) {
        return FW_ERR_HAL;
    }
    can_fw_from_frame(&cf, (size_t)n, f);
    return 1;
}

/* The controller's state from the kernel's error frames (canbus.h). */
static fw_err_t can_status(void *ctx, fw_can_status_t *st)
{
    return can_fw_status(((hal_socketcan_t *)ctx)->bus, st);
}

/* A CAN FD bus: FD frames are on (CAN_RAW_FD_FRAMES; never with no_fd). */
static bool can_fd(void *ctx) { return canbus_fd_capable(((hal_socketcan_t *)ctx)->bus) != 0; }

SP_REF_STAGE_FIRST(hal_socketcan_t, stage);

void hal_socketcan_fill(fw_hal_t *hal, hal_socketcan_t *h)
{
    memset(hal, 0, sizeof *hal);
    hal->ctx = h;
    hal->can_send = can_send;
    hal->can_receive = can_receive;
    hal->can_status = can_status;
    hal->can_fd = can_fd;
    sp_ref_stage_hal(hal);
}
