/* hal/cli.h, the option table: getopt_long driven by one table per program. */
#define _GNU_SOURCE
#include "hal/cli.h"

#include <float.h>
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define KEY_LONG 256 /* getopt_long's value of a long-only option: KEY_LONG + its index */

/* "--name" or "-k", as the messages name the option */
static const char *opt_label(const hal_cli_opt_t *o, char *buf, size_t cap)
{
    if (o->name) {
        snprintf(buf, cap, "--%s", o->name);
    } else {
        snprintf(buf, cap, "-%c", o->key);
    }
    return buf;
}

static int takes_value(hal_cli_kind_t k)
{
    return k != HAL_OPT_FLAG && k != HAL_OPT_CALL0;
}

static int bad_number(const char *prog, const char *lab, const char *v, const char *kind, double lo,
                      double hi)
{
    char what[96];
    snprintf(what, sizeof what, "must be %s %.15g..%.15g", kind, lo, hi);
    return hal_cli_opt_bad(prog, lab, v, what);
}

/* a finite number in [lo, hi]; 0 or -1 */
static int parse_num(const char *v, double lo, double hi, double *out)
{
    char *end;
    double x = strtod(v, &end);
    if (end == v || *end || !isfinite(x) || x < lo || x > hi) {
        return -1;
    }
    *out = x;
    return 0;
}

/* stores one option's value; 0, 1 done, 2 bad (printed) */
static int store(const char *prog, const hal_cli_opt_t *o, void *ctx, const char *v)
{
    char lab[64];
    long l;
    opt_label(o, lab, sizeof lab);
    switch (o->kind) {
    case HAL_OPT_FLAG:
        *(int *)o->dst = 1;
        return 0;
    case HAL_OPT_STR:
        *(const char **)o->dst = v;
        return 0;
    case HAL_OPT_LONG:
    case HAL_OPT_INT:
        if (hal_cli_parse_long(v, (long)o->lo, (long)o->hi, &l) != 0) {
            return bad_number(prog, lab, v, "an integer", o->lo, o->hi);
        }
        if (o->kind == HAL_OPT_LONG) {
            *(long *)o->dst = l;
        } else {
            *(int *)o->dst = (int)l;
        }
        return 0;
    case HAL_OPT_U64:
        return hal_cli_parse_u64(v, o->dst) == 0 ? 0
                                                 : hal_cli_opt_bad(prog, lab, v, "is not a count");
    case HAL_OPT_NUM:
        return parse_num(v, o->lo, o->hi, o->dst) == 0
                   ? 0
                   : bad_number(prog, lab, v, "a number", o->lo, o->hi);
    case HAL_OPT_POS:
        if (hal_cli_parse_positive(v, o->hi, o->dst) == 0) {
            return 0;
        }
        if (o->hi >= DBL_MAX) {
            return hal_cli_opt_bad(prog, lab, v, "must be a number > 0");
        }
        char what[64];
        snprintf(what, sizeof what, "must be a number > 0 and <= %.15g", o->hi);
        return hal_cli_opt_bad(prog, lab, v, what);
    case HAL_OPT_LIST:
        return hal_cli_list_add(o->dst, v) == 0 ? 0 : hal_cli_opt_too_many(prog, lab);
    default: /* HAL_OPT_CALL, HAL_OPT_CALL0 */
        return o->fn(ctx, v);
    }
}

int hal_cli_getopt(const char *prog, const hal_cli_opt_t *t, size_t n, unsigned flags, void *ctx,
                   void (*usage)(FILE *o), int argc, char **argv, int *first_operand)
{
    static struct option lo[HAL_CLI_OPTS_MAX + 2];
    static char shorts[3 * HAL_CLI_OPTS_MAX + 4];
    size_t nl = 0, ns = 0;
    if (n > HAL_CLI_OPTS_MAX) {
        fprintf(stderr, "%s: too many options in the table\n", prog);
        return 2;
    }
    if (flags & HAL_CLI_IN_ORDER) {
        shorts[ns++] = '+';
    }
    for (size_t i = 0; i < n; i++) {
        const int has = takes_value(t[i].kind);
        if (t[i].key) {
            shorts[ns++] = t[i].key;
            if (has) {
                shorts[ns++] = ':';
            }
        }
        if (t[i].name) {
            lo[nl++] = (struct option){t[i].name, has ? required_argument : no_argument, 0,
                                       t[i].key ? t[i].key : KEY_LONG + (int)i};
        }
    }
    memcpy(shorts + ns, "h", 2);
    lo[nl++] = (struct option){"help", no_argument, 0, 'h'};
    lo[nl] = (struct option){0, 0, 0, 0};
    int c;
    opterr = 0; /* hal_cli_bad_option words the message */
    while ((c = getopt_long(argc, argv, shorts, lo, NULL)) != -1) {
        if (c == 'h') {
            usage(stdout);
            return 1;
        }
        const hal_cli_opt_t *o = NULL;
        for (size_t i = 0; i < n && !o; i++) {
            o = (c >= KEY_LONG ? (size_t)(c - KEY_LONG) == i : t[i].key == c) ? &t[i] : NULL;
        }
        if (!o) {
            return hal_cli_bad_option(prog, shorts, argc, argv);
        }
        int r = store(prog, o, ctx, takes_value(o->kind) ? optarg : NULL);
        if (r != 0) {
            return r;
        }
    }
    if (!(flags & HAL_CLI_OPERANDS)) {
        return hal_cli_opt_no_operands(prog, argc, argv, optind);
    }
    *first_operand = optind;
    return 0;
}
