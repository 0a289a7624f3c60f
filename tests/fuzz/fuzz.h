/*
 * Shared helpers of the fuzz harnesses (tests/fuzz): a failure reporter that names the broken
 * invariant and aborts (libFuzzer then keeps the input as a crash), and a byte reader over the
 * fuzzer's input. Each harness defines LLVMFuzzerTestOneInput; it is linked either with
 * libFuzzer (preset fuzz, clang) or with fuzz_main.c, which runs a corpus once (ctest).
 */
#ifndef VP_FUZZ_H
#define VP_FUZZ_H

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* an invariant does not hold: message on stderr, then abort() */
#if defined(__GNUC__)
__attribute__((noreturn, format(printf, 1, 2)))
#endif
void fz_fail(const char *fmt, ...);

#define FZ_CHECK(cond, ...)                                                                        \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fz_fail(__VA_ARGS__);                                                                  \
        }                                                                                          \
    } while (0)

/* a scratch file of this process for loaders that read files: /tmp/vp-fuzz-TAG-PID.ini (one per
 * TAG, made on first use), and writing the input to it; 0 ok, -1 not written */
const char *fz_tmp_path(const char *tag);
int fz_write_file(const char *path, const uint8_t *data, size_t n);

/* NAME=VALUE lines as a command line's --set options give them: each '\n'-terminated line of
 * data (cut at 255 bytes; one with a NUL inside is skipped, no command line carries it) goes to
 * set(ctx, line, err); the first refusal must come with a printable message (else fz_fail) and
 * ends it with -1; 0 when all were taken */
typedef int (*fz_set_fn)(void *ctx, const char *line, char *err, size_t errlen);
int fz_set_lines(const uint8_t *data, size_t n, fz_set_fn set, void *ctx);
/* a refusal's message: not empty, printable ASCII (else fz_fail naming what refused) */
void fz_check_message(const char *err, const char *what);

/* byte-wise equality of two objects (a poisoned output left untouched, a struct read back) */
int fz_same_bytes(const void *a, const void *b, size_t n);

/* the input as a stream of bytes; past its end every read gives 0 and `end` is set */
typedef struct {
    const uint8_t *p;
    size_t n, i;
    int end;
} fz_in_t;

void fz_in_init(fz_in_t *in, const uint8_t *data, size_t size);
uint8_t fz_u8(fz_in_t *in);
uint16_t fz_u16(fz_in_t *in);
uint32_t fz_u32(fz_in_t *in);
/* a float that is often interesting: table values (0, +-1, tiny, huge, NaN, inf, ...) or raw */
float fz_float(fz_in_t *in);

#endif
