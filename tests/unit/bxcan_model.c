/* bxCAN register model (bxcan_model.h). */
#include "bxcan_model.h"

#include "stm32f4/reg_io.h"

#include <stddef.h>
#include <string.h>

static bxcan_model_t *cur; /* the model the register hooks act on */

#define OFF(field) offsetof(stm32_can_t, field)

static bool in_init(const bxcan_model_t *m)
{
    return (m->regs.MSR & CAN_MSR_INAK) != 0u;
}

static void update_esr(bxcan_model_t *m)
{
    uint32_t e = m->regs.ESR & CAN_ESR_LEC_MASK;
    const unsigned tec = m->tec > 255u ? 255u : m->tec;
    e |= (uint32_t)tec << 16 | (uint32_t)(m->rec > 255u ? 255u : m->rec) << 24;
    if (m->tec >= 96u || m->rec >= 96u) {
        e |= CAN_ESR_EWGF;
    }
    if (m->tec > 127u || m->rec > 127u) {
        e |= CAN_ESR_EPVF;
    }
    if (m->boff) {
        e |= CAN_ESR_BOFF;
    }
    m->regs.ESR = e;
}

static void update_tsr(bxcan_model_t *m)
{
    uint32_t t = m->regs.TSR & 0x00FFFFFFu & ~(CAN_TSR_ABRQ(0) | CAN_TSR_ABRQ(1) | CAN_TSR_ABRQ(2));
    int code = -1;
    for (unsigned i = 0; i < 3u; i++) {
        if (!m->tx_pending[i]) {
            t |= CAN_TSR_TME(i);
            if (code < 0) {
                code = (int)i;
            }
        }
    }
    t |= (uint32_t)(code < 0 ? 0 : code) << CAN_TSR_CODE_SHIFT;
    m->regs.TSR = t;
}

static void update_rx(bxcan_model_t *m)
{
    uint32_t rf = m->regs.RF0R & (CAN_RFR_FULL | CAN_RFR_FOVR);
    rf |= m->fifo_n;
    if (m->fifo_n == 3u) {
        rf |= CAN_RFR_FULL;
    }
    m->regs.RF0R = rf;
    stm32_can_rxmb_t *o = &m->regs.RX[0];
    if (m->fifo_n == 0) {
        return;
    }
    const vp_can_frame_t *f = &m->fifo[0];
    o->RIR = (f->flags & VP_CAN_F_EXT) ? (f->id << CAN_IR_EXID_SHIFT) | CAN_IR_IDE
                                       : f->id << CAN_IR_STID_SHIFT;
    o->RIR |= (f->flags & VP_CAN_F_RTR) ? CAN_IR_RTR : 0u;
    o->RDTR = f->dlc;
    o->RDLR = (uint32_t)f->data[0] | (uint32_t)f->data[1] << 8 | (uint32_t)f->data[2] << 16 |
              (uint32_t)f->data[3] << 24;
    o->RDHR = (uint32_t)f->data[4] | (uint32_t)f->data[5] << 8 | (uint32_t)f->data[6] << 16 |
              (uint32_t)f->data[7] << 24;
}

void bxcan_model_init(bxcan_model_t *m)
{
    memset(m, 0, sizeof *m);
    m->regs.MCR = 0x00010002u;
    m->regs.MSR = 0x00000C02u;
    m->regs.BTR = 0x01230000u;
    m->regs.FMR = 0x2A1C0E01u;
    for (unsigned i = 0; i < CAN_FILTER_BANKS; i++) {
        m->regs.FB[i].FR1 = 0xDEADBEEFu; /* undefined after reset */
        m->regs.FB[i].FR2 = 0xDEADBEEFu;
    }
    m->bus_idle = true;
    update_tsr(m);
    update_esr(m);
    cur = m;
}

