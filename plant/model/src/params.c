/* Parameters: defaults, presets, key/value setting, validation. */
#include <complex.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vp/model.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define DEG (M_PI / 180.0)

void vp_params_default(vp_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->m1 = 50.0;
    p->m2[VP_CH2] = p->m2[VP_CH3] = 5.0;
    p->kx = p->ky = 1e5;
    p->cx = p->cy = 224.0;
    p->k[0] = p->k[1] = 5e4;
    p->c[0] = p->c[1] = 100.0;
    p->r[0] = p->r[1] = 0.02;
    p->l[0] = p->l[1] = 0.10;
    p->theta[VP_CH2] = -135.0 * DEG;
    p->theta[VP_CH3] = -45.0 * DEG;
    p->gamma = -90.0 * DEG;
    p->phi0 = 0.0;
    p->omega = 2.0 * M_PI * 15.0;
    p->harmonics = 8;
    p->h = 100e-6;
    p->io_period = 1e-3;
    p->init = VP_INIT_REST;
    p->drive_mode = VP_DRIVE_IDEAL;
    p->J = 0.05;
    p->tau_max = 60.0;
    p->lag = 1e-3;
    p->b_visc = 0.01;
    p->tau_coulomb = 0.5;
    p->w_eps = 0.01;
    p->torque_cmd0 = 0.0;
    p->speed_ref = 0.0;
    p->speed_kp = 5.0;
    p->speed_ki = 100.0;
    p->speed_ramp = 2.0 * M_PI * 10.0;
    p->enc_lines = 4096;
    p->enc_index = 1;
    p->acc_enable = 1;
    p->acc_range_g = 16.0;
    p->acc_bits = 16;
    p->acc_noise = 150e-6;
    p->acc_bw = 500.0;
    p->acc_rate = 500.0;
    p->acc_gravity = 0;
    p->disp_enable = 0;
    p->disp_noise = 0.0;
    p->seed = 1;
    p->n_events = 0;
}

/* ---- presets (Fig. 2) ---- */
static const char *const preset_names[] = {"baseline",         "vertical",     "horizontal",
                                           "inclined-line",    "tall-ellipse", "wide-ellipse",
                                           "inclined-ellipse", "circle",       NULL};
static const char *const preset_desc[] = {
    "Section 3 baseline (= vertical, gamma -90 deg)",
    "Fig. 2a curve 1: vertical line, gamma -90 deg (delta 0)",
    "Fig. 2a curve 2: horizontal line, gamma +90 deg (delta 180)",
    "Fig. 2a curve 3: inclined line, gamma -90 deg, r2 0.01 m, r3 0.03 m",
    "Fig. 2b curve 1: tall ellipse, gamma -60 deg (delta 30)",
    "Fig. 2b curve 2: wide ellipse, gamma +60 deg (delta 150)",
    "Fig. 2b curve 3: inclined ellipse, theta2 -110, theta3 -20, gamma -60 deg",
    "Fig. 2b curve 4: near-circle, gamma 0 deg (delta 90)",
};

const char *const *vp_params_preset_names(void)
{
    return preset_names;
}

const char *vp_params_preset_description(const char *name)
{
    for (int i = 0; preset_names[i]; i++) {
        if (strcmp(name, preset_names[i]) == 0) {
            return preset_desc[i];
        }
    }
    return NULL;
}

int vp_params_preset(vp_params_t *p, const char *name)
{
    /* Presets set the paper's gamma, theta2, theta3, r2, r3 on top of the baseline machine. */
    double g, t2 = -135.0, t3 = -45.0, r2 = 0.02, r3 = 0.02;
    if (!name) {
        return -1;
    }
    if (!strcmp(name, "baseline") || !strcmp(name, "vertical")) {
        g = -90.0;
    } else if (!strcmp(name, "horizontal")) {
        g = 90.0;
    } else if (!strcmp(name, "inclined-line")) {
        g = -90.0;
        r2 = 0.01;
        r3 = 0.03;
    } else if (!strcmp(name, "tall-ellipse")) {
        g = -60.0;
    } else if (!strcmp(name, "wide-ellipse")) {
        g = 60.0;
    } else if (!strcmp(name, "inclined-ellipse")) {
        g = -60.0;
        t2 = -110.0;
        t3 = -20.0;
    } else if (!strcmp(name, "circle")) {
        g = 0.0;
    } else {
        return -1;
    }
    p->gamma = g * DEG;
    p->theta[VP_CH2] = t2 * DEG;
    p->theta[VP_CH3] = t3 * DEG;
    p->r[VP_CH2] = r2;
    p->r[VP_CH3] = r3;
    return 0;
}

