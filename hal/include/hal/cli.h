/*
 * HAL seam: the command line of the host programs (vp-plant, vp-fw, vp-loop,
 * vpctl). Stop on SIGINT/SIGTERM, output files where "-" is stdout, and the
 * checks of numeric option values. Nothing here prints, except the hal_cli_opt_*
 * helpers, which word the standard messages of a bad command line the one way
 * every program does ("PROG: ..." on stderr, exit status 2).
 */
#ifndef HAL_CLI_H
#define HAL_CLI_H

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* from now on SIGINT and SIGTERM request a stop (the handler stays installed,
 * SA_RESTART; a wait in ppoll, as in hal_can_recv, still returns -EINTR) */
void hal_cli_catch_stop_signals(void);
/* 1 once a stop was requested, by a signal or by hal_cli_request_stop */
int hal_cli_stop_requested(void);
/* requests a stop as a signal would (e.g. after a fatal receive error) */
void hal_cli_request_stop(void);

/* path "-" is stdout, anything else is opened for writing ("w");
 * NULL with errno set if fopen fails */
FILE *hal_cli_open_out(const char *path);
/* closes what hal_cli_open_out returned (stdout and NULL are left alone);
 * 0, or EOF as fclose returns it */
int hal_cli_close_out(FILE *fp);

/* The whole of s as strtol/strtoull/strtod read it; an empty string or a leading
 * blank is rejected. 0 with *out set, or -1 (*out untouched). */
/* a base-10 integer in [lo, hi] */
int hal_cli_parse_long(const char *s, long lo, long hi, long *out);
/* a base-10 count: no sign, fits in 64 bits (0 is accepted) */
int hal_cli_parse_u64(const char *s, uint64_t *out);
/* a finite number > 0 and <= max (DBL_MAX: any finite positive number) */
int hal_cli_parse_positive(const char *s, double max, double *out);

/* getopt_long answered '?' or ':' (set opterr = 0 before parsing so that getopt
 * itself prints nothing): one line on stderr, "PROG: unknown option '--x' (see
 * --help)" or "PROG: option '-n' needs a value (see --help)", from optind and
 * optopt; returns 2, the exit status of a usage error. The one exception to
 * "nothing here prints": every program words this line the same way. */
int hal_cli_bad_option(const char *prog, const char *optstring, int argc, char *const argv[]);

/* a repeatable option's values (--set KEY=VALUE ...), in command-line order */
#define HAL_CLI_LIST_MAX 128
typedef struct {
    const char *v[HAL_CLI_LIST_MAX];
    int n;
} hal_cli_list_t;
/* 0 added, -1 full */
int hal_cli_list_add(hal_cli_list_t *l, const char *v);

/* The ends of a getopt loop. After it: 0 when no operand is left, else 2 with
 * "PROG: unexpected argument 'X'" on stderr. */
int hal_cli_opt_no_operands(const char *prog, int argc, char *const argv[], int first);
/* "PROG: OPT: 'VALUE' WHAT" on stderr (e.g. WHAT = "must be an integer 1..3600000"); returns 2 */
int hal_cli_opt_bad(const char *prog, const char *opt, const char *value, const char *what);
/* a repeatable option that is full: "PROG: too many OPT (at most 128)" on stderr; returns 2 */
int hal_cli_opt_too_many(const char *prog, const char *opt);

/* writes a file with fn (path "-": stdout): opened, written, closed in one call;
 * 0, or -1 with errno set (open or write failed) */
int hal_cli_write_file(const char *path, void (*fn)(FILE *fp, void *ctx), void *ctx);

/* A line-counting reader for inih's ini_parse_stream (Debian's inih passes no line number to
 * the handler): hal_cli_ini_reader_t rd = {fp, 0, 1}; ini_parse_stream(hal_cli_ini_read_line,
 * &rd, handler, user); while a key is handled, rd.line is its line (1-based). */
typedef struct {
    FILE *f;
    int line;     /* the line being read */
    int at_start; /* the next read starts a new line */
} hal_cli_ini_reader_t;
char *hal_cli_ini_read_line(char *str, int num, void *stream);

/* ---- a program's options as one table (hal_cli_getopt) ----
 * Each entry names a long option (and a short letter, or 0), what its value is and where it
 * goes; hal_cli_getopt builds getopt_long's tables from it, stores and checks every value,
 * words every message and answers -h/--help. One table per program, no switch. */
typedef enum {
    HAL_OPT_FLAG, /* int *dst = 1, no value */
    HAL_OPT_STR,  /* const char **dst = the value */
    HAL_OPT_LONG, /* long *dst: an integer in [lo, hi] */
    HAL_OPT_INT,  /* int *dst: an integer in [lo, hi] */
    HAL_OPT_U64,  /* uint64_t *dst: a count */
    HAL_OPT_NUM,  /* double *dst: a finite number in [lo, hi] */
    HAL_OPT_POS,  /* double *dst: a finite number > 0 and <= hi */
    HAL_OPT_LIST, /* hal_cli_list_t *dst: appended (a repeatable option) */
    HAL_OPT_CALL, /* fn(ctx, value): 0 taken, 1 done (exit 0), 2 bad (fn printed why) */
    HAL_OPT_CALL0 /* as HAL_OPT_CALL without a value (fn gets NULL) */
} hal_cli_kind_t;

typedef struct {
    const char *name; /* long name without "--" (NULL: short only) */
    char key;         /* short option letter, or 0 */
    hal_cli_kind_t kind;
    void *dst;
    double lo, hi;
    int (*fn)(void *ctx, const char *value);
} hal_cli_opt_t;

#define HAL_CLI_OPTS_MAX 48
/* flags of hal_cli_getopt */
#define HAL_CLI_OPERANDS 1u /* operands allowed (*first_operand = their index), else refused */
#define HAL_CLI_IN_ORDER 2u /* stop at the first operand (a command word, as vpctl's) */

/* Parses argv by the table (at most HAL_CLI_OPTS_MAX entries; -h/--help is added: usage(stdout)).
 * Returns 0 go on, 1 done (help printed, or an HAL_OPT_CALL said so: exit 0), 2 bad command line
 * ("PROG: ..." printed). first_operand may be NULL without HAL_CLI_OPERANDS. */
int hal_cli_getopt(const char *prog, const hal_cli_opt_t *t, size_t n, unsigned flags, void *ctx,
                   void (*usage)(FILE *o), int argc, char **argv, int *first_operand);

#ifdef __cplusplus
}
#endif
#endif
