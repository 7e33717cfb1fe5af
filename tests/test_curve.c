/*
 * test_curve.c: actuator curves (physics/curve.h).
 *
 *  - Steffen interpolation against an independent implementation of
 *    Steffen's (1990) interior slopes and the cubic Hermite form;
 *  - exact knot values, no spurious extrema at a local maximum;
 *  - linear (C1) extrapolation beyond both ends;
 *  - rising branches of the shipped curves, branch queries, snapping and
 *    inversion p(v) = P on a branch;
 *  - the curve's own evaluation (interval hunt from the accelerator's cache,
 *    one cubic table) equals gsl_interp_eval / _eval_deriv bit for bit on the
 *    shipped curves, in random, sweeping and knot-hitting orders;
 *  - CSV reading: units, comments, blank lines, optional kappa, column
 *    order, and located error messages.
 */
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "physics/curve.h"
#include "testutil.h"

static double sgn(double x) { return (x > 0.0) - (x < 0.0); }

static double min3(double a, double b, double c) {
  double m = a < b ? a : b;
  return m < c ? m : c;
}

/* Steffen (1990) derivative at interior knot i (1 <= i <= n-2). */
static double steffen_slope(const double *x, const double *y, int i) {
  double hm = x[i] - x[i - 1], hp = x[i + 1] - x[i];
  double sm = (y[i] - y[i - 1]) / hm, sp = (y[i + 1] - y[i]) / hp;
  double p = (sm * hp + sp * hm) / (hm + hp);
  return (sgn(sm) + sgn(sp)) * min3(fabs(sm), fabs(sp), 0.5 * fabs(p));
}

/* Cubic Hermite on [x0, x1] with end values y0, y1 and end slopes d0, d1. */
static void hermite(double x0, double x1, double y0, double y1, double d0, double d1, double x,
                    double *y, double *dy) {
  double h = x1 - x0, t = (x - x0) / h;
  double h00 = (1 + 2 * t) * (1 - t) * (1 - t), h10 = t * (1 - t) * (1 - t);
  double h01 = t * t * (3 - 2 * t), h11 = t * t * (t - 1);
  *y = h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1;
  double g00 = 6 * t * t - 6 * t, g10 = 3 * t * t - 4 * t + 1;
  double g01 = -6 * t * t + 6 * t, g11 = 3 * t * t - 2 * t;
  *dy = (g00 * y0 + g01 * y1) / h + g10 * d0 + g11 * d1;
}

/* ---- Steffen interpolation ---------------------------------------------- */