/* ---- key table ---- */
typedef enum { T_DBL, T_INT, T_U32, T_U64, T_DRIVE, T_INIT, T_INTEG } ptype_t;
typedef struct {
    const char *key;
    ptype_t type;
    size_t off;
    double scale; /* stored = text * scale */
    const char *unit, *help;
} pdesc_t;

#define O(f) offsetof(vp_params_t, f)
static const pdesc_t table[] = {
    {"m1", T_DBL, O(m1), 1, "kg", "working-body mass m1 (> 0)"},
    {"m2", T_DBL, O(m2[0]), 1, "kg", "auxiliary mass m2 (> 0)"},
    {"m3", T_DBL, O(m2[1]), 1, "kg", "auxiliary mass m3 (> 0)"},
    {"kx", T_DBL, O(kx), 1, "N/m", "support stiffness x (> 0)"},
    {"ky", T_DBL, O(ky), 1, "N/m", "support stiffness y (> 0)"},
    {"cx", T_DBL, O(cx), 1, "N s/m", "support damping x (>= 0)"},
    {"cy", T_DBL, O(cy), 1, "N s/m", "support damping y (>= 0)"},
    {"k2", T_DBL, O(k[0]), 1, "N/m", "link 2 stiffness (> 0)"},
    {"k3", T_DBL, O(k[1]), 1, "N/m", "link 3 stiffness (> 0)"},
    {"c2", T_DBL, O(c[0]), 1, "N s/m", "link 2 damping (>= 0)"},
    {"c3", T_DBL, O(c[1]), 1, "N s/m", "link 3 damping (>= 0)"},
    {"r2", T_DBL, O(r[0]), 1, "m", "crank radius 2 (0 < r2 < l2)"},
    {"r3", T_DBL, O(r[1]), 1, "m", "crank radius 3 (0 < r3 < l3)"},
    {"l2", T_DBL, O(l[0]), 1, "m", "connecting-rod length 2 (> r2)"},
    {"l3", T_DBL, O(l[1]), 1, "m", "connecting-rod length 3 (> r3)"},
    {"theta2_deg", T_DBL, O(theta[0]), DEG, "deg", "guide 2 angle from x1"},
    {"theta3_deg", T_DBL, O(theta[1]), DEG, "deg", "guide 3 angle from x1"},
    {"gamma_deg", T_DBL, O(gamma), DEG, "deg", "crank-pin offset, phi2 = phi + gamma"},
    {"phi0_deg", T_DBL, O(phi0), DEG, "deg", "initial crank angle phi3(0)"},
    {"freq_hz", T_DBL, O(omega), 2 * M_PI, "Hz", "crank speed omega/2pi (ideal drive, 0..1000]"},
    {"harmonics", T_INT, O(harmonics), 1, "-", "harmonics of the frequency solution (3..32)"},
    {"h_us", T_DBL, O(h), 1e-6, "us", "physics step (RK4 stability limit checked)"},
    {"integrator", T_INTEG, O(integrator), 1, "-",
     "auto (6th-order Adams while the cranks run, RK4 elsewhere) | rk4"},
    {"io_us", T_DBL, O(io_period), 1e-6, "us", "I/O period, integer multiple of h"},
    {"init", T_INIT, O(init), 1, "-", "initial state: rest | steady (steady-state orbit)"},
    {"drive.mode", T_DRIVE, O(drive_mode), 1, "-", "ideal | torque | speed"},
    {"drive.J", T_DBL, O(J), 1, "kg m^2", "rotor inertia at the crank (> 0)"},
    {"drive.tau_max", T_DBL, O(tau_max), 1, "N m", "motor torque limit at the crank (> 0)"},
    {"drive.lag_ms", T_DBL, O(lag), 1e-3, "ms", "current-loop time constant (>= 0)"},
    {"drive.b", T_DBL, O(b_visc), 1, "N m s/rad", "viscous friction (>= 0)"},
    {"drive.tc", T_DBL, O(tau_coulomb), 1, "N m", "Coulomb friction (>= 0)"},
    {"drive.w_eps", T_DBL, O(w_eps), 1, "rad/s", "Coulomb smoothing speed (> 0)"},
    {"drive.torque", T_DBL, O(torque_cmd0), 1, "N m", "initial torque command (torque mode)"},
    {"drive.speed_hz", T_DBL, O(speed_ref), 2 * M_PI, "Hz", "speed-mode reference (0 = freq_hz)"},
    {"drive.kp", T_DBL, O(speed_kp), 1, "N m s/rad", "speed-loop proportional gain (>= 0)"},
    {"drive.ki", T_DBL, O(speed_ki), 1, "N m/rad", "speed-loop integral gain (>= 0)"},
    {"drive.ramp_hz_s", T_DBL, O(speed_ramp), 2 * M_PI, "Hz/s", "speed reference ramp (0 = step)"},
    {"enc.lines", T_U32, O(enc_lines), 1, "lines", "encoder lines per rev (x4 decoding), 1..2^24"},
    {"enc.count0_2", T_U32, O(enc_count0[0]), 1, "counts", "initial counter channel 2"},
    {"enc.count0_3", T_U32, O(enc_count0[1]), 1, "counts", "initial counter channel 3"},
    {"enc.index", T_INT, O(enc_index), 1, "0/1", "index pulse at phi = 0 mod 2pi"},
    {"acc.enable", T_INT, O(acc_enable), 1, "0/1", "accelerometer on m1"},
    {"acc.range_g", T_DBL, O(acc_range_g), 1, "g", "full-scale range +-"},
    {"acc.bits", T_INT, O(acc_bits), 1, "bits", "resolution (2..16)"},
    {"acc.noise_ug", T_DBL, O(acc_noise), 1e-6, "ug/sqrt(Hz)", "noise density (>= 0)"},
    {"acc.bw_hz", T_DBL, O(acc_bw), 1, "Hz", "first-order low-pass bandwidth (> 0)"},
    {"acc.rate_hz", T_DBL, O(acc_rate), 1, "Hz", "sample rate (> 0, <= 1/io period)"},
    {"acc.gravity", T_INT, O(acc_gravity), 1, "0/1", "add +1 g on y"},
    {"disp.enable", T_INT, O(disp_enable), 1, "0/1", "displacement sensor x1, y1"},
    {"disp.noise_um", T_DBL, O(disp_noise), 1e-6, "um", "displacement sensor noise rms (>= 0)"},
    {"seed", T_U64, O(seed), 1, "-", "sensor noise seed"},
};
#undef O
#define NTABLE (sizeof table / sizeof table[0])

