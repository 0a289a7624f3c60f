/* hal/log.h: candump-format bus recorder writing vp_canlog_format lines to a FILE. */
#define _POSIX_C_SOURCE 200809L

#include "hal/log.h"

#include "vp/canlog.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#define CANLOG_BUFSZ ((size_t)256 * 1024)

int hal_canlog_open(hal_canlog_t *lg, const char *path, const char *iface, char *err, size_t errlen)
{
    memset(lg, 0, sizeof *lg);
    if (!path || !iface || !*iface) {
        snprintf(err, errlen, "canlog: no path or interface name");
        return -EINVAL;
    }
    size_t n = strlen(iface);
    if (n >= sizeof lg->iface) {
        snprintf(err, errlen, "canlog: interface name '%s' too long (max %zu)", iface,
                 sizeof lg->iface - 1);
        return -EINVAL;
    }
    memcpy(lg->iface, iface, n + 1);
    if (strcmp(path, "-") == 0) {
        /* stdout keeps its own buffering: setvbuf is only allowed before any other
         * operation on the stream, which we cannot know for stdout */
        lg->fp = stdout;
        return 0;
    }
    FILE *fp = fopen(path, "w");
    if (!fp) {
        int e = errno;
        snprintf(err, errlen, "canlog: %s: %s", path, strerror(e));
        return -e;
    }
    lg->vbuf = malloc(CANLOG_BUFSZ);
    if (lg->vbuf) {
        setvbuf(fp, lg->vbuf, _IOFBF, CANLOG_BUFSZ);
    }
    lg->fp = fp;
    return 0;
}

void hal_canlog_write(hal_canlog_t *lg, uint64_t t_us, const vp_can_frame_t *f)
{
    if (!lg->fp) {
        if (!lg->error) {
            lg->error = EBADF;
        }
        return;
    }
    if (lg->error) {
        return; /* the log is already incomplete; the first error is what counts */
    }
    char line[VP_CANLOG_LINE_MAX];
    int n = vp_canlog_format(line, sizeof line, t_us, lg->iface, f);
    if (n < 0) {
        lg->error = EINVAL;
        return;
    }
    errno = 0;
    if (fwrite(line, 1, (size_t)n, lg->fp) != (size_t)n) {
        lg->error = errno ? errno : EIO;
        return;
    }
    lg->lines++;
}

int hal_canlog_close(hal_canlog_t *lg)
{
    if (!lg->fp) {
        return lg->error ? -lg->error : 0;
    }
    errno = 0;
    if (fflush(lg->fp) != 0 && !lg->error) {
        lg->error = errno ? errno : EIO;
    }
    if (ferror(lg->fp) && !lg->error) {
        lg->error = EIO;
    }
    if (lg->fp != stdout) {
        errno = 0;
        if (fclose(lg->fp) != 0 && !lg->error) {
            lg->error = errno ? errno : EIO;
        }
    }
    lg->fp = NULL;
    free(lg->vbuf);
    lg->vbuf = NULL;
    return lg->error ? -lg->error : 0;
}

void hal_canlog_write_ring(hal_canlog_t *lg, const hal_canring_t *r)
{
    for (size_t i = 0; i < hal_canring_count(r); i++) {
        const hal_canring_rec_t *x = hal_canring_at(r, i);
        hal_canlog_write(lg, x->t_us, &x->f);
    }
}

int hal_blackbox_open(hal_blackbox_t *b, const char *path, const char *iface, size_t cap, char *err,
                      size_t errlen)
{
    memset(b, 0, sizeof *b);
    if (path == NULL) {
        return 0;
    }
    b->buf = cap ? malloc(sizeof *b->buf * cap) : NULL;
    if (b->buf == NULL || hal_canring_init(&b->ring, b->buf, cap) != 0) {
        free(b->buf);
        b->buf = NULL;
        snprintf(err, errlen, "blackbox: no memory for %zu frames", cap);
        return -1;
    }
    if (hal_canlog_open(&b->log, path, iface, err, errlen) != 0) {
        free(b->buf);
        b->buf = NULL;
        return -1;
    }
    b->on = 1;
    return 0;
}

void hal_blackbox_push(hal_blackbox_t *b, uint64_t t_us, const vp_can_frame_t *f)
{
    if (b->on) {
        hal_canring_push(&b->ring, t_us, f);
    }
}

int hal_blackbox_close(hal_blackbox_t *b)
{
    if (!b->on) {
        return 0;
    }
    hal_canlog_write_ring(&b->log, &b->ring);
    int rc = hal_canlog_close(&b->log);
    free(b->buf);
    b->buf = NULL;
    b->on = 0;
    return rc;
}

int hal_canrec_open(hal_canrec_t *r, const char *log_path, const char *bb_path, const char *iface,
                    size_t bb_cap, char *err, size_t errlen)
{
    char e[160];
    memset(r, 0, sizeof *r);
    if (hal_blackbox_open(&r->bb, bb_path, iface, bb_cap, e, sizeof e) != 0) {
        snprintf(err, errlen, "--blackbox: %s", e);
        return -1;
    }
    if (log_path) {
        if (hal_canlog_open(&r->log, log_path, iface, e, sizeof e) != 0) {
            snprintf(err, errlen, "--log: %s", e);
            hal_blackbox_close(&r->bb);
            return -1;
        }
        r->have_log = 1;
    }
    return 0;
}

int hal_canrec_on(const hal_canrec_t *r)
{
    return r->have_log || r->bb.on;
}

void hal_canrec_push(hal_canrec_t *r, uint64_t t_us, const vp_can_frame_t *f)
{
    if (r->have_log) {
        hal_canlog_write(&r->log, t_us, f);
    }
    hal_blackbox_push(&r->bb, t_us, f);
}

int hal_canrec_close(hal_canrec_t *r, char *err, size_t errlen)
{
    int rc = 0;
    if (r->have_log && hal_canlog_close(&r->log) != 0) {
        snprintf(err, errlen, "--log: write failed");
        rc = -1;
    }
    r->have_log = 0;
    if (hal_blackbox_close(&r->bb) != 0) {
        snprintf(err, errlen, "--blackbox: write failed");
        rc = -1;
    }
    return rc;
}
