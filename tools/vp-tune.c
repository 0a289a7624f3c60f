/*
 * vp-tune: closed-loop scenario sets in process on every core, figures of merit and a weighted
 * cost, grid / Latin-hypercube sampling and an NLopt search of controller gains, shards that
 * merge byte-identically, a Slurm array script. See tools/README.md, "vp-tune".
 */
#define _GNU_SOURCE
#include "fwhost_ini.h"
#include "hal/cli.h"
#include "tune/tune.h"

#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

typedef struct {
    const char *csv, *json, *ini, *sbatch, *scen;
    int jobs, shard_i, shard_n, resume, merge, quiet;
    char **inputs;
    int ninputs;
} opts_t;

static void usage(FILE *o)
{
    fprintf(o, "usage: vp-tune [options] SCENARIO.ini\n"
               "       vp-tune --merge [-o CSV] [-s JSON] SCENARIO.ini PART.csv...\n"
               "       vp-tune --sbatch FILE --shard-count N [-j CPUS] SCENARIO.ini\n"
               "Closed-loop runs of a scenario set (plant node + controller core in process,\n"
               "lockstep), figures of merit, a weighted cost, grid/LHS sampling and an NLopt\n"
               "search of the [search] gains; robust cost over the plant family.\n\n"
               "  -o, --csv FILE        one row per run (default vp-tune.csv)\n"
               "  -s, --summary FILE    JSON summary (default vp-tune.json)\n"
               "  -i, --ini FILE        the best gains as a controller INI (vp-fw --config)\n"
               "  -j, --jobs N          worker processes (default: the CPUs this process may use)\n"
               "      --shard I/N       only the runs with id mod N = I (not with method nlopt)\n"
               "      --resume          keep the rows of --csv, run only the missing ones\n"
               "      --merge           merge shard CSVs into one CSV + summary, nothing run\n"
               "      --sbatch FILE     write a Slurm job-array script for --shard-count shards\n"
               "      --shard-count N   shards of the --sbatch script\n"
               "  -q, --quiet           no closing line on stderr\n"
               "  -h, --help            this text\n\n"
               "A progress bar with ETA on stderr when it is a terminal. SIGINT: the runs under\n"
               "way finish, finished rows are written, and the resume command is printed.\n"
               "Exit status: 0 ok, 1 I/O error or incomplete merge, 2 bad option or scenario,\n"
               "130 interrupted.\n");
}

static int parse_shard(const char *a, int *i, int *n)
{
    char *e1, *e2;
    long a1 = strtol(a, &e1, 10);
    if (e1 == a || *e1 != '/') {
        return -1;
    }
    long a2 = strtol(e1 + 1, &e2, 10);
    if (e2 == e1 + 1 || *e2 || a2 < 1 || a2 > 4096 || a1 < 0 || a1 >= a2) {
        return -1;
    }
    *i = (int)a1;
    *n = (int)a2;
    return 0;
}

static int parse_opts(int argc, char **argv, opts_t *o)
{
    enum { O_SHARD = 256, O_RESUME, O_MERGE, O_SBATCH, O_SCOUNT };
    static const struct option lo[] = {{"csv", required_argument, 0, 'o'},
                                       {"summary", required_argument, 0, 's'},
                                       {"ini", required_argument, 0, 'i'},
                                       {"jobs", required_argument, 0, 'j'},
                                       {"shard", required_argument, 0, O_SHARD},
                                       {"resume", no_argument, 0, O_RESUME},
                                       {"merge", no_argument, 0, O_MERGE},
                                       {"sbatch", required_argument, 0, O_SBATCH},
                                       {"shard-count", required_argument, 0, O_SCOUNT},
                                       {"quiet", no_argument, 0, 'q'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
    memset(o, 0, sizeof *o);
    o->csv = "vp-tune.csv";
    o->json = "vp-tune.json";
    o->shard_n = 1;
    int c;
    uint64_t v;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "o:s:i:j:qh", lo, NULL)) != -1) {
        switch (c) {
        case 'o':
            o->csv = optarg;
            break;
        case 's':
            o->json = optarg;
            break;
        case 'i':
            o->ini = optarg;
            break;
        case 'j':
        case O_SCOUNT:
            if (hal_cli_parse_u64(optarg, &v) != 0 || v < 1 || v > 4096) {
                fprintf(stderr, "vp-tune: %s: '%s' is not a count 1..4096\n",
                        c == 'j' ? "--jobs" : "--shard-count", optarg);
                return 2;
            }
            *(c == 'j' ? &o->jobs : &o->shard_n) = (int)v;
            break;
        case O_SHARD:
            if (parse_shard(optarg, &o->shard_i, &o->shard_n) != 0) {
                fprintf(stderr, "vp-tune: --shard: '%s' is not I/N with 0 <= I < N\n", optarg);
                return 2;
            }
            break;
        case O_RESUME:
            o->resume = 1;
            break;
        case O_MERGE:
            o->merge = 1;
            break;
        case O_SBATCH:
            o->sbatch = optarg;
            break;
        case 'q':
            o->quiet = 1;
            break;
        case 'h':
            usage(stdout);
            exit(0);
        default:
            return hal_cli_bad_option("vp-tune", "o:s:i:j:qh", argc, argv);
        }
    }
    if (optind >= argc || (!o->merge && optind + 1 != argc) || (o->merge && optind + 2 > argc)) {
        fprintf(stderr, "vp-tune: want one SCENARIO.ini%s (vp-tune --help)\n",
                o->merge ? " and the CSVs to merge" : "");
        return 2;
    }
    o->scen = argv[optind];
    o->inputs = &argv[optind + 1];
    o->ninputs = argc - optind - 1;
    return 0;
}

