/*
 * Fuzz harness: the candump log parser (protocol/src/canlog.c). The input is one line of text
 * (NUL-terminated copy; NUL bytes inside end it early, as a C string would). Whatever the parser
 * accepts is formatted back and parsed again: the same time, interface and frame; the formatted
 * line is canonical (formatting it a second time gives the same text). A refused line leaves
 * every output untouched.
 */
#include "fuzz.h"
#include "vp/canlog.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 4096u) {
        return 0;
    }
    char *line = malloc(size + 1u);
    if (!line) {
        return 0;
    }
    memcpy(line, data, size);
    line[size] = '\0';
    uint64_t t = 0x5A5A5A5Au;
    char ifc[24];
    memset(ifc, 0x7E, sizeof ifc);
    vp_can_frame_t f;
    memset(&f, 0xA5, sizeof f);
    const vp_can_frame_t poison = f;
    const int rc = vp_canlog_parse(line, &t, ifc, sizeof ifc, &f);
    free(line);
    if (rc != 0) {
        FZ_CHECK(t == 0x5A5A5A5Au && fz_same_bytes(&f, &poison, sizeof f),
                 "parse refused the line but wrote its outputs");
        return 0;
    }
    FZ_CHECK(f.dlc <= 8u, "parsed dlc %u > 8", f.dlc);
    FZ_CHECK(strlen(ifc) > 0u && strlen(ifc) < sizeof ifc, "interface name length");
    char out[160], out2[160], ifc2[24];
    const int len = vp_canlog_format(out, sizeof out, t, ifc, &f);
    FZ_CHECK(len > 0 && (size_t)len == strlen(out), "accepted frame not formatted");
    uint64_t t2;
    vp_can_frame_t g;
    FZ_CHECK(vp_canlog_parse(out, &t2, ifc2, sizeof ifc2, &g) == 0, "own line refused: %s", out);
    FZ_CHECK(t2 == t, "time changed: %s", out);
    FZ_CHECK(strcmp(ifc, ifc2) == 0, "interface changed: %s", out);
    FZ_CHECK(g.id == f.id && g.dlc == f.dlc && g.flags == f.flags, "frame header changed: %s", out);
    FZ_CHECK(memcmp(g.data, f.data, 8) == 0, "payload changed: %s", out);
    FZ_CHECK(vp_canlog_format(out2, sizeof out2, t2, ifc2, &g) == len && strcmp(out, out2) == 0,
             "formatted line not canonical: %s", out);
    return 0;
}