static void write_mcr(bxcan_model_t *m, uint32_t v)
{
    if (v & CAN_MCR_RESET) {
        bxcan_model_t keep = *m;
        bxcan_model_init(m);
        m->inak_stuck = keep.inak_stuck;
        m->bus_idle = keep.bus_idle;
        m->bus_n = keep.bus_n;
        memcpy(m->bus, keep.bus, sizeof m->bus);
        m->ignored_writes = keep.ignored_writes;
        m->inrq_entries = keep.inrq_entries;
        return;
    }
    const bool was_init = in_init(m);
    m->regs.MCR = v & 0x000180FFu;
    if (m->inak_stuck) {
        return;
    }
    uint32_t msr = m->regs.MSR & ~(CAN_MSR_INAK | CAN_MSR_SLAK);
    if (v & CAN_MCR_INRQ) {
        msr |= CAN_MSR_INAK;
        if (!was_init) {
            m->inrq_entries++;
        }
    } else if (v & CAN_MCR_SLEEP) {
        msr |= CAN_MSR_SLAK;
    } else if (was_init) {
        if (m->boff && !(v & CAN_MCR_ABOM)) {
            m->recovery_armed = true; /* leaves bus-off after 128 x 11 recessive bits */
            m->recessive = 0;
            msr |= CAN_MSR_INAK;
        } else if (!m->bus_idle) {
            msr |= CAN_MSR_INAK; /* waits for 11 recessive bits */
        }
    }
    m->regs.MSR = msr;
}

static void write_tsr(bxcan_model_t *m, uint32_t v)
{
    for (unsigned i = 0; i < 3u; i++) {
        if (v & CAN_TSR_RQCP(i)) {
            m->regs.TSR &= ~(CAN_TSR_RQCP(i) | CAN_TSR_TXOK(i) | CAN_TSR_ALST(i) | CAN_TSR_TERR(i));
        }
        if ((v & CAN_TSR_ABRQ(i)) && m->tx_pending[i]) {
            m->tx_pending[i] = false;
            m->regs.TSR = (m->regs.TSR & ~CAN_TSR_TXOK(i)) | CAN_TSR_RQCP(i);
        }
    }
    update_tsr(m);
}

static void write_rf0r(bxcan_model_t *m, uint32_t v)
{
    m->regs.RF0R &= ~(v & (CAN_RFR_FULL | CAN_RFR_FOVR)); /* rc_w1 */
    if ((v & CAN_RFR_RFOM) && m->fifo_n > 0) {
        memmove(&m->fifo[0], &m->fifo[1], sizeof m->fifo[0] * (m->fifo_n - 1u));
        m->fifo_n--;
        m->regs.RF0R &= ~CAN_RFR_FULL;
    }
    update_rx(m);
}

static bool write_mailbox(bxcan_model_t *m, size_t off, uint32_t v)
{
    if (off < OFF(TX) || off >= OFF(RX)) {
        return false;
    }
    const unsigned i = (unsigned)((off - OFF(TX)) / sizeof(stm32_can_txmb_t));
    const size_t r = (off - OFF(TX)) % sizeof(stm32_can_txmb_t);
    if (m->tx_pending[i]) {
        m->ignored_writes++; /* a pending mailbox is write-protected */
        return true;
    }
    volatile uint32_t *reg = (volatile uint32_t *)((char *)&m->regs + off);
    *reg = v;
    if (r == 0 && (v & CAN_TIR_TXRQ)) {
        m->tx_pending[i] = true;
        m->tx_seq[i] = m->seq++;
        m->regs.TSR &= ~(CAN_TSR_RQCP(i) | CAN_TSR_TXOK(i));
        update_tsr(m);
    }
    return true;
}

static bool write_filter(bxcan_model_t *m, size_t off, uint32_t v)
{
    volatile uint32_t *reg = (volatile uint32_t *)((char *)&m->regs + off);
    const bool finit = (m->regs.FMR & CAN_FMR_FINIT) != 0u;
    if (off == OFF(FM1R) || off == OFF(FS1R) || off == OFF(FFA1R)) {
        if (finit) {
            *reg = v & 0x0FFFFFFFu;
        } else {
            m->ignored_writes++;
        }
        return true;
    }
    if (off >= OFF(FB)) {
        const unsigned bank = (unsigned)((off - OFF(FB)) / sizeof(stm32_can_filter_t));
        if (finit || !(m->regs.FA1R & (1u << bank))) {
            *reg = v;
        } else {
            m->ignored_writes++;
        }
        return true;
    }
    return false;
}