static void test_steffen(void) {
  /* A small table in SI-like scales (volumes ~1e-7 m^3, pressures ~1e4 Pa)
   * with uneven intervals, a local maximum at knot 3 and a local minimum at
   * knot 4. */
  enum { N = 7 };
  const double X[N] = {0.0, 1.0, 2.5, 3.0, 4.5, 6.0, 7.0};
  const double Y[N] = {0.0, 2.0, 3.0, 5.0, 4.0, 4.5, 8.0};
  double v[N], p[N];
  for (int i = 0; i < N; ++i) {
    v[i] = X[i] * 1e-7;
    p[i] = Y[i] * 1e4;
  }
  mo_error err;
  mo_curve *c = NULL;
  CHECK_OK(mo_curve_make("table", N, v, p, NULL, &c, &err), err);
  if (!c) return;
  CHECK(c->n == N);
  CHECK(c->kappa == NULL);

  /* Exact values at the knots (the Hermite form reproduces y_i exactly at
   * the left end of each interval; at the last knot GSL evaluates the last
   * interval at t = 1: allow rounding, 1e-15 relative + 1e-12 Pa). */
  for (int i = 0; i < N; ++i) {
    double pv, d;
    mo_curve_pressure(c, NULL, v[i], &pv, &d);
    CHECK_CLOSE(pv, p[i], 1e-15, 1e-12);
  }

  /* Hand-computed Steffen slopes: knot 3 is a local maximum (secants +4e11
   * and -6.67e10 of opposite sign), so y'_3 = 0; knot 4 a local minimum. */
  double d3 = steffen_slope(v, p, 3), d4 = steffen_slope(v, p, 4);
  CHECK(d3 == 0.0);
  CHECK(d4 == 0.0);
  /* knot 2 by hand: h1 = 1.5e-7, h2 = 0.5e-7, secants s1 = 1e4/1.5e-7 =
   * 6.67e10 and s2 = 2e4/0.5e-7 = 4e11 (same sign), p = (s1 h2 + s2 h1) /
   * (h1 + h2) = 3.17e11, so min(|s1|, |s2|, |p|/2) = s1 and y'_2 = 2 s1
   * (1e-14: a few roundings) */
  {
    double s1 = 1e4 / 1.5e-7;
    CHECK_CLOSE(steffen_slope(v, p, 2), 2.0 * s1, 1e-14, 0.0);
    double d2;
    mo_curve_pressure(c, NULL, v[2], NULL, &d2);
    CHECK_CLOSE(d2, 2.0 * s1, 1e-12, 0.0); /* and the library agrees */
  }

  /* Interior intervals [1,2], [2,3], [3,4], [4,5]: both end slopes come from
   * the interior rule (the end intervals [0,1] and [5,6] depend on GSL's
   * boundary rule and are not compared).  The library (GSL) stores the
   * cubic in power form, the reference is in Hermite basis form: they agree
   * up to rounding, 1e-12 relative to the pressure scale (1e4 Pa) and to
   * the slope scale (|secant| ~ 4e11 Pa/m^3). */
  const double pscale = 5e4, dscale = 4e11;
  for (int i = 1; i <= N - 3; ++i) {
    double di = steffen_slope(v, p, i), dj = steffen_slope(v, p, i + 1);
    const double frac[] = {0.1, 0.25, 0.5, 0.618, 0.9, 0.999};
    for (size_t k = 0; k < sizeof frac / sizeof frac[0]; ++k) {
      double x = v[i] + frac[k] * (v[i + 1] - v[i]);
      double yr, dyr, yl, dyl;
      hermite(v[i], v[i + 1], p[i], p[i + 1], di, dj, x, &yr, &dyr);
      mo_curve_pressure(c, NULL, x, &yl, &dyl);
      CHECK_CLOSE(yl, yr, 0.0, 1e-12 * pscale);
      CHECK_CLOSE(dyl, dyr, 0.0, 1e-12 * dscale);
    }
    /* end slopes of the interval as returned by the library (at the knots) */
    double dl;
    mo_curve_pressure(c, NULL, v[i], NULL, &dl);
    CHECK_CLOSE(dl, di, 0.0, 1e-12 * dscale);
  }
  /* the same with an accelerator (must not change anything) */
  {
    gsl_interp_accel *acc = gsl_interp_accel_alloc();
    double x = v[2] + 0.3 * (v[3] - v[2]), y1, y2;
    mo_curve_pressure(c, acc, x, &y1, NULL);
    mo_curve_pressure(c, NULL, x, &y2, NULL);
    CHECK(y1 == y2);
    gsl_interp_accel_free(acc);
  }

  /* The local maximum of the data (knot 3, 5e4 Pa) is a maximum of the
   * interpolant: derivative 0 there and no value above it nearby (Steffen
   * is monotone on each interval; 4 ulp allowance for rounding of the power
   * form evaluated from the other end of the left interval). */
  {
    double pk, dk;
    mo_curve_pressure(c, NULL, v[3], &pk, &dk);
    CHECK(dk == 0.0);
    CHECK(pk == p[3]);
    double worst = -INFINITY;
    for (int k = 1; k <= 400; ++k) {
      double x = v[2] + (v[4] - v[2]) * k / 401.0, y;
      mo_curve_pressure(c, NULL, x, &y, NULL);
      if (y > worst) worst = y;
    }
    CHECK(worst <= p[3] * (1.0 + 4.0 * DBL_EPSILON));
    /* and the interpolant between knots 3 and 4 stays within [p4, p3] */
    for (int k = 0; k <= 100; ++k) {
      double x = v[3] + (v[4] - v[3]) * k / 100.0, y;
      mo_curve_pressure(c, NULL, x, &y, NULL);
      CHECK(y <= p[3] * (1.0 + 4.0 * DBL_EPSILON) && y >= p[4] * (1.0 - 4.0 * DBL_EPSILON));
    }
  }

  /* ---- linear extrapolation ---- */
  {
    /* End slopes of the spline itself (GSL's boundary derivative) */
    double dlo = gsl_interp_eval_deriv(c->ip, c->v, c->p, v[0], NULL);
    double dhi = gsl_interp_eval_deriv(c->ip, c->v, c->p, v[N - 1], NULL);
    CHECK(dlo > 0.0 && dhi > 0.0); /* both ends rise: no secant fallback */
    CHECK(c->dp_lo == dlo);
    CHECK(c->dp_hi == dhi);
    double xs_lo[2] = {v[0] - 0.5e-7, v[0] - 3.0e-7};
    double xs_hi[2] = {v[N - 1] + 0.25e-7, v[N - 1] + 5.0e-7};
    double sl[2], sh[2];
    for (int k = 0; k < 2; ++k) {
      double y, d;
      CHECK(mo_curve_outside(c, xs_lo[k]));
      mo_curve_pressure(c, NULL, xs_lo[k], &y, &d);
      sl[k] = (y - p[0]) / (xs_lo[k] - v[0]);
      CHECK(d == dlo);
      CHECK(mo_curve_outside(c, xs_hi[k]));
      mo_curve_pressure(c, NULL, xs_hi[k], &y, &d);
      sh[k] = (y - p[N - 1]) / (xs_hi[k] - v[N - 1]);
      CHECK(d == dhi);
    }
    /* collinear with the end knot and along the end slope: exact up to the
     * rounding of one multiply-add and a division, 1e-12 relative */
    CHECK_CLOSE(sl[0], sl[1], 1e-12, 0.0);
    CHECK_CLOSE(sl[0], dlo, 1e-12, 0.0);
    CHECK_CLOSE(sh[0], sh[1], 1e-12, 0.0);
    CHECK_CLOSE(sh[0], dhi, 1e-12, 0.0);
    /* C1 at the ends: the inside derivative just inside matches (the cubic's
     * slope changes by O(h |p''|) over 1e-6 of an interval: 1e-4 relative) */
    double din;
    mo_curve_pressure(c, NULL, v[0] + 1e-13, NULL, &din);
    CHECK_CLOSE(din, dlo, 1e-4, 0.0);
    mo_curve_pressure(c, NULL, v[N - 1] - 1e-13, NULL, &din);
    CHECK_CLOSE(din, dhi, 1e-4, 0.0);
    /* inside and on the ends is not "outside" */
    CHECK(!mo_curve_outside(c, v[0]));
    CHECK(!mo_curve_outside(c, v[N - 1]));
    CHECK(!mo_curve_outside(c, 0.5 * (v[2] + v[3])));
    /* curve without kappa: kappa 0 everywhere */
    double k = 1.0, dk = 1.0;
    mo_curve_kappa(c, NULL, v[2], &k, &dk);
    CHECK(k == 0.0 && dk == 0.0);
    CHECK_CLOSE(mo_curve_volume_range(c), 7e-7, 1e-15, 0.0);
  }
  /* this table has rising runs 0..3 and 4..6 */
  CHECK(c->nbranch == 2);
  mo_curve_free(c);
  mo_curve_free(NULL);

  /* a flat segment (equal pressures at knots 1 and 2) is not rising: it
   * separates two branches, [0, 1] and [2, 4] */
  {
    const double fv[5] = {0.0, 1e-7, 2e-7, 3e-7, 4e-7}, fp[5] = {0.0, 1e5, 1e5, 2e5, 3e5};
    mo_curve *f = NULL;
    CHECK_OK(mo_curve_make("flat", 5, fv, fp, NULL, &f, &err), err);
    if (f) {
      CHECK(f->nbranch == 2);
      if (f->nbranch == 2) {
        CHECK(f->branch[0].k_lo == 0 && f->branch[0].k_hi == 1);
        CHECK(f->branch[1].k_lo == 2 && f->branch[1].k_hi == 4);
        CHECK(f->branch[0].p_hi == 1e5 && f->branch[1].p_lo == 1e5);
        CHECK(mo_curve_branch_at(f, 1.5e-7) == -1);
      }
      mo_curve_free(f);
    }
  }
}

