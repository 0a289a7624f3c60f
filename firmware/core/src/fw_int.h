/* internal declarations of the firmware core */
#ifndef VP_FW_INT_H
#define VP_FW_INT_H

#include "vp/fw.h"

#define VP_FW_TWO_PI 6.28318531f
#define VP_FW_PI 3.14159265f
#define VP_FW_DEG (VP_FW_PI / 180.0f)

typedef struct {
    float re, im;
} vp_cpx_t;

void vp_fw_apply_params(vp_fw_t *fw, const vp_fw_params_t *np);
/* 0 when the sampled-data closed loops (ZOH + current lag + inertia with the configured
 * controllers) have all poles inside the unit circle */
int vp_fw_loop_check(const vp_fw_params_t *p);
/* closed-loop complementary sensitivity T(e^{j w dt}) of channel ch's loop */
vp_cpx_t vp_fw_loop_T(const vp_fw_params_t *p, int ch, float w);
/* orbit mode: gamma target minus the gamma the zeta target was set at, deg (0 in phase mode) */
float vp_fw_orbit_trim_deg(const vp_fw_t *fw);
void vp_fw_afc_update_comp(vp_fw_afc_t *a, const vp_fw_params_t *p, int ch, float omega);

#endif
