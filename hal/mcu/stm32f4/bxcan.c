/* bxCAN driver behind hal/can.h (hal/mcu/stm32f4/include/stm32f4/bxcan.h). */
#include "stm32f4/bxcan.h"

#include "stm32f4/reg_io.h"

#include <errno.h>
#include <string.h>

int bxcan_timing(uint32_t pclk_hz, uint32_t bitrate, uint32_t sample_permille, bxcan_timing_t *t)
{
    if (bitrate == 0u || bitrate > 1000000u || pclk_hz == 0u) {
        return -1;
    }
    if (sample_permille == 0u) {
        sample_permille = 875u;
    }
    bool found = false;
    uint32_t best_err = 0, best_ntq = 0;
    for (uint32_t brp = 1; brp <= CAN_BTR_BRP_MAX; brp++) {
        const uint64_t div = (uint64_t)brp * bitrate;
        if (pclk_hz % div != 0u) {
            continue;
        }
        const uint32_t ntq = (uint32_t)(pclk_hz / div);
        for (uint32_t bs2 = 1; bs2 <= 8u; bs2++) {
            if (ntq < bs2 + 2u || ntq - 1u - bs2 > 16u) {
                continue;
            }
            const uint32_t bs1 = ntq - 1u - bs2;
            const uint32_t sp = 1000u * (1u + bs1) / ntq;
            const uint32_t err = sp > sample_permille ? sp - sample_permille : sample_permille - sp;
            if (!found || err < best_err || (err == best_err && ntq > best_ntq)) {
                found = true;
                best_err = err;
                best_ntq = ntq;
                t->brp = brp;
                t->bs1 = bs1;
                t->bs2 = bs2;
                t->sample_permille = sp;
            }
        }
    }
    if (!found) {
        return -1;
    }
    t->sjw = t->bs2 < 4u ? t->bs2 : 4u;
    t->btr = ((t->sjw - 1u) << CAN_BTR_SJW_SHIFT) | ((t->bs2 - 1u) << CAN_BTR_TS2_SHIFT) |
             ((t->bs1 - 1u) << CAN_BTR_TS1_SHIFT) | (t->brp - 1u);
    return 0;
}

static bool wait_msr(stm32_can_t *r, uint32_t bits, uint32_t want)
{
    for (uint32_t i = 0; i < BXCAN_WAIT_LOOPS; i++) {
        if ((REG_RD(r->MSR) & bits) == want) {
            return true;
        }
    }
    return false;
}

static void set_err(bxcan_t *d, const char *msg)
{
    strncpy(d->can.err, msg, sizeof d->can.err - 1u);
}

/* ---- filters ------------------------------------------------------------------------- */

static void bank_regs(const hal_can_filter_t *f, uint32_t *fr1, uint32_t *fr2)
{
    if (f->id <= 0x7FFu && f->mask <= 0x7FFu) {
        /* standard identifier in STID; IDE compared (must be 0), RTR not */
        *fr1 = f->id << CAN_IR_STID_SHIFT;
        *fr2 = (f->mask << CAN_IR_STID_SHIFT) | CAN_IR_IDE;
    } else {
        *fr1 = ((f->id & 0x1FFFFFFFu) << CAN_IR_EXID_SHIFT) | CAN_IR_IDE;
        *fr2 = ((f->mask & 0x1FFFFFFFu) << CAN_IR_EXID_SHIFT) | CAN_IR_IDE;
    }
}

static int filters(hal_can_t *c, const hal_can_filter_t *flt, size_t n)
{
    bxcan_t *d = c->ctx;
    stm32_can_t *r = d->r;
    if (n > BXCAN_BANKS) {
        set_err(d, "set_filters: more filters than CAN1's 14 banks");
        return -EINVAL;
    }
    const hal_can_filter_t all = {0u, 0u};
    if (n == 0) {
        flt = &all;
        n = 1;
    }
    REG_WR(r->FMR, (REG_RD(r->FMR) & ~CAN_FMR_CAN2SB_MASK) | (BXCAN_BANKS << CAN_FMR_CAN2SB_SHIFT) |
                       CAN_FMR_FINIT);
    REG_WR(r->FA1R, 0u);
    uint32_t used = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t fr1, fr2;
        bank_regs(&flt[i], &fr1, &fr2);
        REG_WR(r->FB[i].FR1, fr1);
        REG_WR(r->FB[i].FR2, fr2);
        used |= 1u << i;
    }
    /* 32-bit scale, identifier-mask mode, FIFO 0 */
    REG_WR(r->FS1R, REG_RD(r->FS1R) | used);
    REG_WR(r->FM1R, REG_RD(r->FM1R) & ~used);
    REG_WR(r->FFA1R, REG_RD(r->FFA1R) & ~used);
    REG_WR(r->FA1R, used);
    REG_CLR(r->FMR, CAN_FMR_FINIT);
    return 0;
}

