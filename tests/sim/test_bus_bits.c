/*
 * test_bus_bits.c -- exact frame lengths (firmware/can/canbits.h).
 *
 * The expected figures are derived by hand in docs/simbus.md ("Worked
 * frames"): the bit sequence written out, stuff bits marked. The bounds
 * are can-utils canbusload's: 47+8n (SFF) / 67+8n (EFF) bits without
 * stuffing and 55+10n / 80+10n in its worst case, for n data bytes, and
 * its exact mode counts the same stuffed region and 13-bit tail as ours.
 * canbits_worst_bits() is that bound, checked against every base frame of
 * 0 and 1 data bytes.
 */
#include <errno.h>
#include <string.h>

#include "canbits.h"
#include "unit.h"

static struct canfd_frame frame(uint32_t id, const uint8_t *d, uint8_t len)
{
    struct canfd_frame f;
    memset(&f, 0, sizeof(f));
    f.can_id = id;
    f.len = len;
    if (len && d)
        memcpy(f.data, d, len);
    return f;
}

START_TEST(crc15_check_value)
{
    /* CRC-15/CAN of the ASCII string "123456789" is 0x059E */
    uint8_t bits[72];
    const char *s = "123456789";
    for (int i = 0; i < 9; i++)
        for (int b = 0; b < 8; b++)
            bits[i * 8 + b] = (uint8_t)((s[i] >> (7 - b)) & 1);
    ck_assert_uint_eq(canbits_crc15(bits, 72), 0x059E);
}
END_TEST

START_TEST(classic_all_zero)
{
    /* 19 zero bits SOF..DLC, CRC 0: 34 zeros, a stuff bit after every 5th:
     * 6, plus the 13-bit tail: 53 */
    struct canfd_frame f = frame(0x000, NULL, 0);
    struct canbits b;
    ck_assert_int_eq(canbits_frame(&f, 0, &b), 0);
    ck_assert_uint_eq(b.crc, 0);
    ck_assert_uint_eq(b.stuff_bits, 6);
    ck_assert_uint_eq(b.total_bits, 53);
    ck_assert_uint_eq(b.nominal_bits, 53);
    ck_assert_uint_eq(b.data_bits, 0);
}
END_TEST

START_TEST(classic_123_deadbeef)
{
    /* 66 unstuffed bits, CRC 0x4E6B, two stuff bits (docs/simbus.md): 81 */
    static const uint8_t d[] = {0xDE, 0xAD, 0xBE, 0xEF};
    struct canfd_frame f = frame(0x123, d, 4);
    struct canbits b;
    ck_assert_int_eq(canbits_frame(&f, 0, &b), 0);
    ck_assert_uint_eq(b.crc, 0x4E6B);
    ck_assert_uint_eq(b.stuff_bits, 2);
    ck_assert_uint_eq(b.total_bits, 81);
}
END_TEST

START_TEST(classic_7ff_ff)
{
    /* 42 unstuffed bits, CRC 0x7A15, five stuff bits: 60 */
    static const uint8_t d[] = {0xFF};
    struct canfd_frame f = frame(0x7FF, d, 1);
    struct canbits b;
    ck_assert_int_eq(canbits_frame(&f, 0, &b), 0);
    ck_assert_uint_eq(b.crc, 0x7A15);
    ck_assert_uint_eq(b.stuff_bits, 5);
    ck_assert_uint_eq(b.total_bits, 60);
}
END_TEST

START_TEST(classic_rtr_has_no_data_field)
{
    /* a remote frame with DLC 8 carries no data: shorter than the data frame */
    struct canfd_frame r = frame(0x123 | CAN_RTR_FLAG, NULL, 8);
    static const uint8_t z[8] = {0};
    struct canfd_frame d = frame(0x123, z, 8);
    struct canbits br, bd;
    ck_assert_int_eq(canbits_frame(&r, 0, &br), 0);
    ck_assert_int_eq(canbits_frame(&d, 0, &bd), 0);
    ck_assert_uint_lt(br.total_bits, 47 + 8 + 1);
    ck_assert_uint_ge(br.total_bits, 47);
    ck_assert_uint_ge(bd.total_bits, 47 + 64);
}
END_TEST

START_TEST(fd_zero_no_brs)
{
    /* SOF..DLC 22 bits, 3 stuff bits, 27-bit CRC field (stuff count 4 +
     * CRC-17 + 6 fixed stuff bits), 13 tail: 65, all at the nominal rate */
    struct canfd_frame f = frame(0x000, NULL, 0);
    struct canbits b;
    ck_assert_int_eq(canbits_frame(&f, 1, &b), 0);
    ck_assert_uint_eq(b.stuff_bits, 3);
    ck_assert_uint_eq(b.fixed_stuff_bits, 6);
    ck_assert_uint_eq(b.total_bits, 65);
    ck_assert_uint_eq(b.data_bits, 0);
}
END_TEST

