/*
 * co_tick_bench.c -- one JACO2 node (co_402_process: the firmware core behind
 * its CANopen stack) driven as in cyclic synchronous position at 1 kHz: every
 * tick receives SYNC + RPDO2 (target) and sends the synchronous TPDOs. Run
 * under valgrind --tool=callgrind by tests/bench/bench_canopen.sh, which
 * compares the instructions inside co_402_process with those inside
 * fw_actuator_tick (the part of the tick that is the core's own).
 *
 *   co_tick_bench N      N ticks (a node 4, small actuator, on the
 *                        reference plant sim/physics/ref_plant.h)
 *
 * Prints the frames sent and a checksum so the work cannot be optimised away.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "co_402.h"
#include "ref_plant.h"

typedef struct bench {
    sp_ref_plant_t plant;
    int32_t out;
    bool on;
    unsigned long tx;
    uint32_t sum;
    fw_can_frame_t rx[4];
    int nrx;
} bench_t;

static fw_err_t b_send(void *ctx, const fw_can_frame_t *f)
{
    bench_t *b = ctx;
    b->tx++;
    b->sum = b->sum * 31u + f->id + f->data[0];
    return FW_OK;
}
static int b_recv(void *ctx, fw_can_frame_t *f)
{
    bench_t *b = ctx;
    if (b->nrx == 0) {
        return 0;
    }
    *f = b->rx[--b->nrx];
    return 1;
}
static fw_err_t b_enc(void *ctx, int32_t *p) { *p = (int32_t)((bench_t *)ctx)->plant.pos_mdeg; return FW_OK; }
static fw_err_t b_cur(void *ctx, int32_t *i) { *i = ((bench_t *)ctx)->out; return FW_OK; }
static void b_out(void *ctx, int32_t mA) { ((bench_t *)ctx)->out = mA; }
static void b_en(void *ctx, bool on) { ((bench_t *)ctx)->on = on; }

static void frame(bench_t *b, uint32_t id, uint8_t len, const uint8_t *d)
{
    fw_can_frame_t *f = &b->rx[b->nrx++];
    memset(f, 0, sizeof *f);
    f->id = id;
    f->len = len;
    if (len != 0u) {
        memcpy(f->data, d, len);
    }
}

static void sdo_w16(bench_t *b, uint16_t idx, uint16_t v)
{
    uint8_t d[8] = {0x2B, (uint8_t)idx, (uint8_t)(idx >> 8), 0, (uint8_t)v, (uint8_t)(v >> 8), 0, 0};
    frame(b, 0x604, 8, d);
}

int main(int argc, char **argv)
{
    long n = argc > 1 ? strtol(argv[1], NULL, 10) : 10000;
    if (n < 1) {
        fprintf(stderr, "usage: %s N\n", argv[0]);
        return 1;
    }
    static bench_t b;
    static co_402_t d;
    const uint8_t node = 4;
    fw_actuator_type_t type = FW_TYPE_SMALL;
    (void)fw_config_node_type(node, &type);
    sp_ref_plant_init(&b.plant, type, 180000.0);
    fw_hal_t hal = {.ctx = &b, .can_send = b_send, .can_receive = b_recv, .encoder_read = b_enc,
                    .current_read = b_cur, .output_set = b_out, .output_enable = b_en};
    uint32_t now = 0;
    if (co_402_init(&d, node, &hal, now) != CO_OK) {
        return 1;
    }
    uint8_t start[2] = {1, 4};
    frame(&b, 0, 2, start);
    co_402_process(&d, now += 1000);
    for (uint16_t cw = 6; cw <= 15; cw = (uint16_t)(cw == 6 ? 7 : 15)) {
        sdo_w16(&b, 0x6040, cw);
        co_402_process(&d, now += 1000);
        if (cw == 15) {
            break;
        }
    }
    for (long i = 0; i < n; i++) {
        /* Targets alternate between 180 and 190 deg every 1.5 s. */
        int32_t tgt = ((i / 1500) & 1) ? 190000 : 180000;
        uint8_t t[4] = {(uint8_t)tgt, (uint8_t)(tgt >> 8), (uint8_t)(tgt >> 16),
                        (uint8_t)(tgt >> 24)};
        frame(&b, 0x80, 0, NULL);     /* taken second */
        frame(&b, 0x304, 4, t);       /* taken first */
        sp_ref_plant_step(&b.plant, b.on ? b.out : 0, 0.001);
        co_402_process(&d, now += 1000);
    }
    printf("state %s, %lu frames sent, checksum %08x, position %d mdeg\n",
           co_402_state_name(co_402_state(&d)), b.tx, b.sum, fw_actuator_position_mdeg(&d.act));
    return co_402_state(&d) == CO_402_OPERATION_ENABLED ? 0 : 1;
}
