/*
 * vpctl's commands (vpctl.c: the command line; vpctl_bus.c, vpctl.h: the bus, CMD and SDO;
 * vpctl_watch.c: status and wait, from the controller's STATUS/ORBIT/LOOP frames). Each command
 * takes its arguments after the command word and returns the exit status: 0 ok, 1 no answer /
 * refused / not reached, 2 usage or bad value.
 */
#ifndef VP_VPCTL_WATCH_H
#define VP_VPCTL_WATCH_H

#include "vpctl.h" /* the bus, g_can, g_timeout, now_s */

/* a number in [lo, hi] (what names it in the message); 0 ok, -1 (message printed) */
int parse_float(const char *s, float lo, float hi, float *out, const char *what);
int parse_count(const char *s, long lo, long hi, int *out, const char *what);

int vpctl_status(int na, char **av);
int vpctl_wait(int na, char **av);

#endif