/* written to FILE.tmp, renamed into place */
static int write_outputs(const tune_scen_t *s, const tune_cands_t *c, const tune_res_t *res,
                         const opts_t *o)
{
    char tmp[PATH_MAX];
    long nfam = tune_nfam(s);
    snprintf(tmp, sizeof tmp, "%s.tmp", o->csv);
    FILE *f = fopen(tmp, "w");
    if (!f) {
        fprintf(stderr, "vp-tune: %s: cannot write\n", tmp);
        return 1;
    }
    tune_csv_header(s, f);
    for (long id = 0; id < (long)c->ncand * nfam; id++) {
        if (res[id].state != 0) {
            tune_csv_row(s, c, id, &res[id], f);
        }
    }
    if (fclose(f) != 0 || rename(tmp, o->csv) != 0) {
        fprintf(stderr, "vp-tune: %s: write failed\n", o->csv);
        return 1;
    }
    snprintf(tmp, sizeof tmp, "%s.tmp", o->json);
    f = fopen(tmp, "w");
    if (!f) {
        fprintf(stderr, "vp-tune: %s: cannot write\n", tmp);
        return 1;
    }
    tune_json(s, c, res, f);
    if (fclose(f) != 0 || rename(tmp, o->json) != 0) {
        fprintf(stderr, "vp-tune: %s: write failed\n", o->json);
        return 1;
    }
    return 0;
}

static int write_ini(const tune_scen_t *s, const tune_cands_t *c, const tune_res_t *res, int best,
                     const char *path)
{
    vp_fw_params_t p;
    const char *bad;
    FILE *f = fopen(path, "w");
    if (!f || best < 0 || tune_cand_params(s, &c->x[(size_t)best * (size_t)s->ngain], &p, &bad)) {
        fprintf(stderr, "vp-tune: %s: %s\n", path, f ? "no candidate to write" : "cannot write");
        if (f) {
            fclose(f);
        }
        return 1;
    }
    fprintf(f, "; vp-tune: best of %d candidates for %s (robust %s over %d plant variations)\n",
            c->ncand, s->path, s->robust >= 100 ? "worst case" : "percentile", tune_nfam(s));
    fprintf(f, "; %-16s %14s %14s\n", "figure", "these gains", "defaults");
    for (int i = 0; i < FOM_N; i++) {
        fprintf(f, "; %-16s %14.6g %14.6g\n", tune_fom_names[i], tune_robust(s, res, best, i),
                tune_robust(s, res, 0, i));
    }
    fwhost_params_print_ini(&p, f);
    return fclose(f) != 0;
}

