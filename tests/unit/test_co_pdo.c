/* test_co_pdo.c -- PDOs: default mapping, SYNC and event-driven transmission,
 * remapping over SDO with the CiA 301 checks, RPDO robustness. */
#include <check.h>

#include "co_fake.h"
#include "unit.h"

static co_node_t node;
static fake_bus_t bus;
static int written_6040;
static int ev_rpdo_timeout;

static void on_written(void *ctx, co_node_t *n, const co_od_entry_t *e)
{
    (void)ctx;
    (void)n;
    written_6040 += e->index == 0x6040;
}

static void on_event(void *ctx, co_node_t *n, co_event_t ev, uint32_t arg)
{
    (void)ctx;
    (void)n;
    (void)arg;
    ev_rpdo_timeout += ev == CO_EV_RPDO_TIMEOUT;
}

static void setup(void)
{
    written_6040 = 0;
    ev_rpdo_timeout = 0;
    co_app_t app = {.written = on_written, .event = on_event};
    node_up(&node, &bus, 4, CO_OD_KIND_SMALL, &app);
}

static void sync_at(uint32_t now)
{
    co_frame_t f = {.id = 0x80, .len = 0};
    co_node_rx(&node, &f, now);
}

/* Node 4 on a CAN FD bus, with this file's hooks or none. */
static void fd_node_up(bool hooks)
{
    memset(&bus, 0, sizeof bus);
    co_node_cfg_t cfg = {.node_id = 4, .kind = CO_OD_KIND_SMALL, .send = fake_send,
                         .send_ctx = &bus, .fd_bus = true};
    if (hooks) {
        cfg.app = (co_app_t){.written = on_written, .event = on_event};
    }
    ck_assert_int_eq(co_node_init(&node, &cfg, 0), CO_OK);
}

/* PDO comm (0x14xx, 0x18xx) valid on cob with the n entries of map, written
 * over SDO as CiA 301 has it (not valid first, the count 0 while mapping). */
static void remap(uint16_t comm, uint32_t cob, const uint32_t *map, uint8_t n)
{
    const uint16_t mapping = (uint16_t)(comm + 0x200u);
    ck_assert_uint_eq(sdo_dl(&node, &bus, comm, 1, cob | 0x80000000u, 4, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, mapping, 0, 0, 1, 0), 0);
    for (uint8_t i = 0; i < n; i++) {
        ck_assert_uint_eq(sdo_dl(&node, &bus, mapping, (uint8_t)(i + 1u), map[i], 4, 0), 0);
    }
    ck_assert_uint_eq(sdo_dl(&node, &bus, mapping, 0, n, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, comm, 1, cob, 4, 0), 0);
}

START_TEST(no_pdo_before_operational)
{
    node.od.ram.position_actual = 1234;
    fake_clear(&bus);
    uint32_t ignored = node.cnt.rx_ignored;
    sync_at(10);
    co_node_process(&node, 20);
    ck_assert_int_eq(fake_count(&bus, 0x184), 0);
    ck_assert_int_eq(fake_count(&bus, 0x284), 0);
    /* the SYNC consumer's, pre-operational too: not ignored, a long one counted */
    ck_assert_uint_eq(node.cnt.rx_ignored, ignored);
    co_frame_t s = {.id = 0x80, .len = 2};
    co_node_rx(&node, &s, 30);
    ck_assert_uint_eq(node.sync.bad_len, 1);
    ck_assert_uint_eq(node.cnt.rx_ignored, ignored);
}
END_TEST

START_TEST(event_tpdo1_on_start_change_and_timer)
{
    node.od.ram.statusword = 0x0250;
    fake_clear(&bus);
    nmt(&node, CO_NMT_CS_START, 4, 1000);
    co_node_process(&node, 1000);
    const co_frame_t *f = fake_last(&bus, 0x184);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 3);
    ck_assert_uint_eq(f->data[0] | (f->data[1] << 8), 0x0250);
    ck_assert_uint_eq(f->data[2], 8);   /* 0x6061 */
    fake_clear(&bus);
    co_node_process(&node, 2000);
    ck_assert_int_eq(fake_count(&bus, 0x184), 0);   /* no change, no timer yet */
    node.od.ram.statusword = 0x0231;
    co_node_process(&node, 3000);
    ck_assert_int_eq(fake_count(&bus, 0x184), 1);   /* change */
    fake_clear(&bus);
    for (uint32_t t = 3000; t <= 103000; t += 1000) {
        co_node_process(&node, t);
    }
    ck_assert_int_eq(fake_count(&bus, 0x184), 1);   /* 100 ms event timer */
}
END_TEST

START_TEST(sync_tpdos)
{
    nmt(&node, CO_NMT_CS_START, 4, 0);
    node.od.ram.position_actual = (uint32_t)-5000;
    node.od.ram.velocity_actual = 250;
    fake_clear(&bus);
    for (int i = 0; i < 20; i++) {
        sync_at((uint32_t)(1000 * (i + 1)));
    }
    ck_assert_int_eq(fake_count(&bus, 0x284), 20);   /* type 1 */
    ck_assert_int_eq(fake_count(&bus, 0x384), 20);
    ck_assert_int_eq(fake_count(&bus, 0x484), 2);    /* type 10 */
    const co_frame_t *f = fake_last(&bus, 0x284);
    ck_assert_uint_eq(f->len, 8);
    ck_assert_int_eq((int32_t)co_od_decode(f->data, 4), -5000);
    ck_assert_int_eq((int32_t)co_od_decode(&f->data[4], 4), 250);
    f = fake_last(&bus, 0x484);
    ck_assert_uint_eq(f->len, 7);
    /* A SYNC with a counter byte is taken; a longer one is counted. */
    co_frame_t s = {.id = 0x80, .len = 1, .data = {3}};
    fake_clear(&bus);
    co_node_rx(&node, &s, 30000);
    ck_assert_int_eq(fake_count(&bus, 0x284), 1);
    s.len = 2;
    co_node_rx(&node, &s, 31000);
    ck_assert_int_eq(fake_count(&bus, 0x284), 1);
    ck_assert_uint_eq(node.sync.bad_len, 1);
}
END_TEST

