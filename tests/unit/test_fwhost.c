/*
 * fwhost: when the core steps, and what it steps on. Above all the stale-tick rule: a host
 * behind its receive queue works only the newest tick. Without it, an answer 16 ticks late
 * carries the counter of the plant's current SYNC (4 bits) and is applied as fresh -- a
 * silent 16 ms loop delay, seen over vcan after a controller restart as a limit cycle at the
 * torque limits with no lock. The closed-loop case below reproduces that (plant node + host
 * + core in process) and shows the rule removing it.
 */
#include "fwhost.h"
#include "vp/pnode.h"
#include "vp/prun.h"

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

static fwhost_t h;

static vp_can_frame_t sync_frame(uint8_t counter)
{
    vp_sync_t s = {counter & 0x0Fu, VP_SYNC_F_LOCKSTEP};
    vp_can_frame_t f;
    vp_encode_sync(&s, &f);
    return f;
}

/* a real-time plant's SYNC: no lockstep flag */
static vp_can_frame_t rt_sync_frame(uint8_t counter)
{
    vp_sync_t s = {counter & 0x0Fu, 0};
    vp_can_frame_t f;
    vp_encode_sync(&s, &f);
    return f;
}

static vp_can_frame_t enc_frame(uint8_t counter, uint32_t c2, uint32_t c3)
{
    vp_enc_t e;
    memset(&e, 0, sizeof e);
    e.count[0] = c2;
    e.count[1] = c3;
    e.counter = counter & 0x0Fu;
    vp_can_frame_t f;
    vp_encode_enc(&e, &f);
    return f;
}

static vp_can_frame_t cmd_frame(uint8_t cmd, uint8_t counter)
{
    vp_cmd_t c;
    memset(&c, 0, sizeof c);
    c.cmd = cmd;
    c.flags = VP_CMD_F_OMEGA | VP_CMD_F_GAMMA;
    c.omega_crads = 9425;
    c.counter = counter;
    vp_can_frame_t f;
    vp_encode_cmd_fv(&c, &h.fw.fv, &f); /* sealed with the controller's freshness value */
    return f;
}

/* feeds b[0..n) as one queued batch; returns the TORQUE counter of the last step, or -1 */
static int feed(vp_can_frame_t *b, size_t n, unsigned *steps)
{
    n = fwhost_drop_stale(&h, b, n);
    int tq = -1;
    for (size_t i = 0; i < n; i++) {
        vp_can_frame_t tx[FWHOST_TX_MAX];
        size_t m = fwhost_on_frame(&h, &b[i], tx, FWHOST_TX_MAX);
        if (m > 0 && steps) {
            (*steps)++;
        }
        for (size_t k = 0; k < m; k++) {
            vp_torque_t t;
            if (vp_decode_torque_fv(&tx[k], h.fw.fv.token, h.fw.plant_token, &t) == VP_OK) {
                tq = t.counter;
            }
        }
    }
    return tq;
}

static void init_host(void)
{
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    assert_int_equal(fwhost_init(&h, &p), 0);
}

/* one tick per batch, or a tick split over two batches: nothing is dropped */
static void test_normal_ticks_kept(void **s)
{
    (void)s;
    init_host();
    unsigned steps = 0;
    for (uint8_t k = 0; k < 40; k++) {
        vp_can_frame_t b[2] = {sync_frame(k), enc_frame(k, 1000u + k, 2000u + k)};
        int tq;
        if (k % 2) { /* SYNC alone, then its ENC */
            assert_int_equal(feed(b, 1, &steps), -1);
            tq = feed(&b[1], 1, &steps);
        } else {
            tq = feed(b, 2, &steps);
        }
        assert_int_equal(tq, k & 0x0F); /* every tick answered, with its own counter */
    }
    assert_int_equal(steps, 40);
    assert_int_equal(h.stale_ticks, 0);
    assert_int_equal(h.stale_frames, 0);
    assert_int_equal(h.now_us, 39u * 1000u);
}

/* lockstep re-asks (the plant sent a tick's burst again): a copy of the worked tick is answered
 * with the same TORQUE and not worked again; a copy queued behind its original (the controller
 * was slow) is dropped; a copy of the open tick brings the ENC the first burst lost; a SYNC 16
 * ticks on, the same bytes as an older one, is a new tick */
