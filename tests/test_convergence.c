/*
 * test_convergence.c: the default numerics are converged where it matters.
 *
 * 1. Tolerances: at the default settings (rtol 1e-7, analysis 2048 uniform
 *    + 4 samples per step, fine grid 32768) the headline metrics of
 *    configuration 4 and of the Fig. 4 array agree with a reference
 *    (rtol 1e-10, 8192 uniform, 16 per step, fine grid 262144) to 1e-4
 *    relative: four significant digits, as the README promises.
 * 2. Periodic steady state: the array needs many cycles; it converges and
 *    the reported residual is below periodic_tol; with too few cycles the
 *    run says it did not converge.
 * 3. Darcy regularisation: halving the laminar core's width tenfold (1 Pa ->
 *    0.1 Pa) changes the swept area of a Darcy-restricted cilium by less
 *    than 1e-4 relative (measured ~3e-6), so the core only keeps the
 *    Jacobian finite.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "run/run.h"
#include "testutil.h"

static int run_scene(const char *path, void (*tweak)(mo_spec *), mo_run *r) {
  mo_error err;
  mo_run_opts o = mo_run_opts_default();
  int st = mo_run_load(r, path, &o, &err);
  if (st == MO_OK && tweak) {
    mo_model_free(r->model);
    mo_data_free(r->data);
    r->model = NULL;
    r->data = NULL;
    tweak(r->spec);
    st = mo_model_build(r->spec, MO_LEVEL_SCENE, &r->model, &err);
    if (st == MO_OK) st = mo_data_make(r->model, &r->data, &err);
  }
  if (st == MO_OK) st = mo_run_exec(r, &err);
  if (st != MO_OK) fprintf(stderr, "%s: %s\n", path, err.msg);
  return st;
}

static void reference(mo_spec *s) {
  s->sim.rtol = 1e-10;
  s->sim.analysis_samples = 8192;
  s->sim.analysis_substeps = 16;
  s->sim.analysis_fine = 262144;
}

static void few_cycles(mo_spec *s) { s->sim.max_cycles = 3; }
static void narrow_core(mo_spec *s) { s->res[1].dp0 = 0.1; }

static void compare(const char *what, double got, double ref, double rtol) {
  double rel = fabs(got - ref) / fabs(ref);
  printf("  %-28s default %.10g reference %.10g rel %.2e\n", what, got, ref, rel);
  CHECK(rel < rtol);
}

int main(void) {
  TEST_INIT();
  const char *src = getenv("MORPHO_SOURCE");
  char p4[4096], pa[4096], pd[4096];
  snprintf(p4, sizeof p4, "%s/problems/fig3-config4.json", src);
  snprintf(pa, sizeof pa, "%s/problems/fig4-metachrony.json", src);
  snprintf(pd, sizeof pd, "%s/tests/data/config4-darcy.json", src);

  mo_run a, b;
  printf("configuration 4:\n");
  if (run_scene(p4, NULL, &a) == MO_OK && run_scene(p4, reference, &b) == MO_OK) {
    compare("swept area", a.metrics->area, b.metrics->area, 1e-4);
    compare("tip stroke", a.metrics->act[1].stroke, b.metrics->act[1].stroke, 1e-4);
  } else {
    test_failures++;
  }
  mo_run_free(&a);
  mo_run_free(&b);

  printf("Fig. 4 array:\n");
  if (run_scene(pa, NULL, &a) == MO_OK && run_scene(pa, reference, &b) == MO_OK) {
    compare("delay inflation", a.metrics->delay_inflation, b.metrics->delay_inflation, 1e-4);
    compare("delay deflation", a.metrics->delay_deflation, b.metrics->delay_deflation, 1e-4);
    for (int i = 0; i < 4; ++i) compare("stroke", a.metrics->act[i].stroke, b.metrics->act[i].stroke, 1e-4);
    /* periodic steady state */
    printf("  cycles %d, residual %.3g (tol %.3g)\n", a.data->stats.cycles, a.data->stats.residual,
           a.model->set.periodic_tol);
    CHECK(a.data->stats.cycles >= 5);
    CHECK(a.data->stats.converged);
    CHECK(a.data->stats.residual < a.model->set.periodic_tol);
    CHECK(a.metrics->warn.n == 0);
  } else {
    test_failures++;
  }
  mo_run_free(&a);
  mo_run_free(&b);

  if (run_scene(pa, few_cycles, &a) == MO_OK) {
    CHECK(a.data->stats.cycles == 3);
    CHECK(!a.data->stats.converged);
    CHECK(a.data->stats.residual >= a.model->set.periodic_tol);
    CHECK(mo_warnings_count(&a.metrics->warn, MO_CHECK_NOT_PERIODIC) == 1);
  } else {
    test_failures++;
  }
  mo_run_free(&a);

  printf("Darcy laminar core:\n");
  if (run_scene(pd, NULL, &a) == MO_OK && run_scene(pd, narrow_core, &b) == MO_OK) {
    CHECK(a.model->edge[0].law.dp0 == 1.0 && b.model->edge[0].law.dp0 == 0.1);
    compare("swept area (1 Pa vs 0.1 Pa)", a.metrics->area, b.metrics->area, 1e-4);
    CHECK(a.metrics->area > 1e-5); /* a real loop, not a degenerate case */
  } else {
    test_failures++;
  }
  mo_run_free(&a);
  mo_run_free(&b);
  TEST_MAIN_END();
}
