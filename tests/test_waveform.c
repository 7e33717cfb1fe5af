/*
 * test_waveform.c: periodic piecewise-linear pressure signals
 * (physics/waveform.h): trapezoid corners, zero-length phases, delay,
 * periodicity, point lists with t0 != 0 and a jump, corner listing and range.
 */
#include <stdio.h>
#include <string.h>

#include "physics/waveform.h"
#include "testutil.h"

/* Values are linear interpolations of corner values of order 3e5 Pa at
 * times of order 1e2 s: rounding of t (~1e-14 s) times slopes of at most
 * 3e5 Pa/s gives ~1e-8 Pa; 1e-6 Pa absolute is a safe bound. */
#define PTOL 1e-6

static mo_waveform *trap(double low, double high, double rise, double hold, double fall,
                         double rest, double delay) {
  mo_trapezoid_def d = mo_trapezoid_default();
  d.low = low;
  d.high = high;
  d.rise = rise;
  d.hold = hold;
  d.fall = fall;
  d.rest = rest;
  d.delay = delay;
  mo_waveform *w = NULL;
  mo_error err;
  CHECK_OK(mo_waveform_trapezoid(&d, &w, &err), err);
  return w;
}

static void test_defaults(void) {
  mo_trapezoid_def d = mo_trapezoid_default();
  CHECK(d.low == 0.0 && d.high == 0.0);
  CHECK(d.rise == 0.0 && d.hold == 0.0 && d.fall == 0.0 && d.rest == 0.0);
  CHECK(d.delay == 0.0);
}

static void test_trapezoid(void) {
  /* low 0, high 3e5, rise 1, hold 12, fall 5, rest 0: period 18, corners
   * (0, 0), (1, 3e5), (13, 3e5), (18, 0); the zero rest is dropped. */
  mo_waveform *w = trap(0.0, 3e5, 1.0, 12.0, 5.0, 0.0, 0.0);
  if (!w) return;
  CHECK(w->period == 18.0);
  CHECK(w->delay == 0.0);
  CHECK(w->n == 4);
  if (w->n == 4) {
    const double T[4] = {0, 1, 13, 18}, P[4] = {0, 3e5, 3e5, 0};
    for (int i = 0; i < 4; ++i) {
      CHECK(w->t[i] == T[i]);
      CHECK(w->p[i] == P[i]);
    }
  }
  /* values at corners and inside each phase */
  CHECK_CLOSE(mo_waveform_eval(w, 0.0), 0.0, 0.0, PTOL);
  CHECK_CLOSE(mo_waveform_eval(w, 0.5), 1.5e5, 0.0, PTOL);
  CHECK_CLOSE(mo_waveform_eval(w, 1.0), 3e5, 0.0, PTOL);
  CHECK_CLOSE(mo_waveform_eval(w, 10.0), 3e5, 0.0, PTOL);
  CHECK_CLOSE(mo_waveform_eval(w, 13.0), 3e5, 0.0, PTOL);
  CHECK_CLOSE(mo_waveform_eval(w, 15.5), 1.5e5, 0.0, PTOL);
  CHECK_CLOSE(mo_waveform_eval(w, 17.0), 0.6e5, 0.0, PTOL);
  CHECK_CLOSE(mo_waveform_eval(w, 18.0), 0.0, 0.0, PTOL);
  /* right slopes: 3e5 Pa/s rising, 0 holding, -6e4 Pa/s falling; at a
   * corner the slope of the phase that starts there (exact: one division) */
  CHECK(mo_waveform_slope(w, 0.0) == 3e5);
  CHECK(mo_waveform_slope(w, 0.5) == 3e5);
  CHECK(mo_waveform_slope(w, 1.0) == 0.0);
  CHECK(mo_waveform_slope(w, 10.0) == 0.0);
  CHECK(mo_waveform_slope(w, 13.0) == -6e4);
  CHECK(mo_waveform_slope(w, 15.5) == -6e4);
  CHECK(mo_waveform_slope(w, 18.0) == 3e5);
  CHECK(mo_waveform_slope(w, -0.5) == -6e4);
  double lo = 1, hi = 0;
  mo_waveform_range(w, &lo, &hi);
  CHECK(lo == 0.0 && hi == 3e5);
  mo_waveform_range(w, NULL, &hi); /* either output may be NULL */
  mo_waveform_range(w, &lo, NULL);

  /* periodicity: eval(t + k T) == eval(t) */
  const double ts[] = {0.0, 0.25, 0.999, 1.0, 7.3, 13.0, 14.2, 17.99};
  for (size_t i = 0; i < sizeof ts / sizeof ts[0]; ++i) {
    double ref = mo_waveform_eval(w, ts[i]);
    for (int k = -3; k <= 5; ++k)
      CHECK_CLOSE(mo_waveform_eval(w, ts[i] + k * 18.0), ref, 0.0, PTOL);
  }
  mo_waveform_free(w);
  mo_waveform_free(NULL);
}

