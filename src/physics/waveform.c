/*
 * waveform.c: periodic piecewise-linear signals (see physics/waveform.h).
 * Evaluation folds t into one period with floor() and finds the corner
 * interval by binary search; corner times are exact multiples of the period
 * plus the stored corners, so stop times land exactly on the kinks.
 */
#include "physics/waveform.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

mo_trapezoid_def mo_trapezoid_default(void) {
  mo_trapezoid_def d = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  return d;
}

void mo_waveform_free(mo_waveform *w) {
  if (!w) return;
  free(w->t);
  free(w->p);
  free(w);
}

/* Every corner's pressure within MO_PRESSURE_MAX (-1: all are). */
static int pressure_out_of_range(int n, const double *p) {
  for (int i = 0; i < n; ++i)
    if (!(fabs(p[i]) <= MO_PRESSURE_MAX)) return i;
  return -1;
}

static int make_raw(int n, const double *t, const double *p, double delay, mo_waveform **out,
                    mo_error *err) {
  int bad = pressure_out_of_range(n, p);
  if (bad >= 0)
    return mo_fail(err, MO_ESCENE, "pressure %g Pa at t = %g s, expected |p| <= %g Pa (pressures are in Pa)", p[bad],
                   t[bad] - t[0], MO_PRESSURE_MAX);
  mo_waveform *w = calloc(1, sizeof *w);
  if (!w) return mo_fail(err, MO_ENOMEM, "out of memory");
  w->t = malloc((size_t)n * sizeof *w->t);
  w->p = malloc((size_t)n * sizeof *w->p);
  if (!w->t || !w->p) {
    mo_waveform_free(w);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  for (int i = 0; i < n; ++i) {
    w->t[i] = t[i] - t[0];
    w->p[i] = p[i];
  }
  w->n = n;
  w->period = w->t[n - 1];
  w->delay = delay + t[0];
  *out = w;
  return MO_OK;
}

int mo_waveform_points(int n, const double *t, const double *p, double delay,
                       mo_waveform **out, mo_error *err) {
  *out = NULL;
  if (n < 2) return mo_fail(err, MO_ESCENE, "%d point%s, expected at least 2 [t, p] points", n, n == 1 ? "" : "s");
  for (int i = 0; i < n; ++i) {
    if (!isfinite(t[i]) || !isfinite(p[i]))
      return mo_fail(err, MO_ESCENE, "point %d is not finite, expected finite [t, p]", i);
    if (fabs(t[i]) > MO_WAVEFORM_MAX_TIME)
      return mo_fail(err, MO_ESCENE, "point %d: time %g s, expected |t| <= %g s", i, t[i], MO_WAVEFORM_MAX_TIME);
    if (i > 0 && !(t[i] > t[i - 1]))
      return mo_fail(err, MO_ESCENE, "point %d: time %g s does not increase, expected strictly increasing times", i, t[i]);
  }
  if (!isfinite(delay) || fabs(delay) > MO_WAVEFORM_MAX_TIME)
    return mo_fail(err, MO_ESCENE, "delay %g s, expected |delay| <= %g s", delay, MO_WAVEFORM_MAX_TIME);
  if (t[n - 1] - t[0] > MO_WAVEFORM_MAX_TIME)
    return mo_fail(err, MO_ESCENE, "period %g s, expected at most %g s", t[n - 1] - t[0], MO_WAVEFORM_MAX_TIME);
  if (t[n - 1] - t[0] < MO_WAVEFORM_MIN_PERIOD)
    return mo_fail(err, MO_ESCENE, "period %g s, expected at least %g s", t[n - 1] - t[0], MO_WAVEFORM_MIN_PERIOD);
  return make_raw(n, t, p, delay, out, err);
}

int mo_waveform_trapezoid(const mo_trapezoid_def *d, mo_waveform **out, mo_error *err) {
  *out = NULL;
  double dur[4] = {d->rise, d->hold, d->fall, d->rest};
  double val[4] = {d->high, d->high, d->low, d->low};
  double t[5], p[5];
  int n = 0;
  t[n] = 0.0;
  p[n] = d->low;
  ++n;
  double now = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (!(dur[i] >= 0.0) || !(dur[i] <= MO_WAVEFORM_MAX_TIME))
      return mo_fail(err, MO_ESCENE, "phase %d has duration %g s, expected 0 to %g s", i, dur[i], MO_WAVEFORM_MAX_TIME);
    /* a zero-length rise or fall is a jump (two corners at one time); a
     * zero-length hold or rest adds nothing */
    if (dur[i] == 0.0 && val[i] == p[n - 1]) continue;
    now += dur[i];
    t[n] = now;
    p[n] = val[i];
    ++n;
  }
  if (!(now > 0.0)) return mo_fail(err, MO_ESCENE, "period is 0, expected rise + hold + fall + rest > 0");
  if (now > MO_WAVEFORM_MAX_TIME)
    return mo_fail(err, MO_ESCENE, "period %g s, expected rise + hold + fall + rest <= %g s", now, MO_WAVEFORM_MAX_TIME);
  if (now < MO_WAVEFORM_MIN_PERIOD)
    return mo_fail(err, MO_ESCENE, "period %g s, expected rise + hold + fall + rest >= %g s", now, MO_WAVEFORM_MIN_PERIOD);
  if (!isfinite(d->delay) || fabs(d->delay) > MO_WAVEFORM_MAX_TIME)
    return mo_fail(err, MO_ESCENE, "delay %g s, expected |delay| <= %g s", d->delay, MO_WAVEFORM_MAX_TIME);
  /* a jump at the very end is the wrap-around jump (p_last != p_0) */
  if (n >= 3 && t[n - 1] == t[n - 2]) --n;
  return make_raw(n, t, p, d->delay, out, err);
}

