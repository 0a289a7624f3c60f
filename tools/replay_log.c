/* vp-replay's engine, see replay_log.h */
#define _GNU_SOURCE
#include "replay_log.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

static bool sent_by_fw(const vp_can_frame_t *f)
{
    return !(f->flags & (VP_CAN_F_EXT | VP_CAN_F_ERR)) && vp_id_sender(f->id) == VP_NODE_FW;
}

static bool same(const vp_can_frame_t *a, const vp_can_frame_t *b)
{
    return a->id == b->id && a->flags == b->flags && a->dlc == b->dlc &&
           memcmp(a->data, b->data, a->dlc) == 0;
}

static bool ignored(const replay_opts_t *o, const vp_can_frame_t *f)
{
    for (size_t i = 0; i < o->nignore; i++) {
        if (!(f->flags & VP_CAN_F_EXT) && f->id == o->ignore[i]) {
            return true;
        }
    }
    return false;
}

/* the replayed answers waiting to be matched with the recorded ones */
typedef struct {
    vp_can_frame_t f[REPLAY_PEND_MAX];
    size_t head, n;
} pending_t;

/* the replayed controller's answers: written to the -o log and queued for comparison (a full
 * queue is counted, which makes the replay "different") */
static void queue_replayed(pending_t *pq, replay_stats_t *st, const replay_opts_t *o,
                           const vp_can_frame_t *tx, size_t n, uint64_t t_us)
{
    for (size_t k = 0; k < n; k++) {
        if (ignored(o, &tx[k])) {
            continue;
        }
        st->replayed++;
        if (o->out) {
            hal_canlog_write(o->out, t_us, &tx[k]);
        }
        if (pq->n == REPLAY_PEND_MAX) {
            st->overflow++;
            continue;
        }
        pq->f[(pq->head + pq->n) % REPLAY_PEND_MAX] = tx[k];
        pq->n++;
    }
}

/* a TORQUE answer of the controller, sealed for its boot and the plant's epoch (or plainly) */
static vp_rc_t decode_torque(const vp_fw_t *fw, const vp_can_frame_t *f, vp_torque_t *t)
{
    return fw->legacy ? vp_decode_torque(f, t)
                      : vp_decode_torque_fv(f, fw->fv.token, fw->plant_token, t);
}

static void note_diff(const vp_fw_t *fw, replay_stats_t *st, const vp_can_frame_t *rec,
                      const vp_can_frame_t *rep, uint64_t t_us)
{
    if (st->first_diff_line == 0) {
        st->first_diff_line = st->lines;
        vp_canlog_format(st->first_rec, sizeof st->first_rec, t_us, "rec", rec);
        if (rep) {
            vp_canlog_format(st->first_rep, sizeof st->first_rep, t_us, "rep", rep);
        } else {
            snprintf(st->first_rep, sizeof st->first_rep, "(nothing)\n");
        }
    }
    vp_torque_t a, b;
    if (rep && rec->id == VP_ID_TORQUE && rep->id == VP_ID_TORQUE &&
        decode_torque(fw, rec, &a) == VP_OK && decode_torque(fw, rep, &b) == VP_OK) {
        st->torque_diff++;
        for (int i = 0; i < 2; i++) {
            double d = fabs((double)(a.cnm[i] - b.cnm[i])) * 0.01;
            if (d > st->torque_max_diff) {
                st->torque_max_diff = d;
            }
        }
    }
}

