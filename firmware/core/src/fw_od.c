/*
 * Object dictionary and SDO server (firmware/README.md, "Parameter service"): 0x2000 + i are the
 * parameters (fw_params.def, read/write), 0x2100 + i the diagnostics (fw_diag.def, read-only),
 * sub-index 0, expedited transfers, every value a REAL32. A write is validated on a copy of the
 * whole set (range, consistency, loop stability) and only then applied.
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

static float diag(const vp_fw_t *fw, unsigned i)
{
    const vp_rx_stats_t *r = &fw->rx;
    switch (i) {
#define VP_FW_DIAG(sub, name, type, unit, value, help)                                             \
    case (sub):                                                                                    \
        return (value);
#include "fw_diag.def"
#undef VP_FW_DIAG
    default:
        return 0.0f;
    }
}

const char *vp_fw_od_name(uint16_t index)
{
    const vp_fw_pdesc_t *d = vp_fw_pdesc_of(index);
    if (d != NULL) {
        return d->name;
    }
    return is_diag(index) ? diag_names[index - VP_FW_OD_DIAG] : NULL;
}

uint32_t vp_fw_od_read(const vp_fw_t *fw, uint16_t index, uint8_t sub, float *value)
{
    if (sub != 0u) {
        return VP_SDO_ABORT_NO_OBJECT;
    }
    const vp_fw_pdesc_t *d = vp_fw_pdesc_of(index);
    if (d != NULL) {
        *value = vp_fw_pdesc_get(&fw->p, d);
        return 0;
    }
    if (is_diag(index)) {
        *value = diag(fw, (unsigned)(index - VP_FW_OD_DIAG));
        return 0;
    }
    return VP_SDO_ABORT_NO_OBJECT;
}

uint32_t vp_fw_od_write(vp_fw_t *fw, uint16_t index, uint8_t sub, float value)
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
    vp_fw_params_t np = fw->p;
    if (vp_fw_pdesc_set(&np, d, value) != 0 || vp_fw_params_check(&np, NULL) != 0) {
        return VP_SDO_ABORT_RANGE;
    }
    vp_fw_apply_params(fw, &np);
    if (index >= VP_FW_OD_FFM_FIRST && index <= VP_FW_OD_FFM_LAST) {
        vp_fw_shape_model_reset(fw); /* a new compact model (ffm_*) */
    }
    return 0;
}

/* the answer to one request: upload (read), expedited download (write, 4 bytes or size not
 * indicated), a 1..3-byte download (REAL32 objects only: type mismatch), else an abort */
static uint32_t sdo_request(vp_fw_t *fw, const vp_sdo_t *rq, vp_sdo_t *rs)
{
    switch (rq->cs) {
    case VP_SDO_CCS_UPLOAD: {
        float v = 0.0f;
        uint32_t abort = vp_fw_od_read(fw, rq->index, rq->sub, &v);
        rs->cs = VP_SDO_SCS_UPLOAD_4;
        rs->data = vp_f2u(v);
        return abort;
    }
    case VP_SDO_CCS_DOWNLOAD:
    case VP_SDO_CCS_DOWNLOAD_NOSIZE:
        rs->cs = VP_SDO_SCS_DOWNLOAD_OK;
        return vp_fw_od_write(fw, rq->index, rq->sub, vp_u2f(rq->data));
    case VP_SDO_CCS_DOWNLOAD_1:
    case VP_SDO_CCS_DOWNLOAD_2:
    case VP_SDO_CCS_DOWNLOAD_3:
        return vp_fw_od_name(rq->index) == NULL ? VP_SDO_ABORT_NO_OBJECT : VP_SDO_ABORT_TYPE;
    default:
        return VP_SDO_ABORT_CS;
    }
}

void vp_fw_sdo_serve(vp_fw_t *fw, const vp_sdo_t *rq, vp_fw_txq_t *q)
{
    vp_sdo_t rs = {VP_NODE_FW, 0u, rq->index, rq->sub, 0u};
    fw->sdo_requests++;
    uint32_t abort = sdo_request(fw, rq, &rs);
    if (abort != 0u) {
        rs.cs = VP_SDO_ABORT;
        rs.data = abort;
    }
    vp_can_frame_t f;
    vp_encode_sdo(&rs, false, &f);
    vp_fw_tx_push(fw, q, &f);
}