static void test_reask_copies(void **s)
{
    (void)s;
    init_host();
    unsigned steps = 0;
    for (uint8_t k = 0; k < 5; k++) {
        vp_can_frame_t b[2] = {sync_frame(k), enc_frame(k, 1000u + k, 2000u + k)};
        assert_int_equal(feed(b, 2, &steps), k);
    }
    assert_int_equal(steps, 5);
    /* the answer to tick 4 was lost: its burst again, in one batch and split */
    vp_can_frame_t c[2] = {sync_frame(4), enc_frame(4, 1004u, 2004u)};
    assert_int_equal(feed(c, 2, &steps), 4);
    assert_int_equal(steps, 6);   /* an answer sent, */
    assert_int_equal(h.steps, 5); /* not a step */
    assert_int_equal(h.reasks, 1);
    assert_int_equal(feed(&c[0], 1, &steps), 4);
    assert_int_equal(feed(&c[1], 1, &steps), -1); /* the copy's ENC: dropped */
    assert_int_equal(h.steps, 5);
    assert_int_equal(h.reasks, 2);
    /* tick 5 and its copy queued together: one step */
    vp_can_frame_t d[4] = {sync_frame(5), enc_frame(5, 1005u, 2005u), sync_frame(5),
                           enc_frame(5, 1005u, 2005u)};
    assert_int_equal(feed(d, 4, &steps), 5);
    assert_int_equal(h.steps, 6);
    assert_int_equal(h.stale_ticks, 0);
    /* tick 6: its ENC lost, then the copy */
    vp_can_frame_t e[2] = {sync_frame(6), enc_frame(6, 1006u, 2006u)};
    assert_int_equal(feed(&e[0], 1, &steps), -1);
    assert_int_equal(feed(e, 2, &steps), 6);
    assert_int_equal(h.steps, 7);
    assert_int_equal(h.ticks_without_enc, 0);
    assert_int_equal(h.stale_ticks, 0);
    assert_int_equal(h.now_us, 6u * 1000u);
    /* ticks 7..22 then 23 (= 7 mod 16) in one backlog: the newest worked, not taken for a copy */
    vp_can_frame_t g[34];
    for (size_t i = 0; i < 17u; i++) {
        const uint8_t k = (uint8_t)(7u + i);
        g[2u * i] = sync_frame(k);
        g[2u * i + 1u] = enc_frame(k, 1000u + k, 2000u + k);
    }
    assert_int_equal(feed(g, 34, &steps), 23 & 0x0F);
    assert_int_equal(h.now_us, 23u * 1000u);
    assert_int_equal(h.stale_ticks, 16);
    assert_int_equal(h.reasks, 2);
    /* a plant restarted (its boot-up heartbeat), its first SYNC with the bytes of the old one's
     * last: a new tick for the core (which may reject the repeated counter), not a copy --
     * in one batch and frame by frame */
    const uint64_t worked = h.steps, repeats = h.repeat_frames;
    vp_can_frame_t hb = {.id = VP_ID_HB(VP_NODE_PLANT), .dlc = 1, .data = {VP_NMT_BOOTUP}};
    vp_can_frame_t r[3] = {hb, sync_frame(23), enc_frame(23, 5u, 6u)};
    (void)feed(r, 3, NULL);
    assert_int_equal(h.steps, worked + 1u); /* the core stepped on it */
    (void)feed(&r[0], 1, NULL);
    (void)feed(&r[1], 1, NULL);
    (void)feed(&r[2], 1, NULL);
    assert_int_equal(h.steps, worked + 2u);
    assert_int_equal(h.reasks, 2);
    assert_int_equal(h.repeat_frames, repeats);
}

/* a backlog of 20 ticks with a START in the middle: one step, on the newest tick, with the
 * START; the clock counts all 20 */
static void test_backlog_newest_tick_only(void **s)
{
    (void)s;
    init_host();
    vp_can_frame_t b0[2] = {sync_frame(0), enc_frame(0, 5000u, 5000u)};
    assert_int_equal(feed(b0, 2, NULL), 0);
    assert_int_equal(h.fw.state, VP_ST_IDLE);
    vp_can_frame_t b[41];
    size_t n = 0;
    for (uint8_t k = 1; k <= 20; k++) {
        b[n++] = sync_frame(k);
        b[n++] = enc_frame(k, 5000u, 5000u);
        if (k == 7) {
            b[n++] = cmd_frame(VP_CMD_START, 1);
        }
    }
    unsigned steps = 0;
    assert_int_equal(feed(b, n, &steps), 20 & 0x0F);
    assert_int_equal(steps, 1);
    assert_int_equal(h.stale_ticks, 19);
    assert_int_equal(h.stale_frames, 37); /* SYNC 19 goes to the core ahead of SYNC 20 */
    assert_int_equal(h.now_us, 20u * 1000u);
    assert_int_equal(h.fw.state, VP_ST_SPINUP); /* the CMD was not lost */
}

/* an open tick whose ENC comes only behind the next SYNC: that tick is dropped, the newer one
 * is worked */
static void test_open_tick_dropped_behind_newer(void **s)
{
    (void)s;
    init_host();
    vp_can_frame_t b0[2] = {sync_frame(3), enc_frame(3, 10u, 20u)};
    assert_int_equal(feed(b0, 2, NULL), 3);
    vp_can_frame_t b1[1] = {sync_frame(4)};
    assert_int_equal(feed(b1, 1, NULL), -1); /* tick 4 open */
    vp_can_frame_t b2[3] = {enc_frame(4, 11u, 21u), sync_frame(5), enc_frame(5, 12u, 22u)};
    unsigned steps = 0;
    assert_int_equal(feed(b2, 3, &steps), 5);
    assert_int_equal(steps, 1);
    assert_int_equal(h.stale_ticks, 1);
    assert_int_equal(h.stale_frames, 1); /* ENC 4; SYNC 4 goes to the core ahead of SYNC 5 */
    assert_int_equal(h.ticks_without_enc, 0);
    /* a SYNC after a lost ENC (no sensor frame before it in the batch): the open tick still
     * runs without its ENC, as before */
    vp_can_frame_t b3[1] = {sync_frame(6)};
    feed(b3, 1, NULL);
    vp_can_frame_t b4[1] = {sync_frame(7)};
    steps = 0;
    feed(b4, 1, &steps);
    assert_int_equal(steps, 1);
    assert_int_equal(h.ticks_without_enc, 1);
    assert_int_equal(h.stale_ticks, 1);
}

/* damaged frames in a backlog are not "stale": they reach the core and are counted there (a
 * corrupted burst must still trip the E2E supervision) */
