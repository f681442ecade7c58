/*
 * test_bus_core.c -- arbitration, delivery timing, faults and load of the
 * simulated bus (sim/bus/simbus_core.h), driven with a virtual clock.
 */
#include <errno.h>
#include <string.h>

#include "simbus_core.h"
#include "unit.h"

#define MAXD 4096
struct rec {
    int n;
    struct sbc_delivery d[MAXD];
};
static struct rec R;
static struct sbc B;

static void on_d(void *ctx, const struct sbc_delivery *d)
{
    struct rec *r = ctx;
    if (r->n < MAXD)
        r->d[r->n++] = *d;
}

static struct canfd_frame fr(uint32_t id, uint8_t len, uint8_t fill)
{
    struct canfd_frame f;
    memset(&f, 0, sizeof(f));
    f.can_id = id;
    f.len = len;
    memset(f.data, fill, len);
    return f;
}

static uint64_t bits_ns(uint32_t id, uint8_t len, uint8_t fill)
{
    struct canfd_frame f = fr(id, len, fill);
    struct canbits b;
    canbits_frame(&f, 0, &b);
    return canbits_ns(b.nominal_bits, b.data_bits, 1000000, 1000000);
}

static void setup(void)
{
    struct sbc_cfg c = {.bitrate = 1000000};
    memset(&R, 0, sizeof(R));
    ck_assert_int_eq(sbc_init(&B, &c, 0), 0);
}

static void teardown(void)
{
    sbc_free(&B);
}

static void run_all(void)
{
    for (int k = 0; k < 100000; k++) {
        uint64_t t = sbc_next_event(&B);
        if (t == SBC_NEVER)
            break;
        sbc_run(&B, t, 1, on_d, &R);
    }
}

START_TEST(lowest_id_wins)
{
    int a = sbc_client_add(&B, "a"), b = sbc_client_add(&B, "b"), c = sbc_client_add(&B, "c");
    struct canfd_frame f3 = fr(0x300, 2, 0x11), f1 = fr(0x100, 2, 0x22), f2 = fr(0x200, 2, 0x33);
    ck_assert_int_eq(sbc_submit(&B, a, &f3, 0, 1000), 0);
    ck_assert_int_eq(sbc_submit(&B, b, &f1, 0, 1000), 0);
    ck_assert_int_eq(sbc_submit(&B, c, &f2, 0, 1000), 0);
    run_all();
    ck_assert_int_eq(R.n, 3);
    ck_assert_uint_eq(R.d[0].fr.f.can_id, 0x100);
    ck_assert_uint_eq(R.d[1].fr.f.can_id, 0x200);
    ck_assert_uint_eq(R.d[2].fr.f.can_id, 0x300);
    /* back to back: each starts when the previous one's IFS ends */
    ck_assert_uint_eq(R.d[0].t_start, 1000);
    ck_assert_uint_eq(R.d[1].t_start, 1000 + bits_ns(0x100, 2, 0x22));
    ck_assert_uint_eq(B.clients[a].lost_arbitration, 2);
    ck_assert_uint_eq(B.clients[c].lost_arbitration, 1);
    ck_assert_uint_eq(B.clients[b].lost_arbitration, 0);
}
END_TEST

START_TEST(delivery_at_end_of_eof)
{
    int a = sbc_client_add(&B, "a");
    struct canfd_frame f = fr(0x000, 0, 0);
    ck_assert_int_eq(sbc_submit(&B, a, &f, 0, 5000), 0);
    /* 53 bits at 1 Mbit/s: EOF ends 50 us after SOF, the bus is free at 53 */
    sbc_run(&B, 5000 + 49999, 1, on_d, &R);
    ck_assert_int_eq(R.n, 0);
    sbc_run(&B, 5000 + 50000, 1, on_d, &R);
    ck_assert_int_eq(R.n, 1);
    ck_assert_uint_eq(R.d[0].t, 55000);
    ck_assert_uint_eq(B.busy_until, 58000);
}
END_TEST

