/*
 * slcan (LAWICEL ASCII) framing of classic CAN frames over a byte stream, and a hal/can.h
 * port on top of it. Pure C11: no OS, no heap, no stdio; the byte stream is two callbacks.
 * The MCU image uses it where no CAN controller is emulated (QEMU's USART, a host pty, the
 * sandbox kernel's slcan driver: slcand -o -c -s8 /dev/ttyS1 slcan0); host tools use the
 * codec to talk to that image.
 *
 * Lines, each ended by CR (LF is ignored):
 *   tIIILDD..   standard data frame: 3 hex id, 1 digit dlc (0-8), 2*dlc hex data
 *   TIIIIIIIILDD..  extended data frame (8 hex id)
 *   rIIIL / RIIIIIIIIL  remote frames
 * Device commands (the port answers CR = ok, BEL = error): O open, C close, S0..S8 bit
 * rate, L listen-only open, V version, N serial number, F status flags, Z timestamps (off
 * only), X/W/M/m (accepted, no effect). Frames pass only while the channel is open; each
 * frame line received is answered z (T: Z), as LAWICEL adapters do, BEL while closed.
 */
#ifndef HAL_SLCAN_H
#define HAL_SLCAN_H

#include "hal/can.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define HAL_SLCAN_LINE_MAX 32 /* longest line: T + 8 id + dlc + 16 data + 4 time + CR = 30 */

/* the line of f, CR included, into out[HAL_SLCAN_LINE_MAX]; returns its length, 0 when f
 * cannot be sent on classic CAN (dlc > 8, id too wide, error frame) */
size_t hal_slcan_encode(const vp_can_frame_t *f, char *out);

typedef enum {
    HAL_SLCAN_NONE = 0, /* no line completed yet */
    HAL_SLCAN_FRAME,    /* a frame line: *f */
    HAL_SLCAN_CMD,      /* another line (a command or an answer): *line, NUL-terminated;
                         * a BEL (error answer) ends a line too and gives "\a" */
    HAL_SLCAN_BAD       /* a malformed frame line or an overlong line: counted, dropped */
} hal_slcan_event_t;

typedef struct {
    char line[HAL_SLCAN_LINE_MAX + 1];
    uint8_t n;
    bool overlong;
    uint32_t lines, bad_lines, overlong_lines;
} hal_slcan_dec_t;

void hal_slcan_dec_init(hal_slcan_dec_t *d);
/* one received byte; at the end of a line returns what it held */
hal_slcan_event_t hal_slcan_dec_byte(hal_slcan_dec_t *d, uint8_t c, vp_can_frame_t *f,
                                     const char **line);
/* a whole line without its CR (tests, tools): HAL_SLCAN_FRAME with *f or HAL_SLCAN_BAD, or
 * HAL_SLCAN_CMD for anything that is not a frame line */
hal_slcan_event_t hal_slcan_parse(const char *line, size_t n, vp_can_frame_t *f);

/* ---- a hal/can.h port over a byte stream (the device side of slcan) ---------------- */
typedef struct {
    int (*getc)(void *ctx, uint8_t *c);                /* 1 a byte, 0 nothing queued */
    void (*write)(void *ctx, const void *b, size_t n); /* queue bytes for sending */
    void *ctx;
} hal_slcan_io_t;

typedef struct {
    hal_can_t can; /* hal_can_send/recv/state on &port.can */
    hal_slcan_io_t io;
    hal_slcan_dec_t dec;
    bool open, listen_only;
    uint8_t bitrate;                        /* S0..S8 code, 8 = 1 Mbit/s */
    uint32_t cmds, bad_cmds, opens, closes; /* closes: every C command */
    uint32_t rx_closed; /* frame lines received while the channel was closed (dropped) */
} hal_slcan_port_t;

/* the port starts closed unless open_now (a link without a host-side setup) */
void hal_slcan_port_init(hal_slcan_port_t *p, const hal_slcan_io_t *io, const char *name,
                         bool open_now);

#endif
