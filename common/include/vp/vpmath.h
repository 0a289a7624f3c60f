/*
 * Small shared facts and helpers: physical constants, angle wrapping, float bit
 * copies. Header-only, pure C11 (libm), no I/O: every library and program may
 * include it, the firmware core and the MCU image too.
 */
#ifndef VP_VPMATH_H
#define VP_VPMATH_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#define VP_G0 9.80665 /* m/s^2, standard gravity (the accelerometer's g) */
#define VP_G0F 9.80665f
#define VP_PI 3.14159265358979323846
#define VP_PIF 3.14159265358979323846f
#define VP_DEG_PER_RAD (180.0 / VP_PI)
#define VP_RAD_PER_DEG (VP_PI / 180.0)
#define VP_DEG_PER_RADF (180.0f / VP_PIF)
#define VP_RAD_PER_DEGF (VP_PIF / 180.0f)

/* an angle in degrees wrapped to (-180, 180] */
static inline double vp_wrap180(double d)
{
    d = fmod(d, 360.0);
    if (d > 180.0) {
        d -= 360.0;
    }
    if (d <= -180.0) {
        d += 360.0;
    }
    return d;
}

static inline float vp_wrap180f(float d)
{
    d = fmodf(d, 360.0f);
    if (d > 180.0f) {
        d -= 360.0f;
    }
    if (d <= -180.0f) {
        d += 360.0f;
    }
    return d;
}

/* IEEE-754 single bits <-> float (SDO REAL32 payloads), no aliasing */
static inline uint32_t vp_f2u(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static inline float vp_u2f(uint32_t u)
{
    float v;
    memcpy(&v, &u, sizeof v);
    return v;
}

#endif
