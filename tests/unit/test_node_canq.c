/* test_node_canq.c -- the node's frame queue (firmware/node/canq.h): empty,
 * full, wrap-around, overflow counting, peek/drop, flush, bad capacities, and
 * one producer thread against one consumer thread (order kept, nothing lost
 * without being counted). */
#include <check.h>
#include <pthread.h>
#include <string.h>

#include "canq.h"
#include "unit.h"

static fw_can_frame_t fr(uint32_t id)
{
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = 4;
    memcpy(f.data, &id, 4);
    return f;
}

START_TEST(test_init_refuses_bad_capacity)
{
    canq_t q;
    fw_can_frame_t buf[8];
    ck_assert_int_eq(canq_init(&q, buf, 0), FW_ERR_INVALID);
    ck_assert_int_eq(canq_init(&q, buf, 6), FW_ERR_INVALID);
    ck_assert_int_eq(canq_init(&q, NULL, 8), FW_ERR_INVALID);
    ck_assert_int_eq(canq_init(NULL, buf, 8), FW_ERR_INVALID);
    ck_assert_int_eq(canq_init(&q, buf, CANQ_MAX_CAP * 2u), FW_ERR_INVALID);
    ck_assert_int_eq(canq_init(&q, buf, 1), FW_OK);
    ck_assert_int_eq(canq_init(&q, buf, 8), FW_OK);
    ck_assert_uint_eq(canq_cap(&q), 8);
}
END_TEST

START_TEST(test_empty)
{
    canq_t q;
    fw_can_frame_t buf[4];
    ck_assert_int_eq(canq_init(&q, buf, 4), FW_OK);
    fw_can_frame_t f = fr(0x123);
    ck_assert(!canq_pop(&q, &f));
    ck_assert_uint_eq(f.id, 0x123);   /* untouched */
    ck_assert_ptr_null(canq_peek(&q));
    canq_drop(&q);                    /* no-op when empty */
    ck_assert_uint_eq(canq_count(&q), 0);
    ck_assert_uint_eq(canq_lost(&q), 0);
}
END_TEST

START_TEST(test_full_refuses_and_counts)
{
    canq_t q;
    fw_can_frame_t buf[4];
    ck_assert_int_eq(canq_init(&q, buf, 4), FW_OK);
    for (uint32_t i = 0; i < 4; i++) {
        fw_can_frame_t f = fr(i);
        ck_assert(canq_push(&q, &f));
    }
    ck_assert_uint_eq(canq_count(&q), 4);
    fw_can_frame_t extra = fr(99);
    ck_assert(!canq_push(&q, &extra));
    ck_assert(!canq_push(&q, &extra));
    ck_assert_uint_eq(canq_lost(&q), 2);
    ck_assert_uint_eq(canq_count(&q), 4);
    /* the older frames are kept, in order; the refused ones are not there */
    fw_can_frame_t f;
    for (uint32_t i = 0; i < 4; i++) {
        ck_assert(canq_pop(&q, &f));
        ck_assert_uint_eq(f.id, i);
        ck_assert_mem_eq(f.data, &i, 4);
    }
    ck_assert(!canq_pop(&q, &f));
    /* room again */
    ck_assert(canq_push(&q, &extra));
    ck_assert_uint_eq(canq_lost(&q), 2);
}
END_TEST

START_TEST(test_wraps_many_times)
{
    canq_t q;
    fw_can_frame_t buf[8];
    ck_assert_int_eq(canq_init(&q, buf, 8), FW_OK);
    uint32_t next_in = 0, next_out = 0;
    /* uneven batches so that the indices cross the end of the buffer at
     * every position */
    for (int round = 0; round < 1000; round++) {
        unsigned in = 1u + (unsigned)round % 7u;
        for (unsigned k = 0; k < in; k++) {
            fw_can_frame_t f = fr(next_in);
            if (canq_push(&q, &f)) {
                next_in++;
            }
        }
        unsigned out = 1u + (unsigned)(round * 3) % 8u;
        fw_can_frame_t f;
        for (unsigned k = 0; k < out && canq_pop(&q, &f); k++) {
            ck_assert_uint_eq(f.id, next_out);
            next_out++;
        }
        ck_assert_uint_eq(canq_count(&q), next_in - next_out);
        ck_assert_uint_le(canq_count(&q), 8);
    }
    ck_assert_uint_gt(next_out, 1000);
}
END_TEST

