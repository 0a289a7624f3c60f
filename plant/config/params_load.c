#define _POSIX_C_SOURCE 200809L
#include "params_load.h"
#include "hal/cli.h"
#include "params_text.h"

#include <errno.h>
#include <ini.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

/* a message made printable in place: bytes outside 0x20..0x7e (binary input quoted in it)
 * become \xNN, cut to fit */
void vp_params_msg_printable(char *msg, size_t cap)
{
    char out[512];
    size_t o = 0;
    for (const unsigned char *s = (const unsigned char *)msg; *s && o + 5 < sizeof out; s++) {
        if (*s >= 0x20 && *s < 0x7f) {
            out[o++] = (char)*s;
        } else {
            o += (size_t)snprintf(out + o, sizeof out - o, "\\x%02X", *s);
        }
    }
    out[o] = '\0';
    snprintf(msg, cap, "%s", out);
}

typedef struct {
    vp_params_t *p;
    char e[256];     /* first error (without file and line) */
    const char *own; /* a program's own section, or NULL */
    vp_ini_section_fn fn;
    void *user;
    const hal_cli_ini_reader_t *rd;
    int e_line; /* the line of the first error */
} ini_ctx_t;

static int on_kv(void *user, const char *section, const char *name, const char *value)
{
    ini_ctx_t *c = user;
    char key[96];
    if (c->e[0]) {
        return 0; /* inih goes on after an error: keep the first message */
    }
    c->e_line = c->rd->line;
    if (section && c->own && strcmp(section, c->own) == 0) {
        return c->fn(c->user, name, value, c->e, sizeof c->e) == 0;
    }
    /* [plant]/[machine] (or none) hold the bare keys, [sim] holds vp-sim's run options (not
     * plant parameters), any other section is a key prefix */
    if (section && strcmp(section, "sim") == 0) {
        return 1;
    }
    if (section && section[0] && strcmp(section, "plant") != 0 && strcmp(section, "machine") != 0) {
        snprintf(key, sizeof key, "%s.%s", section, name);
    } else {
        snprintf(key, sizeof key, "%s", name);
    }
    return vp_params_set(c->p, key, value, c->e, sizeof c->e) == 0;
}

/* inih stopped at line ln of path: the handler's message for that line, or the syntax error in
 * words */
static void syntax_message(const char *path, int ln, const ini_ctx_t *c, char *err, size_t errlen)
{
    char text[256] = "";
    FILE *f = fopen(path, "r");
    for (int i = 1; f && i <= ln && fgets(text, (int)sizeof text, f); i++) {
    }
    if (f) {
        fclose(f);
    }
    text[strcspn(text, "\r\n")] = '\0';
    const char *t = text + strspn(text, " \t");
    if (c->e[0] && c->e_line == ln) {
        snprintf(err, errlen, "%s:%d: %s", path, ln, c->e);
    } else if (t[0] == '[' && strchr(t, ']') == NULL) {
        snprintf(err, errlen, "%s:%d: section header without ']': %.80s", path, ln, t);
    } else {
        snprintf(err, errlen, "%s:%d: syntax error: not '[section]' nor 'key = value': %.80s", path,
                 ln, t);
    }
    vp_params_msg_printable(err, errlen);
}

int vp_params_load_ini_ex(vp_params_t *p, const char *path, const char *section,
                          vp_ini_section_fn fn, void *user, char *err, size_t errlen)
{
    ini_ctx_t c = {p, "", fn ? section : NULL, fn, user, NULL, 0};
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        vp_params_msg_printable(err, errlen);
        return -1;
    }
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        snprintf(err, errlen, "%s: is a directory, not an INI file", path);
        vp_params_msg_printable(err, errlen);
        return -1;
    }
    hal_cli_ini_reader_t rd = {f, 0, 1};
    c.rd = &rd;
    int r = ini_parse_stream(hal_cli_ini_read_line, &rd, on_kv, &c);
    const int rd_err = ferror(f);
    fclose(f);
    if (rd_err) {
        snprintf(err, errlen, "%s: read error", path);
        vp_params_msg_printable(err, errlen);
        return -1;
    }
    if (r != 0) { /* inih: the first line whose handler failed, or a syntax error */
        syntax_message(path, r, &c, err, errlen);
        return -1;
    }
    return 0;
}

int vp_params_load_ini(vp_params_t *p, const char *path, char *err, size_t errlen)
{
    return vp_params_load_ini_ex(p, path, NULL, NULL, NULL, err, errlen);
}

int vp_params_set_kv(vp_params_t *p, const char *kv, char *err, size_t errlen)
{
    const char *eq = strchr(kv, '=');
    char key[96];
    if (!eq || eq == kv || (size_t)(eq - kv) >= sizeof key) {
        snprintf(err, errlen, "'%.100s': expected KEY=VALUE", kv);
        vp_params_msg_printable(err, errlen);
        return -1;
    }
    memcpy(key, kv, (size_t)(eq - kv));
    key[eq - kv] = '\0';
    if (vp_params_set(p, key, eq + 1, err, errlen) != 0) {
        vp_params_msg_printable(err, errlen);
        return -1;
    }
    return 0;
}

int vp_params_build(vp_params_t *p, const char *preset, const char *config, const char *const *sets,
                    int nsets, char *err, size_t errlen)
{
    if (preset && vp_params_preset(p, preset) != 0) {
        snprintf(err, errlen, "unknown preset '%s' (see --help for the list)", preset);
        return -1;
    }
    if (config && vp_params_load_ini(p, config, err, errlen) != 0) {
        return -1;
    }
    for (int i = 0; i < nsets; i++) {
        if (vp_params_set_kv(p, sets[i], err, errlen) != 0) {
            return -1;
        }
    }
    if (vp_params_validate(p, err, errlen) != 0) {
        vp_params_msg_printable(err, errlen);
        return -1;
    }
    return 0;
}

int vp_params_build_node(vp_params_t *p, const char *prog, const char *preset, const char *config,
                         const char *const *sets, int nsets)
{
    char err[256];
    vp_params_default(p);
    p->drive_mode = VP_DRIVE_TORQUE;
    if (vp_params_build(p, preset, config, sets, nsets, err, sizeof err) != 0) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return -1;
    }
    return 0;
}
