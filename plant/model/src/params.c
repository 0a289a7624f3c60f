/* Parameters without text: field access by table id, defaults, presets, checks. The table is in
 * params_table.c; the text side (parsing, messages, lists) in plant/config. */
#include <math.h>
#include <string.h>

#include "vp/params.h"
#include "vp/vpmath.h"

/* ---- field access ---- */
static int64_t get_int(const void *src, size_t size)
{
    switch (size) {
    case 1: {
        int8_t x;
        memcpy(&x, src, sizeof x);
        return x;
    }
    case 2: {
        int16_t x;
        memcpy(&x, src, sizeof x);
        return x;
    }
    case 4: {
        int32_t x;
        memcpy(&x, src, sizeof x);
        return x;
    }
    default: {
        int64_t x;
        memcpy(&x, src, sizeof x);
        return x;
    }
    }
}

static void put_int(void *dst, size_t size, int64_t v)
{
    switch (size) {
    case 1: {
        int8_t x = (int8_t)v;
        memcpy(dst, &x, sizeof x);
        break;
    }
    case 2: {
        int16_t x = (int16_t)v;
        memcpy(dst, &x, sizeof x);
        break;
    }
    case 4: {
        int32_t x = (int32_t)v;
        memcpy(dst, &x, sizeof x);
        break;
    }
    default:
        memcpy(dst, &v, sizeof v);
        break;
    }
}

static const vp_param_desc_t *desc(int id)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    return id >= 0 && (size_t)id < n ? &t[id] : NULL;
}

int vp_params_value(const vp_params_t *p, int id, vp_pvalue_t *v)
{
    const vp_param_desc_t *d = desc(id);
    if (!d) {
        return -1;
    }
    const char *base = (const char *)p + d->off;
    switch (d->type) {
    case VP_PT_DBL:
        memcpy(&v->d, base, sizeof v->d);
        break;
    case VP_PT_U32: {
        uint32_t x;
        memcpy(&x, base, sizeof x);
        v->u = x;
        break;
    }
    case VP_PT_U64:
        memcpy(&v->u, base, sizeof v->u);
        break;
    default: /* VP_PT_INT, VP_PT_ENUM */
        v->i = get_int(base, d->size);
        break;
    }
    return 0;
}

int vp_params_put(vp_params_t *p, int id, vp_pvalue_t v)
{
    const vp_param_desc_t *d = desc(id);
    if (!d) {
        return -1;
    }
    char *base = (char *)p + d->off; /* written through memcpy: no type punning */
    switch (d->type) {
    case VP_PT_DBL:
        memcpy(base, &v.d, sizeof v.d);
        break;
    case VP_PT_U32: {
        uint32_t x = (uint32_t)v.u;
        memcpy(base, &x, sizeof x);
        break;
    }
    case VP_PT_U64:
        memcpy(base, &v.u, sizeof v.u);
        break;
    default:
        put_int(base, d->size, v.i);
        break;
    }
    return 0;
}

void vp_params_default(vp_params_t *p)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    memset(p, 0, sizeof *p);
    for (size_t i = 0; i < n; i++) {
        vp_pvalue_t v;
        if (t[i].type == VP_PT_DBL) {
            v.d = t[i].def;
        } else if (t[i].type == VP_PT_U32 || t[i].type == VP_PT_U64) {
            v.u = (uint64_t)t[i].def;
        } else {
            v.i = (int64_t)t[i].def;
        }
        vp_params_put(p, (int)i, v);
    }
}

