/*
 * Fuzz harness: vp-replay's log loading and replay (tools/replay_log.c): the input is a log file
 * read from memory, fed through a fresh controller (fwhost + core, default parameters) exactly as
 * vp-replay does. It must end with either the log read to its end or one clear error naming the
 * line, whose text is printable (binary input is never echoed raw); the counts must add up.
 */
#define _GNU_SOURCE
#include "fuzz.h"
#include "replay_log.h"

#include <stdio.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 65536u) {
        return 0;
    }
    static fwhost_t h;
    vp_fw_params_t p;
    vp_fw_params_default(&p);
    char err[512];
    FZ_CHECK(fwhost_start(&h, &p, (size & 1u) != 0u, 15.0f, 0.0f, err, sizeof err) == 0,
             "fwhost_start: %s", err);
    static char buf[65536 + 1];
    memcpy(buf, data, size);
    FILE *in = fmemopen(buf, size ? size : 1u, "r");
    if (!in) {
        return 0;
    }
    if (size == 0u) {
        (void)fgetc(in); /* fmemopen needs one byte: read it away */
    }
    replay_opts_t o;
    memset(&o, 0, sizeof o);
    replay_stats_t st;
    err[0] = '\0';
    const int rc = replay_run(in, "fuzz.log", &h, &o, &st, err, sizeof err);
    fclose(in);
    if (rc != 0) {
        FZ_CHECK(strncmp(err, "fuzz.log", 8) == 0, "error without the file name: %s", err);
        for (const char *c = err; *c; c++) {
            FZ_CHECK(*c >= 0x20 && *c < 0x7F, "error message holds byte 0x%02X",
                     (unsigned)(unsigned char)*c);
        }
    }
    FZ_CHECK(st.matched <= st.recorded, "%llu matched of %llu recorded",
             (unsigned long long)st.matched, (unsigned long long)st.recorded);
    FZ_CHECK(st.fed + st.recorded <= st.lines, "more frames than lines");
    (void)replay_identical(&st);
    return 0;
}
