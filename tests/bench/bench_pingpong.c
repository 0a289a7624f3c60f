/*
 * Ping-pong of one raw CAN frame: over vcan0 between two processes (fork),
 * and over the in-memory bus in one process (two ports, alternate send/recv).
 * Usage: bench_pingpong [N [IFACE]]   (default 20000 vcan0; run in tools/vcan-run)
 */
#define _POSIX_C_SOURCE 200809L

#include "hal/clock.h"
#include "hal/membus.h"
#include "hal/socketcan.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define ID_PING 0x101u
#define ID_PONG 0x102u

static void report(const char *what, unsigned long n, uint64_t ns)
{
    double s = (double)ns / 1e9;
    printf("pingpong %s: %lu rt in %.3f s = %.0f rt/s (%.3f us/rt)\n", what, n, s, (double)n / s,
           (double)ns / 1e3 / (double)n);
    fflush(stdout);
}

static int open_filtered(hal_can_t *c, const char *ifname, uint32_t id)
{
    char err[160];
    if (hal_socketcan_open(c, ifname, NULL, err, sizeof err) < 0) {
        fprintf(stderr, "bench_pingpong: %s\n", err);
        return -1;
    }
    const hal_can_filter_t flt = {id, 0x7FF};
    return hal_can_set_filters(c, &flt, 1);
}

/* the echoing side: answers every ping with a pong carrying the same payload */
static int pong_loop(const char *ifname, unsigned long n)
{
    hal_can_t c;
    if (open_filtered(&c, ifname, ID_PING) < 0) {
        return 1;
    }
    printf("ready\n");
    fflush(stdout);
    vp_can_frame_t f;
    for (unsigned long i = 0; i < n; i++) {
        if (hal_can_recv(&c, &f, 5000000) != 1) {
            fprintf(stderr, "bench_pingpong: pong: no ping %lu: %s\n", i, c.err);
            return 1;
        }
        f.id = ID_PONG;
        if (hal_can_send(&c, &f) < 0) {
            fprintf(stderr, "bench_pingpong: pong: %s\n", c.err);
            return 1;
        }
    }
    hal_can_close(&c);
    return 0;
}

static int bench_vcan(const char *ifname, unsigned long n)
{
    hal_can_t c;
    if (open_filtered(&c, ifname, ID_PONG) < 0) {
        return 1;
    }
    int pipefd[2];
    if (pipe(pipefd) < 0) {
        return 1;
    }
    pid_t pid = fork();
    if (pid < 0) {
        perror("fork");
        return 1;
    }
    if (pid == 0) {
        close(pipefd[0]);
        dup2(pipefd[1], STDOUT_FILENO);
        _exit(pong_loop(ifname, n + 1));
    }
    close(pipefd[1]);
    char ready[8];
    if (read(pipefd[0], ready, sizeof ready) <= 0) { /* the child has its socket */
        fprintf(stderr, "bench_pingpong: child did not start\n");
        return 1;
    }
    vp_can_frame_t f = {.id = ID_PING, .dlc = 8}, r;
    int rc = 0;
    uint64_t t0 = 0;
    for (unsigned long i = 0; i <= n && rc == 0; i++) {
        if (i == 1) {
            t0 = hal_clock_now_ns(); /* the first round trip warms up */
        }
        memcpy(f.data, &i, sizeof i < 8 ? sizeof i : 8);
        if (hal_can_send(&c, &f) < 0 || hal_can_recv(&c, &r, 5000000) != 1 ||
            memcmp(r.data, f.data, 8) != 0) {
            fprintf(stderr, "bench_pingpong: ping %lu failed: %s\n", i, c.err);
            rc = 1;
        }
    }
    uint64_t t1 = hal_clock_now_ns();
    int st = 0;
    waitpid(pid, &st, 0);
    if (rc == 0 && (!WIFEXITED(st) || WEXITSTATUS(st) != 0)) {
        rc = 1;
    }
    if (rc == 0) {
        report(ifname, n, t1 - t0);
    }
    hal_can_close(&c);
    close(pipefd[0]);
    return rc;
}

static int bench_membus(unsigned long n)
{
    static hal_membus_t bus;
    hal_membus_init(&bus, "membus");
    hal_can_t a, b;
    if (hal_membus_open(&bus, &a) < 0 || hal_membus_open(&bus, &b) < 0) {
        return 1;
    }
    vp_can_frame_t f = {.id = ID_PING, .dlc = 8}, r;
    uint64_t t0 = hal_clock_now_ns();
    for (unsigned long i = 0; i < n; i++) {
        memcpy(f.data, &i, sizeof i < 8 ? sizeof i : 8);
        f.id = ID_PING;
        if (hal_can_send(&a, &f) < 0 || hal_can_recv(&b, &r, 0) != 1) {
            return 1;
        }
        r.id = ID_PONG;
        if (hal_can_send(&b, &r) < 0 || hal_can_recv(&a, &r, 0) != 1 ||
            memcmp(r.data, f.data, 8) != 0) {
            return 1;
        }
    }
    report("membus", n, hal_clock_now_ns() - t0);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc > 1 && (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)) {
        printf("usage: bench_pingpong [N [IFACE]]\n"
               "Round trips of one raw CAN frame: over IFACE (default vcan0) between two\n"
               "processes, and over the in-memory bus in one process; N round trips each\n"
               "(default 20000). The ceiling of each transport for tests/bench/bench_bus.sh.\n"
               "Run where vcan exists: tools/vcan-run -- bench_pingpong 5000\n\n"
               "Exit status: 0 ok, 1 a transport failed, 2 bad argument.\n");
        return 0;
    }
    if (argc > 1 && argv[1][0] == '-') {
        fprintf(stderr, "bench_pingpong: unknown option '%s' (see --help)\n", argv[1]);
        return 2;
    }
    char *end = NULL;
    unsigned long n = argc > 1 ? strtoul(argv[1], &end, 0) : 20000ul;
    const char *ifname = argc > 2 ? argv[2] : "vcan0";
    if (n == 0 || (end && *end) || argc > 3) {
        fprintf(stderr, "bench_pingpong: want [N [IFACE]], N a count > 0 (see --help)\n");
        return 2;
    }
    int rc = bench_vcan(ifname, n);
    rc |= bench_membus(n);
    return rc;
}
