/*
 * Optional (VP_MCU_PROFILE=ON): where the instructions of a control tick go. The calls of the
 * core into libm, the protocol's E2E layer and its own estimator / AFC compensation are timed
 * with TIM2 through -Wl,--wrap (inclusive counts; the wrappers themselves add ~12 counts per
 * call to the step budget, so the budget figures of a profiling build are slightly high).
 */
#include "profile.h"

#include "stm32f4/mcu.h"
#include "vp/fw.h"
#include "vp/proto.h"

prof_entry_t vp_mcu_prof[PROF_N] = {
    [PROF_COSF] = {"cosf"},
    [PROF_SINF] = {"sinf"},
    [PROF_ATAN2F] = {"atan2f"},
    [PROF_EXPF] = {"expf"},
    [PROF_E2E_OPEN] = {"e2e_open"},
    [PROF_E2E_SEAL] = {"e2e_seal"},
    [PROF_EST] = {"est_update"},
    [PROF_AFC_COMP] = {"afc_update_comp"},
    [PROF_PARAMS_CHECK] = {"params_check"},
};

static void account(int k, uint32_t t0)
{
    const uint32_t dt = mcu_cycles() - t0;
    prof_entry_t *e = &vp_mcu_prof[k];
    e->calls++;
    e->sum += dt;
    if (dt > e->max) {
        e->max = dt;
    }
}

#define WRAP_F1(name, k)                                                                           \
    float __real_##name(float x);                                                                  \
    float __wrap_##name(float x);                                                                  \
    float __wrap_##name(float x)                                                                   \
    {                                                                                              \
        const uint32_t t0 = mcu_cycles();                                                          \
        const float r = __real_##name(x);                                                          \
        account(k, t0);                                                                            \
        return r;                                                                                  \
    }
WRAP_F1(cosf, PROF_COSF)
WRAP_F1(sinf, PROF_SINF)
WRAP_F1(expf, PROF_EXPF)

float __real_atan2f(float y, float x);
float __wrap_atan2f(float y, float x);
float __wrap_atan2f(float y, float x)
{
    const uint32_t t0 = mcu_cycles();
    const float r = __real_atan2f(y, x);
    account(PROF_ATAN2F, t0);
    return r;
}

vp_rc_t __real_vp_e2e_open(const vp_can_frame_t *f, uint8_t expected_dlc, uint8_t *counter,
                           uint8_t *flags);
vp_rc_t __wrap_vp_e2e_open(const vp_can_frame_t *f, uint8_t expected_dlc, uint8_t *counter,
                           uint8_t *flags);
vp_rc_t __wrap_vp_e2e_open(const vp_can_frame_t *f, uint8_t expected_dlc, uint8_t *counter,
                           uint8_t *flags)
{
    const uint32_t t0 = mcu_cycles();
    const vp_rc_t r = __real_vp_e2e_open(f, expected_dlc, counter, flags);
    account(PROF_E2E_OPEN, t0);
    return r;
}

void __real_vp_e2e_seal(vp_can_frame_t *f, uint8_t counter, uint8_t flags);
void __wrap_vp_e2e_seal(vp_can_frame_t *f, uint8_t counter, uint8_t flags);
void __wrap_vp_e2e_seal(vp_can_frame_t *f, uint8_t counter, uint8_t flags)
{
    const uint32_t t0 = mcu_cycles();
    __real_vp_e2e_seal(f, counter, flags);
    account(PROF_E2E_SEAL, t0);
}

int __real_vp_fw_est_update(vp_fw_est_t *e, uint32_t raw, uint32_t count_bits, float kp, float ki,
                            float dt, uint32_t max_step);
int __wrap_vp_fw_est_update(vp_fw_est_t *e, uint32_t raw, uint32_t count_bits, float kp, float ki,
                            float dt, uint32_t max_step);
int __wrap_vp_fw_est_update(vp_fw_est_t *e, uint32_t raw, uint32_t count_bits, float kp, float ki,
                            float dt, uint32_t max_step)
{
    const uint32_t t0 = mcu_cycles();
    const int r = __real_vp_fw_est_update(e, raw, count_bits, kp, ki, dt, max_step);
    account(PROF_EST, t0);
    return r;
}

void __real_vp_fw_afc_update_comp(vp_fw_afc_t *a, const vp_fw_params_t *p, int ch, float omega);
void __wrap_vp_fw_afc_update_comp(vp_fw_afc_t *a, const vp_fw_params_t *p, int ch, float omega);
void __wrap_vp_fw_afc_update_comp(vp_fw_afc_t *a, const vp_fw_params_t *p, int ch, float omega)
{
    const uint32_t t0 = mcu_cycles();
    __real_vp_fw_afc_update_comp(a, p, ch, omega);
    account(PROF_AFC_COMP, t0);
}

int __real_vp_fw_params_check(const vp_fw_params_t *p, const char **bad_name);
int __wrap_vp_fw_params_check(const vp_fw_params_t *p, const char **bad_name);
int __wrap_vp_fw_params_check(const vp_fw_params_t *p, const char **bad_name)
{
    const uint32_t t0 = mcu_cycles();
    const int r = __real_vp_fw_params_check(p, bad_name);
    account(PROF_PARAMS_CHECK, t0);
    return r;
}
