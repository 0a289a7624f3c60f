/* Shared helpers of the fuzz harnesses, see fuzz.h */
#define _GNU_SOURCE
#include "fuzz.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void fz_fail(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("fuzz invariant broken: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    abort();
}

const char *fz_tmp_path(const char *tag)
{
    static char paths[4][80];
    static const char *tags[4];
    for (int i = 0; i < 4; i++) {
        if (tags[i] && strcmp(tags[i], tag) == 0) {
            return paths[i];
        }
        if (!tags[i]) {
            snprintf(paths[i], sizeof paths[i], "/tmp/vp-fuzz-%s-%ld.ini", tag, (long)getpid());
            tags[i] = tag;
            return paths[i];
        }
    }
    fz_fail("fz_tmp_path: more than 4 tags");
}

int fz_write_file(const char *path, const uint8_t *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f) {
        return -1;
    }
    const size_t w = fwrite(data, 1, n, f);
    return (fclose(f) == 0 && w == n) ? 0 : -1;
}

void fz_check_message(const char *err, const char *what)
{
    FZ_CHECK(err[0] != '\0', "%s refused without a message", what);
    for (const unsigned char *c = (const unsigned char *)err; *c; c++) {
        FZ_CHECK(*c >= 0x20 && *c < 0x7f, "%s: message not printable (byte 0x%02X)", what, *c);
    }
}

int fz_set_lines(const uint8_t *data, size_t n, fz_set_fn set, void *ctx)
{
    char line[256], err[512];
    size_t i = 0;
    while (i < n) {
        size_t k = 0;
        while (i < n && data[i] != '\n' && k + 1u < sizeof line) {
            line[k++] = (char)data[i++];
        }
        line[k] = '\0';
        i++;
        if (strlen(line) != k) {
            continue; /* a NUL inside */
        }
        err[0] = '\0';
        if (set(ctx, line, err, sizeof err) != 0) {
            fz_check_message(err, "--set");
            return -1;
        }
    }
    return 0;
}

int fz_same_bytes(const void *a, const void *b, size_t n)
{
    const unsigned char *x = a, *y = b;
    for (size_t i = 0; i < n; i++) {
        if (x[i] != y[i]) {
            return 0;
        }
    }
    return 1;
}

void fz_in_init(fz_in_t *in, const uint8_t *data, size_t size)
{
    in->p = data;
    in->n = size;
    in->i = 0;
    in->end = 0;
}

uint8_t fz_u8(fz_in_t *in)
{
    if (in->i >= in->n) {
        in->end = 1;
        return 0;
    }
    return in->p[in->i++];
}

uint16_t fz_u16(fz_in_t *in)
{
    const uint16_t lo = fz_u8(in);
    return (uint16_t)(lo | (uint16_t)(fz_u8(in) << 8));
}

uint32_t fz_u32(fz_in_t *in)
{
    const uint32_t lo = fz_u16(in);
    return lo | ((uint32_t)fz_u16(in) << 16);
}

float fz_float(fz_in_t *in)
{
    static const float table[] = {0.0f,    -0.0f,      1.0f,         -1.0f, 0.5f,   2.0f,
                                  1e-6f,   1e-30f,     1e-45f,       1e30f, -1e30f, 3.4e38f,
                                  16384.f, 16777216.f, 4294967296.f, 1e9f,  58.0f,  1000.0f};
    const uint8_t sel = fz_u8(in);
    if (sel < 0x20u) {
        const size_t k = sel % (sizeof table / sizeof table[0] + 2u);
        if (k == sizeof table / sizeof table[0]) {
            return NAN;
        }
        if (k == sizeof table / sizeof table[0] + 1u) {
            return (sel & 1u) ? -INFINITY : INFINITY;
        }
        return table[k];
    }
    if (sel < 0x80u) { /* a small integer, as most parameters are */
        return (float)((int)fz_u16(in) - 1000);
    }
    const uint32_t u = fz_u32(in);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}
