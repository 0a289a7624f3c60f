/*
 * The controller core against a small plant, for the fuzz harnesses: two cranks (inertia, a
 * first-order current loop, viscous load and a 2-omega ripple), their 24-bit encoders and an
 * accelerometer, sent as the real plant sends them (SYNC, ACC every 2nd tick, ENC; heartbeat
 * every 100 ms), and the plant's TORQUE rule (E2E intact, counter = the tick's SYNC). Far cheaper
 * than the paper's model, which the closed-loop tests cover; enough to reach every state.
 *
 * Every step of the core is checked (fz_fail on a violation):
 *   - at most VP_FW_TX_MAX frames, each of which passes its own decoder (id, dlc, CRC, ranges);
 *   - at most one TORQUE, and it is the last frame; exactly one when the tick's SYNC was
 *     delivered intact and in sequence;
 *   - TORQUE within the current tau_max; zero torque and no enable outside SPINUP, LOCKED and
 *     STOPPING; the core's torques, speeds and gamma error finite.
 */
#ifndef VP_FZ_LOOP_H
#define VP_FZ_LOOP_H

#include "vp/fw.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define FZ_EXTRA_MAX 8

typedef struct {
    vp_fw_t fw;
    /* plant */
    double phi[2], w[2], tau_act[2], tau_cmd[2];
    uint32_t cpr, enc0[2];
    double acc_gain[2]; /* accelerometer x, y scale (1: the default) */
    uint64_t tick;
    uint32_t now_us;
    uint8_t sync_ctr;
    uint8_t cmd_ctr;
    /* freshness: the plant's epoch token and the controller boot it is bound to; the tool's
     * view of the controller's freshness value, learned from its FRESH and ACK frames */
    uint32_t p_token, bound_token;
    vp_fv_t tool_fv;
    bool tool_knows_fv;
    uint8_t enable_flags;
    uint32_t last_torque_tick;
    /* wire faults for the next tick */
    bool drop_sync, drop_enc, drop_acc, corrupt_enc;
    bool enc_plain; /* the encoder input is a plain counter (ENC) until toggled back (ENCF) */
    /* frames of other nodes for the next tick: before the SYNC or after the ENC */
    vp_can_frame_t extra[FZ_EXTRA_MAX];
    size_t nextra;
    bool extra_first;
    /* the core's frames of the last tick */
    vp_can_frame_t tx[VP_FW_TX_MAX];
    size_t ntx;
    /* observations */
    uint64_t torque_frames, torque_nonzero, running_ticks;
    uint8_t max_state_seen;
    bool trace; /* FZ_TRACE set in the environment: one line per tick on stderr */
} fz_loop_t;

/* 0 ok, -1 when the core refuses the parameters */
int fz_loop_init(fz_loop_t *L, const vp_fw_params_t *p);
/* queue a frame for the next tick (dropped when FZ_EXTRA_MAX are queued) */
void fz_loop_add(fz_loop_t *L, const vp_can_frame_t *f);
/* one I/O period: plant frames and the queued ones to the core, its answer checked, the plant
 * advanced */
void fz_loop_tick(fz_loop_t *L);
/* a CMD sealed as a tool seals it (with the freshness value learned from the bus) */
void fz_loop_cmd(fz_loop_t *L, uint8_t cmd, uint8_t flags, uint8_t mode, int16_t omega_crads,
                 int16_t gamma_cdeg);
/* an expedited SDO request to the controller (a download sealed as a tool seals it) */
void fz_loop_sdo(fz_loop_t *L, uint8_t cs, uint16_t index, uint8_t sub, uint32_t data);

#endif