/* ---- branches of the shipped curves ------------------------------------- */

static mo_curve *load_shipped(const char *name) {
  const char *src = getenv("MORPHO_SOURCE");
  char path[4096];
  snprintf(path, sizeof path, "%s/problems/actuators/%s.csv", src ? src : "..", name);
  mo_error err;
  mo_curve *c = NULL;
  CHECK_OK(mo_curve_load(path, name, &c, &err), err);
  return c;
}

static void check_inversion(const mo_curve *c, int b, double P) {
  gsl_interp_accel *acc = gsl_interp_accel_alloc();
  double v = mo_curve_volume_on_branch(c, acc, b, P), pv;
  mo_curve_pressure(c, acc, v, &pv, NULL);
  /* Newton to machine precision in v: the residual in p is |p'| eps |v|,
   * well below 1e-9 relative (plus 1e-9 Pa for P near 0) */
  CHECK_CLOSE(pv, P, 1e-9, 1e-9);
  if (mo_curve_branch_at(c, v) != b)
    fprintf(stderr, "  inversion of P = %g on branch %d gave v = %g on branch %d\n", P, b, v,
            mo_curve_branch_at(c, v));
  CHECK(mo_curve_branch_at(c, v) == b);
  gsl_interp_accel_free(acc);
}

static void test_branches(void) {
  mo_curve *c = load_shipped("NM-low");
  if (c) {
    CHECK(c->n == 19);
    CHECK(c->kappa != NULL);
    CHECK(c->nbranch == 2);
    if (c->nbranch == 2) {
      const mo_branch *b0 = &c->branch[0], *b1 = &c->branch[1];
      CHECK(b0->k_lo == 0 && b0->k_hi == 6);
      CHECK(b1->k_lo == 10 && b1->k_hi == 18);
      /* peak knot 0.200 ml, 215 kPa; valley knot 0.800 ml, 135 kPa (values
       * are the file's numbers times the unit factor: same operations) */
      CHECK(b0->v_hi == 0.200 * 1e-6);
      CHECK(b0->p_hi == 215.0 * 1e3);
      CHECK(b1->v_lo == 0.800 * 1e-6);
      CHECK(b1->p_lo == 135.0 * 1e3);
      CHECK(b0->p_lo == -INFINITY && b0->v_lo == -INFINITY);
      CHECK(b1->p_hi == INFINITY && b1->v_hi == INFINITY);

      CHECK(mo_curve_branch_at(c, 0.1e-6) == 0);
      CHECK(mo_curve_branch_at(c, 0.200e-6) == 0);
      CHECK(mo_curve_branch_at(c, -1e-6) == 0); /* extrapolated below */
      CHECK(mo_curve_branch_at(c, 0.5e-6) == -1); /* unstable (falling) */
      CHECK(mo_curve_branch_at(c, 0.79e-6) == -1);
      CHECK(mo_curve_branch_at(c, 0.800e-6) == 1);
      CHECK(mo_curve_branch_at(c, 1.2e-6) == 1);
      CHECK(mo_curve_branch_at(c, 5e-6) == 1); /* extrapolated above */

      CHECK(mo_curve_branch_for_pressure(c, -1e4) == 0);
      CHECK(mo_curve_branch_for_pressure(c, 100e3) == 0);
      CHECK(mo_curve_branch_for_pressure(c, 180e3) == 0); /* both: lowest */
      CHECK(mo_curve_branch_for_pressure(c, 215e3) == 0);
      CHECK(mo_curve_branch_for_pressure(c, 216e3) == 1);
      CHECK(mo_curve_branch_for_pressure(c, 1e6) == 1);

      CHECK(mo_curve_snap_target(c, 0, 215e3, +1) == 1);
      CHECK(mo_curve_snap_target(c, 0, 216e3, +1) == 1);
      CHECK(mo_curve_snap_target(c, 1, 135e3, -1) == 0);
      CHECK(mo_curve_snap_target(c, 1, 134e3, -1) == 0);
      CHECK(mo_curve_snap_target(c, 1, 400e3, +1) == -1); /* none above the last */
      CHECK(mo_curve_snap_target(c, 0, 100e3, -1) == -1); /* none below the first */

      const double Ps0[] = {-5e4, 0.0, 1e3, 52.4e3, 75e3, 150e3, 180e3, 210e3, 214.999e3, 215e3};
      for (size_t i = 0; i < sizeof Ps0 / sizeof Ps0[0]; ++i) check_inversion(c, 0, Ps0[i]);
      const double Ps1[] = {135e3, 135.001e3, 137e3, 150e3, 180e3, 215e3, 300e3, 320e3, 400e3};
      for (size_t i = 0; i < sizeof Ps1 / sizeof Ps1[0]; ++i) check_inversion(c, 1, Ps1[i]);
      /* 180 kPa has two stable volumes: one on each branch */
      double va = mo_curve_volume_on_branch(c, NULL, 0, 180e3);
      double vb = mo_curve_volume_on_branch(c, NULL, 1, 180e3);
      CHECK(va > 0.060e-6 && va < 0.090e-6); /* between knots 3 and 4 */
      CHECK(vb > 1.250e-6 && vb < 1.400e-6);
      /* at knots: exact knot volumes */
      CHECK(mo_curve_volume_on_branch(c, NULL, 1, 150e3) == 1.100 * 1e-6);
      CHECK(mo_curve_volume_on_branch(c, NULL, 0, 215e3) == 0.200 * 1e-6);
    }
    mo_curve_free(c);
  }

  c = load_shipped("M");
  if (c) {
    CHECK(c->nbranch == 1);
    if (c->nbranch == 1) {
      CHECK(c->branch[0].k_lo == 0 && c->branch[0].k_hi == c->n - 1);
      CHECK(c->branch[0].p_lo == -INFINITY && c->branch[0].p_hi == INFINITY);
      CHECK(mo_curve_branch_for_pressure(c, 1e5) == 0);
      CHECK(mo_curve_snap_target(c, 0, 1e9, +1) == -1);
      check_inversion(c, 0, 125e3);
      check_inversion(c, 0, 250e3);
      check_inversion(c, 0, 500e3);
    }
    mo_curve_free(c);
  }

  c = load_shipped("NM-high");
  if (c) {
    CHECK(c->nbranch == 2);
    if (c->nbranch == 2) {
      CHECK(c->branch[0].v_hi == 0.130 * 1e-6);
      CHECK(c->branch[0].p_hi == 250.0 * 1e3);
      CHECK(c->branch[1].v_lo == 0.850 * 1e-6);
      CHECK(c->branch[1].p_lo == 95.0 * 1e3);
      CHECK(c->branch[0].p_lo == -INFINITY && c->branch[1].p_hi == INFINITY);
      CHECK(mo_curve_snap_target(c, 0, 250e3, +1) == 1);
      CHECK(mo_curve_snap_target(c, 1, 95e3, -1) == 0);
      check_inversion(c, 0, 245e3);
      check_inversion(c, 1, 96e3);
      check_inversion(c, 1, 250e3);
    }
    mo_curve_free(c);
  }
}