static vp_param_info_t info[NTABLE + 1];

const vp_param_info_t *vp_params_info(size_t *n)
{
    for (size_t i = 0; i < NTABLE; i++) {
        info[i].key = table[i].key;
        info[i].unit = table[i].unit;
        info[i].help = table[i].help;
    }
    info[NTABLE].key = "event.N";
    info[NTABLE].unit = "s key value";
    info[NTABLE].help = "disturbance N (0..15): at time t apply key = value (\"event\" appends)";
    *n = NTABLE + 1;
    return info;
}

static const pdesc_t *find(const char *key)
{
    for (size_t i = 0; i < NTABLE; i++) {
        if (strcmp(key, table[i].key) == 0) {
            return &table[i];
        }
    }
    return NULL;
}

static int fail(char *err, size_t errlen, const char *fmt, const char *a, const char *b)
{
    if (err && errlen) {
        snprintf(err, errlen, fmt, a, b);
    }
    return -1;
}

static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || errno == ERANGE) {
        return -1;
    }
    while (*end == ' ' || *end == '\t') {
        end++;
    }
    if (*end) {
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_event(vp_event_t *e, const char *value, char *err, size_t errlen)
{
    char buf[128];
    if (strlen(value) >= sizeof buf) {
        return fail(err, errlen, "event: value too long: %s%s", value, "");
    }
    strcpy(buf, value);
    char *tok[3] = {NULL, NULL, NULL};
    int nt = 0;
    for (char *c = buf; *c && nt < 3;) {
        while (*c == ' ' || *c == '\t' || (nt > 0 && *c == '=')) {
            *c++ = 0;
        }
        if (!*c) {
            break;
        }
        tok[nt++] = c;
        while (*c && *c != ' ' && *c != '\t' && !(nt > 1 && *c == '=')) {
            c++;
        }
    }
    char *ts = tok[0], *k = tok[1], *v = tok[2];
    double t;
    if (!v || parse_double(ts, &t) || !isfinite(t) || t < 0) {
        return fail(err, errlen,
                    "event: \"%s\" must be \"t_s key value\" with t_s >= 0 (seconds)%s", value, "");
    }
    if (strlen(k) >= VP_EVENT_KEY_LEN || strlen(v) >= VP_EVENT_VAL_LEN) {
        return fail(err, errlen, "event: key or value too long in \"%s\"%s", value, "");
    }
    if (!find(k)) {
        return fail(err, errlen, "event: unknown parameter key \"%s\" in \"%s\"", k, value);
    }
    e->t = t;
    strcpy(e->key, k);
    strcpy(e->value, v);
    return 0;
}

int vp_params_set(vp_params_t *p, const char *key, const char *value, char *err, size_t errlen)
{
    if (!key || !value) {
        return fail(err, errlen, "missing key or value%s%s", "", "");
    }
    if (strncmp(key, "event", 5) == 0 && (key[5] == 0 || key[5] == '.')) {
        int idx;
        if (key[5] == 0) {
            idx = p->n_events;
        } else {
            char *end;
            long n = strtol(key + 6, &end, 10);
            if (end == key + 6 || *end || n < 0 || n >= VP_MAX_EVENTS) {
                return fail(err, errlen, "%s: event index must be 0..15%s", key, "");
            }
            idx = (int)n;
        }
        if (idx >= VP_MAX_EVENTS) {
            return fail(err, errlen, "%s: too many events (at most 16)%s", key, "");
        }
        vp_event_t e;
        if (parse_event(&e, value, err, errlen)) {
            return -1;
        }
        p->events[idx] = e;
        if (idx >= p->n_events) {
            for (int i = p->n_events; i < idx; i++) {
                p->events[i].key[0] = 0; /* empty slots */
            }
            p->n_events = idx + 1;
        }
        return 0;
    }
    const pdesc_t *d = find(key);
    if (!d) {
        return fail(err, errlen, "unknown parameter \"%s\" (see --list-params)%s", key, "");
    }
    char *base = (char *)p + d->off;
    double v;
    switch (d->type) {
    case T_DBL:
        if (parse_double(value, &v) || !isfinite(v)) {
            return fail(err, errlen, "%s: \"%s\" is not a finite number", key, value);
        }
        v *= d->scale; /* fields are written and read through memcpy: no type punning */
        memcpy(base, &v, sizeof v);
        return 0;
    case T_INT:
    case T_U32:
    case T_U64: {
        char *end;
        errno = 0;
        if (d->type == T_U64 || d->type == T_U32) {
            if (value[0] == '-') {
                return fail(err, errlen, "%s: \"%s\" must be a non-negative integer", key, value);
            }
            unsigned long long u = strtoull(value, &end, 0);
            if (end == value || *end || errno) {
                return fail(err, errlen, "%s: \"%s\" is not an integer", key, value);
            }
            if (d->type == T_U32) {
                if (u > 0xFFFFFFFFull) {
                    return fail(err, errlen, "%s: \"%s\" must be 0..4294967295", key, value);
                }
                uint32_t x = (uint32_t)u;
                memcpy(base, &x, sizeof x);
            } else {
                uint64_t x = (uint64_t)u;
                memcpy(base, &x, sizeof x);
            }
        } else {
            long n = strtol(value, &end, 0);
            if (end == value || *end || errno || n < -1000000000L || n > 1000000000L) {
                return fail(err, errlen, "%s: \"%s\" is not an integer", key, value);
            }
            int x = (int)n;
            memcpy(base, &x, sizeof x);
        }
        return 0;
    }
    case T_DRIVE:
        if (!strcmp(value, "ideal")) {
            p->drive_mode = VP_DRIVE_IDEAL;
        } else if (!strcmp(value, "torque")) {
            p->drive_mode = VP_DRIVE_TORQUE;
        } else if (!strcmp(value, "speed")) {
            p->drive_mode = VP_DRIVE_SPEED;
        } else {
            return fail(err, errlen, "%s: \"%s\" must be ideal, torque or speed", key, value);
        }
        return 0;
    case T_INTEG:
        if (!strcmp(value, "auto")) {
            p->integrator = VP_INTEG_AUTO;
        } else if (!strcmp(value, "rk4")) {
            p->integrator = VP_INTEG_RK4;
        } else {
            return fail(err, errlen, "%s: \"%s\" must be auto or rk4", key, value);
        }
        return 0;
    case T_INIT:
        if (!strcmp(value, "rest")) {
            p->init = VP_INIT_REST;
        } else if (!strcmp(value, "steady")) {
            p->init = VP_INIT_STEADY;
        } else {
            return fail(err, errlen, "%s: \"%s\" must be rest or steady", key, value);
        }
        return 0;
    }
    return -1;
}

int vp_params_get(const vp_params_t *p, const char *key, char *buf, size_t buflen)
{
    const pdesc_t *d = find(key);
    if (!d) {
        return -1;
    }
    const char *base = (const char *)p + d->off;
    switch (d->type) {
    case T_DBL: {
        double x;
        memcpy(&x, base, sizeof x);
        snprintf(buf, buflen, "%.12g", x / d->scale);
        break;
    }
    case T_INT: {
        int x;
        memcpy(&x, base, sizeof x);
        snprintf(buf, buflen, "%d", x);
        break;
    }
    case T_U32: {
        uint32_t x;
        memcpy(&x, base, sizeof x);
        snprintf(buf, buflen, "%lu", (unsigned long)x);
        break;
    }
    case T_U64: {
        uint64_t x;
        memcpy(&x, base, sizeof x);
        snprintf(buf, buflen, "%llu", (unsigned long long)x);
        break;
    }
    case T_DRIVE: {
        static const char *const n[] = {"ideal", "torque", "speed"};
        snprintf(buf, buflen, "%s", n[p->drive_mode]);
        break;
    }
    case T_INIT:
        snprintf(buf, buflen, "%s", p->init == VP_INIT_STEADY ? "steady" : "rest");
        break;
    case T_INTEG:
        snprintf(buf, buflen, "%s", p->integrator == VP_INTEG_RK4 ? "rk4" : "auto");
        break;
    }
    return 0;
}

double vp_params_acc_lsb_g(const vp_params_t *p)
{
    return 2.0 * p->acc_range_g / ldexp(1.0, p->acc_bits);
}

uint32_t vp_params_counts_per_rev(const vp_params_t *p)
{
    return 4u * p->enc_lines;
}

/* ---- eigenvalues of the linear mechanical part: roots of det(K + sC + s^2 M) ---- */
static double complex det4(double complex a[4][4])
{
    double complex d = 1;
    for (int c = 0; c < 4; c++) {
        int piv = c;
        for (int r = c + 1; r < 4; r++) {
            if (cabs(a[r][c]) > cabs(a[piv][c])) {
                piv = r;
            }
        }
        if (a[piv][c] == 0) {
            return 0;
        }
        if (piv != c) {
            for (int j = 0; j < 4; j++) {
                double complex t = a[c][j];
                a[c][j] = a[piv][j];
                a[piv][j] = t;
            }
            d = -d;
        }
        d *= a[c][c];
        for (int r = c + 1; r < 4; r++) {
            double complex f = a[r][c] / a[c][c];
            for (int j = c; j < 4; j++) {
                a[r][j] -= f * a[c][j];
            }
        }
    }
    return d;
}

static void mck(const vp_params_t *p, double M[4][4], double C[4][4], double K[4][4])
{
    memset(M, 0, 16 * sizeof(double));
    memset(C, 0, 16 * sizeof(double));
    memset(K, 0, 16 * sizeof(double));
    M[0][0] = M[1][1] = p->m1;
    K[0][0] = p->kx;
    K[1][1] = p->ky;
    C[0][0] = p->cx;
    C[1][1] = p->cy;
    for (int i = 0; i < 2; i++) {
        double ct = cos(p->theta[i]), st = sin(p->theta[i]);
        M[2 + i][0] = p->m2[i] * ct;
        M[2 + i][1] = p->m2[i] * st;
        M[2 + i][2 + i] = p->m2[i];
        K[0][2 + i] = -p->k[i] * ct;
        K[1][2 + i] = -p->k[i] * st;
        K[2 + i][2 + i] = p->k[i];
        C[0][2 + i] = -p->c[i] * ct;
        C[1][2 + i] = -p->c[i] * st;
        C[2 + i][2 + i] = p->c[i];
    }
}

double vp_params_max_eigen(const vp_params_t *p, double *slowest_decay)
{
    double M[4][4], C[4][4], K[4][4];
    mck(p, M, C, K);
    double lead = p->m1 * p->m1 * p->m2[0] * p->m2[1];
    double R = sqrt(fmax(fmax(p->kx, p->ky) / p->m1, fmax(p->k[0] / p->m2[0], p->k[1] / p->m2[1])));
    R += (p->cx + p->cy) / p->m1 + p->c[0] / p->m2[0] + p->c[1] / p->m2[1];
    double complex z[8];
    for (int i = 0; i < 8; i++) {
        z[i] = R * cpow(0.4 + 0.9 * I, i);
    }
    for (int it = 0; it < 500; it++) {
        double change = 0;
        for (int i = 0; i < 8; i++) {
            double complex a[4][4];
            for (int r = 0; r < 4; r++) {
                for (int c = 0; c < 4; c++) {
                    a[r][c] = K[r][c] + z[i] * (C[r][c] + z[i] * M[r][c]);
                }
            }
            double complex num = det4(a), den = lead;
            for (int j = 0; j < 8; j++) {
                if (j != i) {
                    den *= z[i] - z[j];
                }
            }
            double complex dz = den != 0 ? num / den : 0;
            z[i] -= dz;
            change = fmax(change, cabs(dz) / (cabs(z[i]) + 1e-300));
        }
        if (change < 1e-14) {
            break;
        }
    }
    double mx = 0, slow = INFINITY;
    for (int i = 0; i < 8; i++) {
        mx = fmax(mx, cabs(z[i]));
        slow = fmin(slow, -creal(z[i]));
    }
    if (slowest_decay) {
        *slowest_decay = slow;
    }
    return mx;
}

double vp_params_lambda_max(const vp_params_t *p, int coulomb)
{
    double lmax = vp_params_max_eigen(p, NULL);
    if (p->drive_mode != VP_DRIVE_IDEAL) {
        double lc = coulomb ? 1.5 * p->tau_coulomb / (p->w_eps * p->J) : 0.0; /* sat slope */
        double lv = p->b_visc / p->J;
        double lk = p->drive_mode == VP_DRIVE_SPEED ? p->speed_kp / p->J : 0.0;
        for (int i = 0; i < 2; i++) { /* link stiffness seen through the crank */
            double g = p->r[i] * (1 + p->r[i] / sqrt(p->l[i] * p->l[i] - p->r[i] * p->r[i]));
            lmax = fmax(lmax, sqrt(p->k[i] * g * g / p->J));
            lmax = fmax(lmax, p->c[i] * g * g / p->J);
        }
        lmax = fmax(lmax, lc + lv + lk);
    }
    return lmax;
}

/* ---- validation ---- */
#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            if (err && errlen)                                                                     \
                snprintf(err, errlen, __VA_ARGS__);                                                \
            return -1;                                                                             \
        }                                                                                          \
    } while (0)