static void test_damaged_frames_not_dropped(void **s)
{
    (void)s;
    init_host();
    vp_can_frame_t b0[2] = {sync_frame(0), enc_frame(0, 9u, 9u)};
    assert_int_equal(feed(b0, 2, NULL), 0);
    unsigned crc0 = h.fw.rx.bad_crc;
    vp_can_frame_t bad = enc_frame(1, 9u, 9u);
    bad.data[0] ^= 0x5Au; /* CRC no longer matches */
    vp_can_frame_t b[6] = {sync_frame(1),        bad,           bad,
                           enc_frame(1, 9u, 9u), sync_frame(2), enc_frame(2, 9u, 9u)};
    size_t n = fwhost_drop_stale(&h, b, 6);
    assert_int_equal(n, 4); /* bad, bad, SYNC 2, ENC 2 */
    assert_int_equal(h.stale_ticks, 1);
    int tq = -1;
    for (size_t i = 0; i < n; i++) {
        vp_can_frame_t tx[FWHOST_TX_MAX];
        size_t m = fwhost_on_frame(&h, &b[i], tx, FWHOST_TX_MAX);
        for (size_t j = 0; j < m; j++) {
            vp_torque_t t;
            if (vp_decode_torque_fv(&tx[j], h.fw.fv.token, h.fw.plant_token, &t) == VP_OK) {
                tq = t.counter;
            }
        }
    }
    assert_int_equal(tq, 2);
    assert_int_equal(h.fw.rx.bad_crc - crc0, 2);
}

/* a SYNC that came damaged (its CRC fails) paces nothing: its counter and lockstep bits may be
 * the damaged ones. Before, one moved the host's clock by up to 15 ticks, and one with the
 * lockstep bit lost switched the host to real time, where the plant's next pause became
 * simulated time (SYNC_TIMEOUT). The core counts the damaged frame; its tick stays unworked
 * (no sensor frame is taken without its SYNC) until the plant's re-ask brings it again, frame
 * by frame or in a batch. Own timer: a damaged SYNC does not set the lockstep flag either. */
static vp_can_frame_t damaged_sync(uint8_t counter)
{
    vp_can_frame_t f = sync_frame(counter);
    f.data[0] ^= 0x2Bu; /* counter +11 and the lockstep flag lost, as received */
    return f;
}

static void test_damaged_sync(void **s)
{
    /* only an intact SYNC trims the own timer (vp_fw_loop) or sets the clock */
    vp_can_frame_t good = sync_frame(4), bad = damaged_sync(4), enc = enc_frame(4, 1u, 2u);
    assert_true(fwhost_sync_intact(&good));
    assert_false(fwhost_sync_intact(&bad));
    assert_false(fwhost_sync_intact(&enc));
    (void)s;
    init_host();
    for (uint8_t k = 0; k < 4; k++) {
        vp_can_frame_t b[2] = {sync_frame(k), enc_frame(k, 1000u + k, 2000u + k)};
        assert_int_equal(feed(b, 2, NULL), k);
    }
    const unsigned crc0 = h.fw.rx.bad_crc;
    const uint64_t worked = h.steps;
    vp_can_frame_t t4[2] = {damaged_sync(4), enc_frame(4, 1004u, 2004u)};
    assert_int_equal(feed(&t4[0], 1, NULL), -1);
    assert_int_equal(feed(&t4[1], 1, NULL), -1); /* no tick open: not worked */
    assert_true(h.lockstep);
    assert_int_equal(h.now_us, 3000u);
    assert_int_equal(h.steps, worked);
    vp_can_frame_t tx[FWHOST_TX_MAX];
    for (int i = 0; i < 10; i++) { /* the plant waits 1 s for the answer: not time */
        assert_int_equal(fwhost_on_idle(&h, 100000u, tx, FWHOST_TX_MAX), 0);
    }
    assert_int_equal(h.now_us, 3000u);
    /* the re-ask: the same burst, intact now, is tick 4 */
    vp_can_frame_t c4[2] = {sync_frame(4), enc_frame(4, 1004u, 2004u)};
    assert_int_equal(feed(&c4[0], 1, NULL), -1);
    assert_int_equal(feed(&c4[1], 1, NULL), 4);
    assert_int_equal(h.now_us, 4000u);
    assert_int_equal(h.steps, worked + 1u);
    assert_int_equal(h.fw.rx.bad_crc - crc0, 1); /* the core saw it at the step */
    /* in one batch: a damaged SYNC 5 and its ENC, then the re-ask */
    vp_can_frame_t b5[4] = {damaged_sync(5), enc_frame(5, 1005u, 2005u), sync_frame(5),
                            enc_frame(5, 1005u, 2005u)};
    assert_int_equal(feed(b5, 4, NULL), 5);
    assert_int_equal(h.now_us, 5000u);
    assert_int_equal(h.steps, worked + 2u);
    assert_int_equal(h.stale_ticks, 0);
    assert_int_equal(h.reasks, 0); /* a tick worked once, not a copy */
    assert_int_equal(h.fw.rx.bad_crc - crc0, 2);
    assert_int_equal(h.damaged_syncs, 2);
    /* a re-ask answered (the rest of the copy is dropped), then tick 6 with its SYNC damaged: a
     * new burst, the plant's heartbeat behind it is no copy's rest */
    vp_can_frame_t c5[2] = {sync_frame(5), enc_frame(5, 1005u, 2005u)};
    assert_int_equal(feed(c5, 2, NULL), 5);
    assert_int_equal(h.reasks, 1);
    const uint64_t repeats = h.repeat_frames;
    vp_can_frame_t hb = {.id = VP_ID_HB(VP_NODE_PLANT), .dlc = 1, .data = {VP_NMT_OPERATIONAL}};
    vp_can_frame_t t6[3] = {damaged_sync(6), hb, enc_frame(6, 1006u, 2006u)};
    for (size_t i = 0; i < 3; i++) {
        assert_int_equal(feed(&t6[i], 1, NULL), -1);
    }
    assert_int_equal(h.repeat_frames, repeats);
    /* a link that damages every SYNC is not waited out: after FWHOST_DAMAGED_RUN_MAX in a row
     * its ticks are worked, time moves one period each, and the core's supervision faults */
    const uint64_t t_run = h.now_us, steps_run = h.steps;
    for (uint8_t k = 7; k < 7u + 40u; k++) {
        vp_can_frame_t b[2] = {damaged_sync(k), enc_frame(k, 1000u + k, 2000u + k)};
        (void)feed(b, 2, NULL);
    }
    /* tick 6 and the next 15 wait (16 in a row), the 24 after are worked */
    assert_int_equal(h.steps - steps_run, 40u + 1u - FWHOST_DAMAGED_RUN_MAX);
    assert_int_equal(h.now_us - t_run, (40u + 1u - FWHOST_DAMAGED_RUN_MAX) * 1000u);
    assert_true(h.lockstep);
    assert_int_equal(h.fw.state, VP_ST_FAULT);
    assert_int_equal(h.fw.fault, VP_FLT_SYNC_TIMEOUT); /* no intact SYNC for 10 ms */
    /* outside lockstep a damaged SYNC is a tick of unknown content: it closes an open tick (its
     * ENC lost), time moves one period, and the ENC behind it steps the core */
    init_host();
    vp_can_frame_t r0[2] = {rt_sync_frame(0), enc_frame(0, 100u, 100u)};
    assert_int_equal(feed(r0, 2, NULL), 0);
    vp_can_frame_t r1 = rt_sync_frame(1);
    (void)feed(&r1, 1, NULL); /* tick 1 open, its ENC lost */
    vp_can_frame_t d2 = r1;
    d2.data[0] ^= 0x03u; /* damaged: counter 2, as it happens, but the CRC fails */
    assert_int_equal(feed(&d2, 1, NULL), 1); /* tick 1 closed and answered */
    assert_int_equal(h.ticks_without_enc, 1);
    assert_int_equal(h.now_us, 2000u);
    vp_can_frame_t e2 = enc_frame(2, 100u, 100u);
    const uint64_t steps_rt = h.steps;
    (void)feed(&e2, 1, NULL);
    assert_int_equal(h.steps, steps_rt + 1u);
    assert_false(h.lockstep);
    assert_int_equal(h.fw.fault, VP_FLT_NONE);
    /* own timer: the lockstep bit of a damaged SYNC is not taken */
    init_host();
    vp_can_frame_t f = rt_sync_frame(0);
    fwhost_timer_rx(&h, &f);
    assert_true(h.seen_sync);
    assert_false(h.lockstep);
    f.data[0] |= VP_SYNC_F_LOCKSTEP; /* the bit flipped on the way: the CRC fails */
    fwhost_timer_rx(&h, &f);
    assert_false(h.lockstep);
}