/* Fold t into [0, T) relative to the delayed origin. */
static double phase_of(const mo_waveform *w, double t) {
  double s = t - w->delay;
  double k = floor(s / w->period);
  double tau = s - k * w->period;
  if (tau < 0.0) tau = 0.0;
  if (tau >= w->period) tau = 0.0;
  return tau;
}

/* Index i with t[i] <= tau < t[i+1]. */
static int interval_of(const mo_waveform *w, double tau) {
  int lo = 0, hi = w->n - 1;
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    if (w->t[mid] <= tau)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

double mo_waveform_eval(const mo_waveform *w, double t) {
  double tau = phase_of(w, t);
  int i = interval_of(w, tau);
  double a = (tau - w->t[i]) / (w->t[i + 1] - w->t[i]);
  return w->p[i] + a * (w->p[i + 1] - w->p[i]);
}

double mo_waveform_slope(const mo_waveform *w, double t) {
  int i = interval_of(w, phase_of(w, t));
  return (w->p[i + 1] - w->p[i]) / (w->t[i + 1] - w->t[i]);
}

int mo_waveform_corners(const mo_waveform *w, double t_begin, double t_end, double *out, int cap) {
  int count = 0;
  if (!(t_end > t_begin)) return 0;
  double k0 = floor((t_begin - w->delay) / w->period) - 1.0;
  for (double k = k0;; k += 1.0) {
    double base = w->delay + k * w->period;
    if (base >= t_end) break;
    /* corner n-1 of period k is corner 0 of period k+1: skip it */
    for (int i = 0; i < w->n - 1; ++i) {
      if (i > 0 && w->t[i] == w->t[i - 1]) continue; /* a jump: one corner */
      double tc = base + w->t[i];
      if (tc >= t_begin && tc < t_end) {
        if (count < cap) out[count] = tc;
        if (count == INT_MAX) return count; /* saturated: the caller bounds the count first */
        ++count;
      }
    }
  }
  return count;
}

void mo_waveform_range(const mo_waveform *w, double *pmin, double *pmax) {
  double lo = w->p[0], hi = w->p[0];
  for (int i = 1; i < w->n; ++i) {
    if (w->p[i] < lo) lo = w->p[i];
    if (w->p[i] > hi) hi = w->p[i];
  }
  if (pmin) *pmin = lo;
  if (pmax) *pmax = hi;
}
