/*
 * fdcan_model.c -- the model of fdcan_model.h. Register facts:
 * firmware/boards/stm32g4/fdcan_regs.h (the same header the driver uses:
 * what the model checks is the driver's behaviour, not the numbers).
 */
#include "fdcan_model.h"

#include <string.h>

#include "fdcan_regs.h"

#define RECOVERY_BITS (129u * 11u)

typedef struct fm {
    uint32_t regs[FDCAN_REG_SPAN / 4u];
    uint32_t ram[FDCAN_RAM_SIZE / 4u];
    uint32_t tx_pending; /* TXBRP */
    unsigned tx_get, tx_count;
    unsigned rx_get, rx_fill;
    unsigned tec, rec;
    bool recovering;
    unsigned recessive;
    unsigned violations;
    fw_can_frame_t log[FM_LOG_MAX];
    unsigned n_log;
} fm_t;

static fm_t m;

static uint32_t *reg(uint32_t off) { return &m.regs[off / 4u]; }

void fm_reset(void)
{
    memset(&m, 0, sizeof m);
    *reg(FDCAN_CCCR) = FDCAN_CCCR_INIT;   /* reset value: in INIT */
    *reg(FDCAN_NBTP) = 0x06000A03u;
    *reg(FDCAN_DBTP) = 0x00000A33u;
    *reg(FDCAN_PSR) = 0x00000707u;
}

uintptr_t fm_base(void) { return (uintptr_t)m.regs; }
uintptr_t fm_ram(void) { return (uintptr_t)m.ram; }
unsigned fm_violations(void) { return m.violations; }
unsigned fm_sent(void) { return m.n_log; }
const fw_can_frame_t *fm_sent_frame(unsigned i) { return i < m.n_log ? &m.log[i] : NULL; }

static bool in_init(void) { return (*reg(FDCAN_CCCR) & FDCAN_CCCR_INIT) != 0u; }
static bool cfg_open(void)
{
    const uint32_t c = *reg(FDCAN_CCCR);
    return (c & FDCAN_CCCR_INIT) != 0u && (c & FDCAN_CCCR_CCE) != 0u;
}

uint32_t fm_reg(uint32_t off)
{
    switch (off) {
    case FDCAN_RXF0S: {
        const unsigned pi = (m.rx_get + m.rx_fill) % FDCAN_FIFO_N;
        return m.rx_fill | (m.rx_get << 8) | (pi << 16) |
               (m.rx_fill == FDCAN_FIFO_N ? FDCAN_RXF0S_F0F : 0u);
    }
    case FDCAN_TXFQS: {
        const unsigned pi = (m.tx_get + m.tx_count) % FDCAN_FIFO_N;
        return (FDCAN_FIFO_N - m.tx_count) | (m.tx_get << 8) | (pi << 16) |
               (m.tx_count == FDCAN_FIFO_N ? FDCAN_TXFQS_TFQF : 0u);
    }
    case FDCAN_TXBRP:
        return m.tx_pending;
    default:
        return off < FDCAN_REG_SPAN ? *reg(off) : 0u;
    }
}

static bool in_ram(uintptr_t a) { return a >= fm_ram() && a < fm_ram() + sizeof m.ram; }

uint32_t fdcan_model_rd(uintptr_t a);
void fdcan_model_wr(uintptr_t a, uint32_t v);

uint32_t fdcan_model_rd(uintptr_t a)
{
    if (in_ram(a)) {
        return m.ram[(a - fm_ram()) / 4u];
    }
    return fm_reg((uint32_t)(a - fm_base()));
}

static void write_cccr(uint32_t v)
{
    uint32_t c = *reg(FDCAN_CCCR);
    if ((c & FDCAN_CCCR_INIT) == 0u) {
        c |= v & FDCAN_CCCR_INIT; /* out of INIT only INIT itself can change */
    } else {
        c = v; /* in INIT every bit is writable, CCE too */
        if ((v & FDCAN_CCCR_INIT) == 0u) {
            c &= ~FDCAN_CCCR_CCE;
            if ((*reg(FDCAN_PSR) & FDCAN_PSR_BO) != 0u) {
                m.recovering = true; /* counts recessive bits from now */
                m.recessive = 0;
            }
        }
    }
    *reg(FDCAN_CCCR) = c;
}