void reg_model_write(volatile uint32_t *reg, uint32_t v)
{
    bxcan_model_t *m = cur;
    const size_t off = (size_t)((volatile char *)reg - (volatile char *)&m->regs);
    m->writes++;
    if (off == OFF(MCR)) {
        write_mcr(m, v);
    } else if (off == OFF(MSR)) {
        m->regs.MSR &= ~(v & 0x1Cu); /* ERRI, WKUI, SLAKI: rc_w1 */
    } else if (off == OFF(TSR)) {
        write_tsr(m, v);
    } else if (off == OFF(RF0R)) {
        write_rf0r(m, v);
    } else if (off == OFF(IER)) {
        m->regs.IER = v & 0x00038F7Fu;
    } else if (off == OFF(ESR)) {
        m->regs.ESR = (m->regs.ESR & ~CAN_ESR_LEC_MASK) | (v & CAN_ESR_LEC_MASK);
    } else if (off == OFF(BTR)) {
        if (in_init(m)) {
            m->regs.BTR = v & 0xC37F03FFu;
        } else {
            m->ignored_writes++;
        }
    } else if (off == OFF(FMR)) {
        m->regs.FMR = (m->regs.FMR & ~(CAN_FMR_FINIT | CAN_FMR_CAN2SB_MASK)) |
                      (v & (CAN_FMR_FINIT | CAN_FMR_CAN2SB_MASK));
    } else if (off == OFF(FA1R)) {
        m->regs.FA1R = v & 0x0FFFFFFFu;
    } else if (!write_mailbox(m, off, v) && !write_filter(m, off, v)) {
        m->ignored_writes++; /* read-only or reserved */
    }
}

uint32_t reg_model_read(const volatile uint32_t *reg)
{
    cur->reads++;
    return *reg;
}

static bool running(const bxcan_model_t *m)
{
    return !in_init(m) && !(m->regs.MSR & CAN_MSR_SLAK) && !m->boff;
}

static vp_can_frame_t mailbox_frame(const stm32_can_txmb_t *mb)
{
    vp_can_frame_t f;
    memset(&f, 0, sizeof f);
    if (mb->TIR & CAN_IR_IDE) {
        f.id = mb->TIR >> CAN_IR_EXID_SHIFT;
        f.flags = VP_CAN_F_EXT;
    } else {
        f.id = mb->TIR >> CAN_IR_STID_SHIFT;
    }
    f.dlc = (uint8_t)(mb->TDTR & 0xFu);
    if (mb->TIR & CAN_IR_RTR) {
        f.flags |= VP_CAN_F_RTR;
        return f;
    }
    for (unsigned i = 0; i < 4u; i++) {
        f.data[i] = (uint8_t)(mb->TDLR >> (8u * i));
        f.data[4u + i] = (uint8_t)(mb->TDHR >> (8u * i));
    }
    return f;
}

static int next_mailbox(const bxcan_model_t *m)
{
    int best = -1;
    for (unsigned i = 0; i < 3u; i++) {
        if (!m->tx_pending[i]) {
            continue;
        }
        if (best < 0) {
            best = (int)i;
            continue;
        }
        const stm32_can_txmb_t *a = &m->regs.TX[i], *b = &m->regs.TX[best];
        const bool earlier = (m->regs.MCR & CAN_MCR_TXFP)
                                 ? m->tx_seq[i] < m->tx_seq[best]
                                 : (a->TIR >> 21) < (b->TIR >> 21); /* lower id wins */
        if (earlier) {
            best = (int)i;
        }
    }
    return best;
}

unsigned bxcan_model_transmit(bxcan_model_t *m, unsigned n)
{
    unsigned sent = 0;
    while (sent < n && running(m)) {
        const int i = next_mailbox(m);
        if (i < 0) {
            break;
        }
        vp_can_frame_t f = mailbox_frame(&m->regs.TX[i]);
        if (m->bus_n < MODEL_BUS_MAX) {
            m->bus[m->bus_n++] = f;
        }
        m->tx_pending[i] = false;
        m->regs.TSR |= CAN_TSR_RQCP(i) | CAN_TSR_TXOK(i);
        update_tsr(m);
        sent++;
        if (m->regs.BTR & CAN_BTR_LBKM) {
            (void)bxcan_model_receive(m, &f);
        }
    }
    return sent;
}