/* ---- transmit -------------------------------------------------------------------------- */

/* queued frames into the empty mailboxes, oldest first; interrupts masked by the caller or
 * called from the TX interrupt */
static void fill_mailboxes(bxcan_t *d)
{
    stm32_can_t *r = d->r;
    while (d->tx_tail != d->tx_head) {
        const uint32_t tsr = REG_RD(r->TSR);
        if ((tsr & CAN_TSR_TME_ALL) == 0u) {
            return;
        }
        const uint32_t m = (tsr >> CAN_TSR_CODE_SHIFT) & 3u;
        const vp_can_frame_t *f = &d->txq[d->tx_tail & (BXCAN_TX_QUEUE - 1u)];
        stm32_can_txmb_t *mb = &r->TX[m];
        uint32_t lo = 0, hi = 0;
        for (unsigned i = 0; i < 4u; i++) {
            lo |= (uint32_t)f->data[i] << (8u * i);
            hi |= (uint32_t)f->data[4u + i] << (8u * i);
        }
        REG_WR(mb->TDTR, f->dlc);
        REG_WR(mb->TDLR, lo);
        REG_WR(mb->TDHR, hi);
        uint32_t tir = (f->flags & VP_CAN_F_EXT) ? ((f->id << CAN_IR_EXID_SHIFT) | CAN_IR_IDE)
                                                 : (f->id << CAN_IR_STID_SHIFT);
        if (f->flags & VP_CAN_F_RTR) {
            tir |= CAN_IR_RTR;
        }
        REG_WR(mb->TIR, tir | CAN_TIR_TXRQ);
        d->tx_tail++;
    }
}

static int drv_send(hal_can_t *c, const vp_can_frame_t *f)
{
    bxcan_t *d = c->ctx;
    const bool ext = (f->flags & VP_CAN_F_EXT) != 0u;
    if (f->dlc > 8u || (f->flags & ~(unsigned)(VP_CAN_F_EXT | VP_CAN_F_RTR)) ||
        f->id > (ext ? 0x1FFFFFFFu : 0x7FFu)) {
        c->cnt.tx_errors++;
        set_err(d, "send: not a classic CAN frame");
        return -EINVAL;
    }
    if (!d->started || d->bus_off) {
        c->cnt.tx_errors++;
        set_err(d, d->bus_off ? "send: bus-off" : "send: controller not started");
        return -ENETDOWN;
    }
    if (d->tx_head - d->tx_tail >= BXCAN_TX_QUEUE) {
        c->cnt.tx_errors++;
        d->st.tx_queue_full++;
        set_err(d, "send: transmit queue full");
        return -ENOBUFS;
    }
    d->txq[d->tx_head & (BXCAN_TX_QUEUE - 1u)] = *f;
    const uint32_t s = REG_IRQ_SAVE();
    d->tx_head++;
    fill_mailboxes(d);
    REG_IRQ_RESTORE(s);
    return HAL_OK;
}

void bxcan_isr_tx(bxcan_t *d)
{
    stm32_can_t *r = d->r;
    const uint32_t tsr = REG_RD(r->TSR);
    uint32_t ack = 0;
    for (uint32_t m = 0; m < 3u; m++) {
        if (!(tsr & CAN_TSR_RQCP(m))) {
            continue;
        }
        ack |= CAN_TSR_RQCP(m); /* clears RQCP, TXOK, ALST, TERR of the mailbox */
        if (tsr & CAN_TSR_TXOK(m)) {
            d->can.cnt.tx_frames++;
            continue;
        }
        d->st.tx_lost_arb += (tsr & CAN_TSR_ALST(m)) ? 1u : 0u;
        d->st.tx_error += (tsr & CAN_TSR_TERR(m)) ? 1u : 0u;
    }
    if (ack) {
        REG_WR(r->TSR, ack);
    }
    fill_mailboxes(d);
}

/* ---- receive ----------------------------------------------------------------------------- */

