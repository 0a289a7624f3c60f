/*
 * vp-mcu: the controller core on an STM32F405, bound to the MCU HAL the way firmware/host's
 * vp-fw binds it to SocketCAN. fwhost decides when the core steps (a SYNC opens a tick, its
 * ENC closes it: lockstep with the plant; idle steps when the bus is silent), so host and MCU
 * step on exactly the same frames with the same tick times.
 *
 * Transport: bxCAN (CAN1, 1 Mbit/s, PB8/PB9) when it starts; otherwise CAN frames in the
 * slcan convention on USART1 (PA9/PA10), the link used under QEMU (no bxCAN emulated).
 * USART2 (PA2/PA3) is a text console: boot banner, state changes, budget and stack reports.
 * The independent watchdog (500 ms) is fed by the control loop: after every step, and while
 * it waits for the first SYNC. A fault handler leaves the drives at zero torque.
 */
#include "budget.h"
#include "fwhost.h"
#ifdef VP_MCU_PROFILE
#include "profile.h"
#endif
#include "hal/slcan.h"
#include "rx_filters.h"
#include "stm32f4/bxcan.h"
#include "stm32f4/mcu.h"

#include <string.h>

#define IDLE_MS 200u     /* bus silent this long: an idle step (as vp-fw --idle-ms) */
#define ENC_WAIT_MS 200u /* a lockstep tick without its ENC is closed after this */
/* Under an emulator the 1 kHz tick is virtual time that runs on with the host's clock while
 * the guest waits: a loaded host that stalls QEMU for a few hundred ms is not a silent bus or
 * a lost ENC, and a timeout there would step the core where vp-fw on the same frames does not
 * (CI replays must be deterministic). The waits are 5 s there. */
#define EMULATED_WAIT_MS 5000u
#define WATCHDOG_MS 500u
#define REPORT_STEPS 5000u /* a console report every this many steps */
#define BATCH FWHOST_RX_MAX

static mcu_clock_t clk;
static mcu_uart_t link_uart, con;
static hal_slcan_port_t slc;
static bxcan_t can1;
static hal_can_t *bus;
static fwhost_t host;
static uint32_t tx_fail;

void USART1_IRQHandler(void);
void USART2_IRQHandler(void);
void CAN1_TX_IRQHandler(void);
void CAN1_RX0_IRQHandler(void);
void CAN1_SCE_IRQHandler(void);
void USART1_IRQHandler(void)
{
    mcu_uart_isr(&link_uart);
}
void USART2_IRQHandler(void)
{
    mcu_uart_isr(&con);
}
void CAN1_TX_IRQHandler(void)
{
    bxcan_isr_tx(&can1);
}
void CAN1_RX0_IRQHandler(void)
{
    bxcan_isr_rx0(&can1);
}
void CAN1_SCE_IRQHandler(void)
{
    bxcan_isr_sce(&can1);
}

static int link_getc(void *ctx, uint8_t *c)
{
    return mcu_uart_getc(ctx, c);
}
static void link_write(void *ctx, const void *b, size_t n)
{
    mcu_uart_write(ctx, b, n);
}

static void say(const char *s)
{
    mcu_uart_puts(&con, s);
}
static void say_u(uint32_t v)
{
    mcu_uart_put_u32(&con, v);
}
static void say_kv(const char *k, uint32_t v)
{
    say(" ");
    say(k);
    say("=");
    say_u(v);
}

static void report(const char *what)
{
    const vp_fw_t *fw = &host.fw;
    say("vp-mcu: ");
    say(what);
    say_kv("steps", (uint32_t)host.steps);
    say(" state=");
    say(vp_state_str(fw->state));
    say(" fault=");
    say(vp_fault_str(fw->fault));
    for (int c = 0; c < BUDGET_CLASSES; c++) {
        const budget_class_t *b = &vp_mcu_budget.c[c];
        say(" ");
        say(budget_class_name(c));
        say("=");
        say_u(b->max);
        say("/");
        say_u(b->n ? (uint32_t)(b->sum / b->n) : 0u);
        say("/");
        say_u(b->n);
        say("@");
        say_u(b->max_tick);
    }
    uint32_t over = 0;
    for (int c = 0; c < BUDGET_CLASSES; c++) {
        over += vp_mcu_budget.c[c].over;
    }
    say_kv("over5000", over);
    say_kv("stack", mcu_stack_high_water());
    say_kv("stack_size", mcu_stack_size());
    say_kv("rx_rejected", vp_rx_stats_rejected(&fw->rx));
    say_kv("stale_ticks", (uint32_t)host.stale_ticks);
    say_kv("reasks", (uint32_t)host.reasks);
    say_kv("damaged_syncs", (uint32_t)host.damaged_syncs);
    say_kv("rx_overflow", (uint32_t)host.rx_overflow + link_uart.rx_overflow);
    say_kv("tx_fail", tx_fail);
    say_kv("tx_dropped", fw->tx_dropped);
    say("\n");
#ifdef VP_MCU_PROFILE
    for (int k = 0; k < PROF_N; k++) {
        const prof_entry_t *e = &vp_mcu_prof[k];
        say("vp-mcu: profile ");
        say(e->name);
        say_kv("calls", e->calls);
        say_kv("mean", e->calls ? (uint32_t)(e->sum / e->calls) : 0u);
        say_kv("max", e->max);
        say_kv("per_step", host.steps ? (uint32_t)(e->sum / host.steps) : 0u);
        say("\n");
    }
#endif
}