START_TEST(test_free_running_counters_wrap)
{
    /* head and tail are free-running 32-bit counters: start them just below
     * 2^32 and cross it */
    canq_t q;
    fw_can_frame_t buf[4];
    ck_assert_int_eq(canq_init(&q, buf, 4), FW_OK);
    atomic_store(&q.head, 0xFFFFFFFEu);
    atomic_store(&q.tail, 0xFFFFFFFEu);
    for (uint32_t i = 0; i < 4; i++) {
        fw_can_frame_t f = fr(i);
        ck_assert(canq_push(&q, &f));
    }
    fw_can_frame_t f = fr(9);
    ck_assert(!canq_push(&q, &f));
    ck_assert_uint_eq(canq_count(&q), 4);
    for (uint32_t i = 0; i < 4; i++) {
        ck_assert(canq_pop(&q, &f));
        ck_assert_uint_eq(f.id, i);
    }
    ck_assert_uint_eq(canq_count(&q), 0);
}
END_TEST

START_TEST(test_peek_drop_flush)
{
    canq_t q;
    fw_can_frame_t buf[4];
    ck_assert_int_eq(canq_init(&q, buf, 4), FW_OK);
    fw_can_frame_t a = fr(1), b = fr(2), c = fr(3);
    ck_assert(canq_push(&q, &a));
    ck_assert(canq_push(&q, &b));
    const fw_can_frame_t *p = canq_peek(&q);
    ck_assert_ptr_nonnull(p);
    ck_assert_uint_eq(p->id, 1);
    ck_assert_uint_eq(canq_count(&q), 2);   /* peek keeps it */
    canq_drop(&q);
    ck_assert_uint_eq(canq_peek(&q)->id, 2);
    ck_assert(canq_push(&q, &c));
    canq_flush(&q);
    ck_assert_uint_eq(canq_count(&q), 0);
    ck_assert_ptr_null(canq_peek(&q));
    ck_assert_uint_eq(canq_lost(&q), 0);    /* a flush is not a loss */
}
END_TEST

/* One producer thread, one consumer thread, no lock: every frame comes out
 * once, in order, or is counted lost by the producer. */
#define SPSC_N 200000u
typedef struct spsc {
    canq_t q;
    fw_can_frame_t buf[16];
    uint32_t refused;
} spsc_t;

static void *producer(void *arg)
{
    spsc_t *s = arg;
    for (uint32_t i = 0; i < SPSC_N; i++) {
        fw_can_frame_t f = fr(i);
        if (!canq_push(&s->q, &f)) {
            s->refused++;
        }
    }
    return NULL;
}

START_TEST(test_two_threads)
{
    static spsc_t s;
    memset(&s, 0, sizeof s);
    ck_assert_int_eq(canq_init(&s.q, s.buf, 16), FW_OK);
    pthread_t t;
    ck_assert_int_eq(pthread_create(&t, NULL, producer, &s), 0);
    uint32_t got = 0, last = 0;
    bool first = true, bad_order = false, bad_data = false;
    for (;;) {
        fw_can_frame_t f;
        if (canq_pop(&s.q, &f)) {
            uint32_t v;
            memcpy(&v, f.data, 4);
            bad_data |= v != f.id;
            bad_order |= !first && f.id <= last;
            first = false;
            last = f.id;
            got++;
            if (f.id == SPSC_N - 1u) {
                break;
            }
        } else if (got + canq_lost(&s.q) == SPSC_N) {
            break;   /* the producer is done and the last frames were refused */
        }
    }
    ck_assert_int_eq(pthread_join(t, NULL), 0);
    fw_can_frame_t f;
    while (canq_pop(&s.q, &f)) {
        got++;
    }
    ck_assert(!bad_order);
    ck_assert(!bad_data);
    ck_assert_uint_eq(canq_lost(&s.q), s.refused);
    ck_assert_uint_eq(got + canq_lost(&s.q), SPSC_N);
}
END_TEST

static Suite *canq_suite(void)
{
    Suite *s = suite_create("node_canq");
    TCase *tc = tcase_create("canq");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_init_refuses_bad_capacity);
    tcase_add_test(tc, test_empty);
    tcase_add_test(tc, test_full_refuses_and_counts);
    tcase_add_test(tc, test_wraps_many_times);
    tcase_add_test(tc, test_free_running_counters_wrap);
    tcase_add_test(tc, test_peek_drop_flush);
    tcase_add_test(tc, test_two_threads);
    suite_add_tcase(s, tc);
    return s;
}

UNIT_MAIN(canq_suite)
