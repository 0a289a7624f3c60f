/*
 * vpctl's commands (vpctl.c: the command line, the bus, CMD and SDO; vpctl_watch.c: status and
 * wait, from the controller's STATUS/ORBIT/LOOP frames). Each command takes its arguments
 * after the command word and returns the exit status: 0 ok, 1 no answer / refused / not
 * reached, 2 usage or bad value.
 */
#ifndef VP_VPCTL_WATCH_H
#define VP_VPCTL_WATCH_H

#include "hal/can.h"

extern hal_can_t g_can;
extern double g_timeout; /* seconds; < 0: not given (each command has its default) */

/* the bus is opened on first use, after the command line has been checked; 0 ok, -1 */
int bus(void);
double now_s(void);
/* a number in [lo, hi] (what names it in the message); 0 ok, -1 (message printed) */
int parse_float(const char *s, float lo, float hi, float *out, const char *what);
int parse_count(const char *s, long lo, long hi, int *out, const char *what);

int vpctl_status(int na, char **av);
int vpctl_wait(int na, char **av);

#endif
