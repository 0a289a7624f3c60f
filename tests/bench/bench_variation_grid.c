/*
 * bench_variation: the cells (one factor at a time, the benchmark grid, the full grid) and the
 * table, the per-axis summary and the CSV (bench_variation.c runs them).
 */
#include "bench_variation.h"

#include "vp/proto.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* "K2F,M1F,JF,LAG_MS,COULF,LINES,TAUF": one cell (TAUF 0: the nominal 60 N m drives) */
int parse_cell(const char *s, cell_t *c)
{
    double v[7];
    const char *q = s;
    for (int k = 0; k < 7; k++) {
        char *end;
        v[k] = strtod(q, &end);
        if (end == q || (k < 6 && *end != ',') || (k == 6 && *end != '\0')) {
            return -1;
        }
        q = end + 1;
    }
    if (!(v[0] > 0 && v[1] > 0 && v[2] > 0 && v[3] >= 0 && v[4] >= 0 && v[5] >= 1 && v[6] >= 0)) {
        return -1;
    }
    *c = (cell_t){v[0], v[1], v[2], v[3] * 1e-3, v[4], (unsigned)v[5], v[6]};
    return 0;
}

#define NA(a) (sizeof(a) / sizeof((a)[0]))
static const double k2[] = {0.8, 0.9, 1.0, 1.1, 1.2}, m1[] = {0.8, 1.0, 1.2},
                    J[] = {0.75, 1.0, 1.25}, lag[] = {0.5e-3, 1e-3, 2e-3}, cf[] = {1, 4},
                    tf[] = {1.1, 1.5, 2.0};
static const unsigned ln[] = {1024, 4096, 16384};

/* every combination of the seven axes, the last fastest (mixed-radix count) */
static size_t full_grid(cell_t *out, size_t cap)
{
    const size_t dims[7] = {NA(k2), NA(m1), NA(J), NA(lag), NA(cf), NA(ln), NA(tf)};
    size_t total = 1;
    for (int k = 0; k < 7; k++) {
        total *= dims[k];
    }
    for (size_t i = 0; i < total && i < cap; i++) {
        size_t ix[7], r = i;
        for (int k = 6; k >= 0; k--) {
            ix[k] = r % dims[k];
            r /= dims[k];
        }
        out[i] =
            (cell_t){k2[ix[0]], m1[ix[1]], J[ix[2]], lag[ix[3]], cf[ix[4]], ln[ix[5]], tf[ix[6]]};
    }
    return total < cap ? total : cap;
}

/* drives weaker than the grid's (0.6..0.9x the nominal peak load) over k2/k3 and m1: where the
 * two drives together cannot carry the load, the named diagnostic */
static size_t weak_cells(cell_t *out, size_t cap)
{
    static const double weak[] = {0.6, 0.7, 0.8, 0.9};
    size_t n = 0;
    for (size_t a = 0; a < NA(k2); a++) {
        for (size_t b = 0; b < NA(m1); b++) {
            for (size_t d = 0; d < NA(weak) && n < cap; d++) {
                out[n++] = (cell_t){k2[a], m1[b], 1.0, 1e-3, 1.0, 4096, weak[d]};
            }
        }
    }
    return n;
}

/* The quick grid: the axes that set the load and what the drives can give (k2/k3, m1, the
 * plant's lag, the drive limit) in full, each with five combinations of the drive inertia,
 * Coulomb friction and encoder lines: the nominal one, the tightest (J 0.75, Coulomb x4, 1024
 * lines, where the full grid's failures were), and three that put every other level of each
 * against the others. */
static size_t quick_grid(cell_t *out, size_t cap)
{
    static const struct {
        double Jf, coulf;
        unsigned lines;
    } jcl[] = {
        {1.0, 1, 4096}, {0.75, 4, 1024}, {1.25, 4, 1024}, {0.75, 1, 16384}, {1.25, 1, 16384}};
    size_t n = 0;
    for (size_t a = 0; a < NA(k2); a++) {
        for (size_t b = 0; b < NA(m1); b++) {
            for (size_t c = 0; c < NA(lag); c++) {
                for (size_t d = 0; d < NA(tf); d++) {
                    for (size_t e = 0; e < NA(jcl) && n < cap; e++) {
                        out[n++] = (cell_t){k2[a],        m1[b],        jcl[e].Jf, lag[c],
                                            jcl[e].coulf, jcl[e].lines, tf[d]};
                    }
                }
            }
        }
    }
    return n;
}

