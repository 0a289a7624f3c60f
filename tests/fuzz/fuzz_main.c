/*
 * Corpus runner for the fuzz harnesses without libFuzzer (gcc builds, ctest): every file given,
 * and every file in every directory given, is passed once to LLVMFuzzerTestOneInput. A broken
 * invariant aborts (the harness prints which); the exit status is 0 when all inputs ran.
 */
#define _DEFAULT_SOURCE
#include "fuzz.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define FZ_INPUT_MAX (1u << 20)

static int run_file(const char *path, unsigned long *count)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "fuzz: %s: cannot open\n", path);
        return -1;
    }
    static uint8_t buf[FZ_INPUT_MAX];
    size_t n = fread(buf, 1, sizeof buf, f);
    const int bad = ferror(f);
    fclose(f);
    if (bad) {
        fprintf(stderr, "fuzz: %s: read error\n", path);
        return -1;
    }
    /* a copy of exactly n bytes, so that ASan sees reads past the input */
    uint8_t *copy = malloc(n ? n : 1u);
    if (!copy) {
        return -1;
    }
    memcpy(copy, buf, n);
    (void)LLVMFuzzerTestOneInput(copy, n);
    free(copy);
    (*count)++;
    return 0;
}

static int run_path(const char *path, unsigned long *count)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        fprintf(stderr, "fuzz: %s: not found\n", path);
        return -1;
    }
    if (!S_ISDIR(st.st_mode)) {
        return run_file(path, count);
    }
    struct dirent **names;
    int n = scandir(path, &names, NULL, alphasort);
    if (n < 0) {
        fprintf(stderr, "fuzz: %s: cannot list\n", path);
        return -1;
    }
    int rc = 0;
    for (int i = 0; i < n; i++) {
        if (names[i]->d_name[0] != '.') {
            char p[4096];
            snprintf(p, sizeof p, "%s/%s", path, names[i]->d_name);
            if (stat(p, &st) == 0 && S_ISREG(st.st_mode) && run_file(p, count) != 0) {
                rc = -1;
            }
        }
        free(names[i]);
    }
    free(names);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s FILE|DIR...  (runs each input once)\n", argv[0]);
        return 2;
    }
    unsigned long count = 0;
    int rc = 0;
    for (int i = 1; i < argc; i++) {
        if (run_path(argv[i], &count) != 0) {
            rc = 1;
        }
    }
    printf("%s: %lu inputs run, no invariant broken\n", argv[0], count);
    return rc;
}
