/*
 * Plant parameters as text, from the one table of plant/model (vp/params.h): KEY=VALUE values,
 * event schedules, messages for the model's structured check results, presets by name, and the
 * lists and docs (--list-params, --help, --print-ini, the README's parameter table). The model
 * itself never parses or formats text; every program and tool goes through here, so that a key
 * means the same everywhere.
 */
#ifndef VP_PARAMS_TEXT_H
#define VP_PARAMS_TEXT_H

#include "vp/model.h"

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* table id of key, -1 unknown */
int vp_params_find(const char *key);
/* text (in the key's unit) -> value in struct units; 0 ok, -1 with message naming the key */
int vp_params_parse(int id, const char *text, vp_pvalue_t *v, char *err, size_t errlen);
/* value (struct units) -> text in the key's unit, as --print-ini writes it */
void vp_params_format(int id, vp_pvalue_t v, char *buf, size_t len);
/* the allowed range of a key as text, e.g. "> 0 and <= 1e+06", with its conditions on others */
void vp_params_format_range(int id, char *buf, size_t len);

/* key = value into p (not validated as a whole); "event" appends to the schedule, "event.N" sets
 * slot N ("t_s key value"). 0 ok, -1 with message */
int vp_params_set(vp_params_t *p, const char *key, const char *value, char *err, size_t errlen);
/* current value of key as text; 0 ok, -1 unknown key */
int vp_params_get(const vp_params_t *p, const char *key, char *buf, size_t buflen);

/* vp_params_check with its message: 0 valid, -1 with message naming the key and its range */
int vp_params_validate(const vp_params_t *p, char *err, size_t errlen);
void vp_param_err_format(const vp_param_err_t *e, char *buf, size_t len);
/* vp_plant_init / vp_plant_set_value with messages */
int vp_plant_start(vp_plant_t *pl, const vp_params_t *p, char *err, size_t errlen);
int vp_plant_set_param(vp_plant_t *pl, const char *key, const char *value, char *err,
                       size_t errlen);

/* presets by name: 0 applied, -1 unknown name; description NULL for an unknown name */
int vp_params_preset(vp_params_t *p, const char *name);
const char *vp_params_preset_description(const char *name);

/* the table as text: --list-params (key, value in p, unit, range, help), the parameter part of a
 * --help text, the parameter sections and the [event] section of --print-ini, and the
 * Markdown table of plant/README.md */
void vp_params_print_list(FILE *f, const vp_params_t *p);
void vp_params_print_help(FILE *f);
void vp_params_print_presets(FILE *f);
void vp_params_print_ini(FILE *f, const vp_params_t *p);
void vp_params_print_ini_events(FILE *f, const vp_params_t *p);
void vp_params_print_markdown(FILE *f);

#ifdef __cplusplus
}
#endif
#endif
