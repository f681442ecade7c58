/*
 * test_slcan.c -- the SLCAN protocol (firmware/can/slcan.h): frames to lines
 * and back for every kind, malformed lines refused, the line assembler, and
 * the adapter's commands as python-can and slcand send them.
 */
#include <string.h>

#include "slcan.h"
#include "unit.h"

static fw_can_frame_t frame(uint32_t id, uint8_t flags, uint8_t len, const char *data)
{
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.flags = flags;
    f.len = len;
    if (data != NULL) {
        memcpy(f.data, data, len);
    }
    return f;
}

static void round_trip(const fw_can_frame_t *f, const char *want)
{
    char line[SLCAN_LINE_MAX];
    size_t n = slcan_encode(f, line, sizeof line);
    ck_assert_uint_eq(n, strlen(want));
    ck_assert_int_eq(memcmp(line, want, n), 0);
    fw_can_frame_t back;
    memset(&back, 0xAA, sizeof back);
    ck_assert_int_eq(slcan_parse(line, n - 1u, &back), SLCAN_FRAME);
    ck_assert_uint_eq(back.id, f->id);
    ck_assert_uint_eq(back.flags, f->flags);
    ck_assert_uint_eq(back.len, f->len);
    if ((f->flags & FW_CAN_FLAG_RTR) == 0u) {
        ck_assert_int_eq(memcmp(back.data, f->data, f->len), 0);
    }
}

START_TEST(test_frames_both_ways)
{
    fw_can_frame_t f = frame(0x603, 0, 8, "\x40\x00\x10\x00\x00\x00\x00\x00");
    round_trip(&f, "t6038" "4000100000000000" "\r");
    f = frame(0x000, 0, 2, "\x01\x03");
    round_trip(&f, "t00020103\r");
    f = frame(0x7FF, 0, 0, NULL);
    round_trip(&f, "t7FF0\r");
    f = frame(0x1FFFFFFF, FW_CAN_FLAG_EXT, 3, "\xDE\xAD\xBE");
    round_trip(&f, "T1FFFFFFF3DEADBE\r");
    f = frame(0x123, FW_CAN_FLAG_RTR, 4, NULL);
    round_trip(&f, "r1234\r");
    f = frame(0x12345, FW_CAN_FLAG_EXT | FW_CAN_FLAG_RTR, 8, NULL);
    round_trip(&f, "R000123458\r");
}
END_TEST

START_TEST(test_frames_without_a_line)
{
    char line[SLCAN_LINE_MAX];
    fw_can_frame_t f = frame(0x100, FW_CAN_FLAG_FD, 12, NULL);
    ck_assert_uint_eq(slcan_encode(&f, line, sizeof line), 0);
    f = frame(0x800, 0, 1, "x");             /* 12 bits without EXT */
    ck_assert_uint_eq(slcan_encode(&f, line, sizeof line), 0);
    f = frame(0x100, 0, 9, NULL);
    ck_assert_uint_eq(slcan_encode(&f, line, sizeof line), 0);
    f = frame(0x100, 0, 8, "12345678");
    ck_assert_uint_eq(slcan_encode(&f, line, 21), 0); /* needs 22 */
    ck_assert_uint_eq(slcan_encode(&f, line, 22), 22);
}
END_TEST

START_TEST(test_malformed_lines)
{
    static const char *const bad[] = {
        "t12", "t1232AA", "t1232AABBCC", "t12G1AA", "t8001AA", "t1239", "T12345678",
        "T2000000010", "r12", "tXYZ0", "t123a",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        fw_can_frame_t f = frame(0x55, 0, 1, "u");
        ck_assert_msg(slcan_parse(bad[i], strlen(bad[i]), &f) == SLCAN_BAD, "%s", bad[i]);
        ck_assert_uint_eq(f.id, 0x55); /* untouched */
    }
    fw_can_frame_t f;
    ck_assert_int_eq(slcan_parse("t1232aabb", 9, &f), SLCAN_FRAME); /* lower case hex */
    ck_assert_uint_eq(f.data[0], 0xAA);
    ck_assert_int_eq(slcan_parse("O", 1, &f), SLCAN_NOT_FRAME);
    ck_assert_int_eq(slcan_parse("", 0, &f), SLCAN_NOT_FRAME);
}
END_TEST