static bool bank_match(const bxcan_model_t *m, unsigned b, uint32_t rir)
{
    const uint32_t fr1 = m->regs.FB[b].FR1, fr2 = m->regs.FB[b].FR2;
    if (!(m->regs.FS1R & (1u << b))) {
        return false; /* 16-bit scale: not used by the driver, never matches here */
    }
    rir &= ~CAN_TIR_TXRQ;
    if (m->regs.FM1R & (1u << b)) {
        return rir == (fr1 & ~1u) || rir == (fr2 & ~1u); /* identifier list */
    }
    return ((rir ^ fr1) & fr2 & ~1u) == 0u; /* identifier and mask */
}

bool bxcan_model_receive(bxcan_model_t *m, const vp_can_frame_t *f)
{
    if (!running(m) && !(m->regs.BTR & CAN_BTR_LBKM)) {
        return false;
    }
    if (m->regs.FMR & CAN_FMR_FINIT) {
        return false; /* filter initialisation: reception deactivated */
    }
    uint32_t rir = (f->flags & VP_CAN_F_EXT) ? (f->id << CAN_IR_EXID_SHIFT) | CAN_IR_IDE
                                             : f->id << CAN_IR_STID_SHIFT;
    rir |= (f->flags & VP_CAN_F_RTR) ? CAN_IR_RTR : 0u;
    bool hit = false;
    for (unsigned b = 0; b < BXCAN_BANKS && !hit; b++) {
        hit = (m->regs.FA1R & (1u << b)) && !(m->regs.FFA1R & (1u << b)) && bank_match(m, b, rir);
    }
    if (!hit) {
        return false;
    }
    if (m->fifo_n == 3u) {
        m->regs.RF0R |= CAN_RFR_FOVR;
        if (!(m->regs.MCR & CAN_MCR_RFLM)) {
            m->fifo[2] = *f; /* the last stored frame is overwritten */
        }
    } else {
        m->fifo[m->fifo_n++] = *f;
    }
    update_rx(m);
    return true;
}

void bxcan_model_set_errors(bxcan_model_t *m, unsigned tec, unsigned rec)
{
    m->tec = tec;
    m->rec = rec;
    if (tec > 255u && !m->boff) {
        m->boff = true;
        m->regs.MSR |= CAN_MSR_ERRI;
    }
    if (tec >= 96u || rec >= 96u) {
        m->regs.MSR |= CAN_MSR_ERRI;
    }
    update_esr(m);
}

void bxcan_model_recessive(bxcan_model_t *m, unsigned sequences)
{
    if (!m->boff || !m->recovery_armed || (m->regs.MCR & CAN_MCR_INRQ)) {
        return;
    }
    m->recessive += sequences;
    if (m->recessive >= 128u) {
        m->boff = false;
        m->recovery_armed = false;
        m->tec = m->rec = 0;
        m->regs.MSR &= ~CAN_MSR_INAK;
        update_esr(m);
    }
}

bool bxcan_model_irq_tx(const bxcan_model_t *m)
{
    const uint32_t rq = CAN_TSR_RQCP(0) | CAN_TSR_RQCP(1) | CAN_TSR_RQCP(2);
    return (m->regs.IER & CAN_IER_TMEIE) && (m->regs.TSR & rq);
}

bool bxcan_model_irq_rx0(const bxcan_model_t *m)
{
    const uint32_t ier = m->regs.IER, rf = m->regs.RF0R;
    return ((ier & CAN_IER_FMPIE0) && (rf & CAN_RFR_FMP_MASK)) ||
           ((ier & (1u << 2)) && (rf & CAN_RFR_FULL)) ||
           ((ier & CAN_IER_FOVIE0) && (rf & CAN_RFR_FOVR));
}

bool bxcan_model_irq_sce(const bxcan_model_t *m)
{
    return (m->regs.IER & CAN_IER_ERRIE) && (m->regs.MSR & CAN_MSR_ERRI);
}

bool bxcan_model_service(bxcan_model_t *m, bxcan_t *d)
{
    for (int i = 0; i < 16; i++) {
        bool any = false;
        if (bxcan_model_irq_rx0(m)) {
            bxcan_isr_rx0(d);
            any = true;
        }
        if (bxcan_model_irq_tx(m)) {
            bxcan_isr_tx(d);
            any = true;
        }
        if (bxcan_model_irq_sce(m)) {
            bxcan_isr_sce(d);
            any = true;
        }
        if (!any) {
            return true;
        }
    }
    return false;
}
