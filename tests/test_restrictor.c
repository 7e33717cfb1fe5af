/*
 * test_restrictor.c: restrictor flow laws (physics/restrictor.h): laminar,
 * Darcy with its regularised core, the Reynolds-number regime law, inverses,
 * slopes, Reynolds number, law names and the default fluid.
 */
#include <stdio.h>
#include <string.h>

#include "physics/restrictor.h"
#include "testutil.h"

/* A needle like the paper's: bore 0.17 mm, length 10 mm, air. */
static const double D = 1.7e-4, L = 0.010;

static void test_fluid_and_names(void) {
  mo_fluid f = mo_fluid_default();
  CHECK(f.viscosity == 1.81e-5);
  CHECK(f.density == 1.78);
  CHECK(f.friction_factor == 0.04);

  const mo_law all[4] = {MO_LAW_NONE, MO_LAW_LAMINAR, MO_LAW_DARCY, MO_LAW_REGIME};
  const char *names[4] = {"none", "laminar", "darcy", "regime"};
  for (int i = 0; i < 4; ++i) {
    CHECK(strcmp(mo_law_name(all[i]), names[i]) == 0);
    mo_law back = (mo_law)-1;
    CHECK(mo_law_parse(names[i], &back) == 0);
    CHECK(back == all[i]);
    CHECK(mo_law_parse(mo_law_name(all[i]), &back) == 0 && back == all[i]);
  }
  mo_law keep = MO_LAW_DARCY;
  CHECK(mo_law_parse("turbulent", &keep) == -1);
  CHECK(mo_law_parse("Laminar", &keep) == -1);
  CHECK(mo_law_parse("", &keep) == -1);
  CHECK(keep == MO_LAW_DARCY); /* untouched on failure */
}

/* central difference of q(dp) with step h */
static double cdiff(const mo_flow_law *r, double dp, double h) {
  return (mo_flow(r, dp + h, NULL) - mo_flow(r, dp - h, NULL)) / (2.0 * h);
}

static void test_laminar(void) {
  mo_fluid f = mo_fluid_default();
  mo_flow_law r = mo_flow_law_make(MO_LAW_LAMINAR, D, L, &f, 0.0);
  double G = M_PI * D * D * D * D / (128.0 * f.viscosity * L);
  /* exact up to rounding (pow vs products): 1e-14 relative */
  CHECK_CLOSE(r.G, G, 1e-14, 0.0);
  const double dps[] = {-3e5, -1.0, -1e-6, 0.0, 1e-6, 1.0, 250.0, 3e5};
  for (size_t i = 0; i < sizeof dps / sizeof dps[0]; ++i) {
    double s;
    double q = mo_flow(&r, dps[i], &s);
    CHECK_CLOSE(q, G * dps[i], 1e-14, 0.0);
    CHECK_CLOSE(s, G, 1e-14, 0.0);
    /* inverse: dp = q / G, one division each way: 1e-15 relative */
    CHECK_CLOSE(mo_flow_dp(&r, q), dps[i], 1e-15, 0.0);
  }
  /* rigid link: no flow, no slope, no pressure drop */
  mo_flow_law n = mo_flow_law_make(MO_LAW_NONE, D, L, &f, 0.0);
  double s = 1.0;
  CHECK(mo_flow(&n, 1e5, &s) == 0.0 && s == 0.0);
  CHECK(mo_flow_dp(&n, 1e-6) == 0.0);
}

