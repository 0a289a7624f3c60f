/* candump log format (can-utils lib.c / candump -l), formatted and parsed by
 * hand: no stdio, no heap, and no 64-bit printf (newlib-nano lacks %llu). */
#include "vp/canlog.h"
#include "vp/hex.h"

#include <string.h>

#define CAN_ERR_FLAG 0x20000000u
#define CAN_EFF_MASK 0x1FFFFFFFu
#define CAN_SFF_MASK 0x7FFu

static const char hex_upper[] = "0123456789ABCDEF";

typedef struct {
    char *buf;
    size_t cap;
    size_t len;
    bool overflow;
} sink_t;

static void put_c(sink_t *s, char c)
{
    if (s->len + 1u < s->cap) { /* keep room for the terminating NUL */
        s->buf[s->len++] = c;
    } else {
        s->overflow = true;
    }
}

/* decimal, zero-padded to at least `width` digits */
static void put_dec(sink_t *s, uint64_t v, unsigned width)
{
    char tmp[20];
    unsigned n = 0;
    do {
        tmp[n++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0u && n < sizeof tmp);
    while (n < width && n < sizeof tmp) {
        tmp[n++] = '0';
    }
    while (n > 0u) {
        put_c(s, tmp[--n]);
    }
}

static void put_hex(sink_t *s, uint32_t v, unsigned digits)
{
    while (digits > 0u) {
        digits--;
        put_c(s, hex_upper[(v >> (4u * digits)) & 0xFu]);
    }
}

int vp_canlog_format(char *buf, size_t cap, uint64_t t_us, const char *iface,
                     const vp_can_frame_t *f)
{
    if (buf == NULL || cap == 0u || iface == NULL || f == NULL) {
        return -1;
    }
    sink_t s = {buf, cap, 0u, false};
    put_c(&s, '(');
    put_dec(&s, t_us / 1000000u, 10u);
    put_c(&s, '.');
    put_dec(&s, t_us % 1000000u, 6u);
    put_c(&s, ')');
    put_c(&s, ' ');
    for (const char *p = iface; *p != '\0'; p++) {
        put_c(&s, *p);
    }
    put_c(&s, ' ');
    if (f->flags & VP_CAN_F_ERR) {
        put_hex(&s, (f->id & CAN_EFF_MASK) | CAN_ERR_FLAG, 8u);
    } else if (f->flags & VP_CAN_F_EXT) {
        put_hex(&s, f->id & CAN_EFF_MASK, 8u);
    } else {
        put_hex(&s, f->id & CAN_SFF_MASK, 3u);
    }
    put_c(&s, '#');
    uint8_t dlc = f->dlc;
    if (dlc > 8u) {
        dlc = 8u;
    }
    if ((f->flags & VP_CAN_F_RTR) && !(f->flags & VP_CAN_F_ERR)) {
        put_c(&s, 'R');
        if (dlc != 0u) { /* can-utils prints a non-zero RTR DLC as one digit */
            put_c(&s, (char)('0' + dlc));
        }
    } else {
        for (uint8_t i = 0; i < dlc; i++) {
            put_hex(&s, f->data[i], 2u);
        }
    }
    put_c(&s, '\n');
    if (s.overflow) {
        buf[0] = '\0';
        return -1;
    }
    buf[s.len] = '\0';
    return (int)s.len;
}

static bool is_blank(char c)
{
    return c == ' ' || c == '\t';
}

static bool is_end(char c)
{
    return c == '\0' || c == '\n' || c == '\r';
}

/* "(seconds.micros)": micros of up to 6 digits ("(1.5)" is 1.500000 s); NULL if malformed */
static const char *parse_stamp(const char *p, uint64_t *t_us)
{
    if (*p++ != '(') {
        return NULL;
    }
    uint64_t sec = 0;
    unsigned nd = 0;
    while (*p >= '0' && *p <= '9') {
        if (++nd > 19u) {
            return NULL;
        }
        sec = sec * 10u + (uint64_t)(*p++ - '0');
    }
    if (nd == 0u || *p++ != '.') {
        return NULL;
    }
    uint64_t usec = 0;
    nd = 0;
    while (*p >= '0' && *p <= '9') {
        if (++nd > 6u) {
            return NULL;
        }
        usec = usec * 10u + (uint64_t)(*p++ - '0');
    }
    if (nd == 0u || *p++ != ')') {
        return NULL;
    }
    for (; nd < 6u; nd++) {
        usec *= 10u;
    }
    if (sec > (UINT64_MAX - usec) / 1000000u) {
        return NULL;
    }
    *t_us = sec * 1000000u + usec;
    return p;
}

/* blanks, the interface name, blanks; NULL if malformed or longer than cap - 1 */
static const char *parse_iface(const char *p, size_t cap, const char **ifs, size_t *iflen)
{
    if (!is_blank(*p)) {
        return NULL;
    }
    while (is_blank(*p)) {
        p++;
    }
    *ifs = p;
    while (!is_blank(*p) && !is_end(*p)) {
        p++;
    }
    *iflen = (size_t)(p - *ifs);
    if (*iflen == 0u || *iflen + 1u > cap || !is_blank(*p)) {
        return NULL;
    }
    while (is_blank(*p)) {
        p++;
    }
    return p;
}

/* "III#" (standard) or "XXXXXXXX#" (extended, or an error frame); NULL if malformed */
static const char *parse_id(const char *p, vp_can_frame_t *fr)
{
    uint32_t id = 0;
    unsigned ndig = 0;
    int h;
    while ((h = vp_hex_digit(*p)) >= 0) {
        if (++ndig > 8u) {
            return NULL;
        }
        id = (id << 4) | (uint32_t)h;
        p++;
    }
    if (*p++ != '#') {
        return NULL;
    }
    if (ndig == 3u) {
        if (id > CAN_SFF_MASK) {
            return NULL;
        }
        fr->id = id;
        return p;
    }
    if (ndig != 8u || (id & ~(CAN_EFF_MASK | CAN_ERR_FLAG))) {
        return NULL;
    }
    fr->flags = (id & CAN_ERR_FLAG) ? VP_CAN_F_ERR : VP_CAN_F_EXT;
    fr->id = id & CAN_EFF_MASK;
    return p;
}

/* "R[DLC]" or up to 8 bytes in hex pairs; NULL if malformed */
static const char *parse_payload(const char *p, vp_can_frame_t *fr)
{
    if (*p == 'R' || *p == 'r') {
        if (fr->flags & VP_CAN_F_ERR) {
            return NULL;
        }
        fr->flags |= VP_CAN_F_RTR;
        p++;
        if (*p >= '0' && *p <= '8') {
            fr->dlc = (uint8_t)(*p++ - '0');
        }
        return p;
    }
    while (vp_hex_digit(*p) >= 0) {
        const int hi = vp_hex_digit(p[0]);
        const int lo = vp_hex_digit(p[1]);
        if (lo < 0 || fr->dlc >= 8u) {
            return NULL; /* odd digit count, or more than 8 bytes (CAN FD uses "##") */
        }
        fr->data[fr->dlc++] = (uint8_t)((hi << 4) | lo);
        p += 2;
    }
    return p;
}

/* an optional candump -x direction marker, trailing blanks, one line end: all that may follow */
static bool tail_ok(const char *p)
{
    while (is_blank(*p)) {
        p++;
    }
    if ((*p == 'R' || *p == 'T') && !is_end(*p) && (is_end(p[1]) || is_blank(p[1]))) {
        p++;
        while (is_blank(*p)) {
            p++;
        }
    }
    if (*p == '\r') {
        p++;
    }
    if (*p == '\n') {
        p++;
    }
    return *p == '\0';
}

int vp_canlog_parse(const char *line, uint64_t *t_us, char *iface, size_t iface_cap,
                    vp_can_frame_t *f)
{
    if (line == NULL || t_us == NULL || iface == NULL || iface_cap == 0u || f == NULL) {
        return -1;
    }
    uint64_t t = 0;
    const char *ifs = NULL;
    size_t iflen = 0;
    vp_can_frame_t fr;
    memset(&fr, 0, sizeof fr);
    const char *p = parse_stamp(line, &t);
    p = p ? parse_iface(p, iface_cap, &ifs, &iflen) : NULL;
    p = p ? parse_id(p, &fr) : NULL;
    p = p ? parse_payload(p, &fr) : NULL;
    if (p == NULL || !tail_ok(p)) {
        return -1;
    }
    memcpy(iface, ifs, iflen);
    iface[iflen] = '\0';
    *t_us = t;
    *f = fr;
    return 0;
}

char *vp_canlog_quote(char *out, size_t cap, const char *in, size_t n)
{
    if (out == NULL || cap < 4u) {
        if (out != NULL && cap > 0u) {
            out[0] = '\0';
        }
        return out;
    }
    if (n > 0u && in[n - 1u] == '\n') {
        n--;
    }
    size_t k = 0; /* k + 4 <= cap throughout: room for "..." and the NUL */
    for (size_t i = 0; i < n; i++) {
        const unsigned char c = (unsigned char)in[i];
        char esc[4] = {'\\', '\\', 0, 0};
        size_t len = 2;
        if (c >= 0x20u && c < 0x7Fu && c != '\\') {
            esc[0] = (char)c;
            len = 1;
        } else if (c != '\\') {
            esc[1] = 'x';
            esc[2] = hex_upper[c >> 4];
            esc[3] = hex_upper[c & 0x0Fu];
            len = 4;
        }
        if (k + len + 4u > cap) {
            memcpy(&out[k], "...", 3);
            k += 3u;
            break;
        }
        memcpy(&out[k], esc, len);
        k += len;
    }
    out[k] = '\0';
    return out;
}
