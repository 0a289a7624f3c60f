/*
 * The bxCAN driver (hal/mcu/stm32f4/bxcan.c) against the register model (bxcan_model.c):
 * bit timing, the open sequence and its timeouts, acceptance filters, the TX queue over the
 * mailboxes, RX FIFO overrun and ring overflow, error states, bus-off and its recovery.
 */
#include "bxcan_model.h"
#include "rx_filters.h"

#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

static bxcan_model_t model;
static bxcan_t drv;

static vp_can_frame_t frame(uint32_t id, uint8_t dlc, uint8_t seed)
{
    vp_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.dlc = dlc;
    for (unsigned i = 0; i < dlc; i++) {
        f.data[i] = (uint8_t)(seed + 17u * i);
    }
    return f;
}

static int open_500k(void)
{
    bxcan_model_init(&model);
    const bxcan_cfg_t cfg = {.pclk_hz = 42000000u, .bitrate = 500000u};
    return bxcan_open(&drv, &model.regs, &cfg);
}

static void test_timing(void **state)
{
    (void)state;
    bxcan_timing_t t;
    /* 42 MHz APB1: 6 x 14 tq at 500 kbit/s, 3 x 14 tq at 1 Mbit/s; sample point 12/14 */
    assert_int_equal(bxcan_timing(42000000u, 500000u, 875u, &t), 0);
    assert_int_equal(t.brp, 6);
    assert_int_equal(t.bs1, 11);
    assert_int_equal(t.bs2, 2);
    assert_int_equal(t.sjw, 2);
    assert_int_equal(t.sample_permille, 857);
    assert_int_equal(t.btr, 0x011A0005u);
    assert_int_equal(bxcan_timing(42000000u, 1000000u, 875u, &t), 0);
    assert_int_equal(t.brp, 3);
    assert_int_equal(t.btr, 0x011A0002u);
    assert_int_equal(42000000u / (t.brp * (1u + t.bs1 + t.bs2)), 1000000u);
    /* 250 kbit/s: 21 x 8 tq hits 87.5 % exactly */
    assert_int_equal(bxcan_timing(42000000u, 250000u, 875u, &t), 0);
    assert_int_equal(t.brp, 21);
    assert_int_equal(t.brp * (1u + t.bs1 + t.bs2), 168u);
    assert_int_equal(t.sample_permille, 875);
    /* a different sample point moves the split, not the rate */
    assert_int_equal(bxcan_timing(42000000u, 500000u, 750u, &t), 0);
    assert_int_equal(t.brp * (1u + t.bs1 + t.bs2), 84u);
    assert_true(t.sample_permille >= 700u && t.sample_permille <= 800u);
    /* above classic CAN's 1 Mbit/s (42 MHz would make 3 Mbit/s), or not exactly reachable */
    assert_int_equal(bxcan_timing(42000000u, 3000000u, 875u, &t), -1);
    assert_int_equal(bxcan_timing(42000000u, 33333u, 875u, &t), -1);
    assert_int_equal(bxcan_timing(42000000u, 0u, 875u, &t), -1);
}