/* A TPDO's bytes past its values are zero whatever lies beside the mapped
 * objects in the OD's RAM (co_pdo.c copies 8 bytes for each run of adjacent
 * entries), and a change beside them is no change of the TPDO. */
START_TEST(tpdo_bytes_past_the_values_are_zero)
{
    node.od.ram.position_demand = 0xFFFFFFFFu;      /* beside 0x6061, TPDO1's last */
    node.od.ram.quick_stop_option = 0xFFFFu;        /* beside 0x6041 */
    nmt(&node, CO_NMT_CS_START, 4, 1000);
    fake_clear(&bus);
    co_node_process(&node, 1000);
    const co_frame_t *f = fake_last(&bus, 0x184);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 3);
    ck_assert_uint_eq(f->data[2], 8);   /* 0x6061, not its neighbour's byte */
    for (unsigned i = 3; i < 8; i++) {
        ck_assert_uint_eq(f->data[i], 0);
    }
    node.od.ram.position_demand = 0x12345678u;
    fake_clear(&bus);
    co_node_process(&node, 2000);
    ck_assert_int_eq(fake_count(&bus, 0x184), 0);
    for (int i = 0; i < 10; i++) {
        sync_at((uint32_t)(3000 + 1000 * i));
    }
    f = fake_last(&bus, 0x484);   /* 0x2020 x, y, z and 0x1001: 7 bytes */
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 7);
    ck_assert_uint_eq(f->data[7], 0);
}
END_TEST

START_TEST(rpdo_event_and_sync)
{
    nmt(&node, CO_NMT_CS_START, 4, 0);
    co_frame_t r1 = {.id = 0x204, .len = 3, .data = {0x06, 0x00, 0x01}};
    co_node_rx(&node, &r1, 10);
    ck_assert_uint_eq(node.od.ram.controlword, 6);
    ck_assert_uint_eq(node.od.ram.modes_of_operation, 1);
    ck_assert_int_eq(written_6040, 1);
    co_frame_t r2 = {.id = 0x304, .len = 4, .data = {0x10, 0x27, 0, 0}};
    co_node_rx(&node, &r2, 20);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 0);   /* waits for SYNC */
    sync_at(30);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 10000);
}
END_TEST

START_TEST(rpdo_shorter_than_mapping_is_not_applied)
{
    nmt(&node, CO_NMT_CS_START, 4, 0);
    fake_clear(&bus);
    co_frame_t r1 = {.id = 0x204, .len = 2, .data = {0x0F, 0x00}};
    co_node_rx(&node, &r1, 10);
    ck_assert_uint_eq(node.od.ram.controlword, 0);
    ck_assert_int_eq(written_6040, 0);
    ck_assert_uint_eq(node.pdo.cnt.rpdo_short, 1);
    const co_frame_t *em = fake_last(&bus, 0x84);
    ck_assert_ptr_nonnull(em);
    ck_assert_uint_eq(em->data[0] | (em->data[1] << 8), 0x8210);
    /* A good one clears it; a longer one is applied and counted. */
    co_frame_t ok = {.id = 0x204, .len = 8, .data = {0x06, 0x00, 0x08, 9, 9, 9, 9, 9}};
    co_node_rx(&node, &ok, 20);
    ck_assert_uint_eq(node.od.ram.controlword, 6);
    ck_assert_uint_eq(node.pdo.cnt.rpdo_long, 1);
    ck_assert(!co_emcy_active(&node.emcy, 0x8210));
}
END_TEST

