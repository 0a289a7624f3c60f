/*
 * Plant parameters from the outside world: a preset, an INI file (inih) and
 * KEY=VALUE overrides, in that order, then validated. INI sections map to key
 * prefixes: [drive] mode = torque  ->  "drive.mode"; [plant]/[machine] hold bare
 * keys; [sim] (vp-sim's run options) is skipped. The one loader used by
 * vp-sim, vp-plant and the tools, so that a file means the same everywhere.
 */
#ifndef VP_PARAMS_LOAD_H
#define VP_PARAMS_LOAD_H

#include "params_text.h"
#include "vp/model.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 0 ok, -1 with a message naming the file, line and key */
int vp_params_load_ini(vp_params_t *p, const char *path, char *err, size_t errlen);
/* A program's own section (e.g. vp-sim's [sim] run options): called for every key of a section
 * named `section`; returns 0 when taken, -1 with a message in err (the load fails). */
typedef int (*vp_ini_section_fn)(void *user, const char *name, const char *value, char *err,
                                 size_t errlen);
/* vp_params_load_ini, with the keys of [section] handed to fn instead of being skipped */
int vp_params_load_ini_ex(vp_params_t *p, const char *path, const char *section,
                          vp_ini_section_fn fn, void *user, char *err, size_t errlen);
/* "key=value" */
/* a message made printable in place (binary input quoted in it: bytes outside 0x20..0x7e
 * become \\xNN), cut to cap */
void vp_params_msg_printable(char *msg, size_t cap);
int vp_params_set_kv(vp_params_t *p, const char *kv, char *err, size_t errlen);
/* preset (may be NULL), then config file (may be NULL), then sets; validates. 0 ok, -1 */
int vp_params_build(vp_params_t *p, const char *preset, const char *config, const char *const *sets,
                    int nsets, char *err, size_t errlen);
/* a plant on the bus (vp-plant, vp-loop): the defaults with torque-driven crank drives (the
 * controller commands the torques), then as vp_params_build; a failure is printed as
 * "PROG: message" on stderr. 0 ok, -1 */
int vp_params_build_node(vp_params_t *p, const char *prog, const char *preset, const char *config,
                         const char *const *sets, int nsets);

#ifdef __cplusplus
}
#endif
#endif
