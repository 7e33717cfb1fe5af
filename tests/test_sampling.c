/*
 * test_sampling.c: sampling the converged cycle by state change, and the
 * analysis error estimate.
 *
 * tests/data/wide-bore.json snaps its tip within microseconds.  At the
 * default settings (state-change sampling, sample_dv 1e-3) its swept area
 * agrees with a much finer analysis (sample_dv 1e-5, analysis_fine 1e7,
 * 16 substeps) within analysis_tol = 1e-4 relative, and the analysis error
 * estimate in the summary stays below analysis_tol.  Sampled by time only
 * (sample_dv 0, the former default) the snap is drawn as one chord: the
 * area is off by about 14 %, and the estimate must then exceed analysis_tol
 * and the analysis warn.  With the M pair at 1.77 mm the swept area almost
 * vanishes (3.2e-9 m^2, the loop nearly retraces itself), the first
 * estimate is above analysis_tol / 3, and the analysis must refine the
 * state-change sampling (replaying the recorded cycle) until its area
 * agrees with the finest analysis within analysis_tol.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run/run.h"
#include "testutil.h"

static int run_bore(mo_run *r, const char *sample_dv, const char *fine, const char *substeps, const char *pair) {
  char path[4096];
  mo_error err;
  snprintf(path, sizeof path, "%s/tests/data/wide-bore.json", getenv("MORPHO_SOURCE"));
  memset(r, 0, sizeof *r);
  mo_scene *sc = NULL;
  int st = mo_scene_load(path, &sc, &err);
  if (st == MO_OK && pair) st = mo_scene_set(sc, "actuators[0].type", pair, &err);
  if (st == MO_OK && pair) st = mo_scene_set(sc, "actuators[1].type", pair, &err);
  if (st == MO_OK && pair) st = mo_scene_set(sc, "restrictors[1].diameter", "0.001768593384", &err);
  if (st == MO_OK && sample_dv) st = mo_scene_set(sc, "simulate.sample_dv", sample_dv, &err);
  if (st == MO_OK && fine) st = mo_scene_set(sc, "simulate.analysis_fine", fine, &err);
  if (st == MO_OK && substeps) st = mo_scene_set(sc, "simulate.analysis_substeps", substeps, &err);
  if (st == MO_OK) st = mo_run_load_scene(r, sc, NULL, &err);
  r->own_scene = 1;
  if (!r->scene) r->scene = sc;
  if (st == MO_OK) st = mo_run_exec(r, &err);
  if (st != MO_OK) fprintf(stderr, "wide-bore: %s\n", err.msg);
  return st;
}

static int warns_about_analysis(const mo_metrics *mt) {
  return mo_warnings_count(&mt->warn, MO_CHECK_ANALYSIS_ERROR) > 0;
}

int main(void) {
  TEST_INIT();
  mo_run def, fine, chord;
  int ok = run_bore(&def, NULL, NULL, NULL, NULL) == MO_OK;
  ok &= run_bore(&fine, "1e-5", "10000000", "16", NULL) == MO_OK;
  ok &= run_bore(&chord, "0", NULL, NULL, NULL) == MO_OK;
  CHECK(ok);
  if (ok) {
    double a = def.metrics->area, f = fine.metrics->area, c = chord.metrics->area;
    double tol = def.model->set.analysis_tol;
    printf("wide bore: default %.9g m^2 (estimate %.2g), finest %.9g, time-only %.9g (estimate %.2g)\n", a,
           def.metrics->area_error, f, c, chord.metrics->area_error);
    CHECK_CLOSE(a, f, tol, 0.0);
    CHECK(def.metrics->area_error < tol && !warns_about_analysis(def.metrics));
    CHECK(fabs(c / f - 1.0) > 0.05);
    CHECK(chord.metrics->area_error > tol && warns_about_analysis(chord.metrics));
  }
  mo_run_free(&def);
  mo_run_free(&fine);
  mo_run_free(&chord);
  mo_run m1, m2;
  ok = run_bore(&m1, NULL, NULL, NULL, "\"M\"") == MO_OK && run_bore(&m2, "1e-5", "10000000", "16", "\"M\"") == MO_OK;
  CHECK(ok);
  if (ok) {
    printf("M pair at 1.77 mm: default %.9g m^2 after %d refinement(s) (estimate %.2g), finest %.9g\n", m1.metrics->area,
           m1.metrics->refinements, m1.metrics->area_error, m2.metrics->area);
    CHECK(m1.metrics->refinements >= 1);
    CHECK_CLOSE(m1.metrics->area, m2.metrics->area, m1.model->set.analysis_tol, 0.0);
  }
  mo_run_free(&m1);
  mo_run_free(&m2);
  TEST_MAIN_END();
}