/* ---- presets (Fig. 2) ---- */
static const vp_preset_t presets[] = {
    {"baseline", "Section 3 baseline (= vertical, gamma -90 deg)", -90.0, -135.0, -45.0, 0.02,
     0.02},
    {"vertical", "Fig. 2a curve 1: vertical line, gamma -90 deg (delta 0)", -90.0, -135.0, -45.0,
     0.02, 0.02},
    {"horizontal", "Fig. 2a curve 2: horizontal line, gamma +90 deg (delta 180)", 90.0, -135.0,
     -45.0, 0.02, 0.02},
    {"inclined-line", "Fig. 2a curve 3: inclined line, gamma -90 deg, r2 0.01 m, r3 0.03 m", -90.0,
     -135.0, -45.0, 0.01, 0.03},
    {"tall-ellipse", "Fig. 2b curve 1: tall ellipse, gamma -60 deg (delta 30)", -60.0, -135.0,
     -45.0, 0.02, 0.02},
    {"wide-ellipse", "Fig. 2b curve 2: wide ellipse, gamma +60 deg (delta 150)", 60.0, -135.0,
     -45.0, 0.02, 0.02},
    {"inclined-ellipse",
     "Fig. 2b curve 3: inclined ellipse, theta2 -110, theta3 -20, gamma -60 deg", -60.0, -110.0,
     -20.0, 0.02, 0.02},
    {"circle", "Fig. 2b curve 4: near-circle, gamma 0 deg (delta 90)", 0.0, -135.0, -45.0, 0.02,
     0.02},
};

const vp_preset_t *vp_params_presets(size_t *n)
{
    *n = sizeof presets / sizeof presets[0];
    return presets;
}

void vp_params_apply_preset(vp_params_t *p, const vp_preset_t *ps)
{
    p->gamma = ps->gamma_deg * VP_RAD_PER_DEG;
    p->theta[VP_CH2] = ps->theta2_deg * VP_RAD_PER_DEG;
    p->theta[VP_CH3] = ps->theta3_deg * VP_RAD_PER_DEG;
    p->r[VP_CH2] = ps->r2;
    p->r[VP_CH3] = ps->r3;
}

double vp_params_acc_lsb_g(const vp_params_t *p)
{
    return 2.0 * p->acc_range_g / ldexp(1.0, p->acc_bits);
}

uint32_t vp_params_counts_per_rev(const vp_params_t *p)
{
    return 4u * p->enc_lines;
}

/* ---- checks ---- */
static int fail(vp_param_err_t *e, vp_perr_code_t code, int param, double value)
{
    if (e) {
        memset(e, 0, sizeof *e);
        e->code = code;
        e->param = param;
        e->other = -1;
        e->value = value;
        e->event = -1;
        e->event_param = -1;
    }
    return -1;
}

static int fail2(vp_param_err_t *e, vp_perr_code_t code, int param, double value, int other,
                 double other_value)
{
    fail(e, code, param, value);
    if (e) {
        e->other = other;
        e->other_value = other_value;
    }
    return -1;
}

/* the table id of the field at offset off */
static int id_of(size_t off)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    for (size_t i = 0; i < n; i++) {
        if (t[i].off == off) {
            return (int)i;
        }
    }
    return -1;
}
#define ID(f) id_of(offsetof(vp_params_t, f))

static int enum_count(const char *const *names)
{
    int k = 0;
    while (names && names[k]) {
        k++;
    }
    return k;
}

/* one table entry against its range */
static int check_range(const vp_param_desc_t *d, int id, vp_pvalue_t v, vp_param_err_t *e)
{
    if (d->type == VP_PT_ENUM) {
        return v.i >= 0 && v.i < enum_count(d->enum_names) ? 0
                                                           : fail(e, VP_PE_ENUM, id, (double)v.i);
    }
    double x = d->type == VP_PT_DBL ? v.d : d->type == VP_PT_INT ? (double)v.i : (double)v.u;
    if (d->type == VP_PT_DBL && !isfinite(x)) {
        return fail(e, VP_PE_RANGE, id, x);
    }
    if (d->flags & VP_PF_ANY) {
        return 0;
    }
    int lo_ok = (d->flags & VP_PF_LO_OPEN) ? x > d->lo : x >= d->lo;
    int hi_ok = (d->flags & VP_PF_NO_HI) || x <= d->hi;
    return lo_ok && hi_ok ? 0 : fail(e, VP_PE_RANGE, id, x);
}

