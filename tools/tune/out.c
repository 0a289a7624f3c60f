/* vp-tune: CSV rows (written, read back for resume and merge), robust costs, JSON summary. */
#define _GNU_SOURCE
#include "tune.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void tune_csv_header(const tune_scen_t *s, FILE *o)
{
    fprintf(o, "id,cand,fam,seed");
    for (int i = 0; i < s->nvary; i++) {
        fprintf(o, ",%s", s->vary[i].key);
    }
    for (int i = 0; i < s->ngain; i++) {
        fprintf(o, ",%s", s->gain[i].name);
    }
    fprintf(o, ",status");
    for (int i = 0; i < FOM_N; i++) {
        fprintf(o, ",%s", tune_fom_names[i]);
    }
    fprintf(o, "\n");
}

void tune_csv_row(const tune_scen_t *s, const tune_cands_t *c, long id, const tune_res_t *r,
                  FILE *o)
{
    int nfam = tune_nfam(s), k = (int)(id / nfam), fam = (int)(id % nfam);
    vp_params_t p;
    uint64_t seed;
    double vals[TUNE_MAX_VARY];
    tune_fam_plant(s, fam, &p, &seed, vals);
    fprintf(o, "%ld,%d,%d,%llu", id, k, fam, (unsigned long long)seed);
    for (int i = 0; i < s->nvary; i++) {
        fprintf(o, ",%.9g", vals[i]);
    }
    for (int i = 0; i < s->ngain; i++) {
        fprintf(o, ",%.9g", c->x[(size_t)k * (size_t)s->ngain + (size_t)i]);
    }
    if (r->state == 2) {
        fprintf(o, ",refused:%s", c->bad[k][0] ? c->bad[k] : "setup");
        for (int i = 0; i < FOM_N; i++) {
            fprintf(o, ",");
        }
    } else {
        fprintf(o, ",ok");
        for (int i = 0; i < FOM_N; i++) {
            fprintf(o, ",%.9g", r->fom[i]);
        }
    }
    fprintf(o, "\n");
}

static int row_parse(const tune_scen_t *s, tune_res_t *res, long nruns, char *line, char *err,
                     size_t errlen, const char *path, int ln)
{
    char *f[4 + TUNE_MAX_VARY + TUNE_MAX_GAINS + 1 + FOM_N + 1] = {0};
    int nf = 1, want = 4 + s->nvary + s->ngain + 1 + FOM_N;
    line[strcspn(line, "\r\n")] = 0;
    f[0] = line;
    for (char *q = strchr(line, ','); q && nf < (int)(sizeof f / sizeof f[0]);
         q = strchr(q + 1, ',')) {
        *q = 0;
        f[nf++] = q + 1;
    }
    char *end;
    long id = strtol(f[0], &end, 10);
    if (nf != want || *end || id < 0 || id >= nruns) {
        snprintf(err, errlen, "%s:%d: not a row of this scenario's run set", path, ln);
        return -1;
    }
    tune_res_t *r = &res[id];
    const char *st = f[4 + s->nvary + s->ngain];
    if (st && strncmp(st, "refused", 7) == 0) {
        r->state = 2;
        return 0;
    }
    for (int i = 0; i < FOM_N; i++) {
        const char *fld = f[want - FOM_N + i];
        r->fom[i] = fld ? strtod(fld, &end) : 0;
        if (!fld || *end || end == fld) {
            snprintf(err, errlen, "%s:%d: field %s is not a number", path, ln, tune_fom_names[i]);
            return -1;
        }
    }
    r->state = 1;
    return 0;
}

int tune_csv_read(const tune_scen_t *s, tune_cands_t *c, tune_res_t *res, long nruns,
                  const char *path, char *err, size_t errlen)
{
    (void)c;
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open", path);
        return -1;
    }
    char want[4096], line[4096];
    FILE *m = fmemopen(want, sizeof want, "w");
    tune_csv_header(s, m);
    fclose(m);
    int ln = 1, rc = 0;
    if (!fgets(line, sizeof line, f) || strcmp(line, want) != 0) {
        snprintf(err, errlen, "%s:1: header does not match this scenario", path);
        rc = -1;
    }
    while (rc == 0 && fgets(line, sizeof line, f)) {
        ln++;
        rc = row_parse(s, res, nruns, line, err, errlen, path, ln);
    }
    fclose(f);
    return rc;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