static int write_sbatch(const tune_scen_t *s, const opts_t *o)
{
    char exe[PATH_MAX], scen[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0 || !realpath(o->scen, scen)) {
        fprintf(stderr, "vp-tune: cannot resolve the program or scenario path\n");
        return 1;
    }
    exe[n] = 0;
    FILE *f = fopen(o->sbatch, "w");
    if (!f) {
        fprintf(stderr, "vp-tune: %s: cannot write\n", o->sbatch);
        return 1;
    }
    int cpus = o->jobs ? o->jobs : 1;
    fprintf(f,
            "#!/bin/bash\n# vp-tune: %d shards of %s as a Slurm job array (sbatch %s)\n"
            "#SBATCH --job-name=vp-tune\n#SBATCH --array=0-%d\n#SBATCH --cpus-per-task=%d\n"
            "#SBATCH --output=vp-tune-shard-%%a.log\nset -euo pipefail\n"
            "i=${SLURM_ARRAY_TASK_ID:?not inside a Slurm array task}\n"
            "\"%s\" -q -j \"${SLURM_CPUS_PER_TASK:-%d}\" --shard \"$i/%d\" \\\n"
            "  -o \"shard-$i.csv\" -s \"shard-$i.json\" \"%s\"\n"
            "# afterwards, in this directory:\n#   \"%s\" --merge -o all.csv -s all.json \"%s\" "
            "shard-*.csv\n",
            o->shard_n, s->path, o->sbatch, o->shard_n - 1, cpus, exe, cpus, o->shard_n, scen, exe,
            scen);
    return fclose(f) != 0;
}

static int do_merge(const tune_scen_t *s, tune_cands_t *c, tune_res_t *res, const opts_t *o)
{
    long nruns = (long)c->ncand * tune_nfam(s), missing = 0;
    char err[512];
    for (int i = 0; i < o->ninputs; i++) {
        if (tune_csv_read(s, c, res, nruns, o->inputs[i], err, sizeof err) != 0) {
            fprintf(stderr, "vp-tune: %s\n", err);
            return 2;
        }
    }
    for (long id = 0; id < nruns; id++) {
        missing += res[id].state == 0;
    }
    int rc = write_outputs(s, c, res, o);
    if (missing) {
        fprintf(stderr, "vp-tune: merge: %ld of %ld runs missing\n", missing, nruns);
        return 1;
    }
    return rc;
}
static double wall_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void resume_hint(const opts_t *o, long done, long n)
{
    char shard[48] = "";
    if (o->shard_n > 1) {
        snprintf(shard, sizeof shard, " --shard %d/%d", o->shard_i, o->shard_n);
    }
    fprintf(stderr,
            "vp-tune: interrupted: %ld of %ld runs finished and written to %s; resume with:\n"
            "  vp-tune --resume -o %s -s %s%s%s%s %s\n",
            done, n, o->csv, o->csv, o->json, o->ini ? " -i " : "", o->ini ? o->ini : "", shard,
            o->scen);
}

/* the fixed set (defaults + grid/LHS) of this shard; 0 ok, 130 interrupted */
static int run_fixed(const tune_scen_t *s, tune_cands_t *c, tune_res_t *res, const opts_t *o,
                     long *nrun)
{
    long nfam = tune_nfam(s), nruns = (long)c->ncand * nfam, n = 0, total = 0, done = 0;
    long *ids = malloc(sizeof(long) * (size_t)(nruns > 0 ? nruns : 1));
    for (long id = 0; id < nruns; id++) {
        if (id % o->shard_n != o->shard_i) {
            continue;
        }
        total++;
        if (c->bad[id / nfam][0]) {
            res[id].state = 2; /* refused by the controller's check: recorded, not run */
        } else if (res[id].state == 0) {
            ids[n++] = id;
        }
    }
    int intr = 0;
    long got = tune_pool_run(s, c, ids, n, res, o->jobs, &intr);
    free(ids);
    *nrun = got;
    if (intr) {
        for (long id = 0; id < nruns; id++) {
            done += id % o->shard_n == o->shard_i && res[id].state != 0;
        }
        write_outputs(s, c, res, o);
        resume_hint(o, done, total);
        return 130;
    }
    return 0;
}

