#include "params_load.h"
#include "params_text.h"

#include <ini.h>
#include <stdio.h>
#include <string.h>

typedef struct {
    vp_params_t *p;
    char e[256];     /* first error (without file and line) */
    const char *own; /* a program's own section, or NULL */
    vp_ini_section_fn fn;
    void *user;
} ini_ctx_t;

static int on_kv(void *user, const char *section, const char *name, const char *value)
{
    ini_ctx_t *c = user;
    char key[96];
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

int vp_params_load_ini_ex(vp_params_t *p, const char *path, const char *section,
                          vp_ini_section_fn fn, void *user, char *err, size_t errlen)
{
    ini_ctx_t c = {p, "", fn ? section : NULL, fn, user};
    int r = ini_parse(path, on_kv, &c);
    if (r == -1) {
        snprintf(err, errlen, "%s: cannot open", path);
        return -1;
    }
    if (r != 0) { /* inih: the first line whose handler failed, or a syntax error */
        snprintf(err, errlen, "%s:%d: %s", path, r, c.e[0] ? c.e : "syntax error");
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
        snprintf(err, errlen, "'%s': expected KEY=VALUE", kv);
        return -1;
    }
    memcpy(key, kv, (size_t)(eq - kv));
    key[eq - kv] = '\0';
    return vp_params_set(p, key, eq + 1, err, errlen);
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
    return vp_params_validate(p, err, errlen);
}
