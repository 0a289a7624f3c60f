/* vp-plant's parts: its options, what it opens, and its outputs (vp_plant_out.c). */
#ifndef VP_PLANT_PROG_H
#define VP_PLANT_PROG_H

#include "hal/can.h"
#include "hal/cli.h"
#include "hal/log.h"
#include "vp/gstats.h"
#include "vp/prun.h"

#include <stdint.h>
#include <stdio.h>

typedef struct {
    const char *iface, *config, *preset, *logpath, *bbpath, *log_iface, *csvpath, *sumpath;
    uint64_t max_ticks;
    double duration;
    int realtime, quiet, csv_every, list_params;
    long peer_timeout_ms, wdg_ms, wait_peer_ms, reask_ms;
    double time_scale;
    hal_cli_list_t sets;
} plant_opts_t;

/* everything the program opens; zero-initialised nothing is open */
typedef struct {
    vp_pnode_t pn;
    vp_prun_t run;
    vp_gstats_t gs;
    hal_can_t can;
    int have_can;
    hal_canrec_t rec;
    FILE *csv;
    const plant_opts_t *o;
    uint64_t wdg_reported; /* watchdog trips already reported */
    double wall_s;         /* of the tick loop */
    int rc;                /* exit status so far */
} plant_prog_t;

/* CSV of the plant's truth: header, and one row after a tick */
void vp_plant_csv_header(FILE *fp);
void vp_plant_csv_row(FILE *fp, const vp_pnode_t *pn);
/* the JSON summary (fp) and the closing line on stderr */
void vp_plant_summary(FILE *fp, void *plant);
void vp_plant_report(const plant_prog_t *vp);

#endif