/* ---- CSV reading ---------------------------------------------------------- */

static void write_file(const char *path, const char *text) {
  FILE *fp = fopen(path, "w");
  CHECK(fp != NULL);
  if (!fp) return;
  fputs(text, fp);
  fclose(fp);
}

/* Reference curve in SI: v = {0, 1, 2, 3} x 1e-7 m^3, p = {0, 5, 7, 12} x 1e4
 * Pa, kappa = {0, 2, 5, 9} 1/m.  Loading the same numbers in any unit must
 * give these values: one correctly rounded decimal conversion and one
 * multiply by the unit factor, 1e-15 relative. */
static const double REF_V[4] = {0.0, 1e-7, 2e-7, 3e-7};
static const double REF_P[4] = {0.0, 5e4, 7e4, 12e4};
static const double REF_K[4] = {0.0, 2.0, 5.0, 9.0};

static void check_ref(const char *what, const mo_curve *c, int with_kappa, double pfac) {
  if (!c) {
    fprintf(stderr, "  %s: no curve\n", what);
    CHECK(c != NULL);
    return;
  }
  CHECK(c->n == 4);
  if (c->n != 4) return;
  for (int i = 0; i < 4; ++i) {
    CHECK_CLOSE(c->v[i], REF_V[i], 1e-15, 0.0);
    CHECK_CLOSE(c->p[i], REF_P[i] * pfac, 1e-15, 0.0);
  }
  if (with_kappa) {
    CHECK(c->kappa != NULL);
    if (c->kappa)
      for (int i = 0; i < 4; ++i) CHECK_CLOSE(c->kappa[i], REF_K[i], 1e-15, 0.0);
  } else {
    CHECK(c->kappa == NULL);
  }
}

