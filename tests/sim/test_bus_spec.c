/*
 * test_bus_spec.c -- bus specs, frame checks and the candump text format
 * of the frame transport (firmware/can/canbus.h, canlog.h); opening buses that
 * are not there.
 */
#include <errno.h>
#include <string.h>

#include "canbus.h"
#include "canlog.h"
#include "unit.h"

static char err[256];

START_TEST(good_specs)
{
    struct canbus_spec s;
    ck_assert_int_eq(canbus_spec_parse("socketcan:vcan0", &s, err, sizeof(err)), 0);
    ck_assert_int_eq(s.kind, CANBUS_SOCKETCAN);
    ck_assert_str_eq(s.target, "vcan0");
    ck_assert_int_eq(s.fd, 0);
    ck_assert_int_eq(canbus_spec_parse("socketcan-fd:vcan0", &s, err, sizeof(err)), 0);
    ck_assert_int_eq(s.kind, CANBUS_SOCKETCAN);
    ck_assert_int_eq(s.fd, 1);
    ck_assert_str_eq(s.target, "vcan0");
    ck_assert_int_eq(canbus_spec_parse("sim:/tmp/jaco2.bus", &s, err, sizeof(err)), 0);
    ck_assert_int_eq(s.fd, 0);
    ck_assert_int_eq(s.kind, CANBUS_SIM);
    ck_assert_str_eq(s.target, "/tmp/jaco2.bus");
    ck_assert_int_eq(canbus_spec_parse("sim:rel:with:colons", &s, err, sizeof(err)), 0);
    ck_assert_str_eq(s.target, "rel:with:colons");
    ck_assert_int_eq(canbus_spec_parse("socketcan:abcdefghijklmno", &s, err, sizeof(err)), 0);
}
END_TEST

static void bad(const char *spec, const char *needle)
{
    struct canbus_spec s;
    err[0] = '\0';
    ck_assert_int_eq(canbus_spec_parse(spec, &s, err, sizeof(err)), -EINVAL);
    ck_assert_msg(strstr(err, needle) != NULL, "spec '%s': message '%s' lacks '%s'",
                  spec ? spec : "(null)", err, needle);
}

START_TEST(bad_specs)
{
    bad(NULL, "empty bus spec");
    bad("", "empty bus spec");
    bad("vcan0", "expected socketcan:IFNAME, socketcan-fd:IFNAME or sim:PATH");
    bad("socketcan-fd:", "missing interface name after 'socketcan-fd:'");
    bad("socketcanfd:vcan0", "unknown transport 'socketcanfd'");
    bad("socketcan-fd:a/b", "'/' not allowed");
    bad("can:vcan0", "unknown transport 'can'");
    bad("SocketCAN:vcan0", "unknown transport");
    bad("socketcan:", "missing interface name");
    bad("sim:", "missing socket path");
    bad("socketcan:abcdefghijklmnop", "at most 15");
    bad("socketcan:vc an0", "not allowed");
    bad("socketcan:a/b", "'/' not allowed");
    char longp[200] = "sim:/";
    memset(longp + 5, 'x', 150);
    longp[155] = '\0';
    bad(longp, "at most 107");
}
END_TEST