static void test_darcy(void) {
  mo_fluid f = mo_fluid_default();
  const double dp0s[2] = {MO_DARCY_DP0_DEFAULT, 50.0};
  for (int j = 0; j < 2; ++j) {
    double dp0 = dp0s[j];
    mo_flow_law r = mo_flow_law_make(MO_LAW_DARCY, D, L, &f, dp0);
    double K = 8.0 * f.density * f.friction_factor * L / (M_PI * M_PI * D * D * D * D * D);
    CHECK_CLOSE(r.K, K, 1e-14, 0.0); /* pow vs products: rounding */
    CHECK(r.dp0 == dp0);

    /* outside the core: q = sgn(dp) sqrt(|dp|/K), exact up to rounding */
    const double out[] = {dp0, 1.5 * dp0, 1e3, 3e5, -dp0, -2.0 * dp0, -1e4};
    for (size_t i = 0; i < sizeof out / sizeof out[0]; ++i) {
      double dp = out[i];
      double q = mo_flow(&r, dp, NULL);
      CHECK_CLOSE(q, (dp > 0 ? 1.0 : -1.0) * sqrt(fabs(dp) / K), 1e-14, 0.0);
    }

    /* core: continuous and C1 at |dp| = dp0.  Values just inside and just
     * outside differ by ~ slope * 2e-9 dp0 (relative 1e-9); slopes by
     * ~ q'' * 2e-9 dp0 (relative ~ 3e-9): compare at 1e-8 relative. */
    double e = 1e-9 * dp0, si, so;
    double qi = mo_flow(&r, dp0 - e, &si), qo = mo_flow(&r, dp0 + e, &so);
    CHECK_CLOSE(qi, qo, 1e-8, 0.0);
    CHECK_CLOSE(si, so, 1e-8, 0.0);
    CHECK_CLOSE(si, 0.5 * sqrt(dp0 / K) / dp0, 1e-8, 0.0); /* slope of sqrt at dp0 */
    qi = mo_flow(&r, -dp0 + e, &si);
    qo = mo_flow(&r, -dp0 - e, &so);
    CHECK_CLOSE(qi, qo, 1e-8, 0.0);
    CHECK_CLOSE(si, so, 1e-8, 0.0);
    /* the core cubic itself at its edge equals the outer law (exact algebra,
     * rounding only) */
    double s0 = sqrt(dp0 / K) / dp0;
    CHECK_CLOSE(r.s0, s0, 1e-15, 0.0);
    CHECK_CLOSE(s0 * dp0 * (1.25 - 0.25), sqrt(dp0 / K), 1e-15, 0.0);

    /* slope at zero: 5/4 sqrt(dp0/K)/dp0 (exact, rounding only) */
    double s;
    CHECK(mo_flow(&r, 0.0, &s) == 0.0);
    CHECK_CLOSE(s, 1.25 * sqrt(dp0 / K) / dp0, 1e-15, 0.0);

    /* odd and strictly monotone across the core and beyond */
    double prev = -INFINITY;
    for (int k = -3000; k <= 3000; ++k) {
      double dp = 3.0 * dp0 * k / 3000.0;
      double q = mo_flow(&r, dp, NULL);
      CHECK(mo_flow(&r, -dp, NULL) == -q);
      if (!(q > prev)) {
        fprintf(stderr, "  darcy not increasing at dp = %g\n", dp);
        CHECK(q > prev);
      }
      prev = q;
    }

    /* analytic slope vs central differences (step 1e-6 |dp|: truncation
     * ~1e-12, rounding ~1e-10 relative): 1e-7 relative */
    const double pts[] = {0.1 * dp0, 0.5 * dp0, 0.9 * dp0, -0.7 * dp0, 1.1 * dp0, 10.0 * dp0,
                          1e4, -3e5};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; ++i) {
      double dp = pts[i];
      mo_flow(&r, dp, &s);
      CHECK_CLOSE(s, cdiff(&r, dp, 1e-6 * fabs(dp)), 1e-7, 0.0);
    }

    /* mo_flow_dp inverts mo_flow: outside exactly (K q^2), inside by Newton
     * to 1e-15 dp0: 1e-12 relative + 1e-14 dp0 absolute */
    const double rt[] = {1e-6 * dp0, 0.01 * dp0, 0.3 * dp0, 0.999 * dp0, dp0, 1.001 * dp0,
                         7.0 * dp0, 1e3, 2e5, -0.5 * dp0, -4.0 * dp0, -1e5};
    for (size_t i = 0; i < sizeof rt / sizeof rt[0]; ++i) {
      double q = mo_flow(&r, rt[i], NULL);
      CHECK_CLOSE(mo_flow_dp(&r, q), rt[i], 1e-12, 1e-14 * dp0);
      CHECK_CLOSE(mo_flow(&r, mo_flow_dp(&r, q), NULL), q, 1e-12, 0.0);
    }
    CHECK(mo_flow_dp(&r, 0.0) == 0.0);
  }
}