static void test_units(void) {
  struct {
    const char *unit;
    const char *rows[4];
  } vol[] = {
      {"m3", {"0", "1e-7", "2e-7", "3e-7"}},
      {"l", {"0", "1e-4", "2e-4", "3e-4"}},
      {"ml", {"0", "0.1", "0.2", "0.3"}},
      {"cm3", {"0", "0.1", "0.2", "0.3"}},
      {"ul", {"0", "100", "200", "300"}},
      {"mm3", {"0", "100", "200", "300"}},
  };
  for (size_t u = 0; u < sizeof vol / sizeof vol[0]; ++u) {
    char text[512];
    snprintf(text, sizeof text, "dv[%s],p[Pa]\n%s,0\n%s,5e4\n%s,7e4\n%s,12e4\n", vol[u].unit,
             vol[u].rows[0], vol[u].rows[1], vol[u].rows[2], vol[u].rows[3]);
    write_file("curve_unit.csv", text);
    mo_error err;
    mo_curve *c = NULL;
    CHECK_OK(mo_curve_load("curve_unit.csv", "u", &c, &err), err);
    check_ref(vol[u].unit, c, 0, 1.0);
    mo_curve_free(c);
  }

  struct {
    const char *unit;
    const char *rows[4];
    double pfac; /* SI value = REF_P * pfac (psi rows are 0, 5, 7, 12 psi) */
  } pres[] = {
      {"Pa", {"0", "50000", "70000", "120000"}, 1.0},
      {"kPa", {"0", "50", "70", "120"}, 1.0},
      {"MPa", {"0", "0.05", "0.07", "0.12"}, 1.0},
      {"bar", {"0", "0.5", "0.7", "1.2"}, 1.0},
      {"mbar", {"0", "500", "700", "1200"}, 1.0},
      {"psi", {"0", "5", "7", "12"}, 6894.757293168361 / 1e4},
  };
  for (size_t u = 0; u < sizeof pres / sizeof pres[0]; ++u) {
    char text[512];
    snprintf(text, sizeof text, "dv[ml],p[%s]\n0,%s\n0.1,%s\n0.2,%s\n0.3,%s\n", pres[u].unit,
             pres[u].rows[0], pres[u].rows[1], pres[u].rows[2], pres[u].rows[3]);
    write_file("curve_unit.csv", text);
    mo_error err;
    mo_curve *c = NULL;
    CHECK_OK(mo_curve_load("curve_unit.csv", "u", &c, &err), err);
    check_ref(pres[u].unit, c, 0, pres[u].pfac);
    mo_curve_free(c);
  }
  /* psi explicitly: 5 psi = 34473.786465841805 Pa (factor 6894.757293168361) */
  {
    write_file("curve_unit.csv", "dv[ml],p[psi]\n0,0\n0.1,5\n0.2,7\n0.3,12\n");
    mo_error err;
    mo_curve *c = NULL;
    CHECK_OK(mo_curve_load("curve_unit.csv", "u", &c, &err), err);
    if (c) CHECK_CLOSE(c->p[1], 5.0 * 6894.757293168361, 1e-15, 0.0);
    mo_curve_free(c);
  }

  struct {
    const char *unit;
    const char *rows[4];
  } curv[] = {
      {"1/m", {"0", "2", "5", "9"}},
      {"1/cm", {"0", "0.02", "0.05", "0.09"}},
      {"1/mm", {"0", "0.002", "0.005", "0.009"}},
  };
  for (size_t u = 0; u < sizeof curv / sizeof curv[0]; ++u) {
    char text[512];
    snprintf(text, sizeof text, "dv[ml],p[kPa],kappa[%s]\n0,0,%s\n0.1,50,%s\n0.2,70,%s\n0.3,120,%s\n",
             curv[u].unit, curv[u].rows[0], curv[u].rows[1], curv[u].rows[2], curv[u].rows[3]);
    write_file("curve_unit.csv", text);
    mo_error err;
    mo_curve *c = NULL;
    CHECK_OK(mo_curve_load("curve_unit.csv", "u", &c, &err), err);
    check_ref(curv[u].unit, c, 1, 1.0);
    mo_curve_free(c);
  }

  /* comments, blank lines (also whitespace-only and CRLF), spaces around
   * fields, columns in a different order, and the name/path recorded */
  {
    write_file("curve_layout.csv",
               "# a comment\n"
               "\n"
               "   \n"
               "kappa[1/m], p[kPa] ,dv[ml]\r\n"
               "# comment between rows\n"
               "0, 0, 0\r\n"
               "\n"
               "2 ,50,0.1\n"
               "5,70 , 0.2\n"
               "  # indented comment\n"
               "9,120,0.3\n"
               "\n");
    mo_error err;
    mo_curve *c = NULL;
    CHECK_OK(mo_curve_load("curve_layout.csv", "layout", &c, &err), err);
    check_ref("layout", c, 1, 1.0);
    if (c) {
      CHECK(strcmp(c->name, "layout") == 0);
      CHECK(strcmp(c->path, "curve_layout.csv") == 0);
      double k, dk;
      mo_curve_kappa(c, NULL, 2e-7, &k, &dk);
      CHECK_CLOSE(k, 5.0, 1e-15, 0.0); /* knot value */
      /* kappa is extended linearly too: two points below the table and two
       * above are collinear with the end knot, slope = dkappa/dv returned
       * there and the spline's own end derivative (rounding: 1e-12) */
      double klo = gsl_interp_eval_deriv(c->ik, c->v, c->kappa, c->v[0], NULL);
      double khi = gsl_interp_eval_deriv(c->ik, c->v, c->kappa, c->v[3], NULL);
      double ka, kb, dka, dkb;
      mo_curve_kappa(c, NULL, -1e-7, &ka, &dka);
      mo_curve_kappa(c, NULL, -4e-7, &kb, &dkb);
      CHECK(dka == klo && dkb == klo);
      CHECK_CLOSE((ka - 0.0) / (-1e-7), (kb - 0.0) / (-4e-7), 1e-12, 0.0);
      CHECK_CLOSE((ka - 0.0) / (-1e-7), klo, 1e-12, 0.0);
      mo_curve_kappa(c, NULL, 3.5e-7, &ka, &dka);
      mo_curve_kappa(c, NULL, 9e-7, &kb, &dkb);
      CHECK(dka == khi && dkb == khi);
      CHECK_CLOSE((ka - 9.0) / 0.5e-7, (kb - 9.0) / 6e-7, 1e-12, 0.0);
      CHECK_CLOSE((ka - 9.0) / 0.5e-7, khi, 1e-12, 0.0);
    }
    mo_curve_free(c);
  }
  /* p before dv, no kappa */
  {
    write_file("curve_swap.csv", "p[kPa],dv[ml]\n0,0\n50,0.1\n70,0.2\n120,0.3\n");
    mo_error err;
    mo_curve *c = NULL;
    CHECK_OK(mo_curve_load("curve_swap.csv", "swap", &c, &err), err);
    check_ref("swap", c, 0, 1.0);
    if (c) {
      double k = 1, dk = 1;
      mo_curve_kappa(c, NULL, 1.5e-7, &k, &dk);
      CHECK(k == 0.0 && dk == 0.0);
    }
    mo_curve_free(c);
  }
  remove("curve_unit.csv");
  remove("curve_layout.csv");
  remove("curve_swap.csv");
}

