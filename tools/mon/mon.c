/*
 * vp-mon's statistics: every frame counted, decoded with the codec, and judged the way the
 * receivers judge it (vp_seq_check for SYNC and the firmware's cyclic frames, the counter of
 * the current SYNC once per tick for ENCF/ENC/ACC/DISP/TORQUE, the CRC alone for CMD); the
 * nodes' state and the alarms derived from it. Pure.
 */
#include "mon.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

void mon_init(mon_t *m)
{
    memset(m, 0, sizeof *m);
    mon_fv_reset();
}

void mon_reset(mon_t *m)
{
    uint64_t now = m->t_now;
    bool live = m->live;
    mon_init(m);
    m->t_now = now;
    m->live = live;
}

static void count_rc(mon_stat_t *s, vp_rc_t rc)
{
    switch (rc) {
    case VP_OK:
        s->ok++;
        break;
    case VP_E_CRC:
    case VP_E_AUTH: /* the CRC of CMD and TORQUE is their freshness check too */
        s->bad_crc++;
        break;
    case VP_E_DLC:
        s->bad_dlc++;
        break;
    case VP_E_REPEAT:
        s->repeated++;
        break;
    case VP_E_SEQ:
        s->skipped++;
        break;
    case VP_E_STALE:
        s->stale++;
        break;
    case VP_E_RANGE:
        s->bad_range++;
        break;
    default:
        s->bad_format++;
        break;
    }
}

static void unknown_frame(mon_t *m, uint64_t t_us, const vp_can_frame_t *f)
{
    m->unknown++;
    for (size_t i = 0; i < m->n_unk; i++) {
        if (m->unk[i].id == f->id && m->unk[i].flags == f->flags) {
            m->unk[i].count++;
            m->unk[i].t_last = t_us;
            m->unk[i].last = *f;
            return;
        }
    }
    if (m->n_unk < MON_UNKNOWN_MAX) {
        mon_unknown_t *u = &m->unk[m->n_unk++];
        u->id = f->id;
        u->flags = f->flags;
        u->count = 1;
        u->t_last = t_us;
        u->last = *f;
    }
}

/* the receivers' rules; raw holds the decoded values when the codec accepted the frame */
static vp_rc_t judge(mon_t *m, const mon_msg_t *d, mon_stat_t *s, const int64_t *raw, vp_rc_t rc)
{
    if (rc != VP_OK) {
        return rc;
    }
    int ci = -1;
    for (int k = 0; k < d->nsig; k++) {
        if (d->sig[k].role == MON_SIG_COUNTER) {
            ci = k;
        }
    }
    if (ci < 0) {
        return VP_OK;
    }
    uint8_t counter = (uint8_t)raw[ci];
    if (d->e2e == MON_E2E_SEQ) {
        rc = vp_seq_check(&s->seq, counter);
        if (d->id == VP_ID_SYNC && rc != VP_E_REPEAT) {
            /* a new tick, also after lost SYNCs (the firmware accepts it and counts the loss);
             * the tick count is bus time, the lost ones included */
            m->ticks += m->have_sync ? (uint8_t)((counter - m->sync_counter) & 0x0Fu) : 1u;
            m->have_sync = true;
            m->sync_counter = counter;
        }
        return rc;
    }
    if (d->e2e == MON_E2E_TICK && m->have_sync) {
        /* sampled at, or answering, the current SYNC; one per tick */
        rc = vp_check_fresh(counter, m->sync_counter);
        if (rc == VP_OK && s->tick_seen == m->ticks) {
            rc = VP_E_REPEAT;
        }
        if (rc == VP_OK) {
            s->tick_seen = m->ticks;
        }
    }
    return rc;
}

