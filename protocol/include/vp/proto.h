/*
 * vibrophase machine-bus protocol: frame identifiers, payload layouts and the
 * codec. Pure C11, no I/O, no heap: used by the plant node, the firmware core,
 * the tools and the MCU port alike. protocol/vibrophase.dbc describes the very
 * same frames; tests/py/test_dbc.py checks that the two agree.
 *
 * Classic CAN 2.0A, 11-bit identifiers. Identifiers follow the CANopen
 * predefined connection set: SYNC 0x080, EMCY 0x080+node, TPDOn 0x180+0x100*(n-1)+node,
 * RPDO1 0x200+node, SDO 0x580+node / 0x600+node, heartbeat 0x700+node.
 *
 * End-to-end protection of every cyclic frame (AUTOSAR E2E profile-1 style):
 *   byte [dlc-2]: bits 0..3 alive counter (0..15), bits 4..7 frame flags
 *   byte [dlc-1]: CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xorout 0xFF) over
 *                 the identifier (low byte, then high byte) and bytes 0..dlc-2.
 * Heartbeat (CANopen, DLC 1), EMCY (CANopen, DLC 8) and SDO (CANopen expedited,
 * DLC 8) keep their standard CANopen layouts so that CANopen tools read them.
 *
 * Tick: the plant is the time master. Every I/O period it sends, in this order,
 * SYNC, ACC (when an accelerometer sample is due; SYNC flag VP_SYNC_F_ACC),
 * ENCF (an interpolating encoder input, the default) or ENC (a plain counter).
 * The alive counter of ACC and ENC/ENCF equals the counter of the SYNC they
 * were sampled at; ENC/ENCF closes the tick. The firmware answers every tick with
 * one TORQUE carrying the SYNC counter it answers, ahead of its frames with
 * higher identifiers (behind its EMCY, heartbeat and FRESH: firmware/README.md).
 */
#ifndef VP_PROTO_H
#define VP_PROTO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- generic frame ------------------------------------------------------ */

#define VP_CAN_F_EXT 0x01u /* 29-bit identifier (never produced by vibrophase) */
#define VP_CAN_F_RTR 0x02u /* remote request */
#define VP_CAN_F_ERR 0x04u /* error frame from the controller (id = error class) */

typedef struct {
    uint32_t id;
    uint8_t dlc;
    uint8_t flags;
    uint8_t data[8];
} vp_can_frame_t;

/* ---- nodes and identifiers ---------------------------------------------- */

#define VP_NODE_PLANT 1u /* machine I/O: drives, encoders, accelerometer */
#define VP_NODE_FW 2u    /* the controller */
#define VP_NODE_TOOL 3u  /* vpctl and other tools, when they heartbeat */

#define VP_NODE_MAX 0x7Fu /* CANopen node ids are 1..127 */

#define VP_ID_NMT 0x000u
#define VP_ID_SYNC 0x080u
#define VP_ID_EMCY(node) (0x080u + (node))
#define VP_ID_ENC 0x181u    /* plant TPDO1 */
#define VP_ID_ENCF 0x1C1u   /* plant TPDO5: ENC in 1/16 count (an interpolating encoder input) */
#define VP_ID_ACC 0x281u    /* plant TPDO2 */
#define VP_ID_DISP 0x381u   /* plant TPDO3 (optional displacement sensor) */
#define VP_ID_TORQUE 0x182u /* firmware TPDO1 -> plant */
#define VP_ID_STATUS 0x282u /* firmware TPDO2 */
#define VP_ID_ORBIT 0x382u  /* firmware TPDO3 */
#define VP_ID_LOOP 0x482u   /* firmware TPDO4 */
#define VP_ID_SHAPE 0x3C2u  /* firmware: orbit ellipse semi-axes and orientation */
#define VP_ID_SHAPEQ 0x4C2u /* firmware: axis ratio, sense, 2w content, shape target */
#define VP_ID_CMD 0x202u    /* firmware RPDO1 <- tools */
#define VP_ID_ACK 0x1C2u /* firmware -> tools: CMD acknowledgement (0x180 + 0x40 + node, TPDO5) */
#define VP_ID_SDO_TX(node) (0x580u + (node)) /* server -> client */
#define VP_ID_SDO_RX(node) (0x600u + (node)) /* client -> server */
#define VP_ID_HB(node) (0x700u + (node))
/* freshness announcement of a node's boot (0x280 + 0x40 + node): 0x2C1 plant, 0x2C2 controller */
#define VP_ID_FRESH(node) (0x2C0u + (node))