START_TEST(frame_checks)
{
    struct canfd_frame f;
    memset(&f, 0, sizeof(f));
    f.can_id = 0x123;
    f.len = 8;
    ck_assert_int_eq(canbus_check_frame(&f, CAN_MTU, 0, err, sizeof(err)), 0);
    f.len = 9;
    ck_assert_int_eq(canbus_check_frame(&f, CAN_MTU, 1, err, sizeof(err)), -EINVAL);
    ck_assert_ptr_nonnull(strstr(err, "9 data bytes"));
    f.len = 12;
    ck_assert_int_eq(canbus_check_frame(&f, CANFD_MTU, 0, err, sizeof(err)), -EINVAL);
    ck_assert_ptr_nonnull(strstr(err, "without CAN FD"));
    ck_assert_int_eq(canbus_check_frame(&f, CANFD_MTU, 1, err, sizeof(err)), 0);
    f.len = 13;
    ck_assert_int_eq(canbus_check_frame(&f, CANFD_MTU, 1, err, sizeof(err)), -EINVAL);
    ck_assert_ptr_nonnull(strstr(err, "not a DLC length"));
    f.len = 65;
    ck_assert_int_eq(canbus_check_frame(&f, CANFD_MTU, 1, err, sizeof(err)), -EINVAL);
    ck_assert_ptr_nonnull(strstr(err, "at most 64"));
    f.len = 0;
    ck_assert_int_eq(canbus_check_frame(&f, 20, 1, err, sizeof(err)), -EINVAL);
    ck_assert_ptr_nonnull(strstr(err, "frame size 20"));
    f.can_id = 0x800;
    ck_assert_int_eq(canbus_check_frame(&f, CAN_MTU, 1, err, sizeof(err)), -EINVAL);
    ck_assert_ptr_nonnull(strstr(err, "extended format"));
    f.can_id = CAN_ERR_FLAG;
    ck_assert_int_eq(canbus_check_frame(&f, CAN_MTU, 1, err, sizeof(err)), -EINVAL);
}
END_TEST

START_TEST(candump_text)
{
    struct canfd_frame f;
    char b[CANLOG_LINE_MAX];
    memset(&f, 0, sizeof(f));
    f.can_id = 0x123;
    f.len = 4;
    memcpy(f.data, "\xDE\xAD\xBE\xEF", 4);
    canlog_frame(b, sizeof(b), &f, 0);
    ck_assert_str_eq(b, "123#DEADBEEF");
    canlog_line(b, sizeof(b), 1436509052249713000ull, "vcan0", &f, 0);
    ck_assert_str_eq(b, "(1436509052.249713) vcan0 123#DEADBEEF\n");
    canlog_line(b, sizeof(b), 1500, "sim0", &f, 0);
    ck_assert_str_eq(b, "(0.000001) sim0 123#DEADBEEF\n");
    f.can_id = 0x1ABCDE | CAN_EFF_FLAG;
    f.len = 0;
    canlog_frame(b, sizeof(b), &f, 0);
    ck_assert_str_eq(b, "001ABCDE#");
    f.can_id = 0x7FF | CAN_RTR_FLAG;
    f.len = 3;
    canlog_frame(b, sizeof(b), &f, 0);
    ck_assert_str_eq(b, "7FF#R3");
    f.can_id = 0x42;
    f.len = 12;
    f.flags = CANFD_BRS;
    memset(f.data, 0xA1, 12);
    canlog_frame(b, sizeof(b), &f, 1);
    ck_assert_str_eq(b, "042##1A1A1A1A1A1A1A1A1A1A1A1A1");
}
END_TEST

START_TEST(candump_parse_round_trip)
{
    const char *ok[] = {"123#DEADBEEF", "001ABCDE#", "7FF#R3", "000#R",
                        "042##1A1A1A1A1A1A1A1A1A1A1A1A1", "7FF##0"};
    for (unsigned i = 0; i < sizeof(ok) / sizeof(ok[0]); i++) {
        struct canfd_frame f;
        char b[CANLOG_FRAME_MAX];
        int r = canlog_parse_frame(ok[i], &f);
        ck_assert_msg(r == CAN_MTU || r == CANFD_MTU, "%s: %d", ok[i], r);
        canlog_frame(b, sizeof(b), &f, r == CANFD_MTU);
        ck_assert_str_eq(b, ok[i]);
    }
    const char *no[] = {"12#00", "1234#00", "800#00", "123#0", "123#GG", "123#000000000000000000",
                        "123##1AABBCCDDEEFF001122", "123", "123#R9"};
    for (unsigned i = 0; i < sizeof(no) / sizeof(no[0]); i++) {
        struct canfd_frame f;
        ck_assert_msg(canlog_parse_frame(no[i], &f) == -EINVAL, "%s accepted", no[i]);
    }
}
END_TEST