void mon_feed(mon_t *m, uint64_t t_us, const vp_can_frame_t *f)
{
    if (!m->started) {
        m->started = true;
        m->t_first = t_us;
    }
    if (t_us > m->t_now) {
        m->t_now = t_us;
    }
    m->frames++;
    int i = (f->flags & (VP_CAN_F_EXT | VP_CAN_F_ERR | VP_CAN_F_RTR)) ? -1 : mon_msg_index(f->id);
    if (i < 0) {
        unknown_frame(m, t_us, f);
        return;
    }
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[i];
    mon_stat_t *s = &m->st[i];
    if (s->count++ == 0) {
        s->t_first = t_us;
    }
    s->t_last = t_us;
    s->last = *f;
    int64_t raw[MON_SIG_MAX];
    vp_rc_t rc = judge(m, d, s, raw, (vp_rc_t)d->decode(f, raw));
    mon_fv_hear(f); /* after its own decode: a CMD is checked with the value before it */
    s->ring[s->ring_head] = t_us;
    s->ring_tick[s->ring_head] = m->ticks;
    s->ring_head = (s->ring_head + 1u) % MON_RING;
    if (s->ring_n < MON_RING) {
        s->ring_n++;
    }
    count_rc(s, rc);
    /* the values of every frame the codec decoded, also a repeated or stale one: what the
     * bus says; only a damaged frame (CRC, length, range) leaves the last values */
    if (rc == VP_OK || rc == VP_E_REPEAT || rc == VP_E_SEQ || rc == VP_E_STALE) {
        memcpy(s->raw, raw, sizeof raw);
        s->have = true;
        s->t_good = t_us;
    }
}

void mon_tick_clock(mon_t *m, uint64_t t_us)
{
    if (t_us > m->t_now) {
        m->t_now = t_us;
    }
}

uint32_t mon_rejected(const mon_stat_t *s)
{
    return s->bad_crc + s->bad_dlc + s->bad_format + s->bad_range + s->repeated + s->skipped +
           s->stale;
}

static bool silent_for(const mon_t *m, size_t i, double scale)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[i];
    const mon_stat_t *s = &m->st[i];
    if (!d->cycle_ms || !s->count) {
        return false;
    }
    double age = (double)(m->t_now - s->t_last) * scale, lim = 5000.0 * d->cycle_ms;
    return age > (lim > 500000.0 ? lim : 500000.0);
}

double mon_time_scale(const mon_t *m)
{
    size_t sy = (size_t)mon_msg_index(VP_ID_SYNC);
    if (!mon_lockstep(m) || silent_for(m, sy, 1.0)) {
        return 1.0;
    }
    double p = mon_pace(m);
    return p > 0.0 && p < 1.0 ? p : 1.0;
}

bool mon_silent(const mon_t *m, size_t i)
{
    /* SYNC is the clock of the scale: its own silence on the wall clock */
    bool sync = i == (size_t)mon_msg_index(VP_ID_SYNC);
    return silent_for(m, i, sync ? 1.0 : mon_time_scale(m));
}

/* frames per unit over the newest entries of ring within win units, in 1/unit */
static double ring_rate(const mon_stat_t *s, const uint64_t *ring, double win)
{
    uint64_t newest = ring[(s->ring_head + MON_RING - 1u) % MON_RING], oldest = newest;
    uint32_t k = 1;
    for (; k < s->ring_n; k++) {
        uint64_t t = ring[(s->ring_head + MON_RING - 1u - k) % MON_RING];
        if ((double)(newest - t) > win) {
            break;
        }
        oldest = t;
    }
    if (k < 2 || newest == oldest) {
        return 0.0;
    }
    return (double)(k - 1u) / (double)(newest - oldest);
}

bool mon_lockstep(const mon_t *m)
{
    int i = mon_msg_index(VP_ID_SYNC);
    return m->st[i].have && m->st[i].raw[2] != 0;
}

