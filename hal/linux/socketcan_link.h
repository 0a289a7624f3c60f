/* the link half of hal/socketcan (socketcan_link.c), as the raw socket's open needs it */
#ifndef VP_SOCKETCAN_LINK_H
#define VP_SOCKETCAN_LINK_H

#include <stdbool.h>

/* a usable interface name: non-empty, shorter than IFNAMSIZ */
bool sc_name_ok(const char *ifname);
/* link type from sysfs (ARPHRD_*), -1 if unknown */
int sc_sysfs_type(const char *ifname);

#endif
