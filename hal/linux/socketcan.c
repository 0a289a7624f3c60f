/*
 * hal/socketcan.h: Linux SocketCAN raw sockets, link control through
 * libsocketcan. The socket is non-blocking; recv timeouts use ppoll.
 */
#define _GNU_SOURCE

#include "hal/socketcan.h"

#include "hal_frame.h"
#include "socketcan_link.h"

#include <errno.h>
#include <libsocketcan.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#ifndef ARPHRD_CAN
#define ARPHRD_CAN 280
#endif
#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

#define SC_SEND_RETRY_NS (UINT64_C(10) * 1000 * 1000) /* ENOBUFS: retry for up to 10 ms */

#define SC_RXB 32 /* frames read per recvmmsg: a tick's burst costs one syscall */

typedef struct {
    uint32_t ovfl_last; /* last cumulative kernel drop count seen (SO_RXQ_OVFL) */
    struct can_frame rb[SC_RXB];
    unsigned rhead, rcount; /* frames read from the kernel, not yet handed out */
} sc_ctx_t;

static uint64_t sc_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/* waits for `events` on fd up to timeout_ns (< 0: forever); poll()'s return value */
static int sc_wait(int fd, short events, int64_t timeout_ns)
{
    struct pollfd pfd = {.fd = fd, .events = events};
    struct timespec ts, *tp = NULL;
    if (timeout_ns >= 0) {
        ts.tv_sec = (time_t)(timeout_ns / 1000000000);
        ts.tv_nsec = (long)(timeout_ns % 1000000000);
        tp = &ts;
    }
    return ppoll(&pfd, 1, tp, NULL);
}

/* ---- raw socket ------------------------------------------------------------ */

/* a checked frame in the kernel's layout (the single and the batched send share it) */
static void sc_to_kernel(const vp_can_frame_t *f, struct can_frame *cf)
{
    vp_can_frame_t nf;
    hal_frame_normalize(&nf, f);
    memset(cf, 0, sizeof *cf);
    cf->can_id = (nf.flags & VP_CAN_F_EXT) ? ((nf.id & CAN_EFF_MASK) | CAN_EFF_FLAG)
                                           : (nf.id & CAN_SFF_MASK);
    if (nf.flags & VP_CAN_F_RTR) {
        cf->can_id |= CAN_RTR_FLAG;
    }
    cf->len = nf.dlc;
    memcpy(cf->data, nf.data, sizeof cf->data);
}

static int sc_send(hal_can_t *c, const vp_can_frame_t *f)
{
    if (c->fd < 0) {
        snprintf(c->err, sizeof c->err, "%s: send on a closed socket", c->name);
        return -EBADF;
    }
    int rc = hal_frame_check(f, c->err, sizeof c->err);
    if (rc < 0) {
        c->cnt.tx_errors++;
        return rc;
    }
    struct can_frame cf;
    sc_to_kernel(f, &cf);

    uint64_t deadline = 0;
    for (;;) {
        ssize_t n = write(c->fd, &cf, sizeof cf);
        if (n == (ssize_t)sizeof cf) {
            c->cnt.tx_frames++;
            return 0;
        }
        int e = n < 0 ? errno : EIO;
        if (e == EINTR) {
            continue;
        }
        if (e != ENOBUFS && e != EAGAIN && e != EWOULDBLOCK) {
            c->cnt.tx_errors++;
            snprintf(c->err, sizeof c->err, "%s: write: %s", c->name, strerror(e));
            return -e;
        }
        /* transmit queue full: wait for room, bounded, then report */
        uint64_t now = sc_now_ns();
        if (!deadline) {
            deadline = now + SC_SEND_RETRY_NS;
        }
        if (now >= deadline) {
            break;
        }
        int pr = sc_wait(c->fd, POLLOUT, (int64_t)(deadline - now));
        if (pr > 0) {
            /* a raw CAN socket reports POLLOUT while its own buffer has room even if
             * the device queue is full: back off briefly instead of spinning */
            struct timespec ts = {.tv_nsec = 50000};
            nanosleep(&ts, NULL);
        } else if (pr < 0 && errno != EINTR) {
            e = errno;
            c->cnt.tx_errors++;
            snprintf(c->err, sizeof c->err, "%s: poll: %s", c->name, strerror(e));
            return -e;
        }
    }
    c->cnt.tx_errors++;
    snprintf(c->err, sizeof c->err,
             "%s: transmit queue full for %u ms (ENOBUFS), frame 0x%03X not sent", c->name,
             (unsigned)(SC_SEND_RETRY_NS / 1000000u), (unsigned)f->id);
    return -ENOBUFS;
}

