/* The plant's sensors at an I/O boundary: incremental encoders (counts, index pulse), the
 * accelerometer on m1 (low-pass at the physics rate, white noise, quantisation, saturation,
 * its own sample rate) and the optional displacement sensor; their noise source
 * (xoshiro256**, Box-Muller). */
#include <math.h>

#include "plant_internal.h"

/* ---- random numbers (xoshiro256**, splitmix64 seeding) ---- */
static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

static uint64_t rng_next(uint64_t s[4])
{
    uint64_t r = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return r;
}

void pl_rng_seed(uint64_t s[4], uint64_t seed)
{
    for (int i = 0; i < 4; i++) {
        uint64_t z = (seed += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        s[i] = z ^ (z >> 31);
    }
}

/* standard normal deviates by Box-Muller, both of each pair used (the second one is kept) */
static double rng_gauss(vp_plant_t *pl)
{
    if (pl->gauss_have) {
        pl->gauss_have = 0;
        return pl->gauss_spare;
    }
    double u1 = ((rng_next(pl->rng) >> 11) + 0.5) * 0x1.0p-53;
    double u2 = (rng_next(pl->rng) >> 11) * 0x1.0p-53;
    double r = sqrt(-2.0 * log(u1)), a = TWO_PI * u2;
    pl->gauss_spare = r * sin(a);
    pl->gauss_have = 1;
    return r * cos(a);
}

/* ---- sensors ---- */
void pl_sample_sensors(vp_plant_t *pl)
{
    const vp_params_t *p = &pl->p;
    vp_sensors_t *s = &pl->sens;
    uint32_t cpr = vp_params_counts_per_rev(p);
    for (int i = 0; i < 2; i++) {
        double c = pl->phf[i] * (double)cpr / TWO_PI;
        uint32_t frac = (uint32_t)floor(c);
        if (frac >= cpr) {
            frac = cpr - 1;
        }
        /* an interpolating input: a capture timer on the edges gives the time since the last
         * edge over the time between the last two, the place within the count at a speed
         * that is constant over one count (forward from the count, backward from the next one
         * up: the same place); truncated to 1/16 */
        double part = p->enc_interp ? floor((c - (double)frac) * 16.0) : 0.0;
        s->enc_sub[i] = (uint8_t)(part < 0.0 ? 0.0 : part > 15.0 ? 15.0 : part);
        s->enc_count[i] =
            p->enc_count0[i] + (uint32_t)((uint64_t)pl->rev[i] * (uint64_t)cpr) + frac;
        s->enc_index[i] = (uint8_t)(p->enc_index && pl->rev[i] != pl->rev_io_start[i]);
        pl->rev_io_start[i] = pl->rev[i];
    }
    s->acc_new = 0;
    /* a sample is due at the first I/O read at or after its time. t and next_acc_t are sums of
     * different increments (h, 1/rate): a tolerance of 1e-9 h let the rounding decide, which
     * at 500 Hz on a 1 kHz tick now and then moved the sampling by one tick (two samples 1 ms
     * apart); 1e-3 h is far above the rounding and far below any real offset */
    if (p->acc_enable && pl->t - pl->next_acc_t > 1.0 / p->acc_rate) {
        pl->next_acc_t = pl->t; /* switched on after a pause (event): sample now, then on rate */
    }
    if (p->acc_enable && pl->t >= pl->next_acc_t - 1e-3 * p->h) {
        s->acc_new = 1;
        s->acc_sat = 0;
        double full = ldexp(1.0, p->acc_bits - 1);
        for (int j = 0; j < 2; j++) {
            double g = pl->acc_f[j] + (j == 1 && p->acc_gravity ? 1.0 : 0.0);
            if (pl->d.acc_sigma_g > 0) {
                g += pl->d.acc_sigma_g * rng_gauss(pl);
            }
            double n = floor(g / pl->d.acc_lsb + 0.5);
            if (n > full - 1) {
                n = full - 1;
                s->acc_sat = 1;
            } else if (n < -full) {
                n = -full;
                s->acc_sat = 1;
            }
            s->acc_raw[j] = (int16_t)n;
        }
        pl->next_acc_t += 1.0 / p->acc_rate;
    }
    if (p->disp_enable) {
        for (int j = 0; j < 2; j++) {
            s->disp[j] = pl->q[j] + (p->disp_noise > 0 ? p->disp_noise * rng_gauss(pl) : 0.0);
        }
    } else {
        s->disp[0] = s->disp[1] = 0.0;
    }
}