static int strictly_increasing(const double *x, int n) {
  for (int i = 1; i < n; ++i)
    if (!(x[i] > x[i - 1])) return 0;
  return 1;
}

static void test_zero_phases(void) {
  /* hold 0: a triangle, 3 corners */
  mo_waveform *w = trap(1e5, 2e5, 2.0, 0.0, 3.0, 1.0, 0.0);
  if (w) {
    CHECK(w->n == 4);
    CHECK(w->period == 6.0);
    for (int i = 1; i < w->n; ++i) CHECK(w->t[i] > w->t[i - 1]);
    CHECK_CLOSE(mo_waveform_eval(w, 2.0), 2e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 3.5), 1.5e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 5.5), 1e5, 0.0, PTOL);
    mo_waveform_free(w);
  }
  /* rest 0 and hold 0 together: a sawtooth up and down */
  w = trap(0.0, 1e5, 1.0, 0.0, 1.0, 0.0, 0.0);
  if (w) {
    CHECK(w->n == 3);
    CHECK(w->period == 2.0);
    CHECK_CLOSE(mo_waveform_eval(w, 1.5), 0.5e5, 0.0, PTOL);
    mo_waveform_free(w);
  }
  /* rise 0: the pressure steps up to `high` at the start of each period and
   * holds it for the whole hold phase (a zero-length phase is an
   * instantaneous change, not a ramp over the next phase).
   * low 1e5, high 2e5, rise 0, hold 2, fall 1, rest 1 (period 4):
   *   P = 2e5 on [0, 2), ramps to 1e5 on [2, 3), 1e5 on [3, 4). */
  w = trap(1e5, 2e5, 0.0, 2.0, 1.0, 1.0, 0.0);
  if (w) {
    CHECK(w->period == 4.0);
    /* the step is two corners at one time (a jump): times non-decreasing */
    for (int i = 1; i < w->n; ++i) CHECK(w->t[i] >= w->t[i - 1]);
    CHECK_CLOSE(mo_waveform_eval(w, 0.0), 2e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 1.0), 2e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 2.5), 1.5e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 3.5), 1e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 4.0), 2e5, 0.0, PTOL);
    CHECK(mo_waveform_slope(w, 1.0) == 0.0);
    /* corners over three periods: each kink once, strictly increasing
     * (the step at the period start is one corner, not two) */
    double c[32];
    int nc = mo_waveform_corners(w, 0.0, 12.0, c, 32);
    CHECK(nc == 9); /* 0, 2, 3 in each period */
    CHECK(strictly_increasing(c, nc < 32 ? nc : 32));
    mo_waveform_free(w);
  }
  /* fall 0: the pressure drops to `low` at the end of the hold and rests
   * there.  low 0, high 3e5, rise 1, hold 2, fall 0, rest 1 (period 4):
   *   P ramps 0 -> 3e5 on [0, 1), 3e5 on [1, 3), 0 on [3, 4). */
  w = trap(0.0, 3e5, 1.0, 2.0, 0.0, 1.0, 0.0);
  if (w) {
    CHECK(w->period == 4.0);
    CHECK_CLOSE(mo_waveform_eval(w, 0.5), 1.5e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 2.0), 3e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 3.0), 0.0, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 3.5), 0.0, 0.0, PTOL);
    CHECK(mo_waveform_slope(w, 3.5) == 0.0);
    mo_waveform_free(w);
  }
  /* fall 0 and rest 0: a ramp with a jump back at the period boundary
   * (representable: p_first != p_last) */
  w = trap(0.0, 3e5, 1.0, 2.0, 0.0, 0.0, 0.0);
  if (w) {
    CHECK(w->n == 3);
    CHECK(w->period == 3.0);
    CHECK_CLOSE(mo_waveform_eval(w, 2.999), 3e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 3.0), 0.0, 0.0, PTOL);
    mo_waveform_free(w);
  }
}