START_TEST(rpdo_remap_and_apply)
{
    nmt(&node, CO_NMT_CS_START, 4, 0);
    /* Map 0x6040 + 0x6073 into RPDO1; 0x6073 = 2000 is out of range. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1400, 1, 0x80000204u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 0, 0, 1, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x60400010u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 2, 0x60730010u, 4, 1), CO_SDO_AB_NO_MAP);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 2, 0x607A0020u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 0, 2, 1, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1400, 1, 0x00000204u, 4, 1), 0);
    co_frame_t r = {.id = 0x204, .len = 6, .data = {0x0F, 0, 0x20, 0x4E, 0, 0}};
    co_node_rx(&node, &r, 10);
    ck_assert_uint_eq(node.od.ram.controlword, 0x0F);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 20000);
}
END_TEST

START_TEST(remap_procedure_and_checks)
{
    /* Mapping of a valid PDO cannot change. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, 0, 1, 1), CO_SDO_AB_UNSUPPORTED);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 1, 0x60410010u, 4, 1), CO_SDO_AB_UNSUPPORTED);
    /* The COB-ID cannot change while valid. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 1, 0x40000290u, 4, 1), CO_SDO_AB_VALUE_RANGE);
    /* 29-bit IDs refused; restricted IDs refused. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 1, 0xA0000284u, 4, 1), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 1, 0x80000284u, 4, 1), 0);
    /* Entries while sub 0 != 0: refused. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 1, 0x60410010u, 4, 1), CO_SDO_AB_UNSUPPORTED);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, 0, 1, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 1, 0x10000020u, 4, 1), CO_SDO_AB_NO_MAP);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 1, 0x12340020u, 4, 1), CO_SDO_AB_NO_OBJECT);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 1, 0x60410020u, 4, 1), CO_SDO_AB_PARAM_INCOMPAT);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 1, 0x60410010u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 2, 0x60640020u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 3, 0x606C0020u, 4, 1), 0);
    /* 16 + 32 + 32 bits > 64: refused (a classic bus); 17 entries: too high. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, 3, 1, 1), CO_SDO_AB_MAP_LEN);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, CO_OD_PDO_MAX_ENTRIES + 1u, 1, 1),
                      CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, 2, 1, 1), 0);
    /* Transmission types 241..253 refused; inhibit time writable while not valid. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 2, 252, 1, 1), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 2, 2, 1, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 1, 0x40000291u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 3, 10, 2, 1), CO_SDO_AB_VALUE_RANGE);
    nmt(&node, CO_NMT_CS_START, 4, 2);
    node.od.ram.statusword = 0x1234;
    node.od.ram.position_actual = 77;
    fake_clear(&bus);
    sync_at(10);
    ck_assert_int_eq(fake_count(&bus, 0x291), 0);
    sync_at(20);
    const co_frame_t *f = fake_last(&bus, 0x291);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 6);
    ck_assert_uint_eq(f->data[0] | (f->data[1] << 8), 0x1234);
    ck_assert_uint_eq(co_od_decode(&f->data[2], 4), 77);
    ck_assert_int_eq(fake_count(&bus, 0x284), 0);
}
END_TEST

/* The `fd` map's TPDO1 (jaco2_pdo.py): 13 entries, 28 bytes. */
static const uint32_t fd_tpdo1[] = {0x60410010u, 0x60610008u, 0x60640020u, 0x606C0020u,
                                    0x60780010u, 0x60770010u, 0x20100010u, 0x20110010u,
                                    0x603F0010u, 0x10010008u, 0x20200110u, 0x20200210u,
                                    0x20200310u};
#define FD_TPDO1_N (sizeof fd_tpdo1 / sizeof fd_tpdo1[0])

/* TPDO1 of node 4 disabled, its mapping emptied and written with fd_tpdo1;
 * the answer to sub 0 = 13. */
static uint32_t map_fd_tpdo1(void)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1800, 1, 0xC0000184u, 4, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1800, 2, 1, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A00, 0, 0, 1, 0), 0);
    for (uint8_t i = 0; i < FD_TPDO1_N; i++) {
        ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A00, (uint8_t)(i + 1u), fd_tpdo1[i], 4, 0), 0);
    }
    return sdo_dl(&node, &bus, 0x1A00, 0, FD_TPDO1_N, 1, 0);
}

/* A node on a classic bus refuses a mapping over 8 bytes with 0x06040042
 * and keeps its PDO as it was (classic frames). */
START_TEST(classic_bus_refuses_a_mapping_over_8_bytes)
{
    ck_assert_uint_eq(map_fd_tpdo1(), CO_SDO_AB_MAP_LEN);
    ck_assert_uint_eq(CO_SDO_AB_MAP_LEN, 0x06040042u);
    uint32_t n = 99;
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1A00, 0, &n, 0), 0);
    ck_assert_uint_eq(n, 0);   /* nothing mapped: the refused count was not stored */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A00, 0, 3, 1, 0), 0);  /* 2 + 1 + 4 bytes fit */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1800, 1, 0x40000184u, 4, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    fake_clear(&bus);
    sync_at(1000);
    const co_frame_t *f = fake_last(&bus, 0x184);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 7);
    ck_assert(!co_frame_is_fd(f));
}
END_TEST

/* On a CAN FD bus the same mapping is taken, and TPDO1 goes out at every
 * SYNC as an FD frame of 32 bytes (28 mapped, zero padding) with every
 * field at its offset; SDO answers and the heartbeat stay classic. */
START_TEST(fd_bus_maps_28_bytes_and_sends_fd_frames)
{
    fd_node_up(true);
    ck_assert_uint_eq(map_fd_tpdo1(), 0);
    const co_frame_t *a = fake_last(&bus, 0x584);
    ck_assert_ptr_nonnull(a);
    ck_assert(!co_frame_is_fd(a));   /* the SDO answer: classic */
    ck_assert_uint_eq(a->len, 8);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1800, 1, 0x40000184u, 4, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    node.od.ram.statusword = 0x1237;
    node.od.ram.position_actual = (uint32_t)-123456;
    node.od.ram.velocity_actual = 4242;
    node.od.ram.error_code = 0x8611;
    fake_clear(&bus);
    sync_at(1000);
    sync_at(2000);
    ck_assert_int_eq(fake_count(&bus, 0x184), 2);
    const co_frame_t *f = fake_last(&bus, 0x184);
    ck_assert_uint_eq(f->flags, CO_FRAME_FD);
    ck_assert_uint_eq(f->len, 32);
    ck_assert_uint_eq(co_od_decode(&f->data[0], 2), 0x1237);
    ck_assert_int_eq((int32_t)co_od_decode(&f->data[3], 4), -123456);
    ck_assert_int_eq((int32_t)co_od_decode(&f->data[7], 4), 4242);
    ck_assert_uint_eq(co_od_decode(&f->data[19], 2), 0x8611);
    for (unsigned i = 28; i < 32; i++) {
        ck_assert_uint_eq(f->data[i], 0);
    }
    /* every PDO is an FD frame on this bus, a short one too (TPDO2, 8 bytes) */
    f = fake_last(&bus, 0x284);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->flags, CO_FRAME_FD);
    ck_assert_uint_eq(f->len, 8);
    /* an RPDO as an FD frame is applied; an FD frame to the SDO server is not answered */
    co_frame_t r = {.id = 0x204, .len = 3, .flags = CO_FRAME_FD, .data = {0x0F, 0x00, 0x08}};
    co_node_rx(&node, &r, 3000);
    ck_assert_uint_eq(node.od.ram.controlword, 0x0F);
    uint32_t ignored = node.cnt.rx_ignored;
    fake_clear(&bus);
    co_frame_t sdo = {.id = 0x604, .len = 8, .flags = CO_FRAME_FD, .data = {0x40, 0x00, 0x10, 0x00}};
    co_node_rx(&node, &sdo, 4000);
    ck_assert_int_eq(fake_count(&bus, 0x584), 0);
    ck_assert_uint_eq(node.cnt.rx_ignored, ignored + 1u);
}
END_TEST