double mon_pace(const mon_t *m)
{
    size_t sy = (size_t)mon_msg_index(VP_ID_SYNC);
    const mon_stat_t *s = &m->st[sy];
    if (s->ring_n < 2 || silent_for(m, sy, 1.0)) {
        return 0.0;
    }
    /* SYNCs per wall (or log) second against 1 kHz */
    return ring_rate(s, s->ring, MON_RATE_WIN_US) * 1e6 * (double)VP_PERIOD_IO_US * 1e-6;
}

double mon_rate_hz(const mon_t *m, size_t i)
{
    const mon_stat_t *s = &m->st[i];
    if (s->ring_n < 2 || mon_silent(m, i)) {
        return 0.0;
    }
    if (mon_lockstep(m)) {
        /* bus time: the SYNC ticks (1 ms each) over the last 2000 of them */
        double win = (double)MON_RATE_WIN_US / VP_PERIOD_IO_US;
        return ring_rate(s, s->ring_tick, win) * 1e6 / VP_PERIOD_IO_US;
    }
    return ring_rate(s, s->ring, MON_RATE_WIN_US) * 1e6;
}

double mon_rate_expected(size_t i)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[i];
    if (!d->cycle_ms) {
        return 0.0;
    }
    return 1000.0 / d->cycle_ms;
}

/* ---- nodes ------------------------------------------------------------------ */

const char *mon_nmt_str(uint8_t nmt)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[mon_msg_index(VP_ID_HB(VP_NODE_PLANT))];
    const char *s = mon_enum_str(&d->sig[0], nmt);
    return s ? s : "?";
}

const char *mon_emcy_str(uint16_t code)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[mon_msg_index(VP_ID_EMCY(VP_NODE_PLANT))];
    const char *s = mon_enum_str(&d->sig[0], code);
    return s ? s : "?";
}

void mon_node(const mon_t *m, uint8_t node, mon_node_t *o)
{
    static const char *const names[] = {"?", "PLANT", "FW", "TOOL"};
    memset(o, 0, sizeof *o);
    o->node = node;
    o->name = node <= 3 ? names[node] : "?";
    int h = mon_msg_index(VP_ID_HB(node));
    if (h >= 0 && m->st[h].have) {
        o->hb_seen = true;
        o->nmt = (uint8_t)m->st[h].raw[0];
        o->hb_age_s = (double)(m->t_now - m->st[h].t_good) * 1e-6;
        /* CANopen consumers wait 1.5-3 producer periods; 350 ms of bus time as the firmware */
        o->hb_lost = o->hb_age_s * mon_time_scale(m) > 0.35;
    }
    int e = mon_msg_index(VP_ID_EMCY(node));
    if (e >= 0 && m->st[e].have) {
        o->emcy_seen = true;
        o->emcy_code = (uint16_t)m->st[e].raw[0];
        o->emcy_fault = (uint8_t)m->st[e].raw[2];
        o->emcy_info = (uint32_t)m->st[e].raw[3];
        o->emcy_age_s = (double)(m->t_now - m->st[e].t_good) * 1e-6;
    }
}

/* ---- alarms ------------------------------------------------------------------ */

static void add(mon_alarms_t *a, size_t msg, const char *text)
{
    if (a->n < MON_ALARM_MAX) {
        snprintf(a->text[a->n], MON_ALARM_LEN, "%s", text);
        a->msg[a->n++] = msg;
    }
}

static bool rate_off(const mon_t *m, size_t i)
{
    const mon_stat_t *s = &m->st[i];
    double want = mon_rate_expected(i), got = mon_rate_hz(m, i);
    /* judged once the window holds a few cycles: 5 frames and 1 s of bus */
    if (want <= 0.0 || got <= 0.0 || s->ring_n < 5 || m->t_now - s->t_first < 1000000u) {
        return false;
    }
    return got < 0.8 * want || got > 1.2 * want;
}

bool mon_msg_alarm(const mon_t *m, size_t i)
{
    return mon_rejected(&m->st[i]) > 0 || mon_silent(m, i) || rate_off(m, i);
}

