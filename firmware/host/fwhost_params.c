/* Controller parameters as text on the host: names, NAME=VALUE, the SDO abort texts, and the
 * tables of vp-fw --list-params and --params-md, all from the core's one table
 * (vp_fw_obj_info: firmware/core/src/fw_params.def, fw_diag.def). */
#include "fwhost.h"
#include "vp/canlog.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int fwhost_param_find(const char *name, uint16_t *index)
{
    for (size_t i = 0; vp_fw_obj_info(i); i++) {
        if (strcmp(vp_fw_obj_info(i)->name, name) == 0) {
            *index = vp_fw_obj_info(i)->index;
            return 0;
        }
    }
    return -1;
}

const char *fwhost_sdo_abort_str(uint32_t code)
{
    switch (code) {
    case 0:
        return "ok";
    case VP_SDO_ABORT_NO_OBJECT:
        return "no such object";
    case VP_SDO_ABORT_RANGE:
        return "value out of range";
    case VP_SDO_ABORT_READONLY:
        return "read only";
    case VP_SDO_ABORT_STATE:
        return "not writable in the present state";
    case VP_SDO_ABORT_CS:
        return "unknown command specifier";
    case VP_SDO_ABORT_TYPE:
        return "type/length mismatch";
    default:
        return "abort";
    }
}

int fwhost_param_parse_kv(const char *kv, char name[FWHOST_NAME_MAX], uint16_t *index, float *value,
                          char *err, size_t errlen)
{
    const char *eq = strchr(kv, '=');
    size_t len = eq ? (size_t)(eq - kv) : 0;
    char q[96];
    if (!eq || len == 0 || len >= FWHOST_NAME_MAX) {
        snprintf(err, errlen, "'%s': expected NAME=VALUE",
                 vp_canlog_quote(q, sizeof q, kv, strlen(kv)));
        return -1;
    }
    memcpy(name, kv, len);
    name[len] = '\0';
    if (fwhost_param_find(name, index) != 0 || *index >= VP_FW_OD_DIAG) {
        snprintf(err, errlen, "unknown controller parameter '%s' (see vp-fw --list-params)",
                 vp_canlog_quote(q, sizeof q, name, len));
        return -1;
    }
    char *end;
    float v = strtof(eq + 1, &end);
    if (*end || end == eq + 1 || !isfinite(v)) {
        snprintf(err, errlen, "%s: '%s' is not a number", name,
                 vp_canlog_quote(q, sizeof q, eq + 1, strlen(eq + 1)));
        return -1;
    }
    *value = v;
    return 0;
}

int fwhost_param_set_kv(vp_fw_params_t *p, const char *kv, char *err, size_t errlen)
{
    char name[FWHOST_NAME_MAX];
    uint16_t index;
    float v;
    if (fwhost_param_parse_kv(kv, name, &index, &v, err, errlen) != 0) {
        return -1;
    }
    if (vp_fw_params_check(p, NULL) != 0) {
        snprintf(err, errlen, "controller parameters inconsistent before setting %s", name);
        return -1;
    }
    /* the value with its type and range check, then the whole set for consistency */
    vp_fw_params_t np = *p;
    uint32_t ab = vp_fw_param_set(&np, index, v);
    const char *bad = NULL;
    if (ab == 0 && vp_fw_params_check(&np, &bad) != 0) {
        snprintf(err, errlen,
                 "%s = %g refused: in range, but inconsistent with the other "
                 "parameters (check fails on %s)",
                 name, (double)v, bad ? bad : "?");
        return -1;
    }
    if (ab != 0) {
        snprintf(err, errlen, "%s = %g refused: %s (SDO abort 0x%08X)", name, (double)v,
                 fwhost_sdo_abort_str(ab), (unsigned)ab);
        return -1;
    }
    *p = np;
    return 0;
}

const char *fwhost_num_str(float v, char buf[FWHOST_NUM_MAX])
{
    if (floorf(v) == v && fabsf(v) < 1e15f) {
        snprintf(buf, FWHOST_NUM_MAX, "%.0f", (double)v);
        return buf;
    }
    for (int prec = 6; prec < 9; prec++) { /* the shortest that reads back to v */
        snprintf(buf, FWHOST_NUM_MAX, "%.*g", prec, (double)v);
        if (strtof(buf, NULL) == v) {
            return buf;
        }
    }
    snprintf(buf, FWHOST_NUM_MAX, "%.9g", (double)v);
    return buf;
}

