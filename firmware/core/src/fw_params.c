/*
 * The parameter table (fw_params.def) in the core: defaults, the type and range check of each
 * value, and the consistency check of a whole set (gains the tick can support, limits in the
 * right order).
 */
#include "fw_int.h"

#include <stddef.h>
#include <string.h>

#define T_R32 ((uint8_t)VP_FW_TYPE_REAL32)
#define T_U32 ((uint8_t)VP_FW_TYPE_UNSIGNED32)
#define T_I32 ((uint8_t)VP_FW_TYPE_INTEGER32)
#define F_0 0u
#define F_RUNLOCK VP_FW_OBJ_RUNLOCK
#define F_ORBITLOCK VP_FW_OBJ_ORBITLOCK

/* sub-index = position in the table: the enum counts the entries, the assertions compare */
enum {
#define VP_FW_PARAM(sub, field, type, flags, def, min, max, unit, help) VP_FW_PPOS_##sub,
#include "fw_params.def"
#undef VP_FW_PARAM
    VP_FW_N_PARAMS
};
#define VP_FW_PARAM(sub, field, type, flags, def, min, max, unit, help)                            \
    _Static_assert(VP_FW_PPOS_##sub == (sub), "fw_params.def: " #field " out of order");
#include "fw_params.def"
#undef VP_FW_PARAM
/* every field of vp_fw_params_t is in the table (all fields are 4 bytes, no padding) */
_Static_assert(sizeof(vp_fw_params_t) == sizeof(uint32_t) * (size_t)VP_FW_N_PARAMS,
               "vp_fw_params_t has a field that fw_params.def does not list");

const vp_fw_pdesc_t vp_fw_pdesc[] = {
#define VP_FW_PARAM(sub, field, type, flags, def, min, max, unit, help)                            \
    {#field, (uint16_t)offsetof(vp_fw_params_t, field), T_##type, F_##flags, def, min, max},
#include "fw_params.def"
#undef VP_FW_PARAM
};
const uint16_t vp_fw_n_params = VP_FW_N_PARAMS;

const vp_fw_pdesc_t *vp_fw_pdesc_of(uint16_t index)
{
    if (index >= VP_FW_OD_PARAM && index < VP_FW_OD_PARAM + VP_FW_N_PARAMS) {
        return &vp_fw_pdesc[index - VP_FW_OD_PARAM];
    }
    return NULL;
}

float vp_fw_pdesc_get(const vp_fw_params_t *p, const vp_fw_pdesc_t *d)
{
    const unsigned char *b = (const unsigned char *)p + d->off;
    if (d->type == T_U32) {
        uint32_t v;
        memcpy(&v, b, sizeof v);
        return (float)v;
    }
    if (d->type == T_I32) {
        int32_t v;
        memcpy(&v, b, sizeof v);
        return (float)v;
    }
    float f;
    memcpy(&f, b, sizeof f);
    return f;
}

int vp_fw_pdesc_set(vp_fw_params_t *p, const vp_fw_pdesc_t *d, float v)
{
    unsigned char *b = (unsigned char *)p + d->off;
    if (!isfinite(v)) {
        return -1;
    }
    if (d->type == T_R32) {
        memcpy(b, &v, sizeof v);
        return 0;
    }
    if (floorf(v) != v) {
        return -1;
    }
    if (d->type == T_U32) {
        if (v < 0.0f || v > 4294967040.0f) {
            return -1;
        }
        uint32_t u = (uint32_t)v;
        memcpy(b, &u, sizeof u);
        return 0;
    }
    if (v < -2147483648.0f || v > 2147483520.0f) {
        return -1;
    }
    int32_t i = (int32_t)v;
    memcpy(b, &i, sizeof i);
    return 0;
}

uint32_t vp_fw_pdesc_raw(const vp_fw_params_t *p, const vp_fw_pdesc_t *d)
{
    uint32_t raw;
    memcpy(&raw, (const unsigned char *)p + d->off, sizeof raw);
    return raw;
}

int vp_fw_pdesc_set_raw(vp_fw_params_t *p, const vp_fw_pdesc_t *d, uint32_t raw)
{
    unsigned char *b = (unsigned char *)p + d->off;
    if (d->type == T_R32) {
        const float v = vp_u2f(raw);
        if (!isfinite(v) || v < d->min || v > d->max) {
            return -1;
        }
    } else if (d->type == T_U32) {
        /* the table's limits are integers a float holds exactly: compared as integers */
        if (raw < (uint32_t)d->min || raw > (uint32_t)d->max) {
            return -1;
        }
    } else {
        int32_t i;
        memcpy(&i, &raw, sizeof i);
        if (i < (int32_t)d->min || i > (int32_t)d->max) {
            return -1;
        }
    }
    memcpy(b, &raw, sizeof raw);
    return 0;
}

void vp_fw_params_default(vp_fw_params_t *p)
{
    memset(p, 0, sizeof *p);
    for (size_t i = 0; i < VP_FW_N_PARAMS; i++) {
        (void)vp_fw_pdesc_set(p, &vp_fw_pdesc[i], vp_fw_pdesc[i].def);
    }
}

static bool in_range(float v, const vp_fw_pdesc_t *d)
{
    return isfinite(v) && v >= d->min && v <= d->max;
}

uint32_t vp_fw_param_set(vp_fw_params_t *p, uint16_t index, float value)
{
    const vp_fw_pdesc_t *d = vp_fw_pdesc_of(index);
    if (d == NULL) {
        return index >= VP_FW_OD_DIAG && index < VP_FW_OD_DIAG + vp_fw_n_diags
                   ? VP_SDO_ABORT_READONLY
                   : VP_SDO_ABORT_NO_OBJECT;
    }
    vp_fw_params_t np = *p;
    if (vp_fw_pdesc_set(&np, d, value) != 0 || !in_range(vp_fw_pdesc_get(&np, d), d)) {
        return VP_SDO_ABORT_RANGE;
    }
    *p = np;
    return 0;
}

uint32_t vp_fw_param_get(const vp_fw_params_t *p, uint16_t index, float *value)
{
    const vp_fw_pdesc_t *d = vp_fw_pdesc_of(index);
    if (d == NULL) {
        return VP_SDO_ABORT_NO_OBJECT;
    }
    *value = vp_fw_pdesc_get(p, d);
    return 0;
}

/* the rules between parameters; NULL when consistent, else the name to blame */
static const char *consistency(const vp_fw_params_t *p)
{
    float dt = (float)p->io_period_us * 1e-6f;
    if (vp_fw_pll_check(p->pll_bw, dt) != 0) {
        return "pll_bw";
    }
    if (p->gamma_ref_deg <= -180.0f) {
        return "gamma_ref_deg";
    }
    /* the unwrapper needs less than half a counter span per tick at overspeed */
    float span = (p->count_bits >= 32u) ? 4294967296.0f : (float)(1u << p->count_bits);
    float per_tick = p->overspeed * dt * (float)p->counts_per_rev / VP_FW_TWO_PI;
    if (per_tick >= 0.5f * span || (float)p->counts_per_rev > span) {
        return "count_bits";
    }
    if (p->omega_ref >= p->overspeed) {
        return "omega_ref";
    }
    if (p->orbit_gamma_max_deg <= p->orbit_gamma_min_deg) {
        return "orbit_gamma_max_deg";
    }
    if (p->orbit_deadband_deg >= p->orbit_tol_deg) {
        return "orbit_deadband_deg";
    }
    if (p->lock_lost_deg <= p->lock_tol_deg) {
        return "lock_lost_deg";
    }
    /* the master's speed loop must be able to hold a phase: a proportional term on speed
     * without any stiffness would never settle the virtual angle */
    if (p->ctl_mode == VP_FW_CTL_PHASE && p->master_ki <= 0.0f && p->master_kp <= 0.0f) {
        return "master_kp";
    }
    /* the loops' sampled-data stability: the discrete loop check, see fw_model.c */
    if (vp_fw_loop_check(p) != 0) {
        return "phase_kp";
    }
    return NULL;
}

int vp_fw_params_check(const vp_fw_params_t *p, const char **bad_name)
{
    const char *bad = NULL;
    for (size_t i = 0; i < VP_FW_N_PARAMS && bad == NULL; i++) {
        if (!in_range(vp_fw_pdesc_get(p, &vp_fw_pdesc[i]), &vp_fw_pdesc[i])) {
            bad = vp_fw_pdesc[i].name;
        }
    }
    if (bad == NULL) {
        bad = consistency(p);
    }
    if (bad_name != NULL) {
        *bad_name = bad;
    }
    return bad == NULL ? 0 : -1;
}