static void transmit(const vp_can_frame_t *tx, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (hal_can_send(bus, &tx[i]) != HAL_OK) {
            tx_fail++;
        }
    }
    if (bus == &slc.can) {
        mcu_uart_flush(&link_uart);
    }
}

static int recv_cb(void *ctx, vp_can_frame_t *f)
{
    return hal_can_recv(ctx, f, 0) == HAL_RECV_FRAME ? 1 : 0; /* fwhost_gather's convention */
}

/* the drives to zero torque from the fault handler: one TORQUE frame with the drives
 * disabled, answering the next SYNC; the plant's drive watchdog stops them anyway when
 * TORQUE frames stop coming */
void mcu_fault_hook(const mcu_fault_record_t *r)
{
    vp_torque_t t;
    memset(&t, 0, sizeof t);
    t.counter = (uint8_t)((host.fw.sync_counter + 1u) & 0x0Fu);
    vp_can_frame_t f;
    if (host.fw.legacy) {
        vp_encode_torque(&t, &f);
    } else { /* sealed for this boot and the plant's epoch, or the plant would not take it */
        vp_encode_torque_fv(&t, host.fw.fv.token, host.fw.plant_token, &f);
    }
    if (bus) {
        (void)hal_can_send(bus, &f);
    }
    mcu_uart_drain(&link_uart);
    say("vp-mcu: FAULT");
    say_kv("kind", r->kind);
    say_kv("pc", r->pc);
    say_kv("cfsr", r->cfsr);
    say(": drives disabled, waiting for the watchdog reset\n");
    mcu_uart_drain(&con);
}

static void boot_banner(bool wd_reset)
{
    static const char *const src[] = {"HSE+PLL", "HSI (crystal or PLL timed out)",
                                      "emulated (no RCC)"};
    say("vp-mcu: boot, clock ");
    say(src[clk.src]);
    say_kv("sysclk_hz", clk.sysclk_hz);
    say_kv("pclk1_hz", clk.pclk1_hz);
    say_kv("budget_overhead", vp_mcu_budget.overhead);
    if (wd_reset) {
        say(" reset=watchdog");
    }
    if (mcu_fault_record.magic == MCU_FAULT_MAGIC) {
        say_kv("last_fault_kind", mcu_fault_record.kind);
        say_kv("last_fault_pc", mcu_fault_record.pc);
    }
    say("\n");
}

static void open_bus(void)
{
    const bxcan_cfg_t cfg = {.pclk_hz = clk.pclk1_hz, .bitrate = 1000000u};
    STM32_RCC->APB1ENR |= RCC_APB1ENR_CAN1;
    STM32_RCC->AHB1ENR |= RCC_AHB1ENR_GPIOB;
    stm32_gpio_t *g = STM32_GPIOB; /* PB8 RX, PB9 TX: AF9 */
    g->MODER = (g->MODER & ~(0xFu << 16)) | (0xAu << 16);
    g->AFR[1] = (g->AFR[1] & ~0xFFu) | 0x99u;
    const hal_slcan_io_t io = {link_getc, link_write, &link_uart};
    hal_slcan_port_init(&slc, &io, "slcan", false);
    if (bxcan_open(&can1, STM32_CAN1, &cfg) == 0 &&
        hal_can_set_filters(&can1.can, vp_mcu_rx_filters, VP_MCU_RX_FILTERS) == 0) {
        mcu_irq_enable(IRQ_CAN1_RX0, 0x10u);
        mcu_irq_enable(IRQ_CAN1_TX, 0x10u);
        mcu_irq_enable(IRQ_CAN1_SCE, 0x10u);
        bus = &can1.can;
        say("vp-mcu: bxCAN CAN1 at 1 Mbit/s\n");
        return;
    }
    bus = &slc.can;
    say("vp-mcu: bxCAN: ");
    say(can1.can.err);
    say("; CAN frames over slcan on USART1\n");
}