START_TEST(test_line_assembler)
{
    slcan_rx_t rx;
    slcan_rx_init(&rx);
    const char *in = "t1230\rO\n\r";
    slcan_rx_result_t r[16];
    for (size_t i = 0; i < strlen(in); i++) {
        r[i] = slcan_rx_byte(&rx, (uint8_t)in[i]);
        if (i == 5u) {
            ck_assert_int_eq(r[i], SLCAN_RX_LINE);
            ck_assert_uint_eq(rx.len, 5);
            ck_assert_str_eq(rx.line, "t1230");
        }
        if (i == 7u) {
            ck_assert_int_eq(r[i], SLCAN_RX_LINE);
            ck_assert_str_eq(rx.line, "O");
        }
    }
    ck_assert_int_eq(r[4], SLCAN_RX_MORE);
    ck_assert_int_eq(r[8], SLCAN_RX_LINE); /* an empty line */
    ck_assert_uint_eq(rx.len, 0);
    /* too long: the end says so, the next line is whole again */
    for (int i = 0; i < 100; i++) {
        ck_assert_int_eq(slcan_rx_byte(&rx, 'A'), SLCAN_RX_MORE);
    }
    ck_assert_int_eq(slcan_rx_byte(&rx, '\r'), SLCAN_RX_TOO_LONG);
    ck_assert_int_eq(slcan_rx_byte(&rx, 'V'), SLCAN_RX_MORE);
    ck_assert_int_eq(slcan_rx_byte(&rx, '\r'), SLCAN_RX_LINE);
    ck_assert_str_eq(rx.line, "V");
}
END_TEST

/* One line to the adapter: its answer as a string, whether a frame came. */
static bool ask(slcan_adapter_t *a, const char *line, char *answer, fw_can_frame_t *f)
{
    char reply[8];
    size_t n = 99;
    bool frame_out = slcan_adapter_line(a, line, strlen(line), f, reply, &n);
    ck_assert_uint_le(n, 8);
    memcpy(answer, reply, n);
    answer[n] = '\0';
    return frame_out;
}

START_TEST(test_adapter_commands)
{
    slcan_adapter_t a;
    slcan_adapter_init(&a, 0x0102, "JC03");
    char ans[16];
    fw_can_frame_t f;
    /* what python-can sends: S (bit rate) then O; slcand: C, S, O */
    ck_assert(!ask(&a, "C", ans, &f));
    ck_assert_str_eq(ans, "\r");
    ck_assert(!ask(&a, "S6", ans, &f));
    ck_assert_str_eq(ans, "\r");
    ck_assert_uint_eq(a.bitrate, 6);
    ck_assert(!ask(&a, "t1230", ans, &f)); /* closed: refused */
    ck_assert_str_eq(ans, "\a");
    ck_assert(!ask(&a, "O", ans, &f));
    ck_assert_str_eq(ans, "\r");
    ck_assert(a.open);
    ck_assert(!ask(&a, "O", ans, &f)); /* already open */
    ck_assert_str_eq(ans, "\a");
    ck_assert(!ask(&a, "S8", ans, &f)); /* bit rate only while closed */
    ck_assert_str_eq(ans, "\a");
    ck_assert(ask(&a, "t60321122", ans, &f));
    ck_assert_str_eq(ans, "z\r");
    ck_assert_uint_eq(f.id, 0x603);
    ck_assert(ask(&a, "T000006031AB", ans, &f));
    ck_assert_str_eq(ans, "Z\r");
    ck_assert(!ask(&a, "t60", ans, &f)); /* malformed */
    ck_assert_str_eq(ans, "\a");
    ck_assert(!ask(&a, "V", ans, &f));
    ck_assert_str_eq(ans, "V0102\r");
    ck_assert(!ask(&a, "N", ans, &f));
    ck_assert_str_eq(ans, "NJC03\r");
    a.flags |= SLCAN_F_OVERRUN;
    ck_assert(!ask(&a, "F", ans, &f));
    ck_assert_str_eq(ans, "F08\r");
    ck_assert(!ask(&a, "F", ans, &f)); /* read clears */
    ck_assert_str_eq(ans, "F00\r");
    ck_assert(!ask(&a, "Q", ans, &f)); /* unknown */
    ck_assert_str_eq(ans, "\a");
    ck_assert(!ask(&a, "", ans, &f));
    ck_assert_str_eq(ans, "\r");
    ck_assert_uint_eq(a.refused, 5);
    ck_assert(!ask(&a, "C", ans, &f));
    ck_assert(!a.open);
    ck_assert(!ask(&a, "L", ans, &f)); /* listen only: frames are not sent */
    ck_assert(a.open && a.listen_only);
    ck_assert(!ask(&a, "t1230", ans, &f));
    ck_assert_str_eq(ans, "\a");
}
END_TEST

static Suite *slcan_suite(void)
{
    Suite *s = suite_create("slcan");
    TCase *tc = tcase_create("slcan");
    tcase_add_test(tc, test_frames_both_ways);
    tcase_add_test(tc, test_frames_without_a_line);
    tcase_add_test(tc, test_malformed_lines);
    tcase_add_test(tc, test_line_assembler);
    tcase_add_test(tc, test_adapter_commands);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(slcan_suite)