static void test_delay(void) {
  mo_waveform *w0 = trap(0.0, 3e5, 1.0, 12.0, 5.0, 0.0, 0.0);
  mo_waveform *w1 = trap(0.0, 3e5, 1.0, 12.0, 5.0, 0.0, 2.5);
  mo_waveform *w2 = trap(0.0, 3e5, 1.0, 12.0, 5.0, 0.0, -7.25);
  if (w0 && w1 && w2) {
    CHECK(w1->delay == 2.5);
    for (double t = -40.0; t <= 60.0; t += 0.37) {
      CHECK_CLOSE(mo_waveform_eval(w1, t), mo_waveform_eval(w0, t - 2.5), 0.0, PTOL);
      CHECK_CLOSE(mo_waveform_eval(w2, t), mo_waveform_eval(w0, t + 7.25), 0.0, PTOL);
      CHECK(mo_waveform_slope(w1, t) == mo_waveform_slope(w0, t - 2.5));
    }
    /* the delayed rise starts at 2.5 s; just before it the previous
     * period's fall is ending (rest 0): 0.5 s before, 3e4 Pa remain */
    CHECK_CLOSE(mo_waveform_eval(w1, 2.5), 0.0, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w1, 2.0), 3e4, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w1, 3.0), 1.5e5, 0.0, PTOL);
    /* t = 0 falls in the previous period's fall: 0.5 of the fall done at 15.5 */
    CHECK_CLOSE(mo_waveform_eval(w1, 0.0), mo_waveform_eval(w0, 15.5), 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w1, 0.0), 1.5e5, 0.0, PTOL);
  }
  mo_waveform_free(w0);
  mo_waveform_free(w1);
  mo_waveform_free(w2);
}