static void fw_alarms(const mon_t *m, mon_alarms_t *a)
{
    char t[MON_ALARM_LEN];
    int st = mon_msg_index(VP_ID_STATUS), lp = mon_msg_index(VP_ID_LOOP);
    if (m->st[st].have && (m->st[st].raw[0] == VP_ST_FAULT || m->st[st].raw[1] != VP_FLT_NONE)) {
        snprintf(t, sizeof t, "FW %s, fault %s", vp_state_str((uint8_t)m->st[st].raw[0]),
                 vp_fault_str((uint8_t)m->st[st].raw[1]));
        add(a, (size_t)st, t);
    }
    if (m->st[lp].have && m->st[lp].raw[2] != 0) {
        int len = snprintf(t, sizeof t, "FW latched faults:");
        for (uint8_t c = 1; c <= VP_FLT_LAST && len < (int)sizeof t; c++) {
            if (m->st[lp].raw[2] & (1 << (c - 1))) {
                len += snprintf(t + len, sizeof t - (size_t)len, " %s", vp_fault_str(c));
            }
        }
        add(a, (size_t)lp, t);
    }
}

void mon_alarms(const mon_t *m, mon_alarms_t *a)
{
    char t[MON_ALARM_LEN];
    a->n = 0;
    if (m->dropped) {
        snprintf(t, sizeof t,
                 "vp-mon lost %llu frames itself (receive queue): E2E counts may be its own",
                 (unsigned long long)m->dropped);
        add(a, SIZE_MAX, t);
    }
    fw_alarms(m, a);
    for (uint8_t node = 1; node <= 3; node++) {
        mon_node_t nd;
        mon_node(m, node, &nd);
        if (nd.hb_lost) {
            snprintf(t, sizeof t, "%s heartbeat lost (%.1f s ago)", nd.name, nd.hb_age_s);
            add(a, (size_t)mon_msg_index(VP_ID_HB(node)), t);
        }
        if (nd.emcy_seen && nd.emcy_code != VP_EMCY_NO_ERROR) {
            char why[64] = "";
            if (node == VP_NODE_FW && nd.emcy_fault == VP_FLT_TORQUE_LIMIT) {
                vp_tlim_info_t ti;
                vp_tlim_info_unpack(nd.emcy_info, &ti);
                snprintf(why, sizeof why, " (drive %u lacked %.1f N m for %.2f s)",
                         (unsigned)ti.drive, (double)ti.lack_nm, (double)ti.duration_s);
            }
            snprintf(t, sizeof t, "%s EMCY %s (0x%04X), %s%s, %.1f s ago", nd.name,
                     mon_emcy_str(nd.emcy_code), (unsigned)nd.emcy_code,
                     vp_fault_str(nd.emcy_fault), why, nd.emcy_age_s);
            add(a, (size_t)mon_msg_index(VP_ID_EMCY(node)), t);
        }
    }
    size_t n;
    const mon_msg_t *d = mon_msgs(&n);
    for (size_t i = 0; i < n; i++) {
        const mon_stat_t *s = &m->st[i];
        if (mon_silent(m, i)) {
            snprintf(t, sizeof t, "%s silent for %.1f s", d[i].name,
                     (double)(m->t_now - s->t_last) * 1e-6);
            add(a, i, t);
        }
        if (mon_rejected(s)) {
            snprintf(t, sizeof t, "%s rejected %u: crc %u, repeated %u, skipped %u, stale %u%s",
                     d[i].name, mon_rejected(s), s->bad_crc, s->repeated, s->skipped, s->stale,
                     s->bad_dlc + s->bad_format + s->bad_range ? ", length/format/range" : "");
            add(a, i, t);
        }
        if (rate_off(m, i)) {
            snprintf(t, sizeof t, "%s at %.1f Hz, expected %.1f Hz", d[i].name, mon_rate_hz(m, i),
                     mon_rate_expected(i));
            add(a, i, t);
        }
    }
}
