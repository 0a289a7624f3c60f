/* vp-mon's plain outputs: the text snapshot (--once), JSON lines (--json), the CSV trace of
 * one frame (--csv) and the frame table (--list). */
#include "mon_out.h"

#include <inttypes.h>
#include <string.h>

void mon_fmt_value(const mon_sig_t *s, int64_t raw, bool unit, char *buf, size_t cap)
{
    const char *e = mon_enum_str(s, raw);
    if (e) {
        snprintf(buf, cap, "%s", e);
    } else {
        mon_fmt_number(s, raw, unit, buf, cap);
    }
}

void mon_fmt_number(const mon_sig_t *s, int64_t raw, bool unit, char *buf, size_t cap)
{
    if (s->factor == 1.0) {
        snprintf(buf, cap, "%" PRId64 "%s%s", raw, unit && *s->unit ? " " : "",
                 unit ? s->unit : "");
    } else {
        snprintf(buf, cap, "%.*f%s%s", mon_decimals(s), mon_phys(s, raw),
                 unit && *s->unit ? " " : "", unit ? s->unit : "");
    }
}

void mon_fmt_values(const mon_t *m, size_t i, char *buf, size_t cap)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[i];
    const mon_stat_t *s = &m->st[i];
    buf[0] = '\0';
    if (!s->have) {
        snprintf(buf, cap, "-");
        return;
    }
    size_t len = 0;
    int flags = 0;
    for (int pass = 0; pass < 2; pass++) { /* the values, then the flags that are set */
        for (int k = 0; k < d->nsig && len + 1 < cap; k++) {
            const mon_sig_t *g = &d->sig[k];
            bool flag = strncmp(g->name, "F_", 2) == 0;
            if (g->role != MON_SIG_VALUE || flag != (pass == 1) || (flag && !s->raw[k])) {
                continue;
            }
            char v[48];
            mon_fmt_value(g, s->raw[k], true, v, sizeof v);
            int w = flag ? snprintf(buf + len, cap - len, "%s%s",
                                    flags++ ? " "
                                    : len   ? "  ["
                                            : "[",
                                    g->name + 2)
                         : snprintf(buf + len, cap - len, "%s%s=%s", len ? "  " : "", g->name, v);
            if (w < 0 || (size_t)w >= cap - len) {
                return;
            }
            len += (size_t)w;
        }
    }
    if (flags) {
        snprintf(buf + len, cap - len, "]");
    }
}

static void latched(int64_t bits, char *buf, size_t cap)
{
    size_t len = 0;
    buf[0] = '\0';
    for (uint8_t c = 1; c <= VP_FLT_LAST && len + 1 < cap; c++) {
        if (bits & (1 << (c - 1))) {
            int w = snprintf(buf + len, cap - len, "%s%s", len ? "," : "", vp_fault_str(c));
            len += w > 0 ? (size_t)w : 0;
        }
    }
    if (!len) {
        snprintf(buf, cap, "none");
    }
}

void mon_fmt_node(const mon_t *m, uint8_t node, char *buf, size_t cap)
{
    mon_node_t nd;
    mon_node(m, node, &nd);
    char hb[48], fw[160] = "", em[96];
    if (nd.hb_seen) {
        snprintf(hb, sizeof hb, "%-15s hb %5.2f s%s", mon_nmt_str(nd.nmt), nd.hb_age_s,
                 nd.hb_lost ? " LOST" : "");
    } else {
        snprintf(hb, sizeof hb, "%-15s hb     -", "-");
    }
    int st = mon_msg_index(VP_ID_STATUS), lp = mon_msg_index(VP_ID_LOOP);
    if (node == VP_NODE_FW && m->st[st].have) {
        const int64_t *r = m->st[st].raw;
        char lat[96] = "-";
        if (m->st[lp].have) {
            latched(m->st[lp].raw[2], lat, sizeof lat);
        }
        snprintf(fw, sizeof fw, "  state %-8s fault %-14s drives %-3s latched %s",
                 vp_state_str((uint8_t)r[0]), vp_fault_str((uint8_t)r[1]), r[5] ? "on" : "off",
                 lat);
    }
    if (nd.emcy_seen) {
        snprintf(em, sizeof em, "  EMCY %s %s (%.1f s ago)", mon_emcy_str(nd.emcy_code),
                 vp_fault_str(nd.emcy_fault), nd.emcy_age_s);
    } else {
        snprintf(em, sizeof em, "  EMCY none");
    }
    snprintf(buf, cap, "%u %-6s %s%s%s", (unsigned)node, nd.name, hb, fw, em);
}

