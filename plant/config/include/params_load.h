/*
 * Plant parameters from the outside world: a preset, an INI file (inih) and
 * KEY=VALUE overrides, in that order, then validated. INI sections map to key
 * prefixes: [drive] mode = torque  ->  "drive.mode"; [plant]/[machine] hold bare
 * keys; [sim] (vp-sim's run options) is skipped. The one loader used by
 * vp-sim, vp-plant and the tools, so that a file means the same everywhere.
 */
#ifndef VP_PARAMS_LOAD_H
#define VP_PARAMS_LOAD_H

#include "vp/model.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 0 ok, -1 with a message naming the file/line/key */
int vp_params_load_ini(vp_params_t *p, const char *path, char *err, size_t errlen);
/* "key=value" */
int vp_params_set_kv(vp_params_t *p, const char *kv, char *err, size_t errlen);
/* preset (may be NULL), then config file (may be NULL), then sets; validates. 0 ok, -1 */
int vp_params_build(vp_params_t *p, const char *preset, const char *config, const char *const *sets,
                    int nsets, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
