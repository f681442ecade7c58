/*
 * test_can_lib.c -- what firmware/can adds for the boards: the firmware's
 * frame as the transport's and back (can_fw.h), the cause of a failed
 * canbus_open() in errno, and sends that never wait (opts.nonblock) on a
 * simulated bus that reads nothing.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "can_fw.h"
#include "canbus.h"
#include "fake_peer.h"
#include "simbus_proto.h"
#include "unit.h"

static fw_can_frame_t fw(uint32_t id, uint8_t flags, uint8_t len)
{
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.flags = flags;
    f.len = len;
    for (unsigned i = 0; i < FW_CAN_FD_MAX_LEN; i++)
        f.data[i] = (uint8_t)(0x30u + i);
    return f;
}

START_TEST(classic_both_ways)
{
    fw_can_frame_t in = fw(0x181, 0, 8), back;
    struct canfd_frame f;
    ck_assert_uint_eq(can_fw_to_frame(&in, &f), CAN_MTU);
    ck_assert_uint_eq(f.can_id, 0x181);
    ck_assert_uint_eq(f.len, 8);
    ck_assert_mem_eq(f.data, in.data, 8);
    can_fw_from_frame(&f, CAN_MTU, &back);
    ck_assert_uint_eq(back.id, 0x181);
    ck_assert_uint_eq(back.flags, 0);
    ck_assert_uint_eq(back.len, 8);
    ck_assert_mem_eq(back.data, in.data, 8);
}
END_TEST

START_TEST(identifier_flags)
{
    struct canfd_frame f;
    fw_can_frame_t in = fw(0x1ABCDE01, FW_CAN_FLAG_EXT | FW_CAN_FLAG_RTR, 4), back;
    ck_assert_uint_eq(can_fw_to_frame(&in, &f), CAN_MTU);
    ck_assert_uint_eq(f.can_id, 0x1ABCDE01u | CAN_EFF_FLAG | CAN_RTR_FLAG);
    can_fw_from_frame(&f, CAN_MTU, &back);
    ck_assert_uint_eq(back.id, 0x1ABCDE01u);
    ck_assert_uint_eq(back.flags, FW_CAN_FLAG_EXT | FW_CAN_FLAG_RTR);
    /* a base identifier keeps 11 bits */
    in = fw(0xF7FF, 0, 0);
    can_fw_to_frame(&in, &f);
    ck_assert_uint_eq(f.can_id, 0x7FF);
    /* an error frame from the controller */
    memset(&f, 0, sizeof f);
    f.can_id = CAN_ERR_FLAG | 0x004;
    can_fw_from_frame(&f, CAN_MTU, &back);
    ck_assert_uint_eq(back.flags, FW_CAN_FLAG_ERR);
}
END_TEST

START_TEST(fd_both_ways)
{
    struct canfd_frame f;
    fw_can_frame_t in = fw(0x123, FW_CAN_FLAG_FD | FW_CAN_FLAG_BRS | FW_CAN_FLAG_ESI, 64), back;
    ck_assert_uint_eq(can_fw_to_frame(&in, &f), CANFD_MTU);
    ck_assert_uint_eq(f.flags, CANFD_BRS | CANFD_ESI);
    ck_assert_uint_eq(f.len, 64);
    ck_assert_mem_eq(f.data, in.data, 64);
    can_fw_from_frame(&f, CANFD_MTU, &back);
    ck_assert_uint_eq(back.flags, FW_CAN_FLAG_FD | FW_CAN_FLAG_BRS | FW_CAN_FLAG_ESI);
    ck_assert_uint_eq(back.len, 64);
    ck_assert_mem_eq(back.data, in.data, 64);
    /* an FD frame never carries RTR (the bus would refuse it) */
    in = fw(0x123, FW_CAN_FLAG_FD | FW_CAN_FLAG_RTR, 12);
    can_fw_to_frame(&in, &f);
    ck_assert_uint_eq(f.can_id & CAN_RTR_FLAG, 0);
}
END_TEST

