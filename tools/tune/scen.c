/* vp-tune scenario files (INI, inih): every problem as "file:line: message". */
#define _GNU_SOURCE
#include "fwhost.h"
#include "tune.h"

#include <ini.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

const char *const tune_fom_names[FOM_N] = {"t_lock_s", "gamma_rms_deg", "gamma_peak_deg",
                                           "settle_s", "overshoot_deg", "torque_peak_nm",
                                           "sat_s",    "faults",        "cost"};

typedef struct {
    tune_scen_t *s;
    FILE *f;
    int line;
    char e[1024];
} ld_t;

static char *reader(char *str, int num, void *stream)
{
    ld_t *l = stream;
    char *r = fgets(str, num, l->f);
    if (r) {
        l->line++;
    }
    return r;
}

static int fail(ld_t *l, const char *fmt, const char *a, const char *b)
{
    if (!l->e[0]) {
        char m[300];
        snprintf(m, sizeof m, fmt, a, b);
        snprintf(l->e, sizeof l->e, "%s:%d: %s", l->s->path, l->line, m);
    }
    return 0;
}

/* one number at p into v[*n] (at most max), blanks after it skipped; where it stopped, or NULL */
static const char *one_number(const char *p, double *v, int *n, int max)
{
    char *end;
    double d = strtod(p, &end);
    if (end == p || !isfinite(d) || *n >= max) {
        return NULL;
    }
    v[(*n)++] = d;
    return end + strspn(end, " \t");
}

/* comma-separated numbers into v (at most max); count or -1 */
static int numbers(const char *value, double *v, int max)
{
    int n = 0;
    const char *p = value;
    while (*p) {
        if (!(p = one_number(p, v, &n, max))) {
            return -1;
        }
        if (*p == ',') {
            p++;
        } else if (*p) {
            return -1;
        }
    }
    return n;
}

/* "x:y[:z]": the colon-separated numbers into v (at most max); count or -1 */
static int colon_fields(const char *value, double *v, int max)
{
    int n = 0;
    const char *p = value;
    for (;;) {
        if (!(p = one_number(p, v, &n, max))) {
            return -1;
        }
        if (*p != ':') {
            return *p ? -1 : n;
        }
        p++;
    }
}

/* "a,b,c" or "lo:hi:n" (n evenly spaced, ends included) */
static int values(const char *value, double *v, int max)
{
    double f[3];
    if (strchr(value, ':')) {
        if (colon_fields(value, f, 3) != 3 || f[2] != floor(f[2]) || f[2] < 1 || f[2] > max ||
            (f[2] == 1 && f[0] != f[1])) {
            return -1;
        }
        int n = (int)f[2];
        for (int i = 0; i < n; i++) {
            v[i] = n == 1 ? f[0] : f[0] + (f[1] - f[0]) * i / (n - 1);
        }
        return n;
    }
    return numbers(value, v, max);
}

/* seeds: a,b,c or lo:hi:n as values(), or FIRST:LAST (every integer) */
static int seed_values(const char *value, double *v)
{
    double f[3];
    if (colon_fields(value, f, 3) == 2) {
        double lo = f[0], hi = f[1];
        if (!(lo >= 0 && hi >= lo && hi - lo < TUNE_MAX_SEEDS)) {
            return -1;
        }
        for (int i = 0; i <= (int)(hi - lo); i++) {
            v[i] = lo + i;
        }
        return (int)(hi - lo) + 1;
    }
    return values(value, v, TUNE_MAX_SEEDS);
}