static void sc_account_drops(hal_can_t *c, struct msghdr *m)
{
    sc_ctx_t *x = c->ctx;
    for (struct cmsghdr *cm = CMSG_FIRSTHDR(m); cm; cm = CMSG_NXTHDR(m, cm)) {
        if (cm->cmsg_level == SOL_SOCKET && cm->cmsg_type == SO_RXQ_OVFL &&
            cm->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
            uint32_t drops;
            memcpy(&drops, CMSG_DATA(cm), sizeof drops);
            /* cumulative per socket; unsigned difference survives wrap-around */
            c->cnt.rx_dropped += (uint32_t)(drops - x->ovfl_last);
            x->ovfl_last = drops;
        }
    }
}

static void sc_from_kernel(hal_can_t *c, const struct can_frame *cf, vp_can_frame_t *f)
{
    vp_can_frame_t in;
    memset(&in, 0, sizeof in);
    in.dlc = cf->len > 8 ? 8 : cf->len;
    memcpy(in.data, cf->data, sizeof in.data);
    if (cf->can_id & CAN_ERR_FLAG) {
        in.id = cf->can_id & CAN_ERR_MASK;
        in.flags = VP_CAN_F_ERR;
        c->cnt.error_frames++;
    } else if (cf->can_id & CAN_EFF_FLAG) {
        in.id = cf->can_id & CAN_EFF_MASK;
        in.flags = VP_CAN_F_EXT;
        c->cnt.rx_frames++;
    } else {
        in.id = cf->can_id & CAN_SFF_MASK;
        c->cnt.rx_frames++;
    }
    if (cf->can_id & CAN_RTR_FLAG) {
        in.flags |= VP_CAN_F_RTR;
    }
    hal_frame_normalize(f, &in);
}

/* reads whatever is queued, without blocking, into the context's buffer;
 * 0 (possibly nothing read) or -errno */
static int sc_fill(hal_can_t *c)
{
    sc_ctx_t *x = c->ctx;
    struct mmsghdr mm[SC_RXB];
    struct iovec iov[SC_RXB];
    union {
        char b[CMSG_SPACE(sizeof(uint32_t)) + CMSG_SPACE(sizeof(struct timeval))];
        struct cmsghdr align;
    } cbuf[SC_RXB];
    memset(mm, 0, sizeof mm);
    for (unsigned i = 0; i < SC_RXB; i++) {
        iov[i].iov_base = &x->rb[i];
        iov[i].iov_len = sizeof x->rb[i];
        mm[i].msg_hdr.msg_iov = &iov[i];
        mm[i].msg_hdr.msg_iovlen = 1;
        /* cppcheck-suppress legacyUninitvar ; FP: cbuf[i].b only decays to a pointer here */
        mm[i].msg_hdr.msg_control = cbuf[i].b;
        mm[i].msg_hdr.msg_controllen = sizeof cbuf[i].b;
    }
    x->rhead = 0;
    x->rcount = 0;
    int n = recvmmsg(c->fd, mm, SC_RXB, MSG_DONTWAIT, NULL);
    if (n < 0) {
        int e = errno;
        if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR) {
            return 0;
        }
        snprintf(c->err, sizeof c->err, "%s: recvmmsg: %s", c->name, strerror(e));
        return -e;
    }
    unsigned k = 0;
    for (int i = 0; i < n; i++) {
        sc_account_drops(c, &mm[i].msg_hdr);
        /* anything but a classic frame (CAN FD is not enabled) is ignored */
        if (mm[i].msg_len == sizeof(struct can_frame)) {
            if (k != (unsigned)i) {
                x->rb[k] = x->rb[i];
            }
            k++;
        }
    }
    x->rcount = k;
    return 0;
}

static int sc_pop(hal_can_t *c, vp_can_frame_t *f)
{
    sc_ctx_t *x = c->ctx;
    sc_from_kernel(c, &x->rb[x->rhead], f);
    x->rhead++;
    x->rcount--;
    return HAL_RECV_FRAME;
}

static int sc_recv(hal_can_t *c, vp_can_frame_t *f, int64_t timeout_us)
{
    if (c->fd < 0) {
        snprintf(c->err, sizeof c->err, "%s: recv on a closed socket", c->name);
        return -EBADF;
    }
    sc_ctx_t *x = c->ctx;
    if (x->rcount) {
        return sc_pop(c, f);
    }
    /* empty: with a timeout wait first, then read the whole burst in one call
     * (syscalls are what costs most under User-Mode Linux) */
    uint64_t deadline = 0;
    int64_t left = timeout_us > 0 ? timeout_us * 1000 : -1;
    for (;;) {
        if (timeout_us != 0) {
            int pr = sc_wait(c->fd, POLLIN, left);
            if (pr == 0) {
                return HAL_RECV_NONE;
            }
            if (pr < 0) {
                /* a signal: hand it to the caller (its stop flag), do not sit out the timeout */
                int e = errno;
                snprintf(c->err, sizeof c->err, "%s: poll: %s", c->name, strerror(e));
                return -e;
            }
        }
        int r = sc_fill(c);
        if (r < 0) {
            return r;
        }
        if (x->rcount) {
            return sc_pop(c, f);
        }
        if (timeout_us == 0) {
            return HAL_RECV_NONE;
        }
        /* interrupted, or woken without a frame: wait for the rest of the timeout */
        if (timeout_us > 0) {
            uint64_t now = sc_now_ns();
            if (!deadline) {
                deadline = now + (uint64_t)left; /* approximate: first wake-up time */
            }
            if (now >= deadline) {
                return HAL_RECV_NONE;
            }
            left = (int64_t)(deadline - now);
        }
    }
}

