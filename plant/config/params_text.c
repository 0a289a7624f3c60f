/* Plant parameters as text: parsing, formatting, messages, presets by name. See params_text.h. */
#include "params_text.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const vp_param_desc_t *desc(int id, size_t *n_out)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    if (n_out) {
        *n_out = n;
    }
    return id >= 0 && (size_t)id < n ? &t[id] : NULL;
}

int vp_params_find(const char *key)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    for (size_t i = 0; i < n; i++) {
        if (strcmp(key, t[i].key) == 0) {
            return (int)i;
        }
    }
    return -1;
}

static int fail(char *err, size_t errlen, const char *fmt, const char *a, const char *b)
{
    if (err && errlen) {
        snprintf(err, errlen, fmt, a, b);
    }
    return -1;
}

static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s) {
        return -1;
    }
    if (errno == ERANGE) {
        return -2; /* a number, but outside a double's normal range (overflow or underflow) */
    }
    while (*end == ' ' || *end == '\t') {
        end++;
    }
    if (*end) {
        return -1;
    }
    *out = v;
    return 0;
}

/* "a, b or c" */
static void names_text(const char *const *names, char *buf, size_t len)
{
    size_t k = 0, used = 0;
    buf[0] = '\0';
    while (names[k]) {
        k++;
    }
    for (size_t i = 0; i < k && used < len; i++) {
        const char *sep = i == 0 ? "" : (i + 1 == k ? " or " : ", ");
        int w = snprintf(buf + used, len - used, "%s%s", sep, names[i]);
        used += w > 0 ? (size_t)w : 0u;
    }
}

static int parse_uint(const vp_param_desc_t *d, const char *text, vp_pvalue_t *v, char *err,
                      size_t errlen)
{
    char *end;
    errno = 0;
    if (text[0] == '-') {
        return fail(err, errlen, "%s: \"%s\" must be a non-negative integer", d->key, text);
    }
    unsigned long long u = strtoull(text, &end, 0);
    if (end == text || *end || errno) {
        return fail(err, errlen, "%s: \"%s\" is not an integer", d->key, text);
    }
    if (d->type == VP_PT_U32 && u > 0xFFFFFFFFull) {
        return fail(err, errlen, "%s: \"%s\" must be 0..4294967295", d->key, text);
    }
    v->u = (uint64_t)u;
    return 0;
}

int vp_params_parse(int id, const char *text, vp_pvalue_t *v, char *err, size_t errlen)
{
    const vp_param_desc_t *d = desc(id, NULL);
    if (!d || !text) {
        return fail(err, errlen, "missing key or value%s%s", "", "");
    }
    switch (d->type) {
    case VP_PT_DBL: {
        double x;
        const int pr = parse_double(text, &x);
        if (pr == -2) {
            return fail(err, errlen,
                        "%s: \"%s\" is out of range: its magnitude is outside a double's normal "
                        "range (2.2e-308 .. 1.8e308)",
                        d->key, text);
        }
        if (pr || !isfinite(x)) {
            return fail(err, errlen, "%s: \"%s\" is not a finite number", d->key, text);
        }
        v->d = x * d->scale;
        return 0;
    }
    case VP_PT_U32:
    case VP_PT_U64:
        return parse_uint(d, text, v, err, errlen);
    case VP_PT_INT: {
        char *end;
        errno = 0;
        long n = strtol(text, &end, 0);
        if (end == text || *end || errno || n < -1000000000L || n > 1000000000L) {
            return fail(err, errlen, "%s: \"%s\" is not an integer", d->key, text);
        }
        v->i = n;
        return 0;
    }
    case VP_PT_ENUM:
        for (int k = 0; d->enum_names[k]; k++) {
            if (strcmp(text, d->enum_names[k]) == 0) {
                v->i = k;
                return 0;
            }
        }
        char names[96], fmt[160];
        names_text(d->enum_names, names, sizeof names);
        snprintf(fmt, sizeof fmt, "%%s: \"%%s\" must be %s", names);
        return fail(err, errlen, fmt, d->key, text);
    }
    return -1;
}

void vp_params_format(int id, vp_pvalue_t v, char *buf, size_t len)
{
    const vp_param_desc_t *d = desc(id, NULL);
    if (!d) {
        snprintf(buf, len, "?");
        return;
    }
    switch (d->type) {
    case VP_PT_DBL:
        snprintf(buf, len, "%.12g", v.d / d->scale);
        break;
    case VP_PT_INT:
        snprintf(buf, len, "%lld", (long long)v.i);
        break;
    case VP_PT_U32:
    case VP_PT_U64:
        snprintf(buf, len, "%llu", (unsigned long long)v.u);
        break;
    case VP_PT_ENUM: {
        int k = 0;
        while (k < v.i && d->enum_names[k]) {
            k++;
        }
        snprintf(buf, len, "%s", v.i >= 0 && d->enum_names[k] ? d->enum_names[k] : "?");
        break;
    }
    }
}