START_TEST(busy_bus_makes_frames_wait)
{
    int a = sbc_client_add(&B, "a"), b = sbc_client_add(&B, "b"), c = sbc_client_add(&B, "c");
    struct canfd_frame big = fr(0x700, 8, 0xA5), hi = fr(0x600, 1, 1), lo = fr(0x050, 1, 2);
    ck_assert_int_eq(sbc_submit(&B, a, &big, 0, 0), 0);
    sbc_run(&B, 0, 1, on_d, &R); /* 0x700 goes on the idle bus at once */
    ck_assert_int_eq(sbc_submit(&B, b, &hi, 0, 10000), 0);
    ck_assert_int_eq(sbc_submit(&B, c, &lo, 0, 60000), 0); /* later, but lower id */
    run_all();
    ck_assert_int_eq(R.n, 3);
    ck_assert_uint_eq(R.d[0].fr.f.can_id, 0x700);
    ck_assert_uint_eq(R.d[1].fr.f.can_id, 0x050);
    ck_assert_uint_eq(R.d[2].fr.f.can_id, 0x600);
    ck_assert_uint_eq(R.d[1].t_start, bits_ns(0x700, 8, 0xA5));
}
END_TEST

START_TEST(arbitration_field_order)
{
    struct canfd_frame std = fr(0x123, 0, 0), rtr = fr(0x123 | CAN_RTR_FLAG, 0, 0);
    struct canfd_frame ext = fr(CAN_EFF_FLAG | (0x123u << 18), 0, 0);
    struct canfd_frame ext2 = fr(CAN_EFF_FLAG | (0x122u << 18) | 0x3FFFF, 0, 0);
    /* data beats remote, base beats extended of the same base id */
    ck_assert_uint_lt(sbc_arbitration_key(&std, 0), sbc_arbitration_key(&rtr, 0));
    ck_assert_uint_lt(sbc_arbitration_key(&rtr, 0), sbc_arbitration_key(&ext, 0));
    /* the base identifier decides first */
    ck_assert_uint_lt(sbc_arbitration_key(&ext2, 0), sbc_arbitration_key(&std, 0));
}
END_TEST

START_TEST(fifo_per_client)
{
    int a = sbc_client_add(&B, "a");
    struct canfd_frame x = fr(0x300, 1, 1), y = fr(0x100, 1, 2);
    ck_assert_int_eq(sbc_submit(&B, a, &x, 0, 0), 0);
    ck_assert_int_eq(sbc_submit(&B, a, &y, 0, 0), 0);
    run_all();
    ck_assert_int_eq(R.n, 2);
    ck_assert_uint_eq(R.d[0].fr.f.can_id, 0x300);
    ck_assert_uint_eq(R.d[1].fr.f.can_id, 0x100);
}
END_TEST

START_TEST(same_id_tie_broken_by_name)
{
    int z = sbc_client_add(&B, "zeta"), a = sbc_client_add(&B, "alpha");
    struct canfd_frame f1 = fr(0x100, 1, 1), f2 = fr(0x100, 1, 2);
    ck_assert_int_eq(sbc_submit(&B, z, &f1, 0, 0), 0);
    ck_assert_int_eq(sbc_submit(&B, a, &f2, 0, 0), 0);
    run_all();
    ck_assert_int_eq(R.d[0].fr.client, a);
    ck_assert_int_eq(R.d[1].fr.client, z);
}
END_TEST

START_TEST(hold_arbitration_at_now)
{
    int a = sbc_client_add(&B, "a"), b = sbc_client_add(&B, "b");
    struct canfd_frame hi = fr(0x200, 0, 0), lo = fr(0x100, 0, 0);
    ck_assert_int_eq(sbc_submit(&B, a, &hi, 0, 100), 0);
    sbc_run(&B, 100, 0, on_d, &R); /* lockstep: not yet, others may queue at 100 */
    ck_assert_uint_eq(sbc_next_event(&B), 100);
    ck_assert_int_eq(sbc_submit(&B, b, &lo, 0, 100), 0);
    run_all();
    ck_assert_uint_eq(R.d[0].fr.f.can_id, 0x100);
}
END_TEST

