/* The controller's host programs on Linux: boot token and --seed; see fwhost_os.h. */
#include "fwhost_os.h"

#include "vp/canlog.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/types.h>

int fwhost_random_token(uint32_t *token, char *err, size_t errlen)
{
    uint32_t t = 0;
    for (int tries = 0; tries < 8 && t == 0u; tries++) { /* 0 is no token */
        if (getrandom(&t, sizeof t, 0) != (ssize_t)sizeof t) {
            snprintf(err, errlen, "boot token: getrandom: %s", strerror(errno));
            return -1;
        }
    }
    if (t == 0u) {
        snprintf(err, errlen, "boot token: getrandom gave 0 eight times");
        return -1;
    }
    *token = t;
    return 0;
}

int fwhost_parse_seed(const char *arg, uint64_t *seed, char *err, size_t errlen)
{
    char *end;
    errno = 0;
    const unsigned long long v = strtoull(arg, &end, 10);
    if (errno != 0 || end == arg || *end != '\0' || arg[0] == '-' || arg[0] == '+' ||
        arg[0] == ' ') {
        char q[64];
        snprintf(err, errlen, "'%s' is not a number in [0, 2^64-1]",
                 vp_canlog_quote(q, sizeof q, arg, strlen(arg)));
        return -1;
    }
    *seed = (uint64_t)v;
    return 0;
}
