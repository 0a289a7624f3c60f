/* firmware core object dictionary: the one table (fw_params.def, fw_diag.def) behind defaults,
 * ranges, names, SDO access and vp_fw_obj_info agrees with itself: contiguous indices, every
 * field reached by exactly one entry, defaults inside their ranges and of their type */
#include "vp/fw.h"

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <string.h>

static vp_fw_t fw;

/* the parameters (ro = 0) or the diagnostics (ro = 1) of the table, in order */
static size_t objs(int ro, const vp_fw_obj_info_t **out, size_t cap)
{
    size_t n = 0;
    for (size_t i = 0; vp_fw_obj_info(i) && n < cap; i++) {
        if (((vp_fw_obj_info(i)->flags & VP_FW_OBJ_RO) != 0) == (ro != 0)) {
            out[n++] = vp_fw_obj_info(i);
        }
    }
    return n;
}

static void init_defaults(vp_fw_params_t *p)
{
    vp_fw_params_default(p);
    assert_int_equal(vp_fw_init(&fw, p), 0);
}

static void test_indices_and_names(void **s)
{
    (void)s;
    const vp_fw_obj_info_t *tab[256];
    size_t np = objs(0, tab, 256), nd = objs(1, tab, 256);
    assert_true(np > 50u && nd > 30u);
    for (size_t i = 0; vp_fw_obj_info(i); i++) {
        const vp_fw_obj_info_t *o = vp_fw_obj_info(i);
        uint16_t want = (uint16_t)(i < np ? VP_FW_OD_PARAM + i : VP_FW_OD_DIAG + (i - np));
        assert_int_equal(o->index, want);
        assert_non_null(vp_fw_od_name(o->index));
        assert_string_equal(vp_fw_od_name(o->index), o->name);
        assert_ptr_equal(vp_fw_obj_find(o->index), o);
        assert_true(o->type == VP_FW_TYPE_REAL32 || o->type == VP_FW_TYPE_UNSIGNED32 ||
                    o->type == VP_FW_TYPE_INTEGER32);
        assert_non_null(o->unit);
        assert_true(o->help != NULL && o->help[0] != '\0');
        for (size_t j = 0; j < i; j++) {
            assert_true(strcmp(vp_fw_obj_info(j)->name, o->name) != 0);
        }
    }
    assert_null(vp_fw_od_name((uint16_t)(VP_FW_OD_PARAM + np)));
    assert_null(vp_fw_od_name((uint16_t)(VP_FW_OD_DIAG + nd)));
    assert_null(vp_fw_obj_find((uint16_t)(VP_FW_OD_PARAM + np)));
    assert_null(vp_fw_obj_info(np + nd));
}

/* a parameter's default: the table's, read back over the dictionary and from the set */
static void check_default(const vp_fw_obj_info_t *o, vp_fw_params_t *p)
{
    float v = NAN, g = NAN;
    assert_int_equal(vp_fw_od_read(&fw, o->index, 0, &v), 0u);
    assert_int_equal(vp_fw_param_get(p, o->index, &g), 0u);
    assert_true(v == o->def && g == o->def);
    assert_true(o->min <= o->def && o->def <= o->max);
    if (o->type != VP_FW_TYPE_REAL32) {
        assert_true(floorf(o->def) == o->def && floorf(o->min) == o->min &&
                    floorf(o->max) == o->max);
    }
    if (o->type == VP_FW_TYPE_UNSIGNED32) {
        assert_true(o->min >= 0.0f);
    }
}

/* a diagnostic: readable, finite, not writable */
static void check_diag(const vp_fw_obj_info_t *o, vp_fw_params_t *p)
{
    float v = NAN;
    assert_int_equal(vp_fw_od_read(&fw, o->index, 0, &v), 0u);
    assert_true(isfinite(v));
    assert_int_equal(vp_fw_od_write(&fw, o->index, 0, 0.0f), VP_SDO_ABORT_READONLY);
    assert_int_equal(vp_fw_param_set(p, o->index, 0.0f), VP_SDO_ABORT_READONLY);
}

/* fn on every parameter (ro = 0) or diagnostic (ro = 1) of a controller at its defaults */
static void each_obj(int ro, void (*fn)(const vp_fw_obj_info_t *o, vp_fw_params_t *p))
{
    vp_fw_params_t p;
    init_defaults(&p);
    const vp_fw_obj_info_t *tab[256];
    size_t n = objs(ro, tab, 256);
    assert_true(n > 0u);
    for (size_t i = 0; i < n; i++) {
        fn(tab[i], &p);
    }
}

static void test_defaults_from_the_table(void **s)
{
    (void)s;
    each_obj(0, check_default);
}

/* each parameter written alone with a value of its own reads back, and no other changed: no
 * two entries reach the same field (with the static size check: every field has one entry) */
static void test_one_field_per_entry(void **s)
{
    (void)s;
    vp_fw_params_t d, p;
    vp_fw_params_default(&d);
    const vp_fw_obj_info_t *tab[256];
    size_t n = objs(0, tab, 256);
    for (size_t i = 0; i < n; i++) {
        const vp_fw_obj_info_t *o = tab[i];
        float v = o->def != o->max ? o->max : o->min;
        p = d;
        assert_int_equal(vp_fw_param_set(&p, o->index, v), 0u);
        size_t changed = 0;
        for (size_t b = 0; b < sizeof p; b += 4) {
            changed += memcmp((const char *)&p + b, (const char *)&d + b, 4) != 0;
        }
        assert_int_equal(changed, 1u);
        /* and the range is enforced on both sides */
        p = d;
        float below = o->min - fmaxf(1.0f, fabsf(o->min));
        float above = o->max + fmaxf(1.0f, fabsf(o->max));
        assert_int_equal(vp_fw_param_set(&p, o->index, below), VP_SDO_ABORT_RANGE);
        assert_int_equal(vp_fw_param_set(&p, o->index, above), VP_SDO_ABORT_RANGE);
        assert_memory_equal(&p, &d, sizeof p);
    }
}

static void test_diagnostics_read_only(void **s)
{
    (void)s;
    each_obj(1, check_diag);
    float v = 0.0f;
    const vp_fw_obj_info_t *st = vp_fw_obj_find(VP_FW_OD_DIAG);
    assert_string_equal(st->name, "state");
    assert_int_equal(vp_fw_od_read(&fw, VP_FW_OD_DIAG, 0, &v), 0u);
    assert_true(v == (float)VP_ST_BOOT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_indices_and_names),
        cmocka_unit_test(test_defaults_from_the_table),
        cmocka_unit_test(test_one_field_per_entry),
        cmocka_unit_test(test_diagnostics_read_only),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