/* payload lengths */
#define VP_DLC_SYNC 2u
#define VP_DLC_ENC 8u
#define VP_DLC_ENCF 8u
#define VP_DLC_ACC 6u
#define VP_DLC_DISP 6u
#define VP_DLC_TORQUE 6u
#define VP_DLC_STATUS 8u
#define VP_DLC_ORBIT 8u
#define VP_DLC_LOOP 8u
#define VP_DLC_SHAPE 8u
#define VP_DLC_SHAPEQ 8u
#define VP_DLC_CMD 8u
#define VP_DLC_ACK 8u
#define VP_DLC_FRESH 8u
#define VP_DLC_HB 1u
#define VP_DLC_EMCY 8u
#define VP_DLC_SDO 8u

/* default periods */
#define VP_PERIOD_IO_US 1000u      /* SYNC, ENC, TORQUE */
#define VP_ACC_DIV 2u              /* ACC every 2nd SYNC: 500 Hz */
#define VP_PERIOD_STATUS_US 20000u /* STATUS 50 Hz */
#define VP_PERIOD_ORBIT_US 100000u /* ORBIT, LOOP, SHAPE, SHAPEQ 10 Hz */
#define VP_PERIOD_HB_US 100000u    /* heartbeats 10 Hz */

/* ---- result codes --------------------------------------------------------- */

typedef enum {
    VP_OK = 0,
    VP_E_ID = -1,     /* identifier not handled by this decoder/receiver */
    VP_E_DLC = -2,    /* wrong length */
    VP_E_CRC = -3,    /* CRC mismatch */
    VP_E_REPEAT = -4, /* alive counter equal to the previous one */
    VP_E_SEQ = -5,    /* alive counter skipped (out of sequence) */
    VP_E_STALE = -6,  /* sampled at an older SYNC than the current one */
    VP_E_RANGE = -7,  /* field value out of its defined range */
    VP_E_FORMAT = -8, /* RTR / extended / error frame where a data frame is expected */
    VP_E_AUTH = -9    /* not fresh: not sealed with the receiver's freshness value (a command
                       * recorded at another boot or counter, or sealed by no one) */
} vp_rc_t;

const char *vp_rc_str(vp_rc_t rc);

/* ---- E2E primitives ---------------------------------------------------- */

uint8_t vp_crc8(uint32_t id, const uint8_t *data, size_t n);
/* writes counter/flags and CRC into a frame whose id, dlc and payload are set */
void vp_e2e_seal(vp_can_frame_t *f, uint8_t counter, uint8_t flags);
/* checks format, dlc == expected and CRC; extracts counter (0..15) and flags (high nibble) */
vp_rc_t vp_e2e_open(const vp_can_frame_t *f, uint8_t expected_dlc, uint8_t *counter,
                    uint8_t *flags);

/* per-identifier sequence state of a receiver */
typedef struct {
    uint8_t last;
    bool valid;
} vp_seq_t;
/* VP_OK when counter == last+1 (mod 16) or the first one; VP_E_REPEAT, VP_E_SEQ otherwise.
 * The reference follows the received counter in every case, so one lost frame
 * costs one rejected frame and the stream re-synchronises. */
vp_rc_t vp_seq_check(vp_seq_t *s, uint8_t counter);
void vp_seq_reset(vp_seq_t *s);
/* freshness of a sensor frame: VP_OK when its alive counter equals the counter
 * of the current SYNC (both taken mod 16), VP_E_STALE otherwise */
vp_rc_t vp_check_fresh(uint8_t frame_counter, uint8_t sync_counter);

/* counted rejections of a receiver; never silently dropped */
typedef struct {
    uint32_t ok;
    uint32_t bad_id;
    uint32_t bad_dlc;
    uint32_t bad_crc;
    uint32_t repeated;
    uint32_t skipped;
    uint32_t stale;
    uint32_t bad_range;
    uint32_t bad_format;
    uint32_t bad_auth; /* VP_E_AUTH */
} vp_rx_stats_t;
void vp_rx_stats_count(vp_rx_stats_t *st, vp_rc_t rc);
uint32_t vp_rx_stats_rejected(const vp_rx_stats_t *st);

/* ---- messages ------------------------------------------------------------- */

