/* hal/linux canlog_file: candump-format recorder, buffered, errors remembered. */
#define _POSIX_C_SOURCE 200809L

#include "hal/log.h"

#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

static void test_writes_lines(void **state)
{
    (void)state;
    char path[] = "/tmp/test_hal_canlog.XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    hal_canlog_t lg;
    char err[128] = "";
    assert_int_equal(hal_canlog_open(&lg, path, "vcan0", err, sizeof err), 0);
    vp_can_frame_t f = {
        .id = 0x181, .dlc = 8, .data = {0, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77}};
    hal_canlog_write(&lg, 1436509052249713u, &f);
    vp_can_frame_t r = {.id = 0x702, .dlc = 0, .flags = VP_CAN_F_RTR};
    hal_canlog_write(&lg, 1000001u, &r);
    assert_int_equal(lg.lines, 2);
    assert_int_equal(hal_canlog_close(&lg), 0);
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    char buf[256];
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    buf[n] = '\0';
    fclose(fp);
    unlink(path);
    assert_string_equal(buf, "(1436509052.249713) vcan0 181#0011223344556677\n"
                             "(0000000001.000001) vcan0 702#R\n");
}

static void test_open_error(void **state)
{
    (void)state;
    hal_canlog_t lg;
    char err[128] = "";
    int rc = hal_canlog_open(&lg, "/nonexistent-dir/x.log", "vcan0", err, sizeof err);
    assert_int_equal(rc, -ENOENT);
    assert_non_null(strstr(err, "/nonexistent-dir/x.log"));
}

static void test_write_error_remembered(void **state)
{
    (void)state;
    if (access("/dev/full", W_OK) != 0) {
        skip();
    }
    hal_canlog_t lg;
    char err[128] = "";
    assert_int_equal(hal_canlog_open(&lg, "/dev/full", "vcan0", err, sizeof err), 0);
    vp_can_frame_t f = {.id = 0x080, .dlc = 2};
    for (int i = 0; i < 20000; i++) { /* more than the buffer holds */
        hal_canlog_write(&lg, (uint64_t)i, &f);
    }
    assert_int_equal(hal_canlog_close(&lg), -ENOSPC);
    assert_int_equal(lg.error, ENOSPC);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_writes_lines),
        cmocka_unit_test(test_open_error),
        cmocka_unit_test(test_write_error_remembered),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