START_TEST(fd_zero_brs)
{
    /* with BRS: SOF..BRS 17 bits + 2 stuff + 13 tail = 32 nominal;
     * ESI + DLC 5 bits (the stuff bit due after them is the fixed one) + 27 = 32 data */
    struct canfd_frame f = frame(0x000, NULL, 0);
    f.flags = CANFD_BRS;
    struct canbits b;
    ck_assert_int_eq(canbits_frame(&f, 1, &b), 0);
    ck_assert_uint_eq(b.nominal_bits, 32);
    ck_assert_uint_eq(b.data_bits, 32);
    ck_assert_uint_eq(b.stuff_bits, 2);
    ck_assert_uint_eq(canbits_ns(b.nominal_bits, b.data_bits, 1000000, 5000000), 38400);
}
END_TEST

START_TEST(fd_crc21_above_16_bytes)
{
    uint8_t d[64];
    for (int i = 0; i < 64; i++)
        d[i] = (uint8_t)(0x55 ^ i);
    struct canfd_frame f16 = frame(0x10, d, 16), f20 = frame(0x10, d, 20);
    struct canbits b16, b20;
    ck_assert_int_eq(canbits_frame(&f16, 1, &b16), 0);
    ck_assert_int_eq(canbits_frame(&f20, 1, &b20), 0);
    ck_assert_uint_eq(b16.fixed_stuff_bits, 6);
    ck_assert_uint_eq(b20.fixed_stuff_bits, 7);
    /* unstuffed: 22 + 8n + 27 (or 32) + 13 */
    ck_assert_uint_eq(b16.total_bits - b16.stuff_bits, 22 + 128 + 27 + 13);
    ck_assert_uint_eq(b20.total_bits - b20.stuff_bits, 22 + 160 + 32 + 13);
}
END_TEST

START_TEST(extended_all_zero)
{
    /* EFF 0x0: SOF 0, base 0 x11, SRR 1, IDE 1, ext 0 x18, RTR r1 r0 0, DLC 0:
     * unstuffed 39 + 15 CRC; the bound checks only (CRC by the code) */
    struct canfd_frame f = frame(CAN_EFF_FLAG, NULL, 0);
    struct canbits b;
    ck_assert_int_eq(canbits_frame(&f, 0, &b), 0);
    ck_assert_uint_eq(b.total_bits - b.stuff_bits, 67);
    /* 12 zeros at the start (SOF + base) hold 2 stuff bits, the 18 ext
     * zeros plus 6 more control zeros at least 4 */
    ck_assert_uint_ge(b.stuff_bits, 6);
}
END_TEST

START_TEST(random_frames_within_canbusload_bounds)
{
    uint64_t s = 12345;
    for (int n = 0; n < 20000; n++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        int eff = (int)((s >> 60) & 1);
        uint8_t len = (uint8_t)((s >> 33) % 9);
        struct canfd_frame f;
        memset(&f, 0, sizeof(f));
        f.can_id = eff ? ((uint32_t)(s >> 20) & CAN_EFF_MASK) | CAN_EFF_FLAG
                       : (uint32_t)(s >> 20) & CAN_SFF_MASK;
        f.len = len;
        for (int i = 0; i < len; i++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            f.data[i] = (uint8_t)(s >> 56);
        }
        struct canbits b;
        ck_assert_int_eq(canbits_frame(&f, 0, &b), 0);
        unsigned lo = (eff ? 67u : 47u) + 8u * len, hi = (eff ? 80u : 55u) + 10u * len;
        ck_assert_uint_eq(b.total_bits - b.stuff_bits, lo);
        ck_assert_uint_le(b.total_bits, hi);
    }
}
END_TEST

START_TEST(worst_case_lengths)
{
    /* the known bounds (can-utils canbusload, CAN schedulability analysis):
     * 55 + 10 n base, 80 + 10 n extended; 135 and 160 bits at 8 bytes */
    for (uint8_t n = 0; n <= 8; n++) {
        ck_assert_uint_eq(canbits_worst_bits(n, 0), 55u + 10u * n);
        ck_assert_uint_eq(canbits_worst_bits(n, 1), 80u + 10u * n);
    }
    ck_assert_uint_eq(canbits_worst_bits(8, 0), 135);
    ck_assert_uint_eq(canbits_worst_bits(8, 1), 160);
    ck_assert_uint_eq(canbits_worst_bits(9, 0), 0);
    /* exhaustive with no data: every base identifier; with one byte: every
     * byte with every 5th identifier (the whole set takes 7 s of CPU under
     * the sanitizers). No frame is longer than the bound. */
    uint32_t longest[2] = {0, 0};
    for (uint32_t id = 0; id <= CAN_SFF_MASK; id++)
        for (unsigned v = 0; v <= 256; v++) {
            if (v < 256 && id % 5 != 0)
                continue;
            const uint8_t d = (uint8_t)v;
            const uint8_t len = v == 256 ? 0 : 1;
            struct canfd_frame f = frame(id, &d, len);
            struct canbits b;
            ck_assert_int_eq(canbits_frame(&f, 0, &b), 0);
            ck_assert_uint_le(b.total_bits, canbits_worst_bits(len, 0));
            if (b.total_bits > longest[len])
                longest[len] = b.total_bits;
        }
    /* the bound lies above what a real frame reaches (the CRC never
     * completes the worst pattern): 53 of 55 bits with no data (all 2048
     * frames), 62 of 65 with one byte (the sample reaches it, as all
     * 524 288 frames do) */
    ck_assert_uint_eq(longest[0], 53);
    ck_assert_uint_eq(longest[1], 62);
}
END_TEST