#define VP_SYNC_F_ACC 0x10u      /* an ACC frame follows in this tick */
#define VP_SYNC_F_LOCKSTEP 0x20u /* the plant waits for TORQUE before the next tick */
typedef struct {
    uint8_t counter; /* 0..15 */
    uint8_t flags;
} vp_sync_t;

#define VP_ENC_F_INDEX2 0x10u /* index pulse of channel 2 seen since last frame */
#define VP_ENC_F_INDEX3 0x20u
#define VP_ENC_F_FAULT2 0x40u
#define VP_ENC_F_FAULT3 0x80u
#define VP_ENC_COUNT_BITS 24u /* low 24 bits of each encoder's 32-bit counter */
/* ENCF (0x1C1) is ENC from an interpolating encoder input: the same layout and flags, each field
 * the position in 1/16 count (low 4 bits: the place within the count, from the edge times of a
 * capture timer: the time since the last edge over the time between the last two), so 20 bits of
 * whole counts. A plant sends one of ENC and ENCF per tick. */
#define VP_ENCF_FRAC_BITS 4u
static inline bool vp_id_is_enc(uint32_t id)
{
    return id == VP_ID_ENC || id == VP_ID_ENCF;
}
typedef struct {
    uint32_t count[2]; /* [0] channel 2, [1] channel 3; 0..2^24-1 (ENCF: in 1/16 count) */
    uint8_t counter;
    uint8_t flags;
    uint8_t frac_bits; /* 0: ENC (whole counts), VP_ENCF_FRAC_BITS: ENCF */
} vp_enc_t;

#define VP_ACC_F_SAT 0x10u              /* a sample was clipped at the range */
#define VP_ACC_LSB_G (16.0f / 32768.0f) /* default range +-16 g, 16 bit */
typedef struct {
    int16_t raw[2]; /* x, y in sensor LSB */
    uint8_t counter;
    uint8_t flags;
} vp_acc_t;

typedef struct {
    int16_t um[2]; /* x1, y1 in micrometres */
    uint8_t counter;
    uint8_t flags;
} vp_disp_t;

#define VP_TQ_F_EN2 0x10u /* drive of channel 2 enabled */
#define VP_TQ_F_EN3 0x20u
#define VP_TORQUE_LSB_NM 0.01f
typedef struct {
    int16_t cnm[2];  /* torque command, 0.01 N·m, [0] channel 2, [1] channel 3 */
    uint8_t counter; /* = counter of the SYNC answered */
    uint8_t flags;
} vp_torque_t;

/* range of every gamma/phase field (STATUS.gamma, ORBIT.delta, LOOP.gamma_ref, CMD.gamma) */
#define VP_GAMMA_MAX_CDEG 18000

/* controller states (STATUS.state) */
typedef enum {
    VP_ST_BOOT = 0,
    VP_ST_IDLE = 1,
    VP_ST_SPINUP = 2,
    VP_ST_LOCKED = 3,
    VP_ST_STOPPING = 4,
    VP_ST_FAULT = 5
} vp_state_t;
const char *vp_state_str(uint8_t st);

/* fault codes (STATUS.fault: the first active fault; LOOP.faults: bit (code-1)) */
typedef enum {
    VP_FLT_NONE = 0,
    VP_FLT_SYNC_TIMEOUT = 1,
    VP_FLT_SENSOR_TIMEOUT = 2,
    VP_FLT_E2E_RATE = 3,
    VP_FLT_OVERSPEED = 4,
    VP_FLT_LOCK_LOST = 5,
    VP_FLT_PLANT_HB = 6,
    VP_FLT_ENCODER = 7,
    VP_FLT_PARAM = 8,
    VP_FLT_DRIVE_WDG = 9,     /* plant side: drive watchdog tripped */
    VP_FLT_TORQUE_LIMIT = 10, /* no split of the two drives' torque holds gamma: the drive named
                               * in the EMCY info lacked the torque given there (VP_TLIM_*) */
    VP_FLT_DUP_NODE = 11      /* a frame with one of this node's own ids from another sender:
                               * a second node with the same id, or a recording played onto
                               * the bus; plant side (EMCY): a second controller boot */
} vp_fault_t;
#define VP_FLT_LAST VP_FLT_DUP_NODE
const char *vp_fault_str(uint8_t code);

#define VP_STATUS_F_ENABLED 0x10u /* drives enabled */
/* since the previous STATUS: the master gave up speed torque so that gamma held (gamma
 * priority, firmware parameter gamma_priority) */