/* On an FD bus the limit is 64 bytes: 16 entries of 32 bits are 64 bytes
 * (taken); the classic limit of 8 bytes does not apply. Over 64 cannot be
 * written with 16 entries of at most 32 bits, so the check is the sum. */
START_TEST(fd_bus_takes_64_bytes)
{
    fd_node_up(false);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, 0, 1, 0), CO_SDO_AB_UNSUPPORTED);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 1, 0xC0000284u, 4, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, 0, 1, 0), 0);
    for (uint8_t i = 1; i <= CO_OD_PDO_MAX_ENTRIES; i++) {
        ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, i, 0x60640020u, 4, 0), 0);
    }
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, CO_OD_PDO_MAX_ENTRIES, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 1, 0x40000284u, 4, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    fake_clear(&bus);
    sync_at(1000);
    const co_frame_t *f = fake_last(&bus, 0x284);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->len, 64);
    ck_assert_uint_eq(f->flags, CO_FRAME_FD);
}
END_TEST

/* On an FD bus, a TPDO of entries that lie one after another in the OD's
 * RAM (0x6062, 0x6064, 0x606C: 12 bytes; 0x2010, 0x2011; 0x2020 sub 1-3)
 * with others between them: every value in its place, zeros past them to
 * the FD length (co_pdo.c copies the runs of adjacent entries, at most 8
 * bytes a run). */
static const uint32_t adjacent_tpdo2[] = {
    0x60620020u, 0x60640020u, 0x606C0020u, 0x60410010u, 0x20100010u,
    0x20110010u, 0x10010008u, 0x20200110u, 0x20200210u, 0x20200310u};
#define ADJACENT_N (sizeof adjacent_tpdo2 / sizeof adjacent_tpdo2[0])

START_TEST(fd_tpdo_of_entries_adjacent_in_ram)
{
    fd_node_up(false);
    remap(0x1801, 0x40000284u, adjacent_tpdo2, ADJACENT_N);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    co_od_ram_t *r = &node.od.ram;
    r->position_demand = 0x14131211u;
    r->position_actual = 0x24232221u;
    r->velocity_actual = 0x34333231u;
    r->statusword = 0x4241u;
    r->temperature_dC = 0x5251u;
    r->derated_cap_permille = 0x6261u;
    r->error_register = 0x71u;
    r->accel_x = 0x8281u;
    r->accel_y = 0x9291u;
    r->accel_z = 0xA2A1u;
    fake_clear(&bus);
    sync_at(1000);
    const co_frame_t *f = fake_last(&bus, 0x284);
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(f->flags, CO_FRAME_FD);
    ck_assert_uint_eq(f->len, 32);   /* 25 bytes mapped */
    size_t pos = 0;
    for (unsigned i = 0; i < ADJACENT_N; i++) {
        const co_od_entry_t *e =
            co_od_find((uint16_t)(adjacent_tpdo2[i] >> 16), (uint8_t)(adjacent_tpdo2[i] >> 8), NULL);
        ck_assert_ptr_nonnull(e);
        uint8_t want[4];
        ck_assert_uint_eq(co_od_read(&node.od, e, want, sizeof want), e->size);
        ck_assert_mem_eq(&f->data[pos], want, e->size);
        pos += e->size;
    }
    ck_assert_uint_eq(pos, 25);
    for (; pos < 32; pos++) {
        ck_assert_uint_eq(f->data[pos], 0);
    }
}
END_TEST

/* On an FD bus, a synchronous RPDO of 12 bytes (an FD length: a frame of
 * exactly its mapping, dummy entries in it) is kept whole for the SYNC. */
START_TEST(fd_bus_sync_rpdo_of_12_bytes)
{
    fd_node_up(true);
    static const uint32_t map[] = {0x607A0020u, 0x00070020u, 0x60400010u, 0x60600008u, 0x00050008u};
    remap(0x1401, 0x304u, map, sizeof map / sizeof map[0]);
    ck_assert_uint_eq(node.pdo.rpdo[1].cfg.len, 12);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    co_frame_t r = {.id = 0x304, .len = 12, .flags = CO_FRAME_FD,
                    .data = {0x20, 0x4E, 0, 0, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F, 0x00, 0x08, 0xFF}};
    co_node_rx(&node, &r, 1000);
    ck_assert_uint_eq(node.od.ram.target_position, 0);   /* synchronous: at the next SYNC */
    sync_at(1100);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 20000);
    ck_assert_uint_eq(node.od.ram.controlword, 0x0F);
    ck_assert_uint_eq(node.od.ram.modes_of_operation, 8);
    ck_assert_uint_eq(node.pdo.cnt.rpdo_long, 0);
}
END_TEST

/* The master's shared RPDO (jaco2_pdo.py, map fd_shared): node 4, slot 3 of
 * 9 (6 bytes each), maps CiA 301 dummy entries over the other slots and its
 * controlword and target in its own, on COB-ID 0x200 (the DCF's values,
 * firmware/od/dcf/fd_shared/jaco2_node4.dcf). It applies its slot only, at
 * the SYNC; a 64-byte frame (54 mapped, FD padding) is not "long"; a frame
 * shorter than the mapping is not applied. */
static const uint32_t shared_rpdo1_node4[] = {
    0x00070020u, 0x00070020u, 0x00070020u, 0x00070020u, 0x00060010u,   /* slots 0-2 */
    0x60400010u, 0x607A0020u,                                         /* slot 3 */
    0x00070020u, 0x00070020u, 0x00070020u, 0x00070020u, 0x00070020u,  /* slots 4-8 */
    0x00070020u, 0x00070020u, 0x00060010u};
#define SHARED_N (sizeof shared_rpdo1_node4 / sizeof shared_rpdo1_node4[0])