size_t make_cells(int grid, int quick, cell_t *out, size_t cap)
{
    const cell_t nom = {1.0, 1.0, 1.0, 1e-3, 1.0, 4096, 0};
    size_t n = 0;
    if (grid) {
        n = quick ? quick_grid(out, cap) : full_grid(out, cap);
        return n + weak_cells(out + n, cap - n);
    }
    /* one factor at a time around the nominal cell (its own levels left out), then the issue's
     * hard case */
    out[n++] = nom;
    for (size_t i = 0; i < NA(k2); i++) {
        if (k2[i] != nom.k2f) {
            out[n] = nom, out[n++].k2f = k2[i];
        }
    }
    for (size_t i = 0; i < NA(m1); i++) {
        if (m1[i] != nom.m1f) {
            out[n] = nom, out[n++].m1f = m1[i];
        }
    }
    for (size_t i = 0; i < NA(J); i++) {
        if (J[i] != nom.Jf) {
            out[n] = nom, out[n++].Jf = J[i];
        }
    }
    for (size_t i = 0; i < NA(lag); i++) {
        if (lag[i] != nom.lag) {
            out[n] = nom, out[n++].lag = lag[i];
        }
    }
    out[n] = nom, out[n++].coulf = 4;
    for (size_t i = 0; i < NA(ln); i++) {
        if (ln[i] != nom.lines) {
            out[n] = nom, out[n++].lines = ln[i];
        }
    }
    for (size_t i = 0; i < NA(tf); i++) {
        out[n] = nom, out[n++].tauf = tf[i];
    }
    /* the hard cell; the tightest grid corner */
    out[n] = nom, out[n].k2f = 0.85, out[n++].m1f = 1.2;
    out[n] = nom, out[n].k2f = 0.8, out[n].m1f = 1.2, out[n++].tauf = 1.1;
    /* below the grid: drives weaker than the load, where the diagnostic has to speak */
    static const double weak[] = {0.9, 0.8, 0.7, 0.6};
    for (size_t i = 0; i < NA(weak); i++) {
        out[n] = nom, out[n++].tauf = weak[i];
    }
    out[n] = nom, out[n].k2f = 0.8, out[n++].tauf = 0.9;
    out[n] = nom, out[n].k2f = 0.85, out[n].m1f = 1.2, out[n++].tauf = 0.8;
    return n;
}

static const char *why_str(const result_t *r)
{
    static const char *w[] = {"-", "diff", "mean", "diff+mean"};
    return r->feasible ? "-" : w[r->why & 3u];
}

/* the controller's end: the state, the fault, and for TORQUE_LIMIT the EMCY's drive, lack and
 * duration (d2:12.3Nm/1.10s) */
static void end_str(char *buf, size_t len, const result_t *r)
{
    if (r->fault == VP_FLT_TORQUE_LIMIT) {
        snprintf(buf, len, "TLIM@%.2fs d%u:%.1fNm/%.2fs%s", r->t_fault, (unsigned)r->tlim_drive,
                 (double)r->tlim_lack_nm, (double)r->tlim_dur_s, r->drives_off ? " off" : " ON!");
    } else if (r->state == VP_ST_FAULT) {
        snprintf(buf, len, "%s@%.2fs%s", vp_fault_str(r->fault), r->t_fault,
                 r->drives_off ? " off" : " ON!");
    } else {
        snprintf(buf, len, "%s", vp_state_str(r->state));
    }
}

static void row(FILE *o, const cell_t *c, const result_t *r)
{
    char end[48], bend[24];
    end_str(end, sizeof end, r);
    snprintf(bend, sizeof bend, "%s",
             !(r->base_tau_peak > 0.0)      ? "-" /* --no-baseline */
             : r->base_state == VP_ST_FAULT ? vp_fault_str(r->base_fault)
                                            : vp_state_str(r->base_state));
    fprintf(o,
            "%4.2f %4.2f %4.2f %3.1f %2.0f %5u %5.1f | %6.1f %6.1f %6.1f %-9s | %6.3f %7.4f "
            "%7.4f %5.1f %5.2f %5.2f %-32s | %7.4f %7.4f %5.1f %5.2f %-10s | %s\n",
            c->k2f, c->m1f, c->Jf, c->lag * 1e3, c->coulf, c->lines, r->tau_drive, r->need_d,
            r->need_cmd, 2.0 * r->tau_fw, why_str(r), r->t_lock, r->rms, r->peak, r->tau_peak,
            r->t_sat, r->w_pp, end, r->base_rms, r->base_peak, r->base_tau_peak, r->base_t_sat,
            bend,
            r->held   ? "held"
            : r->pass ? "pass"
                      : "FAIL");
}