START_TEST(drop_is_seeded_and_counted)
{
    int a = sbc_client_add(&B, "a");
    B.faults.drop_ppm = 250000;
    sbc_set_seed(&B, 42);
    for (int i = 0; i < 2000; i++) {
        struct canfd_frame f = fr(0x100, 1, (uint8_t)i);
        ck_assert_int_eq(sbc_submit(&B, a, &f, 0, 0), 0);
    }
    run_all();
    ck_assert_uint_eq(B.tot.frames, 2000);
    ck_assert_uint_eq(B.tot.dropped + (uint64_t)R.n, 2000);
    ck_assert_uint_gt(B.tot.dropped, 400); /* 500 expected; 5 sigma ~ 97 */
    ck_assert_uint_lt(B.tot.dropped, 600);
    /* the same seed loses the same frames */
    uint8_t first[8];
    for (int i = 0; i < 8; i++)
        first[i] = R.d[i].fr.f.data[0];
    int n1 = R.n;
    sbc_free(&B);
    setup();
    a = sbc_client_add(&B, "a");
    B.faults.drop_ppm = 250000;
    sbc_set_seed(&B, 42);
    for (int i = 0; i < 2000; i++) {
        struct canfd_frame f = fr(0x100, 1, (uint8_t)i);
        sbc_submit(&B, a, &f, 0, 0);
    }
    run_all();
    ck_assert_int_eq(R.n, n1);
    for (int i = 0; i < 8; i++)
        ck_assert_uint_eq(R.d[i].fr.f.data[0], first[i]);
}
END_TEST

START_TEST(garble_flips_one_bit)
{
    int a = sbc_client_add(&B, "a");
    B.faults.garble_ppm = 1000000;
    for (int i = 0; i < 50; i++) {
        struct canfd_frame f = fr(0x100, 8, 0);
        sbc_submit(&B, a, &f, 0, 0);
    }
    run_all();
    ck_assert_int_eq(R.n, 50);
    for (int i = 0; i < 50; i++) {
        int ones = 0;
        for (int k = 0; k < 8; k++)
            ones += __builtin_popcount(R.d[i].fr.f.data[k]);
        ck_assert_int_eq(ones, 1);
        ck_assert(R.d[i].garbled);
        ck_assert_uint_eq(R.d[i].fr.f.can_id, 0x100);
    }
    ck_assert_uint_eq(B.tot.garbled, 50);
    ck_assert_uint_eq(B.tot.error_frames, 0);
}
END_TEST

/* A bit error destroys the attempt: an error frame, nobody receives it, the
 * transmitter sends it again; every frame arrives once, intact, in order. */
