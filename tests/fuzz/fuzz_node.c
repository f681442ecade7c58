/*
 * fuzz_node.c -- one JACO2 node (co_402: the firmware core behind its CANopen
 * stack, on the reference plant) fed frames through its one RX entry point,
 * co_402_rx(), with ticks and time jumps between them.
 *
 * The input's first byte picks the node (a big joint, a small joint or a
 * finger) and the state the run starts from: pre-operational, operational,
 * stopped, operation enabled in CSP or in PP. Each start is made once and
 * kept; every input starts from a copy of it (memcpy into the same object,
 * so the node's pointers into itself stay valid): a node reset per input,
 * not a rebuild. The rest of the input is a sequence of operations: any
 * frame (identifier, flags, length up to 255 as a driver might hand it),
 * a frame of one of the node's services (NMT, SYNC, RPDO 1-4, SDO, heartbeat
 * of the host, LSS), an SDO download or upload of one of the objects that matter
 * (communication, mapping, CiA 402, limits, the project's own), a segmented
 * download, control ticks, a jump in time (timeouts), a sensor failing.
 *
 * Beside the sanitizers, after every operation it checks what must hold
 * whatever the bus says (abort() otherwise, so a fuzzer reports it):
 *   - every frame the node sends is classic (identifier <= 0x7FF, <= 8 bytes);
 *   - the limits the core enforces stay within the factory's: position range,
 *     speed cap, current cap (a write over the bus can narrow, never widen);
 *   - the current the core commands never exceeds its type's cap.
 * and at the end of every input:
 *   - what the OD says is what the drive does: 0x607D reads the limits the
 *     core enforces;
 *   - the node still answers its SDO server: NMT to pre-operational, an SDO
 *     abort (ending any transfer left open), then an upload of 0x1000 is
 *     answered on 0x580 + node with the device type (whatever the input
 *     wrote to the COB-IDs of SYNC, EMCY or the PDOs; the node's ID as it is
 *     then, LSS may have changed it).
 */
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "co_402.h"
#include "fuzz_input.h"
#include "ref_plant.h"

typedef struct plant {
    sp_ref_plant_t ref;
    int32_t out_mA;
    bool on;
    uint8_t failing; /* bit 0 encoder, 1 current, 2 temperature, 3 accel, 4 torque */
} plant_t;

static plant_t plant;
static fw_can_frame_t last_sdo_answer; /* the last frame on 0x580 + node */
static uint32_t sdo_answer_cob;

static fw_err_t f_send(void *ctx, const fw_can_frame_t *f)
{
    (void)ctx;
    if (f->id > 0x7FFu || f->len > 8u) {
        fz_fail("the node sent a frame that is not classic");
    }
    if (f->id == sdo_answer_cob) {
        last_sdo_answer = *f;
    }
    return FW_OK;
}
static fw_err_t f_enc(void *ctx, int32_t *p)
{
    plant_t *pl = ctx;
    *p = (int32_t)pl->ref.pos_mdeg;
    return (pl->failing & 1u) ? FW_ERR_SENSOR : FW_OK;
}
static fw_err_t f_cur(void *ctx, int32_t *i)
{
    plant_t *pl = ctx;
    *i = pl->on ? pl->out_mA : 0;
    return (pl->failing & 2u) ? FW_ERR_SENSOR : FW_OK;
}
static fw_err_t f_temp(void *ctx, int16_t *t)
{
    plant_t *pl = ctx;
    *t = 250;
    return (pl->failing & 4u) ? FW_ERR_SENSOR : FW_OK;
}
static fw_err_t f_accel(void *ctx, int16_t raw[3])
{
    plant_t *pl = ctx;
    raw[0] = 0;
    raw[1] = 0;
    raw[2] = 1000;
    return (pl->failing & 8u) ? FW_ERR_SENSOR : FW_OK;
}
static fw_err_t f_torque(void *ctx, int32_t *t)
{
    plant_t *pl = ctx;
    *t = (int32_t)sp_ref_plant_torque_mNm(&pl->ref, pl->on ? pl->out_mA : 0);
    return (pl->failing & 16u) ? FW_ERR_SENSOR : FW_OK;
}
static void f_out(void *ctx, int32_t mA) { ((plant_t *)ctx)->out_mA = mA; }
static void f_en(void *ctx, bool on) { ((plant_t *)ctx)->on = on; }