static void test_open_sequence(void **state)
{
    (void)state;
    assert_int_equal(open_500k(), 0);
    const stm32_can_t *r = &model.regs;
    assert_int_equal(r->MSR & (CAN_MSR_INAK | CAN_MSR_SLAK), 0); /* out of sleep, running */
    assert_int_equal(r->BTR, 0x011A0005u);                       /* written in init mode */
    assert_true(r->MCR & CAN_MCR_TXFP);
    assert_false(r->MCR & (CAN_MCR_ABOM | CAN_MCR_NART | CAN_MCR_RFLM | CAN_MCR_SLEEP));
    assert_true(r->IER & CAN_IER_FMPIE0);
    assert_true(r->IER & CAN_IER_TMEIE);
    assert_true(r->IER & CAN_IER_BOFIE);
    assert_int_equal(model.ignored_writes, 0);
    assert_int_equal(model.inrq_entries, 1);
    /* accept-all filter: bank 0, 32-bit mask 0, FIFO 0, filters no longer in init */
    assert_int_equal(r->FA1R, 1u);
    assert_int_equal(r->FB[0].FR2 & ~(uint32_t)CAN_IR_IDE, 0u);
    assert_false(r->FMR & CAN_FMR_FINIT);
    assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_ACTIVE);
    /* loopback mode bit on request */
    bxcan_model_init(&model);
    const bxcan_cfg_t lb = {.pclk_hz = 42000000u, .bitrate = 1000000u, .loopback = true};
    assert_int_equal(bxcan_open(&drv, &model.regs, &lb), 0);
    assert_int_equal(model.regs.BTR, 0x011A0002u | CAN_BTR_LBKM);
    vp_can_frame_t f = frame(0x123, 3, 1), g;
    assert_int_equal(hal_can_send(&drv.can, &f), 0);
    assert_int_equal(bxcan_model_transmit(&model, 3), 1);
    assert_true(bxcan_model_service(&model, &drv));
    assert_int_equal(hal_can_recv(&drv.can, &g, 0), 1);
    assert_memory_equal(&f, &g, sizeof f);
}

static void test_open_timeouts(void **state)
{
    (void)state;
    bxcan_model_init(&model);
    model.inak_stuck = true; /* e.g. QEMU's netduinoplus2: no bxCAN, reads as zero */
    const bxcan_cfg_t cfg = {.pclk_hz = 42000000u, .bitrate = 500000u};
    assert_int_equal(bxcan_open(&drv, &model.regs, &cfg), -ETIMEDOUT);
    assert_true(model.reads <= BXCAN_WAIT_LOOPS + 8u); /* bounded wait */
    assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_STOPPED);
    vp_can_frame_t f = frame(0x182, 6, 0);
    assert_int_equal(hal_can_send(&drv.can, &f), -ENETDOWN);
    assert_int_equal(drv.can.cnt.tx_errors, 1);
    /* a bus that is never idle: initialisation is not left */
    bxcan_model_init(&model);
    model.bus_idle = false;
    assert_int_equal(bxcan_open(&drv, &model.regs, &cfg), -ETIMEDOUT);
    assert_string_equal(drv.can.err, "open: controller stays in initialisation (bus never idle)");
    /* a bit rate the clock cannot make */
    bxcan_model_init(&model);
    const bxcan_cfg_t bad = {.pclk_hz = 42000000u, .bitrate = 3000000u};
    assert_int_equal(bxcan_open(&drv, &model.regs, &bad), -EINVAL);
}

