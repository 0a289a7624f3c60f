/* vp-fw's parts: its options, what it opens, and its loops (vp_fw_loop.c). */
#ifndef VP_FW_PROG_H
#define VP_FW_PROG_H

#include "fwhost.h"
#include "hal/can.h"
#include "hal/log.h"

#include <stdint.h>
#include <stdio.h>

typedef struct {
    const char *iface, *logpath, *sumpath, *bbpath;
    int timer, timer_free, quiet, autostart, print_ini, have_seed;
    long idle_ms, peer_timeout_ms;
    uint64_t seed; /* --seed: the boot token from it (have_seed) instead of getrandom */
    float as_hz, as_deg;
    double time_scale, clock_ppm, clock_phase; /* own timer; phase < 0: random */
} fw_opts_t;

/* everything the program opens; zero-initialised nothing is open */
typedef struct {
    fwhost_t h;
    fwhost_timer_t timer;
    hal_can_t can;
    int have_can;
    hal_canrec_t rec;
    uint64_t rx_frames, tx_frames, tx_fail;
    uint64_t tx_retries; /* lockstep: attempts again after a full transmit queue */
    uint64_t send_t0_ns; /* the present step's first send attempt */
    const fw_opts_t *o;
    int rc; /* exit status so far */
} fw_prog_t;

/* the loops until a stop request or a receive error: stepping on the plant's SYNC/ENC, or on
 * the controller's own timer */
void vp_fw_run_sync(fw_prog_t *p);
void vp_fw_run_timer(fw_prog_t *p);
/* the JSON summary (fp) and the closing line on stderr */
void vp_fw_summary(FILE *fp, void *prog);
void vp_fw_report(const fw_prog_t *p);

#endif