START_TEST(fd_bus_shared_rpdo_with_dummy_entries)
{
    written_6040 = 0;
    fd_node_up(true);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1400, 1, 0x80000200u, 4, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1400, 2, 1, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 0, 0, 1, 0), 0);
    for (uint8_t i = 0; i < SHARED_N; i++) {
        ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, (uint8_t)(i + 1u), shared_rpdo1_node4[i], 4, 0), 0);
    }
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 16, 0, 4, 0), 0);   /* the unused one: 0 */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 0, SHARED_N, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1400, 1, 0x00000200u, 4, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    co_frame_t r = {.id = 0x200, .len = 64, .flags = CO_FRAME_FD};
    memset(r.data, 0xFF, sizeof r.data);   /* the other nodes' slots */
    const uint8_t mine[6] = {0x0F, 0x00, 0x20, 0x4E, 0x00, 0x00};   /* 0x000F, 20000 */
    memcpy(&r.data[18], mine, sizeof mine);
    node.od.ram.controlword = 0;
    node.od.ram.target_position = 0;
    co_node_rx(&node, &r, 1000);
    ck_assert_uint_eq(node.od.ram.controlword, 0);   /* synchronous: at the next SYNC */
    sync_at(1100);
    ck_assert_uint_eq(node.od.ram.controlword, 0x0F);
    ck_assert_int_eq((int32_t)node.od.ram.target_position, 20000);
    ck_assert_int_eq(written_6040, 1);   /* its own controlword only, no dummy written */
    ck_assert_uint_eq(node.pdo.cnt.rpdo_long, 0);
    ck_assert_uint_eq(node.pdo.cnt.rpdo_refused, 0);
    /* a frame shorter than the 54 mapped bytes: not applied */
    co_frame_t shortf = r;
    shortf.len = 48;
    shortf.data[18] = 0x06;
    co_node_rx(&node, &shortf, 2000);
    sync_at(2100);
    ck_assert_uint_eq(node.od.ram.controlword, 0x0F);
    ck_assert_uint_eq(node.pdo.cnt.rpdo_short, 1);
    /* the node's own RPDO1 ID is no longer its RPDO */
    co_frame_t own = {.id = 0x204, .len = 6, .flags = CO_FRAME_FD, .data = {0x06, 0x00}};
    co_node_rx(&node, &own, 3000);
    sync_at(3100);
    ck_assert_uint_eq(node.od.ram.controlword, 0x0F);
}
END_TEST

/* Dummy entries: an RPDO only (0x06040041 in a TPDO), the data types
 * INTEGER8 .. UNSIGNED32 at sub-index 0 only (0x06040041 for BOOLEAN, other
 * types, another sub-index), of their type's length (0x06040043), counted
 * in the PDO's length (0x06040042 past 8 bytes on a classic bus). */
START_TEST(dummy_entries_checked)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1801, 1, 0xC0000284u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 0, 0, 1, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1A01, 1, 0x00070020u, 4, 1), CO_SDO_AB_NO_MAP);
    ck_assert_uint_eq(CO_SDO_AB_NO_MAP, 0x06040041u);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1400, 1, 0x80000204u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 0, 0, 1, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x00010001u, 4, 1), CO_SDO_AB_NO_MAP);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x00080020u, 4, 1), CO_SDO_AB_NO_MAP);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x00070120u, 4, 1), CO_SDO_AB_NO_MAP);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x00070010u, 4, 1), CO_SDO_AB_PARAM_INCOMPAT);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x00020008u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x00030010u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x00050008u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 1, 0x00070020u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 2, 0x60400010u, 4, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 3, 0x00040020u, 4, 1), 0);
    /* 4 + 2 + 4 bytes: over a classic PDO */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 0, 3, 1, 1), CO_SDO_AB_MAP_LEN);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1600, 0, 2, 1, 1), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1400, 1, 0x00000204u, 4, 1), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    written_6040 = 0;
    co_frame_t r = {.id = 0x204, .len = 6, .data = {0xAA, 0xBB, 0xCC, 0xDD, 0x06, 0x00}};
    co_node_rx(&node, &r, 10);
    ck_assert_uint_eq(node.od.ram.controlword, 0x06);
    ck_assert_int_eq(written_6040, 1);
    /* an FD frame longer than the FD length of the mapping is long */
    co_frame_t l = {.id = 0x204, .len = 12, .flags = CO_FRAME_FD, .data = {0, 0, 0, 0, 0x07, 0x00}};
    co_node_rx(&node, &l, 20);
    ck_assert_uint_eq(node.pdo.cnt.rpdo_long, 1);
}
END_TEST

START_TEST(tpdo_inhibit_time)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1800, 1, 0xC0000184u, 4, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1800, 3, 100, 2, 0), 0);   /* 10 ms */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1800, 5, 0, 2, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1800, 1, 0x40000184u, 4, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    fake_clear(&bus);
    for (uint32_t t = 0; t < 50000; t += 1000) {
        node.od.ram.statusword = (uint16_t)t;   /* changes every call */
        co_node_process(&node, t);
    }
    ck_assert_int_eq(fake_count(&bus, 0x184), 5);
}
END_TEST

START_TEST(rpdo_deadline_raises_emcy_once)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1400, 5, 50, 2, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    co_frame_t r1 = {.id = 0x204, .len = 3, .data = {0x06, 0x00, 0x08}};
    co_node_rx(&node, &r1, 1000);
    fake_clear(&bus);
    for (uint32_t t = 1000; t < 200000; t += 1000) {
        co_node_process(&node, t);
    }
    ck_assert_int_eq(ev_rpdo_timeout, 1);
    ck_assert(co_emcy_active(&node.emcy, 0x8250));
    ck_assert_int_eq(fake_count(&bus, 0x84), 1);
    co_node_rx(&node, &r1, 200000);
    ck_assert(!co_emcy_active(&node.emcy, 0x8250));
}
END_TEST


