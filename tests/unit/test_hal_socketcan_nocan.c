/* hal/linux socketcan on a host kernel without CAN: open fails with a clear message.
 * Skipped where the kernel does have AF_CAN (then tests/hil covers the backend). */
#define _GNU_SOURCE

#include "hal/socketcan.h"

#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/raw.h>

#include <cmocka.h>

static bool host_has_can(void)
{
    int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        return false;
    }
    close(fd);
    return true;
}

static void test_open_without_can(void **state)
{
    (void)state;
    if (host_has_can()) {
        skip();
    }
    hal_can_t c;
    char err[160] = "";
    int rc = hal_socketcan_open(&c, "vcan0", NULL, err, sizeof err);
    assert_int_equal(rc, -EAFNOSUPPORT);
    assert_string_equal(err, "socket(AF_CAN): Address family not supported by protocol — this "
                             "kernel has no CAN support; run inside tools/vcan-run");
    assert_string_equal(c.err, err);
    assert_int_equal(c.fd, -1);
}

static void test_link_calls_without_interface(void **state)
{
    (void)state;
    char err[160] = "";
    assert_false(hal_socketcan_is_virtual("vcan-none0"));
    assert_int_equal(hal_socketcan_link_state("vcan-none0"), HAL_CAN_STATE_UNKNOWN);
    assert_int_equal(hal_socketcan_set_bitrate("vcan-none0", 500000, err, sizeof err), -ENODEV);
    assert_string_equal(err, "vcan-none0: no such interface");
    assert_int_equal(hal_socketcan_link_up("", err, sizeof err), -EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_open_without_can),
        cmocka_unit_test(test_link_calls_without_interface),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
