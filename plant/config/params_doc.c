/* The plant parameter table as lists and docs: --list-params, --help, --print-ini and the
 * README's Markdown table, all generated from the one table (vp/params.h). */
#include "params_text.h"

#include <string.h>

#define EVENT_KEY "event.N"
#define EVENT_UNIT "s key value"
#define EVENT_HELP "disturbance N (0..15): at time t apply key = value (\"event\" appends)"

static void default_text(int id, char *buf, size_t len)
{
    vp_params_t d;
    vp_params_default(&d);
    vp_pvalue_t v;
    vp_params_value(&d, id, &v);
    vp_params_format(id, v, buf, len);
}

void vp_params_print_list(FILE *f, const vp_params_t *p)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    for (size_t i = 0; i < n; i++) {
        char v[64], r[128];
        vp_pvalue_t x;
        vp_params_value(p, (int)i, &x);
        vp_params_format((int)i, x, v, sizeof v);
        vp_params_format_range((int)i, r, sizeof r);
        fprintf(f, "%-16s %-14s %-12s %-30s %s\n", t[i].key, v, t[i].unit, r, t[i].help);
    }
    fprintf(f, "%-16s %-14s %-12s %-30s %s\n", EVENT_KEY, "", EVENT_UNIT, "t_s >= 0", EVENT_HELP);
}

void vp_params_print_help(FILE *f)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    for (size_t i = 0; i < n; i++) {
        char r[128];
        vp_params_format_range((int)i, r, sizeof r);
        fprintf(f, "  %-16s [%s] %s (%s)\n", t[i].key, t[i].unit, t[i].help, r);
    }
    fprintf(f, "  %-16s [%s] %s\n", EVENT_KEY, EVENT_UNIT, EVENT_HELP);
}

void vp_params_print_presets(FILE *f)
{
    size_t n;
    const vp_preset_t *ps = vp_params_presets(&n);
    for (size_t i = 0; i < n; i++) {
        fprintf(f, "  %-18s %s\n", ps[i].name, ps[i].description);
    }
}

void vp_params_print_ini(FILE *f, const vp_params_t *p)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    fprintf(f, "; vibrophase plant parameters (vp-sim --config). SI units unless the key says\n"
               "; otherwise; [section] key = value is the key section.key.\n");
    char cur[32] = "";
    for (int pass = 0; pass < 2; pass++) { /* bare keys first, then the sections */
        for (size_t i = 0; i < n; i++) {
            const char *dot = strchr(t[i].key, '.');
            if ((dot != NULL) != pass) {
                continue;
            }
            char sec[32] = "";
            if (dot) {
                snprintf(sec, sizeof sec, "%.*s", (int)(dot - t[i].key), t[i].key);
            }
            if (strcmp(sec, cur) != 0) {
                fprintf(f, "\n[%s]\n", sec);
                snprintf(cur, sizeof cur, "%s", sec);
            }
            char v[64], r[128];
            vp_pvalue_t x;
            vp_params_value(p, (int)i, &x);
            vp_params_format((int)i, x, v, sizeof v);
            vp_params_format_range((int)i, r, sizeof r);
            fprintf(f, "%-12s = %-14s ; [%s] %s (%s)\n", dot ? dot + 1 : t[i].key, v, t[i].unit,
                    t[i].help, r);
        }
    }
}

void vp_params_print_ini_events(FILE *f, const vp_params_t *p)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    fprintf(f, "\n[event]\n; N = t_s key value   (up to 16), e.g.\n; 0 = 5.0 m1 60\n");
    for (int i = 0; i < p->n_events; i++) {
        const vp_event_t *e = &p->events[i];
        if (e->param >= 0 && (size_t)e->param < n) {
            char v[64];
            vp_params_format(e->param, e->value, v, sizeof v);
            fprintf(f, "%d = %g %s %s\n", i, e->t, t[e->param].key, v);
        }
    }
}

/* text for a Markdown table cell: '|' escaped */
static void md_cell(FILE *f, const char *s)
{
    for (; *s; s++) {
        if (*s == '|') {
            fputc('\\', f);
        }
        fputc(*s, f);
    }
}

void vp_params_print_markdown(FILE *f)
{
    size_t n;
    const vp_param_desc_t *t = vp_params_table(&n);
    fprintf(f, "| key | default | unit | range | meaning |\n|---|---|---|---|---|\n");
    for (size_t i = 0; i < n; i++) {
        char v[64], r[128];
        default_text((int)i, v, sizeof v);
        vp_params_format_range((int)i, r, sizeof r);
        fprintf(f, "| `%s` | %s | %s | %s | ", t[i].key, v, t[i].unit, r);
        md_cell(f, t[i].help);
        fprintf(f, " |\n");
    }
    fprintf(f, "| `%s` | | %s | t_s >= 0 | %s |\n", EVENT_KEY, EVENT_UNIT, EVENT_HELP);
}