#define VP_STATUS_F_SHARED 0x20u
/* since the previous STATUS: no split of the two drives' torque delivered what gamma asked
 * (|tau2 - tau3| wanted beyond 2 tau_max); the lack episode is in the diagnostics 0x2121.. */
#define VP_STATUS_F_LACK 0x40u
typedef struct {
    uint8_t state;
    uint8_t fault;
    int16_t gamma_cdeg;  /* measured gamma, 0.01 deg, (-180, 180] */
    int16_t omega_crads; /* measured master crank speed, 0.01 rad/s */
    uint8_t counter;
    uint8_t flags;
} vp_status_t;

typedef struct {
    uint16_t x_um;      /* fundamental amplitude X of x1, micrometres */
    uint16_t y_um;      /* fundamental amplitude Y of y1 */
    int16_t delta_cdeg; /* phase psi_y - psi_x, 0.01 deg */
    uint8_t counter;
    uint8_t flags; /* VP_ORBIT_F_* */
} vp_orbit_t;
#define VP_ORBIT_F_VALID 0x10u /* X, Y (and Delta unless F_NODELTA) are a valid estimate */
/* Delta undefined (sent as 0): one amplitude below 1 % of the other, a line along an axis */
#define VP_ORBIT_F_NODELTA 0x20u

typedef struct {
    int16_t gamma_ref_cdeg; /* slewed gamma reference, 0.01 deg */
    int16_t gamma_err_mdeg; /* gamma error, 0.001 deg, saturated at +-32.767 deg */
    uint16_t faults;        /* latched fault bits, bit (code-1) */
    uint8_t counter;
    uint8_t flags;
} vp_loop_t;
#define VP_LOOP_F_ORBIT 0x10u     /* orbit mode: gamma_ref is set by the orbit loop */
#define VP_LOOP_F_ORBIT_OK 0x20u  /* orbit mode: the last orbit estimate is at its target */
#define VP_LOOP_F_ORBIT_SAT 0x40u /* orbit mode: gamma held at the trim limit */

/* SHAPE: the fundamental orbit as an ellipse (x1 + j y1 = P+ e^{j phi} + P- e^{-j phi}):
 * semi-axes |P+| + |P-| and ||P+| - |P-||, orientation of the major axis from x1 */
typedef struct {
    uint16_t major_um;   /* semi-major axis, micrometres */
    uint16_t minor_um;   /* semi-minor axis */
    int16_t orient_cdeg; /* major-axis angle from x1, 0.01 deg, (-90, 90] */
    uint8_t counter;
    uint8_t flags;
} vp_shape_t;
#define VP_SHAPE_F_VALID 0x10u  /* semi-axes valid (the orbit estimate is) */
#define VP_SHAPE_F_ORIENT 0x20u /* orientation defined: not a circle (axis ratio <= 0.99) */
#define VP_SHAPE_ORIENT_MAX_CDEG 9000

/* sense of rotation of the orbit in the (x1, y1) plane, y1 up (SHAPEQ.sense) */
typedef enum { VP_SENSE_NONE = 0, VP_SENSE_CCW = 1, VP_SENSE_CW = 2 } vp_sense_t;
/* target of the orbit loop (SHAPEQ.target) */
typedef enum {
    VP_TGT_NONE = 0,    /* phase mode */
    VP_TGT_ZETA = 1,    /* orbit mode: aspect angle zeta */
    VP_TGT_LINE = 2,    /* shape mode: a line at an angle */
    VP_TGT_ELLIPSE = 3, /* shape mode: axis ratio, orientation, sense */
    VP_TGT_CIRCLE = 4,  /* shape mode: a circle with a sense */
    VP_TGT_LAST = 4
} vp_target_t;
/* SHAPEQ: the orbit's quality figures and the loop's target */
typedef struct {
    uint16_t ratio_e4; /* minor / major, 0.0001, 0..1 */
    uint16_t h2_e4;    /* 2w content: |2w displacement| / |fundamental|, 0.0001, saturated */
    uint8_t sense;     /* vp_sense_t; NONE for a line (axis ratio < 0.01) */
    uint8_t target;    /* vp_target_t */
    uint8_t counter;
    uint8_t flags;
} vp_shapeq_t;
#define VP_SHAPEQ_F_RATIO 0x10u   /* ratio valid (the orbit estimate is) */
#define VP_SHAPEQ_F_H2 0x20u      /* 2w content valid */
#define VP_SHAPEQ_F_REACHED 0x40u /* shape mode: the orbit is at the target within tolerance */
#define VP_SHAPEQ_F_BEST 0x80u    /* shape mode: settled at the best reachable orbit, short of it */
#define VP_SHAPEQ_RATIO_MAX 10000u