static int on_run(ld_t *l, const char *name, const char *value)
{
    tune_scen_t *s = l->s;
    static double v[TUNE_MAX_SEEDS];
    int n = strcmp(name, "seeds") == 0 ? seed_values(value, v) : numbers(value, v, 1);
    if (n < 1) {
        return fail(l,
                    "%s: '%s' is not a number (list: a,b,c; range: lo:hi:n; seeds also FIRST:LAST)",
                    name, value);
    }
    if (strcmp(name, "duration") == 0 && v[0] > 0 && v[0] <= 3600) {
        s->duration = v[0];
    } else if (strcmp(name, "settle_tol_deg") == 0 && v[0] > 0) {
        s->settle_tol_deg = v[0];
    } else if (strcmp(name, "seeds") == 0) {
        for (int i = 0; i < n; i++) {
            if (v[i] < 0 || v[i] != floor(v[i])) {
                return fail(l, "%s: '%s': seeds are integers >= 0", name, value);
            }
            s->seeds[i] = (uint64_t)v[i];
        }
        s->nseeds = n;
    } else if (strcmp(name, "duration") == 0 || strcmp(name, "settle_tol_deg") == 0) {
        return fail(l, "%s = %s: out of range (duration (0, 3600] s, tolerance > 0)", name, value);
    } else {
        return fail(l, "unknown key '%s' in [run]%s", name, "");
    }
    return 1;
}

static int on_cost(ld_t *l, const char *name, const char *value)
{
    double v;
    for (int i = 0; i < FOM_COST; i++) {
        if (strcmp(name, tune_fom_names[i]) == 0) {
            if (numbers(value, &v, 1) != 1) {
                return fail(l, "%s: '%s' is not a number", name, value);
            }
            l->s->w[i] = v;
            return 1;
        }
    }
    return fail(l, "unknown figure '%s' in [cost] (t_lock_s, gamma_rms_deg, ... faults)%s", name,
                "");
}

static int on_plant(ld_t *l, const char *name, const char *value)
{
    char m[256];
    if (vp_params_set(&l->s->plant, name, value, m, sizeof m) != 0) {
        return fail(l, "%s%s", m, "");
    }
    return 1;
}

static int on_vary(ld_t *l, const char *name, const char *value)
{
    tune_scen_t *s = l->s;
    if (s->nvary >= TUNE_MAX_VARY || strlen(name) >= TUNE_KEY_LEN) {
        return fail(l, "[vary] '%s': too many variations or name too long%s", name, "");
    }
    tune_vary_t *v = &s->vary[s->nvary];
    v->n = values(value, v->v, TUNE_MAX_VALS);
    if (v->n < 1) {
        return fail(l, "%s: '%s' is not a list a,b,c or a range lo:hi:n", name, value);
    }
    snprintf(v->key, sizeof v->key, "%s", name);
    for (int i = 0; i < v->n; i++) {
        vp_params_t p = s->plant;
        char m[256], b[64];
        snprintf(b, sizeof b, "%.17g", v->v[i]);
        if (vp_params_set(&p, name, b, m, sizeof m) != 0 || vp_params_validate(&p, m, sizeof m)) {
            return fail(l, "[vary] %s = %s refused by the plant", name, b);
        }
    }
    s->nvary++;
    return 1;
}

static int on_fw(ld_t *l, const char *name, const char *value)
{
    char kv[200], nm[FWHOST_NAME_MAX], m[256];
    uint16_t index;
    float v;
    snprintf(kv, sizeof kv, "%s=%s", name, value);
    if (fwhost_param_parse_kv(kv, nm, &index, &v, m, sizeof m) != 0) {
        return fail(l, "%s%s", m, "");
    }
    if (vp_fw_param_set(&l->s->fw, index, v) != 0) {
        return fail(l, "[fw] %s = %s: out of the parameter's range", name, value);
    }
    return 1;
}