START_TEST(lengths)
{
    struct canfd_frame f;
    fw_can_frame_t back;
    /* a classic frame of 12 bytes goes to the transport as it is, which
     * refuses it rather than sending 8 of them */
    fw_can_frame_t in = fw(0x123, 0, 12);
    ck_assert_uint_eq(can_fw_to_frame(&in, &f), CAN_MTU);
    ck_assert_uint_eq(f.len, 12);
    char why[160];
    ck_assert_int_eq(canbus_check_frame(&f, CAN_MTU, 0, why, sizeof why), -EINVAL);
    /* what comes in is cut to the kind's maximum */
    memset(&f, 0, sizeof f);
    f.len = 200;
    can_fw_from_frame(&f, CAN_MTU, &back);
    ck_assert_uint_eq(back.len, 8);
    can_fw_from_frame(&f, CANFD_MTU, &back);
    ck_assert_uint_eq(back.len, 64);
}
END_TEST

START_TEST(open_errno)
{
    char err[256];
    errno = 0;
    ck_assert_ptr_null(canbus_open("tcp:1.2.3.4", NULL, err, sizeof err));
    ck_assert_int_eq(errno, EINVAL);
    errno = 0;
    ck_assert_ptr_null(canbus_open("sim:/nonexistent/jaco2.bus", NULL, err, sizeof err));
    ck_assert_int_eq(errno, ENOENT);
    errno = 0;
    ck_assert_ptr_null(canbus_open("socketcan:nosuchcan9", NULL, err, sizeof err));
    ck_assert_msg(errno == EAFNOSUPPORT || errno == ENODEV, "errno %d: %s", errno, err);
    if (errno == EAFNOSUPPORT)
        ck_assert_ptr_nonnull(strstr(err, "use the simulated bus"));
}
END_TEST

/* A simulated bus that welcomes one client and then reads nothing until
 * the write end of the pipe `rel` closes; the connection's queue fills up. */
static pid_t deaf_bus(const struct fake_peer *p, const int rel[2])
{
    pid_t pid = fork();
    ck_assert_int_ge(pid, 0);
    if (pid == 0) {
        close(rel[1]);
        int c = fake_peer_accept(p->listen_fd);
        if (c < 0 || fake_peer_welcome(c, 0) != 0)
            _exit(1);
        char b;
        while (read(rel[0], &b, 1) > 0) {
        }
        _exit(0);
    }
    return pid;
}

START_TEST(nonblocking_send)
{
    struct fake_peer p;
    char err[256];
    fake_peer_listen(&p, "can-lib");
    int rel[2];
    ck_assert_int_eq(pipe(rel), 0);
    pid_t pid = deaf_bus(&p, rel);
    close(rel[0]);
    const struct canbus_opts o = {.name = "nonblock", .nonblock = 1};
    canbus_t *b = canbus_open(p.spec, &o, err, sizeof err);
    ck_assert_msg(b != NULL, "%s", err);
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = 0x181;
    f.len = 8;
    int r = 0;
    long sent = 0;
    while (sent < 1000000 && (r = canbus_send(b, &f, CAN_MTU)) == 0)
        sent++;
    ck_assert_msg(r == -EAGAIN, "after %ld frames: %d (%s)", sent, r, canbus_error(b));
    ck_assert_int_gt(sent, 0);
    canbus_close(b);
    close(rel[1]);
    int st = 0;
    ck_assert_int_eq(waitpid(pid, &st, 0), pid);
    ck_assert(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    fake_peer_remove(&p);
}
END_TEST

static Suite *can_lib_suite(void)
{
    Suite *s = suite_create("can_lib");
    TCase *t = tcase_create("can_lib");
    tcase_set_timeout(t, 30);
    tcase_add_test(t, classic_both_ways);
    tcase_add_test(t, identifier_flags);
    tcase_add_test(t, fd_both_ways);
    tcase_add_test(t, lengths);
    tcase_add_test(t, open_errno);
    tcase_add_test(t, nonblocking_send);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(can_lib_suite)