/* 16 ticks dropped: the kept SYNC has the counter of the last one the core saw. Handed over
 * alone it was rejected as a repeat (no answer, then SYNC_TIMEOUT); with the newest dropped
 * SYNC ahead of it the core sees consecutive ticks */
static void test_drop_multiple_of_16(void **s)
{
    (void)s;
    for (unsigned gap = 15; gap <= 33; gap++) {
        init_host();
        uint8_t k = 0;
        for (; k < 6; k++) {
            vp_can_frame_t b0[2] = {sync_frame(k), enc_frame(k, 100u, 100u)};
            assert_int_equal(feed(b0, 2, NULL), k);
        }
        vp_can_frame_t b[2 * 40];
        size_t n = 0;
        for (unsigned j = 0; j < gap; j++, k++) {
            b[n++] = sync_frame(k);
            b[n++] = enc_frame(k, 100u, 100u);
        }
        assert_int_equal(feed(b, n, NULL), (k - 1) & 0x0F);
        for (unsigned j = 0; j < 30; j++, k++) {
            vp_can_frame_t b1[2] = {sync_frame(k), enc_frame(k, 100u, 100u)};
            assert_int_equal(feed(b1, 2, NULL), k & 0x0F);
        }
        assert_int_equal(h.fw.state, VP_ST_IDLE);
        assert_int_equal(h.fw.fault, VP_FLT_NONE);
        assert_int_equal(h.stale_ticks, gap - 1u);
        assert_int_equal(h.now_us, (uint64_t)(k - 1u) * 1000u);
    }
}

/* a backlog longer than the batch: fwhost_gather compacts whenever the batch is full and ends on
 * the newest tick */
static vp_can_frame_t gq[400];
static size_t gq_n, gq_pos;
static int gq_recv(void *ctx, vp_can_frame_t *f)
{
    (void)ctx;
    if (gq_pos >= gq_n) {
        return 0;
    }
    *f = gq[gq_pos++];
    return 1;
}

static void test_gather_long_backlog(void **s)
{
    (void)s;
    init_host();
    vp_can_frame_t b0[2] = {sync_frame(0), enc_frame(0, 7u, 7u)};
    assert_int_equal(feed(b0, 2, NULL), 0);
    gq_n = gq_pos = 0;
    for (uint8_t k = 1; k <= 130; k++) { /* 3 frames a tick, 390 frames */
        gq[gq_n++] = sync_frame(k);
        if (k == 50) {
            gq[gq_n++] = cmd_frame(VP_CMD_START, 1);
        } else {
            gq[gq_n++] = enc_frame(k, 7u, 7u); /* (tick 50 without ENC) */
        }
        gq[gq_n++] = enc_frame(k, 7u, 7u);
    }
    vp_can_frame_t b[16];
    gq_recv(NULL, &b[0]);
    size_t n = fwhost_gather(&h, b, 16, 1, gq_recv, NULL);
    assert_int_equal(gq_pos, gq_n); /* everything read */
    unsigned steps = 0;
    int tq = -1;
    for (size_t i = 0; i < n; i++) {
        vp_can_frame_t tx[FWHOST_TX_MAX];
        size_t m = fwhost_on_frame(&h, &b[i], tx, FWHOST_TX_MAX);
        steps += m > 0;
        for (size_t j = 0; j < m; j++) {
            vp_torque_t t;
            if (vp_decode_torque_fv(&tx[j], h.fw.fv.token, h.fw.plant_token, &t) == VP_OK) {
                tq = t.counter;
            }
        }
    }
    assert_int_equal(steps, 1);
    assert_int_equal(tq, 130 & 0x0F); /* answered: the newest tick only */
    assert_int_equal(h.stale_ticks, 129);
    assert_int_equal(h.now_us, 130u * 1000u);
    assert_int_equal(h.fw.state, VP_ST_SPINUP); /* the START in the backlog was kept */
}