/* CMD: tools -> firmware */
typedef enum {
    VP_CMD_NOP = 0,
    VP_CMD_START = 1, /* spin up to omega_ref and lock gamma_ref */
    VP_CMD_STOP = 2,  /* controlled spin-down */
    VP_CMD_RESET = 3, /* clear faults (only way out of FAULT) */
    VP_CMD_SET = 4    /* update omega_ref / gamma_ref / mode without a state change */
} vp_cmd_code_t;
#define VP_CMD_F_OMEGA 0x10u /* omega_ref field valid */
#define VP_CMD_F_GAMMA 0x20u /* gamma_ref field valid */
#define VP_CMD_F_MODE 0x40u  /* mode field valid */
/* PHASE: GammaRef is gamma; ORBIT: GammaRef is the zeta target; SHAPE: the shape target staged
 * over SDO (shape_kind, shape_ratio, shape_angle_deg, shape_sense) becomes active, no GammaRef */
typedef enum { VP_MODE_PHASE = 0, VP_MODE_ORBIT = 1, VP_MODE_SHAPE = 2 } vp_mode_t;
typedef struct {
    uint8_t cmd;
    uint8_t mode;
    int16_t omega_crads;
    int16_t gamma_cdeg;
    uint8_t counter;
    uint8_t flags;
} vp_cmd_t;

/* ACK: firmware -> tools, one per CMD received intact (a duplicate gets the first one's answer
 * again), so that a tool knows whether and how its command was acted on. Result codes: */
typedef enum {
    VP_ACK_APPLIED = 0,       /* acted on (state, reference or mode changed as asked) */
    VP_ACK_NO_CHANGE = 1,     /* valid, nothing to do (STOP when idle, RESET without a fault) */
    VP_ACK_REFUSED_STATE = 2, /* not in this state: START or SET in FAULT (RESET first) */
    VP_ACK_NOT_READY = 3,     /* not yet: no valid encoder position (BOOT); send again */
    VP_ACK_REFUSED_RANGE = 4, /* a field out of range (omega >= overspeed, zeta outside 0..90) */
    VP_ACK_AMBIGUOUS = 5,     /* GammaRef without Mode while in the orbit mode */
    VP_ACK_NOT_FRESH = 6,     /* intact but sealed without the freshness value (vp_fv_t): learn
                               * the token and counter from FRESH 0x2C2 (or this ACK) and seal */
    VP_ACK_RESULT_LAST = 6
} vp_ack_result_t;
const char *vp_ack_result_str(uint8_t result);
typedef struct {
    uint8_t cmd;         /* command code of the CMD answered */
    uint8_t cmd_counter; /* its alive counter, 0..15 */
    uint8_t result;      /* vp_ack_result_t */
    uint8_t state;       /* controller state after the command */
    uint8_t fault;       /* first active fault after the command */
    uint8_t fv_next;     /* low byte of the controller's next command counter (after this one) */
    uint8_t counter;
    uint8_t flags;
} vp_ack_t;

/* CANopen heartbeat / NMT states */
#define VP_NMT_BOOTUP 0x00u
#define VP_NMT_STOPPED 0x04u
#define VP_NMT_OPERATIONAL 0x05u
#define VP_NMT_PREOP 0x7Fu
typedef struct {
    uint8_t node;
    uint8_t state;
} vp_hb_t;

/* CANopen EMCY */
#define VP_EMCY_NO_ERROR 0x0000u
#define VP_EMCY_COMM 0x8100u
#define VP_EMCY_HEARTBEAT 0x8130u
#define VP_EMCY_PROTOCOL 0x8200u
#define VP_EMCY_DEVICE 0xFF00u
#define VP_EMCY_REG_GENERIC 0x01u /* error register (object 0x1001) bits */
#define VP_EMCY_REG_COMM 0x10u
typedef struct {
    uint8_t node;
    uint16_t code;
    uint8_t reg;
    uint8_t vp_fault;
    uint32_t info; /* firmware: VP_FLT_TORQUE_LIMIT as below, any other fault the latched fault
                    * bits (LOOP.faults); plant: fault specific */
} vp_emcy_t;