/* a frame of the recorded controller: compared with the replayed one it answers */
static void recorded_frame(fwhost_t *h, pending_t *pq, replay_stats_t *st, const replay_opts_t *o,
                           const vp_can_frame_t *f, uint64_t t_us)
{
    st->recorded++;
    if (pq->n == 0) {
        /* the recorded controller stepped without a frame to step on: a tick whose ENC never
         * came (closed by its timeout) or bus silence (an idle step; vp-fw stamps its log with
         * its tick clock, so the gap is in the stamps) */
        vp_can_frame_t tx[FWHOST_TX_MAX];
        size_t n = 0;
        if (h->tick_open) {
            n = fwhost_close_tick(h, tx, FWHOST_TX_MAX);
        } else if (h->seen_sync && t_us > h->now_us) {
            n = fwhost_on_idle(h, t_us - h->now_us, tx, FWHOST_TX_MAX);
        }
        queue_replayed(pq, st, o, tx, n, t_us);
    }
    if (pq->n == 0) {
        note_diff(&h->fw, st, f, NULL, t_us);
        return;
    }
    const vp_can_frame_t *r = &pq->f[pq->head];
    if (same(f, r)) {
        st->matched++;
    } else {
        note_diff(&h->fw, st, f, r, t_us);
    }
    pq->head = (pq->head + 1u) % REPLAY_PEND_MAX;
    pq->n--;
}

int replay_run(FILE *in, const char *name, fwhost_t *h, const replay_opts_t *o, replay_stats_t *st,
               char *err, size_t errlen)
{
    static pending_t pq;
    memset(&pq, 0, sizeof pq);
    memset(st, 0, sizeof *st);
    char *line = NULL, ifc[32], quoted[96];
    size_t cap = 0;
    ssize_t got;
    int rc = 0;
    while (rc == 0 && (got = getline(&line, &cap, in)) >= 0) {
        st->lines++;
        const size_t len = (size_t)got;
        if (len > REPLAY_LINE_MAX) {
            snprintf(err, errlen, "%s:%" PRIu64 ": line too long (%zu bytes, at most %d)", name,
                     st->lines, len, REPLAY_LINE_MAX);
            rc = -1;
            break;
        }
        if (memchr(line, '\0', len) != NULL) {
            vp_canlog_quote(quoted, sizeof quoted, line, len);
            snprintf(err, errlen, "%s:%" PRIu64 ": NUL byte in a text line: %s", name, st->lines,
                     quoted);
            rc = -1;
            break;
        }
        if (line[0] == '\n' || line[0] == '#') {
            continue;
        }
        uint64_t t_us;
        vp_can_frame_t f;
        if (vp_canlog_parse(line, &t_us, ifc, sizeof ifc, &f) != 0) {
            vp_canlog_quote(quoted, sizeof quoted, line, len);
            snprintf(err, errlen, "%s:%" PRIu64 ": not a candump -l line: %s", name, st->lines,
                     quoted);
            rc = -1;
            break;
        }
        if (ignored(o, &f)) {
            continue;
        }
        if (sent_by_fw(&f)) {
            recorded_frame(h, &pq, st, o, &f, t_us);
            continue;
        }
        st->fed++;
        if (o->out) {
            hal_canlog_write(o->out, t_us, &f);
        }
        vp_can_frame_t tx[FWHOST_TX_MAX];
        size_t n = fwhost_on_frame(h, &f, tx, FWHOST_TX_MAX);
        queue_replayed(&pq, st, o, tx, n, t_us);
    }
    free(line);
    if (rc == 0 && ferror(in)) {
        snprintf(err, errlen, "%s: read error: %s", name, strerror(errno));
        rc = -1;
    }
    return rc;
}

int replay_find_token(FILE *in, uint32_t *token)
{
    char *line = NULL, ifc[32];
    size_t cap = 0;
    int rc = -1;
    while (rc != 0 && getline(&line, &cap, in) >= 0) {
        uint64_t t;
        vp_can_frame_t f;
        vp_fresh_t m;
        if (vp_canlog_parse(line, &t, ifc, sizeof ifc, &f) == 0 &&
            vp_decode_fresh(&f, &m) == VP_OK && m.node == VP_NODE_FW) {
            *token = m.token;
            rc = 0;
        }
    }
    free(line);
    clearerr(in);
    if (fseek(in, 0, SEEK_SET) != 0) {
        return -2;
    }
    return rc;
}

bool replay_identical(const replay_stats_t *st)
{
    return st->recorded > 0 && st->matched == st->recorded && st->replayed == st->recorded &&
           st->overflow == 0;
}
