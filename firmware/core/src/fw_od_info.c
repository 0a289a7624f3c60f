/*
 * The object dictionary as a table for tools and documentation: every parameter and diagnostic
 * with index, type, access, default, range, unit and help, from the same fw_params.def and
 * fw_diag.def the core uses. A separate object file: an MCU image that never asks for it does
 * not link the help text.
 */
#include "fw_int.h"

#define T_R32 VP_FW_TYPE_REAL32
#define T_U32 VP_FW_TYPE_UNSIGNED32
#define T_I32 VP_FW_TYPE_INTEGER32
#define F_0 0u
#define F_RUNLOCK VP_FW_OBJ_RUNLOCK
#define F_ORBITLOCK VP_FW_OBJ_ORBITLOCK

static const vp_fw_obj_info_t objs[] = {
#define VP_FW_PARAM(sub, field, type, flags, def, min, max, unit, help)                            \
    {#field, VP_FW_OD_PARAM + (sub), T_##type, F_##flags, def, min, max, unit, help},
#include "fw_params.def"
#undef VP_FW_PARAM
#define VP_FW_DIAG(sub, name, type, unit, value, help)                                             \
    {#name, VP_FW_OD_DIAG + (sub), T_##type, VP_FW_OBJ_RO, 0.0f, 0.0f, 0.0f, unit, help},
#include "fw_diag.def"
#undef VP_FW_DIAG
};
#define N_OBJS (sizeof objs / sizeof objs[0])

const vp_fw_obj_info_t *vp_fw_obj_info(size_t i)
{
    return i < N_OBJS ? &objs[i] : NULL;
}

const vp_fw_obj_info_t *vp_fw_obj_find(uint16_t index)
{
    for (size_t i = 0; i < N_OBJS; i++) {
        if (objs[i].index == index) {
            return &objs[i];
        }
    }
    return NULL;
}
