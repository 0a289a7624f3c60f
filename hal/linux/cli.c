/* hal/cli.h on POSIX: sigaction, stdio, strto*. */
#define _POSIX_C_SOURCE 200809L

#include "hal/cli.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static volatile sig_atomic_t g_stop;

static void on_stop_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

void hal_cli_catch_stop_signals(void)
{
    /* what signal() does on glibc with _GNU_SOURCE/_DEFAULT_SOURCE (BSD semantics), which
     * the programs called before: the handler stays, SA_RESTART, the signal blocked in it */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sa.sa_flags = SA_RESTART;
    sigemptyset(&sa.sa_mask);
    sigaddset(&sa.sa_mask, SIGINT);
    sigaction(SIGINT, &sa, NULL);
    sigemptyset(&sa.sa_mask);
    sigaddset(&sa.sa_mask, SIGTERM);
    sigaction(SIGTERM, &sa, NULL);
}

int hal_cli_stop_requested(void)
{
    return g_stop != 0;
}

void hal_cli_request_stop(void)
{
    g_stop = 1;
}

FILE *hal_cli_open_out(const char *path)
{
    return strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
}

int hal_cli_close_out(FILE *fp)
{
    if (!fp || fp == stdout) {
        return 0;
    }
    return fclose(fp);
}

/* the value must start with its first character: no empty string, no leading blank */
static int bad_start(const char *s)
{
    return !s || !*s || isspace((unsigned char)s[0]);
}

int hal_cli_parse_long(const char *s, long lo, long hi, long *out)
{
    if (bad_start(s)) {
        return -1;
    }
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || *end || v < lo || v > hi) {
        return -1;
    }
    *out = v;
    return 0;
}

int hal_cli_parse_u64(const char *s, uint64_t *out)
{
    if (bad_start(s) || s[0] == '+') {
        return -1;
    }
    char *end;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || *end || s[0] == '-') {
        return -1;
    }
    *out = (uint64_t)v;
    return 0;
}

int hal_cli_parse_positive(const char *s, double max, double *out)
{
    if (bad_start(s)) {
        return -1;
    }
    char *end;
    double v = strtod(s, &end);
    if (*end || !(v > 0.0) || !isfinite(v) || v > max) {
        return -1;
    }
    *out = v;
    return 0;
}

int hal_cli_bad_option(const char *prog, const char *optstring, int argc, char *const argv[])
{
    /* the argument getopt was looking at: the last one it consumed */
    const char *arg = optind >= 1 && optind <= argc ? argv[optind - 1] : "";
    while (*optstring == '+' || *optstring == '-' || *optstring == ':') {
        optstring++;
    }
    const char *sp = optopt > 0 && optopt < 256 ? strchr(optstring, optopt) : NULL;
    if (optopt == 0) { /* unknown long option */
        fprintf(stderr, "%s: unknown option '%s' (see --help)\n", prog, arg);
    } else if (optopt >= 256 || (sp && sp[1] == ':')) { /* known, its value missing */
        if (strncmp(arg, "--", 2) == 0) {
            fprintf(stderr, "%s: option '%s' needs a value (see --help)\n", prog, arg);
        } else {
            fprintf(stderr, "%s: option '-%c' needs a value (see --help)\n", prog, optopt);
        }
    } else {
        fprintf(stderr, "%s: unknown option '-%c' (see --help)\n", prog, optopt);
    }
    return 2;
}

int hal_cli_list_add(hal_cli_list_t *l, const char *v)
{
    if (l->n >= HAL_CLI_LIST_MAX) {
        return -1;
    }
    l->v[l->n++] = v;
    return 0;
}

int hal_cli_opt_no_operands(const char *prog, int argc, char *const argv[], int first)
{
    if (first < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n", prog, argv[first]);
        return 2;
    }
    return 0;
}

int hal_cli_opt_bad(const char *prog, const char *opt, const char *value, const char *what)
{
    fprintf(stderr, "%s: %s: '%s' %s\n", prog, opt, value, what);
    return 2;
}

int hal_cli_opt_too_many(const char *prog, const char *opt)
{
    fprintf(stderr, "%s: too many %s (at most %d)\n", prog, opt, HAL_CLI_LIST_MAX);
    return 2;
}

int hal_cli_write_file(const char *path, void (*fn)(FILE *fp, void *ctx), void *ctx)
{
    FILE *fp = hal_cli_open_out(path);
    if (!fp) {
        return -1;
    }
    fn(fp, ctx);
    int bad = fflush(fp) != 0 || ferror(fp);
    int e = errno;
    if (hal_cli_close_out(fp) != 0) {
        bad = 1;
        e = errno;
    }
    if (bad) {
        errno = e ? e : EIO;
        return -1;
    }
    return 0;
}

char *hal_cli_ini_read_line(char *str, int num, void *stream)
{
    hal_cli_ini_reader_t *r = stream;
    if (r->at_start) {
        r->line++;
    }
    char *s = fgets(str, num, r->f);
    r->at_start = s == NULL || strchr(s, '\n') != NULL;
    return s;
}
