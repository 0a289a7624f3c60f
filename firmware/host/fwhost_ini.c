/* Controller parameters <-> INI (inih); see fwhost_ini.h. */
#define _POSIX_C_SOURCE 200809L
#include "fwhost_ini.h"

#include "fwhost.h"

#include "vp/canlog.h"

#include <errno.h>
#include <ini.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#define MAX_KEYS 128

/* inih's line reader, counting lines (Debian's inih passes no line number to the handler) */
typedef struct {
    FILE *f;
    int line;      /* the line being read, 1-based */
    bool at_start; /* the next read starts a new line */
    int long_line; /* the first line longer than inih's buffer, 0: none */
    int max_len;   /* that buffer's length */
} reader_t;

static char *read_line(char *str, int num, void *stream)
{
    reader_t *r = stream;
    if (r->at_start) {
        r->line++;
    }
    char *s = fgets(str, num, r->f);
    r->at_start = s == NULL || strchr(s, '\n') != NULL || feof(r->f);
    if (!r->at_start) {
        /* longer than the buffer: inih would take the rest as a line of its own */
        if (r->long_line == 0) {
            r->long_line = r->line;
            r->max_len = num - 2;
        }
        int c;
        while ((c = fgetc(r->f)) != EOF && c != '\n') {
        }
        r->at_start = true;
    }
    return s;
}

typedef struct {
    char kv[MAX_KEYS][160];
    int kv_line[MAX_KEYS];
    int n;
    const reader_t *rd;
    char e[200]; /* first error of the handler ... */
    int e_line;  /* ... and its line */
} load_t;

static void quote(char *out, size_t cap, const char *s)
{
    vp_canlog_quote(out, cap, s, strlen(s));
}

static int on_key(void *user, const char *section, const char *name, const char *value)
{
    load_t *l = user;
    if (l->e[0]) {
        return 0; /* inih goes on after an error: keep the first message, take no more keys */
    }
    l->e_line = l->rd->line;
    if (strcmp(section, "fw") != 0) {
        char qn[64], qs[64];
        quote(qn, sizeof qn, name);
        quote(qs, sizeof qs, section);
        snprintf(l->e, sizeof l->e, "key '%s' outside the [fw] section (section '%s')", qn, qs);
        return 0;
    }
    if (l->n >= MAX_KEYS) {
        snprintf(l->e, sizeof l->e, "more than %d keys", MAX_KEYS);
        return 0;
    }
    size_t len = strlen(name);
    for (int i = 0; i < l->n; i++) {
        if (strncmp(l->kv[i], name, len) == 0 && l->kv[i][len] == '=') {
            char qn[64];
            quote(qn, sizeof qn, name);
            snprintf(l->e, sizeof l->e, "'%s' given twice", qn);
            return 0;
        }
    }
    if ((size_t)snprintf(l->kv[l->n], sizeof l->kv[0], "%s=%s", name, value) >= sizeof l->kv[0]) {
        char qn[64];
        quote(qn, sizeof qn, name);
        snprintf(l->e, sizeof l->e, "'%s': value too long", qn);
        return 0;
    }
    l->kv_line[l->n] = l->rd->line;
    l->n++;
    return 1;
}

/* the text of line n of path (no newline), "" when there is none */
static void line_text(const char *path, int n, char *buf, size_t len)
{
    buf[0] = '\0';
    FILE *f = fopen(path, "r");
    for (int ln = 1; f && ln <= n && fgets(buf, (int)len, f); ln++) {
    }
    if (f) {
        fclose(f);
    }
    buf[strcspn(buf, "\r\n")] = '\0';
}

/* inih stopped at line `ln`: what is wrong there, in words */
static void syntax_message(const char *path, int ln, const load_t *l, char *err, size_t errlen)
{
    char text[256], quoted[96];
    line_text(path, ln, text, sizeof text);
    const char *s = text + strspn(text, " \t");
    vp_canlog_quote(quoted, sizeof quoted, s, strlen(s));
    if (l->e[0] && l->e_line == ln) {
        snprintf(err, errlen, "%s:%d: %s", path, ln, l->e);
    } else if (s[0] == '[' && strchr(s, ']') == NULL) {
        snprintf(err, errlen, "%s:%d: section header without ']': %s", path, ln, quoted);
    } else {
        snprintf(err, errlen, "%s:%d: not '[section]' nor 'NAME = VALUE': %s", path, ln, quoted);
    }
}