static void header_line(FILE *o, const mon_t *m, const char *source)
{
    fprintf(o, "vp-mon  %s  t %.3f s (%.3f s seen)  frames %" PRIu64 " (unknown %" PRIu64 ")",
            source, (double)m->t_now * 1e-6, (double)(m->t_now - m->t_first) * 1e-6, m->frames,
            m->unknown);
    if (mon_lockstep(m)) {
        fprintf(o, "  lockstep at %.2fx %s", mon_pace(m), m->live ? "real time" : "the log's time");
    }
    if (m->dropped) {
        fprintf(o, "  LOST by vp-mon %" PRIu64, m->dropped);
    }
    fputc('\n', o);
}

void mon_print_text(FILE *o, const mon_t *m, const char *source)
{
    header_line(o, m, source);
    mon_alarms_t a;
    mon_alarms(m, &a);
    fprintf(o, "alarms: %s\n", a.n ? "" : "none");
    for (size_t k = 0; k < a.n; k++) {
        fprintf(o, "  ! %s\n", a.text[k]);
    }
    fputs("\nnode      NMT             heartbeat\n", o);
    for (uint8_t node = 1; node <= 3; node++) {
        char line[400];
        mon_fmt_node(m, node, line, sizeof line);
        fprintf(o, "%s\n", line);
    }
    fprintf(o, "\n%-14s %-5s %8s %8s %9s %5s %5s %5s %5s  %s\n", "frame", "id", "rate_Hz", "expect",
            "count", "crc", "rep", "skip", "stale", "values");
    size_t n;
    const mon_msg_t *d = mon_msgs(&n);
    for (size_t i = 0; i < n; i++) {
        const mon_stat_t *s = &m->st[i];
        if (!s->count && !d[i].cycle_ms) {
            continue; /* event frames never seen: nothing to say */
        }
        char v[400], ex[16] = "event";
        mon_fmt_values(m, i, v, sizeof v);
        if (d[i].cycle_ms) {
            snprintf(ex, sizeof ex, "%.1f", mon_rate_expected(i));
        }
        char rate[16] = "-";
        if (d[i].cycle_ms) { /* an event frame has no rate to compare: its count and values */
            snprintf(rate, sizeof rate, "%.1f", mon_rate_hz(m, i));
        }
        fprintf(o, "%-14s 0x%03" PRIX32 " %8s %8s %9" PRIu64 " %5u %5u %5u %5u  %s%s\n", d[i].name,
                d[i].id, rate, ex, s->count, s->bad_crc + s->bad_dlc, s->repeated, s->skipped,
                s->stale, v, mon_msg_alarm(m, i) ? "  <-- !" : "");
    }
    for (size_t k = 0; k < m->n_unk; k++) {
        fprintf(o, "%-14s 0x%03" PRIX32 " %8s %8s %9" PRIu64 "\n", "(unknown)", m->unk[k].id, "-",
                "-", m->unk[k].count);
    }
}

/* ---- JSON ---------------------------------------------------------------------- */

static void jstr(FILE *o, const char *s)
{
    fputc('"', o);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') {
            fprintf(o, "\\%c", *s);
        } else if ((unsigned char)*s < 0x20) {
            fprintf(o, "\\u%04x", (unsigned)(unsigned char)*s);
        } else {
            fputc(*s, o);
        }
    }
    fputc('"', o);
}