/* Load text from path and expect MO_ECURVE with "path:line:" (and, if col
 * > 0, "path:line:col:") at the start of the message. */
static void expect_error(const char *path, const char *text, int line, int col,
                         const char *needle) {
  write_file(path, text);
  mo_error err;
  err.msg[0] = '\0';
  mo_curve *c = (mo_curve *)1;
  int st = mo_curve_load(path, "bad", &c, &err);
  char prefix[512];
  if (col > 0)
    snprintf(prefix, sizeof prefix, "%s:%d:%d:", path, line, col);
  else
    snprintf(prefix, sizeof prefix, "%s:%d:", path, line);
  int ok = st == MO_ECURVE && c == NULL && strncmp(err.msg, prefix, strlen(prefix)) == 0 &&
           (!needle || strstr(err.msg, needle));
  if (!ok)
    fprintf(stderr, "  %s: status %d, message '%s', expected MO_ECURVE and '%s...'%s%s\n", path,
            st, err.msg, prefix, needle ? " containing " : "", needle ? needle : "");
  CHECK(st == MO_ECURVE);
  CHECK(c == NULL);
  CHECK(strncmp(err.msg, prefix, strlen(prefix)) == 0);
  if (needle) CHECK(strstr(err.msg, needle) != NULL);
  if (st == MO_OK) mo_curve_free(c);
  remove(path);
}

