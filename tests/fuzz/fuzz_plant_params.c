/*
 * Fuzz harness: the plant's parameter loaders (plant/config: INI through inih, KEY=VALUE as
 * --set takes it; the model's vp_params_set and vp_params_validate behind them). First input
 * byte: bit 0 selects the INI loader (the rest is the file) or KEY=VALUE lines (one --set each,
 * in order). A refusal must come with a printable message; whatever is accepted and validated
 * must initialise a plant that, stepped (events included) for up to 100 I/O periods and at most
 * 20000 physics steps with a torque command from the input, keeps its state finite (issue 11:
 * m2 = 1e-55 passed validation and the state turned NaN).
 */
#define _GNU_SOURCE
#include "fuzz.h"
#include "params_load.h"
#include "params_text.h"
#include "vp/model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

static const char *ini_path(void)
{
    return fz_tmp_path("plant");
}

static int set_kv(void *ctx, const char *line, char *err, size_t errlen)
{
    return vp_params_set_kv(ctx, line, err, errlen);
}

static void step_and_check(const vp_params_t *p, float tau)
{
    static vp_plant_t pl;
    vp_param_err_t e;
    if (vp_plant_init(&pl, p, &e) != 0) {
        char msg[512];
        vp_param_err_format(&e, msg, sizeof msg);
        fz_fail("validated parameters refused by vp_plant_init: %s", msg);
    }
    const double steps_per_io = p->io_period / p->h;
    long n_io = 100;
    if (steps_per_io * (double)n_io > 20000.0) {
        n_io = (long)(20000.0 / steps_per_io);
    }
    const double t2[2] = {tau, -tau};
    for (long k = 0; k < n_io; k++) {
        vp_plant_set_torque(&pl, t2);
        vp_plant_step_io(&pl);
        double y[VP_NSTATE];
        vp_plant_get_state(&pl, y);
        for (int i = 0; i < VP_NSTATE; i++) {
            FZ_CHECK(isfinite(y[i]), "state[%d] = %g after %ld I/O periods (t = %g s)", i, y[i],
                     k + 1, vp_plant_time(&pl));
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 3u || size > 8192u) {
        return 0;
    }
    vp_params_t p;
    vp_params_default(&p);
    char err[512] = "";
    /* torque command for the torque/speed drives: byte 1 as -64..63.5 N m */
    const float tau = (float)((int)data[1] - 128) * 0.5f;
    int rc;
    if (data[0] & 1u) {
        if (fz_write_file(ini_path(), data + 2, size - 2u) != 0) {
            return 0;
        }
        rc = vp_params_load_ini(&p, ini_path(), err, sizeof err);
        if (rc != 0) {
            fz_check_message(err, "INI");
        }
    } else {
        rc = fz_set_lines(data + 2, size - 2u, set_kv, &p);
    }
    if (rc != 0) {
        return 0;
    }
    err[0] = '\0';
    if (vp_params_validate(&p, err, sizeof err) != 0) {
        return 0; /* the programs print vp_params_build's printable form of it */
    }
    step_and_check(&p, tau);
    return 0;
}
