/*
 * Fuzz harness: the controller's parameter loaders (firmware/host/fwhost_ini.c: INI through inih,
 * and NAME=VALUE as --set takes it). First input byte: bit 0 selects the INI loader (the rest is
 * the file) or NAME=VALUE lines (one --set each, applied in order). Whatever the loaders accept
 * must be a set the core accepts (vp_fw_params_check, vp_fw_init); --print-ini of it must load
 * back to the same values; and the controller with it, started against the small plant, must
 * keep every invariant of fz_loop.c for 1.5 s (finite torque within tau_max, ...).
 */
#define _GNU_SOURCE
#include "fuzz.h"
#include "fwhost.h"
#include "fwhost_ini.h"
#include "fz_loop.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *ini_path(void)
{
    return fz_tmp_path("fw");
}

static int set_kv(void *ctx, const char *line, char *err, size_t errlen)
{
    return fwhost_param_set_kv(ctx, line, err, errlen);
}

static void check_print_ini(const vp_fw_params_t *p)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *m = open_memstream(&buf, &len);
    if (!m) {
        return;
    }
    fwhost_params_print_ini(p, m);
    fclose(m);
    vp_fw_params_t q;
    vp_fw_params_default(&q);
    char err[512];
    if (fz_write_file(ini_path(), (const uint8_t *)buf, len) == 0) {
        FZ_CHECK(fwhost_params_load_ini(&q, ini_path(), err, sizeof err) == 0,
                 "--print-ini output does not load back: %s", err);
        FZ_CHECK(fz_same_bytes(&q, p, sizeof q), "--print-ini output loads to other values");
    }
    free(buf);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1u || size > 8192u) {
        return 0;
    }
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    char err[512];
    err[0] = '\0';
    int rc;
    if (data[0] & 1u) {
        if (fz_write_file(ini_path(), data + 1, size - 1u) != 0) {
            return 0;
        }
        rc = fwhost_params_load_ini(&p, ini_path(), err, sizeof err);
        FZ_CHECK(rc == 0 || err[0] != '\0', "INI refused without a message");
    } else {
        rc = fz_set_lines(data + 1, size - 1u, set_kv, &p);
    }
    if (rc != 0) {
        return 0;
    }
    const char *bad = NULL;
    FZ_CHECK(vp_fw_params_check(&p, &bad) == 0, "loader accepted a set the core refuses (%s)",
             bad ? bad : "?");
    check_print_ini(&p);
    static fz_loop_t L;
    FZ_CHECK(fz_loop_init(&L, &p) == 0, "accepted parameters refused by vp_fw_init");
    for (int k = 0; k < 50; k++) {
        fz_loop_tick(&L);
    }
    fz_loop_cmd(&L, VP_CMD_START, VP_CMD_F_OMEGA, VP_MODE_PHASE, vp_sat_i16(p.omega_ref * 100.0f),
                0);
    for (int k = 0; k < 1500; k++) {
        fz_loop_tick(&L);
    }
    return 0;
}
