/*
 * physics/waveform.h: periodic piecewise-linear pressure signals.
 *
 * A waveform is a list of corners (t_k, p_k), k = 0..n-1, with t_0 = 0 and
 * t_{n-1} = T (the period), linear in between and repeated with period T
 * (two corners at the same time make a jump, as a zero-length rise does),
 * then shifted later in time by `delay`:
 *     P(t) = f((t - delay) mod T),  f piecewise linear through the corners.
 * If p_0 != p_{n-1} the signal jumps at every period boundary; P is taken
 * right-continuous there.  Units: t in s, p in Pa.
 */
#ifndef MORPHO_WAVEFORM_H
#define MORPHO_WAVEFORM_H

#include "physics/limits.h"

#include "base/error.h"
#include "morpho/scene.h" /* mo_trapezoid_def */

/**
 * Largest magnitude of any time of a waveform (a duration, a point's time,
 * the period, the delay), s.  An actuation cycle or delay of more than
 * 1e6 s (11.6 days) is no soft-actuator signal, and below it every time is
 * a double to better than 1.2e-10 s (the spacing of doubles at 1e6), so
 * period folds and corner times stay exact far below any solver step.
 * Larger times (a `fall` of 1e308) are refused at load.
 */
#define MO_WAVEFORM_MAX_TIME 1e6

/**
 * Shortest period, s: ten spacings of doubles at MO_WAVEFORM_MAX_TIME
 * (1.2e-10 s), so that the cycle boundaries stay distinct at every time a
 * waveform allows.  A period of 1e-300 s made CVODE's stop time fall
 * behind its start; no soft actuator cycles in under a nanosecond.
 */
#define MO_WAVEFORM_MIN_PERIOD 1e-9

/** An immutable periodic piecewise-linear signal. */
typedef struct mo_waveform {
  int n;          /**< number of corners (>= 2) */
  double *t;      /**< corner times in [0, period], non-decreasing, s */
  double *p;      /**< corner values, Pa */
  double period;  /**< T = t[n-1] - t[0], s */
  double delay;   /**< time shift, s */
} mo_waveform;

/** Defaults: low 0, high 0, all durations 0, no delay. */
mo_trapezoid_def mo_trapezoid_default(void);

/** Build a trapezoid.  Its period must be > 0. */
int mo_waveform_trapezoid(const mo_trapezoid_def *def, mo_waveform **out, mo_error *err);

/**
 * Build from points (t_k, p_k) with strictly increasing t; the period is
 * t_{n-1} - t_0 and times are stored relative to t_0.  A nonzero t_0 is
 * folded into the delay, so the signal is exactly the given points repeated.
 */
int mo_waveform_points(int n, const double *t, const double *p, double delay,
                       mo_waveform **out, mo_error *err);

/** Free a waveform; NULL is a no-op. */
void mo_waveform_free(mo_waveform *w);

/** P(t), right-continuous at jumps. */
double mo_waveform_eval(const mo_waveform *w, double t);

/** dP/dt just after t (right derivative). */
double mo_waveform_slope(const mo_waveform *w, double t);

/**
 * Corner times of the shifted, repeated signal in [t_begin, t_end), in
 * increasing order.  Writes at most cap of them into out and returns how
 * many there are in total (so a call with cap 0 sizes the buffer).
 */
int mo_waveform_corners(const mo_waveform *w, double t_begin, double t_end, double *out, int cap);

/** Minimum and maximum of P over a period. */
void mo_waveform_range(const mo_waveform *w, double *pmin, double *pmax);

#endif
