/* vp-tune: a pool of forked workers over shared memory; progress with ETA on a terminal. */
#define _GNU_SOURCE
#include "tune.h"

#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

typedef struct {
    atomic_long next;
    atomic_long done;
    atomic_int stop;
} shared_t;

static volatile sig_atomic_t g_sigint;

static void on_sigint(int sig)
{
    (void)sig;
    g_sigint = 1;
}

int tune_cpus(void)
{
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
        return CPU_COUNT(&set) > 0 ? CPU_COUNT(&set) : 1;
    }
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void worker(const tune_scen_t *s, const tune_cands_t *c, const long *ids, long n,
                   tune_res_t *res, shared_t *sh)
{
    signal(SIGINT, SIG_IGN); /* the parent decides; the run under way finishes */
    int nfam = tune_nfam(s);
    for (;;) {
        if (atomic_load(&sh->stop)) {
            break;
        }
        long i = atomic_fetch_add(&sh->next, 1);
        if (i >= n) {
            break;
        }
        long id = ids[i];
        int k = (int)(id / nfam), fam = (int)(id % nfam);
        tune_res_t *r = &res[id];
        vp_fw_params_t fw;
        const char *bad = NULL;
        char err[256];
        if (tune_cand_params(s, &c->x[(size_t)k * (size_t)s->ngain], &fw, &bad) != 0) {
            r->state = 2;
        } else if (tune_run(s, &fw, fam, r->fom, err, sizeof err) != 0) {
            fprintf(stderr, "vp-tune: run %ld: %s\n", id, err);
            r->state = 2;
        } else {
            r->state = 1;
        }
        atomic_fetch_add(&sh->done, 1);
    }
    _exit(0);
}

static void progress(long done, long n, double t0, int final)
{
    double el = now_s() - t0;
    double eta = done > 0 ? el * (double)(n - done) / (double)done : 0;
    int w = 30, fill = n > 0 ? (int)(w * done / n) : w;
    char bar[64];
    for (int i = 0; i < w; i++) {
        bar[i] = i < fill ? '#' : '.';
    }
    bar[w] = 0;
    fprintf(stderr, "\r[%s] %ld/%ld %3.0f%% %5.0fs ETA %5.0fs%s", bar, done, n,
            n ? 100.0 * (double)done / (double)n : 100.0, el, eta, final ? "\n" : "");
    fflush(stderr);
}

long tune_pool_run(const tune_scen_t *s, const tune_cands_t *c, const long *ids, long n,
                   tune_res_t *res, int workers, int *interrupted)
{
    shared_t *sh =
        mmap(NULL, sizeof *sh, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (sh == MAP_FAILED) {
        return -1;
    }
    atomic_init(&sh->next, 0);
    atomic_init(&sh->done, 0);
    atomic_init(&sh->stop, 0);
    if (workers > n) {
        workers = n > 0 ? (int)n : 1;
    }
    struct sigaction sa, old;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sigaction(SIGINT, &sa, &old);
    fflush(NULL);
    int started = 0;
    for (int w = 0; w < workers; w++) {
        pid_t p = fork();
        if (p == 0) {
            worker(s, c, ids, n, res, sh);
        }
        started += p > 0;
    }
    int tty = isatty(2), alive = started;
    /* test hook (tests/tools/test_vp_tune.sh): a real SIGINT to this process once this many
     * runs are done, so that the interrupted state is reproducible */
    const char *hook = getenv("VP_TUNE_SIGINT_AFTER");
    long sig_after = hook ? strtol(hook, NULL, 10) : -1;
    double t0 = now_s(), t_last = 0;
    while (alive > 0) {
        if (sig_after >= 0 && atomic_load(&sh->done) >= sig_after) {
            sig_after = -1;
            kill(getpid(), SIGINT);
        }
        if (g_sigint) {
            atomic_store(&sh->stop, 1);
        }
        int st;
        pid_t p = waitpid(-1, &st, WNOHANG);
        if (p > 0) {
            alive--;
            continue;
        }
        if (p < 0 && errno != EINTR) {
            break;
        }
        if (tty && now_s() - t_last > 0.25) {
            progress(atomic_load(&sh->done), n, t0, 0);
            t_last = now_s();
        }
        usleep(20000);
    }
    if (tty) {
        progress(atomic_load(&sh->done), n, t0, 1);
    }
    sigaction(SIGINT, &old, NULL);
    *interrupted = g_sigint != 0;
    long done = atomic_load(&sh->done);
    munmap(sh, sizeof *sh);
    return done;
}