void bxcan_isr_rx0(bxcan_t *d)
{
    stm32_can_t *r = d->r;
    for (unsigned guard = 0; guard < 4u; guard++) {
        const uint32_t rf = REG_RD(r->RF0R);
        if (rf & CAN_RFR_FOVR) {
            d->st.fifo_overrun++;
            d->can.cnt.rx_dropped++;
            REG_WR(r->RF0R, CAN_RFR_FOVR | CAN_RFR_FULL);
        }
        if ((rf & CAN_RFR_FMP_MASK) == 0u) {
            return;
        }
        const stm32_can_rxmb_t *mb = &r->RX[0];
        const uint32_t rir = REG_RD(mb->RIR);
        vp_can_frame_t f;
        memset(&f, 0, sizeof f);
        if (rir & CAN_IR_IDE) {
            f.id = rir >> CAN_IR_EXID_SHIFT;
            f.flags = VP_CAN_F_EXT;
        } else {
            f.id = rir >> CAN_IR_STID_SHIFT;
        }
        if (rir & CAN_IR_RTR) {
            f.flags |= VP_CAN_F_RTR;
        }
        const uint32_t dlc = REG_RD(mb->RDTR) & CAN_DTR_DLC_MASK;
        f.dlc = (uint8_t)(dlc > 8u ? 8u : dlc);
        const uint32_t lo = REG_RD(mb->RDLR), hi = REG_RD(mb->RDHR);
        for (unsigned i = 0; i < 4u; i++) {
            f.data[i] = (uint8_t)(lo >> (8u * i));
            f.data[4u + i] = (uint8_t)(hi >> (8u * i));
        }
        if (f.flags & VP_CAN_F_RTR) {
            memset(f.data, 0, sizeof f.data);
        } else if (f.dlc < 8u) {
            memset(&f.data[f.dlc], 0, 8u - f.dlc);
        }
        REG_WR(r->RF0R, CAN_RFR_RFOM); /* release the output mailbox */
        const uint32_t h = d->rx_head;
        if (h - d->rx_tail < BXCAN_RX_RING) {
            d->rx[h & (BXCAN_RX_RING - 1u)] = f;
            __asm__ volatile("" ::: "memory"); /* the frame before the index */
            d->rx_head = h + 1u;
        } else {
            d->st.rx_overflow++;
            d->can.cnt.rx_dropped++;
        }
    }
}

static int drv_recv(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us)
{
    (void)timeout_us; /* never waits: the main loop sleeps until an interrupt */
    bxcan_t *d = c->ctx;
    const uint32_t t = d->rx_tail;
    if (t == d->rx_head) {
        return HAL_RECV_NONE;
    }
    *f = d->rx[t & (BXCAN_RX_RING - 1u)];
    __asm__ volatile("" ::: "memory");
    d->rx_tail = t + 1u;
    c->cnt.rx_frames++;
    return HAL_RECV_FRAME;
}

/* ---- errors and bus-off ----------------------------------------------------------------- */

void bxcan_isr_sce(bxcan_t *d)
{
    stm32_can_t *r = d->r;
    const uint32_t esr = REG_RD(r->ESR);
    d->st.tec = CAN_ESR_TEC(esr);
    d->st.rec = CAN_ESR_REC(esr);
    d->st.lec = (esr & CAN_ESR_LEC_MASK) >> CAN_ESR_LEC_SHIFT;
    if (d->st.lec) {
        d->can.cnt.error_frames++;
        REG_WR(r->ESR, 0u); /* LEC back to 0: the next error shows again */
    }
    REG_WR(r->MSR, CAN_MSR_ERRI); /* rc_w1 */
}

static void enter_bus_off(bxcan_t *d, uint32_t now_ms)
{
    stm32_can_t *r = d->r;
    d->bus_off = true;
    d->st.bus_off++;
    d->t_bus_off = now_ms;
    /* stale control frames are worse than none: abort the mailboxes, drop the queue */
    const uint32_t s = REG_IRQ_SAVE();
    const uint32_t tme = REG_RD(r->TSR) & CAN_TSR_TME_ALL;
    for (uint32_t m = 0; m < 3u; m++) {
        if (!(tme & CAN_TSR_TME(m))) {
            d->st.tx_aborted++;
            d->can.cnt.tx_errors++;
        }
    }
    REG_WR(r->TSR, CAN_TSR_ABRQ(0) | CAN_TSR_ABRQ(1) | CAN_TSR_ABRQ(2));
    const uint32_t queued = d->tx_head - d->tx_tail;
    d->st.tx_aborted += queued;
    d->can.cnt.tx_errors += queued;
    d->tx_tail = d->tx_head;
    REG_IRQ_RESTORE(s);
    /* a bus-off within a second of the last recovery: back off */
    if (d->st.recoveries > 0u && now_ms - d->t_recovered < 1000u) {
        d->recovery_delay_ms *= 2u;
        if (d->recovery_delay_ms > d->cfg.recovery_max_ms) {
            d->recovery_delay_ms = d->cfg.recovery_max_ms;
        }
    } else {
        d->recovery_delay_ms = d->cfg.recovery_ms;
    }
    d->recovering = false;
}

