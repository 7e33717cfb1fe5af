/*
 * test_fallback.c: "method": "auto" runs its fallback after a solver
 * failure (engine/fallback.h).
 *
 * 1. tests/data/wide-tube.json (the Fig. 4 array with a 10 mm tube between
 *    a1 and a2): cvode-bdf, named, fails (MO_ESOLVER) and is not replaced.
 *    With "auto" (its choice is cvode-bdf) the run is gsl-bsimp's: it
 *    converges to the inflation delay that ida at rtol 1e-10 gives
 *    (1.77946 s; measured 1.779460 s), within 1e-4 s, with one
 *    method-fallback warning, no unstable-growth warning, and summary.json
 *    names the choice, its failure and the fallback.  Two runs agree bit for
 *    bit.
 * 2. A recompilation (over a subharmonic's true period) keeps the fallback's
 *    method and marks (mo_model_rebuild).
 * 3. A run that does not fail is untouched: the Fig. 4 array's method_failed
 *    is -1 and it has no method-fallback warning.
 * 4. tests/data/wide-tube-33.json has 33 states, one more than the fallback
 *    takes: its failure stands.
 * 5. "model": "auto" on the wide tube: the ladder's level-1 run falls back
 *    as a plain run does (it failed the whole run before, MO_ESOLVER), and
 *    the run ends converged at the level chosen.
 * 6. The caller's wall-time limit holds in the fallback's run too (its data
 *    takes the limit with the hooks): 0.25 s stop the gsl-bsimp run, which
 *    takes over a second (it ran unlimited, and succeeded, before).
 * 7. The fallback has a step budget of its own (MO_AUTO_FALLBACK_MAX_STEPS a
 *    cycle): tests/data/stiff-chain-wide.json, whose fallback needs 2.5e5
 *    steps a cycle, fails with MO_EWORK and a message naming the budget
 *    (it ran 28 s to an answer without it; a fuzzed carpet ran 529 s to a
 *    failure).
 * 8. A wall-time limit also holds inside one call of a GSL method, which may
 *    take max_steps steps (engine/steppers/span.c): gsl-bsimp, named, on the
 *    fuzzed carpet (tests/fuzz/regressions/simulate/fallback-budget.json)
 *    stops within 0.25 s where it took 5e6 steps (some 500 s) in its first call.
 * 9. And between the steps of a CVODE run, where the engine reads the clock
 *    every MO_WALL_CHECK_STEPS steps (engine/sim.c): chain-64 by cvode-bdf
 *    takes about 0.18 s, and under a 0.02 s limit it ends with too much work.
 */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "analysis/metric.h"
#include "engine/check.h"
#include "engine/fallback.h"
#include "engine/steppers/choose.h"
#include "engine/steppers/method.h"
#include "report/summary.h"
#include "run/run.h"
#include "testutil.h"

/* ida at rtol 1e-10 on the wide tube (test_growth.c's WIDE_DELAY_S). */
#define WIDE_DELAY_S 1.77946

static int load(mo_run *r, const char *rel, const char *method, mo_error *err) {
  mo_run_opts opts = mo_run_opts_default();
  opts.method = method;
  return mo_run_load(r, test_source("%s", rel), &opts, err);
}

/* summary.json's solver.method_choice.key, compared with want. */
static int choice_is(const mo_run *r, const char *key, const char *want) {
  json_t *sum = mo_summary_json(r->model, r->data, r->metrics);
  json_t *ch = json_object_get(json_object_get(sum, "solver"), "method_choice");
  const char *got = json_string_value(json_object_get(ch, key));
  int same = got && !strcmp(got, want);
  if (!same) fprintf(stderr, "method_choice.%s: '%s', expected '%s'\n", key, got ? got : "(none)", want);
  json_decref(sum);
  return same;
}

static void test_named_method_stands(void) {
  mo_run r;
  mo_error err;
  int st = load(&r, "tests/data/wide-tube.json", "cvode-bdf", &err);
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  CHECK(st == MO_ESOLVER);
  CHECK(st != MO_ESOLVER || strstr(err.msg, "CV_ERR_FAILURE") != NULL);
  CHECK(st != MO_ESOLVER || strstr(err.msg, "fallback") == NULL);
  mo_run_free(&r);
}