/* several frames in one sendmmsg; falls back to sc_send frame by frame for
 * the ones the kernel did not take (full queue handling, error reporting) */
static int sc_send_batch(hal_can_t *c, const vp_can_frame_t *f, size_t n)
{
    if (c->fd < 0) {
        snprintf(c->err, sizeof c->err, "%s: send on a closed socket", c->name);
        return -EBADF;
    }
    struct can_frame cf[SC_RXB];
    struct mmsghdr mm[SC_RXB];
    struct iovec iov[SC_RXB];
    size_t done = 0;
    while (done < n) {
        size_t k = 0;
        bool bad = false;
        for (; k < SC_RXB && done + k < n; k++) {
            const vp_can_frame_t *in = &f[done + k];
            if (hal_frame_check(in, c->err, sizeof c->err) < 0) {
                bad = true;
                break;
            }
            sc_to_kernel(in, &cf[k]);
            iov[k].iov_base = &cf[k];
            iov[k].iov_len = sizeof cf[k];
            memset(&mm[k], 0, sizeof mm[k]);
            mm[k].msg_hdr.msg_iov = &iov[k];
            mm[k].msg_hdr.msg_iovlen = 1;
        }
        int sent = 0;
        if (k > 0) {
            sent = sendmmsg(c->fd, mm, (unsigned)k, MSG_DONTWAIT);
            if (sent < 0) {
                sent = 0;
            }
            c->cnt.tx_frames += (uint64_t)sent;
            done += (size_t)sent;
        }
        if (done < n && (bad || (size_t)sent < k)) {
            /* the next frame failed (check, queue full, error): the single-frame
             * path retries, counts and reports it */
            int r = sc_send(c, &f[done]);
            if (r < 0) {
                return r;
            }
            done++;
        }
    }
    return 0;
}

static int sc_set_filters(hal_can_t *c, const hal_can_filter_t *flt, size_t n)
{
    if (c->fd < 0) {
        snprintf(c->err, sizeof c->err, "%s: set_filters on a closed socket", c->name);
        return -EBADF;
    }
    if (n > CAN_RAW_FILTER_MAX || (n > 0 && !flt)) {
        snprintf(c->err, sizeof c->err, "%s: %zu filters (at most %d)", c->name, n,
                 CAN_RAW_FILTER_MAX);
        return -EINVAL;
    }
    struct can_filter all = {.can_id = 0, .can_mask = 0};
    struct can_filter *kf = &all;
    size_t kn = 1;
    if (n > 0) {
        kf = calloc(n, sizeof *kf);
        if (!kf) {
            snprintf(c->err, sizeof c->err, "%s: set_filters: out of memory", c->name);
            return -ENOMEM;
        }
        /* identifier bits only, EFF/RTR flags not compared: same rule as hal/mem */
        for (size_t i = 0; i < n; i++) {
            kf[i].can_id = flt[i].id & CAN_EFF_MASK;
            kf[i].can_mask = flt[i].mask & CAN_EFF_MASK;
        }
        kn = n;
    }
    int rc = setsockopt(c->fd, SOL_CAN_RAW, CAN_RAW_FILTER, kf, (socklen_t)(kn * sizeof *kf));
    int e = errno;
    if (kf != &all) {
        free(kf);
    }
    if (rc < 0) {
        snprintf(c->err, sizeof c->err, "%s: setsockopt(CAN_RAW_FILTER): %s", c->name, strerror(e));
        return -e;
    }
    return 0;
}

static hal_can_state_t sc_state(hal_can_t *c)
{
    return hal_socketcan_link_state(c->name);
}

static void sc_close(hal_can_t *c)
{
    if (c->fd >= 0) {
        close(c->fd);
    }
    c->fd = -1;
    free(c->ctx);
    c->ctx = NULL;
}

static const struct hal_can_ops sc_ops = {
    .send = sc_send,
    .send_batch = sc_send_batch,
    .recv = sc_recv,
    .set_filters = sc_set_filters,
    .state = sc_state,
    .close = sc_close,
};