static void test_errors(void) {
  const char *H = "# comment line 1\n\ndv[ml],p[kPa]\n"; /* header on line 3 */
  char t[1024];

  /* strtod's spellings of nan, inf and hex floats are not decimal numbers */
  static const struct {
    const char *file, *rows;
    int line, col;
  } spelt[] = {
      {"curve_nan.csv", "0,0\n0.1,50\nnan,60\n0.3,70\n", 6, 1},
      {"curve_nan2.csv", "0,0\n0.1,50\n0.2,NaN\n0.3,70\n", 6, 5},
      {"curve_inf.csv", "0,0\n0.1,inf\n0.2,60\n", 5, 5},
      {"curve_infinity.csv", "0,0\n0.1,-Infinity\n0.2,60\n", 5, 5},
      {"curve_hex.csv", "0,0\n0x1p-3,50\n0.2,60\n", 5, 1},
  };
  for (size_t i = 0; i < sizeof spelt / sizeof spelt[0]; ++i) {
    snprintf(t, sizeof t, "%s%s", H, spelt[i].rows);
    expect_error(spelt[i].file, t, spelt[i].line, spelt[i].col, "is not a number, expected a decimal number");
  }
  /* a decimal number too large for a double */
  snprintf(t, sizeof t, "%s0,0\n0.1,1e400\n0.2,60\n", H);
  expect_error("curve_overflow.csv", t, 5, 5, "not finite");
  /* what decimal numbers look like: signs, a leading point, exponents */
  snprintf(t, sizeof t, "%s-0,+0\n.1,5e1\n0.2,6.E1\n", H);
  write_file("curve_decimal.csv", t);
  {
    mo_error derr;
    mo_curve *dc = NULL;
    CHECK(mo_curve_load("curve_decimal.csv", "decimal", &dc, &derr) == MO_OK);
    mo_curve_free(dc);
  }
  remove("curve_decimal.csv");
  snprintf(t, sizeof t, "%s0,0\n0.1, 5O\n0.2,60\n", H);
  expect_error("curve_word.csv", t, 5, 6, "not a number");
  snprintf(t, sizeof t, "%s0,0\n0.1,50\n0.2,\n", H);
  expect_error("curve_empty.csv", t, 6, 0, "not a number");
  snprintf(t, sizeof t, "%s0,0\n0.1,50\n0.1,60\n0.3,70\n", H);
  expect_error("curve_dup.csv", t, 6, 1, "duplicate");
  snprintf(t, sizeof t, "%s0,0\n0.2,50\n0.1,60\n0.3,70\n", H);
  expect_error("curve_decr.csv", t, 6, 1, "below");
  snprintf(t, sizeof t, "%s0,0\n0.1,50\n", H);
  /* fewer than 3 points: reported at the end of the file (line 6, after the
   * last line 5, where a third point was expected) */
  expect_error("curve_short.csv", t, 6, 0, "at least 3");
  expect_error("curve_unit_bad.csv", "# c\ndv[gallon],p[kPa]\n0,0\n1,1\n2,2\n", 2, 1, "unknown unit");
  expect_error("curve_unit_bad2.csv", "dv[ml],p[kpa]\n0,0\n1,1\n2,2\n", 1, 8, "unknown unit");
  expect_error("curve_nobracket.csv", "\n\ndv,p[kPa]\n0,0\n1,1\n2,2\n", 3, 1, "no unit");
  expect_error("curve_nobracket2.csv", "dv[ml],p[kPa\n0,0\n1,1\n2,2\n", 1, 8, "no unit");
  expect_error("curve_col.csv", "#\ndv[ml],p[kPa],temp[1/m]\n0,0,0\n1,1,1\n2,2,2\n", 2, 15,
               "unknown column");
  expect_error("curve_nop.csv", "#\n#\n#\ndv[ml],kappa[1/m]\n0,0\n1,1\n2,2\n", 4, 0,
               "pressure");
  expect_error("curve_nov.csv", "p[kPa],kappa[1/m]\n0,0\n1,1\n2,2\n", 1, 0, "volume");
  snprintf(t, sizeof t, "%s0,0\n0.1,50\n0.2,60,7\n0.3,70\n", H);
  expect_error("curve_fields.csv", t, 6, 0, "3 fields");
  snprintf(t, sizeof t, "%s0,0\n0.1\n0.2,60\n", H);
  expect_error("curve_fields2.csv", t, 5, 0, "1 field");
  expect_error("curve_twice.csv", "dv[ml],p[kPa],dv[ul]\n0,0,0\n1,1,1\n2,2,2\n", 1, 15, "twice");
  expect_error("curve_header_only.csv", "# only a header\ndv[ml],p[kPa]\n", 3, 0, "at least 3");
  /* rows valid but pressure never rises: located at the first data row */
  snprintf(t, sizeof t, "%s0,50\n0.1,40\n0.2,30\n", H);
  expect_error("curve_falling.csv", t, 4, 0, "never rises");

  /* missing file: MO_ECURVE with the path in the message */
  {
    mo_error err;
    mo_curve *c = (mo_curve *)1;
    int st = mo_curve_load("no_such_dir/no_such_curve.csv", "x", &c, &err);
    CHECK(st == MO_ECURVE);
    CHECK(c == NULL);
    CHECK(strstr(err.msg, "no_such_dir/no_such_curve.csv") != NULL);
  }
  /* mo_curve_make validation */
  {
    const double v[3] = {0.0, 1e-7, 1e-7}, p[3] = {0.0, 1.0, 2.0};
    mo_error err;
    mo_curve *c = (mo_curve *)1;
    CHECK(mo_curve_make("m", 3, v, p, NULL, &c, &err) == MO_ECURVE && c == NULL);
    c = (mo_curve *)1;
    CHECK(mo_curve_make("m", 2, v, p, NULL, &c, &err) == MO_ECURVE && c == NULL);
    const double v2[3] = {0.0, 1e-7, NAN};
    c = (mo_curve *)1;
    CHECK(mo_curve_make("m", 3, v2, p, NULL, &c, &err) == MO_ECURVE && c == NULL);
  }
}