START_TEST(bit_errors_are_retransmitted)
{
    int a = sbc_client_add(&B, "a"), b = sbc_client_add(&B, "b");
    B.faults.corrupt_ppm = 50000;
    sbc_set_seed(&B, 7);
    for (int i = 0; i < 2000; i++) {
        struct canfd_frame f = fr(0x100, 8, (uint8_t)i);
        sbc_submit(&B, a, &f, 0, 0);
    }
    run_all();
    ck_assert_int_eq(R.n, 2000);
    for (int i = 0; i < 2000; i++) {
        ck_assert_uint_eq(R.d[i].fr.f.data[0], (uint8_t)i);
        ck_assert_uint_eq(R.d[i].fr.f.data[7], (uint8_t)i);
        ck_assert(!R.d[i].garbled);
    }
    /* 5 % of attempts fail: ~105 errors expected for 2000 frames; 5 sigma ~ 50.
     * (Above 1 in 9 the TEC would climb: +8 per error, -1 per good frame.) */
    uint64_t e = B.tot.error_frames;
    ck_assert_uint_gt(e, 55);
    ck_assert_uint_lt(e, 160);
    ck_assert_uint_eq(B.clients[a].tx_errors, e);
    ck_assert_uint_eq(B.clients[b].rx_errors, e);
    ck_assert_uint_eq(B.tot.frames, 2000);
    /* each failed attempt holds the wire: longer than 2000 clean frames,
     * at most one whole frame plus an error frame and intermission each */
    uint64_t clean = 0;
    for (int i = 0; i < 2000; i++)
        clean += bits_ns(0x100, 8, (uint8_t)i);
    uint64_t per_err = bits_ns(0x100, 8, 0) + (SBC_ERROR_FRAME_BITS + CANBITS_IFS_BITS) * 1000u;
    ck_assert_uint_gt(B.busy_until, clean);
    ck_assert_uint_le(B.busy_until, clean + e * per_err);
    ck_assert_uint_eq(B.tot.busy_ns, B.busy_until);
    /* one error and seven good frames keep the TEC where it was */
    ck_assert_uint_lt(B.clients[a].tec, SBC_PASSIVE_AT);
    ck_assert_int_eq(sbc_client_err_state(&B, a, B.busy_until), SBC_ERROR_ACTIVE);
}
END_TEST

/* A transmitter whose every attempt fails: error passive at TEC 128 (the
 * 16th error), bus-off past 255 (the 32nd): its queue is lost, it sends and
 * receives nothing, and after 128 x 11 bit times it is back, counters 0. */
START_TEST(failing_transmitter_goes_passive_then_bus_off_and_recovers)
{
    int a = sbc_client_add(&B, "a"), b = sbc_client_add(&B, "b");
    B.clients[a].tx_error_ppm = 1000000;
    for (int i = 0; i < 3; i++) {
        struct canfd_frame f = fr(0x100, 8, (uint8_t)i);
        sbc_submit(&B, a, &f, 0, 0);
    }
    /* run attempt by attempt: after 16 errors, error passive */
    for (int k = 0; k < 16; k++)
        sbc_run(&B, sbc_next_event(&B), 1, on_d, &R);
    ck_assert_uint_eq(B.clients[a].tec, 128);
    ck_assert_int_eq(sbc_client_err_state(&B, a, B.busy_until), SBC_ERROR_PASSIVE);
    ck_assert_uint_eq(B.clients[b].rec, 16);
    run_all();
    ck_assert_int_eq(R.n, 0);
    ck_assert_uint_eq(B.clients[a].tx_errors, 32);
    ck_assert_uint_eq(B.tot.bus_off, 1);
    ck_assert_uint_eq(B.tot.bus_off_discarded, 3);
    uint64_t off = B.busy_until;
    ck_assert_int_eq(sbc_client_err_state(&B, a, off), SBC_BUS_OFF);
    /* b counted 32 receive errors and still gets through */
    ck_assert_uint_eq(B.clients[b].rec, 32);
    struct canfd_frame g = fr(0x200, 1, 9);
    sbc_submit(&B, b, &g, 0, off);
    struct canfd_frame f = fr(0x100, 1, 1);
    sbc_submit(&B, a, &f, 0, off); /* bus-off: lost */
    run_all();
    ck_assert_int_eq(R.n, 1);
    ck_assert_uint_eq(R.d[0].fr.f.can_id, 0x200);
    ck_assert_uint_eq(B.tot.bus_off_discarded, 4);
    ck_assert_uint_eq(B.clients[b].rec, 32); /* a transmitter's REC stays */
    /* recovery: 1408 bit times at 1 Mbit/s after the last error frame */
    uint64_t back = off + SBC_RECOVERY_BITS * 1000u;
    ck_assert_uint_eq(sbc_next_recovery(&B), back); /* the server wakes then to tell it */
    ck_assert_int_eq(sbc_client_err_state(&B, a, back - 1), SBC_BUS_OFF);
    ck_assert_int_eq(sbc_client_err_state(&B, a, back), SBC_ERROR_ACTIVE);
    ck_assert_uint_eq(sbc_next_recovery(&B), SBC_NEVER);
    ck_assert_uint_eq(B.clients[a].tec, 0);
    B.clients[a].tx_error_ppm = 0;
    sbc_submit(&B, a, &f, 0, back);
    run_all();
    ck_assert_int_eq(R.n, 2);
    ck_assert_uint_eq(R.d[1].fr.f.can_id, 0x100);
    ck_assert_uint_eq(B.clients[b].rec, 31); /* a good frame received: one less */
    /* a passive receiver (REC >= 128) goes back to 119 on a good frame */
    B.clients[b].rec = 130;
    ck_assert_int_eq(sbc_client_err_state(&B, b, B.busy_until), SBC_ERROR_PASSIVE);
    sbc_submit(&B, a, &f, 0, B.busy_until);
    run_all();
    ck_assert_int_eq(R.n, 3);
    ck_assert_uint_eq(B.clients[b].rec, SBC_REC_PASSIVE_BACK);
    ck_assert_int_eq(sbc_client_err_state(&B, b, B.busy_until), SBC_ERROR_ACTIVE);
}
END_TEST

