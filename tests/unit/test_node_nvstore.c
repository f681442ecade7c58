/* test_node_nvstore.c -- the two-slot parameter store (firmware/node/
 * nvstore.h) on a fake flash (erase to 0xFF, programming only clears bits):
 * empty storage, write and reopen, the slots alternating, a corrupt newest
 * record (the older one wins), a write cut off half way (power loss: the
 * old data stays, in memory and after reopening), a write that does not
 * verify, ranges, and the sequence number across its wrap. */
#include <check.h>
#include <string.h>

#include "nvstore.h"
#include "unit.h"

#define SLOT_BYTES 128u

typedef struct flash {
    uint8_t slot[2][SLOT_BYTES];
    unsigned erases, programs;
    int cut_after;          /* >= 0: a program writes this many bytes, then fails */
    bool drop_program;      /* a program "succeeds" without writing */
} flash_t;

static fw_err_t f_erase(void *ctx, unsigned slot)
{
    flash_t *f = ctx;
    memset(f->slot[slot], 0xFF, SLOT_BYTES);
    f->erases++;
    return FW_OK;
}

static fw_err_t f_program(void *ctx, unsigned slot, uint32_t off, const void *buf, size_t len)
{
    flash_t *f = ctx;
    ck_assert_uint_eq(off % 8u, 0);
    ck_assert_uint_eq(len % 8u, 0);
    ck_assert_uint_le(off + len, SLOT_BYTES);
    f->programs++;
    if (f->drop_program) {
        return FW_OK;
    }
    const uint8_t *p = buf;
    size_t n = f->cut_after >= 0 && (size_t)f->cut_after < len ? (size_t)f->cut_after : len;
    for (size_t i = 0; i < n; i++) {
        f->slot[slot][off + i] &= p[i];   /* flash: 1 -> 0 only */
    }
    return n == len ? FW_OK : FW_ERR_HAL;
}

static fw_err_t f_read(void *ctx, unsigned slot, uint32_t off, void *buf, size_t len)
{
    flash_t *f = ctx;
    memcpy(buf, &f->slot[slot][off], len);
    return FW_OK;
}

static flash_t fl;
static nvstore_ops_t ops;

static void setup(void)
{
    memset(&fl, 0xFF, sizeof fl.slot);
    fl.erases = fl.programs = 0;
    fl.cut_after = -1;
    fl.drop_program = false;
    ops = (nvstore_ops_t){.ctx = &fl, .erase = f_erase, .program = f_program, .read = f_read};
}

START_TEST(test_empty_reads_zeros)
{
    setup();
    nvstore_t s;
    ck_assert_int_eq(nvstore_open(&s, &ops), FW_ERR_NVM);
    uint8_t buf[NVSTORE_DATA], zero[NVSTORE_DATA] = {0};
    ck_assert_int_eq(nvstore_read(&s, 0, buf, sizeof buf), FW_OK);
    ck_assert_mem_eq(buf, zero, sizeof buf);
    ck_assert_int_eq(nvstore_open(NULL, &ops), FW_ERR_INVALID);
    nvstore_ops_t bad = ops;
    bad.program = NULL;
    ck_assert_int_eq(nvstore_open(&s, &bad), FW_ERR_INVALID);
}
END_TEST

START_TEST(test_write_reopen_alternate)
{
    setup();
    nvstore_t s;
    (void)nvstore_open(&s, &ops);
    const uint8_t a[4] = {1, 2, 3, 4}, b[3] = {9, 8, 7};
    ck_assert_int_eq(nvstore_write(&s, 10, a, sizeof a), FW_OK);
    ck_assert_int_eq(s.slot, 0);
    ck_assert_int_eq(nvstore_write(&s, 50, b, sizeof b), FW_OK);
    ck_assert_int_eq(s.slot, 1);      /* the other slot: the older record stays */
    nvstore_t t;
    ck_assert_int_eq(nvstore_open(&t, &ops), FW_OK);
    ck_assert_int_eq(t.slot, 1);
    ck_assert_uint_eq(t.seq, 2);
    uint8_t got[4];
    ck_assert_int_eq(nvstore_read(&t, 10, got, 4), FW_OK);
    ck_assert_mem_eq(got, a, 4);       /* both writes in the newest record */
    ck_assert_int_eq(nvstore_read(&t, 50, got, 3), FW_OK);
    ck_assert_mem_eq(got, b, 3);
    ck_assert_uint_eq(fl.erases, 2);
}
END_TEST