/* ---- closed loop: the plant runs on while the controller (re)starts ------------------------ */

static vp_pnode_t pn;
static vp_prun_t run;

/* The wire as this test sees it, a hal_can_t: what the plant sends queues for the controller
 * (its socket), what the controller answers queues for the plant. The controller is the
 * runner's peer inside recv: when the plant waits and the controller is up with frames queued,
 * it wakes up once and works them (drop: the stale-tick rule over everything queued, as vp-fw;
 * otherwise one tick per wake-up, as a host that reads tick by tick). A wait with nothing to
 * receive passes the timeout on the test's clock. */
#define QFR ((size_t)256 * VP_PNODE_TX_MAX)
#define OUTQ ((size_t)4 * FWHOST_TX_MAX)
static struct {
    vp_can_frame_t in[QFR]; /* plant -> controller, [in_tail, in_head) */
    size_t in_head, in_tail;
    vp_can_frame_t out[OUTQ]; /* controller -> plant */
    size_t out_head, out_tail;
    unsigned late, start_tick;
    int drop, started;
    uint64_t now_ns;
} wire;

static int wire_recv_in(void *ctx, vp_can_frame_t *f)
{
    (void)ctx;
    if (wire.in_tail >= wire.in_head) {
        return 0;
    }
    *f = wire.in[wire.in_tail++ % QFR];
    return 1;
}

/* the controller wakes up: a batch from its queue, its answers to the plant's queue */
static void controller_wakeup(void)
{
    vp_can_frame_t b[QFR + 1];
    size_t n = 0;
    if (pn.tick >= wire.start_tick && !wire.started) {
        b[n++] = cmd_frame(VP_CMD_START, 1);
        wire.started = 1;
    }
    if (wire.drop) { /* as vp-fw: batches of 64 frames, compacted until the queue is empty */
        if (n == 0) {
            wire_recv_in(NULL, &b[n++]);
        }
        n = fwhost_gather(&h, b, 64, n, wire_recv_in, NULL);
    } else { /* one tick: its frames up to its ENC */
        while (wire_recv_in(NULL, &b[n]) == 1) {
            if (vp_id_is_enc(b[n++].id)) {
                break;
            }
        }
    }
    for (size_t i = 0; i < n; i++) {
        vp_can_frame_t tx[FWHOST_TX_MAX];
        size_t m = fwhost_on_frame(&h, &b[i], tx, FWHOST_TX_MAX);
        for (size_t k = 0; k < m; k++) {
            assert_true(wire.out_head - wire.out_tail < OUTQ);
            wire.out[wire.out_head++ % (OUTQ)] = tx[k];
        }
    }
}

static int wire_send(hal_can_t *c, const vp_can_frame_t *f)
{
    assert_true(wire.in_head - wire.in_tail < QFR);
    wire.in[wire.in_head++ % QFR] = *f;
    c->cnt.tx_frames++;
    return 0;
}

static int wire_recv(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us)
{
    (void)c;
    if (wire.out_tail == wire.out_head && pn.tick >= wire.late && wire.in_tail < wire.in_head) {
        controller_wakeup();
    }
    if (wire.out_tail < wire.out_head) {
        *f = wire.out[wire.out_tail++ % (OUTQ)];
        return 1;
    }
    wire.now_ns += (uint64_t)(timeout_us > 0 ? timeout_us : 0) * 1000u;
    return 0;
}

static const struct hal_can_ops wire_ops = {wire_send, NULL, wire_recv, NULL, NULL, NULL};

static uint64_t wire_now(void *ctx)
{
    (void)ctx;
    return wire.now_ns;
}

static int64_t wire_sleep(void *ctx, uint64_t deadline)
{
    (void)ctx;
    if (deadline > wire.now_ns) {
        wire.now_ns = deadline;
    }
    return 0;
}

static int locked(void *ctx)
{
    (void)ctx;
    return wire.started && h.fw.state == VP_ST_LOCKED;
}

/* The plant (lockstep through its runner: it waits for the TORQUE whose counter matches its
 * SYNC) finds the controller dead (silent for the peer timeout on the test's clock) and runs on
 * alone, degraded, while it is down, `late` ticks; then the controller is up with those ticks
 * queued for it. drop: the host applies the stale-tick rule to everything
 * queued; otherwise it works the queue one tick per wake-up. The late start is 100 ticks (about
 * 300 frames: several 64-frame batches) or 5. Returns 1 when LOCKED within 4 s of START. */