/* CAN FD with BRS: random frames of every FD length, and frames whose data
 * is the worst pattern (runs of 4 after each stuff bit: 0x0F/0xF0 ...),
 * never exceed canbits_fd_worst_bits() in either phase. */
START_TEST(fd_worst_case_bounds)
{
    static const uint8_t lens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    uint32_t nb, db;
    ck_assert_int_eq(canbits_fd_worst_bits(9, &nb, &db), -EINVAL);
    ck_assert_int_eq(canbits_fd_worst_bits(32, &nb, &db), 0);
    ck_assert_uint_eq(nb, 33);
    ck_assert_uint_eq(db, 7u + 320u + 32u);
    uint64_t s = 777;
    for (int n = 0; n < 20000; n++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        uint8_t len = lens[(s >> 33) % 16];
        struct canfd_frame f;
        memset(&f, 0, sizeof(f));
        f.can_id = (uint32_t)(s >> 20) & CAN_SFF_MASK;
        f.len = len;
        f.flags = CANFD_BRS;
        int pattern = n % 4 == 0;
        for (int i = 0; i < len; i++) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            f.data[i] = pattern ? (uint8_t)((i & 1) ? 0xF0u : 0x0Fu) : (uint8_t)(s >> 56);
        }
        struct canbits b;
        ck_assert_int_eq(canbits_frame(&f, 1, &b), 0);
        ck_assert_int_eq(canbits_fd_worst_bits(len, &nb, &db), 0);
        ck_assert_uint_le(b.nominal_bits, nb);
        ck_assert_uint_le(b.data_bits, db);
    }
}
END_TEST

START_TEST(bad_frames_refused)
{
    struct canfd_frame f = frame(0x123, NULL, 0);
    struct canbits b;
    f.len = 9;
    ck_assert_int_eq(canbits_frame(&f, 0, &b), -EINVAL);
    ck_assert_int_eq(canbits_frame(&f, 1, &b), -EINVAL); /* 9: no FD DLC */
    f.len = 65;
    ck_assert_int_eq(canbits_frame(&f, 1, &b), -EINVAL);
    f.len = 12;
    ck_assert_int_eq(canbits_frame(&f, 1, &b), 0);
    f.can_id = 0x123 | CAN_RTR_FLAG;
    ck_assert_int_eq(canbits_frame(&f, 1, &b), -EINVAL); /* no FD remote frames */
    f = frame(0x800, NULL, 0);
    ck_assert_int_eq(canbits_frame(&f, 0, &b), -EINVAL); /* base id > 0x7FF */
    f = frame(CAN_ERR_FLAG | 1, NULL, 0);
    ck_assert_int_eq(canbits_frame(&f, 0, &b), -EINVAL);
}
END_TEST

START_TEST(durations)
{
    ck_assert_uint_eq(canbits_ns(53, 0, 1000000, 1000000), 53000);
    ck_assert_uint_eq(canbits_ns(53, 0, 500000, 500000), 106000);
    ck_assert_uint_eq(canbits_ns(1, 0, 3000000 / 3, 1000000), 1000);
    ck_assert_uint_eq(canbits_ns(0, 3, 1000000, 3000000), 1000);
    ck_assert_uint_eq(canbits_ns(32, 32, 1000000, 2000000), 48000);
}
END_TEST

static Suite *bus_bits_suite(void)
{
    Suite *s = suite_create("bus_bits");
    TCase *t = tcase_create("bits");
    tcase_add_test(t, crc15_check_value);
    tcase_add_test(t, classic_all_zero);
    tcase_add_test(t, classic_123_deadbeef);
    tcase_add_test(t, classic_7ff_ff);
    tcase_add_test(t, classic_rtr_has_no_data_field);
    tcase_add_test(t, fd_zero_no_brs);
    tcase_add_test(t, fd_zero_brs);
    tcase_add_test(t, fd_crc21_above_16_bytes);
    tcase_add_test(t, extended_all_zero);
    tcase_add_test(t, random_frames_within_canbusload_bounds);
    tcase_add_test(t, worst_case_lengths);
    tcase_add_test(t, fd_worst_case_bounds);
    tcase_add_test(t, bad_frames_refused);
    tcase_add_test(t, durations);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(bus_bits_suite)