void bxcan_poll(bxcan_t *d, uint32_t now_ms)
{
    if (!d->started) {
        return;
    }
    stm32_can_t *r = d->r;
    const uint32_t esr = REG_RD(r->ESR);
    d->st.tec = CAN_ESR_TEC(esr);
    d->st.rec = CAN_ESR_REC(esr);
    if ((esr & CAN_ESR_BOFF) && !d->bus_off) {
        enter_bus_off(d, now_ms);
    }
    if (!d->bus_off) {
        return;
    }
    if (!(esr & CAN_ESR_BOFF)) {
        if ((REG_RD(r->MSR) & CAN_MSR_INAK) == 0u) {
            d->bus_off = false; /* 128 x 11 recessive bits seen: error active again */
            d->recovering = false;
            d->t_recovered = now_ms;
        }
        return;
    }
    if (!d->recovering && now_ms - d->t_bus_off >= d->recovery_delay_ms) {
        /* ABOM is off: software recovery, enter and leave initialisation */
        REG_SET(r->MCR, CAN_MCR_INRQ);
        (void)wait_msr(r, CAN_MSR_INAK, CAN_MSR_INAK);
        REG_CLR(r->MCR, CAN_MCR_INRQ);
        d->recovering = true;
        d->st.recoveries++;
    }
}

static hal_can_state_t drv_state(hal_can_t *c)
{
    bxcan_t *d = c->ctx;
    if (!d->started) {
        return HAL_CAN_STATE_STOPPED;
    }
    const uint32_t esr = REG_RD(d->r->ESR);
    if (d->bus_off || (esr & CAN_ESR_BOFF)) {
        return HAL_CAN_STATE_BUS_OFF;
    }
    if (esr & CAN_ESR_EPVF) {
        return HAL_CAN_STATE_PASSIVE;
    }
    return (esr & CAN_ESR_EWGF) ? HAL_CAN_STATE_WARNING : HAL_CAN_STATE_ACTIVE;
}

static const struct hal_can_ops bxcan_ops = {
    .send = drv_send,
    .recv = drv_recv,
    .set_filters = filters,
    .state = drv_state,
};

/* ---- start -------------------------------------------------------------------------------- */

int bxcan_open(bxcan_t *d, stm32_can_t *regs, const bxcan_cfg_t *cfg)
{
    memset(d, 0, sizeof *d);
    d->r = regs;
    d->cfg = *cfg;
    if (d->cfg.recovery_ms == 0u) {
        d->cfg.recovery_ms = 100u;
    }
    if (d->cfg.recovery_max_ms < d->cfg.recovery_ms) {
        d->cfg.recovery_max_ms = 16u * d->cfg.recovery_ms;
    }
    d->recovery_delay_ms = d->cfg.recovery_ms;
    d->can.ops = &bxcan_ops;
    d->can.ctx = d;
    d->can.fd = -1;
    strcpy(d->can.name, "can1");
    if (bxcan_timing(cfg->pclk_hz, cfg->bitrate, cfg->sample_permille, &d->timing) != 0) {
        set_err(d, "open: the clock cannot make this bit rate");
        return -EINVAL;
    }
    stm32_can_t *r = regs;
    REG_WR(r->MCR, CAN_MCR_RESET); /* master reset: back to sleep, registers at reset values */
    /* out of sleep, into initialisation */
    REG_WR(r->MCR, (REG_RD(r->MCR) & ~CAN_MCR_SLEEP) | CAN_MCR_INRQ);
    if (!wait_msr(r, CAN_MSR_INAK | CAN_MSR_SLAK, CAN_MSR_INAK)) {
        set_err(d, "open: no initialisation acknowledge (INAK)");
        return -ETIMEDOUT;
    }
    /* frames in request order, software bus-off recovery, retransmission, FIFO overwrite */
    REG_WR(r->MCR, (REG_RD(r->MCR) & ~(CAN_MCR_ABOM | CAN_MCR_NART | CAN_MCR_RFLM)) | CAN_MCR_TXFP);
    REG_WR(r->BTR,
           d->timing.btr | (cfg->loopback ? CAN_BTR_LBKM : 0u) | (cfg->silent ? CAN_BTR_SILM : 0u));
    (void)filters(&d->can, NULL, 0);
    REG_WR(r->IER, CAN_IER_TMEIE | CAN_IER_FMPIE0 | CAN_IER_FOVIE0 | CAN_IER_EPVIE | CAN_IER_BOFIE |
                       CAN_IER_ERRIE);
    REG_CLR(r->MCR, CAN_MCR_INRQ);
    if (!wait_msr(r, CAN_MSR_INAK, 0u)) {
        set_err(d, "open: controller stays in initialisation (bus never idle)");
        return -ETIMEDOUT;
    }
    d->started = true;
    return 0;
}
