/*
 * proto_vectors: test vectors of the vibrophase codec for the Python tests.
 *
 *   proto_vectors dbc        one JSON object per line: every encoded frame with the
 *                            expected physical value of every DBC signal, then the
 *                            default frame set ({"set": ...})
 *   proto_vectors log FILE   writes FILE in candump -l format (vp_canlog_format) and
 *                            prints one JSON object per written frame
 */
#include "vp/canlog.h"
#include "vp/proto.h"

#include <stdio.h>
#include <string.h>

typedef struct {
    const char *name;
    double value;
} sig_t;

static void hex(const vp_can_frame_t *f, char *out)
{
    static const char h[] = "0123456789ABCDEF";
    const size_t n = f->dlc > 8u ? 8u : f->dlc;
    for (size_t i = 0; i < n; i++) {
        out[2 * i] = h[f->data[i] >> 4];
        out[2 * i + 1] = h[f->data[i] & 15u];
    }
    out[2 * n] = '\0';
}

static uint64_t t_now = 1700000000000000ull;

static void emit(const char *name, const vp_can_frame_t *f, const sig_t *s, size_t n)
{
    char data[17], line[VP_CANLOG_LINE_MAX];
    hex(f, data);
    t_now += 1000u;
    if (vp_canlog_format(line, sizeof line, t_now, "vcan0", f) < 0) {
        fprintf(stderr, "format failed\n");
        return;
    }
    line[strcspn(line, "\n")] = '\0';
    printf("{\"name\": \"%s\", \"id\": %u, \"dlc\": %u, \"data\": \"%s\", \"line\": \"%s\", "
           "\"signals\": {",
           name, (unsigned)f->id, (unsigned)f->dlc, data, line);
    for (size_t i = 0; i < n; i++) {
        printf("%s\"%s\": %.17g", i ? ", " : "", s[i].name, s[i].value);
    }
    printf("}}\n");
}

/* E2E signals: counter, one signal per defined flag bit, CRC */
#define E2E(f, counter, flags, ...)                                                                \
    {"Counter", (double)((counter)&15u)}, __VA_ARGS__,                                             \
    {                                                                                              \
        "CRC", (double)(f).data[(f).dlc - 1u]                                                      \
    }
#define BIT(name, flags, mask)                                                                     \
    {                                                                                              \
        name, ((flags) & (mask)) ? 1.0 : 0.0                                                       \
    }