static void json_signals(FILE *o, const mon_msg_t *d, const mon_stat_t *s)
{
    fputs(",\"signals\":{", o);
    for (int k = 0; k < d->nsig; k++) {
        char v[48];
        mon_fmt_number(&d->sig[k], s->raw[k], false, v, sizeof v);
        fprintf(o, "%s\"%s\":%s", k ? "," : "", d->sig[k].name, v);
    }
    fputs("},\"text\":{", o);
    int first = 1;
    for (int k = 0; k < d->nsig; k++) {
        const char *e = mon_enum_str(&d->sig[k], s->raw[k]);
        if (e) {
            fprintf(o, "%s\"%s\":\"%s\"", first ? "" : ",", d->sig[k].name, e);
            first = 0;
        }
    }
    fputc('}', o);
}

static void json_frame(FILE *o, const mon_t *m, size_t i)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[i];
    const mon_stat_t *s = &m->st[i];
    fprintf(o,
            "{\"name\":\"%s\",\"id\":\"0x%03" PRIX32 "\",\"count\":%" PRIu64
            ",\"rate_hz\":%.2f,\"expected_hz\":%.2f,\"cycle_ms\":%u,\"age_s\":%.3f,"
            "\"silent\":%s,\"ok\":%" PRIu64 ",\"bad_crc\":%u,\"bad_dlc\":%u,\"bad_format\":%u,"
            "\"bad_range\":%u,\"repeated\":%u,\"skipped\":%u,\"stale\":%u,\"alarm\":%s",
            d->name, d->id, s->count, mon_rate_hz(m, i), mon_rate_expected(i),
            (unsigned)d->cycle_ms, (double)(m->t_now - s->t_last) * 1e-6,
            mon_silent(m, i) ? "true" : "false", s->ok, s->bad_crc, s->bad_dlc, s->bad_format,
            s->bad_range, s->repeated, s->skipped, s->stale,
            mon_msg_alarm(m, i) ? "true" : "false");
    if (s->have) {
        json_signals(o, d, s);
    }
    fputc('}', o);
}

static void json_node(FILE *o, const mon_t *m, uint8_t node)
{
    mon_node_t nd;
    mon_node(m, node, &nd);
    fprintf(o, "{\"node\":%u,\"name\":\"%s\"", (unsigned)node, nd.name);
    if (nd.hb_seen) {
        fprintf(o, ",\"nmt\":\"%s\",\"hb_age_s\":%.3f,\"hb_lost\":%s", mon_nmt_str(nd.nmt),
                nd.hb_age_s, nd.hb_lost ? "true" : "false");
    }
    int st = mon_msg_index(VP_ID_STATUS), lp = mon_msg_index(VP_ID_LOOP);
    if (node == VP_NODE_FW && m->st[st].have) {
        const int64_t *r = m->st[st].raw;
        fprintf(o, ",\"state\":\"%s\",\"fault\":\"%s\",\"drives\":%s", vp_state_str((uint8_t)r[0]),
                vp_fault_str((uint8_t)r[1]), r[5] ? "true" : "false");
        if (m->st[lp].have) {
            char lat[96];
            latched(m->st[lp].raw[2], lat, sizeof lat);
            fprintf(o, ",\"latched\":\"%s\"", lat);
        }
    }
    if (nd.emcy_seen) {
        fprintf(o,
                ",\"emcy\":{\"code\":\"0x%04X\",\"text\":\"%s\",\"fault\":\"%s\",\"age_s\":%.3f}",
                (unsigned)nd.emcy_code, mon_emcy_str(nd.emcy_code), vp_fault_str(nd.emcy_fault),
                nd.emcy_age_s);
    }
    fputc('}', o);
}