/* ---- evaluation equals GSL's bit for bit ---------------------------------- */

static void check_against_gsl(const mo_curve *c, gsl_interp_accel *acc, double v) {
  double p, dp, k, dk;
  mo_curve_pressure(c, acc, v, &p, &dp);
  CHECK(p == gsl_interp_eval(c->ip, c->v, c->p, v, NULL));
  CHECK(dp == gsl_interp_eval_deriv(c->ip, c->v, c->p, v, NULL));
  if (c->kappa) {
    mo_curve_kappa(c, acc, v, &k, &dk);
    CHECK(k == gsl_interp_eval(c->ik, c->v, c->kappa, v, NULL));
    CHECK(dk == gsl_interp_eval_deriv(c->ik, c->v, c->kappa, v, NULL));
  }
}

static void test_same_as_gsl(void) {
  const char *types[3] = {"M", "NM-low", "NM-high"};
  for (int t = 0; t < 3; ++t) {
    mo_curve *c = load_shipped(types[t]);
    if (!c) continue;
    gsl_interp_accel *acc = gsl_interp_accel_alloc();
    double lo = c->v[0], hi = c->v[c->n - 1];
    unsigned long s = 12345u;
    for (int j = 0; j < 4000; ++j) { /* random order: bisections */
      s = s * 6364136223846793005ul + 1442695040888963407ul;
      check_against_gsl(c, acc, lo + (hi - lo) * (double)(s >> 11) / 9007199254740992.0);
    }
    for (int j = 0; j <= 4000; ++j) check_against_gsl(c, acc, lo + (hi - lo) * j / 4000.0); /* sweep up: hunts */
    for (int j = 4000; j >= 0; --j) check_against_gsl(c, acc, lo + (hi - lo) * j / 4000.0); /* and down */
    for (int i = 0; i < c->n; ++i) check_against_gsl(c, acc, c->v[i]); /* the knots themselves */
    for (int i = c->n - 1; i >= 0; --i) check_against_gsl(c, NULL, c->v[i]);
    gsl_interp_accel_free(acc);
    mo_curve_free(c);
  }
}

int main(void) {
  TEST_INIT();
  test_steffen();
  test_same_as_gsl();
  test_branches();
  test_units();
  test_errors();
  TEST_MAIN_END();
}