/* the frames queued now, through fwhost (stale ticks dropped, as vp-fw does); true when the
 * core stepped */
static bool work_frames(vp_can_frame_t *b, size_t nb)
{
    const uint64_t steps = host.steps;
    vp_can_frame_t tx[FWHOST_TX_MAX];
    for (size_t i = 0; i < nb; i++) {
        const size_t n = fwhost_on_frame(&host, &b[i], tx, FWHOST_TX_MAX);
        transmit(tx, n);
    }
    return host.steps != steps;
}

static void on_state_change(uint8_t *last)
{
    if (host.fw.state == *last) {
        return;
    }
    *last = host.fw.state;
    say("vp-mcu: state ");
    say(vp_state_str(host.fw.state));
    say_kv("tick", host.fw.ticks);
    say("\n");
}

static void control_loop(void)
{
    static vp_can_frame_t b[BATCH];
    const bool emu = clk.src == MCU_CLOCK_EMULATED;
    const uint32_t idle_ms = emu ? EMULATED_WAIT_MS : IDLE_MS;
    const uint32_t enc_wait_ms = emu ? EMULATED_WAIT_MS : ENC_WAIT_MS;
    uint32_t t_rx = mcu_ms(), t_open = 0;
    uint32_t closes = 0, last_report = 0;
    uint8_t last_state = host.fw.state;
    for (;;) {
        const uint32_t now = mcu_ms();
        const bool was_open = host.tick_open;
        const size_t nb = fwhost_gather(&host, b, BATCH, 0, recv_cb, bus);
        bool stepped = false;
        if (nb > 0) {
            t_rx = now;
            stepped = work_frames(b, nb);
            if (host.tick_open && (!was_open || stepped)) {
                t_open = now;
            }
        } else if (host.tick_open) {
            if (now - t_open >= (host.lockstep ? enc_wait_ms : 2u)) {
                vp_can_frame_t tx[FWHOST_TX_MAX];
                transmit(tx, fwhost_close_tick(&host, tx, FWHOST_TX_MAX));
                stepped = true;
            }
        } else if (now - t_rx >= idle_ms) {
            vp_can_frame_t tx[FWHOST_TX_MAX];
            const uint64_t steps = host.steps;
            transmit(tx, fwhost_on_idle(&host, (uint64_t)(now - t_rx) * 1000u, tx, FWHOST_TX_MAX));
            stepped = host.steps != steps;
            t_rx = now;
        }
        if (stepped || !host.seen_sync) {
            mcu_iwdg_feed();
        }
        if (bus == &can1.can) {
            bxcan_poll(&can1, now);
        }
        on_state_change(&last_state);
        if (host.steps - last_report >= REPORT_STEPS) {
            last_report = (uint32_t)host.steps;
            report("report");
        }
        if (slc.closes != closes) {
            closes = slc.closes; /* the host closed the slcan channel: a summary */
            report("summary");
        }
        mcu_uart_flush(&link_uart);
        mcu_uart_flush(&con);
        if (!mcu_uart_rx_pending(&link_uart) && can1.rx_head == can1.rx_tail) {
#ifndef VP_MCU_NO_WFI
            mcu_wait_for_interrupt(); /* the next byte, frame or the 1 ms tick */
#endif
        }
    }
}

int main(void)
{
    mcu_clock_init(&clk);
    mcu_tick_init(clk.sysclk_hz);
    mcu_cycles_init();
    const bool wd_reset = mcu_reset_by_watchdog();
    mcu_iwdg_start(WATCHDOG_MS);
    budget_init();
    mcu_uart_init(&con, STM32_USART2, clk.pclk1_hz, 115200u, IRQ_USART2);
    mcu_uart_init(&link_uart, STM32_USART1, clk.pclk2_hz, 2000000u, IRQ_USART1);
    boot_banner(wd_reset);
    open_bus();
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    if (vp_fw_params_check(&p, NULL) != 0 || fwhost_init(&host, &p) != 0) {
        say("vp-mcu: default parameters refused\n");
        mcu_uart_drain(&con);
        mcu_fault(MCU_FAULT_USAGE, 0u);
    }
    say("vp-mcu: controller ready, stepping on SYNC\n");
    mcu_uart_flush(&con);
    control_loop();
    return 0;
}