/* the plant's cyclic frames and the controller's TORQUE */
static void vectors_io(void)
{
    vp_can_frame_t f;

    const vp_sync_t sync[] = {{0, 0}, {15, VP_SYNC_F_ACC}, {7, VP_SYNC_F_ACC | VP_SYNC_F_LOCKSTEP}};
    for (size_t i = 0; i < sizeof sync / sizeof sync[0]; i++) {
        const vp_sync_t *m = &sync[i];
        vp_encode_sync(m, &f);
        const sig_t s[] = {E2E(f, m->counter, m->flags, BIT("F_Acc", m->flags, VP_SYNC_F_ACC),
                               BIT("F_Lockstep", m->flags, VP_SYNC_F_LOCKSTEP))};
        emit("SYNC", &f, s, sizeof s / sizeof s[0]);
    }

    /* ENC: whole counts (frac_bits 0, a plain counter input) */
    const vp_enc_t enc[] = {{{0, 0}, 0, 0, 0},
                            {{0xFFFFFFu, 0x800000u}, 15, 0xF0, 0},
                            {{0x123456u, 0x000001u}, 9, VP_ENC_F_INDEX2 | VP_ENC_F_FAULT3, 0},
                            {{0x7FFFFFu, 0xABCDEFu}, 3, VP_ENC_F_INDEX3 | VP_ENC_F_FAULT2, 0}};
    for (size_t i = 0; i < sizeof enc / sizeof enc[0]; i++) {
        const vp_enc_t *m = &enc[i];
        vp_encode_enc(m, &f);
        const sig_t s[] = {{"Count2", (double)m->count[0]},
                           {"Count3", (double)m->count[1]},
                           E2E(f, m->counter, m->flags, BIT("F_Index2", m->flags, VP_ENC_F_INDEX2),
                               BIT("F_Index3", m->flags, VP_ENC_F_INDEX3),
                               BIT("F_Fault2", m->flags, VP_ENC_F_FAULT2),
                               BIT("F_Fault3", m->flags, VP_ENC_F_FAULT3))};
        emit("ENC", &f, s, sizeof s / sizeof s[0]);
    }

    /* ENCF: ENC's layout in 1/16 count (vp_encode_enc with frac_bits 4): 0, a place within the
     * count (1234 + 9/16), the top (2^20 - 1/16) on both channels, and each flag */
    const vp_enc_t encf[] = {
        {{0, 0}, 0, 0, VP_ENCF_FRAC_BITS},
        {{1234u * 16u + 9u, 0xFFFFFFu}, 15, 0xF0, VP_ENCF_FRAC_BITS},
        {{0xFFFFFFu, 0x000001u}, 9, VP_ENC_F_INDEX2 | VP_ENC_F_FAULT3, VP_ENCF_FRAC_BITS},
        {{0x800000u, 0xABCDEFu}, 3, VP_ENC_F_INDEX3 | VP_ENC_F_FAULT2, VP_ENCF_FRAC_BITS}};
    for (size_t i = 0; i < sizeof encf / sizeof encf[0]; i++) {
        const vp_enc_t *m = &encf[i];
        vp_encode_enc(m, &f);
        const double lsb = 1.0 / (double)(1u << VP_ENCF_FRAC_BITS); /* counts */
        const sig_t s[] = {{"Pos2", m->count[0] * lsb},
                           {"Pos3", m->count[1] * lsb},
                           E2E(f, m->counter, m->flags, BIT("F_Index2", m->flags, VP_ENC_F_INDEX2),
                               BIT("F_Index3", m->flags, VP_ENC_F_INDEX3),
                               BIT("F_Fault2", m->flags, VP_ENC_F_FAULT2),
                               BIT("F_Fault3", m->flags, VP_ENC_F_FAULT3))};
        emit("ENCF", &f, s, sizeof s / sizeof s[0]);
    }

    const int16_t pairs[][2] = {{0, 0}, {INT16_MIN, INT16_MAX}, {-1, 1}, {12345, -23456}};
    for (size_t i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
        const uint8_t c = (uint8_t)(i * 5u);
        const vp_acc_t a = {{pairs[i][0], pairs[i][1]}, c, (i & 1u) ? VP_ACC_F_SAT : 0u};
        vp_encode_acc(&a, &f);
        const double lsb = 16.0 / 32768.0;
        const sig_t sa[] = {{"AccX", a.raw[0] * lsb},
                            {"AccY", a.raw[1] * lsb},
                            E2E(f, a.counter, a.flags, BIT("F_Sat", a.flags, VP_ACC_F_SAT))};
        emit("ACC", &f, sa, sizeof sa / sizeof sa[0]);

        const vp_disp_t d = {{pairs[i][1], pairs[i][0]}, c, 0};
        vp_encode_disp(&d, &f);
        const sig_t sd[] = {{"DispX1", d.um[0] * 0.001},
                            {"DispY1", d.um[1] * 0.001},
                            {"Counter", c},
                            {"CRC", f.data[5]}};
        emit("DISP", &f, sd, sizeof sd / sizeof sd[0]);

        const vp_torque_t t = {{pairs[i][0], pairs[i][1]}, c, (uint8_t)((i & 3u) << 4)};
        vp_encode_torque(&t, &f);
        const sig_t st[] = {{"Torque2", t.cnm[0] * 0.01},
                            {"Torque3", t.cnm[1] * 0.01},
                            E2E(f, t.counter, t.flags, BIT("F_En2", t.flags, VP_TQ_F_EN2),
                                BIT("F_En3", t.flags, VP_TQ_F_EN3))};
        emit("TORQUE", &f, st, sizeof st / sizeof st[0]);
    }
}