static void test_points(void) {
  /* points (2, 1e5), (3, 4e5), (5, 2e5): t0 = 2 is folded into the delay,
   * period 3; p_first != p_last: a jump from 2e5 back to 1e5 at every
   * period boundary, right-continuous. */
  const double t[3] = {2.0, 3.0, 5.0}, p[3] = {1e5, 4e5, 2e5};
  mo_waveform *w = NULL;
  mo_error err;
  CHECK_OK(mo_waveform_points(3, t, p, 0.5, &w, &err), err);
  if (!w) return;
  CHECK(w->n == 3);
  CHECK(w->period == 3.0);
  CHECK(w->delay == 2.5);
  CHECK(w->t[0] == 0.0 && w->t[1] == 1.0 && w->t[2] == 3.0);
  /* exactly the given points, shifted by 0.5 s and repeated */
  for (int k = -2; k <= 3; ++k) {
    double s = 0.5 + 3.0 * k;
    CHECK_CLOSE(mo_waveform_eval(w, 2.0 + s), 1e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 2.5 + s), 2.5e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 3.0 + s), 4e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 4.0 + s), 3e5, 0.0, PTOL);
    /* the jump: just before the boundary the value approaches p_last, at
     * the boundary it is p_first (slope 1e5 Pa/s: 1e-9 s before is within
     * 1e-4 Pa of p_last) */
    CHECK_CLOSE(mo_waveform_eval(w, 5.0 + s - 1e-9), 2e5, 0.0, 1e-3);
    CHECK_CLOSE(mo_waveform_eval(w, 5.0 + s), 1e5, 0.0, PTOL);
    CHECK(mo_waveform_slope(w, 2.2 + s) == 3e5);
    CHECK(mo_waveform_slope(w, 4.0 + s) == -1e5);
    CHECK(mo_waveform_slope(w, 5.0 + s) == 3e5);
  }
  double lo, hi;
  mo_waveform_range(w, &lo, &hi);
  CHECK(lo == 1e5 && hi == 4e5);

  /* corners of the points waveform: 2.5, 3.5 (+ 3k) */
  double c[16];
  int n = mo_waveform_corners(w, 0.0, 9.0, c, 16);
  CHECK(n == 6);
  if (n == 6) {
    const double want[6] = {0.5, 2.5, 3.5, 5.5, 6.5, 8.5};
    for (int i = 0; i < 6; ++i) CHECK_CLOSE(c[i], want[i], 0.0, 1e-12);
  }
  mo_waveform_free(w);

  /* two points: a pure sawtooth */
  const double t2[2] = {0.0, 2.0}, p2[2] = {0.0, 2e5};
  CHECK_OK(mo_waveform_points(2, t2, p2, 0.0, &w, &err), err);
  if (w) {
    CHECK_CLOSE(mo_waveform_eval(w, 1.0), 1e5, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 2.0), 0.0, 0.0, PTOL);
    CHECK_CLOSE(mo_waveform_eval(w, 3.5), 1.5e5, 0.0, PTOL);
    mo_waveform_free(w);
  }
}

static void test_corners(void) {
  mo_waveform *w = trap(0.0, 3e5, 1.0, 12.0, 5.0, 0.0, 0.0);
  if (w) {
    double c[64];
    /* [0, 54): three periods, corners 0, 1, 13 of each (18 is the next
     * period's 0); 54 itself is excluded (half-open) */
    int n = mo_waveform_corners(w, 0.0, 54.0, c, 64);
    CHECK(n == 9);
    if (n == 9) {
      const double want[9] = {0, 1, 13, 18, 19, 31, 36, 37, 49};
      for (int i = 0; i < 9; ++i) CHECK(c[i] == want[i]); /* exact: integers */
    }
    CHECK(strictly_increasing(c, n < 64 ? n : 64));
    /* sizing call: cap 0 writes nothing and returns the count */
    c[0] = -1.0;
    CHECK(mo_waveform_corners(w, 0.0, 54.0, c, 0) == 9);
    CHECK(c[0] == -1.0);
    CHECK(mo_waveform_corners(w, 0.0, 54.0, NULL, 0) == 9);
    /* cap smaller than the count: the first cap corners, total returned */
    double small[4] = {-1, -1, -1, -1};
    CHECK(mo_waveform_corners(w, 0.0, 54.0, small, 3) == 9);
    CHECK(small[0] == 0.0 && small[1] == 1.0 && small[2] == 13.0 && small[3] == -1.0);
    /* t_begin included, t_end excluded */
    CHECK(mo_waveform_corners(w, 1.0, 54.0, c, 64) == 8);
    CHECK(c[0] == 1.0);
    CHECK(mo_waveform_corners(w, 1.0, 54.0 + 1e-9, c, 64) == 9);
    CHECK(c[8] == 54.0);
    /* half-open at a corner inside a period too: [0, 13) has 0 and 1;
     * [0, 19) has 0, 1, 13, 18 but not 19; [13, 19) starts with 13 */
    CHECK(mo_waveform_corners(w, 0.0, 13.0, c, 64) == 2);
    CHECK(mo_waveform_corners(w, 0.0, 19.0, c, 64) == 4);
    CHECK(c[3] == 18.0);
    CHECK(mo_waveform_corners(w, 13.0, 19.0, c, 64) == 2);
    CHECK(c[0] == 13.0 && c[1] == 18.0);
    CHECK(mo_waveform_corners(w, 13.0, 13.0, c, 64) == 0); /* empty interval */
    CHECK(mo_waveform_corners(w, 14.0, 13.0, c, 64) == 0);
    CHECK(mo_waveform_corners(w, 2.0, 12.0, c, 64) == 0);  /* no corner inside */
    /* negative times */
    n = mo_waveform_corners(w, -20.0, 0.0, c, 64);
    CHECK(n == 3);
    if (n == 3) CHECK(c[0] == -18.0 && c[1] == -17.0 && c[2] == -5.0);
    mo_waveform_free(w);
  }
  /* with a delay of 2.5 s, over [0, 40): the previous period's fall corner
   * at -2.5 is outside; 2.5, 3.5, 15.5, 20.5, 21.5, 33.5, 38.5, 39.5 */
  w = trap(0.0, 3e5, 1.0, 12.0, 5.0, 0.0, 2.5);
  if (w) {
    double c[64];
    int n = mo_waveform_corners(w, 0.0, 40.0, c, 64);
    CHECK(n == 8);
    if (n == 8) {
      const double want[8] = {2.5, 3.5, 15.5, 20.5, 21.5, 33.5, 38.5, 39.5};
      for (int i = 0; i < 8; ++i) CHECK(c[i] == want[i]); /* exact in binary */
    }
    CHECK(strictly_increasing(c, n < 64 ? n : 64));
    /* over many periods: 3 corners per period, strictly increasing */
    double big[400];
    n = mo_waveform_corners(w, 100.0, 100.0 + 100 * 18.0, big, 400);
    CHECK(n == 300);
    CHECK(strictly_increasing(big, n < 400 ? n : 400));
    for (int i = 0; i < n && i < 400; ++i) CHECK(big[i] >= 100.0 && big[i] < 1900.0);
    mo_waveform_free(w);
  }
}