static void closing_line(const tune_scen_t *s, const tune_cands_t *c, const tune_res_t *res,
                         long nrun, double wall, int jobs)
{
    double sim = (double)nrun * s->duration;
    int best = tune_best(s, c, res);
    struct rusage ru;
    getrusage(RUSAGE_CHILDREN, &ru);
    double cpu = (double)ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 +
                 (double)ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
    fprintf(stderr,
            "vp-tune: %ld runs, %.0f s simulated in %.2f s wall on %d workers: %.1f runs/s, "
            "%.1f sim-s per wall-s per core (%.0f sim-s per CPU-s of the workers)\n",
            nrun, sim, wall, jobs, nrun / wall, sim / wall / jobs, cpu > 0 ? sim / cpu : 0.0);
    if (best >= 0 && s->ngain > 0) {
        fprintf(stderr,
                "vp-tune: best candidate %d: cost %.6g, gamma_rms_deg %.6g (defaults: cost "
                "%.6g, gamma_rms_deg %.6g); %s over %d plant variations\n",
                best, tune_robust(s, res, best, FOM_COST), tune_robust(s, res, best, FOM_RMS),
                tune_robust(s, res, 0, FOM_COST), tune_robust(s, res, 0, FOM_RMS),
                s->robust >= 100 ? "worst case" : "percentile", tune_nfam(s));
    }
}

/* the run set after loading: merge, or run (resume, shard, search) and write */
static int tune_main(const tune_scen_t *s, tune_cands_t *c, tune_res_t *res, opts_t *o)
{
    long nfam = tune_nfam(s);
    char err[512];
    if (o->merge) {
        return do_merge(s, c, res, o);
    }
    if (o->resume && tune_csv_read(s, c, res, (long)c->ncand * nfam, o->csv, err, sizeof err)) {
        fprintf(stderr, "vp-tune: --resume: %s\n", err);
        return 2;
    }
    double t0 = wall_now();
    long nrun = 0;
    int rc = run_fixed(s, c, res, o, &nrun);
    if (rc == 0 && s->method == TUNE_M_NLOPT) {
        int intr = 0, start = tune_best(s, c, res);
        long before = (long)c->ncand;
        if (start >= 0 && tune_nlopt(s, c, res, o->jobs, start, &intr) != 0) {
            fprintf(stderr, "vp-tune: nlopt failed\n");
        }
        nrun += ((long)c->ncand - before) * nfam;
        rc = intr ? 130 : 0;
        if (intr) {
            fprintf(stderr,
                    "vp-tune: interrupted during the optimizer: rows so far kept in %s;"
                    " rerun to search again (--resume keeps the sampled rows)\n",
                    o->csv);
        }
    }
    double wall = wall_now() - t0;
    if (rc != 0) {
        write_outputs(s, c, res, o);
        return rc;
    }
    rc = write_outputs(s, c, res, o);
    if (rc == 0 && o->ini) {
        rc = write_ini(s, c, res, tune_best(s, c, res), o->ini);
    }
    if (!o->quiet) {
        closing_line(s, c, res, nrun, wall, o->jobs);
    }
    return rc;
}

int main(int argc, char **argv)
{
    opts_t o;
    int rc = parse_opts(argc, argv, &o);
    if (rc != 0) {
        return rc;
    }
    static tune_scen_t s;
    char err[512];
    if (tune_scen_load(&s, o.scen, err, sizeof err) != 0) {
        fprintf(stderr, "vp-tune: %s\n", err);
        return 2;
    }
    if (s.method == TUNE_M_NLOPT && (o.shard_n > 1 || o.merge || o.sbatch)) {
        fprintf(stderr, "vp-tune: method nlopt is sequential: no --shard, --merge, --sbatch\n");
        return 2;
    }
    if (o.sbatch) {
        return write_sbatch(&s, &o);
    }
    if (o.jobs == 0) {
        o.jobs = tune_cpus();
    }
    tune_cands_t c = {0, 0, NULL, NULL};
    long nfam = tune_nfam(&s);
    c.cap = (int)tune_fixed_count(&s) + (s.method == TUNE_M_NLOPT ? s.maxeval + 4 : 0);
    c.x = calloc((size_t)c.cap * TUNE_MAX_GAINS, sizeof(double));
    c.bad = calloc((size_t)c.cap, sizeof c.bad[0]);
    size_t rbytes = sizeof(tune_res_t) * (size_t)c.cap * (size_t)nfam;
    tune_res_t *res = mmap(NULL, rbytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (!c.x || !c.bad || res == MAP_FAILED) {
        fprintf(stderr, "vp-tune: out of memory\n");
        free(c.x);
        free(c.bad);
        return 1;
    }
    tune_cands_fixed(&c, &s);
    rc = tune_main(&s, &c, res, &o);
    free(c.x);
    free(c.bad);
    munmap(res, rbytes);
    return rc;
}