/* the controller's cyclic frames, STATUS to SHAPEQ */
static void vectors_fw_cyclic(void)
{
    vp_can_frame_t f;

    const vp_status_t status[] = {
        {VP_ST_BOOT, VP_FLT_NONE, 0, 0, 0, 0},
        {VP_ST_LOCKED, VP_FLT_NONE, 18000, INT16_MAX, 15, 0x10},
        {VP_ST_FAULT, VP_FLT_DRIVE_WDG, -18000, INT16_MIN, 1, 0},
        {VP_ST_SPINUP, VP_FLT_LOCK_LOST, -1, 6283, 8, 0x10},
        {VP_ST_LOCKED, VP_FLT_NONE, 5, 9425, 3, VP_STATUS_F_ENABLED | VP_STATUS_F_SHARED},
        {VP_ST_FAULT, VP_FLT_TORQUE_LIMIT, 120, 9000, 9, VP_STATUS_F_SHARED | VP_STATUS_F_LACK}};
    for (size_t i = 0; i < sizeof status / sizeof status[0]; i++) {
        const vp_status_t *m = &status[i];
        vp_encode_status(m, &f);
        const sig_t s[] = {{"State", m->state},
                           {"Fault", m->fault},
                           {"Gamma", m->gamma_cdeg * 0.01},
                           {"Omega", m->omega_crads * 0.01},
                           E2E(f, m->counter, m->flags,
                               BIT("F_Enabled", m->flags, VP_STATUS_F_ENABLED),
                               BIT("F_Shared", m->flags, VP_STATUS_F_SHARED),
                               BIT("F_Lack", m->flags, VP_STATUS_F_LACK))};
        emit("STATUS", &f, s, sizeof s / sizeof s[0]);
    }

    const vp_orbit_t orbit[] = {{0, 0, 0, 0, 0},
                                {65535, 1, 0, 15, VP_ORBIT_F_VALID | VP_ORBIT_F_NODELTA},
                                {1234, 40000, 18000, 4, VP_ORBIT_F_VALID},
                                {100, 200, -18000, 7, VP_ORBIT_F_VALID}};
    for (size_t i = 0; i < sizeof orbit / sizeof orbit[0]; i++) {
        const vp_orbit_t *m = &orbit[i];
        vp_encode_orbit(m, &f);
        const sig_t s[] = {{"AmpX", m->x_um * 0.001},
                           {"AmpY", m->y_um * 0.001},
                           {"Delta", m->delta_cdeg * 0.01},
                           E2E(f, m->counter, m->flags, BIT("F_Valid", m->flags, VP_ORBIT_F_VALID),
                               BIT("F_NoDelta", m->flags, VP_ORBIT_F_NODELTA))};
        emit("ORBIT", &f, s, sizeof s / sizeof s[0]);
    }

    const vp_loop_t loop[] = {
        {0, 0, 0, 0, 0},
        {18000, INT16_MIN, 0x01FF, 15, VP_LOOP_F_ORBIT | VP_LOOP_F_ORBIT_OK},
        {-18000, INT16_MAX, 0x0021, 6, VP_LOOP_F_ORBIT | VP_LOOP_F_ORBIT_SAT}};
    for (size_t i = 0; i < sizeof loop / sizeof loop[0]; i++) {
        const vp_loop_t *m = &loop[i];
        vp_encode_loop(m, &f);
        const sig_t s[] = {{"GammaRef", m->gamma_ref_cdeg * 0.01},
                           {"GammaErr", m->gamma_err_mdeg * 0.001},
                           {"Faults", m->faults},
                           E2E(f, m->counter, m->flags, BIT("F_Orbit", m->flags, VP_LOOP_F_ORBIT),
                               BIT("F_OrbitOk", m->flags, VP_LOOP_F_ORBIT_OK),
                               BIT("F_OrbitSat", m->flags, VP_LOOP_F_ORBIT_SAT))};
        emit("LOOP", &f, s, sizeof s / sizeof s[0]);
    }

    const vp_shape_t shape[] = {{0, 0, 1, 0, 0},
                                {65535, 65535, 9000, 15, VP_SHAPE_F_VALID | VP_SHAPE_F_ORIENT},
                                {8100, 20, -8999, 7, VP_SHAPE_F_VALID}};
    for (size_t i = 0; i < sizeof shape / sizeof shape[0]; i++) {
        const vp_shape_t *m = &shape[i];
        vp_encode_shape(m, &f);
        const sig_t s[] = {{"Major", m->major_um * 0.001},
                           {"Minor", m->minor_um * 0.001},
                           {"Orient", m->orient_cdeg * 0.01},
                           E2E(f, m->counter, m->flags, BIT("F_Valid", m->flags, VP_SHAPE_F_VALID),
                               BIT("F_Orient", m->flags, VP_SHAPE_F_ORIENT))};
        emit("SHAPE", &f, s, sizeof s / sizeof s[0]);
    }

    const vp_shapeq_t shapeq[] = {
        {0, 0, VP_SENSE_NONE, VP_TGT_NONE, 0, 0},
        {10000, 65535, VP_SENSE_CW, VP_TGT_CIRCLE, 15, 0xF0},
        {25, 310, VP_SENSE_CCW, VP_TGT_LINE, 9, VP_SHAPEQ_F_RATIO | VP_SHAPEQ_F_BEST}};
    for (size_t i = 0; i < sizeof shapeq / sizeof shapeq[0]; i++) {
        const vp_shapeq_t *m = &shapeq[i];
        vp_encode_shapeq(m, &f);
        const sig_t s[] = {{"Ratio", m->ratio_e4 * 0.0001},
                           {"H2", m->h2_e4 * 0.0001},
                           {"Sense", m->sense},
                           {"Target", m->target},
                           E2E(f, m->counter, m->flags, BIT("F_Ratio", m->flags, VP_SHAPEQ_F_RATIO),
                               BIT("F_H2", m->flags, VP_SHAPEQ_F_H2),
                               BIT("F_Reached", m->flags, VP_SHAPEQ_F_REACHED),
                               BIT("F_Best", m->flags, VP_SHAPEQ_F_BEST))};
        emit("SHAPEQ", &f, s, sizeof s / sizeof s[0]);
    }
}