#define N_NODES 3u
#define N_STARTS 5u
static const uint8_t node_ids[N_NODES] = {2u, 5u, 8u};
enum { START_PREOP, START_OPERATIONAL, START_STOPPED, START_CSP, START_PP };

static co_402_t node;                 /* the node under test */
static uint32_t now_us;
static co_402_t saved[N_NODES][N_STARTS];
static plant_t saved_plant[N_NODES][N_STARTS];
static uint32_t saved_now[N_NODES][N_STARTS];
static bool have[N_NODES][N_STARTS];
static fw_actuator_cfg_t factory[N_NODES];

static void rx(uint32_t id, uint8_t len, const uint8_t *data)
{
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    if (len != 0u) {
        memcpy(f.data, data, len > 8u ? 8u : len);
    }
    co_402_rx(&node, &f, now_us);
}

static void tick(void)
{
    sp_ref_plant_step(&plant.ref, plant.on ? plant.out_mA : 0, 1.0 / (double)FW_CFG_TICK_HZ);
    now_us += 1000000u / FW_CFG_TICK_HZ;
    co_402_process(&node, now_us);
}

static void sdo_download(uint8_t id, uint16_t index, uint8_t sub, uint32_t v, uint8_t size)
{
    /* expedited, size indicated: 1, 2, 3 or 4 bytes */
    uint8_t d[8] = {(uint8_t)(0x23u | (uint8_t)((4u - size) << 2)), (uint8_t)index,
                    (uint8_t)(index >> 8), sub, (uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16),
                    (uint8_t)(v >> 24)};
    rx(0x600u + id, 8u, d);
    tick();
}

/* The node from init to the start state (done once per node and start). */
static void make_start(unsigned k, unsigned s)
{
    const uint8_t id = node_ids[k];
    fw_actuator_type_t type = FW_TYPE_BIG;
    (void)fw_config_node_type(id, &type);
    memset(&plant, 0, sizeof plant);
    sp_ref_plant_init(&plant.ref, type, type == FW_TYPE_FINGER ? 1000000.0 : 180000.0);
    fw_hal_t hal = {.ctx = &plant, .can_send = f_send, .encoder_read = f_enc,
                    .current_read = f_cur, .temperature_read = f_temp, .accel_read = f_accel,
                    .torque_read = f_torque, .output_set = f_out, .output_enable = f_en};
    now_us = 1000u;
    if (co_402_init(&node, id, &hal, now_us) != CO_OK) {
        fz_fail("co_402_init refused a node of the arm");
    }
    const uint8_t start[2] = {CO_NMT_CS_START, id};
    const uint8_t stop[2] = {CO_NMT_CS_STOP, id};
    if (s != START_PREOP) {
        rx(0x000u, 2u, start);
        tick();
    }
    if (s == START_STOPPED) {
        rx(0x000u, 2u, stop);
        tick();
    }
    if (s == START_CSP || s == START_PP) {
        sdo_download(id, 0x6060u, 0u, s == START_CSP ? CO_402_MODE_CSP : CO_402_MODE_PP, 1u);
        sdo_download(id, 0x6040u, 0u, 0x06u, 2u);
        sdo_download(id, 0x6040u, 0u, 0x07u, 2u);
        sdo_download(id, 0x6040u, 0u, 0x0Fu, 2u);
    }
    for (int i = 0; i < 5; i++) {
        tick();
    }
    saved[k][s] = node;
    saved_plant[k][s] = plant;
    saved_now[k][s] = now_us;
    have[k][s] = true;
}

/* Objects an SDO operation picks from: communication, mapping, CiA 402,
 * limits and the project's own. */
