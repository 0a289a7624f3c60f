/* Linux SocketCAN backend (raw sockets) and link control (libsocketcan). */
#ifndef HAL_SOCKETCAN_H
#define HAL_SOCKETCAN_H

#include "hal/can.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    bool recv_own;     /* also receive frames this socket sent (CAN_RAW_RECV_OWN_MSGS) */
    bool error_frames; /* receive controller error frames */
    int rcvbuf_bytes;  /* 0: kernel default */
} hal_socketcan_opts_t;

/* opens a raw socket bound to `ifname`. 0 ok; < 0 with a message in err
 * (missing interface, no CAN in the kernel, interface down, ...) */
int hal_socketcan_open(hal_can_t *c, const char *ifname, const hal_socketcan_opts_t *opt, char *err,
                       size_t errlen);

/* link control through libsocketcan (needs CAP_NET_ADMIN); a virtual interface
 * (vcan) answers -ENOTSUP with a message saying so */
bool hal_socketcan_is_virtual(const char *ifname);
int hal_socketcan_link_up(const char *ifname, char *err, size_t errlen);
int hal_socketcan_link_down(const char *ifname, char *err, size_t errlen);
int hal_socketcan_set_bitrate(const char *ifname, uint32_t bitrate, char *err, size_t errlen);
int hal_socketcan_set_restart_ms(const char *ifname, uint32_t ms, char *err, size_t errlen);
int hal_socketcan_restart(const char *ifname, char *err, size_t errlen);
hal_can_state_t hal_socketcan_link_state(const char *ifname);

#ifdef __cplusplus
}
#endif
#endif
