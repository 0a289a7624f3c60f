/*
 * The plant's CAN node role, as a pure library: the model (plant/model) plus
 * the codec (protocol). No sockets, no clock: a program (plant/node/vp-plant,
 * or an in-process fixture) moves the frames and decides the pacing.
 *
 * One tick:
 *   n = vp_pnode_begin_tick(pn, tx, cap);   frames to send now, in order:
 *                                           [HB] [FRESH] [EMCY] SYNC [ACC] ENC
 *   for each frame received: vp_pnode_rx(pn, &f);  returns 1 once this
 *                                           tick's TORQUE has been accepted
 *   vp_pnode_end_tick(pn);                  drive watchdog, then the model
 *                                           advances one I/O period
 */
#ifndef VP_PNODE_H
#define VP_PNODE_H

#include "vp/model.h"
#include "vp/proto.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define VP_PNODE_TX_MAX 8

typedef struct {
    /* drives lose torque when no valid TORQUE enabling them came for this long (default 20 ms);
     * drives the last TORQUE disabled have no torque to lose: no trip, no EMCY */
    uint32_t wdg_timeout_us;
    uint32_t hb_period_us; /* heartbeat period (default 100 ms) */
    bool lockstep;         /* announced in SYNC flags */
} vp_pnode_cfg_t;

typedef struct {
    vp_plant_t plant;
    vp_pnode_cfg_t cfg;
    uint64_t tick; /* ticks begun */
    uint64_t t_us; /* simulated time at the start of the current tick */
    uint32_t io_us;
    uint8_t sync_counter;      /* counter of the current tick's SYNC */
    bool torque_this_tick;     /* TORQUE for the current SYNC accepted */
    bool torque_any_this_tick; /* any TORQUE applied in this tick (its own or a late one) */
    uint64_t last_torque_us;
    bool have_torque;
    bool wdg_tripped;
    bool emcy_pending;
    uint8_t emcy_fault;
    double tau_cmd[2]; /* N·m, as commanded (0 when the watchdog tripped) */
    uint8_t enable_flags;
    vp_seq_t torque_seq;
    vp_rx_stats_t rx; /* TORQUE and other frames, counted */
    uint64_t ignored; /* valid frames of the protocol meant for other nodes */
    uint64_t wdg_trips;
    uint64_t ticks_without_torque; /* ticks in which no TORQUE was applied */
    uint64_t torque_late;          /* real time: previous ticks' answers applied late */
    bool booted;                   /* boot-up heartbeat sent */
    /* the controller as its frames show it (valid STATUS and LOOP, last of each) */
    bool have_status, have_loop;
    vp_status_t status;
    vp_loop_t loop;
    /* freshness (vp/proto.h): TORQUE is taken only when sealed for the controller boot the
     * plant is bound to (its FRESH 0x2C2) and the plant's present epoch token (FRESH 0x2C1); a
     * new epoch whenever the drives were cut (watchdog, a second controller, a frame with one
     * of the plant's own ids from another sender) */
    uint32_t p_token;       /* the epoch token P */
    uint32_t bound_token;   /* the controller boot T, 0: none yet */
    uint64_t epochs;        /* epoch tokens drawn */
    uint64_t rebinds;       /* a new controller boot taken after the bound one fell silent */
    uint64_t dup_frames;    /* frames with one of our own ids from another sender */
    uint64_t echoes;        /* copies of our own recent frames come back: dropped */
    vp_echo_t echo;         /* our last frames sent, to tell an echo from a second sender */
    uint64_t dup_ctl;       /* a second controller boot announced while the bound one ran */
    uint64_t torque_unauth; /* TORQUE not sealed for (T, P): another boot, epoch, a replay */
    uint64_t torque_ok;     /* TORQUE accepted (rx.ok counts the controller's FRESH too) */
    bool fresh_pending;     /* announce FRESH in the next burst */
    bool fresh_boot;        /* ... with VP_FRESH_F_BOOT (a new epoch) */
    uint8_t fresh_ctr;
    bool legacy; /* the protocol before freshness: plain TORQUE, no FRESH (old recordings) */
} vp_pnode_t;

void vp_pnode_cfg_default(vp_pnode_cfg_t *cfg);
/* validates the parameters; 0 ok, -1 with message */
int vp_pnode_init(vp_pnode_t *pn, const vp_params_t *p, const vp_pnode_cfg_t *cfg, char *err,
                  size_t errlen);
size_t vp_pnode_begin_tick(vp_pnode_t *pn, vp_can_frame_t *tx, size_t cap);
/* returns 1 when f was this tick's answer: its TORQUE accepted, or a TORQUE with this tick's
 * counter not sealed for the bound controller boot and present epoch (refused, no torque: the
 * epoch token is announced again); 0 otherwise (counted in pn->rx) */
int vp_pnode_rx(vp_pnode_t *pn, const vp_can_frame_t *f);
void vp_pnode_end_tick(vp_pnode_t *pn);
/* the controller is known dead (its silence, see vp/prun.h): the drive watchdog trips now
 * instead of after its timeout, if the drives were enabled (EMCY DRIVE_WDG at the next tick) */
void vp_pnode_cut_drives(vp_pnode_t *pn);
/* the first epoch token (vp_pnode_init draws it from the plant's seed: deterministic) */
void vp_pnode_set_token(vp_pnode_t *pn, uint32_t token);

#ifdef __cplusplus
}
#endif
#endif