/* the sporadic frames (CMD, ACK, FRESH, HB, EMCY, SDO), then the default frame set */
static void vectors_sporadic(void)
{
    vp_can_frame_t f;

    /* within the ranges the controller accepts (the DBC's): omega [0, 149.99], gamma
     * (-180, 180]; the codec itself carries the whole i16 (test_proto) */
    const vp_cmd_t cmd[] = {{VP_CMD_NOP, VP_MODE_PHASE, 0, 0, 0, 0},
                            {VP_CMD_START, VP_MODE_ORBIT, 6283, -9000, 1, 0x70},
                            {VP_CMD_SET, VP_MODE_PHASE, 0, 18000, 15, VP_CMD_F_GAMMA},
                            {VP_CMD_RESET, VP_MODE_PHASE, 14999, -17999, 2, VP_CMD_F_MODE}};
    for (size_t i = 0; i < sizeof cmd / sizeof cmd[0]; i++) {
        const vp_cmd_t *m = &cmd[i];
        vp_encode_cmd(m, &f);
        const sig_t s[] = {{"Cmd", m->cmd},
                           {"Mode", m->mode},
                           {"OmegaRef", m->omega_crads * 0.01},
                           {"GammaRef", m->gamma_cdeg * 0.01},
                           E2E(f, m->counter, m->flags, BIT("F_Omega", m->flags, VP_CMD_F_OMEGA),
                               BIT("F_Gamma", m->flags, VP_CMD_F_GAMMA),
                               BIT("F_Mode", m->flags, VP_CMD_F_MODE))};
        emit("CMD", &f, s, sizeof s / sizeof s[0]);
    }

    const vp_ack_t ack[] = {
        {VP_CMD_START, 0, VP_ACK_APPLIED, VP_ST_SPINUP, VP_FLT_NONE, 0x12, 0, 0},
        {VP_CMD_SET, 15, VP_ACK_AMBIGUOUS, VP_ST_LOCKED, VP_FLT_NONE, 0xFF, 9, 0},
        {VP_CMD_START, 7, VP_ACK_REFUSED_STATE, VP_ST_FAULT, VP_FLT_DUP_NODE, 0, 15, 0},
        {VP_CMD_NOP, 3, VP_ACK_NOT_FRESH, VP_ST_IDLE, VP_FLT_DRIVE_WDG, 0x80, 1, 0}};
    for (size_t i = 0; i < sizeof ack / sizeof ack[0]; i++) {
        const vp_ack_t *m = &ack[i];
        vp_encode_ack(m, &f);
        const sig_t s[] = {{"Cmd", m->cmd},
                           {"CmdCounter", m->cmd_counter},
                           {"Result", m->result},
                           {"State", m->state},
                           {"Fault", m->fault},
                           {"FvNext", m->fv_next},
                           {"Counter", (double)(m->counter & 15u)},
                           {"CRC", (double)f.data[f.dlc - 1u]}};
        emit("ACK", &f, s, sizeof s / sizeof s[0]);
    }

    const vp_fresh_t fresh[] = {{VP_NODE_FW, 0x12345678u, 0x1234u, 0, VP_FRESH_F_BOOT},
                                {VP_NODE_FW, 0xFFFFFFFFu, 0xFFFFu, 15, 0},
                                {VP_NODE_PLANT, 1u, 0u, 3, VP_FRESH_F_BOOT},
                                {VP_NODE_PLANT, 0x80000001u, 0x5678u, 9, 0}};
    for (size_t i = 0; i < sizeof fresh / sizeof fresh[0]; i++) {
        const vp_fresh_t *m = &fresh[i];
        vp_encode_fresh(m, &f);
        const sig_t s[] = {{"Token", m->token},
                           {m->node == VP_NODE_FW ? "CmdCounterNext" : "BoundToken", m->value},
                           E2E(f, m->counter, m->flags, BIT("F_Boot", m->flags, VP_FRESH_F_BOOT))};
        emit(m->node == VP_NODE_FW ? "FRESH_FW" : "FRESH_PLANT", &f, s, sizeof s / sizeof s[0]);
    }

    static const char *const node_names[] = {"", "PLANT", "FW", "TOOL"};
    const uint8_t nmt[] = {VP_NMT_BOOTUP, VP_NMT_STOPPED, VP_NMT_OPERATIONAL, VP_NMT_PREOP};
    for (uint8_t node = 1; node <= 3; node++) {
        for (size_t i = 0; i < sizeof nmt; i++) {
            char name[16];
            snprintf(name, sizeof name, "HB_%s", node_names[node]);
            vp_encode_hb(&(vp_hb_t){node, nmt[i]}, &f);
            const sig_t s[] = {{"NMT_State", nmt[i]}};
            emit(name, &f, s, 1);
        }
    }

    const vp_emcy_t emcy[] = {
        {VP_NODE_PLANT, VP_EMCY_NO_ERROR, 0, VP_FLT_NONE, 0},
        {VP_NODE_PLANT, VP_EMCY_DEVICE, 0x81, VP_FLT_DRIVE_WDG, 0xFFFFFFFFu},
        {VP_NODE_FW, VP_EMCY_HEARTBEAT, 0x11, VP_FLT_PLANT_HB, 0x01020304u},
        {VP_NODE_FW, VP_EMCY_COMM, 0x10, VP_FLT_E2E_RATE, 12345u},
        {VP_NODE_FW, VP_EMCY_DEVICE, 0x11, VP_FLT_TORQUE_LIMIT, 3u | (123u << 8) | (150u << 20)}};
    for (size_t i = 0; i < sizeof emcy / sizeof emcy[0]; i++) {
        const vp_emcy_t *m = &emcy[i];
        char name[16];
        snprintf(name, sizeof name, "EMCY_%s", node_names[m->node]);
        vp_encode_emcy(m, &f);
        const sig_t s[] = {{"ErrorCode", m->code},
                           {"ErrorRegister", m->reg},
                           {"VpFault", m->vp_fault},
                           {"Info", m->info}};
        emit(name, &f, s, sizeof s / sizeof s[0]);
    }

    const vp_sdo_t sdo[] = {{VP_NODE_PLANT, VP_SDO_CCS_UPLOAD, 0x1017, 0, 0},
                            {VP_NODE_PLANT, VP_SDO_SCS_UPLOAD_4, 0x1017, 0, 100},
                            {VP_NODE_FW, VP_SDO_CCS_DOWNLOAD, 0x2001, 3, 0xDEADBEEFu},
                            {VP_NODE_FW, VP_SDO_ABORT, 0xFFFF, 255, VP_SDO_ABORT_RANGE}};
    for (size_t i = 0; i < sizeof sdo / sizeof sdo[0]; i++) {
        const vp_sdo_t *m = &sdo[i];
        for (int req = 0; req <= 1; req++) {
            char name[24];
            snprintf(name, sizeof name, "SDO_%s_%s", req ? "REQ" : "RSP", node_names[m->node]);
            vp_encode_sdo(m, req != 0, &f);
            const sig_t s[] = {
                {"CS", m->cs}, {"Index", m->index}, {"SubIndex", m->sub}, {"Data", m->data}};
            emit(name, &f, s, sizeof s / sizeof s[0]);
        }
    }

    vp_frame_desc_t set[VP_FRAME_SET_MAX];
    size_t n = vp_frame_set_default(VP_PERIOD_IO_US, set, VP_FRAME_SET_MAX);
    if (n > VP_FRAME_SET_MAX) {
        n = VP_FRAME_SET_MAX;
    }
    printf("{\"set\": [");
    for (size_t i = 0; i < n; i++) {
        printf("%s{\"name\": \"%s\", \"id\": %u, \"dlc\": %u, \"period_us\": %u}", i ? ", " : "",
               set[i].name, (unsigned)set[i].id, (unsigned)set[i].dlc, (unsigned)set[i].period_us);
    }
    printf("]}\n");
}