static int validate_one(const vp_params_t *p, char *err, size_t errlen)
{
    static const char *const mn[] = {"m2", "m3"}, *const kn[] = {"k2", "k3"},
                             *const cn[] = {"c2", "c3"}, *const rn[] = {"r2", "r3"},
                             *const ln[] = {"l2", "l3"}, *const tn[] = {"theta2_deg", "theta3_deg"};
#define POS(v, name, unit, max)                                                                    \
    CHECK(isfinite(v) && (v) > 0 && (v) <= (max),                                                  \
          "%s = %g is out of range: must be > 0 and <= %g (%s)", name, (double)(v), (double)(max), \
          unit)
#define NONNEG(v, name, unit, max)                                                                 \
    CHECK(isfinite(v) && (v) >= 0 && (v) <= (max),                                                 \
          "%s = %g is out of range: must be >= 0 and <= %g (%s)", name, (double)(v),               \
          (double)(max), unit)
    POS(p->m1, "m1", "kg", 1e6);
    POS(p->kx, "kx", "N/m", 1e12);
    POS(p->ky, "ky", "N/m", 1e12);
    NONNEG(p->cx, "cx", "N s/m", 1e9);
    NONNEG(p->cy, "cy", "N s/m", 1e9);
    for (int i = 0; i < 2; i++) {
        POS(p->m2[i], mn[i], "kg", 1e6);
        POS(p->k[i], kn[i], "N/m", 1e12);
        NONNEG(p->c[i], cn[i], "N s/m", 1e9);
        POS(p->l[i], ln[i], "m", 100.0);
        CHECK(isfinite(p->r[i]) && p->r[i] > 0 && p->r[i] < p->l[i],
              "%s = %g is out of range: must be > 0 and < %s = %g (m)", rn[i], p->r[i], ln[i],
              p->l[i]);
        CHECK(isfinite(p->theta[i]) && fabs(p->theta[i]) <= 1e4,
              "%s = %g is out of range: must be finite, |angle| <= 572958 (deg)", tn[i],
              p->theta[i] / DEG);
    }
    CHECK(isfinite(p->gamma) && fabs(p->gamma) <= 1e4,
          "gamma_deg = %g is out of range: must be finite, |angle| <= 572958 (deg)",
          p->gamma / DEG);
    CHECK(isfinite(p->phi0) && fabs(p->phi0) <= 1e4,
          "phi0_deg = %g is out of range: must be finite, |angle| <= 572958 (deg)", p->phi0 / DEG);
    CHECK(isfinite(p->omega) && p->omega > 0 && p->omega <= 2 * M_PI * 1000,
          "freq_hz = %g is out of range: must be > 0 and <= 1000 (Hz)", p->omega / (2 * M_PI));
    CHECK(p->harmonics >= 3 && p->harmonics <= VP_MAX_HARMONICS,
          "harmonics = %d is out of range: must be 3..%d", p->harmonics, VP_MAX_HARMONICS);
    CHECK(isfinite(p->h) && p->h >= 1e-7 && p->h <= 0.01,
          "h_us = %g is out of range: must be >= 0.1 and <= 10000 (us)", p->h * 1e6);
    CHECK(isfinite(p->io_period) && p->io_period >= p->h * (1 - 1e-9) && p->io_period <= 1.0,
          "io_us = %g is out of range: must be >= h_us = %g and <= 1e6 (us)", p->io_period * 1e6,
          p->h * 1e6);
    double ratio = p->io_period / p->h;
    CHECK(fabs(ratio - floor(ratio + 0.5)) < 1e-6 && ratio < 1e6,
          "io_us = %g must be an integer multiple of h_us = %g", p->io_period * 1e6, p->h * 1e6);
    CHECK(p->drive_mode >= VP_DRIVE_IDEAL && p->drive_mode <= VP_DRIVE_SPEED,
          "drive.mode = %d must be ideal, torque or speed", (int)p->drive_mode);
    CHECK(p->init == VP_INIT_REST || p->init == VP_INIT_STEADY, "init must be rest or steady%s",
          "");
    POS(p->J, "drive.J", "kg m^2", 1e6);
    POS(p->tau_max, "drive.tau_max", "N m", 1e7);
    CHECK(isfinite(p->lag) && p->lag >= 0 && p->lag <= 1.0,
          "drive.lag_ms = %g is out of range: must be >= 0 and <= 1000 (ms)", p->lag * 1e3);
    NONNEG(p->b_visc, "drive.b", "N m s/rad", 1e6);
    NONNEG(p->tau_coulomb, "drive.tc", "N m", 1e6);
    POS(p->w_eps, "drive.w_eps", "rad/s", 1e3);
    CHECK(isfinite(p->torque_cmd0) && fabs(p->torque_cmd0) <= 1e7,
          "drive.torque = %g is out of range: must be finite, |tau| <= 1e7 (N m)", p->torque_cmd0);
    CHECK(isfinite(p->speed_ref) && p->speed_ref >= 0 && p->speed_ref <= 2 * M_PI * 1000,
          "drive.speed_hz = %g is out of range: must be >= 0 and <= 1000 (Hz)",
          p->speed_ref / (2 * M_PI));
    NONNEG(p->speed_kp, "drive.kp", "N m s/rad", 1e6);
    NONNEG(p->speed_ki, "drive.ki", "N m/rad", 1e9);
    CHECK(isfinite(p->speed_ramp) && p->speed_ramp >= 0,
          "drive.ramp_hz_s = %g is out of range: must be >= 0 (Hz/s)", p->speed_ramp / (2 * M_PI));
    CHECK(p->enc_lines >= 1 && p->enc_lines <= (1u << 24),
          "enc.lines = %lu is out of range: must be 1..16777216", (unsigned long)p->enc_lines);
    CHECK(p->enc_index == 0 || p->enc_index == 1, "enc.index = %d must be 0 or 1", p->enc_index);
    CHECK(p->acc_enable == 0 || p->acc_enable == 1, "acc.enable = %d must be 0 or 1",
          p->acc_enable);
    POS(p->acc_range_g, "acc.range_g", "g", 1e4);
    CHECK(p->acc_bits >= 2 && p->acc_bits <= 16, "acc.bits = %d is out of range: must be 2..16",
          p->acc_bits);
    NONNEG(p->acc_noise, "acc.noise_ug", "g/sqrt(Hz) x 1e-6", 1.0);
    POS(p->acc_bw, "acc.bw_hz", "Hz", 1e6);
    CHECK(isfinite(p->acc_rate) && p->acc_rate > 0 && p->acc_rate <= 1.0 / p->io_period + 1e-9,
          "acc.rate_hz = %g is out of range: must be > 0 and <= 1/io period = %g (Hz)", p->acc_rate,
          1.0 / p->io_period);
    CHECK(p->acc_gravity == 0 || p->acc_gravity == 1, "acc.gravity = %d must be 0 or 1",
          p->acc_gravity);
    CHECK(p->disp_enable == 0 || p->disp_enable == 1, "disp.enable = %d must be 0 or 1",
          p->disp_enable);
    NONNEG(p->disp_noise, "disp.noise_um", "m x 1e-6", 1.0);
    CHECK(p->integrator == VP_INTEG_AUTO || p->integrator == VP_INTEG_RK4,
          "integrator = %d must be auto or rk4", (int)p->integrator);
    /* Tick small enough for RK4 stability (boundary 2.78 on the real axis, 2.83 on the imaginary
     * axis) at the system's highest natural frequency, with margin: h |lambda|max <= 2. (The
     * Adams steps have a smaller stability region; the plant only takes them where it holds.) */
    double lmax = vp_params_lambda_max(p, 1);
    CHECK(p->h * lmax <= 2.0,
          "h_us = %g is too large: the highest natural frequency is %.6g rad/s, RK4 needs "
          "h_us <= %.6g (h |lambda|max <= 2)",
          p->h * 1e6, lmax, 2.0 / lmax * 1e6);
    return 0;
#undef POS
#undef NONNEG
}