START_TEST(test_corrupt_newest_falls_back)
{
    setup();
    nvstore_t s;
    (void)nvstore_open(&s, &ops);
    const uint8_t a = 0x11, b = 0x22;
    ck_assert_int_eq(nvstore_write(&s, 0, &a, 1), FW_OK);
    ck_assert_int_eq(nvstore_write(&s, 0, &b, 1), FW_OK);
    fl.slot[1][30] ^= 0x04;            /* one bit of the newest record's data */
    nvstore_t t;
    ck_assert_int_eq(nvstore_open(&t, &ops), FW_OK);
    ck_assert_int_eq(t.slot, 0);
    uint8_t got;
    (void)nvstore_read(&t, 0, &got, 1);
    ck_assert_uint_eq(got, 0x11);
    fl.slot[0][0] ^= 0x01;             /* the magic of the other: nothing valid */
    ck_assert_int_eq(nvstore_open(&t, &ops), FW_ERR_NVM);
    (void)nvstore_read(&t, 0, &got, 1);
    ck_assert_uint_eq(got, 0);
}
END_TEST

START_TEST(test_power_loss_keeps_old)
{
    setup();
    nvstore_t s;
    (void)nvstore_open(&s, &ops);
    const uint8_t a = 0x5A, b = 0xA5;
    ck_assert_int_eq(nvstore_write(&s, 7, &a, 1), FW_OK);
    fl.cut_after = 40;                 /* cut off in the middle of the data */
    ck_assert_int_eq(nvstore_write(&s, 7, &b, 1), FW_ERR_HAL);
    uint8_t got;
    (void)nvstore_read(&s, 7, &got, 1);
    ck_assert_uint_eq(got, 0x5A);      /* memory as before */
    ck_assert_uint_eq(s.failed, 1);
    nvstore_t t;
    ck_assert_int_eq(nvstore_open(&t, &ops), FW_OK);
    (void)nvstore_read(&t, 7, &got, 1);
    ck_assert_uint_eq(got, 0x5A);      /* and after a restart */
    /* a program that reports success but wrote nothing: the verify sees it */
    fl.cut_after = -1;
    fl.drop_program = true;
    ck_assert_int_eq(nvstore_write(&s, 7, &b, 1), FW_ERR_HAL);
    fl.drop_program = false;
    ck_assert_int_eq(nvstore_write(&s, 7, &b, 1), FW_OK);
    ck_assert_int_eq(nvstore_open(&t, &ops), FW_OK);
    (void)nvstore_read(&t, 7, &got, 1);
    ck_assert_uint_eq(got, 0xA5);
}
END_TEST

START_TEST(test_ranges)
{
    setup();
    nvstore_t s;
    (void)nvstore_open(&s, &ops);
    uint8_t buf[NVSTORE_DATA + 1u] = {0};
    ck_assert_int_eq(nvstore_write(&s, 0, buf, NVSTORE_DATA), FW_OK);
    ck_assert_int_eq(nvstore_write(&s, 1, buf, NVSTORE_DATA), FW_ERR_HAL);
    ck_assert_int_eq(nvstore_write(&s, NVSTORE_DATA + 1u, buf, 0), FW_ERR_HAL);
    ck_assert_int_eq(nvstore_read(&s, 0, buf, NVSTORE_DATA + 1u), FW_ERR_HAL);
    ck_assert_int_eq(nvstore_read(&s, NVSTORE_DATA, buf, 0), FW_OK);
}
END_TEST

START_TEST(test_sequence_wraps)
{
    setup();
    nvstore_t s;
    (void)nvstore_open(&s, &ops);
    const uint8_t a = 1, b = 2;
    s.seq = 0xFFFFFFFEu;               /* as if after 4 billion writes */
    ck_assert_int_eq(nvstore_write(&s, 0, &a, 1), FW_OK);   /* seq 0xFFFFFFFF, slot 0 */
    ck_assert_int_eq(nvstore_write(&s, 0, &b, 1), FW_OK);   /* seq 0, slot 1 */
    nvstore_t t;
    ck_assert_int_eq(nvstore_open(&t, &ops), FW_OK);
    ck_assert_uint_eq(t.seq, 0);
    uint8_t got;
    (void)nvstore_read(&t, 0, &got, 1);
    ck_assert_uint_eq(got, 2);
}
END_TEST

static Suite *node_nvstore_suite(void)
{
    Suite *s = suite_create("node_nvstore");
    TCase *tc = tcase_create("store");
    tcase_add_test(tc, test_empty_reads_zeros);
    tcase_add_test(tc, test_write_reopen_alternate);
    tcase_add_test(tc, test_corrupt_newest_falls_back);
    tcase_add_test(tc, test_power_loss_keeps_old);
    tcase_add_test(tc, test_ranges);
    tcase_add_test(tc, test_sequence_wraps);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(node_nvstore_suite)