static void tx_add(uint32_t v)
{
    for (unsigned b = 0; b < FDCAN_FIFO_N; b++) {
        if ((v & (1u << b)) == 0u) {
            continue;
        }
        const unsigned pi = (m.tx_get + m.tx_count) % FDCAN_FIFO_N;
        if (b != pi || m.tx_count == FDCAN_FIFO_N) {
            m.violations++;
            continue;
        }
        m.tx_pending |= 1u << b;
        m.tx_count++;
        *reg(FDCAN_TXBTO) &= ~(1u << b);
    }
}

static void tx_cancel(uint32_t v)
{
    if (!in_init()) {
        m.violations++; /* the driver only cancels while the controller is off */
        return;
    }
    const uint32_t c = v & m.tx_pending;
    m.tx_pending &= ~c;
    *reg(FDCAN_TXBCF) |= c;
    if (m.tx_pending == 0u) {
        m.tx_get = (m.tx_get + m.tx_count) % FDCAN_FIFO_N;
        m.tx_count = 0;
    }
    *reg(FDCAN_IR) |= FDCAN_IR_TCF;
}

void fdcan_model_wr(uintptr_t a, uint32_t v)
{
    if (in_ram(a)) {
        m.ram[(a - fm_ram()) / 4u] = v;
        return;
    }
    const uint32_t off = (uint32_t)(a - fm_base());
    switch (off) {
    case FDCAN_CCCR: write_cccr(v); break;
    case FDCAN_NBTP:
    case FDCAN_DBTP:
    case FDCAN_TDCR:
    case FDCAN_TEST:
    case FDCAN_TXBC:
    case FDCAN_RXGFC:
        if (!cfg_open()) {
            m.violations++;
            break;
        }
        *reg(off) = v;
        break;
    case FDCAN_IR: *reg(FDCAN_IR) &= ~v; break;
    case FDCAN_TXBAR: tx_add(v); break;
    case FDCAN_TXBCR: tx_cancel(v); break;
    case FDCAN_RXF0A:
        if (m.rx_fill == 0u || v != m.rx_get) {
            m.violations++;
            break;
        }
        m.rx_get = (m.rx_get + 1u) % FDCAN_FIFO_N;
        m.rx_fill--;
        break;
    case FDCAN_ECR:
    case FDCAN_PSR:
    case FDCAN_RXF0S:
    case FDCAN_TXFQS:
    case FDCAN_TXBRP:
    case FDCAN_TXBTO:
    case FDCAN_TXBCF:
        break; /* read-only */
    default:
        if (off < FDCAN_REG_SPAN) {
            *reg(off) = v;
        }
        break;
    }
}

/* ---- the bus side ---------------------------------------------------------- */
static bool on_bus(void) { return !in_init() && (*reg(FDCAN_PSR) & FDCAN_PSR_BO) == 0u; }

