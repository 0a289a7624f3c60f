/*
 * vp-busload: worst-case CAN bus load of the vibrophase cyclic frame set.
 *
 *   vp-busload [-p IO_PERIOD_US] [-b BITRATE] [-a ACC_DIV] [-v]
 *
 * Exit status: 0 load <= 100 %, 1 load > 100 %, 2 bad usage.
 */
#define _POSIX_C_SOURCE 200809L

#include "vp/proto.h"

#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *out, const char *prog)
{
    fprintf(out,
            "Usage: %s [-p IO_PERIOD_US] [-b BITRATE] [-a ACC_DIV] [-v]\n"
            "Worst-case bus load of the vibrophase cyclic frame set (classic CAN, 11-bit ids,\n"
            "maximal bit stuffing, 3-bit interframe space).\n"
            "\n"
            "  -p, --period US    I/O period (SYNC, ENC, TORQUE) in microseconds (default %u)\n"
            "  -b, --bitrate BPS  bus bit rate in bit/s (default 1000000)\n"
            "  -a, --acc-div N    ACC every N-th SYNC (default %u)\n"
            "  -v, --verbose      also list the sporadic frames (CMD, EMCY, SDO)\n"
            "  -h, --help         this help\n"
            "\n"
            "Exit status: 0 ok, 1 load above 100 %%, 2 bad option.\n",
            prog, VP_PERIOD_IO_US, VP_ACC_DIV);
}

/* strict unsigned parse: decimal digits only, 1..max */
static int parse_u32(const char *s, uint32_t max, uint32_t *out)
{
    if (s == NULL || *s < '0' || *s > '9') {
        return -1;
    }
    errno = 0;
    char *end = NULL;
    const unsigned long long v = strtoull(s, &end, 10);
    if (errno != 0 || *end != '\0' || v == 0u || v > max) {
        return -1;
    }
    *out = (uint32_t)v;
    return 0;
}

int main(int argc, char **argv)
{
    const char *prog = "vp-busload";
    uint32_t period = VP_PERIOD_IO_US;
    uint32_t bitrate = 1000000u;
    uint32_t acc_div = VP_ACC_DIV;
    int verbose = 0;

    static const struct option longopts[] = {
        {"period", required_argument, NULL, 'p'},  {"bitrate", required_argument, NULL, 'b'},
        {"acc-div", required_argument, NULL, 'a'}, {"verbose", no_argument, NULL, 'v'},
        {"help", no_argument, NULL, 'h'},          {NULL, 0, NULL, 0}};
    int c;
    opterr = 0;
    while ((c = getopt_long(argc, argv, ":p:b:a:vh", longopts, NULL)) != -1) {
        switch (c) {
        case 'p':
            if (parse_u32(optarg, 10000000u, &period) != 0) {
                fprintf(stderr, "%s: bad I/O period '%s' (1..10000000 us)\n", prog, optarg);
                return 2;
            }
            break;
        case 'b':
            if (parse_u32(optarg, 1000000u, &bitrate) != 0) {
                fprintf(stderr, "%s: bad bit rate '%s' (1..1000000 bit/s)\n", prog, optarg);
                return 2;
            }
            break;
        case 'a':
            if (parse_u32(optarg, 1000u, &acc_div) != 0) {
                fprintf(stderr, "%s: bad ACC divider '%s' (1..1000)\n", prog, optarg);
                return 2;
            }
            break;
        case 'v':
            verbose = 1;
            break;
        case 'h':
            usage(stdout, prog);
            return 0;
        case ':':
            fprintf(stderr, "%s: option '%s' needs a value (see --help)\n", prog, argv[optind - 1]);
            return 2;
        default:
            fprintf(stderr, "%s: unknown option '%s' (see --help)\n", prog, argv[optind - 1]);
            return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return 2;
    }

    vp_frame_desc_t set[VP_FRAME_SET_MAX];
    size_t n = vp_frame_set_default(period, set, VP_FRAME_SET_MAX);
    if (n > VP_FRAME_SET_MAX) {
        n = VP_FRAME_SET_MAX;
    }
    for (size_t i = 0; i < n; i++) {
        if (set[i].id == VP_ID_ACC) {
            set[i].period_us = period * acc_div;
        }
    }

    printf("vibrophase frame set: I/O period %" PRIu32 " us, ACC every %" PRIu32 " SYNC, %" PRIu32
           " bit/s\n",
           period, acc_div, bitrate);
    printf("%-14s %5s %3s %5s %10s %10s %7s\n", "frame", "id", "dlc", "bits", "period_us", "bit/s",
           "%");
    for (size_t i = 0; i < n; i++) {
        const vp_frame_desc_t *d = &set[i];
        const uint32_t bits = vp_frame_bits_worst(d->dlc);
        if (d->period_us == 0u) {
            if (verbose) {
                printf("%-14s 0x%03" PRIX32 " %3u %5" PRIu32 " %10s %10s %7s\n", d->name, d->id,
                       (unsigned)d->dlc, bits, "sporadic", "-", "-");
            }
            continue;
        }
        const double bps = (double)bits * 1e6 / (double)d->period_us;
        printf("%-14s 0x%03" PRIX32 " %3u %5" PRIu32 " %10" PRIu32 " %10.1f %7.3f\n", d->name,
               d->id, (unsigned)d->dlc, bits, d->period_us, bps, 100.0 * bps / (double)bitrate);
    }
    const double pct = vp_bus_load_pct(set, n, bitrate);
    printf("total: %.1f %% of %" PRIu32
           " bit/s (worst case, stuffing included; sporadic CMD/SDO/EMCY not included)\n",
           pct, bitrate);
    if (pct > 100.0) {
        fprintf(stderr, "%s: bus overloaded (%.1f %%)\n", prog, pct);
        return 1;
    }
    return 0;
}
