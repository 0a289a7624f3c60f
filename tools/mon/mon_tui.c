/* vp-mon's terminal view (ncurses): the same content as the text snapshot, redrawn in
 * place, alarms in red, warnings (E2E rejections, rate off, a node not OPERATIONAL) in
 * yellow, the good states in green. Keys: q quits, r resets the counters. */
#include "mon_out.h"

#include <curses.h>
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

enum { C_OK = 1, C_WARN, C_BAD, C_HEAD };

static int g_open;

int mon_tui_open(char *err, size_t errlen)
{
    SCREEN *s = newterm(NULL, stdout, stdin);
    if (!s) {
        snprintf(err, errlen, "cannot start the terminal view (TERM=%s); use --once or --json",
                 getenv("TERM") ? getenv("TERM") : "unset");
        return -1;
    }
    g_open = 1;
    cbreak();
    noecho();
    curs_set(0);
    nodelay(stdscr, TRUE);
    keypad(stdscr, TRUE);
    if (has_colors()) {
        start_color();
        use_default_colors();
        init_pair(C_OK, COLOR_GREEN, -1);
        init_pair(C_WARN, COLOR_YELLOW, -1);
        init_pair(C_BAD, COLOR_RED, -1);
        init_pair(C_HEAD, COLOR_BLACK, COLOR_CYAN);
    }
    return 0;
}

void mon_tui_close(void)
{
    if (g_open) {
        endwin();
        g_open = 0;
    }
}

static attr_t col(int pair)
{
    if (!has_colors()) {
        return pair == C_BAD ? (A_BOLD | A_REVERSE) : pair == C_HEAD ? A_REVERSE : A_NORMAL;
    }
    return (attr_t)COLOR_PAIR(pair) | (pair == C_BAD ? A_BOLD : 0);
}

/* text at (y, x) clipped to the screen, in attribute a */
static void put(int y, int x, attr_t a, const char *s)
{
    int w = getmaxx(stdscr) - x;
    if (y >= getmaxy(stdscr) || w <= 0) {
        return;
    }
    attron(a);
    mvaddnstr(y, x, s, w);
    attroff(a);
}

/* room: the alarm lines that leave the frame table whole; at least 5 are shown (4 and the
 * "more" line), more where the screen has the room */
static int draw_alarms(int y, const mon_t *m, int room)
{
    mon_alarms_t a;
    mon_alarms(m, &a);
    if (!a.n) {
        put(y, 0, A_BOLD, "alarms:");
        put(y, 8, col(C_OK), "none");
        return y + 1;
    }
    put(y++, 0, col(C_BAD), "alarms:");
    const size_t fit = room > 5 ? (size_t)room : 5u;
    size_t shown = a.n > fit ? fit - 1u : a.n;
    for (size_t k = 0; k < shown; k++) {
        char t[MON_ALARM_LEN + 4];
        snprintf(t, sizeof t, "! %s", a.text[k]);
        put(y++, 2, col(C_BAD), t);
    }
    if (shown < a.n) {
        char t[80];
        snprintf(t, sizeof t, "(%zu more: --once lists them all)", a.n - shown);
        put(y++, 2, col(C_BAD), t);
    }
    return y;
}

static int draw_nodes(int y, const mon_t *m)
{
    put(y++, 0, A_BOLD, "node      NMT             heartbeat");
    for (uint8_t node = 1; node <= 3; node++) {
        mon_node_t nd;
        mon_node(m, node, &nd);
        char line[400];
        mon_fmt_node(m, node, line, sizeof line);
        int pair = !nd.hb_seen                    ? 0
                   : nd.hb_lost                   ? C_BAD
                   : nd.nmt == VP_NMT_OPERATIONAL ? C_OK
                                                  : C_WARN;
        put(y, 0, A_NORMAL, line);
        if (pair) {
            put(y, 9, col(pair), mon_nmt_str(nd.nmt));
        }
        int st = mon_msg_index(VP_ID_STATUS);
        if (node == VP_NODE_FW && m->st[st].have) {
            const int64_t *r = m->st[st].raw;
            const char *p = strstr(line, "state ");
            int x = p ? (int)(p - line) + 6 : 0;
            int sp = r[0] == VP_ST_FAULT ? C_BAD : r[0] == VP_ST_LOCKED ? C_OK : C_WARN;
            if (p) {
                put(y, x, col(sp), vp_state_str((uint8_t)r[0]));
            }
            p = strstr(line, "fault ");
            if (p && r[1] != VP_FLT_NONE) {
                put(y, (int)(p - line) + 6, col(C_BAD), vp_fault_str((uint8_t)r[1]));
            }
        }
        if (nd.emcy_seen && nd.emcy_code != VP_EMCY_NO_ERROR) {
            const char *p = strstr(line, "EMCY ");
            if (p) {
                put(y, (int)(p - line), col(C_BAD), p);
            }
        }
        y++;
    }
    return y;
}

