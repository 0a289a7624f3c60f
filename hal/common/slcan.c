/* slcan (LAWICEL) codec and the byte-stream CAN port (hal/slcan.h). */
#include "hal/slcan.h"
#include "vp/hex.h"

#include <errno.h>
#include <string.h>

static const char hexd[16] = "0123456789ABCDEF";

static void put_hex(char *o, uint32_t v, int digits)
{
    for (int i = digits - 1; i >= 0; i--) {
        o[i] = hexd[v & 0xFu];
        v >>= 4;
    }
}

size_t hal_slcan_encode(const vp_can_frame_t *f, char *out)
{
    const bool ext = (f->flags & VP_CAN_F_EXT) != 0u, rtr = (f->flags & VP_CAN_F_RTR) != 0u;
    if (f->dlc > 8u || (f->flags & VP_CAN_F_ERR) || f->id > (ext ? 0x1FFFFFFFu : 0x7FFu)) {
        return 0;
    }
    size_t n = 0;
    out[n++] = rtr ? (ext ? 'R' : 'r') : (ext ? 'T' : 't');
    const int idd = ext ? 8 : 3;
    put_hex(&out[n], f->id, idd);
    n += (size_t)idd;
    out[n++] = (char)('0' + f->dlc);
    if (!rtr) {
        for (unsigned i = 0; i < f->dlc; i++) {
            put_hex(&out[n], f->data[i], 2);
            n += 2;
        }
    }
    out[n++] = '\r';
    return n;
}

static bool get_hex(const char *s, int digits, uint32_t *v)
{
    uint32_t x = 0;
    for (int i = 0; i < digits; i++) {
        const int h = vp_hex_digit(s[i]);
        if (h < 0) {
            return false;
        }
        x = (x << 4) | (uint32_t)h;
    }
    *v = x;
    return true;
}

hal_slcan_event_t hal_slcan_parse(const char *line, size_t n, vp_can_frame_t *f)
{
    if (n == 0 || !strchr("tTrR", line[0])) {
        return HAL_SLCAN_CMD;
    }
    const bool ext = line[0] == 'T' || line[0] == 'R', rtr = line[0] == 'r' || line[0] == 'R';
    const size_t idd = ext ? 8u : 3u;
    uint32_t id, dlc;
    if (n < 2u + idd || !get_hex(&line[1], (int)idd, &id) || line[1 + idd] < '0' ||
        line[1 + idd] > '8') {
        return HAL_SLCAN_BAD;
    }
    dlc = (uint32_t)(line[1 + idd] - '0');
    const size_t want = 2u + idd + (rtr ? 0u : 2u * dlc);
    /* a 4-digit timestamp may follow (Z1 devices); nothing else */
    if ((n != want && n != want + 4u) || id > (ext ? 0x1FFFFFFFu : 0x7FFu)) {
        return HAL_SLCAN_BAD;
    }
    memset(f, 0, sizeof *f);
    f->id = id;
    f->dlc = (uint8_t)dlc;
    f->flags = (uint8_t)((ext ? VP_CAN_F_EXT : 0u) | (rtr ? VP_CAN_F_RTR : 0u));
    for (size_t i = 0; !rtr && i < dlc; i++) {
        uint32_t b;
        if (!get_hex(&line[2u + idd + 2u * i], 2, &b)) {
            return HAL_SLCAN_BAD;
        }
        f->data[i] = (uint8_t)b;
    }
    if (n == want + 4u) {
        uint32_t ts;
        if (!get_hex(&line[want], 4, &ts)) {
            return HAL_SLCAN_BAD;
        }
    }
    return HAL_SLCAN_FRAME;
}

void hal_slcan_dec_init(hal_slcan_dec_t *d)
{
    memset(d, 0, sizeof *d);
}

hal_slcan_event_t hal_slcan_dec_byte(hal_slcan_dec_t *d, uint8_t c, vp_can_frame_t *f,
                                     const char **line)
{
    if (c == '\n') {
        return HAL_SLCAN_NONE;
    }
    if (c == '\a') {
        /* a device's error answer ends its line without CR; what came before is dropped */
        d->n = 0;
        d->overlong = false;
        d->line[0] = '\a';
        d->line[1] = '\0';
        *line = d->line;
        return HAL_SLCAN_CMD;
    }
    if (c != '\r') {
        if (d->n < HAL_SLCAN_LINE_MAX) {
            d->line[d->n++] = (char)c;
        } else {
            d->overlong = true;
        }
        return HAL_SLCAN_NONE;
    }
    const size_t n = d->n;
    const bool overlong = d->overlong;
    d->n = 0;
    d->overlong = false;
    d->lines++;
    if (overlong) {
        d->overlong_lines++;
        return HAL_SLCAN_BAD;
    }
    d->line[n] = '\0';
    hal_slcan_event_t ev = hal_slcan_parse(d->line, n, f);
    if (ev == HAL_SLCAN_BAD) {
        d->bad_lines++;
    }
    *line = d->line;
    return ev;
}

