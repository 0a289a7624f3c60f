/* vp-fw's own timer (fwhost.h, "own timer"): the controller's tick deadlines at its own clock
 * rate (ppm off the plant's, a random phase, a time scale), lateness and overruns counted, and
 * its phase pulled toward the plant's SYNCs when asked to (align). No I/O: the program gives it
 * the time. */
#include "fwhost.h"

#include <math.h>
#include <string.h>

void fwhost_timer_init(fwhost_timer_t *t, uint64_t now_ns, uint32_t io_us, double time_scale,
                       double ppm, double phase)
{
    memset(t, 0, sizeof *t);
    t->io_us = io_us;
    t->time_scale = time_scale;
    t->ppm = ppm;
    t->phase = phase;
    t->period_ns = (double)io_us * 1e3 / (time_scale * (1.0 + ppm * 1e-6));
    t->t0_ns = now_ns + (uint64_t)(phase * t->period_ns);
}

uint64_t fwhost_timer_deadline_ns(const fwhost_timer_t *t)
{
    return t->t0_ns + (uint64_t)((double)t->k * t->period_ns);
}

void fwhost_timer_sync(fwhost_timer_t *t, uint64_t now_ns)
{
    if (!t->align) {
        return;
    }
    const double per = t->period_ns;
    /* the next step's due time against the wanted one, wrapped into [-P/2, P/2) */
    double err = (double)(int64_t)(fwhost_timer_deadline_ns(t) - now_ns) - 0.5 * per;
    err -= per * floor(err / per + 0.5);
    t->last_err_ns = err;
    if (++t->syncs > 100u && fabs(err) > t->max_err_ns) {
        t->max_err_ns = fabs(err);
    }
    /* a tenth of the error per SYNC (the arrival jitter averages out over ten ticks), at
     * most a 50th of a period: no step is skipped or doubled by a correction */
    double d = 0.1 * err;
    const double lim = per / 50.0;
    d = d > lim ? lim : (d < -lim ? -lim : d);
    t->t0_ns = (uint64_t)((double)t->t0_ns - d);
    t->trim_ns -= d;
}

uint64_t fwhost_timer_fire(fwhost_timer_t *t, uint64_t now_ns)
{
    const uint64_t due = fwhost_timer_deadline_ns(t);
    const int64_t late = now_ns > due ? (int64_t)(now_ns - due) : 0;
    uint64_t k = t->k;
    if ((double)late > t->period_ns / 5.0) {
        t->late++;
    }
    if (late > t->max_late_ns) {
        t->max_late_ns = late;
    }
    if ((double)late >=
        t->period_ns) { /* blocked for a period or more: the missed steps are gone */
        uint64_t now_k = (uint64_t)((double)(now_ns - t->t0_ns) / t->period_ns);
        t->overruns++;
        t->skipped += now_k - k;
        k = now_k;
    }
    t->k = k + 1u;
    t->steps++;
    return k;
}