/* A stuck-dominant transceiver: nothing gets through; the client with a
 * frame to send counts 8 per 8 dominant bits to bus-off, the idle one 8 per
 * 8 on its REC to error passive; released, the bus-off recovers 128 x 11
 * bit times later and frames go again. */
START_TEST(stuck_dominant_stops_every_frame)
{
    int a = sbc_client_add(&B, "a"), b = sbc_client_add(&B, "b"), s = sbc_client_add(&B, "s");
    sbc_stuck(&B, s, 1, 0);
    struct canfd_frame f = fr(0x100, 8, 1);
    sbc_submit(&B, a, &f, 0, 0);
    /* the server wakes at each 8-bit period while counters move */
    ck_assert_uint_eq(sbc_next_recovery(&B), 8000u);
    sbc_run(&B, 16 * 8000u, 1, on_d, &R);
    ck_assert_uint_eq(B.clients[a].tec, 128);
    ck_assert_int_eq(sbc_client_err_state(&B, a, 16 * 8000u), SBC_ERROR_PASSIVE);
    ck_assert_int_eq(sbc_client_err_state(&B, b, 16 * 8000u), SBC_ERROR_PASSIVE);
    uint64_t t = 100 * 8000u;
    sbc_run(&B, t, 1, on_d, &R);
    ck_assert_int_eq(sbc_client_err_state(&B, a, t), SBC_BUS_OFF);
    ck_assert_uint_eq(B.clients[b].rec, 255);
    ck_assert_uint_eq(B.clients[s].rec, 255);
    ck_assert_uint_eq(sbc_next_recovery(&B), SBC_NEVER); /* settled; no recovery while stuck */
    ck_assert_uint_eq(sbc_next_event(&B), SBC_NEVER);
    /* a new transmitter on the stuck bus goes bus-off from its submit on */
    struct canfd_frame g = fr(0x200, 1, 2);
    sbc_submit(&B, b, &g, 0, t);
    sbc_run(&B, t + 40 * 8000u, 1, on_d, &R);
    ck_assert_int_eq(sbc_client_err_state(&B, b, t + 40 * 8000u), SBC_BUS_OFF);
    ck_assert_int_eq(R.n, 0);
    /* released: recovery 1408 us later, then frames go */
    uint64_t rel = 2000000u;
    sbc_stuck(&B, s, 0, rel);
    ck_assert_uint_eq(sbc_next_recovery(&B), rel + SBC_RECOVERY_BITS * 1000u);
    ck_assert_int_eq(sbc_client_err_state(&B, a, rel + SBC_RECOVERY_BITS * 1000u), SBC_ERROR_ACTIVE);
    sbc_submit(&B, a, &f, 0, rel + SBC_RECOVERY_BITS * 1000u);
    run_all();
    ck_assert_int_eq(R.n, 1);
    ck_assert_uint_eq(B.clients[a].bus_off_count, 1);
}
END_TEST