/* EMCY info of VP_FLT_TORQUE_LIMIT (firmware node), the u32 at bytes 4..7, little-endian:
 *   bits  0..7   the drive that lacked the torque: 2 (crank 2, slave) or 3 (crank 3, master)
 *   bits  8..19  the torque it lacked, the largest of the episode, 0.1 N m (0..409.5)
 *   bits 20..31  how long the episode lasted (first to last tick lacking), 10 ms (0..40.95 s)
 * Values beyond a field saturate it. */
typedef struct {
    uint8_t drive;    /* 2 or 3 */
    float lack_nm;    /* N m */
    float duration_s; /* s */
} vp_tlim_info_t;
uint32_t vp_tlim_info_pack(const vp_tlim_info_t *t);
void vp_tlim_info_unpack(uint32_t info, vp_tlim_info_t *t);

/* CANopen SDO, expedited transfers of up to 4 bytes */
#define VP_SDO_CCS_DOWNLOAD 0x23u        /* expedited write, 4 bytes */
#define VP_SDO_CCS_DOWNLOAD_NOSIZE 0x22u /* expedited write, size not indicated */
#define VP_SDO_CCS_DOWNLOAD_3 0x27u      /* expedited write, 3 bytes */
#define VP_SDO_CCS_DOWNLOAD_2 0x2Bu      /* expedited write, 2 bytes */
#define VP_SDO_CCS_DOWNLOAD_1 0x2Fu      /* expedited write, 1 byte */
#define VP_SDO_CCS_UPLOAD 0x40u          /* read */
#define VP_SDO_SCS_DOWNLOAD_OK 0x60u
#define VP_SDO_SCS_UPLOAD_4 0x43u
#define VP_SDO_SCS_UPLOAD_1 0x4Fu /* expedited upload of 1 byte (UNSIGNED8 objects) */
#define VP_SDO_ABORT 0x80u
#define VP_SDO_ABORT_NO_OBJECT 0x06020000u
#define VP_SDO_ABORT_RANGE 0x06090030u
#define VP_SDO_ABORT_READONLY 0x06010002u
#define VP_SDO_ABORT_CS 0x05040001u
#define VP_SDO_ABORT_STATE 0x08000022u /* not writable in the present device state */
/* a download not sealed with the freshness value (sub-index byte, vp_sdo_seal_fv) */
#define VP_SDO_ABORT_AUTH 0x08000020u
#define VP_SDO_ABORT_TYPE 0x06070010u /* data type / length does not match */
typedef struct {
    uint8_t node;
    uint8_t cs;
    uint16_t index;
    uint8_t sub;
    uint32_t data;
} vp_sdo_t;

/* ---- encoders / decoders ------------------------------------------------ */
/* encode: fill *f completely (id, dlc, payload, E2E). decode: check format,
 * id, dlc, CRC and field ranges; never touch *out on error. */

