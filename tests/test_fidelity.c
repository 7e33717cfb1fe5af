/*
 * test_fidelity.c: the model-fidelity ladder.
 *
 * 1. Level 2 (regime-aware restrictors) equals level 1 exactly when every
 *    tube stays laminar (the Fig. 4 array: Re < 600 < 2300), because the
 *    regime law is Hagen-Poiseuille there.
 * 2. Level 3 (compressible gas) against an analytic case: a linear membrane
 *    (p = k dv, k = 1e11 Pa/m^3) with 1 ml of gas behind a laminar tube G,
 *    stepped by 1 kPa, has tau = (1/k + V0/p_atm)/G when linearised about
 *    atmospheric pressure.  The 63.2 % rise time must match within 2 %: the
 *    step is 1 % of p_atm, so the neglected density and volume changes are of
 *    that order.  Its mass balance (quadrature of the mass flow against the
 *    stored gas mass) holds to the integration tolerance.  A gas mass far
 *    from the last volume's (1e30 x) makes the volume's Newton iteration
 *    stop unconverged, and the right-hand side fail recoverably (> 0), not
 *    return a volume it did not solve for.
 * 3. The ladder's choice: a quasi-static scene (configuration 2) gives the
 *    same metrics at every level, so level 0 is chosen; the Fig. 4 array
 *    changes at level 3, so level 3 is chosen, and the reason says so.
 * 4. "model": "auto" from indicators: the regime indicator fires on
 *    configuration 4's laminar needle (Re about 10 210 > 2300, friction ratio
 *    about 5) and stays quiet on every tube of the Fig. 4 array (Re < 600,
 *    ratio exactly 1); the gas indicator fires on both (gas compliance above
 *    the membrane's, as the ladder's 5 % and 49 % changes at level 3 say);
 *    configuration 2 has no dynamic actuator and takes one run.  On the five
 *    paper scenes auto's choice equals the ladder's, and it is deterministic
 *    (the same choice and indicators twice).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "run/fidelity.h"
#include "run/run.h"
#include "engine/system.h"
#include "testutil.h"

static const char *scene(const char *dir, const char *name) { return test_source("%s/%s", dir, name); }

/* Level 3's gas volume from a mass 1e30 times the converged state's (its
 * volume about sqrt(mass R T / k), 1e9 m^3 against 1 ml of gas): its Newton
 * steps grow the gas volume by at most a quarter each, so it would need
 * about log(1e15) / log(1.25) = 155 > 50 steps, and the right-hand side
 * fails recoverably; the guess it keeps is the last converged volume, so
 * the converged state evaluates as before, to the iteration's stopping
 * tolerance (1e-14 of the gas volume: 1e-12 of the flow here). */
static void newton_unconverged(const mo_model *m, mo_data *d) {
  CHECK(m->ndyn == 1);
  if (m->ndyn != 1) return;
  double y = d->y[0], far = 1e30 * y, f0, f1, f2;
  CHECK(mo_system_rhs(m, d, 0.0, &y, &f0) == 0);
  double guess = d->v_guess[0];
  CHECK(mo_system_rhs(m, d, 0.0, &far, &f1) > 0);
  CHECK(d->v_guess[0] == guess);
  CHECK(mo_system_rhs(m, d, 0.0, &y, &f2) == 0);
  CHECK_CLOSE(f2, f0, 1e-9, 0.0);
}

/* The ladder and (A not NULL) the automatic choice of one scene, twice. */
static int both(const char *file, mo_fidelity *F, mo_fid_auto *A) {
  mo_curve_cache *c = mo_curve_cache_make();
  mo_spec *s = NULL;
  mo_jsonloc *L = NULL;
  mo_error err;
  int st = mo_spec_load(file, c, &s, &L, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) CHECK_OK(st = mo_fidelity_run(s, 0.01, F, &err), err);
  if (st == MO_OK && A) CHECK_OK(st = mo_fidelity_auto(s, NULL, 0.01, NULL, A, NULL, &err), err);
  mo_fid_auto again;
  if (st == MO_OK && A) CHECK_OK(st = mo_fidelity_auto(s, NULL, 0.01, NULL, &again, NULL, &err), err);
  if (st == MO_OK && A) {
    CHECK(again.chosen == A->chosen && again.candidate == A->candidate);
    for (int i = 0; i < 3; ++i) CHECK(again.fires[i] == A->fires[i] && again.predicted[i] == A->predicted[i]);
  }
  mo_spec_free(s);
  mo_jsonloc_free(L);
  mo_curve_cache_free(c);
  return st;
}

