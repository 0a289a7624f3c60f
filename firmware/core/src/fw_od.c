/*
 * Object dictionary and SDO server (firmware/README.md, "Parameter service"): 0x2000 + i are the
 * parameters (fw_params.def, read/write), 0x2100 + i the diagnostics (fw_diag.def, read-only),
 * sub-index 0, expedited transfers, every value in its own type (UNSIGNED32 and INTEGER32 as
 * integers, exact; REAL32). A write is validated on a copy of the whole set (range,
 * consistency, loop stability) and only then applied.
 */
#include "fw_int.h"

#include <stddef.h>

/* sub-index = position in the table (checked like the parameters') */
enum {
#define VP_FW_DIAG(sub, name, type, unit, value, help) VP_FW_DPOS_##sub,
#include "fw_diag.def"
#undef VP_FW_DIAG
    VP_FW_N_DIAGS
};
#define VP_FW_DIAG(sub, name, type, unit, value, help)                                             \
    _Static_assert(VP_FW_DPOS_##sub == (sub), "fw_diag.def: " #name " out of order");
#include "fw_diag.def"
#undef VP_FW_DIAG
const uint16_t vp_fw_n_diags = VP_FW_N_DIAGS;

static const char *const diag_names[] = {
#define VP_FW_DIAG(sub, name, type, unit, value, help) #name,
#include "fw_diag.def"
#undef VP_FW_DIAG
};

static bool is_diag(uint16_t index)
{
    return index >= VP_FW_OD_DIAG && index < VP_FW_OD_DIAG + VP_FW_N_DIAGS;
}

/* a diagnostic's value as its SDO data: an integer for U32, the IEEE bits for R32 */
#define DIAG_RAW_U32(v) ((uint32_t)(v))
#define DIAG_RAW_R32(v) vp_f2u((float)(v))
static uint32_t diag_raw(const vp_fw_t *fw, unsigned i)
{
    const vp_rx_stats_t *r = &fw->rx;
    switch (i) {
#define VP_FW_DIAG(sub, name, type, unit, value, help)                                             \
    case (sub):                                                                                    \
        return DIAG_RAW_##type(value);
#include "fw_diag.def"
#undef VP_FW_DIAG
    default:
        return 0u;
    }
}

static bool diag_is_u32(unsigned i)
{
    static const bool u32[] = {
#define VP_FW_DIAG(sub, name, type, unit, value, help) [sub] = DIAG_IS_##type,
#define DIAG_IS_U32 true
#define DIAG_IS_R32 false
#include "fw_diag.def"
#undef VP_FW_DIAG
    };
    return i < sizeof u32 / sizeof u32[0] && u32[i];
}

static float diag(const vp_fw_t *fw, unsigned i)
{
    const uint32_t raw = diag_raw(fw, i);
    return diag_is_u32(i) ? (float)raw : vp_u2f(raw);
}

const char *vp_fw_od_name(uint16_t index)
{
    const vp_fw_pdesc_t *d = vp_fw_pdesc_of(index);
    if (d != NULL) {
        return d->name;
    }
    return is_diag(index) ? diag_names[index - VP_FW_OD_DIAG] : NULL;
}

/* what index/sub name: a parameter (*d), or a diagnostic (*d NULL, *k its number); 0 or the
 * abort code */
static uint32_t find(uint16_t index, uint8_t sub, const vp_fw_pdesc_t **d, unsigned *k)
{
    *d = sub == 0u ? vp_fw_pdesc_of(index) : NULL;
    *k = 0u;
    if (sub != 0u || (*d == NULL && !is_diag(index))) {
        return VP_SDO_ABORT_NO_OBJECT;
    }
    if (*d == NULL) {
        *k = (unsigned)(index - VP_FW_OD_DIAG);
    }
    return 0;
}

/* an object's value as a float (value) or as its SDO data (raw), whichever is not NULL */
static uint32_t read_obj(const vp_fw_t *fw, uint16_t index, uint8_t sub, float *value,
                         uint32_t *raw)
{
    const vp_fw_pdesc_t *d;
    unsigned k;
    const uint32_t rc = find(index, sub, &d, &k);
    if (rc == 0u && value != NULL) {
        *value = d != NULL ? vp_fw_pdesc_get(&fw->p, d) : diag(fw, k);
    }
    if (rc == 0u && raw != NULL) {
        *raw = d != NULL ? vp_fw_pdesc_raw(&fw->p, d) : diag_raw(fw, k);
    }
    return rc;
}

uint32_t vp_fw_od_read(const vp_fw_t *fw, uint16_t index, uint8_t sub, float *value)
{
    return read_obj(fw, index, sub, value, NULL);
}

uint32_t vp_fw_od_read_raw(const vp_fw_t *fw, uint16_t index, uint8_t sub, uint32_t *raw)
{
    return read_obj(fw, index, sub, NULL, raw);
}

/* the object writable now? 0, or the abort code; *out the parameter */
static uint32_t writable(const vp_fw_t *fw, uint16_t index, uint8_t sub, const vp_fw_pdesc_t **out)
{
    if (sub != 0u) {
        return VP_SDO_ABORT_NO_OBJECT;
    }
    const vp_fw_pdesc_t *d = vp_fw_pdesc_of(index);
    if (d == NULL) {
        return is_diag(index) ? VP_SDO_ABORT_READONLY : VP_SDO_ABORT_NO_OBJECT;
    }
    if ((d->flags & VP_FW_OBJ_RUNLOCK) && vp_fw_running(fw)) {
        return VP_SDO_ABORT_STATE;
    }
    if ((d->flags & VP_FW_OBJ_ORBITLOCK) && fw->mode != VP_MODE_PHASE) {
        return VP_SDO_ABORT_STATE; /* in the orbit and shape modes gamma belongs to the loop */
    }
    *out = d;
    return 0;
}

/* the new set checked whole (range, consistency, stability), then applied */
static uint32_t apply(vp_fw_t *fw, uint16_t index, const vp_fw_params_t *np)
{
    if (vp_fw_params_check(np, NULL) != 0) {
        return VP_SDO_ABORT_RANGE;
    }
    vp_fw_apply_params(fw, np);
    if (index >= VP_FW_OD_FFM_FIRST && index <= VP_FW_OD_FFM_LAST) {
        vp_fw_shape_model_reset(fw); /* a new compact model (ffm_*) */
    }
    return 0;
}

uint32_t vp_fw_od_write(vp_fw_t *fw, uint16_t index, uint8_t sub, float value)
{
    const vp_fw_pdesc_t *d = NULL;
    uint32_t ab = writable(fw, index, sub, &d);
    if (ab != 0u) {
        return ab;
    }
    vp_fw_params_t np = fw->p;
    return vp_fw_pdesc_set(&np, d, value) != 0 ? VP_SDO_ABORT_RANGE : apply(fw, index, &np);
}

uint32_t vp_fw_od_write_raw(vp_fw_t *fw, uint16_t index, uint8_t sub, uint32_t raw)
{
    const vp_fw_pdesc_t *d = NULL;
    uint32_t ab = writable(fw, index, sub, &d);
    if (ab != 0u) {
        return ab;
    }
    vp_fw_params_t np = fw->p;
    return vp_fw_pdesc_set_raw(&np, d, raw) != 0 ? VP_SDO_ABORT_RANGE : apply(fw, index, &np);
}

/* the CiA 301 objects: 0 and the value (*one_byte for UNSIGNED8), or an abort code */
static uint32_t comm_object(const vp_fw_t *fw, uint16_t index, uint8_t sub, uint32_t *v,
                            bool *one_byte)
{
    *one_byte = false;
    if (index == 0x1000u && sub == 0u) {
        *v = 0u;
        return 0;
    }
    if (index == 0x1001u && sub == 0u) {
        *v = fw->state == VP_ST_FAULT ? (uint32_t)(VP_EMCY_REG_GENERIC | VP_EMCY_REG_COMM) : 0u;
        *one_byte = true;
        return 0;
    }
    if (index == 0x1018u && sub <= 4u) {
        static const uint32_t id[5] = {4u, 0u, VP_FW_PRODUCT_CODE, VP_FW_REVISION, 0u};
        *v = id[sub];
        *one_byte = sub == 0u;
        return 0;
    }
    return VP_SDO_ABORT_NO_OBJECT;
}

/* an upload: the CiA 301 objects, then the dictionary */
static uint32_t upload(const vp_fw_t *fw, const vp_sdo_t *rq, vp_sdo_t *rs)
{
    uint32_t raw = 0u;
    bool one = false;
    uint32_t abort = rq->index < VP_FW_OD_PARAM ? comm_object(fw, rq->index, rq->sub, &raw, &one)
                                                : vp_fw_od_read_raw(fw, rq->index, rq->sub, &raw);
    rs->cs = one ? VP_SDO_SCS_UPLOAD_1 : VP_SDO_SCS_UPLOAD_4;
    rs->data = raw;
    return abort;
}

/* the answer to one request: upload (read), expedited download (write, 4 bytes or size not
 * indicated), a 1..3-byte download (REAL32 objects only: type mismatch), else an abort */
static uint32_t sdo_request(vp_fw_t *fw, const vp_sdo_t *rq, vp_sdo_t *rs)
{
    switch (rq->cs) {
    case VP_SDO_CCS_UPLOAD:
        return upload(fw, rq, rs);
    case VP_SDO_CCS_DOWNLOAD:
    case VP_SDO_CCS_DOWNLOAD_NOSIZE:
        if (rq->index < VP_FW_OD_PARAM) {
            bool one;
            uint32_t v;
            return comm_object(fw, rq->index, rq->sub, &v, &one) == 0u ? VP_SDO_ABORT_READONLY
                                                                       : VP_SDO_ABORT_NO_OBJECT;
        }
        rs->cs = VP_SDO_SCS_DOWNLOAD_OK;
        return vp_fw_od_write_raw(fw, rq->index, rq->sub, rq->data);
    case VP_SDO_CCS_DOWNLOAD_1:
    case VP_SDO_CCS_DOWNLOAD_2:
    case VP_SDO_CCS_DOWNLOAD_3:
        return vp_fw_od_name(rq->index) == NULL ? VP_SDO_ABORT_NO_OBJECT : VP_SDO_ABORT_TYPE;
    default:
        return VP_SDO_ABORT_CS;
    }
}

static void sdo_answer(vp_fw_t *fw, const vp_sdo_t *rs, vp_fw_txq_t *q)
{
    vp_can_frame_t f;
    vp_encode_sdo(rs, false, &f);
    vp_fw_tx_push(fw, q, &f);
}

void vp_fw_sdo_serve(vp_fw_t *fw, const vp_sdo_t *rq, uint8_t echo_sub, vp_fw_txq_t *q)
{
    vp_sdo_t rs = {VP_NODE_FW, 0u, rq->index, echo_sub, 0u};
    fw->sdo_requests++;
    uint32_t abort = sdo_request(fw, rq, &rs);
    if (abort != 0u) {
        rs.cs = VP_SDO_ABORT;
        rs.data = abort;
    }
    sdo_answer(fw, &rs, q);
}

void vp_fw_sdo_refuse(vp_fw_t *fw, const vp_sdo_t *rq, uint32_t abort, vp_fw_txq_t *q)
{
    vp_sdo_t rs = {VP_NODE_FW, VP_SDO_ABORT, rq->index, rq->sub, abort};
    fw->sdo_requests++;
    sdo_answer(fw, &rs, q);
}
