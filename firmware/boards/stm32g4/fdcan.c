/*
 * fdcan.c -- the STM32G4 FDCAN driver (fdcan.h). Register facts:
 * fdcan_regs.h.
 */
#include "fdcan.h"

#include <stddef.h>

#include "co_od_gen.h"
#include "fdcan_regs.h"

/* ---- register access: the target's bus, or the host's model ------------- */
#ifdef FDCAN_REG_MODEL
uint32_t fdcan_model_rd(uintptr_t addr);
void fdcan_model_wr(uintptr_t addr, uint32_t v);
static uint32_t fdcan_rd(uintptr_t a) { return fdcan_model_rd(a); }
static void fdcan_wr(uintptr_t a, uint32_t v) { fdcan_model_wr(a, v); }
#else
static uint32_t fdcan_rd(uintptr_t a)
{
    return *(volatile const uint32_t *)a; /* NOLINT(performance-no-int-to-ptr) */
}
static void fdcan_wr(uintptr_t a, uint32_t v)
{
    *(volatile uint32_t *)a = v; /* NOLINT(performance-no-int-to-ptr) */
}
#endif

static uint32_t rd(const fdcan_t *c, uint32_t off) { return fdcan_rd(c->base + off); }
static void wr(const fdcan_t *c, uint32_t off, uint32_t v) { fdcan_wr(c->base + off, v); }

/* Polls of CCCR.INIT before the controller counts as not answering (the
 * hand-over between the clock domains takes a few kernel clocks). */
#define FDCAN_INIT_POLLS 100000u