static int on_command(ld_t *l, const char *name, const char *value)
{
    tune_scen_t *s = l->s;
    double v[3];
    int n = numbers(value, v, 3);
    static const char *const names[] = {"start", "gamma", "stop"};
    static const int want[] = {3, 2, 1};
    for (int k = 0; k < 3; k++) {
        if (strcmp(name, names[k]) != 0) {
            continue;
        }
        if (n != want[k] || v[0] < 0 || s->ncmd >= TUNE_MAX_CMD ||
            (s->ncmd && v[0] < s->cmd[s->ncmd - 1].t)) {
            return fail(l,
                        "%s = %s: want start = T, HZ, DEG | gamma = T, DEG | stop = T, "
                        "T >= 0 and not before the previous command",
                        name, value);
        }
        if ((k == 0 && (v[1] <= 0 || v[1] >= 100 || fabs(v[2]) > 180)) ||
            (k == 1 && fabs(v[1]) > 180)) {
            return fail(l, "%s = %s: 0 < HZ < 100, -180 <= DEG <= 180", name, value);
        }
        tune_cmd_t *c = &s->cmd[s->ncmd++];
        c->t = v[0];
        c->kind = k;
        c->hz = k == 0 ? v[1] : 0;
        c->deg = k == 0 ? v[2] : k == 1 ? v[1] : 0;
        return 1;
    }
    return fail(l, "unknown command '%s' (start, gamma, stop)%s", name, "");
}

static int on_gain(ld_t *l, const char *value)
{
    tune_scen_t *s = l->s;
    char nm[TUNE_KEY_LEN], kv[TUNE_KEY_LEN + 4];
    double b[2];
    const char *comma = strchr(value, ',');
    size_t len = comma ? strcspn(value, " \t,") : 0;
    if (s->ngain >= TUNE_MAX_GAINS || !comma || len == 0 || len >= sizeof nm ||
        value + len + strspn(value + len, " \t") != comma || numbers(comma + 1, b, 2) != 2) {
        return fail(l, "gain = %s: want gain = NAME, LO, HI (at most 8 gains)%s", value, "");
    }
    memcpy(nm, value, len);
    nm[len] = 0;
    double lo = b[0], hi = b[1];
    snprintf(kv, sizeof kv, "%s=0", nm);
    char n2[FWHOST_NAME_MAX], m[256];
    uint16_t index;
    float f;
    if (fwhost_param_parse_kv(kv, n2, &index, &f, m, sizeof m) != 0) {
        return fail(l, "gain: unknown controller parameter '%s'%s", nm, "");
    }
    const vp_fw_obj_info_t *oi = vp_fw_obj_find(index);
    if (!(lo < hi) || !oi || lo < oi->min || hi > oi->max) {
        char r[64];
        snprintf(r, sizeof r, "%g..%g", oi ? (double)oi->min : 0.0, oi ? (double)oi->max : 0.0);
        return fail(l, "gain %s: bounds refused: want LO < HI within the parameter's range %s", nm,
                    r);
    }
    tune_gain_t *g = &s->gain[s->ngain++];
    snprintf(g->name, sizeof g->name, "%s", nm);
    g->index = index;
    g->lo = lo;
    g->hi = hi;
    return 1;
}

static int on_search(ld_t *l, const char *name, const char *value)
{
    tune_scen_t *s = l->s;
    double v;
    if (strcmp(name, "gain") == 0) {
        return on_gain(l, value);
    }
    if (strcmp(name, "method") == 0) {
        static const char *const m[] = {"none", "grid", "lhs", "nlopt"};
        for (int i = 0; i < 4; i++) {
            if (strcmp(value, m[i]) == 0) {
                s->method = i;
                return 1;
            }
        }
        return fail(l, "method = %s: want none, grid, lhs or nlopt%s", value, "");
    }
    if (strcmp(name, "algo") == 0) {
        if (strcmp(value, "bobyqa") != 0 && strcmp(value, "neldermead") != 0) {
            return fail(l, "algo = %s: want bobyqa or neldermead%s", value, "");
        }
        snprintf(s->algo, sizeof s->algo, "%s", value);
        return 1;
    }
    if (strcmp(name, "robust") == 0) {
        if (strcmp(value, "max") == 0) {
            s->robust = 100;
            return 1;
        }
        if (value[0] == 'p' && numbers(value + 1, &v, 1) == 1 && v > 0 && v <= 100) {
            s->robust = v;
            return 1;
        }
        return fail(l, "robust = %s: want max or pNN (a percentile, 0 < NN <= 100)%s", value, "");
    }
    if (numbers(value, &v, 1) != 1 || v < 0 || v != floor(v) || v > 1e6) {
        return fail(l, "%s = %s: want a whole number", name, value);
    }
    if (strcmp(name, "samples") == 0 && v >= 1) {
        s->samples = (int)v;
    } else if (strcmp(name, "maxeval") == 0) {
        s->maxeval = (int)v;
    } else if (strcmp(name, "lhs_seed") == 0) {
        s->lhs_seed = (uint64_t)v;
    } else {
        return fail(l, "unknown key '%s' in [search] or samples < 1%s", name, "");
    }
    return 1;
}