/* The bus goes dominant while a frame is on the wire: that frame is
 * destroyed (nobody receives it; its transmitter counts the error) and sent
 * again once the bus is released. (Found by fuzz_sbc: it was delivered.) */
START_TEST(stuck_destroys_the_frame_under_way)
{
    int a = sbc_client_add(&B, "a"), s = sbc_client_add(&B, "s");
    struct canfd_frame f = fr(0x100, 8, 1);
    sbc_submit(&B, a, &f, 0, 0);
    sbc_run(&B, 10000u, 1, on_d, &R); /* on the wire from 0 for ~110 us */
    ck_assert_int_eq(R.n, 0);
    sbc_stuck(&B, s, 1, 10000u);
    ck_assert_uint_eq(B.clients[a].tec, SBC_TEC_ERROR);
    /* released after 20 periods of 8 dominant bits: error passive, not bus-off */
    uint64_t rel = 10000u + 20u * 8000u;
    sbc_run(&B, rel, 1, on_d, &R);
    ck_assert_int_eq(R.n, 0);
    sbc_stuck(&B, s, 0, rel);
    ck_assert_int_eq(sbc_client_err_state(&B, a, rel), SBC_ERROR_PASSIVE);
    run_all();
    ck_assert_int_eq(R.n, 1);
    ck_assert_uint_eq(R.d[0].fr.f.can_id, 0x100);
    ck_assert_uint_ge(R.d[0].t_start, rel);
}
END_TEST

/* A babbling client: its high-priority frame at its rate; back to back it
 * starves every other identifier. */
START_TEST(babbling_client_floods_the_bus)
{
    int a = sbc_client_add(&B, "a"), b = sbc_client_add(&B, "b");
    sbc_babble(&B, a, 1000000u, 0x001, 0); /* 1 kHz */
    struct canfd_frame f = fr(0x100, 8, 1);
    sbc_submit(&B, b, &f, 0, 0);
    for (int k = 0; k < 100000 && sbc_next_event(&B) <= 10000000u; k++)
        sbc_run(&B, sbc_next_event(&B), 1, on_d, &R);
    int n1 = 0, n100 = 0;
    for (int i = 0; i < R.n; i++) {
        n1 += R.d[i].fr.f.can_id == 0x001;
        n100 += R.d[i].fr.f.can_id == 0x100;
    }
    ck_assert_int_eq(n1, 10); /* sent at 0, 1, ..., 9 ms: delivered by 10 ms */
    ck_assert_int_eq(n100, 1);
    /* back to back: b's frame waits for ever */
    memset(&R, 0, sizeof(R));
    sbc_babble(&B, a, 0, 0x001, 10000000u);
    sbc_submit(&B, b, &f, 0, 10000000u);
    sbc_run(&B, 20000000u, 1, on_d, &R);
    ck_assert_int_gt(R.n, 60);
    for (int i = 0; i < R.n; i++)
        ck_assert_uint_eq(R.d[i].fr.f.can_id, 0x001);
    sbc_babble(&B, a, SBC_NEVER, 0, 20000000u);
    run_all();
    ck_assert_uint_eq(R.d[R.n - 1].fr.f.can_id, 0x100); /* stopped: b gets through */
}
END_TEST