static int restart_run(unsigned late, int drop)
{
    vp_params_t p;
    vp_params_default(&p);
    p.drive_mode = VP_DRIVE_TORQUE;
    vp_pnode_cfg_t cfg;
    vp_pnode_cfg_default(&cfg);
    cfg.lockstep = true;
    char err[128];
    assert_int_equal(vp_pnode_init(&pn, &p, &cfg, err, sizeof err), 0);
    init_host();
    memset(&wire, 0, sizeof wire);
    wire.late = late;
    wire.drop = drop;
    wire.start_tick = late + 200u;
    hal_can_t can;
    memset(&can, 0, sizeof can);
    can.ops = &wire_ops;
    can.fd = -1;
    const vp_prun_env_t env = {wire_now, wire_sleep, locked, NULL, NULL, NULL};
    vp_prun_init(&run, &pn, &can, NULL, &env);
    assert_int_equal(vp_prun_run(&run, wire.start_tick + 4000u, NULL, NULL), 0);
    const char *how = drop ? "stale ticks dropped" : "queue worked tick by tick";
    if (locked(NULL)) {
        printf("  late %u, %s: LOCKED %.2f s after START (plant: %u stale answers)\n", late, how,
               (double)(pn.tick - wire.start_tick) * 1e-3, pn.rx.stale);
        return 1;
    }
    printf("  late %u, %s: no lock in 4 s (plant: %u stale answers; controller %s, speeds %.1f "
           "%.1f rad/s, torques %.1f %.1f N m)\n",
           late, how, pn.rx.stale, vp_state_str(h.fw.state), (double)h.fw.omega[0],
           (double)h.fw.omega[1], (double)h.fw.tau[0], (double)h.fw.tau[1]);
    return 0;
}

static void test_restart_behind_the_plant(void **s)
{
    (void)s;
    /* 20 ticks behind at start: with the rule it answers the current SYNC from the first
     * batch on and locks; without it it catches up only to 16 ticks behind (4 stale answers
     * rejected, then the counters alias), every answer applied 16 ms late: no lock */
    assert_int_equal(restart_run(20, 1), 1);
    assert_int_equal(h.stale_ticks, 20);
    assert_int_equal(restart_run(100, 1), 1); /* longer than a batch */
    assert_int_equal(h.stale_ticks, 100);
    assert_int_equal(restart_run(20, 0), 0);
    assert_int_equal(pn.rx.stale, 4);
    /* a short backlog is caught up either way */
    assert_int_equal(restart_run(5, 1), 1);
}

/* ---- silence and the own timer ------------------------------------------------------------ */

/* lockstep: a silent plant is waited for -- no step, no simulated time -- until it has been
 * silent for the peer timeout; then it is lost: the whole silence becomes time, the core faults
 * (SYNC_TIMEOUT, drives off), the host is told; the next SYNC brings it back */
static void test_lockstep_silence_is_not_time(void **s)
{
    (void)s;
    init_host();
    vp_can_frame_t b0[2] = {sync_frame(0), enc_frame(0, 100u, 100u)};
    assert_int_equal(feed(b0, 2, NULL), 0);
    assert_true(h.lockstep);
    vp_can_frame_t tx[FWHOST_TX_MAX];
    for (int i = 0; i < 24; i++) { /* 4.8 s of silence */
        assert_int_equal(fwhost_on_idle(&h, 200000u, tx, FWHOST_TX_MAX), 0);
    }
    assert_int_equal(h.now_us, 0);
    assert_int_equal(h.steps, 1);
    assert_int_equal(h.events, 0);
    assert_int_equal(h.fw.fault, VP_FLT_NONE);
    /* a plant frame in between restarts the count */
    vp_can_frame_t b1[2] = {sync_frame(1), enc_frame(1, 100u, 100u)};
    assert_int_equal(feed(b1, 2, NULL), 1);
    for (int i = 0; i < 24; i++) {
        assert_int_equal(fwhost_on_idle(&h, 200000u, tx, FWHOST_TX_MAX), 0);
    }
    assert_int_equal(h.now_us, 1000u);
    /* 5 s: dead */
    size_t n = fwhost_on_idle(&h, 200000u, tx, FWHOST_TX_MAX);
    assert_true(n > 0);
    assert_true(h.plant_lost);
    assert_int_equal(h.events, FWHOST_EV_PLANT_LOST);
    assert_int_equal(h.plant_lost_events, 1);
    assert_int_equal(h.now_us, 1000u + 5000000u);
    assert_int_equal(h.fw.state, VP_ST_FAULT);
    assert_int_equal(h.fw.fault, VP_FLT_SYNC_TIMEOUT);
    /* lost: from now on silence is time at once */
    h.events = 0;
    assert_true(fwhost_on_idle(&h, 200000u, tx, FWHOST_TX_MAX) > 0);
    assert_int_equal(h.now_us, 1000u + 5200000u);
    /* back */
    vp_can_frame_t b2[2] = {sync_frame(2), enc_frame(2, 100u, 100u)};
    feed(b2, 2, NULL);
    assert_false(h.plant_lost);
    assert_int_equal(h.events, FWHOST_EV_PLANT_BACK);
}

/* outside lockstep (a real-time plant) a silence is time at once, as before */
static void test_realtime_silence_is_time(void **s)
{
    (void)s;
    init_host();
    vp_can_frame_t b0[2] = {rt_sync_frame(0), enc_frame(0, 100u, 100u)};
    assert_int_equal(feed(b0, 2, NULL), 0);
    assert_false(h.lockstep);
    vp_can_frame_t tx[FWHOST_TX_MAX];
    assert_true(fwhost_on_idle(&h, 200000u, tx, FWHOST_TX_MAX) > 0);
    assert_int_equal(h.now_us, 200000u);
    assert_int_equal(h.fw.fault, VP_FLT_SYNC_TIMEOUT);
    assert_false(h.plant_lost);
}

/* the own timer: its period is the io period over the time scale and the rate offset; lateness
 * over a fifth of a period counts as late, a whole period as an overrun that skips the missed
 * steps; step numbers (controller time) stay true */
