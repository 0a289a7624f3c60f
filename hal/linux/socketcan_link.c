/*
 * hal/socketcan.h, the link half: interface names and types (sysfs, rtnetlink), up/down,
 * bitrate, restart and state through libsocketcan or ioctl. socketcan.c has the raw socket.
 */
#define _GNU_SOURCE

#include "hal/socketcan.h"

#include "socketcan_link.h"

#include <errno.h>
#include <libsocketcan.h>
#include <linux/can.h>
#include <linux/can/netlink.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#ifndef ARPHRD_CAN
#define ARPHRD_CAN 280
#endif

bool sc_name_ok(const char *ifname)
{
    return ifname && *ifname && strlen(ifname) < IFNAMSIZ;
}

/* link type from sysfs (ARPHRD_*), -1 if unknown */
int sc_sysfs_type(const char *ifname)
{
    char path[64 + IFNAMSIZ];
    snprintf(path, sizeof path, "/sys/class/net/%s/type", ifname);
    FILE *fp = fopen(path, "r");
    if (!fp) {
        return -1;
    }
    char line[32];
    const char *got = fgets(line, sizeof line, fp);
    fclose(fp);
    if (!got) {
        return -1;
    }
    char *end;
    errno = 0;
    long type = strtol(line, &end, 10);
    if (end == line || (*end != '\n' && *end != '\0') || errno || type < 0 || type > 0xFFFF) {
        return -1; /* not an ARPHRD_* value (16 bits, like sa_family_t) */
    }
    return (int)type;
}

/* rtnetlink link kind (IFLA_INFO_KIND: "can", "vcan", "vxcan", ...). 0 ok, < 0 error */
static int sc_link_kind(const char *ifname, char *kind, size_t cap)
{
    unsigned idx = if_nametoindex(ifname);
    if (!idx) {
        return -ENODEV;
    }
    int fd = socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
    if (fd < 0) {
        return -errno;
    }
    struct timeval tv = {.tv_sec = 1};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    struct {
        struct nlmsghdr nh;
        struct ifinfomsg ifi;
    } req;
    memset(&req, 0, sizeof req);
    req.nh.nlmsg_len = NLMSG_LENGTH(sizeof(struct ifinfomsg));
    req.nh.nlmsg_type = RTM_GETLINK;
    req.nh.nlmsg_flags = NLM_F_REQUEST;
    req.nh.nlmsg_seq = 1;
    req.ifi.ifi_family = AF_UNSPEC;
    req.ifi.ifi_index = (int)idx;
    if (send(fd, &req, req.nh.nlmsg_len, 0) < 0) {
        int e = errno;
        close(fd);
        return -e;
    }
    union {
        struct nlmsghdr nh;
        char b[16384];
    } buf;
    ssize_t got = recv(fd, buf.b, sizeof buf.b, 0);
    int e = errno;
    close(fd);
    if (got < 0) {
        return -e;
    }
    int rc = -ENOENT;
    unsigned int len = (unsigned int)got;
    for (struct nlmsghdr *nh = &buf.nh; NLMSG_OK(nh, len); nh = NLMSG_NEXT(nh, len)) {
        if (nh->nlmsg_type == NLMSG_ERROR) {
            const struct nlmsgerr *ne = NLMSG_DATA(nh);
            return ne->error ? ne->error : -EIO;
        }
        if (nh->nlmsg_type != RTM_NEWLINK) {
            continue;
        }
        struct ifinfomsg *ifi = NLMSG_DATA(nh);
        int alen = (int)IFLA_PAYLOAD(nh);
        for (struct rtattr *a = IFLA_RTA(ifi); RTA_OK(a, alen); a = RTA_NEXT(a, alen)) {
            if (a->rta_type != IFLA_LINKINFO) {
                continue;
            }
            int ilen = (int)RTA_PAYLOAD(a);
            for (struct rtattr *i = RTA_DATA(a); RTA_OK(i, ilen); i = RTA_NEXT(i, ilen)) {
                if (i->rta_type != IFLA_INFO_KIND) {
                    continue;
                }
                size_t n = RTA_PAYLOAD(i);
                const char *s = RTA_DATA(i);
                while (n > 0 && s[n - 1] == '\0') {
                    n--;
                }
                if (n >= cap) {
                    n = cap - 1;
                }
                memcpy(kind, s, n);
                kind[n] = '\0';
                rc = 0;
            }
        }
        break;
    }
    return rc;
}

bool hal_socketcan_is_virtual(const char *ifname)
{
    if (!sc_name_ok(ifname) || !if_nametoindex(ifname)) {
        return false;
    }
    char kind[32];
    if (sc_link_kind(ifname, kind, sizeof kind) == 0) {
        return strcmp(kind, "vcan") == 0 || strcmp(kind, "vxcan") == 0;
    }
    /* no rtnetlink answer: a CAN link without a device behind it is virtual */
    if (sc_sysfs_type(ifname) != ARPHRD_CAN) {
        return false;
    }
    char path[64 + IFNAMSIZ];
    snprintf(path, sizeof path, "/sys/class/net/%s/device", ifname);
    return access(path, F_OK) != 0;
}

/* a usable name of an interface that exists: 0, or -EINVAL/-ENODEV with a message */
static int sc_check_exists(const char *ifname, char *err, size_t errlen)
{
    if (!sc_name_ok(ifname)) {
        snprintf(err, errlen, "bad interface name");
        return -EINVAL;
    }
    if (!if_nametoindex(ifname)) {
        snprintf(err, errlen, "%s: no such interface", ifname);
        return -ENODEV;
    }
    return 0;
}

