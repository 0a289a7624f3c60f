/* Optional profile of the control tick (VP_MCU_PROFILE, profile.c). */
#ifndef VP_MCU_PROFILE_H
#define VP_MCU_PROFILE_H

#include <stdint.h>

enum {
    PROF_COSF,
    PROF_SINF,
    PROF_ATAN2F,
    PROF_EXPF,
    PROF_E2E_OPEN,
    PROF_E2E_SEAL,
    PROF_EST,
    PROF_AFC_COMP,
    PROF_PARAMS_CHECK,
    PROF_N
};

typedef struct {
    const char *name;
    uint32_t calls, max;
    uint64_t sum;
} prof_entry_t;

extern prof_entry_t vp_mcu_prof[PROF_N];

#endif
