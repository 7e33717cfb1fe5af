/*
 * test_unconverged.c: an optimum must be a periodic state, not a transient.
 *
 * tests/data/opt-slow-array.json is the slowly converging array of
 * tests/data/slow-array.json (its slowest mode contracts by about 0.9 per
 * cycle: ~150 cycles to periodic_tol 1e-6) with 30 cycles allowed and its
 * four bores tied into one variable.
 * 1. From 60 to 100 um no design converges in 30 cycles: the optimiser must
 *    not report any as converged.  Every task's best is infeasible
 *    (violation >= MO_UNCONVERGED_VIOLATION), its objective at least
 *    MO_UNCONVERGED_F, and optimum.json says "converged": false and
 *    "infeasible" for the best design.
 * 2. Widened to 300 um (the Fig. 4 array's 200 um bores converge in a few
 *    cycles), the best design is a converged, feasible one.
 * 3. With "simulate": {"allow_unconverged": true} the narrow search reports
 *    its best as an unconverged but valid candidate with a real objective.
 * 4. A failed evaluation (here: no metachronal delay, so no phase) ranks
 *    below an unconverged one: its violation is larger, so a task whose
 *    other evaluations are all unconverged never reports the failure.
 */
#include <jansson.h>
#include <stdio.h>
#include <string.h>

#include "design/optimize.h"
#include "testutil.h"

static char path[4096];
static const char *data(const char *name) {
  snprintf(path, sizeof path, "%s/tests/data/%s", getenv("MORPHO_SOURCE"), name);
  return path;
}

/* The problem text edited by edit (NULL: as it is). */
static mo_problem *load(void (*edit)(json_t *)) {
  json_error_t je;
  json_t *root = json_load_file(data("opt-slow-array.json"), 0, &je);
  CHECK(root != NULL);
  if (!root) return NULL;
  if (edit) edit(root);
  char *text = json_dumps(root, 0);
  json_decref(root);
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_parse(text, strlen(text), data("opt-slow-array.json"), MO_PROBLEM_OPTIMIZE, &P, &err), err);
  free(text);
  return P;
}

/* Run the search of the problem edited by edit. */
static mo_opt_result *search(void (*edit)(json_t *), mo_problem **P) {
  *P = load(edit);
  if (!*P) return NULL;
  mo_optimize_options o = mo_default_optimize_options();
  o.threads = 2;
  mo_opt_result *R = NULL;
  mo_error err;
  CHECK_OK(mo_optimize(*P, &o, &R, &err), err);
  return R;
}

static void widen(json_t *root) {
  json_t *v = json_array_get(json_object_get(json_object_get(root, "optimize"), "variables"), 0);
  json_object_set_new(v, "max", json_real(3e-4));
}

static void allow(json_t *root) { json_object_set_new(json_object_get(root, "simulate"), "allow_unconverged", json_true()); }

static void none_converged(void) {
  mo_problem *P;
  mo_opt_result *R = search(NULL, &P);
  if (R && R->best >= 0) {
    for (int t = 0; t < R->ntask; ++t) {
      const mo_task_result *T = &R->task[t];
      printf("narrow: start %d best bore %.4g m, converged %d, residual %.3g, f %.4g, violation %.3g\n", T->start, T->x_best[0],
             T->best.converged, T->best.residual, T->f_best, T->viol_best);
      CHECK(T->best.ok && !T->best.converged && T->best.invalid);
      CHECK(T->viol_best >= MO_UNCONVERGED_VIOLATION);
      CHECK(T->f_best >= MO_UNCONVERGED_F);
    }
    size_t n = mo_opt_json(P, R, NULL, 0);
    char *js = malloc(n + 1);
    if (js && mo_opt_json(P, R, js, n + 1) == n) {
      json_t *o = json_loads(js, 0, NULL);
      json_t *ev = json_object_get(json_object_get(o, "best"), "evaluation");
      CHECK(json_is_false(json_object_get(ev, "converged")));
      CHECK(json_is_string(json_object_get(ev, "infeasible")));
      CHECK(json_integer_value(json_object_get(ev, "warning_count")) >= 1);
      json_decref(o);
    } else {
      CHECK(0);
    }
    free(js);
  } else {
    CHECK(0);
  }
  mo_opt_result_free(R);
  mo_problem_free(P);
}

static void converged_preferred(void) {
  mo_problem *P;
  mo_opt_result *R = search(widen, &P);
  if (R && R->best >= 0) {
    const mo_task_result *B = &R->task[R->best];
    printf("wide: best bore %.4g m, converged %d after %d cycles, phase %.4g pi\n", B->x_best[0], B->best.converged,
           B->best.cycles, B->best.metric[MO_METRIC_phase_inflation_rad] / M_PI);
    CHECK(B->best.converged && !B->best.invalid);
    CHECK(B->viol_best <= MO_FEASIBILITY_TOL);
  } else {
    CHECK(0);
  }
  mo_opt_result_free(R);
  mo_problem_free(P);
}

static void allowed(void) {
  mo_problem *P;
  mo_opt_result *R = search(allow, &P);
  if (R && R->best >= 0) {
    const mo_task_result *B = &R->task[R->best];
    printf("allowed: best bore %.4g m, converged %d, f %.4g\n", B->x_best[0], B->best.converged, B->f_best);
    CHECK(!B->best.converged && !B->best.invalid);
    CHECK(B->f_best < MO_UNCONVERGED_F);
  } else {
    CHECK(0);
  }
  mo_opt_result_free(R);
  mo_problem_free(P);
}

static void failure_below_unconverged(void) {
  mo_problem *P = load(NULL);
  if (P) {
    mo_eval failed, transient;
    memset(&failed, 0, sizeof failed);
    memset(&transient, 0, sizeof transient);
    failed.ok = 0;
    failed.f = MO_PENALTY;
    transient.ok = 1;
    transient.invalid = 1;
    transient.excess = 30.0; /* residual 1e30 x periodic_tol: far beyond any real run */
    transient.f = MO_UNCONVERGED_F + transient.excess;
    double vf = mo_eval_violation(P, &failed), vt = mo_eval_violation(P, &transient);
    printf("violation: failed %.4g, unconverged (excess 30) %.4g\n", vf, vt);
    CHECK(vf > vt);
    CHECK(vt > MO_FEASIBILITY_TOL);
  }
  mo_problem_free(P);
}

int main(void) {
  failure_below_unconverged();
  none_converged();
  converged_preferred();
  allowed();
  TEST_MAIN_END();
}