static void test_filters_protocol_ids(void **state)
{
    (void)state;
    assert_int_equal(open_500k(), 0);
    assert_int_equal(hal_can_set_filters(&drv.can, vp_mcu_rx_filters, VP_MCU_RX_FILTERS), 0);
    assert_int_equal(model.ignored_writes, 0);
    assert_int_equal(model.regs.FA1R, (1u << VP_MCU_RX_FILTERS) - 1u);
    const uint32_t all = (1u << VP_MCU_RX_FILTERS) - 1u;
    assert_int_equal(model.regs.FS1R & all, all); /* 32-bit scale */
    assert_int_equal(model.regs.FM1R, 0u);        /* mask mode */
    assert_int_equal(model.regs.FFA1R, 0u);       /* FIFO 0 */
    assert_int_equal(model.regs.FB[1].FR1, 0x181u << 21);
    assert_int_equal(model.regs.FB[1].FR2, (0x7FCu << 21) | CAN_IR_IDE);
    /* the consumed ids, and the controller's own (another sender of one: DUP_NODE) */
    const uint32_t take[] = {0x080, 0x081, 0x181, 0x281, 0x381, 0x202, 0x602, 0x701, 0x703, 0x77F,
                             0x2C1, 0x182, 0x282, 0x382, 0x482, 0x082, 0x582, 0x1C2, 0x2C2, 0x1C1};
    const uint32_t drop[] = {0x184, 0x284, 0x483, 0x601, 0x603, 0x000, 0x7FF, 0x2C4, 0x1C4};
    for (size_t i = 0; i < sizeof take / sizeof take[0]; i++) {
        vp_can_frame_t f = frame(take[i], 8, (uint8_t)i), g;
        assert_true(bxcan_model_receive(&model, &f));
        assert_true(bxcan_model_service(&model, &drv));
        assert_int_equal(hal_can_recv(&drv.can, &g, 0), 1);
        assert_memory_equal(&f, &g, sizeof f);
    }
    for (size_t i = 0; i < sizeof drop / sizeof drop[0]; i++) {
        vp_can_frame_t f = frame(drop[i], 2, 0);
        assert_false(bxcan_model_receive(&model, &f));
    }
    /* an extended frame whose identifier has a protocol id's bits: not accepted */
    vp_can_frame_t e = frame(0x181, 8, 0);
    e.flags = VP_CAN_F_EXT;
    assert_false(bxcan_model_receive(&model, &e));
    /* more than CAN1's banks: refused, the filters in place stay */
    hal_can_filter_t many[15];
    for (unsigned i = 0; i < 15u; i++) {
        many[i].id = 0x100u + i;
        many[i].mask = 0x7FFu;
    }
    assert_int_equal(hal_can_set_filters(&drv.can, many, 15), -EINVAL);
    vp_can_frame_t s = frame(VP_ID_SYNC, 2, 5);
    assert_true(bxcan_model_receive(&model, &s));
    /* an extended-id filter */
    const hal_can_filter_t ext = {0x18FF1234u, 0x1FFFFFFFu};
    assert_int_equal(hal_can_set_filters(&drv.can, &ext, 1), 0);
    e = frame(0x18FF1234u, 4, 9);
    e.flags = VP_CAN_F_EXT;
    assert_true(bxcan_model_receive(&model, &e));
    e.id ^= 1u;
    assert_false(bxcan_model_receive(&model, &e));
}

static void test_tx_queue_order_and_full(void **state)
{
    (void)state;
    assert_int_equal(open_500k(), 0);
    const unsigned cap = 3u + BXCAN_TX_QUEUE;
    vp_can_frame_t sent[3u + BXCAN_TX_QUEUE];
    for (unsigned i = 0; i < cap; i++) {
        /* descending ids: priority order would reverse them, request order (TXFP) must not */
        sent[i] = frame(0x700u - i, (uint8_t)(i % 9u), (uint8_t)i);
        assert_int_equal(hal_can_send(&drv.can, &sent[i]), 0);
    }
    assert_int_equal(model.regs.TSR & CAN_TSR_TME_ALL, 0u); /* three mailboxes pending */
    vp_can_frame_t extra = frame(0x182, 6, 1);
    assert_int_equal(hal_can_send(&drv.can, &extra), -ENOBUFS);
    assert_int_equal(drv.st.tx_queue_full, 1);
    assert_int_equal(drv.can.cnt.tx_errors, 1);
    assert_string_equal(drv.can.err, "send: transmit queue full");
    /* the bus sends, the TX interrupt acknowledges and refills */
    for (unsigned k = 0; k < 40u && model.bus_n < cap; k++) {
        bxcan_model_transmit(&model, 1);
        assert_true(bxcan_model_service(&model, &drv));
    }
    assert_int_equal(model.bus_n, cap);
    for (unsigned i = 0; i < cap; i++) {
        assert_int_equal(model.bus[i].id, sent[i].id);
        assert_int_equal(model.bus[i].dlc, sent[i].dlc);
        assert_memory_equal(model.bus[i].data, sent[i].data, sent[i].dlc);
    }
    assert_int_equal(drv.can.cnt.tx_frames, cap);
    assert_int_equal(model.ignored_writes, 0); /* never wrote a pending mailbox */
    assert_false(bxcan_model_irq_tx(&model));  /* every completion acknowledged */
    /* extended and remote frames in the mailbox format */
    vp_can_frame_t x = frame(0x1ABCDEF0u, 8, 3), rtr = frame(0x555, 2, 0);
    x.flags = VP_CAN_F_EXT;
    rtr.flags = VP_CAN_F_RTR;
    memset(rtr.data, 0, sizeof rtr.data);
    assert_int_equal(hal_can_send(&drv.can, &x), 0);
    assert_int_equal(hal_can_send(&drv.can, &rtr), 0);
    assert_int_equal(bxcan_model_transmit(&model, 2), 2);
    assert_memory_equal(&model.bus[cap], &x, sizeof x);
    assert_memory_equal(&model.bus[cap + 1u], &rtr, sizeof rtr);
    /* frames that are not classic CAN */
    vp_can_frame_t bad = frame(0x800, 1, 0);
    assert_int_equal(hal_can_send(&drv.can, &bad), -EINVAL);
    bad = frame(0x100, 8, 0);
    bad.dlc = 9;
    assert_int_equal(hal_can_send(&drv.can, &bad), -EINVAL);
}