/* the conditions between parameters, in the order the message reports the first */
static int check_cross(const vp_params_t *p, vp_param_err_t *e)
{
    const int rid[2] = {ID(r[0]), ID(r[1])}, lid[2] = {ID(l[0]), ID(l[1])};
    for (int i = 0; i < 2; i++) {
        if (!(p->r[i] < p->l[i])) {
            return fail2(e, VP_PE_LESS, rid[i], p->r[i], lid[i], p->l[i]);
        }
    }
    if (!(p->io_period >= p->h * (1 - 1e-9))) {
        return fail2(e, VP_PE_BELOW, ID(io_period), p->io_period, ID(h), p->h);
    }
    double ratio = p->io_period / p->h;
    if (!(fabs(ratio - floor(ratio + 0.5)) < 1e-6 && ratio < 1e6)) {
        return fail2(e, VP_PE_MULTIPLE, ID(io_period), p->io_period, ID(h), p->h);
    }
    if (!(p->acc_rate <= 1.0 / p->io_period + 1e-9)) {
        return fail2(e, VP_PE_RATE, ID(acc_rate), p->acc_rate, ID(io_period), p->io_period);
    }
    /* Tick small enough for RK4 stability (boundary 2.78 on the real axis, 2.83 on the imaginary
     * axis) at the system's highest natural frequency, with margin: h |lambda|max <= 2. (The
     * Adams steps have a smaller stability region; the plant only takes them where it holds.) */
    double lmax = vp_params_lambda_max(p, 1);
    if (!isfinite(lmax)) { /* m2 = 1e-55: NaN roots; the state would turn NaN (issue 11) */
        return fail2(e, VP_PE_BOUND, ID(m2[0]), p->m2[0], ID(m2[1]), p->m2[1]);
    }
    if (!(p->h * lmax <= 2.0)) {
        fail(e, VP_PE_TICK, ID(h), p->h);
        if (e) {
            e->limit = lmax;
        }
        return -1;
    }
    return 0;
}

static int check_one(const vp_params_t *p, vp_param_err_t *e)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    for (size_t i = 0; i < n; i++) {
        vp_pvalue_t v = {0};
        vp_params_value(p, (int)i, &v);
        if (check_range(&t[i], (int)i, v, e) != 0) {
            return -1;
        }
    }
    return check_cross(p, e);
}

int vp_params_check(const vp_params_t *p, vp_param_err_t *e)
{
    if (check_one(p, e) != 0) {
        return -1;
    }
    if (p->n_events < 0 || p->n_events > VP_MAX_EVENTS) {
        return fail(e, VP_PE_N_EVENTS, -1, (double)p->n_events);
    }
    size_t n;
    (void)vp_params_table(&n);
    /* the schedule in time order (stable: equal times keep their order), applied to a copy;
     * every intermediate state must be valid */
    int order[VP_MAX_EVENTS];
    int m = 0;
    for (int i = 0; i < p->n_events; i++) {
        const vp_event_t *ev = &p->events[i];
        if (ev->param < 0) {
            continue; /* an empty slot */
        }
        if ((size_t)ev->param >= n) {
            return fail(e, VP_PE_EVENT, ev->param, 0.0);
        }
        int k = m++;
        while (k > 0 && p->events[order[k - 1]].t > ev->t) {
            order[k] = order[k - 1];
            k--;
        }
        order[k] = i;
    }
    vp_params_t q = *p;
    q.n_events = 0;
    for (int k = 0; k < m; k++) {
        const vp_event_t *ev = &p->events[order[k]];
        vp_params_put(&q, ev->param, ev->value);
        if (check_one(&q, e) != 0) {
            if (e) {
                e->event = order[k];
                e->event_t = ev->t;
                e->event_param = ev->param;
                e->event_value = ev->value;
            }
            return -1;
        }
    }
    return 0;
}