/* A SYNC at t that applies the kept target, then ticks to t_end with no RPDO. */
static void sync_then_silence(uint32_t t, uint32_t t_end, uint32_t target)
{
    sync_at(t);
    ck_assert_uint_eq(node.od.ram.target_position, target);
    for (uint32_t u = t; u < t_end; u += 1000) {
        co_node_process(&node, u);
    }
}

/* The synchronous RPDO (RPDO2, the target) as the asynchronous one above: a
 * short frame raises 0x8210 and a good one clears it; after its deadline
 * (0x8250) the next one clears the timeout; both are kept for the SYNC. */
START_TEST(sync_rpdo_clears_short_and_deadline_emcy)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1401, 5, 50, 2, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    co_frame_t shrt = {.id = 0x304, .len = 2, .data = {0x10, 0x27}};
    co_node_rx(&node, &shrt, 1000);
    ck_assert(co_emcy_active(&node.emcy, 0x8210));
    co_frame_t r2 = {.id = 0x304, .len = 4, .data = {0x10, 0x27, 0, 0}};   /* 10000 */
    co_node_rx(&node, &r2, 2000);
    ck_assert(!co_emcy_active(&node.emcy, 0x8210));
    ck_assert_uint_eq(node.od.ram.target_position, 0);   /* waits for SYNC */
    sync_then_silence(3000, 200000, 10000);
    ck_assert_int_eq(ev_rpdo_timeout, 1);
    ck_assert(co_emcy_active(&node.emcy, 0x8250));
    ck_assert(node.pdo.rpdo[1].timed_out);
    r2.data[0] = 0x20;   /* 20000 */
    r2.data[1] = 0x4E;
    co_node_rx(&node, &r2, 200000);
    ck_assert(!co_emcy_active(&node.emcy, 0x8250));
    ck_assert(!node.pdo.rpdo[1].timed_out);
    sync_at(201000);
    ck_assert_uint_eq(node.od.ram.target_position, 20000);
}
END_TEST

/* An RPDO timeout that found the EMCY active list full (no 0x8250 active):
 * once the other errors clear, no EMCY is active but the RPDO is still timed
 * out; its next frame ends the timeout (co_pdo_rx's fast path does not take
 * it), so the deadline is armed again and a second loss stops the drive
 * again. */
START_TEST(timeout_with_the_emcy_list_full)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1401, 5, 50, 2, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    for (uint16_t i = 0; i < CO_CFG_EMCY_ACTIVE; i++) {
        ck_assert_int_eq(co_emcy_raise(&node.emcy, (uint16_t)(0xFF00u + i), 0x80, 0), CO_OK);
    }
    co_frame_t r2 = {.id = 0x304, .len = 4, .data = {0x10, 0x27, 0, 0}};   /* 10000 */
    co_node_rx(&node, &r2, 1000);
    uint32_t dropped = node.emcy.dropped;
    for (uint32_t t = 1000; t < 100000; t += 1000) {
        co_node_process(&node, t);
    }
    ck_assert_int_eq(ev_rpdo_timeout, 1);
    ck_assert(node.pdo.rpdo[1].timed_out);
    ck_assert(!co_emcy_active(&node.emcy, 0x8250));   /* no room for it */
    ck_assert_uint_eq(node.emcy.dropped, dropped + 1u);
    for (uint16_t i = 0; i < CO_CFG_EMCY_ACTIVE; i++) {
        co_emcy_clear(&node.emcy, (uint16_t)(0xFF00u + i));
    }
    ck_assert(!co_emcy_any(&node.emcy));
    co_node_rx(&node, &r2, 100000);
    ck_assert(!node.pdo.rpdo[1].timed_out);
    sync_then_silence(101000, 200000, 10000);
    ck_assert_int_eq(ev_rpdo_timeout, 2);
    ck_assert(co_emcy_active(&node.emcy, 0x8250));
}
END_TEST

START_TEST(acyclic_synchronous_tpdo_sends_on_change_only)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1802, 1, 0xC0000384u, 4, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1802, 2, 0, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1802, 1, 0x40000384u, 4, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    fake_clear(&bus);
    sync_at(1000);
    ck_assert_int_eq(fake_count(&bus, 0x384), 1);   /* first SYNC: sent */
    sync_at(2000);
    ck_assert_int_eq(fake_count(&bus, 0x384), 1);   /* nothing changed */
    node.od.ram.temperature_dC = 420;
    co_node_process(&node, 2500);
    ck_assert_int_eq(fake_count(&bus, 0x384), 1);   /* waits for the SYNC */
    sync_at(3000);
    ck_assert_int_eq(fake_count(&bus, 0x384), 2);
}
END_TEST

START_TEST(sync_and_emcy_cob_id_checks)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1005, 0, 0x40000080u, 4, 0), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1005, 0, 0x20000080u, 4, 0), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1005, 0, 0x00000081u, 4, 0), 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    fake_clear(&bus);
    sync_at(1000);                                   /* 0x080 is no longer SYNC */
    ck_assert_int_eq(fake_count(&bus, 0x284), 0);
    co_frame_t s = {.id = 0x81, .len = 0};
    co_node_rx(&node, &s, 2000);
    ck_assert_int_eq(fake_count(&bus, 0x284), 1);
    /* EMCY: the ID changes only while not valid; not valid = silent. */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1014, 0, 0x90u, 4, 0), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1014, 0, 0x80000084u, 4, 0), 0);
    fake_clear(&bus);
    co_emcy_raise(&node.emcy, 0x1000, 1, 0);
    ck_assert_int_eq(fake_count(&bus, 0x84), 0);
    ck_assert_uint_eq(node.od.ram.error_register, 1);     /* the register still says so */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1014, 0, 0x000000A4u, 4, 0), 0);
    co_emcy_raise(&node.emcy, 0x2310, 2, 0);
    ck_assert_int_eq(fake_count(&bus, 0xA4), 1);
}
END_TEST