/* The same seed gives the same errors at the same times. */
START_TEST(bit_errors_are_seeded)
{
    uint64_t ends[2], errs[2];
    for (int run = 0; run < 2; run++) {
        if (run) {
            sbc_free(&B);
            setup();
        }
        int a = sbc_client_add(&B, "a");
        sbc_client_add(&B, "b");
        B.faults.corrupt_ppm = 100000;
        sbc_set_seed(&B, 99);
        for (int i = 0; i < 300; i++) {
            struct canfd_frame f = fr(0x100 + (uint32_t)(i % 3), 4, (uint8_t)i);
            sbc_submit(&B, a, &f, 0, (uint64_t)i * 20000u);
        }
        run_all();
        ends[run] = B.busy_until;
        errs[run] = B.tot.error_frames;
    }
    ck_assert_uint_gt(errs[0], 0);
    ck_assert_uint_eq(errs[0], errs[1]);
    ck_assert_uint_eq(ends[0], ends[1]);
}
END_TEST

START_TEST(delay_moves_delivery)
{
    int a = sbc_client_add(&B, "a");
    B.faults.delay_ns = 250000;
    struct canfd_frame f = fr(0x000, 0, 0);
    sbc_submit(&B, a, &f, 0, 0);
    run_all();
    ck_assert_uint_eq(R.d[0].t, 50000 + 250000);
    ck_assert_uint_eq(B.busy_until, 53000); /* the wire is not held longer */
}
END_TEST

START_TEST(cut_client_never_transmits)
{
    int a = sbc_client_add(&B, "a"), b = sbc_client_add(&B, "b");
    struct canfd_frame f = fr(0x100, 1, 1), g = fr(0x200, 1, 2);
    sbc_submit(&B, a, &f, 0, 0);
    sbc_client_cut(&B, a, 1);   /* queued frame goes too */
    sbc_submit(&B, a, &f, 0, 0);
    sbc_submit(&B, b, &g, 0, 0);
    run_all();
    ck_assert_int_eq(R.n, 1);
    ck_assert_uint_eq(R.d[0].fr.f.can_id, 0x200);
    ck_assert_uint_eq(B.tot.cut_discarded, 2);
    sbc_client_cut(&B, a, 0);
    sbc_submit(&B, a, &f, 0, 1000000);
    run_all();
    ck_assert_int_eq(R.n, 2);
}
END_TEST

START_TEST(closed_client_frames_still_go_out)
{
    int a = sbc_client_add(&B, "a");
    struct canfd_frame f = fr(0x100, 1, 1);
    for (int i = 0; i < 3; i++)
        ck_assert_int_eq(sbc_submit(&B, a, &f, 0, 0), 0);
    sbc_client_remove(&B, a);
    ck_assert_int_eq(sbc_submit(&B, a, &f, 0, 0), -EINVAL);
    ck_assert_int_ne(sbc_client_add(&B, "b"), a); /* slot still busy */
    run_all();
    ck_assert_int_eq(R.n, 3);
    ck_assert(!B.clients[a].used); /* freed once its queue is empty */
}
END_TEST

START_TEST(load_per_second)
{
    int a = sbc_client_add(&B, "a");
    uint64_t per = bits_ns(0x000, 0, 0); /* 53 us */
    /* 1000 frames in second 0, one every ms */
    for (int i = 0; i < 1000; i++) {
        struct canfd_frame f = fr(0x000, 0, 0);
        sbc_submit(&B, a, &f, 0, (uint64_t)i * 1000000u / 1000u * 1000u);
        sbc_run(&B, (uint64_t)i * 1000000u, 1, on_d, &R);
    }
    run_all();
    struct sbc_window w = sbc_load(&B, 1500000000u);
    ck_assert_uint_eq(w.index, 0);
    ck_assert_uint_eq(w.frames, 1000);
    ck_assert_uint_eq(w.bits, 53000);
    ck_assert_uint_eq(w.busy_ns, 1000 * per);
    /* two seconds later nothing happened in the last second */
    w = sbc_load(&B, 3500000000u);
    ck_assert_uint_eq(w.frames, 0);
    ck_assert_uint_eq(B.tot.bits, 53000);
}
END_TEST