int fwhost_params_load_ini(vp_fw_params_t *p, const char *path, char *err, size_t errlen)
{
    static load_t l; /* large: not on the stack */
    memset(&l, 0, sizeof l);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        snprintf(err, errlen, "%s: is a directory, not an INI file", path);
        return -1;
    }
    reader_t rd = {f, 0, true, 0, 0};
    l.rd = &rd;
    int rc = ini_parse_stream(read_line, &rd, on_key, &l);
    const int rd_err = ferror(f);
    fclose(f);
    if (rd_err) {
        snprintf(err, errlen, "%s: read error", path);
        return -1;
    }
    if (rd.long_line != 0 && (rc == 0 || rd.long_line <= rc)) {
        snprintf(err, errlen, "%s:%d: line longer than %d characters (the INI reader's limit)",
                 path, rd.long_line, rd.max_len);
        return -1;
    }
    if (rc != 0) {
        /* inih returns the first line with an error: a syntax error there, or the key the
         * handler refused (its message, kept from the first refusal) */
        syntax_message(path, rc, &l, err, errlen);
        return -1;
    }
    /* every value with its type and range check, then the whole set once for consistency
     * (values that are valid only together load in any order) */
    vp_fw_params_t np = *p;
    for (int i = 0; i < l.n; i++) {
        char name[FWHOST_NAME_MAX], msg[256];
        uint16_t index;
        float v;
        if (fwhost_param_parse_kv(l.kv[i], name, &index, &v, msg, sizeof msg) != 0) {
            snprintf(err, errlen, "%s:%d: %s", path, l.kv_line[i], msg);
            return -1;
        }
        uint32_t ab = vp_fw_param_set(&np, index, v);
        if (ab != 0) {
            snprintf(err, errlen, "%s:%d: %s = %g refused: %s (SDO abort 0x%08X)", path,
                     l.kv_line[i], name, (double)v, fwhost_sdo_abort_str(ab), (unsigned)ab);
            return -1;
        }
    }
    const char *bad = NULL;
    if (vp_fw_params_check(&np, &bad) != 0) {
        snprintf(err, errlen, "%s: the parameters are inconsistent: check fails on %s", path,
                 bad ? bad : "?");
        for (int i = 0; bad && i < l.n; i++) {
            size_t len = strlen(bad);
            if (strncmp(l.kv[i], bad, len) == 0 && l.kv[i][len] == '=') {
                snprintf(err, errlen, "%s:%d: %s: inconsistent with the other parameters", path,
                         l.kv_line[i], bad);
                break;
            }
        }
        return -1;
    }
    *p = np;
    return 0;
}

/* text, then tail (not broken), as '; ' comment lines of at most 100 columns, broken at spaces
 * (an INI reader has a line limit: inih's is 200) */
static void print_comment(FILE *f, const char *text, const char *tail)
{
    const size_t width = 98; /* after "; " */
    const size_t tl = strlen(tail);
    const char *s = text;
    for (;;) {
        size_t n = strlen(s);
        if (n + 1 + tl <= width) {
            fprintf(f, "; %s%s%s\n", s, n ? " " : "", tail);
            return;
        }
        if (n > width) {
            n = width;
            while (n > 0 && s[n] != ' ') {
                n--;
            }
            if (n == 0) {
                n = width; /* one word longer than a line */
            }
        }
        fprintf(f, "; %.*s\n", (int)n, s);
        s += n;
        while (*s == ' ') {
            s++;
        }
    }
}

void fwhost_params_print_ini(const vp_fw_params_t *p, FILE *f)
{
    fprintf(f,
            "; vibrophase controller parameters (vp-fw --config): each key with its meaning,\n"
            "; [unit, range, default, access] from the controller's table (vp-fw --list-params).\n"
            "; Also writable at run time over SDO (vpctl set).\n"
            "[fw]\n");
    if (vp_fw_params_check(p, NULL) != 0) {
        fprintf(f, "; (parameters inconsistent)\n");
        return;
    }
    for (size_t i = 0; vp_fw_obj_info(i); i++) {
        const vp_fw_obj_info_t *o = vp_fw_obj_info(i);
        float v;
        if ((o->flags & VP_FW_OBJ_RO) || vp_fw_param_get(p, o->index, &v) != 0) {
            continue;
        }
        char d[FWHOST_NUM_MAX], lo[FWHOST_NUM_MAX], hi[FWHOST_NUM_MAX], c[160];
        snprintf(c, sizeof c, "[%s%s%s .. %s, default %s, %s]", o->unit, o->unit[0] ? ", " : "",
                 fwhost_num_str(o->min, lo), fwhost_num_str(o->max, hi), fwhost_num_str(o->def, d),
                 fwhost_obj_access_str(o));
        print_comment(f, o->help, c);
        fprintf(f, "%-20s = %.9g\n", o->name, (double)v);
    }
}
