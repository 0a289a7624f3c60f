/* vp-mon's outputs: text snapshot, JSON lines, CSV trace, the table, the terminal view. */
#ifndef VP_MON_OUT_H
#define VP_MON_OUT_H

#include "mon.h"

#include <stdio.h>

/* "LOCKED", "0.01 deg", "94.25 rad/s", "1" into buf */
void mon_fmt_value(const mon_sig_t *s, int64_t raw, bool unit, char *buf, size_t cap);
/* the physical value as a number, whether or not the value table names it ("3" for LOCKED):
 * the JSON signals and the CSV columns */
void mon_fmt_number(const mon_sig_t *s, int64_t raw, bool unit, char *buf, size_t cap);
/* the values of frame i, "Name=value unit" separated by two blanks; the E2E counter and
 * CRC left out (they are the E2E columns); "-" before the first good frame */
void mon_fmt_values(const mon_t *m, size_t i, char *buf, size_t cap);
/* the nodes' line: NMT state, heartbeat age; for the firmware its state, fault, drives and
 * latched faults; the last EMCY */
void mon_fmt_node(const mon_t *m, uint8_t node, char *buf, size_t cap);

/* plain text, the same content as the terminal view; source names the interface or file */
void mon_print_text(FILE *o, const mon_t *m, const char *source);
/* one JSON object on one line */
void mon_print_json(FILE *o, const mon_t *m, const char *source);
/* the frame and signal table: MSG and SIG lines (vp-mon --list) */
void mon_print_list(FILE *o);
/* CSV trace of one frame: the header, then one row per accepted frame */
void mon_csv_header(FILE *o, size_t msg);
void mon_csv_row(FILE *o, const mon_t *m, size_t msg);

/* terminal view (ncurses); 0 ok, -1 no terminal */
int mon_tui_open(char *err, size_t errlen);
/* draws the model; returns the key pressed ('q', 'r', ...) or 0 */
int mon_tui_draw(const mon_t *m, const char *source, const char *status);
void mon_tui_close(void);

#endif