static void test_rx_fifo_overrun(void **state)
{
    (void)state;
    assert_int_equal(open_500k(), 0);
    /* four frames before the interrupt is served: the hardware FIFO holds three */
    vp_can_frame_t f[4];
    for (unsigned i = 0; i < 4u; i++) {
        f[i] = frame(VP_ID_ENC, 8, (uint8_t)(10u * i));
        assert_true(bxcan_model_receive(&model, &f[i]));
    }
    assert_true(model.regs.RF0R & CAN_RFR_FOVR);
    assert_true(bxcan_model_service(&model, &drv));
    assert_int_equal(drv.st.fifo_overrun, 1);
    assert_int_equal(drv.can.cnt.rx_dropped, 1);
    assert_false(model.regs.RF0R & (CAN_RFR_FOVR | CAN_RFR_FULL));
    assert_false(bxcan_model_irq_rx0(&model));
    /* RFLM clear: the newest frame overwrote the third */
    vp_can_frame_t g;
    assert_int_equal(hal_can_recv(&drv.can, &g, 0), 1);
    assert_memory_equal(&g, &f[0], sizeof g);
    assert_int_equal(hal_can_recv(&drv.can, &g, 0), 1);
    assert_memory_equal(&g, &f[1], sizeof g);
    assert_int_equal(hal_can_recv(&drv.can, &g, 0), 1);
    assert_memory_equal(&g, &f[3], sizeof g);
    assert_int_equal(hal_can_recv(&drv.can, &g, 0), 0);
}

static void test_rx_ring_overflow(void **state)
{
    (void)state;
    assert_int_equal(open_500k(), 0);
    const unsigned n = BXCAN_RX_RING + 5u;
    for (unsigned i = 0; i < n; i++) {
        vp_can_frame_t f = frame(VP_ID_SYNC, 2, (uint8_t)i);
        assert_true(bxcan_model_receive(&model, &f));
        assert_true(bxcan_model_service(&model, &drv)); /* the main loop never reads */
    }
    assert_int_equal(drv.st.rx_overflow, 5);
    assert_int_equal(drv.can.cnt.rx_dropped, 5);
    assert_int_equal(drv.st.fifo_overrun, 0);
    for (unsigned i = 0; i < BXCAN_RX_RING; i++) {
        vp_can_frame_t g;
        assert_int_equal(hal_can_recv(&drv.can, &g, 0), 1);
        assert_int_equal(g.data[0], (uint8_t)i); /* the oldest kept, in order */
    }
    vp_can_frame_t g;
    assert_int_equal(hal_can_recv(&drv.can, &g, 0), 0);
    assert_int_equal(drv.can.cnt.rx_frames, BXCAN_RX_RING);
}

static void test_error_states(void **state)
{
    (void)state;
    assert_int_equal(open_500k(), 0);
    bxcan_model_set_errors(&model, 96, 0);
    assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_WARNING);
    bxcan_model_set_errors(&model, 100, 130);
    assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_PASSIVE);
    model.regs.ESR |= 3u << CAN_ESR_LEC_SHIFT; /* form error */
    assert_true(bxcan_model_service(&model, &drv));
    assert_int_equal(drv.st.tec, 100);
    assert_int_equal(drv.st.rec, 130);
    assert_int_equal(drv.st.lec, 3);
    assert_int_equal(drv.can.cnt.error_frames, 1);
    assert_int_equal(model.regs.ESR & CAN_ESR_LEC_MASK, 0u);
    bxcan_model_set_errors(&model, 0, 0);
    assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_ACTIVE);
}