static int on_key(void *user, const char *section, const char *name, const char *value)
{
    ld_t *l = user;
    if (l->e[0]) {
        return 0;
    }
    static const struct {
        const char *sec;
        int (*fn)(ld_t *, const char *, const char *);
    } t[] = {{"run", on_run}, {"cost", on_cost},       {"plant", on_plant},  {"vary", on_vary},
             {"fw", on_fw},   {"command", on_command}, {"search", on_search}};
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++) {
        if (strcmp(section, t[i].sec) == 0) {
            return t[i].fn(l, name, value);
        }
    }
    return fail(l, "unknown section [%s] (run, cost, plant, vary, fw, command, search)%s", section,
                "");
}

static void scen_default(tune_scen_t *s, const char *path)
{
    memset(s, 0, sizeof *s);
    snprintf(s->path, sizeof s->path, "%s", path);
    s->duration = 5;
    s->settle_tol_deg = 1;
    vp_params_default(&s->plant);
    s->plant.drive_mode = VP_DRIVE_TORQUE;
    vp_fw_params_default(&s->fw);
    s->nseeds = 1;
    s->seeds[0] = 1;
    s->w[FOM_LOCK] = 1;
    s->w[FOM_RMS] = 1;
    s->w[FOM_PEAK] = 0.2;
    s->w[FOM_SETTLE] = 1;
    s->w[FOM_OVER] = 0.1;
    s->w[FOM_SAT] = 1;
    s->w[FOM_FAULT] = 100;
    s->samples = 8;
    s->maxeval = 30;
    s->robust = 100;
    s->lhs_seed = 1;
    snprintf(s->algo, sizeof s->algo, "bobyqa");
}

static int finish(tune_scen_t *s, ld_t *l, char *err, size_t errlen)
{
    char m[256];
    const char *bad = NULL;
    if (vp_params_validate(&s->plant, m, sizeof m) != 0) {
        snprintf(err, errlen, "%s: [plant]: %s", s->path, m);
        return -1;
    }
    if (vp_fw_params_check(&s->fw, &bad) != 0) {
        snprintf(err, errlen, "%s: [fw]: the controller's check refuses %s", s->path,
                 bad ? bad : "?");
        return -1;
    }
    if (s->ncmd == 0 || s->cmd[0].kind != TUNE_CMD_START) {
        snprintf(err, errlen, "%s:%d: [command] must begin with start = T, HZ, DEG", s->path,
                 l->line);
        return -1;
    }
    if (s->method != TUNE_M_NONE && s->ngain == 0) {
        snprintf(err, errlen, "%s: [search] method needs at least one gain = NAME, LO, HI",
                 s->path);
        return -1;
    }
    if (tune_nfam(s) > 100000) {
        snprintf(err, errlen, "%s: more than 100000 plant variations x seeds", s->path);
        return -1;
    }
    return 0;
}

int tune_scen_load(tune_scen_t *s, const char *path, char *err, size_t errlen)
{
    scen_default(s, path);
    static ld_t l;
    memset(&l, 0, sizeof l);
    l.s = s;
    l.f = fopen(path, "r");
    if (!l.f) {
        snprintf(err, errlen, "%s: cannot open", path);
        return -1;
    }
    int rc = ini_parse_stream(reader, &l, on_key, &l);
    fclose(l.f);
    if (l.e[0]) {
        snprintf(err, errlen, "%s", l.e);
        return -1;
    }
    if (rc != 0) {
        snprintf(err, errlen, "%s:%d: syntax error (want [section] or key = value)", path, rc);
        return -1;
    }
    return finish(s, &l, err, errlen);
}