static const uint16_t objects[] = {
    0x1000, 0x1001, 0x1003, 0x1005, 0x1008, 0x1014, 0x1016, 0x1017, 0x1018, 0x1029,
    0x1400, 0x1401, 0x1402, 0x1403, 0x1600, 0x1601, 0x1602, 0x1603,
    0x1800, 0x1801, 0x1802, 0x1803, 0x1A00, 0x1A01, 0x1A02, 0x1A03,
    0x603F, 0x6040, 0x6041, 0x605A, 0x605E, 0x6007, 0x6060, 0x6061, 0x6062, 0x6064,
    0x606C, 0x6073, 0x6075, 0x6076, 0x6077, 0x6078, 0x607A, 0x607D, 0x6080, 0x6081,
    0x2011, 0x2030, 0x2040, 0x2000, 0x2001, 0x2010, 0x2020, 0x2050, 0x1010, 0x1011};
#define N_OBJECTS (sizeof objects / sizeof objects[0])

static void op_service_frame(fz_in_t *in, uint8_t id)
{
    static const uint32_t base[] = {0x000u, 0x080u, 0x200u, 0x300u, 0x400u, 0x500u,
                                    0x600u, 0x700u, 0x580u, 0x180u, 0x7E5u};
    unsigned b = fz_pick(in, (unsigned)(sizeof base / sizeof base[0]));
    uint32_t cob = base[b];
    if (b >= 2u && b != 7u && b != 10u) { /* 0x7E5: LSS, one identifier for all */
        cob += id;
    } else if (b == 7u) {
        cob += fz_pick(in, 2u) ? id : 0x7Fu; /* a heartbeat: the host's, or our own */
    }
    uint8_t len = (uint8_t)fz_pick(in, 9u);
    uint8_t d[8];
    fz_bytes(in, d, sizeof d);
    rx(cob, len, d);
}

static void op_sdo(fz_in_t *in, uint8_t id, bool upload)
{
    uint16_t index = objects[fz_pick(in, (unsigned)N_OBJECTS)];
    uint8_t sub = (uint8_t)fz_pick(in, 9u);
    if (upload) {
        uint8_t d[8] = {0x40u, (uint8_t)index, (uint8_t)(index >> 8), sub, 0, 0, 0, 0};
        rx(0x600u + id, 8u, d);
        return;
    }
    uint32_t v = fz_u32(in);
    uint8_t size = (uint8_t)(1u + fz_pick(in, 4u));
    uint8_t d[8] = {(uint8_t)(0x23u | (uint8_t)((4u - size) << 2)), (uint8_t)index,
                    (uint8_t)(index >> 8), sub, (uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16),
                    (uint8_t)(v >> 24)};
    rx(0x600u + id, 8u, d);
}

static void op_segmented(fz_in_t *in, uint8_t id)
{
    uint16_t index = objects[fz_pick(in, (unsigned)N_OBJECTS)];
    uint8_t sub = (uint8_t)fz_pick(in, 9u);
    uint32_t size = fz_u8(in);
    uint8_t d[8] = {0x21u, (uint8_t)index, (uint8_t)(index >> 8), sub, (uint8_t)size, 0, 0, 0};
    rx(0x600u + id, 8u, d);
    unsigned segs = fz_pick(in, 12u);
    for (unsigned k = 0; k < segs; k++) {
        uint8_t s[8];
        fz_bytes(in, s, sizeof s);
        s[0] = (uint8_t)((s[0] & 0x1Fu) | ((k & 1u) << 4)); /* download segment, toggling */
        rx(0x600u + id, 8u, s);
    }
}

static void op_any_frame(fz_in_t *in)
{
    uint32_t fid = fz_u32(in);
    uint8_t flags = fz_u8(in);
    uint8_t len = fz_u8(in);
    uint8_t d[8];
    fz_bytes(in, d, sizeof d);
    fw_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = fid;
    f.flags = flags;
    f.len = len;
    memcpy(f.data, d, sizeof d);
    co_402_rx(&node, &f, now_us);
}