static void auto_tests(void) {
  static const char *paper[] = {"fig3-config1.json", "fig3-config2.json", "fig3-config3.json", "fig3-config4.json",
                                "fig4-metachrony.json"};
  mo_fidelity F;
  mo_fid_auto A;
  for (int i = 0; i < 5; ++i) {
    if (both(scene("problems", paper[i]), &F, &A) != MO_OK) continue;
    printf("%s: ladder %d, auto %d (%s)\n", paper[i], F.chosen, A.chosen, A.why);
    CHECK(A.chosen == F.chosen);
    if (i == 1) CHECK(A.ndyn == 0 && A.runs == 1);
    if (i == 3) { /* the needle */
      CHECK(A.nedge == 1 && A.edge[0].re_max > 1e4 && A.edge[0].ratio > 4.0);
      CHECK(A.fires[1] && A.fires[2]);
      printf("  needle: Re %.0f, friction ratio %.3g, predicted %.3g\n", A.edge[0].re_max, A.edge[0].ratio, A.predicted[1]);
    }
    if (i == 4) { /* the array: laminar tubes */
      CHECK(A.nedge == 4 && !A.fires[1] && A.predicted[1] == 0.0);
      for (int e = 0; e < A.nedge; ++e) CHECK(A.edge[e].re_max < 2300.0 && A.edge[e].ratio == 1.0);
      CHECK(A.fires[2]);
      CHECK(A.accuracy[2] == 0); /* level 2 not run: its indicator was quiet */
    }
  }
}

int main(void) {
  TEST_INIT();
  mo_fidelity F;
  if (both(scene("problems", "fig4-metachrony.json"), &F, NULL) == MO_OK) {
    for (int lv = 0; lv < 4; ++lv) CHECK(F.lv[lv].ok);
    for (int k = 0; k < F.lv[1].nmetric; ++k) CHECK(F.lv[1].metric[k] == F.lv[2].metric[k]);
    for (int e = 0; e < F.lv[1].nedge; ++e) CHECK(F.lv[1].re_max[e] < 2300.0);
    CHECK(mo_fidelity_diff(&F.lv[2], &F.lv[3]) > 0.05); /* compressibility matters here */
    CHECK(F.chosen == 3);
    CHECK(strstr(F.why, "level 3, the most detailed") != NULL);
    printf("array: level 1 = level 2 exactly; level 3 differs by %.3g; chosen %d (%s)\n",
           mo_fidelity_diff(&F.lv[2], &F.lv[3]), F.chosen, F.why);
  }
  if (both(scene("problems", "fig3-config2.json"), &F, NULL) == MO_OK) {
    CHECK(F.chosen == 0);
    CHECK(strstr(F.why, "level 0 is the cheapest") != NULL);
    for (int lv = 1; lv < 4; ++lv) CHECK(mo_fidelity_diff(&F.lv[0], &F.lv[lv]) == 0.0);
    printf("configuration 2: chosen %d (%s)\n", F.chosen, F.why);
  }
  auto_tests();
  /* level 3 against the linearised time constant */
  mo_run r;
  mo_error err;
  mo_run_opts o = mo_run_opts_default();
  int st = mo_run_load(&r, scene("tests/data", "rc-gas.json"), &o, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) CHECK_OK(st = mo_run_exec(&r, &err), err);
  if (st == MO_OK) {
    CHECK(r.model->set.model_level == 3);
    double k = 1e11, V0 = 1e-6, G = r.model->edge[0].law.G;
    double tau = (1.0 / k + V0 / MO_P_ATM) / G;
    const mo_trace *tr = &r.data->trace;
    double vinf = 1e3 / k, t63 = NAN;
    for (int i = 1; i < tr->n; ++i) {
      double a = tr->v[i - 1], b = tr->v[i];
      double target = (1.0 - exp(-1.0)) * vinf;
      if (a < target && b >= target) {
        t63 = tr->t[i - 1] + (target - a) / (b - a) * (tr->t[i] - tr->t[i - 1]);
        break;
      }
    }
    printf("gas RC: tau predicted %.6g s (incompressible %.6g s), 63.2%% rise at %.6g s (rel %.2e)\n", tau, 1.0 / (G * k), t63,
           t63 / tau - 1.0);
    CHECK(fabs(t63 / tau - 1.0) < 0.02);
    CHECK(t63 > 1.5 / (G * k)); /* and clearly slower than the incompressible circuit */
    CHECK(r.data->stats.mass_balance_ok);
    double scale = r.model->act[0].vscale * mo_system_scale(r.model, 0);
    printf("gas RC: mass supplied %.9g, stored %.9g kg\n", r.data->stats.supplied, r.data->stats.stored);
    CHECK(fabs(r.data->stats.supplied - r.data->stats.stored) < 1e-8 * scale);
    newton_unconverged(r.model, r.data);
  }
  mo_run_free(&r);
  TEST_MAIN_END();
}