static int cmp_event(const void *a, const void *b)
{
    const vp_event_t *x = a, *y = b;
    return (x->t > y->t) - (x->t < y->t);
}

int vp_params_validate(const vp_params_t *p, char *err, size_t errlen)
{
    if (validate_one(p, err, errlen)) {
        return -1;
    }
    CHECK(p->n_events >= 0 && p->n_events <= VP_MAX_EVENTS, "n_events = %d must be 0..16",
          p->n_events);
    if (p->n_events == 0) {
        return 0;
    }
    /* apply the schedule in time order to a copy; every intermediate state must be valid */
    vp_event_t ev[VP_MAX_EVENTS];
    memcpy(ev, p->events, sizeof ev);
    qsort(ev, (size_t)p->n_events, sizeof ev[0], cmp_event);
    vp_params_t q = *p;
    q.n_events = 0;
    for (int i = 0; i < p->n_events; i++) {
        if (!ev[i].key[0]) {
            continue;
        }
        char e2[200];
        if (vp_params_set(&q, ev[i].key, ev[i].value, e2, sizeof e2) ||
            validate_one(&q, e2, sizeof e2)) {
            if (err && errlen) {
                snprintf(err, errlen, "event at t = %g s (%s = %s): %s", ev[i].t, ev[i].key,
                         ev[i].value, e2);
            }
            return -1;
        }
    }
    return 0;
}