static void check(unsigned k)
{
    const fw_actuator_cfg_t *c = &factory[k];
    /* a node LSS gave another ID of its kind may enforce that ID's factory
     * range (after a reset) or its own (before): the envelope of the two */
    int32_t fmin = c->pos_min_mdeg, fmax = c->pos_max_mdeg;
    fw_actuator_cfg_t now_cfg;
    if (node.node.od.node_id != node_ids[k] &&
        fw_actuator_config_default(&now_cfg, node.node.od.node_id) == FW_OK) {
        fmin = now_cfg.pos_min_mdeg < fmin ? now_cfg.pos_min_mdeg : fmin;
        fmax = now_cfg.pos_max_mdeg > fmax ? now_cfg.pos_max_mdeg : fmax;
    }
    int32_t lo = 0, hi = 0;
    fw_actuator_pos_limits(&node.act, &lo, &hi);
    if (lo < fmin || hi > fmax || lo > hi) {
        fz_fail("a position limit wider than the factory's");
    }
    if (fw_actuator_speed_cap_mdeg_s(&node.act) > c->speed_cap_mdeg_s) {
        fz_fail("a speed cap above the factory's");
    }
    int32_t cap = fw_actuator_current_cap_mA(&node.act);
    int32_t cmd = fw_actuator_current_cmd_mA(&node.act);
    if (cap > c->current_cap_mA || cmd > c->current_cap_mA || cmd < -c->current_cap_mA) {
        fz_fail("more current than the type's cap");
    }
}

static void check_end(void)
{
    /* the node's ID now: LSS may have given it another of its kind */
    const uint8_t id = node.node.od.node_id;
    sdo_answer_cob = 0x580u + id;
    int32_t lo = 0, hi = 0;
    fw_actuator_pos_limits(&node.act, &lo, &hi);
    if ((int32_t)co_od_get_at(&node.node.od, 0x607Du, 1u) != lo ||
        (int32_t)co_od_get_at(&node.node.od, 0x607Du, 2u) != hi) {
        fz_fail("the OD and the drive disagree on the position limits");
    }
    const uint8_t preop[2] = {CO_NMT_CS_PREOP, id};
    rx(0x000u, 2u, preop);
    tick();
    /* as a client that lost track does: abort whatever transfer is open */
    const uint8_t ab[8] = {0x80u, 0u, 0u, 0u, 0x00u, 0x00u, 0x00u, 0x08u};
    rx(0x600u + id, 8u, ab);
    tick();
    memset(&last_sdo_answer, 0, sizeof last_sdo_answer);
    const uint8_t up[8] = {0x40u, 0x00u, 0x10u, 0u, 0u, 0u, 0u, 0u};
    rx(0x600u + id, 8u, up);
    tick();
    const fw_can_frame_t *a = &last_sdo_answer;
    if (a->id != 0x580u + id || a->len != 8u || a->data[0] != 0x43u || a->data[1] != 0x00u ||
        a->data[2] != 0x10u || co_od_get_at(&node.node.od, 0x1000u, 0u) !=
            ((uint32_t)a->data[4] | (uint32_t)a->data[5] << 8 | (uint32_t)a->data[6] << 16 |
             (uint32_t)a->data[7] << 24)) {
        fz_fail("the SDO server no longer answers");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_in_t in = {data, size};
    uint8_t head = fz_u8(&in);
    unsigned k = (unsigned)(head % N_NODES);
    unsigned s = (unsigned)((head / N_NODES) % N_STARTS);
    if (!have[k][s]) {
        (void)fw_actuator_config_default(&factory[k], node_ids[k]);
        make_start(k, s);
    }
    node = saved[k][s];
    plant = saved_plant[k][s];
    now_us = saved_now[k][s];
    const uint8_t id = node_ids[k];
    sdo_answer_cob = 0x580u + id;
    unsigned ops = 0;
    while (fz_more(&in) && ops++ < 4096u) {
        switch (fz_pick(&in, 8u)) {
        case 0: op_any_frame(&in); break;
        case 1: op_service_frame(&in, id); break;
        case 2: op_sdo(&in, id, false); break;
        case 3: op_sdo(&in, id, true); break;
        case 4: op_segmented(&in, id); break;
        case 5: {
            unsigned n = 1u + fz_pick(&in, 16u);
            for (unsigned t = 0; t < n; t++) {
                tick();
            }
            break;
        }
        case 6: now_us += (uint32_t)fz_u16(&in) * 1000u; tick(); break;
        default: plant.failing = (uint8_t)(fz_u8(&in) & 0x1Fu); tick(); break;
        }
        check(k);
    }
    check_end();
    return 0;
}