START_TEST(filters_like_socketcan)
{
    struct can_filter f[3] = {
        {.can_id = 0x180, .can_mask = 0x780},                 /* 0x180..0x1FF */
        {.can_id = 0x000, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG}, /* NMT, base only */
        {.can_id = 0x700 | CAN_INV_FILTER, .can_mask = 0x700}, /* all but 0x7xx */
    };
    ck_assert(canbus_filter_match(f, 1, 0x185));
    ck_assert(canbus_filter_match(f, 1, 0x1FF));
    ck_assert(!canbus_filter_match(f, 1, 0x200));
    ck_assert(canbus_filter_match(f, 2, 0x000));
    ck_assert(!canbus_filter_match(f + 1, 1, CAN_EFF_FLAG | 0x000)); /* extended 0: no */
    ck_assert(canbus_filter_match(f + 2, 1, 0x123));
    ck_assert(!canbus_filter_match(f + 2, 1, 0x701));
    ck_assert(!canbus_filter_match(f, 0, 0x185)); /* no filter: nothing */
    /* a mask without the flags matches base and extended alike */
    struct can_filter any = {.can_id = 0x5, .can_mask = 0xF};
    ck_assert(canbus_filter_match(&any, 1, 0x15));
    ck_assert(canbus_filter_match(&any, 1, CAN_EFF_FLAG | 0x12345));
}
END_TEST

START_TEST(open_missing_sim_bus)
{
    canbus_t *b = canbus_open("sim:/nonexistent/jaco2.bus", NULL, err, sizeof(err));
    ck_assert_ptr_null(b);
    ck_assert_ptr_nonnull(strstr(err, "sim:/nonexistent/jaco2.bus: connect: No such file"));
    ck_assert_ptr_nonnull(strstr(err, "jaco2-bus"));
}
END_TEST

START_TEST(open_bad_spec)
{
    canbus_t *b = canbus_open("tcp:1234", NULL, err, sizeof(err));
    ck_assert_ptr_null(b);
    ck_assert_ptr_nonnull(strstr(err, "unknown transport 'tcp'"));
}
END_TEST

START_TEST(open_missing_socketcan)
{
    /* either the kernel has no CAN (EAFNOSUPPORT) or it has no such
     * interface: both answers name the spec and the reason */
    canbus_t *b = canbus_open("socketcan:nosuchcan9", NULL, err, sizeof(err));
    ck_assert_ptr_null(b);
    ck_assert_msg(strstr(err, "socketcan:nosuchcan9: socket(PF_CAN): Address family not supported") ||
                      strstr(err, "socketcan:nosuchcan9: no such interface"),
                  "message: %s", err);
}
END_TEST

START_TEST(ctl_without_bus)
{
    char reply[256];
    ck_assert_int_lt(canbus_ctl("/nonexistent/jaco2.bus", "load", reply, sizeof(reply)), 0);
    ck_assert_ptr_nonnull(strstr(reply, "connect"));
    ck_assert_int_eq(canbus_ctl("/nonexistent/jaco2.bus", "", reply, sizeof(reply)), -EINVAL);
}
END_TEST

static Suite *bus_spec_suite(void)
{
    Suite *s = suite_create("bus_spec");
    TCase *t = tcase_create("spec");
    tcase_add_test(t, good_specs);
    tcase_add_test(t, bad_specs);
    tcase_add_test(t, frame_checks);
    tcase_add_test(t, candump_text);
    tcase_add_test(t, candump_parse_round_trip);
    tcase_add_test(t, filters_like_socketcan);
    tcase_add_test(t, open_missing_sim_bus);
    tcase_add_test(t, open_bad_spec);
    tcase_add_test(t, open_missing_socketcan);
    tcase_add_test(t, ctl_without_bus);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(bus_spec_suite)
