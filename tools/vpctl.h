/*
 * vpctl's talk with the controller (vpctl_bus.c): the bus, commands confirmed by their ACK and
 * SDO requests, both sealed with the controller's freshness value learned from its FRESH and
 * ACK frames (vp/proto.h, "freshness").
 */
#ifndef VP_VPCTL_H
#define VP_VPCTL_H

#include "hal/can.h"

#include <stdint.h>

extern hal_can_t g_can;
extern double g_timeout; /* seconds; < 0: not given (each command has its default) */
extern const char *g_iface;
extern int g_open;

/* the bus is opened on first use, after the command line has been checked; 0 ok, -1 */
int bus(void);
double now_s(void);
/* a CMD (mode: VP_MODE_* with F_MODE, or -1), confirmed by its ACK: 0 done, 1 refused/none */
int send_cmd(uint8_t code, int mode, int have_hz, float hz, int have_gamma, float gamma);
/* one SDO request (a download sealed); 0 ok, -1 no answer or error, -2 abort (printed) */
int sdo(uint8_t cs, uint16_t index, uint32_t data, uint32_t *out);

#endif