static void test_bus_off_recovery(void **state)
{
    (void)state;
    assert_int_equal(open_500k(), 0);
    for (unsigned i = 0; i < 5u; i++) {
        vp_can_frame_t f = frame(VP_ID_TORQUE, 6, (uint8_t)i);
        assert_int_equal(hal_can_send(&drv.can, &f), 0);
    }
    bxcan_model_set_errors(&model, 256, 0);
    bxcan_poll(&drv, 1000);
    assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_BUS_OFF);
    assert_int_equal(drv.st.bus_off, 1);
    assert_int_equal(drv.st.tx_aborted, 5); /* three mailboxes and two queued */
    assert_int_equal(model.regs.TSR & CAN_TSR_TME_ALL, CAN_TSR_TME_ALL);
    vp_can_frame_t f = frame(VP_ID_TORQUE, 6, 0);
    assert_int_equal(hal_can_send(&drv.can, &f), -ENETDOWN);
    /* no recovery before recovery_ms (100) */
    bxcan_poll(&drv, 1099);
    assert_int_equal(drv.st.recoveries, 0);
    assert_int_equal(model.inrq_entries, 1);
    bxcan_poll(&drv, 1100);
    assert_int_equal(drv.st.recoveries, 1);
    assert_int_equal(model.inrq_entries, 2); /* entered and left initialisation */
    assert_false(model.regs.MCR & CAN_MCR_INRQ);
    /* the hardware needs 128 x 11 recessive bits */
    bxcan_model_recessive(&model, 127);
    bxcan_poll(&drv, 1101);
    assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_BUS_OFF);
    bxcan_model_recessive(&model, 1);
    bxcan_poll(&drv, 1102);
    assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_ACTIVE);
    assert_int_equal(hal_can_send(&drv.can, &f), 0);
    assert_int_equal(bxcan_model_transmit(&model, 1), 1);
    assert_int_equal(model.bus[model.bus_n - 1u].id, VP_ID_TORQUE);
    /* bus-off again within a second: the delay doubles (200), then 400, capped at 1600 */
    const uint32_t want[] = {200, 400, 800, 1600, 1600};
    uint32_t t = 1200;
    for (unsigned k = 0; k < 5u; k++) {
        bxcan_model_set_errors(&model, 256, 0);
        bxcan_poll(&drv, t);
        assert_int_equal(drv.recovery_delay_ms, want[k]);
        bxcan_poll(&drv, t + want[k] - 1u);
        assert_int_equal(drv.st.recoveries, 1u + k);
        bxcan_poll(&drv, t + want[k]);
        assert_int_equal(drv.st.recoveries, 2u + k);
        bxcan_model_recessive(&model, 128);
        t += want[k] + 1u;
        bxcan_poll(&drv, t);
        assert_int_equal(hal_can_state(&drv.can), HAL_CAN_STATE_ACTIVE);
        t += 10u;
    }
    /* quiet for more than a second: back to the first delay */
    bxcan_model_set_errors(&model, 256, 0);
    bxcan_poll(&drv, t + 1500u);
    assert_int_equal(drv.recovery_delay_ms, 100);
    assert_int_equal(drv.st.bus_off, 7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_timing),
        cmocka_unit_test(test_open_sequence),
        cmocka_unit_test(test_open_timeouts),
        cmocka_unit_test(test_filters_protocol_ids),
        cmocka_unit_test(test_tx_queue_order_and_full),
        cmocka_unit_test(test_rx_fifo_overrun),
        cmocka_unit_test(test_rx_ring_overflow),
        cmocka_unit_test(test_error_states),
        cmocka_unit_test(test_bus_off_recovery),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