static void csv_row(FILE *co, const cell_t *c, const result_t *r)
{
    fprintf(co,
            "%g,%g,%g,%g,%g,%u,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%.2f,%d,%s,%.3f,%.5f,%.5f,%.2f,%.3f,"
            "%.3f,%s,%s,%.3f,%u,%.1f,%.2f,%d,%.5f,%.5f,%.2f,%.3f,%s,%s,%d\n",
            c->k2f, c->m1f, c->Jf, c->lag * 1e3, c->coulf, c->lines, r->tau_drive, r->need_d,
            r->need_cmd, 2.0 * r->tau_fw, r->need_sum, r->mean_lo, r->mean_hi, r->feasible,
            why_str(r), r->t_lock, r->rms, r->peak, r->tau_peak, r->t_sat, r->w_pp,
            vp_state_str(r->state), vp_fault_str(r->fault), r->t_fault, (unsigned)r->tlim_drive,
            (double)r->tlim_lack_nm, (double)r->tlim_dur_s, r->drives_off, r->base_rms,
            r->base_peak, r->base_tau_peak, r->base_t_sat, vp_state_str(r->base_state),
            vp_fault_str(r->base_fault), r->pass);
}

static const char *const CSV_HEADER =
    "k2f,m1f,Jf,lag_ms,coulf,lines,tau_drive,need_d,need_cmd,two_tau,need_sum,mean_lo,mean_hi,"
    "feasible,why,t_lock,rms_deg,peak_deg,tau_peak,t_sat,w_pp,state,fault,t_fault,tlim_drive,"
    "tlim_lack_nm,tlim_dur_s,drives_off,base_rms_deg,base_peak_deg,base_tau_peak,base_t_sat,"
    "base_state,base_fault,pass\n";

/* per value of each axis: cells, feasible / passed, infeasible / passed, worst lock time, RMS
 * and peak of the feasible cells, and the baseline's worst RMS there */
static void axis_summary(const cell_t *cells, const result_t *res, size_t n)
{
    static const char *name[7] = {"k2/k3", "m1", "J", "lag_ms", "coulomb", "lines", "tau/peak"};
    printf("\nper axis value: cells, feasible passed/all, infeasible passed/all, worst of the "
           "feasible cells that locked: lock s, RMS deg, peak deg; baseline worst RMS deg\n");
    for (int ax = 0; ax < 7; ax++) {
        double vals[16];
        size_t nv = 0;
        for (size_t i = 0; i < n; i++) {
            const cell_t *c = &cells[i];
            const double v[7] = {c->k2f,
                                 c->m1f,
                                 c->Jf,
                                 c->lag * 1e3,
                                 c->coulf,
                                 c->lines,
                                 c->tauf > 0 ? c->tauf : 60.0 / NOMINAL_PEAK_LOAD};
            size_t k = 0;
            while (k < nv && fabs(vals[k] - v[ax]) > 1e-9) {
                k++;
            }
            if (k == nv && nv < 16) {
                vals[nv++] = v[ax];
            }
        }
        for (size_t k = 1; k < nv; k++) { /* ascending */
            for (size_t j = k; j > 0 && vals[j - 1] > vals[j]; j--) {
                const double t = vals[j];
                vals[j] = vals[j - 1];
                vals[j - 1] = t;
            }
        }
        for (size_t k = 0; k < nv; k++) {
            unsigned nc = 0, nf = 0, nfp = 0, ni = 0, nip = 0, nnl = 0;
            double wl = 0, wr = 0, wp = 0, br = 0;
            for (size_t i = 0; i < n; i++) {
                const cell_t *c = &cells[i];
                const double v[7] = {c->k2f,
                                     c->m1f,
                                     c->Jf,
                                     c->lag * 1e3,
                                     c->coulf,
                                     c->lines,
                                     c->tauf > 0 ? c->tauf : 60.0 / NOMINAL_PEAK_LOAD};
                const result_t *r = &res[i];
                if (fabs(v[ax] - vals[k]) > 1e-9) {
                    continue;
                }
                nc++;
                if (!r->feasible) {
                    ni++;
                    nip += (unsigned)r->pass;
                    continue;
                }
                nf++;
                nfp += (unsigned)r->pass;
                nnl += r->t_lock < 0;
                if (r->t_lock >= 0) {
                    wl = fmax(wl, r->t_lock);
                    wr = fmax(wr, r->rms);
                    wp = fmax(wp, r->peak);
                }
                br = isfinite(r->base_rms) ? fmax(br, r->base_rms) : br;
            }
            printf("  %-8s %7.5g: %4u cells, feasible %4u/%-4u infeasible %3u/%-3u | lock %6.3f "
                   "RMS %7.4f peak %7.4f, never locked %u | baseline RMS %7.4f\n",
                   name[ax], vals[k], nc, nfp, nf, nip, ni, wl, wr, wp, nnl, br);
        }
    }
}