const char *fwhost_obj_type_str(const vp_fw_obj_info_t *o)
{
    switch (o->type) {
    case VP_FW_TYPE_REAL32:
        return "REAL32";
    case VP_FW_TYPE_UNSIGNED32:
        return "UNSIGNED32";
    case VP_FW_TYPE_INTEGER32:
        return "INTEGER32";
    default:
        return "?";
    }
}

const char *fwhost_obj_access_str(const vp_fw_obj_info_t *o)
{
    if (o->flags & VP_FW_OBJ_RO) {
        return "ro";
    }
    if (o->flags & VP_FW_OBJ_RUNLOCK) {
        return "rw, not running";
    }
    if (o->flags & VP_FW_OBJ_ORBITLOCK) {
        return "rw, phase mode";
    }
    return "rw";
}

void fwhost_params_list(FILE *f)
{
    char d[FWHOST_NUM_MAX], lo[FWHOST_NUM_MAX], hi[FWHOST_NUM_MAX];
    fprintf(f, "%-22s %-6s %-10s %-15s %12s %12s %12s  %-11s %s\n", "name", "index", "type",
            "access", "default", "min", "max", "unit", "meaning");
    for (size_t i = 0; vp_fw_obj_info(i); i++) {
        const vp_fw_obj_info_t *o = vp_fw_obj_info(i);
        bool ro = (o->flags & VP_FW_OBJ_RO) != 0;
        fprintf(f, "%-22s 0x%04X %-10s %-15s %12s %12s %12s  %-11s %s\n", o->name,
                (unsigned)o->index, fwhost_obj_type_str(o), fwhost_obj_access_str(o),
                ro ? "-" : fwhost_num_str(o->def, d), ro ? "-" : fwhost_num_str(o->min, lo),
                ro ? "-" : fwhost_num_str(o->max, hi), o->unit, o->help);
    }
    fprintf(f, "\nEvery object is sub-index 0 and travels over SDO 0x602/0x582 in its own type "
               "(UNSIGNED32, INTEGER32\nas integers, exact; REAL32); writes must be sealed "
               "with the controller's freshness value\n(protocol/README.md) and are refused "
               "out of range or inconsistent with the other parameters.\nThe EDS: "
               "protocol/vibrophase_fw.eds (vp-fw --eds).\n");
}

/* s as a Markdown table cell: '|' escaped */
static void md_cell(FILE *f, const char *s)
{
    fputs("| ", f);
    for (; *s; s++) {
        if (*s == '|') {
            fputc('\\', f);
        }
        fputc(*s, f);
    }
    fputc(' ', f);
}

void fwhost_params_print_md(FILE *f)
{
    fprintf(f, "| index | parameter | type | access | default | range | unit | meaning |\n"
               "|---|---|---|---|---|---|---|---|\n");
    for (size_t i = 0; vp_fw_obj_info(i); i++) {
        const vp_fw_obj_info_t *o = vp_fw_obj_info(i);
        if (!(o->flags & VP_FW_OBJ_RO)) {
            char d[FWHOST_NUM_MAX], lo[FWHOST_NUM_MAX], hi[FWHOST_NUM_MAX];
            fprintf(f, "| 0x%04X | `%s` | %s | %s | %s | %s … %s ", (unsigned)o->index, o->name,
                    fwhost_obj_type_str(o), fwhost_obj_access_str(o), fwhost_num_str(o->def, d),
                    fwhost_num_str(o->min, lo), fwhost_num_str(o->max, hi));
            md_cell(f, o->unit);
            md_cell(f, o->help);
            fputs("|\n", f);
        }
    }
    fprintf(f, "\n| index | diagnostic (read-only) | type | unit | meaning |\n"
               "|---|---|---|---|---|\n");
    for (size_t i = 0; vp_fw_obj_info(i); i++) {
        const vp_fw_obj_info_t *o = vp_fw_obj_info(i);
        if (o->flags & VP_FW_OBJ_RO) {
            fprintf(f, "| 0x%04X | `%s` | %s ", (unsigned)o->index, o->name,
                    fwhost_obj_type_str(o));
            md_cell(f, o->unit);
            md_cell(f, o->help);
            fputs("|\n", f);
        }
    }
}