/* the range without the conditions on other keys */
static void own_range(const vp_param_desc_t *d, char *buf, size_t len)
{
    if (d->type == VP_PT_ENUM) {
        names_text(d->enum_names, buf, len);
        return;
    }
    if (d->flags & VP_PF_ANY) {
        snprintf(buf, len, "%s", d->type == VP_PT_DBL ? "finite" : "any");
        return;
    }
    if (d->type != VP_PT_DBL) {
        if (d->lo == 0.0 && d->hi == 1.0) {
            snprintf(buf, len, "0 or 1");
        } else {
            snprintf(buf, len, "%.0f..%.0f", d->lo, d->hi);
        }
        return;
    }
    int w = snprintf(buf, len, "%s %g", (d->flags & VP_PF_LO_OPEN) ? ">" : ">=", d->lo / d->scale);
    if (!(d->flags & VP_PF_NO_HI) && w > 0 && (size_t)w < len) {
        snprintf(buf + w, len - (size_t)w, " and <= %g", d->hi / d->scale);
    }
}

void vp_params_format_range(int id, char *buf, size_t len)
{
    const vp_param_desc_t *d = desc(id, NULL);
    if (!d) {
        snprintf(buf, len, "?");
        return;
    }
    own_range(d, buf, len);
    size_t used = strlen(buf);
    if (d->cross && used < len) {
        snprintf(buf + used, len - used, ", %s", d->cross);
    }
}

/* ---- events: "t_s key value" ---- */
static int parse_event(vp_event_t *e, const char *value, char *err, size_t errlen)
{
    char buf[128];
    if (strlen(value) >= sizeof buf) {
        return fail(err, errlen, "event: value too long: %s%s", value, "");
    }
    strcpy(buf, value);
    char *tok[3] = {NULL, NULL, NULL};
    int nt = 0;
    for (char *c = buf; *c && nt < 3;) {
        while (*c == ' ' || *c == '\t' || (nt > 0 && *c == '=')) {
            *c++ = 0;
        }
        if (!*c) {
            break;
        }
        tok[nt++] = c;
        while (*c && *c != ' ' && *c != '\t' && !(nt > 1 && *c == '=')) {
            c++;
        }
    }
    char *ts = tok[0], *k = tok[1], *v = tok[2];
    double t;
    if (!v || parse_double(ts, &t) || !isfinite(t) || t < 0) {
        return fail(err, errlen,
                    "event: \"%s\" must be \"t_s key value\" with t_s >= 0 (seconds)%s", value, "");
    }
    int id = vp_params_find(k);
    if (id < 0) {
        return fail(err, errlen, "event: unknown parameter key \"%s\" in \"%s\"", k, value);
    }
    char e2[200];
    if (vp_params_parse(id, v, &e->value, e2, sizeof e2) != 0) {
        return fail(err, errlen, "event \"%s\": %s", value, e2);
    }
    e->t = t;
    e->param = id;
    return 0;
}

static int set_event(vp_params_t *p, const char *key, const char *value, char *err, size_t errlen)
{
    int idx;
    if (key[5] == 0) {
        idx = p->n_events;
    } else {
        char *end;
        long n = strtol(key + 6, &end, 10);
        if (end == key + 6 || *end || n < 0 || n >= VP_MAX_EVENTS) {
            return fail(err, errlen, "%s: event index must be 0..15%s", key, "");
        }
        idx = (int)n;
    }
    if (idx >= VP_MAX_EVENTS) {
        return fail(err, errlen, "%s: too many events (at most 16)%s", key, "");
    }
    vp_event_t e;
    if (parse_event(&e, value, err, errlen)) {
        return -1;
    }
    p->events[idx] = e;
    if (idx >= p->n_events) {
        for (int i = p->n_events; i < idx; i++) {
            p->events[i].param = -1; /* empty slots */
        }
        p->n_events = idx + 1;
    }
    return 0;
}

int vp_params_set(vp_params_t *p, const char *key, const char *value, char *err, size_t errlen)
{
    if (!key || !value) {
        return fail(err, errlen, "missing key or value%s%s", "", "");
    }
    if (strncmp(key, "event", 5) == 0 && (key[5] == 0 || key[5] == '.')) {
        return set_event(p, key, value, err, errlen);
    }
    int id = vp_params_find(key);
    if (id < 0) {
        return fail(err, errlen, "unknown parameter \"%s\" (see --list-params)%s", key, "");
    }
    vp_pvalue_t v;
    if (vp_params_parse(id, value, &v, err, errlen) != 0) {
        return -1;
    }
    return vp_params_put(p, id, v);
}

int vp_params_get(const vp_params_t *p, const char *key, char *buf, size_t buflen)
{
    int id = vp_params_find(key);
    vp_pvalue_t v;
    if (id < 0 || vp_params_value(p, id, &v) != 0) {
        return -1;
    }
    vp_params_format(id, v, buf, buflen);
    return 0;
}

/* ---- messages ---- */
static void value_text(const vp_param_desc_t *d, double v, char *buf, size_t len)
{
    if (d->type == VP_PT_DBL) {
        snprintf(buf, len, "%g", v / d->scale);
    } else {
        snprintf(buf, len, "%.0f", v);
    }
}