static int write_log(const char *path)
{
    FILE *fp = fopen(path, "w");
    if (fp == NULL) {
        perror(path);
        return 1;
    }
    vp_can_frame_t fr[13];
    size_t n = 0;
    vp_encode_sync(&(vp_sync_t){3, VP_SYNC_F_ACC}, &fr[n++]);
    vp_encode_acc(&(vp_acc_t){{INT16_MIN, 1000}, 3, 0}, &fr[n++]);
    vp_encode_enc(&(vp_enc_t){{0xFFFFFFu, 0x000102u}, 3, VP_ENC_F_INDEX2, 0}, &fr[n++]);
    vp_encode_torque(&(vp_torque_t){{-250, 250}, 3, VP_TQ_F_EN2 | VP_TQ_F_EN3}, &fr[n++]);
    vp_encode_status(&(vp_status_t){VP_ST_LOCKED, 0, 9000, 6283, 7, VP_STATUS_F_ENABLED}, &fr[n++]);
    vp_encode_hb(&(vp_hb_t){VP_NODE_FW, VP_NMT_OPERATIONAL}, &fr[n++]);
    vp_encode_emcy(&(vp_emcy_t){VP_NODE_PLANT, VP_EMCY_DEVICE, 0x81, VP_FLT_DRIVE_WDG, 42},
                   &fr[n++]);
    vp_encode_sdo(&(vp_sdo_t){VP_NODE_FW, VP_SDO_CCS_UPLOAD, 0x2001, 1, 0}, true, &fr[n++]);
    fr[n++] = (vp_can_frame_t){.id = 0x000, .dlc = 2, .data = {0x01, 0x00}};  /* NMT start all */
    fr[n++] = (vp_can_frame_t){.id = 0x701, .dlc = 0, .flags = VP_CAN_F_RTR}; /* node guarding */
    fr[n++] = (vp_can_frame_t){
        .id = 0x18DAF110u, .dlc = 3, .flags = VP_CAN_F_EXT, .data = {0xAB, 0xCD, 0xEF}};
    fr[n++] = (vp_can_frame_t){.id = 0x701, .dlc = 1, .flags = VP_CAN_F_RTR};
    /* controller error frame: CAN_ERR_BUSERROR class, "bit stuffing error" detail */
    fr[n++] = (vp_can_frame_t){.id = 0x080u, .dlc = 8, .flags = VP_CAN_F_ERR, .data = {0, 0, 0x04}};

    uint64_t t = 1436509052249713ull;
    for (size_t i = 0; i < n; i++) {
        char line[VP_CANLOG_LINE_MAX], data[17];
        const char *iface = (i % 3u == 2u) ? "can1" : "vcan0";
        if (vp_canlog_format(line, sizeof line, t, iface, &fr[i]) < 0) {
            fclose(fp);
            return 1;
        }
        fputs(line, fp);
        hex(&fr[i], data);
        printf("{\"t_us\": %llu, \"iface\": \"%s\", \"id\": %u, \"ext\": %s, \"rtr\": %s, "
               "\"err\": %s, \"dlc\": %u, \"data\": \"%s\"}\n",
               (unsigned long long)t, iface, (unsigned)fr[i].id,
               (fr[i].flags & VP_CAN_F_EXT) ? "true" : "false",
               (fr[i].flags & VP_CAN_F_RTR) ? "true" : "false",
               (fr[i].flags & VP_CAN_F_ERR) ? "true" : "false", (unsigned)fr[i].dlc,
               (fr[i].flags & VP_CAN_F_RTR) ? "" : data);
        t += 1000u + 7u * i; /* irregular: exercises the microsecond field */
    }
    return fclose(fp) == 0 ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc == 2 && strcmp(argv[1], "dbc") == 0) {
        vectors_io();
        vectors_fw_cyclic();
        vectors_sporadic();
        return 0;
    }
    if (argc == 3 && strcmp(argv[1], "log") == 0) {
        return write_log(argv[2]);
    }
    fprintf(stderr, "usage: %s dbc | log FILE\n", argv[0]);
    return 2;
}