void mon_print_json(FILE *o, const mon_t *m, const char *source)
{
    fputs("{\"source\":", o);
    jstr(o, source);
    fprintf(o,
            ",\"t_s\":%.6f,\"span_s\":%.6f,\"frames\":%" PRIu64 ",\"unknown\":%" PRIu64
            ",\"monitor_dropped\":%" PRIu64 ",\"lockstep\":%s,\"pace\":%.3f",
            (double)m->t_now * 1e-6, (double)(m->t_now - m->t_first) * 1e-6, m->frames, m->unknown,
            m->dropped, mon_lockstep(m) ? "true" : "false", mon_pace(m));
    mon_alarms_t a;
    mon_alarms(m, &a);
    fputs(",\"alarms\":[", o);
    for (size_t k = 0; k < a.n; k++) {
        if (k) {
            fputc(',', o);
        }
        jstr(o, a.text[k]);
    }
    fputs("],\"nodes\":[", o);
    for (uint8_t node = 1; node <= 3; node++) {
        if (node > 1) {
            fputc(',', o);
        }
        json_node(o, m, node);
    }
    fputs("],\"msgs\":[", o);
    size_t n;
    mon_msgs(&n);
    int first = 1;
    for (size_t i = 0; i < n; i++) {
        if (m->st[i].count) {
            fputs(first ? "" : ",", o);
            json_frame(o, m, i);
            first = 0;
        }
    }
    fputs("],\"unknown_ids\":[", o);
    for (size_t k = 0; k < m->n_unk; k++) {
        fprintf(o, "%s{\"id\":\"0x%03" PRIX32 "\",\"count\":%" PRIu64 "}", k ? "," : "",
                m->unk[k].id, m->unk[k].count);
    }
    fputs("]}\n", o);
    fflush(o);
}

/* ---- table, CSV --------------------------------------------------------------------- */

void mon_print_list(FILE *o)
{
    size_t n;
    const mon_msg_t *d = mon_msgs(&n);
    static const char *const e2e[] = {"none", "sequence", "tick", "crc"};
    static const char *const nodes[] = {"?", "PLANT", "FW", "TOOL"};
    fputs("# MSG id name dlc sender cycle_ms e2e\n# SIG msg signal factor unit values\n", o);
    for (size_t i = 0; i < n; i++) {
        fprintf(o, "MSG 0x%03" PRIX32 " %s %u %s %u %s\n", d[i].id, d[i].name, (unsigned)d[i].dlc,
                nodes[d[i].sender], (unsigned)d[i].cycle_ms, e2e[d[i].e2e]);
        for (int k = 0; k < d[i].nsig; k++) {
            const mon_sig_t *s = &d[i].sig[k];
            fprintf(o, "SIG %s %s %.17g %s", d[i].name, s->name, s->factor,
                    *s->unit ? s->unit : "-");
            for (const mon_enum_t *e = s->val; e && e->text; e++) {
                fprintf(o, " %" PRId64 "=%s", e->value, e->text);
            }
            fputc('\n', o);
        }
    }
}

void mon_csv_header(FILE *o, size_t msg)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[msg];
    fputs("t_s", o);
    for (int k = 0; k < d->nsig; k++) {
        if (d->sig[k].role != MON_SIG_CRC) {
            fprintf(o, ",%s", d->sig[k].name);
            if (*d->sig[k].unit) {
                fputc('_', o); /* the project's column names: w3_rad_s */
                for (const char *u = d->sig[k].unit; *u; u++) {
                    fputc(*u == '/' ? '_' : *u, o);
                }
            }
        }
    }
    fputc('\n', o);
}

void mon_csv_row(FILE *o, const mon_t *m, size_t msg)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[msg];
    const mon_stat_t *s = &m->st[msg];
    fprintf(o, "%.6f", (double)s->t_good * 1e-6);
    for (int k = 0; k < d->nsig; k++) {
        if (d->sig[k].role == MON_SIG_CRC) {
            continue;
        }
        char v[48];
        mon_fmt_number(&d->sig[k], s->raw[k], false, v, sizeof v);
        fprintf(o, ",%s", v);
    }
    fputc('\n', o);
}