int report(const cell_t *cells, const result_t *res, size_t n, const opts_t *o)
{
    FILE *co = o->csv ? fopen(o->csv, "w") : NULL;
    if (o->csv && !co) {
        fprintf(stderr, "bench_variation: %s: %s\n", o->csv, strerror(errno));
        return 2;
    }
    printf("bench_variation: %zu cells, %.0f s each from rest to 15 Hz, gamma 0; gamma errors "
           "from the plant's truth\n"
           "  need_d, need_c: max |tau2 - tau3| and max |d + lag d'| with ideal drives, 2tau: "
           "both limits; why: infeasible because\n"
           "  of the difference (diff) or the mean load (mean)\n"
           "  phase+AFC (defaults): time to LOCKED, RMS / peak while LOCKED from the lock "
           "instant, peak torque command,\n"
           "  time with a command at its limit, master speed p-p, end (TLIM@t dDRIVE:LACK/DURATION "
           "from the EMCY, off: zero\n"
           "  torque at the plant, drives disabled); baseline (textbook PID pair, bench_fw's "
           "tuning): RMS / peak over the\n"
           "  last 3 s, peak torque, time at the limit, end state\n",
           n, o->dur);
    printf(
        "k2/k3  m1    J lag Cf lines  tauD | need_d need_c   2tau why       | lock_s     rms "
        "   peak tau_pk sat_s  w_pp end                              |   b_rms  b_peak b_tau b_sat "
        "b_end      | verdict\n");
    if (co) {
        fputs(CSV_HEADER, co);
    }
    unsigned nf = 0, nfp = 0, ni = 0, nip = 0, nih = 0;
    double worst_rms = 0, worst_peak = 0, worst_lock = 0, base_rms = 0, base_peak = 0;
    for (size_t i = 0; i < n; i++) {
        const result_t *r = &res[i];
        row(stdout, &cells[i], r);
        if (co) {
            csv_row(co, &cells[i], r);
        }
        if (!r->feasible) {
            ni++;
            nip += (unsigned)(r->pass && !r->held);
            nih += (unsigned)r->held;
            continue;
        }
        nf++;
        nfp += (unsigned)r->pass;
        if (r->t_lock >= 0) {
            worst_rms = fmax(worst_rms, r->rms);
            worst_peak = fmax(worst_peak, r->peak);
            worst_lock = fmax(worst_lock, r->t_lock);
        }
        if (o->baseline && isfinite(r->base_rms)) {
            base_rms = fmax(base_rms, r->base_rms);
            base_peak = fmax(base_peak, r->base_peak);
        }
    }
    if (co) {
        fclose(co);
    }
    if (n > 1) {
        axis_summary(cells, res, n);
    }
    printf("\nfeasible cells: %u, passed %u, failed %u (worst while locked: lock %.3f s, RMS "
           "%.4f deg, peak %.4f deg)\ninfeasible cells (no split of 2 tau_max carries d + lag "
           "d', or the mean load): %u, ended in FAULT TORQUE_LIMIT naming the drive with the "
           "drives off: %u, held in spec all the same (the estimate is conservative): %u, failed: "
           "%u\n",
           nf, nfp, nf - nfp, worst_lock, worst_rms, worst_peak, ni, nip, nih, ni - nip - nih);
    if (o->baseline) {
        printf("baseline on the feasible cells, last 3 s: worst RMS %.4f deg, peak %.4f deg\n",
               base_rms, base_peak);
    }
    return 0;
}