START_TEST(bad_submissions)
{
    int a = sbc_client_add(&B, "a");
    struct canfd_frame f = fr(0x100, 0, 0);
    f.len = 9;
    ck_assert_int_eq(sbc_submit(&B, a, &f, 0, 0), -EINVAL);
    f.len = 8;
    ck_assert_int_eq(sbc_submit(&B, a, &f, 1, 0), -EINVAL); /* FD on a classic bus */
    ck_assert_int_eq(sbc_submit(&B, 99, &f, 0, 0), -EINVAL);
    ck_assert_uint_eq(B.tot.invalid, 2);
    B.cfg.queue_max = 3;
    for (int i = 0; i < 3; i++)
        ck_assert_int_eq(sbc_submit(&B, a, &f, 0, 0), 0);
    ck_assert_int_eq(sbc_submit(&B, a, &f, 0, 0), -ENOBUFS);
    struct sbc bad;
    struct sbc_cfg c = {.bitrate = 2000000};
    ck_assert_int_eq(sbc_init(&bad, &c, 0), -EINVAL);
    c.bitrate = 500000;
    c.dbitrate = 250000;
    ck_assert_int_eq(sbc_init(&bad, &c, 0), -EINVAL);
}
END_TEST

START_TEST(fd_brs_timing)
{
    struct sbc_cfg c = {.bitrate = 1000000, .dbitrate = 5000000, .fd = 1};
    sbc_free(&B);
    ck_assert_int_eq(sbc_init(&B, &c, 0), 0);
    int a = sbc_client_add(&B, "a");
    struct canfd_frame f = fr(0x000, 0, 0);
    f.flags = CANFD_BRS | CANFD_FDF; /* SocketCAN marks FD frames with FDF */
    ck_assert_int_eq(sbc_submit(&B, a, &f, 1, 0), 0);
    run_all();
    ck_assert_int_eq(R.n, 1);
    ck_assert_uint_eq(R.d[0].fr.f.flags, CANFD_BRS); /* only what is on the wire */
    ck_assert_uint_eq(B.busy_until, 38400); /* 32 bits at 1M + 32 at 5M */
    ck_assert_uint_eq(R.d[0].t, 38400 - 3000);
}
END_TEST

static Suite *bus_core_suite(void)
{
    Suite *s = suite_create("bus_core");
    TCase *t = tcase_create("core");
    tcase_add_checked_fixture(t, setup, teardown);
    tcase_add_test(t, lowest_id_wins);
    tcase_add_test(t, delivery_at_end_of_eof);
    tcase_add_test(t, busy_bus_makes_frames_wait);
    tcase_add_test(t, arbitration_field_order);
    tcase_add_test(t, fifo_per_client);
    tcase_add_test(t, same_id_tie_broken_by_name);
    tcase_add_test(t, hold_arbitration_at_now);
    tcase_add_test(t, drop_is_seeded_and_counted);
    tcase_add_test(t, garble_flips_one_bit);
    tcase_add_test(t, bit_errors_are_retransmitted);
    tcase_add_test(t, failing_transmitter_goes_passive_then_bus_off_and_recovers);
    tcase_add_test(t, stuck_dominant_stops_every_frame);
    tcase_add_test(t, stuck_destroys_the_frame_under_way);
    tcase_add_test(t, babbling_client_floods_the_bus);
    tcase_add_test(t, bit_errors_are_seeded);
    tcase_add_test(t, delay_moves_delivery);
    tcase_add_test(t, cut_client_never_transmits);
    tcase_add_test(t, closed_client_frames_still_go_out);
    tcase_add_test(t, load_per_second);
    tcase_add_test(t, bad_submissions);
    tcase_add_test(t, fd_brs_timing);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(bus_core_suite)