static void test_own_timer(void **s)
{
    (void)s;
    fwhost_timer_t t;
    fwhost_timer_init(&t, 1000000000u, 1000u, 0.2, 200.0, 0.5);
    assert_true(fabs(t.period_ns - 5000000.0 / 1.0002) < 1e-6);
    assert_int_equal(t.t0_ns, 1000000000u + (uint64_t)(0.5 * t.period_ns));
    uint64_t due = fwhost_timer_deadline_ns(&t);
    assert_int_equal(fwhost_timer_fire(&t, due + 100000u), 0); /* 0.1 ms late: on time */
    due = fwhost_timer_deadline_ns(&t);
    assert_int_equal(fwhost_timer_fire(&t, due + 1500000u), 1); /* 1.5 ms: late */
    assert_int_equal(t.late, 1);
    due = fwhost_timer_deadline_ns(&t);
    assert_int_equal(fwhost_timer_fire(&t, due + 12000000u), 4); /* 12 ms: steps 2, 3 gone */
    assert_int_equal(t.overruns, 1);
    assert_int_equal(t.skipped, 2);
    assert_int_equal(t.late, 2);
    assert_int_equal(fwhost_timer_fire(&t, fwhost_timer_deadline_ns(&t)), 5);
    assert_int_equal(t.steps, 4);
    /* 10^4 steps at -200 ppm take 10^4 x 5 ms x 1.0002 of wall time */
    fwhost_timer_init(&t, 0u, 1000u, 0.2, -200.0, 0.0);
    t.k = 10000u;
    assert_true(llabs((long long)fwhost_timer_deadline_ns(&t) - 50010002000LL) < 2);
}

/* own timer: frames are kept until the step; the autostart goes in with the first SYNC once the
 * controller is idle; a step answers the newest SYNC it saw, a step without one answers nothing */
static int torque_counter(const vp_can_frame_t *tx, size_t n)
{
    int tq = -1;
    for (size_t k = 0; k < n; k++) {
        vp_torque_t t;
        if (vp_decode_torque_fv(&tx[k], h.fw.fv.token, h.fw.plant_token, &t) == VP_OK) {
            tq = t.counter;
        }
    }
    return tq;
}

static void test_timer_steps(void **s)
{
    (void)s;
    init_host();
    fwhost_autostart(&h, 94.25f, 0.0f);
    vp_can_frame_t tx[FWHOST_TX_MAX];
    vp_can_frame_t f[2] = {sync_frame(0), enc_frame(0, 5000u, 5000u)};
    fwhost_timer_rx(&h, &f[0]);
    fwhost_timer_rx(&h, &f[1]);
    assert_true(h.autostart); /* still booting: no position yet */
    assert_int_equal(torque_counter(tx, fwhost_on_timer(&h, 1000u, tx, FWHOST_TX_MAX)), 0);
    assert_int_equal(h.fw.state, VP_ST_IDLE);
    /* no SYNC since: no TORQUE */
    assert_int_equal(torque_counter(tx, fwhost_on_timer(&h, 2000u, tx, FWHOST_TX_MAX)), -1);
    /* two ticks in one step (a slow controller clock): the newest is answered, and the
     * autostart went in with the first of them */
    for (uint8_t k = 1; k <= 2; k++) {
        vp_can_frame_t b[2] = {sync_frame(k), enc_frame(k, 5000u, 5000u)};
        fwhost_timer_rx(&h, &b[0]);
        fwhost_timer_rx(&h, &b[1]);
    }
    assert_false(h.autostart);
    assert_int_equal(torque_counter(tx, fwhost_on_timer(&h, 3000u, tx, FWHOST_TX_MAX)), 2);
    assert_int_equal(h.fw.state, VP_ST_SPINUP);
    assert_int_equal(h.now_us, 3000u);
    /* a stalled controller: 100 ticks and a RESET in the middle kept for one step; the old ticks
     * go, the CMD stays, the newest tick is answered */
    for (uint8_t k = 3; k < 103; k++) {
        vp_can_frame_t b[2] = {sync_frame(k), enc_frame(k, 5000u, 5000u)};
        fwhost_timer_rx(&h, &b[0]);
        fwhost_timer_rx(&h, &b[1]);
        if (k == 50) {
            vp_can_frame_t c = cmd_frame(VP_CMD_STOP, 3);
            fwhost_timer_rx(&h, &c);
        }
    }
    assert_int_equal(h.rx_overflow, 0);
    assert_true(h.stale_ticks > 0);
    assert_int_equal(torque_counter(tx, fwhost_on_timer(&h, 103000u, tx, FWHOST_TX_MAX)),
                     102 & 0x0F);
    assert_int_equal(h.fw.state, VP_ST_STOPPING); /* the STOP was not lost */
}

/* own timer, SYNC alignment: the plant's SYNCs every 5 ms (x0.2), the controller's clock 200 ppm
 * fast and its phase just behind the SYNCs (the worst place: a step before the tick's ENC). With
 * alignment its steps come to lie half a period after the SYNCs within 50 us, one step per SYNC
 * from then on; free running, the steps slide through the SYNCs (a SYNC with none or two). */
static unsigned align_run(bool align, double *err_us, unsigned *bad_gaps)
{
    fwhost_timer_t t;
    fwhost_timer_init(&t, 0u, 1000u, 0.2, 200.0, 0.02);
    t.align = align;
    const double per_plant = 5e6;
    uint64_t next_sync = 0u;
    unsigned steps_since = 1u, syncs = 0u;
    *bad_gaps = 0u;
    while (syncs < 20000u) {
        uint64_t due = fwhost_timer_deadline_ns(&t);
        if (next_sync <= due) {
            if (syncs > 200u && steps_since != 1u) {
                (*bad_gaps)++;
            }
            fwhost_timer_sync(&t, next_sync);
            steps_since = 0u;
            syncs++;
            next_sync = (uint64_t)((double)syncs * per_plant);
        } else {
            (void)fwhost_timer_fire(&t, due);
            steps_since++;
        }
    }
    *err_us = t.last_err_ns * 1e-3;
    return (unsigned)t.skipped;
}

