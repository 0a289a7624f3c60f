/* Controller parameters <-> INI (inih); see fwhost_ini.h. */
#include "fwhost_ini.h"

#include "fwhost.h"

#include <ini.h>
#include <stdio.h>
#include <string.h>

#define MAX_KEYS 128

typedef struct {
    char kv[MAX_KEYS][160];
    int n;
    char e[200]; /* first error of the handler (inih returns its line) */
} load_t;

static int on_key(void *user, const char *section, const char *name, const char *value)
{
    load_t *l = user;
    if (l->e[0]) {
        return 0; /* inih goes on after an error: keep the first message, take no more keys */
    }
    if (strcmp(section, "fw") != 0) {
        snprintf(l->e, sizeof l->e, "key '%s' outside the [fw] section (section '%s')", name,
                 section);
        return 0;
    }
    if (l->n >= MAX_KEYS) {
        snprintf(l->e, sizeof l->e, "more than %d keys", MAX_KEYS);
        return 0;
    }
    size_t len = strlen(name);
    for (int i = 0; i < l->n; i++) {
        if (strncmp(l->kv[i], name, len) == 0 && l->kv[i][len] == '=') {
            snprintf(l->e, sizeof l->e, "'%s' given twice", name);
            return 0;
        }
    }
    if ((size_t)snprintf(l->kv[l->n], sizeof l->kv[0], "%s=%s", name, value) >= sizeof l->kv[0]) {
        snprintf(l->e, sizeof l->e, "'%s': value too long", name);
        return 0;
    }
    l->n++;
    return 1;
}

/* line of "NAME =" in the file (inih's handler has no line number in Debian's build) */
static int line_of(const char *path, const char *kv)
{
    const char *eq = strchr(kv, '=');
    size_t len = (size_t)(eq - kv);
    FILE *f = fopen(path, "r");
    char buf[512];
    int ln = 0, found = 0;
    while (f && !found && fgets(buf, sizeof buf, f)) {
        ln++;
        const char *s = buf + strspn(buf, " \t");
        if (strncmp(s, kv, len) == 0 && (s[len] == '=' || s[len] == ' ' || s[len] == '\t')) {
            found = 1;
        }
    }
    if (f) {
        fclose(f);
    }
    return found ? ln : 0;
}

int fwhost_params_load_ini(vp_fw_params_t *p, const char *path, char *err, size_t errlen)
{
    static load_t l; /* large: not on the stack */
    memset(&l, 0, sizeof l);
    int rc = ini_parse(path, on_key, &l);
    if (rc == -1) {
        snprintf(err, errlen, "%s: cannot open", path);
        return -1;
    }
    if (rc != 0) {
        snprintf(err, errlen, "%s:%d: %s", path, rc, l.e[0] ? l.e : "syntax error");
        return -1;
    }
    /* every value with its type and range check, then the whole set once for consistency
     * (values that are valid only together load in any order) */
    vp_fw_params_t np = *p;
    for (int i = 0; i < l.n; i++) {
        char name[FWHOST_NAME_MAX], msg[256];
        uint16_t index;
        float v;
        if (fwhost_param_parse_kv(l.kv[i], name, &index, &v, msg, sizeof msg) != 0) {
            snprintf(err, errlen, "%s:%d: %s", path, line_of(path, l.kv[i]), msg);
            return -1;
        }
        uint32_t ab = vp_fw_param_set(&np, index, v);
        if (ab != 0) {
            snprintf(err, errlen, "%s:%d: %s = %g refused: %s (SDO abort 0x%08X)", path,
                     line_of(path, l.kv[i]), name, (double)v, fwhost_sdo_abort_str(ab),
                     (unsigned)ab);
            return -1;
        }
    }
    const char *bad = NULL;
    if (vp_fw_params_check(&np, &bad) != 0) {
        snprintf(err, errlen, "%s: the parameters are inconsistent: check fails on %s", path,
                 bad ? bad : "?");
        for (int i = 0; bad && i < l.n; i++) {
            size_t len = strlen(bad);
            if (strncmp(l.kv[i], bad, len) == 0 && l.kv[i][len] == '=') {
                snprintf(err, errlen, "%s:%d: %s: inconsistent with the other parameters", path,
                         line_of(path, l.kv[i]), bad);
                break;
            }
        }
        return -1;
    }
    *p = np;
    return 0;
}

void fwhost_params_print_ini(const vp_fw_params_t *p, FILE *f)
{
    fprintf(f,
            "; vibrophase controller parameters (vp-fw --config): each key with its meaning,\n"
            "; [unit, range, default, access] from the controller's table (vp-fw --list-params).\n"
            "; Also writable at run time over SDO (vpctl set).\n"
            "[fw]\n");
    if (vp_fw_params_check(p, NULL) != 0) {
        fprintf(f, "; (parameters inconsistent)\n");
        return;
    }
    for (size_t i = 0; vp_fw_obj_info(i); i++) {
        const vp_fw_obj_info_t *o = vp_fw_obj_info(i);
        float v;
        if ((o->flags & VP_FW_OBJ_RO) || vp_fw_param_get(p, o->index, &v) != 0) {
            continue;
        }
        char d[FWHOST_NUM_MAX], lo[FWHOST_NUM_MAX], hi[FWHOST_NUM_MAX];
        fprintf(f, "; %s [%s%s%s .. %s, default %s, %s]\n", o->help, o->unit,
                o->unit[0] ? ", " : "", fwhost_num_str(o->min, lo), fwhost_num_str(o->max, hi),
                fwhost_num_str(o->def, d), fwhost_obj_access_str(o));
        fprintf(f, "%-20s = %.9g\n", o->name, (double)v);
    }
}
