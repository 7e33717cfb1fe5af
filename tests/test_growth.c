/*
 * test_growth.c: the recorded cycle's growth of perturbations
 * (engine/growth.h) and the check "unstable-growth" (engine/check.h).
 *
 * 1. Analytic.  tests/data/snap-hold.json: one NM-low actuator behind a
 *    laminar tube, its source held at P = 220 kPa, inflates through the
 *    falling part of its curve (peak 215 kPa, valley 135 kPa).  There
 *    J = -G dp/dv, and the growth over the falling part is
 *    ln((P - p_valley) / (P - p_peak)) = ln 17 for any shape of the curve
 *    between them.  The growth keeps each solved lambda_+ = G |dp/dv|
 *    while the slope stays within MO_GROWTH_SLOPE_CHANGE of itself, so each
 *    step's share, and the sum, is within that fraction of the exact one
 *    (measured: +1.2 %).  The stretch is the snap (summary: from 2.745 s
 *    to 7.747 s) and no warning is given.
 * 2. Explicit methods are not measured: their steps cannot outrun a growing
 *    mode (arkode-erk on the same scene: computed = 0).
 * 3. The wide tube.  tests/data/wide-tube.json joins a1 and a2 of the Fig. 4
 *    array through a 10 mm tube.  ida at rtol 1e-9 and gsl-bsimp at 1e-7
 *    agree on the inflation delay (1.77946 s, to 1e-5 s) and grow at most
 *    about 14 e-foldings: no warning.  ida at rtol 1e-7 carries a1 and a2
 *    over their peak together (delay 1.167 s, 0.6 s off) and grows by more
 *    than 1e6 e-foldings: the warning, once.  That run is made with
 *    "periodic_tighten": false: by default its cycling stalls, "periodic":
 *    "auto" tightens the tolerances (engine/periodic.h), and the run comes
 *    out right (the delay within 1e-4 s, no warning).
 * 4. The scenes of problems/ that an implicit method runs with at most
 *    MO_GROWTH_MAX_N states (the stiff chain) grow less than
 *    MO_GROWTH_EFOLDS_MAX: no warning.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "analysis/metric.h"
#include "engine/check.h"
#include "engine/growth.h"
#include "run/run.h"
#include "testutil.h"

/* Delay of the wide-tube array's inflation wave from the three runs that resolve the growth (measured: ida at
 * rtol 1e-9 and 1e-10, gsl-bsimp at 1e-7 and 1e-9 all within 5e-6 s of it). */
#define WIDE_DELAY_S 1.77946

typedef struct outcome {
  int ok;
  mo_growth g;   /* the growth's results (its scratch pointers cleared) */
  int warned;    /* unstable-growth warnings */
  double delay;  /* delay_inflation_s */
  double snap_t, snap_end; /* the first actuator's first snap */
} outcome;

/* A scene by method at rtol (0: the scene's); tighten 0: without auto's tightening at a floor (engine/periodic.h). */
static outcome run_scene_with(const char *rel, const char *method, double rtol, int tighten) {
  outcome o;
  memset(&o, 0, sizeof o);
  mo_run_opts opts = mo_run_opts_default();
  opts.method = method;
  opts.rtol = rtol;
  opts.keep_tolerances = !tighten;
  mo_run r;
  mo_error err;
  int st = mo_run_load(&r, test_source("%s", rel), &opts, &err);
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  if (st != MO_OK) {
    fprintf(stderr, "%s by %s at rtol %g: %s\n", rel, method, rtol, err.msg);
    mo_run_free(&r);
    return o;
  }
  o.ok = 1;
  o.g = r.data->growth;
  o.g.J = o.g.f = o.g.slopes = NULL;
  o.g.eval = o.g.ws = NULL;
  o.warned = mo_warnings_count(&r.metrics->warn, MO_CHECK_UNSTABLE_GROWTH);
  o.delay = mo_metric_get(MO_METRIC_delay_inflation_s, r.model, r.data, r.metrics);
  o.snap_t = r.data->nsnap > 0 ? r.data->snaps[0].t : NAN;
  o.snap_end = r.data->nsnap > 0 ? r.data->snaps[0].t_end : NAN;
  mo_run_free(&r);
  return o;
}

static outcome run_scene(const char *rel, const char *method, double rtol) { return run_scene_with(rel, method, rtol, 1); }

static void test_analytic(void) {
  outcome o = run_scene("tests/data/snap-hold.json", "cvode-bdf", 0.0);
  CHECK(o.ok);
  CHECK(o.g.computed);
  CHECK_CLOSE(o.g.efolds, log((220.0 - 135.0) / (220.0 - 215.0)), MO_GROWTH_SLOPE_CHANGE, 0.0);
  CHECK_CLOSE(o.g.from, o.snap_t, 0.0, 1e-3);
  CHECK_CLOSE(o.g.to, o.snap_end, 0.0, 0.1);
  CHECK(o.g.eig_failures == 0);
  CHECK(o.warned == 0);
}

static void test_explicit(void) {
  outcome o = run_scene("tests/data/snap-hold.json", "arkode-erk", 0.0);
  CHECK(o.ok);
  CHECK(!o.g.computed);
  CHECK(o.warned == 0);
}

static void test_wide_tube(void) {
  outcome good = run_scene("tests/data/wide-tube.json", "ida", 1e-9);
  outcome bsimp = run_scene("tests/data/wide-tube.json", "gsl-bsimp", 0.0);
  outcome bad = run_scene_with("tests/data/wide-tube.json", "ida", 0.0, 0);
  outcome tightened = run_scene("tests/data/wide-tube.json", "ida", 0.0);
  CHECK(good.ok && bsimp.ok && bad.ok);
  CHECK_CLOSE(good.delay, WIDE_DELAY_S, 0.0, 1e-4);
  CHECK_CLOSE(bsimp.delay, WIDE_DELAY_S, 0.0, 1e-4);
  CHECK(good.g.computed && good.g.efolds > 1.0 && good.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(bsimp.g.computed && bsimp.g.efolds > 1.0 && bsimp.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(good.warned == 0 && bsimp.warned == 0);
  CHECK(fabs(bad.delay - WIDE_DELAY_S) > 0.1); /* the premise: this run is wrong */
  CHECK(bad.g.efolds > 1e6);
  CHECK(bad.warned == 1);
  printf("wide tube by ida at rtol 1e-7: delay %.6g s, %.3g e-foldings; with auto's tightening %.6g s, %.3g e-foldings\n",
         bad.delay, bad.g.efolds, tightened.delay, tightened.g.efolds);
  CHECK(tightened.ok);
  CHECK_CLOSE(tightened.delay, WIDE_DELAY_S, 0.0, 1e-4);
  CHECK(tightened.warned == 0);
}

static void test_problems(void) {
  outcome o = run_scene("problems/stiff-chain.json", "auto", 0.0);
  CHECK(o.ok);
  CHECK(o.g.computed);
  CHECK(o.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(o.warned == 0);
}

int main(void) {
  test_analytic();
  test_explicit();
  test_wide_tube();
  test_problems();
  TEST_MAIN_END();
}
