/*
 * test_choose.c: "method": "auto" (engine/steppers/choose.h).
 *
 * 1. The dominant eigenvalue against a closed form: configuration 4 has one
 *    dynamic actuator behind a laminar needle, so J = -G dp/dv is a scalar;
 *    its largest value over the corner states (each branch at the corner's
 *    source pressure) must equal the power iteration's to 1e-12 relative
 *    (power iteration on a 1 x 1 matrix is exact up to rounding).
 * 2. The rule: a non-stiff scene (the Fig. 4 array) gets arkode-erk and a
 *    stiff one (problems/stiff-chain.json) cvode-bdf, and each verdict
 *    follows from the reported numbers (n_stab against MO_AUTO_STIFF_STEPS,
 *    n_stab = |lambda| T / MO_AUTO_ERK_STABILITY); the slow array of
 *    tests/data (whose periodic state "auto" reaches by shooting) gets
 *    cvode-bdf for the shooting; a mass-balance run gets cvode-bdf.
 * 3. Determinism: two compilations give the same method, bit-identical
 *    eigenvalues and the same reason.
 * 4. An explicit method keeps the user's choice ("method": "gsl-msbdf").
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "engine/model.h"
#include "engine/steppers/choose.h"
#include "engine/steppers/method.h"
#include "load/spec.h"
#include "physics/curve.h"
#include "physics/waveform.h"
#include "testutil.h"

static const char *scene(const char *dir, const char *name) { return test_source("%s/%s", dir, name); }

typedef struct loaded {
  mo_curve_cache *cache;
  mo_spec *spec;
  mo_jsonloc *loc;
} loaded;

static mo_model *build(const char *file, loaded *L, const char *method, int mass_balance) {
  mo_error err;
  memset(L, 0, sizeof *L);
  L->cache = mo_curve_cache_make();
  int st = mo_spec_load(file, L->cache, &L->spec, &L->loc, &err);
  CHECK_OK(st, err);
  if (st != MO_OK) return NULL;
  if (method) snprintf(L->spec->sim.method, sizeof L->spec->sim.method, "%s", method);
  if (mass_balance) L->spec->sim.mass_balance = 1;
  mo_model *m = NULL;
  CHECK_OK(st = mo_model_build(L->spec, 1, &m, &err), err);
  return st == MO_OK ? m : NULL;
}

static void unload(loaded *L) {
  mo_spec_free(L->spec);
  mo_jsonloc_free(L->loc);
  mo_curve_cache_free(L->cache);
}

/* 1. the scalar case in closed form */
static void scalar_case(void) {
  loaded L;
  mo_model *m = build(scene("problems", "fig3-config4.json"), &L, NULL, 0);
  if (!m) return;
  CHECK(m->ndyn == 1 && m->nedge == 1 && m->edge[0].law.law == MO_LAW_LAMINAR);
  const mo_curve *c = m->act[m->dyn_act[0]].curve;
  double G = m->edge[0].law.G, best = 0.0;
  for (int k = 0; k < m->ncorner; ++k) {
    double P = -INFINITY;
    for (int s = 0; s < m->nsrc; ++s) P = fmax(P, mo_waveform_eval(m->wf[s], m->corner[k]));
    for (int b = 0; b < c->nbranch; ++b) {
      const mo_branch *br = &c->branch[b];
      double Pc = fmin(fmax(P, br->p_lo), br->p_hi), dp = 0.0;
      double v = mo_curve_volume_on_branch(c, NULL, b, Pc);
      mo_curve_pressure(c, NULL, v, NULL, &dp);
      best = fmax(best, G * fabs(dp));
    }
  }
  printf("configuration 4: |lambda| %.9g 1/s (closed form %.9g), n_stab %.4g, %s\n", m->set.method_lambda, best,
         m->set.method_nstab, mo_method_name(m->set.method));
  CHECK_CLOSE(m->set.method_lambda, best, 1e-12, 0.0);
  CHECK(m->set.method_auto && m->set.method == MO_METHOD_ARKODE_ERK);
  mo_model_free(m);
  unload(&L);
}

/* 2 and 3. the rule, and the same answer twice */
static void rule_case(const char *dir, const char *name, int expect, int mass_balance) {
  loaded L1, L2;
  mo_model *a = build(scene(dir, name), &L1, NULL, mass_balance), *b = build(scene(dir, name), &L2, NULL, mass_balance);
  if (a && b) {
    const mo_settings *s = &a->set;
    printf("%s%s: %s (%s)\n", name, mass_balance ? " with mass balance" : "", mo_method_name(s->method), s->method_why);
    CHECK(s->method_auto && s->method == expect);
    CHECK_CLOSE(s->method_nstab, s->method_lambda * a->period / MO_AUTO_ERK_STABILITY, 1e-14, 0.0);
    int explicit_rule = s->method_nstab <= MO_AUTO_STIFF_STEPS && a->ndyn <= MO_AUTO_EXPLICIT_MAX_N && !s->mass_balance &&
                        s->method_cycles <= MO_AUTO_SLOW_CYCLES;
    CHECK((s->method == MO_METHOD_ARKODE_ERK) == explicit_rule);
    CHECK(b->set.method == s->method && b->set.method_lambda == s->method_lambda &&
          b->set.method_cycles == s->method_cycles && !strcmp(b->set.method_why, s->method_why));
  }
  mo_model_free(a);
  mo_model_free(b);
  unload(&L1);
  unload(&L2);
}

/* 4. a named method is kept */
static void explicit_case(void) {
  loaded L;
  mo_model *m = build(scene("problems", "fig4-metachrony.json"), &L, "gsl-msbdf", 0);
  if (m) CHECK(!m->set.method_auto && m->set.method == MO_METHOD_GSL_MSBDF);
  mo_model_free(m);
  unload(&L);
}

int main(void) {
  TEST_INIT();
  scalar_case();
  rule_case("problems", "fig4-metachrony.json", MO_METHOD_ARKODE_ERK, 0);
  rule_case("problems", "stiff-chain.json", MO_METHOD_CVODE_BDF, 0);
  rule_case("tests/data", "slow-array.json", MO_METHOD_CVODE_BDF, 0);
  rule_case("problems", "fig4-metachrony.json", MO_METHOD_CVODE_BDF, 1);
  explicit_case();
  TEST_MAIN_END();
}