static void err_text(const vp_param_err_t *e, char *buf, size_t len)
{
    const vp_param_desc_t *d = desc(e->param, NULL), *o = desc(e->other, NULL);
    char val[48] = "?", range[128] = "";
    if (d) {
        value_text(d, e->value, val, sizeof val);
        own_range(d, range, sizeof range);
    }
    const char *key = d ? d->key : "?", *unit = d ? d->unit : "";
    const char *okey = o ? o->key : "?";
    double ov = o ? e->other_value / o->scale : 0.0;
    switch (e->code) {
    case VP_PE_OK:
        snprintf(buf, len, "ok");
        break;
    case VP_PE_RANGE:
        snprintf(buf, len, "%s = %s is out of range: must be %s (%s)", key, val, range, unit);
        break;
    case VP_PE_ENUM:
        snprintf(buf, len, "%s = %s must be %s", key, val, range);
        break;
    case VP_PE_LESS:
        snprintf(buf, len, "%s = %s is out of range: must be %s and < %s = %g (%s)", key, val,
                 range, okey, ov, unit);
        break;
    case VP_PE_BELOW:
        snprintf(buf, len, "%s = %s is out of range: must be >= %s = %g and <= %g (%s)", key, val,
                 okey, ov, d ? d->hi / d->scale : 0.0, unit);
        break;
    case VP_PE_MULTIPLE:
        snprintf(buf, len, "%s = %s must be an integer multiple of %s = %g", key, val, okey, ov);
        break;
    case VP_PE_RATE:
        snprintf(buf, len, "%s = %s is out of range: must be %s and <= 1/io period = %g (%s)", key,
                 val, range, 1.0 / e->other_value, unit);
        break;
    case VP_PE_TICK:
        snprintf(buf, len,
                 "%s = %s is too large: the highest natural frequency is %.6g rad/s, RK4 needs "
                 "%s <= %.6g (h |lambda|max <= 2)",
                 key, val, e->limit, key, d ? 2.0 / e->limit / d->scale : 0.0);
        break;
    case VP_PE_N_EVENTS:
        snprintf(buf, len, "n_events = %.0f must be 0..%d", e->value, VP_MAX_EVENTS);
        break;
    case VP_PE_EVENT:
        snprintf(buf, len, "an event names no parameter (id %d)", e->param);
        break;
    case VP_PE_BOUND:
        snprintf(buf, len,
                 "the natural frequencies cannot be bounded (an eigenvalue is not finite) with "
                 "m2 = %g and m3 = %g kg: masses or stiffnesses out of any physical proportion",
                 e->value, e->other_value);
        break;
    }
}

void vp_param_err_format(const vp_param_err_t *e, char *buf, size_t len)
{
    if (!buf || !len) {
        return;
    }
    if (e->event < 0) {
        err_text(e, buf, len);
        return;
    }
    char inner[256], v[48];
    const vp_param_desc_t *d = desc(e->event_param, NULL);
    err_text(e, inner, sizeof inner);
    vp_params_format(e->event_param, e->event_value, v, sizeof v);
    snprintf(buf, len, "event at t = %g s (%s = %s): %s", e->event_t, d ? d->key : "?", v, inner);
}

int vp_params_validate(const vp_params_t *p, char *err, size_t errlen)
{
    vp_param_err_t e;
    if (vp_params_check(p, &e) == 0) {
        return 0;
    }
    vp_param_err_format(&e, err, errlen);
    return -1;
}

int vp_plant_start(vp_plant_t *pl, const vp_params_t *p, char *err, size_t errlen)
{
    vp_param_err_t e;
    if (vp_plant_init(pl, p, &e) == 0) {
        return 0;
    }
    vp_param_err_format(&e, err, errlen);
    return -1;
}

int vp_plant_set_param(vp_plant_t *pl, const char *key, const char *value, char *err, size_t errlen)
{
    int id = vp_params_find(key);
    if (id < 0) {
        return fail(err, errlen, "unknown parameter \"%s\" (see --list-params)%s", key, "");
    }
    vp_pvalue_t v;
    vp_param_err_t e;
    if (vp_params_parse(id, value, &v, err, errlen) != 0) {
        return -1;
    }
    if (vp_plant_set_value(pl, id, v, &e) != 0) {
        vp_param_err_format(&e, err, errlen);
        return -1;
    }
    return 0;
}

/* ---- presets ---- */
static const vp_preset_t *preset_by_name(const char *name)
{
    size_t n;
    const vp_preset_t *ps = vp_params_presets(&n);
    for (size_t i = 0; name && i < n; i++) {
        if (strcmp(name, ps[i].name) == 0) {
            return &ps[i];
        }
    }
    return NULL;
}

int vp_params_preset(vp_params_t *p, const char *name)
{
    const vp_preset_t *ps = preset_by_name(name);
    if (!ps) {
        return -1;
    }
    vp_params_apply_preset(p, ps);
    return 0;
}

const char *vp_params_preset_description(const char *name)
{
    const vp_preset_t *ps = preset_by_name(name);
    return ps ? ps->description : NULL;
}