static void sync_counter_at(uint8_t counter, uint32_t now)
{
    co_frame_t f = {.id = 0x80, .len = 1, .data = {counter}};
    co_node_rx(&node, &f, now);
}

/* CiA 301's SYNC counter: with 0x1019 = 10 and TPDO4 (type 10) given the
 * SYNC start value 4, TPDO4 goes first at the SYNC with counter 4, then at
 * every 10th SYNC (counter 4 of each run); type 1 at every SYNC. With 0x1019
 * 0 the counter byte is ignored and the start value does nothing. */
START_TEST(sync_start_value_sets_a_tpdos_phase)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 1, 1, 0), CO_SDO_AB_VALUE_RANGE);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 241, 1, 0), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 6, 241, 1, 0), CO_SDO_AB_VALUE_HIGH);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 10, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 6, 4, 1, 0), 0);
    uint32_t v = 0;
    ck_assert_uint_eq(sdo_ul(&node, &bus, 0x1803, 6, &v, 0), 0);
    ck_assert_uint_eq(v, 4);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    fake_clear(&bus);
    int at[25];
    for (int i = 0; i < 25; i++) {
        int before = fake_count(&bus, 0x484);
        sync_counter_at((uint8_t)(i % 10 + 1), (uint32_t)(1000 * (i + 1)));
        at[i] = fake_count(&bus, 0x484) - before;
    }
    for (int i = 0; i < 25; i++) {
        ck_assert_msg(at[i] == (i % 10 == 3), "SYNC %d (counter %d): %d TPDO4", i, i % 10 + 1,
                      at[i]);
    }
    ck_assert_int_eq(fake_count(&bus, 0x284), 25);
    /* a node that expects no counter: every 10th SYNC from the start */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 0, 1, 0), 0);
    nmt(&node, CO_NMT_CS_STOP, 4, 0);
    nmt(&node, CO_NMT_CS_START, 4, 0);
    fake_clear(&bus);
    for (int i = 0; i < 20; i++) {
        int before = fake_count(&bus, 0x484);
        sync_counter_at((uint8_t)(i % 10 + 1), (uint32_t)(40000 + 1000 * i));
        ck_assert_int_eq(fake_count(&bus, 0x484) - before, i % 10 == 9);
    }
}
END_TEST

/* A start value the counter never reaches would keep its TPDO off the bus
 * for good: with the counter on, a start value past it is refused, and so is
 * a counter below a valid TPDO's start value, and making valid a TPDO whose
 * start value is past the counter; with it off (0x1019 = 0) any start value
 * is taken, so a master switches it off, writes the PDOs, and on. */
START_TEST(sync_start_value_never_past_the_counter)
{
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 10, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 6, 11, 1, 0), CO_SDO_AB_PARAM_INCOMPAT);
    ck_assert_uint_eq(co_od_get_at(&node.od, 0x1803, 6), 0);   /* unchanged */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 6, 10, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 9, 1, 0), CO_SDO_AB_PARAM_INCOMPAT);
    ck_assert_uint_eq(co_od_get_at(&node.od, 0x1019, 0), 10);   /* unchanged */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 0, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 6, 40, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 39, 1, 0), CO_SDO_AB_PARAM_INCOMPAT);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 40, 1, 0), 0);
    /* an invalid TPDO's start value waits until it is made valid */
    uint32_t cob = co_od_get_at(&node.od, 0x1803, 1);
    ck_assert_uint_eq(cob & 0x80000000u, 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 1, cob | 0x80000000u, 4, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1019, 0, 10, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 1, cob, 4, 0), CO_SDO_AB_PARAM_INCOMPAT);
    ck_assert_uint_eq(co_od_get_at(&node.od, 0x1803, 1), cob | 0x80000000u);   /* still invalid */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 6, 4, 1, 0), 0);
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1803, 1, cob, 4, 0), 0);
}
END_TEST

/* CiA 301's restricted CAN-IDs (the ends of every range, and IDs this
 * node uses itself: NMT, its SDO server, its heartbeat). */
static const uint32_t restricted[] = {0x000, 0x001, 0x07F, 0x101, 0x180, 0x581, 0x584,
                                      0x5FF, 0x601, 0x602, 0x604, 0x67F, 0x6E0, 0x6FF, 0x701,
                                      0x702, 0x704, 0x77F, 0x780, 0x7FF};
/* Their neighbours, which are allowed (0x181-0x1FF are TPDO1 IDs, not
 * restricted: which node's PDO an ID may be is the integrator's choice). */
static const uint32_t allowed[] = {0x080, 0x100, 0x181, 0x580, 0x600, 0x680, 0x6DF, 0x700};

START_TEST(restricted_cob_ids_refused_on_every_writable_cob_id)
{
    for (unsigned i = 0; i < sizeof(restricted) / sizeof(restricted[0]); i++) {
        uint32_t id = restricted[i];
        ck_assert_msg(sdo_dl(&node, &bus, 0x1005, 0, id, 4, 0) == CO_SDO_AB_VALUE_RANGE,
                      "0x1005 = 0x%03X accepted", (unsigned)id);
        ck_assert_uint_eq(co_od_get_at(&node.od, 0x1005, 0), 0x80u);  /* unchanged */
        /* EMCY, RPDO1, TPDO1: made not valid first (accepted), then valid with the ID */
        const uint16_t obj[][2] = {{0x1014, 0}, {0x1400, 1}, {0x1800, 1}};
        for (unsigned k = 0; k < 3; k++) {
            uint32_t before = co_od_get_at(&node.od, obj[k][0], (uint8_t)obj[k][1]);
            uint32_t off = 0x80000000u | (before & 0x7FFu);
            ck_assert_uint_eq(sdo_dl(&node, &bus, obj[k][0], (uint8_t)obj[k][1], off, 4, 0), 0);
            ck_assert_msg(sdo_dl(&node, &bus, obj[k][0], (uint8_t)obj[k][1], id, 4, 0) ==
                              CO_SDO_AB_VALUE_RANGE,
                          "0x%04X sub %u = 0x%03X accepted", obj[k][0], obj[k][1], (unsigned)id);
            ck_assert_uint_eq(co_od_get_at(&node.od, obj[k][0], (uint8_t)obj[k][1]), off);
            /* not valid, any ID may be stored (CiA 301) */
            ck_assert_uint_eq(
                sdo_dl(&node, &bus, obj[k][0], (uint8_t)obj[k][1], before, 4, 0), 0);
        }
    }
    for (unsigned i = 0; i < sizeof(allowed) / sizeof(allowed[0]); i++) {
        ck_assert_msg(sdo_dl(&node, &bus, 0x1005, 0, allowed[i], 4, 0) == 0,
                      "0x1005 = 0x%03X refused", (unsigned)allowed[i]);
        ck_assert_uint_eq(co_od_get_at(&node.od, 0x1005, 0), allowed[i]);
    }
    /* every refusal above came on 0x584 (sdo_dl checks): with 0x602 refused
     * as SYNC, the SDO server still answers */
    ck_assert_uint_eq(sdo_dl(&node, &bus, 0x1005, 0, 0x80u, 4, 0), 0);
}
END_TEST