void vp_encode_sync(const vp_sync_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_sync(const vp_can_frame_t *f, vp_sync_t *m);
void vp_encode_enc(const vp_enc_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_enc(const vp_can_frame_t *f, vp_enc_t *m);
/* ENC or ENCF by m->frac_bits (0 or VP_ENCF_FRAC_BITS); decode takes either id and sets it */
void vp_encode_acc(const vp_acc_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_acc(const vp_can_frame_t *f, vp_acc_t *m);
void vp_encode_disp(const vp_disp_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_disp(const vp_can_frame_t *f, vp_disp_t *m);
void vp_encode_torque(const vp_torque_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_torque(const vp_can_frame_t *f, vp_torque_t *m);
void vp_encode_status(const vp_status_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_status(const vp_can_frame_t *f, vp_status_t *m);
void vp_encode_orbit(const vp_orbit_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_orbit(const vp_can_frame_t *f, vp_orbit_t *m);
void vp_encode_loop(const vp_loop_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_loop(const vp_can_frame_t *f, vp_loop_t *m);
void vp_encode_shape(const vp_shape_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_shape(const vp_can_frame_t *f, vp_shape_t *m);
void vp_encode_shapeq(const vp_shapeq_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_shapeq(const vp_can_frame_t *f, vp_shapeq_t *m);
void vp_encode_cmd(const vp_cmd_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_cmd(const vp_can_frame_t *f, vp_cmd_t *m);
void vp_encode_ack(const vp_ack_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_ack(const vp_can_frame_t *f, vp_ack_t *m);
void vp_encode_hb(const vp_hb_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_hb(const vp_can_frame_t *f, vp_hb_t *m); /* any 0x701..0x77F */
void vp_encode_emcy(const vp_emcy_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_emcy(const vp_can_frame_t *f, vp_emcy_t *m); /* any 0x081..0x0FF */
/* SDO: `to_server` selects 0x600+node (request) or 0x580+node (response) */
void vp_encode_sdo(const vp_sdo_t *m, bool to_server, vp_can_frame_t *f);
vp_rc_t vp_decode_sdo(const vp_can_frame_t *f, bool to_server, vp_sdo_t *m);

/* ---- freshness: commands a replay cannot fake (issue 11; protocol/README.md) ------------------
 * Every boot of the controller draws a boot token T (32 bit, never 0) and keeps a command
 * counter N (16 bit, starting at T >> 16, +1 for every command it accepts as fresh: CMD and SDO
 * downloads, whatever their result). Both are announced in FRESH 0x2C2 (every 100 ms, at boot,
 * when the plant boots) and the low byte of N in every ACK. The plant draws an epoch token P
 * (at boot and again whenever its drive watchdog trips or a second controller shows up),
 * announced in FRESH 0x2C1 with the controller token it is bound to. Folded into the CRC-8
 * (AUTOSAR SecOC's freshness value, without a MAC: no payload byte is spent):
 *   CMD     byte 6 low nibble = N & 15; CRC over id, bytes 0..6, T, 0, N
 *   SDO     an expedited download's sub-index byte = CRC over id, cs, index, data, T, 0, N
 *           (never 0; uploads are not sealed: sub-index 0)
 *   TORQUE  CRC over id, bytes 0..4, T, P, 0: the plant takes TORQUE only from the controller
 *           boot it is bound to, in its present epoch
 * (the freshness bytes little-endian after the frame's own bytes: T as 4 bytes, P as 4 bytes,
 * N as 2 bytes). A recorded command meets another T or an N already used; it is refused and
 * counted (VP_E_AUTH). A party on the live bus reads T, N and P: this stops replays, not an
 * attacker; a truncated MAC (CMAC, >= 32 bit) needs payload room: CAN FD or a second frame. */
typedef struct {
    uint32_t token;   /* T, the controller's boot token */
    uint16_t counter; /* N, the next command counter */
} vp_fv_t;

#define VP_FRESH_F_BOOT 0x10u /* the first announcement of this token (a new boot or epoch) */
typedef struct {
    uint8_t node;    /* 1 plant, 2 controller */
    uint32_t token;  /* controller: T; plant: its epoch token P; never 0 */
    uint16_t value;  /* controller: N; plant: low 16 bits of the bound T (0: unbound) */
    uint8_t counter; /* E2E alive counter */
    uint8_t flags;   /* VP_FRESH_F_* */
} vp_fresh_t;
void vp_encode_fresh(const vp_fresh_t *m, vp_can_frame_t *f);
vp_rc_t vp_decode_fresh(const vp_can_frame_t *f, vp_fresh_t *m); /* any 0x2C1..0x2FF */

/* a tool's command counter after an ACK: the known counter with its low byte replaced by the
 * ACK's fv_next, carried forward (at most 255 commands between two answers) */
uint16_t vp_fv_counter_next(uint16_t known, uint8_t ack_low);
/* a token from a seed (lockstep runs: deterministic), never 0; salt tells uses apart */
uint32_t vp_fv_token(uint64_t seed, uint32_t salt);
/* CRC-8 SAE J1850 over id, data[0..n), then a, b (4 bytes each) and c (2 bytes), LE */
uint8_t vp_crc8_fv(uint32_t id, const uint8_t *data, size_t n, uint32_t a, uint32_t b, uint16_t c);
/* CMD sealed with the freshness value (m->counter is replaced by fv->counter & 15) */
void vp_encode_cmd_fv(const vp_cmd_t *m, const vp_fv_t *fv, vp_can_frame_t *f);
/* as vp_decode_cmd, with VP_E_AUTH when the frame is not sealed with fv */
vp_rc_t vp_decode_cmd_fv(const vp_can_frame_t *f, const vp_fv_t *fv, vp_cmd_t *m);
/* the sub-index byte of a sealed expedited download (1..255) */
uint8_t vp_sdo_auth(const vp_sdo_t *m, const vp_fv_t *fv);
/* an SDO download request sealed with fv: m->sub is replaced by vp_sdo_auth */
void vp_encode_sdo_fv(const vp_sdo_t *m, const vp_fv_t *fv, vp_can_frame_t *f);
/* TORQUE sealed for the plant epoch p_token of the controller boot t_token */
void vp_encode_torque_fv(const vp_torque_t *m, uint32_t t_token, uint32_t p_token,
                         vp_can_frame_t *f);
/* as vp_decode_torque, with VP_E_AUTH when not sealed for (t_token, p_token) */
vp_rc_t vp_decode_torque_fv(const vp_can_frame_t *f, uint32_t t_token, uint32_t p_token,
                            vp_torque_t *m);
/* a frame of the old protocol, sealed without freshness, re-sealed with it (CMD: counter and
 * CRC; SDO download request: sub-index): what a tool replaying a pre-freshness recording on
 * purpose does. Other frames are copied. 1 when re-sealed, 0 copied, -1 not intact. */
int vp_fv_reseal(const vp_can_frame_t *in, const vp_fv_t *fv, vp_can_frame_t *out);

/* ---- unit helpers ---------------------------------------------------------- */
int16_t vp_sat_i16(float v); /* round to nearest, saturate */
uint16_t vp_sat_u16(float v);

/* ---- bus load ---------------------------------------------------------------- */
/* worst-case bits of a classic base-format data frame with `dlc` bytes,
 * including maximal bit stuffing, CRC delimiter, ACK, EOF and 3-bit interframe
 * space: 47 + 8*dlc + floor((34 + 8*dlc - 1) / 4). 135 for dlc 8. */
uint32_t vp_frame_bits_worst(uint8_t dlc);
typedef struct {
    const char *name;
    uint32_t id;
    uint8_t dlc;
    uint32_t period_us; /* 0: sporadic (not in the cyclic load) */
} vp_frame_desc_t;
#define VP_FRAME_SET_MAX 24u /* enough room for vp_frame_set_default */
/* the default cyclic frame set at io_period_us; returns the count, fills up to cap.
 * io_period_us == 0 means VP_PERIOD_IO_US. The cyclic frames come first, then the
 * sporadic ones (CMD, EMCY, SDO) with period_us == 0. */
size_t vp_frame_set_default(uint32_t io_period_us, vp_frame_desc_t *out, size_t cap);
/* 1 when `id` (11-bit base format) is a frame of the protocol: one of
 * vp_frame_set_default's, NMT, or a heartbeat/EMCY/SDO id of any node; 0 otherwise.
 * A node counts a known frame meant for others as ignored, an unknown one as bad_id. */
int vp_id_known(uint32_t id);
/* the node that sends the frame `id` (11-bit base format): VP_NODE_PLANT, VP_NODE_FW or
 * VP_NODE_TOOL (CMD, SDO requests, a tool's heartbeat); 0 for an id of no node of ours. A frame
 * with one's own sender id from elsewhere is a second node with one's id, or a recording played
 * onto the bus (DUP_NODE). */
unsigned vp_id_sender(uint32_t id);

/* ---- own-frame echoes ----------------------------------------------------- */

/* A node's own frame coming back to it is an echo, not a second sender: a qdisc that duplicates
 * on a looping bus (netem on vcan echo=1 hands the copy to every socket, the sender's too), a
 * transceiver or a controller in loopback. An echo is byte for byte one of the node's last
 * VP_ECHO_N transmissions; a second node with the same id (or a recording) is not, because its
 * alive counters, tokens and CRCs differ. Such a copy is counted and dropped, not DUP_NODE. */
#define VP_ECHO_N 16u
typedef struct {
    vp_can_frame_t sent[VP_ECHO_N];
    uint8_t next; /* the slot the next transmission goes to */
    uint8_t n;    /* slots in use, <= VP_ECHO_N */
} vp_echo_t;
/* f was handed to the bus */
/* the same frame on the bus: id, format (EXT, RTR, ERR), length and data (a remote request's
 * data are not compared) */
bool vp_frame_same(const vp_can_frame_t *a, const vp_can_frame_t *b);
void vp_echo_sent(vp_echo_t *e, const vp_can_frame_t *f);
/* true when f equals (id, format, dlc, data) one of the last VP_ECHO_N frames sent */
bool vp_echo_is(const vp_echo_t *e, const vp_can_frame_t *f);
/* worst-case load in percent of bitrate */
double vp_bus_load_pct(const vp_frame_desc_t *set, size_t n, uint32_t bitrate);

#ifdef __cplusplus
}
#endif
#endif