static void test_timer_sync_align(void **s)
{
    (void)s;
    double err_us;
    unsigned bad;
    assert_int_equal(align_run(true, &err_us, &bad), 0);
    assert_true(fabs(err_us) < 50.0);
    assert_int_equal(bad, 0);
    (void)align_run(false, &err_us, &bad);
    assert_true(bad > 0u); /* 20000 ticks at 200 ppm: the phase slid through 4 periods */
}

/* own timer: a burst of 8 ticks taken in one step at speed (a late plant, a stalled controller)
 * is bridged by the SYNC counters, not read as an encoder jump (ENCODER fault with drives on) */
static void test_timer_burst_at_speed(void **s)
{
    (void)s;
    init_host();
    vp_can_frame_t tx[FWHOST_TX_MAX];
    const uint32_t v = (uint32_t)(94.25f * 1e-3f / h.fw.rad_per_count); /* counts per tick */
    uint32_t c = 5000u;
    uint64_t now = 0u;
    for (uint8_t k = 0; k < 40; k++, c += v) {
        vp_can_frame_t b[2] = {sync_frame(k), enc_frame(k, c, c)};
        fwhost_timer_rx(&h, &b[0]);
        fwhost_timer_rx(&h, &b[1]);
        now += 1000u;
        (void)fwhost_on_timer(&h, now, tx, FWHOST_TX_MAX);
    }
    assert_true(fabsf(h.fw.omega[0] - 94.25f) < 5.0f);
    uint32_t jumps = h.fw.enc_jumps;
    for (uint8_t k = 40; k < 48; k++, c += v) {
        vp_can_frame_t b[2] = {sync_frame(k), enc_frame(k, c, c)};
        fwhost_timer_rx(&h, &b[0]);
        fwhost_timer_rx(&h, &b[1]);
    }
    now += 1000u;
    (void)fwhost_on_timer(&h, now, tx, FWHOST_TX_MAX);
    assert_int_equal(h.fw.enc_jumps, jumps);
    assert_int_equal(h.fw.n_elapsed, 8);
    assert_true(fabsf(h.fw.omega[0] - 94.25f) < 5.0f);
}

/* own timer: a step that falls between a SYNC and its ENC answers the tick before, holds the SYNC
 * one step for its ENC (nothing stale), and lets a SYNC whose ENC never comes go alone */
static void test_timer_holds_open_sync(void **s)
{
    (void)s;
    init_host();
    vp_can_frame_t tx[FWHOST_TX_MAX];
    for (uint8_t k = 0; k < 5; k++) {
        vp_can_frame_t b[2] = {sync_frame(k), enc_frame(k, 5000u, 5000u)};
        fwhost_timer_rx(&h, &b[0]);
        fwhost_timer_rx(&h, &b[1]);
        (void)fwhost_on_timer(&h, (uint64_t)1000u * (k + 1u), tx, FWHOST_TX_MAX);
    }
    const uint32_t stale = h.fw.rx.stale;
    vp_can_frame_t b[3] = {sync_frame(5), enc_frame(5, 5000u, 5000u), sync_frame(6)};
    for (int i = 0; i < 3; i++) {
        fwhost_timer_rx(&h, &b[i]);
    }
    assert_int_equal(torque_counter(tx, fwhost_on_timer(&h, 6000u, tx, FWHOST_TX_MAX)), 5);
    assert_int_equal(h.held_syncs, 1);
    vp_can_frame_t e6 = enc_frame(6, 5000u, 5000u);
    fwhost_timer_rx(&h, &e6);
    assert_int_equal(torque_counter(tx, fwhost_on_timer(&h, 7000u, tx, FWHOST_TX_MAX)), 6);
    assert_int_equal(h.fw.rx.stale, stale);
    assert_int_equal(h.fw.enc_lost, 0);
    /* SYNC 7 without ENC: held once, then answered without fresh data */
    vp_can_frame_t s7 = sync_frame(7);
    fwhost_timer_rx(&h, &s7);
    assert_int_equal(torque_counter(tx, fwhost_on_timer(&h, 8000u, tx, FWHOST_TX_MAX)), -1);
    assert_int_equal(torque_counter(tx, fwhost_on_timer(&h, 9000u, tx, FWHOST_TX_MAX)), 7);
    assert_int_equal(h.held_syncs, 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_normal_ticks_kept),
        cmocka_unit_test(test_reask_copies),
        cmocka_unit_test(test_backlog_newest_tick_only),
        cmocka_unit_test(test_open_tick_dropped_behind_newer),
        cmocka_unit_test(test_damaged_frames_not_dropped),
        cmocka_unit_test(test_damaged_sync),
        cmocka_unit_test(test_drop_multiple_of_16),
        cmocka_unit_test(test_gather_long_backlog),
        cmocka_unit_test(test_restart_behind_the_plant),
        cmocka_unit_test(test_lockstep_silence_is_not_time),
        cmocka_unit_test(test_realtime_silence_is_time),
        cmocka_unit_test(test_own_timer),
        cmocka_unit_test(test_timer_steps),
        cmocka_unit_test(test_timer_sync_align),
        cmocka_unit_test(test_timer_burst_at_speed),
        cmocka_unit_test(test_timer_holds_open_sync),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