double tune_robust(const tune_scen_t *s, const tune_res_t *res, int k, int fom)
{
    int nfam = tune_nfam(s);
    static double v[100000];
    for (int i = 0; i < nfam; i++) {
        const tune_res_t *r = &res[(long)k * nfam + i];
        if (r->state == 2) {
            return INFINITY;
        }
        if (r->state != 1) {
            return NAN;
        }
        v[i] = r->fom[fom];
    }
    qsort(v, (size_t)nfam, sizeof v[0], cmp_d);
    int idx = (int)ceil(s->robust / 100.0 * nfam) - 1;
    return v[idx < 0 ? 0 : idx >= nfam ? nfam - 1 : idx];
}

int tune_best(const tune_scen_t *s, const tune_cands_t *c, const tune_res_t *res)
{
    int best = -1;
    double bc = INFINITY;
    for (int k = 0; k < c->ncand; k++) {
        double v = tune_robust(s, res, k, FOM_COST);
        if (isfinite(v) && v < bc) {
            bc = v;
            best = k;
        }
    }
    return best;
}

static void json_num(FILE *o, double v)
{
    if (isfinite(v)) {
        fprintf(o, "%.9g", v);
    } else {
        fprintf(o, "null");
    }
}

static void json_cand(const tune_scen_t *s, const tune_cands_t *c, const tune_res_t *res, int k,
                      FILE *o)
{
    fprintf(o, "{\"cand\":%d,\"gains\":{", k);
    for (int i = 0; i < s->ngain; i++) {
        fprintf(o, "%s\"%s\":", i ? "," : "", s->gain[i].name);
        json_num(o, c->x[(size_t)k * (size_t)s->ngain + (size_t)i]);
    }
    fprintf(o, "},\"status\":\"%s%s\"", c->bad[k][0] ? "refused:" : "ok", c->bad[k]);
    for (int i = 0; i < FOM_N; i++) {
        fprintf(o, ",\"%s\":", tune_fom_names[i]);
        json_num(o, c->bad[k][0] ? NAN : tune_robust(s, res, k, i));
    }
    fprintf(o, "}");
}

void tune_json(const tune_scen_t *s, const tune_cands_t *c, const tune_res_t *res, FILE *o)
{
    int nfam = tune_nfam(s), best = tune_best(s, c, res), refused = 0;
    long done = 0;
    for (int k = 0; k < c->ncand; k++) {
        refused += c->bad[k][0] != 0;
        for (int i = 0; i < nfam; i++) {
            done += res[(long)k * nfam + i].state != 0;
        }
    }
    fprintf(o, "{\"tool\":\"vp-tune\",\"runs\":%ld,\"runs_done\":%ld,\"family\":%d,",
            (long)c->ncand * nfam, done, nfam);
    fprintf(o, "\"candidates\":%d,\"refused\":%d,\"duration_s\":%.9g,", c->ncand, refused,
            s->duration);
    if (s->robust >= 100) {
        fprintf(o, "\"robust\":\"max\",");
    } else {
        fprintf(o, "\"robust\":\"p%g\",", s->robust);
    }
    fprintf(o, "\"defaults\":");
    json_cand(s, c, res, 0, o);
    fprintf(o, ",\n\"best\":");
    if (best >= 0) {
        json_cand(s, c, res, best, o);
    } else {
        fprintf(o, "null");
    }
    fprintf(o, ",\n\"per_candidate\":[\n");
    for (int k = 0; k < c->ncand; k++) {
        json_cand(s, c, res, k, o);
        fprintf(o, "%s\n", k + 1 < c->ncand ? "," : "");
    }
    fprintf(o, "]}\n");
}
