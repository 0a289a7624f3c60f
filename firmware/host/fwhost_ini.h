/*
 * Controller parameters from an INI file (inih) and back, for vp-fw and the tuning tools.
 * Host only (reads files). Keys are the parameter names of the core's object dictionary
 * (vp-fw --list-params), in a [fw] section:
 *     [fw]
 *     phase_kp = 960      ; N m/rad
 * Every value is checked by the core's own table (type and range) as it is read, then the
 * whole set once for consistency, so that values valid only together load in any order.
 * Errors name file, line and key.
 */
#ifndef VP_FWHOST_INI_H
#define VP_FWHOST_INI_H

#include "vp/fw.h"

#include <stddef.h>
#include <stdio.h>

/* 0 ok; -1 with "FILE:LINE: message" in err (p unchanged on error) */
int fwhost_params_load_ini(vp_fw_params_t *p, const char *path, char *err, size_t errlen);
/* every parameter as an INI file that fwhost_params_load_ini() reads back to the same values */
void fwhost_params_print_ini(const vp_fw_params_t *p, FILE *f);

#endif