static void draw_frame(int y, const mon_t *m, size_t i)
{
    size_t n;
    const mon_msg_t *d = &mon_msgs(&n)[i];
    const mon_stat_t *s = &m->st[i];
    char line[512], v[400], ex[16] = "event";
    mon_fmt_values(m, i, v, sizeof v);
    if (d->cycle_ms) {
        snprintf(ex, sizeof ex, "%.1f", mon_rate_expected(i));
    }
    char rate[16] = "-";
    if (d->cycle_ms) {
        snprintf(rate, sizeof rate, "%.1f", mon_rate_hz(m, i));
    }
    snprintf(line, sizeof line, "%-14s 0x%03" PRIX32 " %8s %8s %9" PRIu64 "", d->name, d->id, rate,
             ex, s->count);
    bool silent = mon_silent(m, i);
    put(y, 0, silent ? col(C_BAD) : !s->count ? A_DIM : A_NORMAL, line);
    const uint32_t e[4] = {s->bad_crc + s->bad_dlc + s->bad_format + s->bad_range, s->repeated,
                           s->skipped, s->stale};
    for (int k = 0; k < 4; k++) {
        char c[16];
        snprintf(c, sizeof c, " %5u", e[k]);
        put(y, 48 + 6 * k, e[k] ? col(k == 0 ? C_BAD : C_WARN) : A_NORMAL, c);
    }
    if (!silent && mon_msg_alarm(m, i) && !mon_rejected(s)) {
        put(y, 21, col(C_WARN), line + 21); /* the rate is off */
    }
    put(y, 74, A_NORMAL, v);
}

int mon_tui_draw(const mon_t *m, const char *source, const char *status)
{
    erase();
    char h[256];
    int len = snprintf(h, sizeof h, " vp-mon  %s  t %.3f s  frames %" PRIu64 "  unknown %" PRIu64,
                       source, (double)m->t_now * 1e-6, m->frames, m->unknown);
    if (mon_lockstep(m) && len > 0 && (size_t)len < sizeof h) {
        snprintf(h + len, sizeof h - (size_t)len, "  lockstep %.2fx %s", mon_pace(m),
                 m->live ? "real time" : "the log's time");
    }
    attron(col(C_HEAD));
    mvhline(0, 0, ' ', getmaxx(stdscr));
    attroff(col(C_HEAD));
    put(0, 0, col(C_HEAD), h);
    size_t n;
    const mon_msg_t *d = mon_msgs(&n);
    int rows = (int)m->n_unk; /* the frame table's rows */
    for (size_t i = 0; i < n; i++) {
        rows += (m->st[i].count || d[i].cycle_ms) ? 1 : 0;
    }
    /* below the alarm lines: a blank, 4 node lines, a blank, the table's head and rows, the
     * status line; above them the header, a blank and "alarms:" */
    int y = draw_alarms(2, m, getmaxy(stdscr) - 3 - (1 + 4 + 1 + 1 + rows + 1)) + 1;
    y = draw_nodes(y, m) + 1;
    char th[160];
    snprintf(th, sizeof th, "%-14s %-5s %8s %8s %9s %5s %5s %5s %5s  %s", "frame", "id", "rate_Hz",
             "expect", "count", "crc", "rep", "skip", "stale", "values");
    put(y++, 0, A_BOLD, th);
    for (size_t i = 0; i < n && y < getmaxy(stdscr) - 1; i++) {
        if (m->st[i].count || d[i].cycle_ms) {
            draw_frame(y++, m, i);
        }
    }
    for (size_t k = 0; k < m->n_unk && y < getmaxy(stdscr) - 1; k++) {
        char u[96];
        snprintf(u, sizeof u, "%-14s 0x%03" PRIX32 " %8s %8s %9" PRIu64, "(unknown)", m->unk[k].id,
                 "-", "-", m->unk[k].count);
        put(y++, 0, col(C_WARN), u);
    }
    char st[256];
    snprintf(st, sizeof st, "%s   q quit  r reset counters", status ? status : "");
    put(getmaxy(stdscr) - 1, 0, A_DIM, st);
    refresh();
    int c = getch();
    return c == ERR ? 0 : c;
}