/* The PDOs and the SYNC consumer as objects alone: an OD, the object access,
 * the EMCY producer and a way out; no co_node_t (the NMT state is the
 * caller's: "operational" is passed in). */
START_TEST(pdos_and_sync_alone)
{
    static fake_services_t sv;
    static co_pdo_t pdo;
    static co_sync_t sync;
    services_up(&sv, &bus, 4, CO_OD_KIND_SMALL, NULL);
    co_pdo_init(&pdo, &sv.od, &sv.acc, &sv.emcy, &sv.tx);
    co_pdo_reset(&pdo);
    co_pdo_start(&pdo);
    co_sync_init(&sync, &sv.od, &pdo);
    ck_assert(co_sync_is(&sync, 0x80));
    ck_assert(!co_sync_is(&sync, 0x81));
    /* RPDO2 (0x304): the target, applied at the next SYNC */
    unsigned n = 99;
    ck_assert(co_pdo_rpdo_of(&pdo, 0x304, &n));
    co_frame_t r = {.id = 0x304, .len = 4, .data = {0x40, 0xE2, 0x01, 0x00}};   /* 123456 */
    co_pdo_rx(&pdo, n, &r, 100);
    ck_assert_uint_ne(sv.od.ram.target_position, 123456u);
    co_frame_t s0 = {.id = 0x80, .len = 0};
    fake_clear(&bus);
    ck_assert(!co_sync_rx(&sync, &s0, false, 200));   /* not operational: nothing */
    ck_assert_int_eq(bus.n, 0);
    ck_assert(co_sync_rx(&sync, &s0, true, 300));
    ck_assert_uint_eq(sv.od.ram.target_position, 123456u);
    ck_assert_int_eq(fake_count(&bus, 0x284), 1);      /* synchronous TPDO2 */
    co_frame_t s2 = {.id = 0x80, .len = 2};
    ck_assert(!co_sync_rx(&sync, &s2, true, 400));
    ck_assert_uint_eq(sync.bad_len, 1);
    /* a short RPDO: not applied, counted, EMCY 0x8210 */
    r.len = 2;
    co_pdo_rx(&pdo, n, &r, 500);
    ck_assert_uint_eq(pdo.cnt.rpdo_short, 1);
    ck_assert(co_emcy_active(&sv.emcy, 0x8210));
    ck_assert_uint_eq(co_pdo_process(&pdo, 600), 0);
    ck_assert_uint_eq(sv.failed, 0);
}
END_TEST

static Suite *co_pdo_suite(void)
{
    Suite *s = suite_create("co_pdo");
    TCase *t = tcase_create("pdo");
    tcase_add_checked_fixture(t, setup, NULL);
    tcase_add_test(t, no_pdo_before_operational);
    tcase_add_test(t, event_tpdo1_on_start_change_and_timer);
    tcase_add_test(t, sync_tpdos);
    tcase_add_test(t, tpdo_bytes_past_the_values_are_zero);
    tcase_add_test(t, rpdo_event_and_sync);
    tcase_add_test(t, rpdo_shorter_than_mapping_is_not_applied);
    tcase_add_test(t, rpdo_remap_and_apply);
    tcase_add_test(t, remap_procedure_and_checks);
    tcase_add_test(t, classic_bus_refuses_a_mapping_over_8_bytes);
    tcase_add_test(t, fd_bus_maps_28_bytes_and_sends_fd_frames);
    tcase_add_test(t, fd_bus_takes_64_bytes);
    tcase_add_test(t, fd_tpdo_of_entries_adjacent_in_ram);
    tcase_add_test(t, fd_bus_sync_rpdo_of_12_bytes);
    tcase_add_test(t, fd_bus_shared_rpdo_with_dummy_entries);
    tcase_add_test(t, dummy_entries_checked);
    tcase_add_test(t, tpdo_inhibit_time);
    tcase_add_test(t, rpdo_deadline_raises_emcy_once);
    tcase_add_test(t, sync_rpdo_clears_short_and_deadline_emcy);
    tcase_add_test(t, timeout_with_the_emcy_list_full);
    tcase_add_test(t, acyclic_synchronous_tpdo_sends_on_change_only);
    tcase_add_test(t, sync_and_emcy_cob_id_checks);
    tcase_add_test(t, sync_start_value_sets_a_tpdos_phase);
    tcase_add_test(t, sync_start_value_never_past_the_counter);
    tcase_add_test(t, restricted_cob_ids_refused_on_every_writable_cob_id);
    tcase_add_test(t, pdos_and_sync_alone);
    suite_add_tcase(s, t);
    return s;
}

UNIT_MAIN(co_pdo_suite)