/* common checks of the link-control calls: 0 = a real CAN controller */
static int sc_check_real(const char *ifname, char *err, size_t errlen)
{
    int rc = sc_check_exists(ifname, err, errlen);
    if (rc < 0) {
        return rc;
    }
    if (hal_socketcan_is_virtual(ifname)) {
        snprintf(err, errlen,
                 "%s: virtual CAN interface has no bitrate/restart (only real controllers such "
                 "as can0 do)",
                 ifname);
        return -ENOTSUP;
    }
    return 0;
}

static int sc_errno(void)
{
    return errno ? errno : EIO;
}

/* IFF_UP via SIOCSIFFLAGS; fallback of the link up/down calls */
static int sc_set_up_ioctl(const char *ifname, bool up)
{
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        return -errno;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, ifname, strlen(ifname) + 1);
    int rc = 0;
    if (ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) {
        rc = -errno;
    } else {
        if (up) {
            ifr.ifr_flags = (short)(ifr.ifr_flags | IFF_UP);
        } else {
            ifr.ifr_flags = (short)(ifr.ifr_flags & ~IFF_UP);
        }
        if (ioctl(fd, SIOCSIFFLAGS, &ifr) < 0) {
            rc = -errno;
        }
    }
    close(fd);
    return rc;
}

static int sc_link_set(const char *ifname, bool up, char *err, size_t errlen)
{
    int rc = sc_check_exists(ifname, err, errlen);
    if (rc < 0) {
        return rc;
    }
    errno = 0;
    if ((up ? can_do_start(ifname) : can_do_stop(ifname)) == 0) {
        return 0;
    }
    rc = sc_set_up_ioctl(ifname, up);
    if (rc == 0) {
        return 0;
    }
    if (rc == -EPERM || rc == -EACCES) {
        snprintf(err, errlen, "%s: link %s: %s (needs CAP_NET_ADMIN)", ifname, up ? "up" : "down",
                 strerror(-rc));
    } else {
        snprintf(err, errlen, "%s: link %s: %s%s", ifname, up ? "up" : "down", strerror(-rc),
                 up && !hal_socketcan_is_virtual(ifname) ? " (set a bitrate first)" : "");
    }
    return rc;
}

int hal_socketcan_link_up(const char *ifname, char *err, size_t errlen)
{
    return sc_link_set(ifname, true, err, errlen);
}

int hal_socketcan_link_down(const char *ifname, char *err, size_t errlen)
{
    return sc_link_set(ifname, false, err, errlen);
}

/* one u32 link setting through libsocketcan (fn), on a real CAN interface only */
static int sc_set_u32(const char *ifname, int (*fn)(const char *, uint32_t), const char *what,
                      uint32_t v, char *err, size_t errlen)
{
    int rc = sc_check_real(ifname, err, errlen);
    if (rc < 0) {
        return rc;
    }
    errno = 0;
    if (fn(ifname, v) != 0) {
        int e = sc_errno();
        snprintf(err, errlen, "%s: %s(%u): %s (needs CAP_NET_ADMIN and the link down)", ifname,
                 what, (unsigned)v, strerror(e));
        return -e;
    }
    return 0;
}

int hal_socketcan_set_bitrate(const char *ifname, uint32_t bitrate, char *err, size_t errlen)
{
    return sc_set_u32(ifname, can_set_bitrate, "can_set_bitrate", bitrate, err, errlen);
}

int hal_socketcan_set_restart_ms(const char *ifname, uint32_t ms, char *err, size_t errlen)
{
    return sc_set_u32(ifname, can_set_restart_ms, "can_set_restart_ms", ms, err, errlen);
}

int hal_socketcan_restart(const char *ifname, char *err, size_t errlen)
{
    int rc = sc_check_real(ifname, err, errlen);
    if (rc < 0) {
        return rc;
    }
    errno = 0;
    if (can_do_restart(ifname) != 0) {
        int e = sc_errno();
        snprintf(err, errlen, "%s: can_do_restart: %s (only allowed in bus-off, link up)", ifname,
                 strerror(e));
        return -e;
    }
    return 0;
}

hal_can_state_t hal_socketcan_link_state(const char *ifname)
{
    if (!sc_name_ok(ifname) || !if_nametoindex(ifname)) {
        return HAL_CAN_STATE_UNKNOWN;
    }
    if (hal_socketcan_is_virtual(ifname)) {
        return HAL_CAN_STATE_VIRTUAL;
    }
    int st = -1;
    if (can_get_state(ifname, &st) != 0) {
        return HAL_CAN_STATE_UNKNOWN;
    }
    switch (st) {
    case CAN_STATE_ERROR_ACTIVE:
        return HAL_CAN_STATE_ACTIVE;
    case CAN_STATE_ERROR_WARNING:
        return HAL_CAN_STATE_WARNING;
    case CAN_STATE_ERROR_PASSIVE:
        return HAL_CAN_STATE_PASSIVE;
    case CAN_STATE_BUS_OFF:
        return HAL_CAN_STATE_BUS_OFF;
    case CAN_STATE_STOPPED:
    case CAN_STATE_SLEEPING:
        return HAL_CAN_STATE_STOPPED;
    default:
        return HAL_CAN_STATE_UNKNOWN;
    }
}