/* ---- lengths ------------------------------------------------------------ */
static const uint8_t fd_len[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

uint8_t fdcan_dlc_to_len(uint8_t dlc) { return fd_len[dlc & 0xFu]; }

uint8_t fdcan_len_to_dlc(uint8_t len)
{
    uint8_t dlc = 0;
    while (dlc < 15u && fd_len[dlc] < len) {
        dlc++;
    }
    return dlc;
}

/* ---- bit timing ---------------------------------------------------------- */
int fdcan_timing(uint32_t kernel_hz, uint32_t bps, uint16_t sample_permille, bool data,
                 fdcan_timing_t *t)
{
    /* field ranges of NBTP / DBTP (fdcan_regs.h), in quanta */
    const uint32_t brp_max = data ? 32u : 512u, seg1_max = data ? 32u : 256u,
                   seg2_max = data ? 16u : 128u, sjw_max = data ? 16u : 128u;
    if (bps == 0u || sample_permille == 0u || sample_permille >= 1000u) {
        return -1;
    }
    for (uint32_t brp = 1; brp <= brp_max; brp++) {
        const uint64_t per_bit = (uint64_t)brp * bps;
        if (kernel_hz % per_bit != 0u) {
            continue;
        }
        const uint32_t n = (uint32_t)(kernel_hz / per_bit);
        const uint32_t sample = (n * sample_permille + 500u) / 1000u; /* quanta to the sample point */
        if (n < 8u || sample < 2u || sample >= n) {
            continue;
        }
        const uint32_t seg1 = sample - 1u, seg2 = n - sample;
        if (seg1 > seg1_max || seg2 > seg2_max) {
            continue;
        }
        t->brp = (uint16_t)brp;
        t->seg1 = (uint16_t)seg1;
        t->seg2 = (uint16_t)seg2;
        t->sjw = (uint16_t)(seg2 < sjw_max ? seg2 : sjw_max);
        return 0;
    }
    return -1;
}

/* ---- filters ------------------------------------------------------------- */
void fdcan_canopen_filters(uint8_t node_id, fdcan_filter_t *out, uint8_t *n)
{
    const uint16_t id = node_id;
    const fdcan_filter_t f[] = {
        {FDCAN_SFT_DUAL, 0x000u, 0x080u},                  /* NMT, SYNC */
        {FDCAN_SFT_DUAL, 0x100u, (uint16_t)(0x600u + id)}, /* TIME, SDO request */
        {FDCAN_SFT_DUAL, (uint16_t)(0x200u + id), (uint16_t)(0x300u + id)}, /* RPDO 1, 2 */
        {FDCAN_SFT_DUAL, (uint16_t)(0x400u + id), (uint16_t)(0x500u + id)}, /* RPDO 3, 4 */
        {FDCAN_SFT_RANGE, 0x701u, 0x77Fu},                 /* heartbeats */
        {FDCAN_SFT_DUAL, 0x7E5u, 0x7E5u},                  /* LSS master */
        {FDCAN_SFT_DUAL, CO_PDO_SHARED_COB, CO_PDO_SHARED_COB}, /* the master's shared RPDO */
    };
    for (size_t i = 0; i < sizeof f / sizeof f[0]; i++) {
        out[i] = f[i];
    }
    *n = (uint8_t)(sizeof f / sizeof f[0]);
}

/* ---- init ---------------------------------------------------------------- */
static bool wait_init(const fdcan_t *c, bool set)
{
    for (uint32_t i = 0; i < FDCAN_INIT_POLLS; i++) {
        if (((rd(c, FDCAN_CCCR) & FDCAN_CCCR_INIT) != 0u) == set) {
            return true;
        }
    }
    return false;
}

static void write_timing(fdcan_t *c)
{
    const fdcan_timing_t *n = &c->nominal;
    wr(c, FDCAN_NBTP, FDCAN_NBTP_VAL(n->sjw, n->brp, n->seg1, n->seg2));
    if (c->fd) {
        const fdcan_timing_t *d = &c->data;
        /* The secondary sample point at the data phase's sample point,
         * measured from the transmitter's own delay (TDC). */
        const uint32_t tdco = (uint32_t)d->brp * (1u + d->seg1);
        wr(c, FDCAN_DBTP, FDCAN_DBTP_VAL(d->sjw, d->brp, d->seg1, d->seg2) | FDCAN_DBTP_TDC);
        wr(c, FDCAN_TDCR, FDCAN_TDCR_VAL(tdco > 127u ? 127u : tdco, 0u));
    }
}

static void write_filters(const fdcan_t *c, const fdcan_cfg_t *cfg)
{
    for (uint32_t i = 0; i < cfg->n_filters; i++) {
        const fdcan_filter_t *f = &cfg->filters[i];
        fdcan_wr(c->ram + FDCAN_RAM_FLS + (uintptr_t)(4u * i),
                 FDCAN_SFE(f->type, FDCAN_SFEC_FIFO0, f->id1, f->id2));
    }
    /* Without filters every standard frame goes to FIFO 0; with them what no
     * filter takes is rejected. Extended and remote frames: rejected (the
     * node uses neither). */
    const uint32_t anfs = cfg->n_filters > 0u ? FDCAN_RXGFC_ANF_REJECT : 0u;
    wr(c, FDCAN_RXGFC,
       FDCAN_RXGFC_LSS(cfg->n_filters) | FDCAN_RXGFC_ANFS(anfs) |
           FDCAN_RXGFC_ANFE(FDCAN_RXGFC_ANF_REJECT) | FDCAN_RXGFC_RRFS | FDCAN_RXGFC_RRFE);
}

fw_err_t fdcan_init(fdcan_t *c, const fdcan_cfg_t *cfg)
{
    if (c == NULL || cfg == NULL || cfg->rx == NULL || cfg->n_filters > FDCAN_MAX_FILTERS) {
        return FW_ERR_INVALID;
    }
    *c = (fdcan_t){.base = cfg->base, .ram = cfg->ram, .fd = cfg->data_bps != 0u,
                   .rx = cfg->rx, .rx_ctx = cfg->rx_ctx};
    if (fdcan_timing(cfg->kernel_hz, cfg->nominal_bps, 800u, false, &c->nominal) != 0 ||
        (c->fd && fdcan_timing(cfg->kernel_hz, cfg->data_bps, 750u, true, &c->data) != 0)) {
        return FW_ERR_INVALID;
    }
    wr(c, FDCAN_CCCR, rd(c, FDCAN_CCCR) | FDCAN_CCCR_INIT);
    if (!wait_init(c, true)) {
        return FW_ERR_HAL;
    }
    wr(c, FDCAN_CCCR, FDCAN_CCCR_INIT | FDCAN_CCCR_CCE);
    for (uint32_t off = 0; off < FDCAN_RAM_SIZE; off += 4u) {
        fdcan_wr(c->ram + off, 0u);
    }
    write_timing(c);
    /* automatic retransmission on (DAR 0), FD operation and bit-rate
     * switching when configured, no test or monitoring mode */
    wr(c, FDCAN_CCCR,
       FDCAN_CCCR_INIT | FDCAN_CCCR_CCE | (c->fd ? FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE : 0u));
    wr(c, FDCAN_TXBC, 0u); /* TX FIFO: frames leave in the order queued */
    write_filters(c, cfg);
    wr(c, FDCAN_IE, FDCAN_IR_RF0N | FDCAN_IR_RF0L | FDCAN_IR_EP | FDCAN_IR_EW | FDCAN_IR_BO);
    wr(c, FDCAN_ILS, FDCAN_ILS_BERR | FDCAN_ILS_PERR); /* RX FIFO 0 on line 0, errors on 1 */
    wr(c, FDCAN_ILE, FDCAN_ILE_EINT0 | FDCAN_ILE_EINT1);
    wr(c, FDCAN_IR, 0xFFFFFFFFu);
    wr(c, FDCAN_CCCR, rd(c, FDCAN_CCCR) & ~(FDCAN_CCCR_INIT | FDCAN_CCCR_CCE));
    return wait_init(c, false) ? FW_OK : FW_ERR_HAL;
}

/* ---- transmit ------------------------------------------------------------ */
fw_err_t fdcan_send(fdcan_t *c, const fw_can_frame_t *f)
{
    const bool fd = (f->flags & FW_CAN_FLAG_FD) != 0u;
    const uint8_t dlc = fdcan_len_to_dlc(f->len);
    if ((rd(c, FDCAN_CCCR) & FDCAN_CCCR_INIT) != 0u || (fd && !c->fd) ||
        f->len > (fd ? FW_CAN_FD_MAX_LEN : FW_CAN_CLASSIC_MAX_LEN) || fdcan_dlc_to_len(dlc) != f->len) {
        c->tx_lost++;
        return FW_ERR_HAL;
    }
    const uint32_t q = rd(c, FDCAN_TXFQS);
    if ((q & FDCAN_TXFQS_TFQF) != 0u) {
        return FW_ERR_BUSY;
    }
    const uint32_t pi = FDCAN_TXFQS_PI(q);
    const uintptr_t e = c->ram + FDCAN_RAM_TXB + (uintptr_t)(FDCAN_ELEM_BYTES * pi);
    uint32_t w0 = (f->flags & FW_CAN_FLAG_EXT) != 0u ? FDCAN_E0_XTD | (f->id & FDCAN_E0_EXTID_MASK)
                                                     : (f->id & 0x7FFu) << FDCAN_E0_STDID_SHIFT;
    if (!fd && (f->flags & FW_CAN_FLAG_RTR) != 0u) {
        w0 |= FDCAN_E0_RTR;
    }
    uint32_t w1 = (uint32_t)dlc << FDCAN_E1_DLC_SHIFT;
    if (fd) {
        w1 |= FDCAN_E1_FDF | ((f->flags & FW_CAN_FLAG_BRS) != 0u ? FDCAN_E1_BRS : 0u);
    }
    fdcan_wr(e, w0);
    fdcan_wr(e + 4u, w1);
    for (uint32_t i = 0; i < f->len; i += 4u) {
        uint32_t w = 0;
        for (uint32_t b = 0; b < 4u && i + b < f->len; b++) {
            w |= (uint32_t)f->data[i + b] << (8u * b);
        }
        fdcan_wr(e + 8u + i, w);
    }
    wr(c, FDCAN_TXBAR, 1u << pi);
    c->tx_frames++;
    return FW_OK;
}

/* ---- error state --------------------------------------------------------- */
static uint32_t popcount3(uint32_t v) { return (v & 1u) + ((v >> 1) & 1u) + ((v >> 2) & 1u); }

void fdcan_service(fdcan_t *c)
{
    const uint32_t cccr = rd(c, FDCAN_CCCR);
    if ((rd(c, FDCAN_PSR) & FDCAN_PSR_BO) == 0u || (cccr & FDCAN_CCCR_INIT) == 0u) {
        return; /* on the bus, or already counting the recessive bits */
    }
    /* What waited in the TX FIFO is older than the bus-off: drop it, the
     * node sends fresh state after the recovery. */
    const uint32_t pending = rd(c, FDCAN_TXBRP) & 0x7u;
    if (pending != 0u) {
        wr(c, FDCAN_TXBCR, pending);
        c->tx_cancelled += popcount3(pending);
    }
    wr(c, FDCAN_CCCR, cccr & ~(FDCAN_CCCR_INIT | FDCAN_CCCR_CCE));
    c->recoveries++;
}

fw_err_t fdcan_status(const fdcan_t *c, fw_can_status_t *st)
{
    const uint32_t psr = rd(c, FDCAN_PSR), ecr = rd(c, FDCAN_ECR);
    st->state = (psr & FDCAN_PSR_BO) != 0u   ? FW_CAN_BUS_OFF
                : (psr & FDCAN_PSR_EP) != 0u ? FW_CAN_ERROR_PASSIVE
                                             : FW_CAN_ERROR_ACTIVE;
    st->tec = (uint16_t)FDCAN_ECR_TEC(ecr);
    /* REC is 7 bits; RP says it reached the passive level */
    st->rec = (uint16_t)((ecr & FDCAN_ECR_RP) != 0u ? FW_CAN_PASSIVE_AT : FDCAN_ECR_REC(ecr));
    st->bus_off_count = atomic_load(&c->bus_offs);
    return FW_OK;
}

/* ---- interrupts ---------------------------------------------------------- */
static void read_element(uintptr_t e, fw_can_frame_t *f)
{
    const uint32_t w0 = fdcan_rd(e), w1 = fdcan_rd(e + 4u);
    f->flags = 0;
    if ((w0 & FDCAN_E0_XTD) != 0u) {
        f->flags |= FW_CAN_FLAG_EXT;
        f->id = w0 & FDCAN_E0_EXTID_MASK;
    } else {
        f->id = (w0 >> FDCAN_E0_STDID_SHIFT) & 0x7FFu;
    }
    uint8_t len = fdcan_dlc_to_len((uint8_t)FDCAN_E1_DLC(w1));
    if ((w1 & FDCAN_E1_FDF) != 0u) {
        f->flags |= FW_CAN_FLAG_FD;
        f->flags |= (w1 & FDCAN_E1_BRS) != 0u ? FW_CAN_FLAG_BRS : 0u;
        f->flags |= (w0 & FDCAN_E0_ESI) != 0u ? FW_CAN_FLAG_ESI : 0u;
    } else {
        len = len > 8u ? 8u : len; /* classic DLC 9..15 means 8 bytes */
        f->flags |= (w0 & FDCAN_E0_RTR) != 0u ? FW_CAN_FLAG_RTR : 0u;
    }
    f->len = len;
    for (uint32_t i = 0; i < len; i += 4u) {
        const uint32_t w = fdcan_rd(e + 8u + i);
        for (uint32_t b = 0; b < 4u && i + b < len; b++) {
            f->data[i + b] = (uint8_t)(w >> (8u * b));
        }
    }
}

void fdcan_isr_rx(fdcan_t *c)
{
    /* Clear the flags first: a frame arriving while the FIFO drains sets
     * RF0N again and the interrupt comes back. */
    const uint32_t ir = rd(c, FDCAN_IR) & (FDCAN_IR_RF0N | FDCAN_IR_RF0F | FDCAN_IR_RF0L);
    wr(c, FDCAN_IR, ir);
    if ((ir & FDCAN_IR_RF0L) != 0u) {
        atomic_fetch_add(&c->rx_hw_lost, 1u);
    }
    for (uint32_t n = 0; n < FDCAN_FIFO_N + 1u; n++) {
        const uint32_t s = rd(c, FDCAN_RXF0S);
        if (FDCAN_RXF0S_FL(s) == 0u) {
            break;
        }
        const uint32_t gi = FDCAN_RXF0S_GI(s);
        fw_can_frame_t f;
        read_element(c->ram + FDCAN_RAM_RF0 + (uintptr_t)(FDCAN_ELEM_BYTES * gi), &f);
        wr(c, FDCAN_RXF0A, gi);
        if (c->rx(c->rx_ctx, &f)) {
            c->rx_frames++;
        } else {
            c->rx_refused++;
        }
    }
}

void fdcan_isr_status(fdcan_t *c)
{
    const uint32_t ir = rd(c, FDCAN_IR) & (FDCAN_IR_EP | FDCAN_IR_EW | FDCAN_IR_BO | FDCAN_IR_ELO);
    wr(c, FDCAN_IR, ir);
    atomic_fetch_add(&c->status_irqs, 1u);
    if ((ir & FDCAN_IR_BO) != 0u && (rd(c, FDCAN_PSR) & FDCAN_PSR_BO) != 0u) {
        atomic_fetch_add(&c->bus_offs, 1u);
    }
}