static void test_errors(void) {
  mo_error err;
  mo_waveform *w = (mo_waveform *)1;
  mo_trapezoid_def d = mo_trapezoid_default();
  d.high = 1e5;
  CHECK(mo_waveform_trapezoid(&d, &w, &err) == MO_ESCENE); /* period 0 */
  CHECK(w == NULL);
  CHECK(strstr(err.msg, "period") != NULL);
  d.rise = -1.0;
  d.hold = 2.0;
  w = (mo_waveform *)1;
  CHECK(mo_waveform_trapezoid(&d, &w, &err) == MO_ESCENE); /* negative phase */
  CHECK(w == NULL);
  d.rise = NAN;
  w = (mo_waveform *)1;
  CHECK(mo_waveform_trapezoid(&d, &w, &err) == MO_ESCENE);
  CHECK(w == NULL);

  const double t_eq[3] = {0.0, 1.0, 1.0}, t_dec[3] = {0.0, 2.0, 1.0}, p[3] = {0, 1, 2};
  w = (mo_waveform *)1;
  CHECK(mo_waveform_points(3, t_eq, p, 0.0, &w, &err) == MO_ESCENE);
  CHECK(w == NULL);
  w = (mo_waveform *)1;
  CHECK(mo_waveform_points(3, t_dec, p, 0.0, &w, &err) == MO_ESCENE);
  CHECK(w == NULL);
  w = (mo_waveform *)1;
  CHECK(mo_waveform_points(1, t_eq, p, 0.0, &w, &err) == MO_ESCENE); /* < 2 points */
  CHECK(w == NULL);
  const double t_nan[2] = {0.0, NAN};
  w = (mo_waveform *)1;
  CHECK(mo_waveform_points(2, t_nan, p, 0.0, &w, &err) == MO_ESCENE);
  CHECK(w == NULL);
  const double t_ok[2] = {0.0, 1.0};
  w = (mo_waveform *)1;
  CHECK(mo_waveform_points(2, t_ok, p, INFINITY, &w, &err) == MO_ESCENE); /* delay */
  CHECK(w == NULL);
}

int main(void) {
  TEST_INIT();
  test_defaults();
  test_trapezoid();
  test_zero_phases();
  test_delay();
  test_points();
  test_corners();
  test_errors();
  TEST_MAIN_END();
}