static int sc_fail(hal_can_t *c, int fd, int rc, char *err, size_t errlen)
{
    if (fd >= 0) {
        close(fd);
    }
    if (err && errlen) {
        snprintf(err, errlen, "%s", c->err);
    }
    c->fd = -1;
    return rc;
}

static int sc_setopt(hal_can_t *c, int fd, int level, int name, const char *what, int val)
{
    if (setsockopt(fd, level, name, &val, sizeof val) < 0) {
        int e = errno;
        snprintf(c->err, sizeof c->err, "%s: setsockopt(%s): %s", c->name, what, strerror(e));
        return -e;
    }
    return 0;
}

int hal_socketcan_open(hal_can_t *c, const char *ifname, const hal_socketcan_opts_t *opt, char *err,
                       size_t errlen)
{
    static const hal_socketcan_opts_t defaults = {0};
    if (!opt) {
        opt = &defaults;
    }
    memset(c, 0, sizeof *c);
    c->fd = -1;
    if (!sc_name_ok(ifname)) {
        snprintf(c->err, sizeof c->err, "bad CAN interface name '%s' (1..%d characters)",
                 ifname ? ifname : "", IFNAMSIZ - 1);
        return sc_fail(c, -1, -EINVAL, err, errlen);
    }
    memcpy(c->name, ifname, strlen(ifname) + 1);

    int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        int e = errno;
        if (e == EAFNOSUPPORT) {
            snprintf(c->err, sizeof c->err,
                     "socket(AF_CAN): %s — this kernel has no CAN support; run inside "
                     "tools/vcan-run",
                     strerror(e));
        } else if (e == EPROTONOSUPPORT) {
            snprintf(c->err, sizeof c->err, "socket(AF_CAN, CAN_RAW): %s — load the can-raw module",
                     strerror(e));
        } else {
            snprintf(c->err, sizeof c->err, "socket(AF_CAN): %s", strerror(e));
        }
        return sc_fail(c, -1, -e, err, errlen);
    }
    unsigned idx = if_nametoindex(ifname);
    if (!idx) {
        if (strncmp(ifname, "vcan", 4) == 0) {
            snprintf(c->err, sizeof c->err,
                     "%s: no such interface (create it: ip link add dev %s type vcan; or use "
                     "tools/vcan-run)",
                     ifname, ifname);
        } else {
            snprintf(c->err, sizeof c->err, "%s: no such interface", ifname);
        }
        return sc_fail(c, fd, -ENODEV, err, errlen);
    }
    int type = sc_sysfs_type(ifname);
    if (type >= 0 && type != ARPHRD_CAN) {
        snprintf(c->err, sizeof c->err, "%s: not a CAN interface (link type %d)", ifname, type);
        return sc_fail(c, fd, -EINVAL, err, errlen);
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, ifname, strlen(ifname) + 1);
    if (ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP)) {
        snprintf(c->err, sizeof c->err, "%s: interface is down", ifname);
        return sc_fail(c, fd, -ENETDOWN, err, errlen);
    }

    int rc;
    if ((rc = sc_setopt(c, fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, "CAN_RAW_RECV_OWN_MSGS",
                        opt->recv_own ? 1 : 0)) < 0 ||
        (rc = sc_setopt(c, fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, "CAN_RAW_ERR_FILTER",
                        opt->error_frames ? (int)CAN_ERR_MASK : 0)) < 0 ||
        (rc = sc_setopt(c, fd, SOL_SOCKET, SO_RXQ_OVFL, "SO_RXQ_OVFL", 1)) < 0) {
        return sc_fail(c, fd, rc, err, errlen);
    }
    if (opt->rcvbuf_bytes > 0) {
        /* SO_RCVBUFFORCE passes rmem_max with CAP_NET_ADMIN; else the capped one */
        if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &opt->rcvbuf_bytes,
                       sizeof opt->rcvbuf_bytes) < 0 &&
            (rc = sc_setopt(c, fd, SOL_SOCKET, SO_RCVBUF, "SO_RCVBUF", opt->rcvbuf_bytes)) < 0) {
            return sc_fail(c, fd, rc, err, errlen);
        }
    }

    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        int e = errno;
        snprintf(c->err, sizeof c->err, "%s: bind: %s", ifname, strerror(e));
        return sc_fail(c, fd, -e, err, errlen);
    }
    sc_ctx_t *x = calloc(1, sizeof *x);
    if (!x) {
        snprintf(c->err, sizeof c->err, "%s: out of memory", ifname);
        return sc_fail(c, fd, -ENOMEM, err, errlen);
    }
    c->ctx = x;
    c->fd = fd;
    c->ops = &sc_ops;
    return 0;
}