static void decode(const uint32_t *e, fw_can_frame_t *f)
{
    memset(f, 0, sizeof *f);
    const bool fd = (e[1] & FDCAN_E1_FDF) != 0u;
    if ((e[0] & FDCAN_E0_XTD) != 0u) {
        f->flags |= FW_CAN_FLAG_EXT;
        f->id = e[0] & FDCAN_E0_EXTID_MASK;
    } else {
        f->id = (e[0] >> FDCAN_E0_STDID_SHIFT) & 0x7FFu;
    }
    f->flags |= fd ? FW_CAN_FLAG_FD : 0u;
    f->flags |= (e[1] & FDCAN_E1_BRS) != 0u ? FW_CAN_FLAG_BRS : 0u;
    f->flags |= (e[0] & FDCAN_E0_RTR) != 0u ? FW_CAN_FLAG_RTR : 0u;
    static const uint8_t len[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    const unsigned dlc = FDCAN_E1_DLC(e[1]);
    f->len = fd ? len[dlc] : (uint8_t)(dlc > 8u ? 8u : dlc);
    memcpy(f->data, &e[2], f->len);  /* little-endian host, as the target */
}

void fm_run(void)
{
    if (!on_bus()) {
        return;
    }
    const bool fd_ok = (*reg(FDCAN_CCCR) & FDCAN_CCCR_FDOE) != 0u;
    while (m.tx_count > 0u) {
        const unsigned b = m.tx_get;
        const uint32_t *e = &m.ram[(FDCAN_RAM_TXB + FDCAN_ELEM_BYTES * b) / 4u];
        if ((e[1] & FDCAN_E1_FDF) != 0u && !fd_ok) {
            m.violations++; /* an FD frame queued on a classic controller */
        } else if (m.n_log < FM_LOG_MAX) {
            decode(e, &m.log[m.n_log++]);
        }
        m.tx_pending &= ~(1u << b);
        *reg(FDCAN_TXBTO) |= 1u << b;
        m.tx_get = (m.tx_get + 1u) % FDCAN_FIFO_N;
        m.tx_count--;
    }
    *reg(FDCAN_IR) |= FDCAN_IR_TFE;
}

/* The filter list and the global rules: true = into FIFO 0. */
static bool accepted(const fw_can_frame_t *f, uint32_t *fidx)
{
    const uint32_t g = *reg(FDCAN_RXGFC);
    if ((f->flags & FW_CAN_FLAG_RTR) != 0u) {
        if ((f->flags & FW_CAN_FLAG_EXT) ? (g & FDCAN_RXGFC_RRFE) : (g & FDCAN_RXGFC_RRFS)) {
            return false;
        }
    }
    if ((f->flags & FW_CAN_FLAG_EXT) != 0u) {
        return ((g >> 2) & 3u) == 0u; /* no extended filters in the model: ANFE */
    }
    const uint32_t n = FDCAN_RXGFC_LSS_OF(g);
    for (uint32_t i = 0; i < n && i < FDCAN_RAM_FLS_N; i++) {
        const uint32_t e = m.ram[(FDCAN_RAM_FLS / 4u) + i];
        const uint32_t a = FDCAN_SFE_ID1(e), b = FDCAN_SFE_ID2(e), id = f->id;
        bool hit = false;
        switch (FDCAN_SFE_SFT(e)) {
        case FDCAN_SFT_RANGE: hit = id >= a && id <= b; break;
        case FDCAN_SFT_DUAL: hit = id == a || id == b; break;
        case FDCAN_SFT_MASK: hit = (id & b) == (a & b); break;
        default: break;
        }
        if (hit && FDCAN_SFE_SFEC(e) != 0u) {
            *fidx = i;
            return FDCAN_SFE_SFEC(e) == FDCAN_SFEC_FIFO0;
        }
    }
    *fidx = 0x7Fu;
    return FDCAN_RXGFC_ANFS_OF(g) == 0u;
}

bool fm_receive(const fw_can_frame_t *f)
{
    if (!on_bus() || ((f->flags & FW_CAN_FLAG_FD) != 0u &&
                      (*reg(FDCAN_CCCR) & FDCAN_CCCR_FDOE) == 0u)) {
        return false; /* a classic controller answers an FD frame with an error frame */
    }
    uint32_t fidx = 0;
    if (!accepted(f, &fidx)) {
        return false;
    }
    if (m.rx_fill == FDCAN_FIFO_N) {
        *reg(FDCAN_IR) |= FDCAN_IR_RF0L;
        return false;
    }
    const unsigned pi = (m.rx_get + m.rx_fill) % FDCAN_FIFO_N;
    uint32_t *e = &m.ram[(FDCAN_RAM_RF0 + FDCAN_ELEM_BYTES * pi) / 4u];
    memset(e, 0, FDCAN_ELEM_BYTES);
    e[0] = (f->flags & FW_CAN_FLAG_EXT) != 0u ? FDCAN_E0_XTD | f->id : f->id << FDCAN_E0_STDID_SHIFT;
    e[0] |= (f->flags & FW_CAN_FLAG_RTR) != 0u ? FDCAN_E0_RTR : 0u;
    e[0] |= (f->flags & FW_CAN_FLAG_ESI) != 0u ? FDCAN_E0_ESI : 0u;
    unsigned dlc = 0;
    static const uint8_t len[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    while (dlc < 15u && len[dlc] < f->len) {
        dlc++;
    }
    e[1] = (dlc << FDCAN_E1_DLC_SHIFT) | (fidx << 24);
    e[1] |= (f->flags & FW_CAN_FLAG_FD) != 0u ? FDCAN_E1_FDF : 0u;
    e[1] |= (f->flags & FW_CAN_FLAG_BRS) != 0u ? FDCAN_E1_BRS : 0u;
    memcpy(&e[2], f->data, f->len);
    m.rx_fill++;
    *reg(FDCAN_IR) |= FDCAN_IR_RF0N | (m.rx_fill == FDCAN_FIFO_N ? FDCAN_IR_RF0F : 0u);
    return true;
}

/* ---- errors ------------------------------------------------------------------ */
static void apply_errors(void)
{
    const uint32_t old = *reg(FDCAN_PSR);
    uint32_t psr = old & ~(FDCAN_PSR_EP | FDCAN_PSR_EW | FDCAN_PSR_BO);
    const bool bo = m.tec > 255u || ((old & FDCAN_PSR_BO) != 0u);
    if (bo) {
        psr |= FDCAN_PSR_BO | FDCAN_PSR_EP | FDCAN_PSR_EW;
    } else {
        psr |= (m.tec >= 128u || m.rec >= 128u) ? FDCAN_PSR_EP : 0u;
        psr |= (m.tec >= 96u || m.rec >= 96u) ? FDCAN_PSR_EW : 0u;
    }
    const uint32_t tec = m.tec > 255u ? 255u : m.tec, rec = m.rec > 127u ? 127u : m.rec;
    *reg(FDCAN_ECR) = tec | (rec << 8) | (m.rec >= 128u ? FDCAN_ECR_RP : 0u);
    *reg(FDCAN_PSR) = psr;
    const uint32_t ch = old ^ psr;
    *reg(FDCAN_IR) |= ((ch & FDCAN_PSR_EP) ? FDCAN_IR_EP : 0u) |
                      ((ch & FDCAN_PSR_EW) ? FDCAN_IR_EW : 0u) |
                      ((ch & FDCAN_PSR_BO) ? FDCAN_IR_BO : 0u);
    if ((ch & psr & FDCAN_PSR_BO) != 0u) {
        *reg(FDCAN_CCCR) = (*reg(FDCAN_CCCR) | FDCAN_CCCR_INIT) & ~FDCAN_CCCR_CCE;
        m.recovering = false;
    }
}

void fm_set_errors(unsigned tec, unsigned rec)
{
    if ((*reg(FDCAN_PSR) & FDCAN_PSR_BO) != 0u) {
        return; /* off the bus: nothing counts until the recovery */
    }
    m.tec = tec;
    m.rec = rec;
    apply_errors();
}

void fm_idle_bits(unsigned n)
{
    if (!m.recovering || in_init()) {
        return;
    }
    m.recessive += n;
    if (m.recessive >= RECOVERY_BITS) {
        m.recovering = false;
        m.tec = 0;
        m.rec = 0;
        *reg(FDCAN_PSR) &= ~(FDCAN_PSR_BO | FDCAN_PSR_EP | FDCAN_PSR_EW);
        *reg(FDCAN_ECR) = 0;
        *reg(FDCAN_IR) |= FDCAN_IR_BO | FDCAN_IR_EP | FDCAN_IR_EW;
    }
}

/* ---- interrupt lines ------------------------------------------------------------ */
static unsigned group_of(unsigned bit)
{
    if (bit <= 2u) return 0u;   /* RXFIFO0 */
    if (bit <= 5u) return 1u;   /* RXFIFO1 */
    if (bit <= 8u) return 2u;   /* SMSG */
    if (bit <= 12u) return 3u;  /* TFERR */
    if (bit <= 15u) return 4u;  /* MISC */
    if (bit <= 17u) return 5u;  /* BERR: ELO EP */
    return 6u;                  /* PERR: EW BO WDI PEA PED ARA */
}

bool fm_line(unsigned line)
{
    const uint32_t act = *reg(FDCAN_IR) & *reg(FDCAN_IE);
    const uint32_t ils = *reg(FDCAN_ILS), ile = *reg(FDCAN_ILE);
    if ((ile & (1u << line)) == 0u) {
        return false;
    }
    for (unsigned b = 0; b < 24u; b++) {
        if ((act & (1u << b)) != 0u && ((ils >> group_of(b)) & 1u) == line) {
            return true;
        }
    }
    return false;
}
