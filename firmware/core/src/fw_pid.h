/*
 * The one PID step unit of the control loops (after moteus fw/pid.h): a configuration, a state
 * and two steps per tick.
 *
 *   u   = vp_fw_pid_out(&cfg, &st, e, de);          feedback: kp e + kd de + integral
 *   cmd = u + feedforward terms (the caller's, in its order)
 *   tau = vp_fw_pid_apply(&cfg, &st, e, cmd, lim, dt);   saturated command
 *
 * vp_fw_pid_apply() integrates conditionally (anti-windup): not while the total command is at
 * the limit and the error would drive it further, and within +-ilim. The error rate de is the
 * caller's (backward difference of the loop's own error, see fw_control.c), so that the unit
 * serves position, speed and phase loops alike. A loop without an integrator has ki = ilim = 0.
 */
#ifndef VP_FW_PID_H
#define VP_FW_PID_H

#include "fw_int.h"

typedef struct {
    float kp;   /* output per unit of error */
    float ki;   /* output per unit of error and second */
    float kd;   /* output per unit of error rate */
    float ilim; /* clamp of the integral term (output units) */
} vp_fw_pid_cfg_t;

/* the feedback of this tick: proportional + derivative + the integral of the previous ticks */
static inline float vp_fw_pid_out(const vp_fw_pid_cfg_t *c, const vp_fw_pid_t *s, float e, float de)
{
    return c->kp * e + c->kd * de + s->integ;
}

/* the command cmd (feedback plus feedforward) limited to +-lim; the integral advances over dt
 * unless cmd is at the limit with e pushing it further (conditional integration) */
static inline float vp_fw_pid_apply(const vp_fw_pid_cfg_t *c, vp_fw_pid_t *s, float e, float cmd,
                                    float lim, float dt)
{
    if (!((cmd >= lim && e > 0.0f) || (cmd <= -lim && e < 0.0f))) {
        s->integ = vp_fw_clampf(s->integ + c->ki * e * dt, -c->ilim, c->ilim);
    }
    return vp_fw_clampf(cmd, -lim, lim);
}

static inline void vp_fw_pid_reset(vp_fw_pid_t *s)
{
    s->integ = 0.0f;
}

#endif