static double auto_run(int check_more) {
  mo_run r;
  mo_error err;
  int st = load(&r, "tests/data/wide-tube.json", "auto", &err);
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  CHECK_OK(st, err);
  if (st != MO_OK) {
    mo_run_free(&r);
    return NAN;
  }
  double delay = mo_metric_get(MO_METRIC_delay_inflation_s, r.model, r.data, r.metrics);
  if (check_more) {
    CHECK(r.model->set.method == MO_AUTO_FALLBACK_METHOD);
    CHECK(r.model->set.method_failed == MO_METHOD_CVODE_BDF);
    CHECK(strstr(r.model->set.method_failure, "CV_ERR_FAILURE") != NULL);
    CHECK(r.data->stats.converged);
    CHECK_CLOSE(delay, WIDE_DELAY_S, 0.0, 1e-4);
    CHECK(mo_warnings_count(&r.metrics->warn, MO_CHECK_METHOD_FALLBACK) == 1);
    CHECK(mo_warnings_count(&r.metrics->warn, MO_CHECK_UNSTABLE_GROWTH) == 0);
    CHECK(choice_is(&r, "chosen", "cvode-bdf"));
    CHECK(choice_is(&r, "fallback", "gsl-bsimp"));
    mo_model *again = NULL;
    CHECK_OK(mo_model_rebuild(r.spec, r.model, &again, &err), err);
    CHECK(again && again->set.method == MO_AUTO_FALLBACK_METHOD && again->set.method_failed == MO_METHOD_CVODE_BDF);
    CHECK(again && mo_warnings_count(&again->warn, MO_CHECK_METHOD_FALLBACK) == 1);
    mo_model_free(again);
  }
  mo_run_free(&r);
  return delay;
}

static void test_auto_falls_back(void) {
  double a = auto_run(1), b = auto_run(0);
  CHECK(memcmp(&a, &b, sizeof a) == 0);
}

static void test_success_untouched(void) {
  mo_run r;
  mo_error err;
  int st = load(&r, "problems/fig4-metachrony.json", "auto", &err);
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    CHECK(r.model->set.method_failed == -1);
    CHECK(mo_warnings_count(&r.metrics->warn, MO_CHECK_METHOD_FALLBACK) == 0);
  }
  mo_run_free(&r);
}

static void test_large_network_stands(void) {
  mo_run r;
  mo_error err;
  int st = load(&r, "tests/data/wide-tube-33.json", "auto", &err);
  CHECK(st != MO_OK || r.model->ndyn == MO_AUTO_FALLBACK_MAX_N + 1);
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  CHECK(st == MO_ESOLVER);
  mo_run_free(&r);
}

static void test_model_auto_falls_back(void) {
  mo_run r;
  mo_error err;
  mo_run_opts opts = mo_run_opts_default();
  opts.method = "auto";
  opts.level = -1; /* "model": "auto" */
  int st = mo_run_load(&r, test_source("tests/data/wide-tube.json"), &opts, &err);
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  CHECK_OK(st, err);
  CHECK(st != MO_OK || r.data->stats.converged);
  CHECK(st != MO_OK || strstr(r.model_note, "model \"auto\"") != NULL);
  mo_run_free(&r);
}

/* A run of rel by method under a wall-time limit (0: none) that must end in
 * MO_EWORK with a message holding each of want (NULL-terminated). */
static void expect_too_much_work(const char *rel, const char *method, double wall_limit, const char *const *want) {
  mo_run r;
  mo_error err;
  int st = load(&r, rel, method, &err);
  if (st == MO_OK) {
    r.data->wall_limit = wall_limit;
    st = mo_run_exec(&r, &err);
  }
  CHECK(st == MO_EWORK);
  for (int i = 0; st == MO_EWORK && want[i]; ++i) CHECK(strstr(err.msg, want[i]) != NULL);
  mo_run_free(&r);
}

/* cvode-bdf fails in under 10 ms (9 ms as a whole process), gsl-bsimp runs 1.4 s */
static void test_wall_limit_kept(void) {
  const char *const want[] = {"wall-time limit", "gsl-bsimp", NULL};
  expect_too_much_work("tests/data/wide-tube.json", "auto", 0.25, want);
}

static void test_fallback_budget(void) {
  const char *const want[] = {"within its budget of 200000 steps a cycle", NULL};
  expect_too_much_work("tests/data/stiff-chain-wide.json", "auto", 0.0, want);
}

static void test_wall_limit_in_one_call(void) {
  const char *const want[] = {"wall-time limit", NULL};
  expect_too_much_work("tests/fuzz/regressions/simulate/fallback-budget.json", "gsl-bsimp", 0.25, want);
}

static void test_wall_limit_between_steps(void) {
  const char *const want[] = {"wall-time limit", "cvode-bdf", NULL};
  expect_too_much_work("problems/chain-64.json", "cvode-bdf", 0.02, want);
}

int main(void) {
  test_named_method_stands();
  test_auto_falls_back();
  test_success_untouched();
  test_large_network_stands();
  test_model_auto_falls_back();
  test_wall_limit_kept();
  test_fallback_budget();
  test_wall_limit_in_one_call();
  test_wall_limit_between_steps();
  TEST_MAIN_END();
}