/* Independent Blasius pressure drop for flow q > 0. */
static double blasius_dp(const mo_fluid *f, double q) {
  double u = 4.0 * q / (M_PI * D * D);
  double Re = f->density * u * D / f->viscosity;
  double fd = 0.316 * pow(Re, -0.25);
  return fd * f->density * L * u * u / (2.0 * D);
}

/* flow with Reynolds number Re */
static double q_at(const mo_fluid *f, double Re) { return Re * M_PI * f->viscosity * D / (4.0 * f->density); }

static void test_regime(void) {
  mo_fluid f = mo_fluid_default();
  mo_flow_law r = mo_flow_law_make(MO_LAW_REGIME, D, L, &f, MO_DARCY_DP0_DEFAULT);
  mo_flow_law lam = mo_flow_law_make(MO_LAW_LAMINAR, D, L, &f, 0.0);

  /* Reynolds number: 4 rho |q| / (pi mu d), rounding only */
  double q1 = 1e-6;
  CHECK_CLOSE(mo_flow_reynolds(&r, q1), 4.0 * f.density * q1 / (M_PI * f.viscosity * D), 1e-15, 0.0);
  CHECK_CLOSE(mo_flow_reynolds(&r, -q1), mo_flow_reynolds(&r, q1), 0.0, 0.0);
  CHECK(mo_flow_reynolds(&r, 0.0) == 0.0);
  CHECK_CLOSE(mo_flow_reynolds(&r, q_at(&f, 3000.0)), 3000.0, 1e-14, 0.0);

  /* friction factor: 64/Re laminar, Blasius turbulent, smoothstep blend */
  CHECK_CLOSE(mo_regime_friction(1000.0), 0.064, 1e-15, 0.0);
  CHECK_CLOSE(mo_regime_friction(2300.0), 64.0 / 2300.0, 1e-15, 0.0);
  CHECK_CLOSE(mo_regime_friction(4000.0), 0.316 * pow(4000.0, -0.25), 1e-15, 0.0);
  CHECK_CLOSE(mo_regime_friction(1e5), 0.316 * pow(1e5, -0.25), 1e-15, 0.0);
  CHECK_CLOSE(mo_regime_friction(3150.0), 0.5 * (64.0 / 3150.0 + 0.316 * pow(3150.0, -0.25)), 1e-14, 0.0);
  /* the blend weight is the smoothstep x^2 (3 - 2x), x = (Re - 2300)/1700,
   * of the two friction factors (rounding only: 1e-14) */
  const double reb[] = {2350.0, 2600.0, 3000.0, 3700.0, 3950.0};
  for (size_t i = 0; i < sizeof reb / sizeof reb[0]; ++i) {
    double Re = reb[i], x = (Re - 2300.0) / 1700.0, w = x * x * (3.0 - 2.0 * x);
    double want = (1.0 - w) * 64.0 / Re + w * 0.316 * pow(Re, -0.25);
    CHECK_CLOSE(mo_regime_friction(Re), want, 1e-14, 0.0);
  }

  /* Re < 2300: identical to laminar (same formula: rounding only) */
  const double relam[] = {1.0, 100.0, 1000.0, 2000.0, 2299.0};
  for (size_t i = 0; i < sizeof relam / sizeof relam[0]; ++i) {
    double q = q_at(&f, relam[i]);
    double dp = q / lam.G, s;
    CHECK_CLOSE(mo_flow_dp(&r, q), mo_flow_dp(&lam, q), 1e-14, 0.0);
    CHECK_CLOSE(mo_flow(&r, dp, &s), mo_flow(&lam, dp, NULL), 1e-14, 0.0);
    CHECK_CLOSE(s, lam.G, 1e-12, 0.0);
    CHECK_CLOSE(mo_flow(&r, -dp, NULL), -mo_flow(&lam, dp, NULL), 1e-14, 0.0);
  }

  /* Re > 4000: Blasius.  dp(q) is the same closed form evaluated in a
   * different order (1e-13); q(dp) comes from Newton converged to 1e-14
   * relative (1e-11). */
  const double returb[] = {4001.0, 5000.0, 1e4, 3e4, 1e5};
  for (size_t i = 0; i < sizeof returb / sizeof returb[0]; ++i) {
    double q = q_at(&f, returb[i]);
    double dp = blasius_dp(&f, q);
    CHECK_CLOSE(mo_flow_dp(&r, q), dp, 1e-13, 0.0);
    CHECK_CLOSE(mo_flow_dp(&r, -q), -dp, 1e-13, 0.0);
    CHECK_CLOSE(mo_flow(&r, dp, NULL), q, 1e-11, 0.0);
    CHECK_CLOSE(mo_flow(&r, -dp, NULL), -q, 1e-11, 0.0);
    CHECK_CLOSE(mo_flow_reynolds(&r, mo_flow(&r, dp, NULL)), returb[i], 1e-11, 0.0);
  }

  /* continuous at both ends of the blend: dp(q) just below and above
   * Re = 2300 and 4000 (q changes by 2e-9 relative, dp by ~4e-9; the blend
   * friction is continuous): 1e-7 relative */
  const double edges[2] = {2300.0, 4000.0};
  for (int k = 0; k < 2; ++k) {
    double qa = q_at(&f, edges[k] * (1.0 - 1e-9)), qb = q_at(&f, edges[k] * (1.0 + 1e-9));
    CHECK_CLOSE(mo_flow_dp(&r, qa), mo_flow_dp(&r, qb), 1e-7, 0.0);
  }
  /* and dp(q) strictly increasing from Re 1500 to 5000 (through the blend),
   * q(dp) too */
  {
    double prev = -INFINITY;
    for (int k = 0; k <= 3500; ++k) {
      double dp = mo_flow_dp(&r, q_at(&f, 1500.0 + k));
      if (!(dp > prev)) {
        fprintf(stderr, "  regime dp(q) not increasing at Re = %d\n", 1500 + k);
        CHECK(dp > prev);
      }
      prev = dp;
    }
    double dplo = mo_flow_dp(&r, q_at(&f, 1500.0)), dphi = mo_flow_dp(&r, q_at(&f, 5000.0));
    double qprev = -INFINITY;
    for (int k = 0; k <= 2000; ++k) {
      double dp = dplo + (dphi - dplo) * k / 2000.0;
      double q = mo_flow(&r, dp, NULL);
      if (!(q > qprev)) {
        fprintf(stderr, "  regime q(dp) not increasing at dp = %g\n", dp);
        CHECK(q > qprev);
      }
      qprev = q;
    }
  }

  /* round trip through the blend and beyond: Newton to 1e-14 relative in q,
   * so dp to ~2e-14: 1e-10 relative */
  const double rer[] = {500.0, 2300.0, 2301.0, 2600.0, 3150.0, 3999.0, 4000.0, 6000.0, 5e4};
  for (size_t i = 0; i < sizeof rer / sizeof rer[0]; ++i) {
    double q = q_at(&f, rer[i]);
    double dp = mo_flow_dp(&r, q);
    CHECK_CLOSE(mo_flow(&r, dp, NULL), q, 1e-10, 0.0);
    CHECK_CLOSE(mo_flow_dp(&r, mo_flow(&r, dp, NULL)), dp, 1e-10, 0.0);
    CHECK_CLOSE(mo_flow(&r, -dp, NULL), -q, 1e-10, 0.0);
  }

  /* analytic slope vs central differences.  The law's own slope uses a
   * finite difference of f(Re) (step 1e-6 Re) and Newton-converged q:
   * central differences of q(dp) with step 1e-5 dp are accurate to ~1e-9:
   * 1e-6 relative.  Points away from the blend's kinks at 2300 and 4000. */
  const double res[] = {300.0, 2000.0, 2500.0, 3150.0, 3800.0, 4500.0, 2e4};
  for (size_t i = 0; i < sizeof res / sizeof res[0]; ++i) {
    double dp = mo_flow_dp(&r, q_at(&f, res[i])), s;
    mo_flow(&r, dp, &s);
    CHECK_CLOSE(s, cdiff(&r, dp, 1e-5 * dp), 1e-6, 0.0);
    mo_flow(&r, -dp, &s);
    CHECK_CLOSE(s, cdiff(&r, -dp, 1e-5 * dp), 1e-6, 0.0);
  }
}

int main(void) {
  TEST_INIT();
  test_fluid_and_names();
  test_laminar();
  test_darcy();
  test_regime();
  TEST_MAIN_END();
}