/* ---- the port ------------------------------------------------------------------------ */

static void reply(hal_slcan_port_t *p, const char *s)
{
    p->io.write(p->io.ctx, s, strlen(s));
}

/* a device command: 0 ok (answered CR or with its data), -1 refused (BEL) */
static int command(hal_slcan_port_t *p, const char *l)
{
    switch (l[0]) {
    case 'O':
    case 'L':
        if (p->open || l[1]) {
            return -1;
        }
        p->open = true;
        p->listen_only = l[0] == 'L';
        p->opens++;
        return 0;
    case 'C':
        if (l[1]) {
            return -1;
        }
        p->closes++; /* every close command, also on a closed channel */
        p->open = false;
        return 0;
    case 'S':
        if (p->open || l[1] < '0' || l[1] > '8' || l[2]) {
            return -1;
        }
        p->bitrate = (uint8_t)(l[1] - '0');
        return 0;
    case 'V':
        reply(p, "V1013");
        return 0;
    case 'N':
        reply(p, "NVP02");
        return 0;
    case 'F':
        reply(p, "F00");
        return 0;
    case 'Z':
        return l[1] == '0' ? 0 : -1; /* timestamps are not kept */
    case 'X':
    case 'W':
    case 'M':
    case 'm':
    case 's':
    case 'U':
        return 0;
    default:
        return -1;
    }
}

static int port_send(hal_can_t *c, const vp_can_frame_t *f)
{
    hal_slcan_port_t *p = c->ctx;
    char l[HAL_SLCAN_LINE_MAX];
    size_t n = hal_slcan_encode(f, l);
    if (n == 0) {
        c->cnt.tx_errors++;
        strcpy(c->err, "send: not a classic CAN frame");
        return -EINVAL;
    }
    if (!p->open || p->listen_only) {
        c->cnt.tx_errors++;
        strcpy(c->err, "send: slcan channel closed");
        return -ENETDOWN;
    }
    p->io.write(p->io.ctx, l, n);
    c->cnt.tx_frames++;
    return HAL_OK;
}

/* never waits: the caller sleeps until the byte stream has data (timeout_us is ignored) */
static int port_recv(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us)
{
    (void)timeout_us;
    hal_slcan_port_t *p = c->ctx;
    uint8_t b;
    while (p->io.getc(p->io.ctx, &b) == 1) {
        const char *line = NULL;
        switch (hal_slcan_dec_byte(&p->dec, b, f, &line)) {
        case HAL_SLCAN_FRAME:
            if (p->open) {
                /* LAWICEL's answer to a transmit command: z (standard) or Z (extended). The
                 * sender's kernel slcan driver ignores it; its arrival also wakes a UML serial
                 * line whose transmit path otherwise waits for the next received byte */
                reply(p, (f->flags & VP_CAN_F_EXT) ? "Z\r" : "z\r");
                c->cnt.rx_frames++;
                return HAL_RECV_FRAME;
            }
            p->rx_closed++;
            reply(p, "\a");
            break;
        case HAL_SLCAN_CMD:
            p->cmds++;
            if (line[0] == '\0' || line[0] == '\a') {
                break; /* an empty line or another device's error answer: nothing to answer */
            }
            if (command(p, line) == 0) {
                reply(p, "\r");
            } else {
                p->bad_cmds++;
                reply(p, "\a");
            }
            break;
        case HAL_SLCAN_BAD:
            c->cnt.rx_dropped++;
            reply(p, "\a");
            break;
        case HAL_SLCAN_NONE:
            break;
        }
    }
    return HAL_RECV_NONE;
}

static hal_can_state_t port_state(hal_can_t *c)
{
    const hal_slcan_port_t *p = c->ctx;
    return p->open ? HAL_CAN_STATE_VIRTUAL : HAL_CAN_STATE_STOPPED;
}

static const struct hal_can_ops slcan_ops = {
    .send = port_send,
    .recv = port_recv,
    .state = port_state,
};

void hal_slcan_port_init(hal_slcan_port_t *p, const hal_slcan_io_t *io, const char *name,
                         bool open_now)
{
    memset(p, 0, sizeof *p);
    p->io = *io;
    p->open = open_now;
    p->bitrate = 8u;
    p->can.ops = &slcan_ops;
    p->can.ctx = p;
    p->can.fd = -1;
    strncpy(p->can.name, name, sizeof p->can.name - 1u);
    hal_slcan_dec_init(&p->dec);
}
