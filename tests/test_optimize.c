/*
 * test_optimize.c: the optimiser and sweep machinery.
 *
 * 1. Known optimum: tests/data/opt-rc-phase.json is an RC circuit whose
 *    inflation phase is 2 pi tau ln2 / T with tau = 1 / (G k); the target
 *    0.02 pi is reached exactly at G* = ln 2 / (0.2 s x 1e11 Pa/m^3).  Each
 *    local algorithm (BOBYQA, SBPLX, Nelder-Mead, COBYLA) must find a design
 *    whose conductance pi d^4 / (128 mu L) is within 1e-3 of G* (the phase is
 *    then right to ~1e-3; the simulation at rtol 1e-9 and the crossing
 *    interpolation are accurate to ~1e-6, so 1e-3 leaves room for the
 *    optimisers' own stopping) and whose objective is below 1e-6.
 * 2. Determinism: the same search with 1 and with 2 threads writes
 *    byte-identical optimum.json and history.csv (timings left out).
 * 3. Categorical enumeration: every combination is evaluated exactly once
 *    when there are no continuous variables, and with continuous ones every
 *    (combination, start) task runs once.
 * 4. Sweep grids: endpoints exact, log spacing geometric, 2-D ordering with
 *    the first variable slowest, and the values really reach the scene.
 * 5. Carpet objectives (tests/data/opt-carpet.json, a 4 x 8 carpet whose
 *    rows run apart): carpet_phase with a target is ((phi - phi*) / pi)^2 of
 *    the evaluated row phase, and carpet_area is -A_mean / MO_AREA_SCALE.
 *    Known optimum: the row phase phi0 evaluated at a row bore of 0.6 mm is
 *    made the target, and COBYLA from one start (fixed strategy) must find a
 *    design whose phase error is below 1e-8 (1e-4 of pi in phase) and whose
 *    bore is within 1e-3 of 0.6 mm: the phase falls with the bore by some
 *    3 x 10^-4 rad per micrometre there (0.229 rad at 0.4 mm, 0.047 at
 *    0.6 mm, 0.017 at 0.8 mm), so 1e-3 of the bore is about 2e-4 rad, and the
 *    run's own error in the phase (rtol 1e-7, periodic tolerance 1e-6) is far
 *    below that.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "design/objective.h"
#include "design/optimize.h"
#include "design/sweep.h"
#include "testutil.h"

static const char *data(const char *name) { return test_source("tests/data/%s", name); }

static void known_optimum(void) {
  const char *algs[] = {"LN_BOBYQA", "LN_SBPLX", "LN_NELDERMEAD", "LN_COBYLA"};
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(data("opt-rc-phase.json"), MO_PROBLEM_OPTIMIZE, &P, &err), err);
  if (!P) return;
  double Gstar = log(2.0) / (0.2 * 1e11);
  for (int a = 0; a < 4; ++a) {
    mo_optimize_options o = mo_default_optimize_options();
    o.threads = 1;
    o.algorithm = algs[a];
    mo_opt_result *R = NULL;
    CHECK_OK(mo_optimize(P, &o, &R, &err), err);
    if (!R) continue;
    CHECK(R->best >= 0);
    if (R->best >= 0) {
      const mo_task_result *B = &R->task[R->best];
      double d = B->x_best[0], L = B->x_best[1];
      double G = M_PI * pow(d, 4) / (128.0 * 0.1 * L);
      printf("%-14s G/G* - 1 = %+.2e, f = %.2e, phase %.6f pi, %ld evaluations\n", algs[a], G / Gstar - 1.0,
             B->f_best, B->best.metric[MO_METRIC_phase_inflation_rad] / M_PI, B->evals);
      CHECK(fabs(G / Gstar - 1.0) < 1e-3);
      CHECK(B->f_best < 1e-6);
      CHECK(B->best.ok);
    }
    mo_opt_result_free(R);
  }
  mo_problem_free(P);
}

static int same_file(const char *a, const char *b) {
  FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
  int same = fa && fb;
  while (same) {
    int ca = fgetc(fa), cb = fgetc(fb);
    if (ca != cb) same = 0;
    if (ca == EOF || cb == EOF) break;
  }
  if (fa) fclose(fa);
  if (fb) fclose(fb);
  return same;
}

static void determinism(void) {
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(data("opt-small.json"), MO_PROBLEM_OPTIMIZE, &P, &err), err);
  if (!P) return;
  const char *dirs[2] = {"det-1thread", "det-2threads"};
  for (int k = 0; k < 2; ++k) {
    mo_optimize_options o = mo_default_optimize_options();
    o.threads = k + 1;
    mo_opt_result *R = NULL;
    CHECK_OK(mo_optimize(P, &o, &R, &err), err);
    if (!R) continue;
    CHECK(R->threads == k + 1);
    CHECK(R->evals > 20);
    CHECK_OK(mo_opt_write_files(P, R, dirs[k], 0, NULL, &err), err);
    mo_opt_result_free(R);
  }
  CHECK(same_file("det-1thread/optimum.json", "det-2threads/optimum.json"));
  CHECK(same_file("det-1thread/history.csv", "det-2threads/history.csv"));
  CHECK(same_file("det-1thread/best-scene.json", "det-2threads/best-scene.json"));
  /* and the files are not trivially equal: a search happened */
  FILE *f = fopen("det-1thread/history.csv", "r");
  int lines = 0;
  for (int c; f && (c = fgetc(f)) != EOF;) lines += c == '\n';
  if (f) fclose(f);
  printf("determinism: %d history lines, identical with 1 and 2 threads\n", lines);
  CHECK(lines > 20);
  mo_problem_free(P);
}

/* The seed rotates the Sobol starts (Cranley-Patterson): the same seed gives the same starts,
 * another seed other starts, all in [0, 1), and seed 2's starts are seed 1's plus one fixed
 * vector modulo 1 (so they keep the Sobol sequence's spread). */
static mo_opt_result *starts_of(const mo_problem *P, unsigned seed) {
  mo_optimize_options o = mo_default_optimize_options();
  o.threads = 2;
  o.seed_set = 1;
  o.seed = seed;
  o.starts = 6;
  o.max_evals = 2;
  mo_opt_result *R = NULL;
  mo_error err;
  CHECK_OK(mo_optimize(P, &o, &R, &err), err);
  return R;
}

static double torus_diff(double a, double b) {
  double d = a - b;
  return d < 0 ? d + 1.0 : d;
}

static void seeded_starts(void) {
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(data("opt-small.json"), MO_PROBLEM_OPTIMIZE, &P, &err), err);
  if (!P) return;
  mo_opt_result *A = starts_of(P, 1), *B = starts_of(P, 1), *C = starts_of(P, 2);
  if (A && B && C && A->ntask == B->ntask && A->ntask == C->ntask && A->ntask >= 6) {
    int n = A->ncont, same = 1, moved = 1, rotation = 1, inside = 1;
    for (int t = 0; t < A->ntask; ++t)
      for (int i = 0; i < n; ++i) {
        double a = A->task[t].u0[i], b = B->task[t].u0[i], c = C->task[t].u0[i];
        same &= a == b;
        moved &= fabs(a - c) > 1e-9;
        inside &= a >= 0.0 && a < 1.0 && c >= 0.0 && c < 1.0;
        double shift = torus_diff(C->task[0].u0[i], A->task[0].u0[i]);
        double d = fabs(torus_diff(c, a) - shift);
        rotation &= d < 1e-12 || fabs(d - 1.0) < 1e-12;
      }
    printf("seeded starts: %d tasks of %d variables; seed 1 twice the same %d, seed 2 elsewhere %d, one rotation %d\n",
           A->ntask, n, same, moved, rotation);
    CHECK(same && moved && rotation && inside);
  } else {
    CHECK(0);
  }
  mo_opt_result_free(A);
  mo_opt_result_free(B);
  mo_opt_result_free(C);
  mo_problem_free(P);
}

static void enumeration(void) {
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(data("opt-categorical.json"), MO_PROBLEM_OPTIMIZE, &P, &err), err);
  if (P) {
    CHECK(P->design.ncomb == 6 && P->design.ncont == 0);
    mo_optimize_options o = mo_default_optimize_options();
    mo_opt_result *R = NULL;
    CHECK_OK(mo_optimize(P, &o, &R, &err), err);
    if (R) {
      int seen[6] = {0};
      CHECK(R->ntask == 6);
      for (int t = 0; t < R->ntask; ++t) {
        CHECK(R->task[t].evals == 1);
        if (R->task[t].comb >= 0 && R->task[t].comb < 6) seen[R->task[t].comb]++;
      }
      for (int c = 0; c < 6; ++c) CHECK(seen[c] == 1);
      /* the combinations are distinct designs: their areas differ */
      CHECK(R->task[0].best.metric[MO_METRIC_swept_area_m2] != R->task[1].best.metric[MO_METRIC_swept_area_m2]);
      CHECK(R->evals == 6);
      mo_opt_result_free(R);
    }
    mo_problem_free(P);
  }
  P = NULL;
  CHECK_OK(mo_problem_load(data("opt-small.json"), MO_PROBLEM_OPTIMIZE, &P, &err), err);
  if (P) {
    mo_optimize_options o = mo_default_optimize_options();
    o.max_evals = 3;
    o.strategy = "fixed"; /* the block's 3 starts per combination, one round */
    mo_opt_result *R = NULL;
    CHECK_OK(mo_optimize(P, &o, &R, &err), err);
    if (R) {
      CHECK(R->ntask == 2 * 3);
      for (int t = 0; t < R->ntask; ++t) {
        CHECK(R->task[t].comb == t / 3 && R->task[t].start == t % 3);
        CHECK(R->task[t].ran && R->task[t].evals >= 1 && R->task[t].evals <= 3);
      }
      mo_opt_result_free(R);
    }
    mo_problem_free(P);
  }
}

static void grids(void) {
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(data("sweep-grid.json"), MO_PROBLEM_SWEEP, &P, &err), err);
  if (!P) return;
  const mo_var *b = &P->design.var[0], *r = &P->design.var[1];
  CHECK(mo_sweep_value(b, 0, 4) == 1e-4);
  CHECK(mo_sweep_value(b, 3, 4) == 1e-3);
  CHECK(mo_sweep_value(r, 0, 3) == 0.5);
  CHECK(mo_sweep_value(r, 2, 3) == 2.0);
  CHECK_CLOSE(mo_sweep_value(r, 1, 3), 1.25, 1e-15, 0.0);
  double q1 = mo_sweep_value(b, 1, 4) / mo_sweep_value(b, 0, 4), q2 = mo_sweep_value(b, 2, 4) / mo_sweep_value(b, 1, 4);
  CHECK_CLOSE(q1, pow(10.0, 1.0 / 3.0), 1e-12, 0.0); /* geometric: ratio (1e-3/1e-4)^(1/3) */
  CHECK_CLOSE(q2, q1, 1e-12, 0.0);
  mo_sweep_result *R = NULL;
  CHECK_OK(mo_sweep(P, NULL, &R, &err), err);
  if (R) {
    CHECK(R->n1 == 4 && R->n2 == 3 && R->npoint == 12);
    for (int k = 0; k < R->npoint; ++k) {
      const mo_sweep_point *p = &R->pt[k];
      CHECK(p->ran && p->eval.ok);
      CHECK(p->i1 == k / 3 && p->i2 == k % 3);
      CHECK(p->v1 == mo_sweep_value(b, k / 3, 4));
      CHECK(p->v2 == mo_sweep_value(r, k % 3, 3));
    }
    /* the bore really reaches the scene: a wider restrictor sweeps less here */
    CHECK(R->pt[0].metric[0] > R->pt[9].metric[0]);
    CHECK_OK(mo_sweep_write(P, R, "sweep-grid-out", &err), err);
    FILE *f = fopen("sweep-grid-out/sweep.csv", "r");
    char line[512];
    int rows = 0;
    CHECK(f != NULL);
    if (f && fgets(line, sizeof line, f)) CHECK(strncmp(line, "index,bore,rise,swept_area_m2,cycles", 36) == 0);
    while (f && fgets(line, sizeof line, f)) ++rows;
    if (f) fclose(f);
    CHECK(rows == 12);
    mo_sweep_result_free(R);
  }
  mo_problem_free(P);
}

/* ---- 5 ------------------------------------------------------------------------------ */

static int evaluate_at(const mo_problem *P, double x, mo_eval *e) {
  mo_evaluator *E = NULL;
  mo_error err;
  int st = mo_evaluator_make(P, &E, &err);
  if (st == MO_OK) st = mo_evaluate(E, 0, &x, e);
  mo_evaluator_free(E);
  return st == MO_OK && e->ok ? MO_OK : MO_ESOLVER;
}

/* opt-carpet.json with the objective carpet_area (its target left out). */
static mo_problem *carpet_area_problem(void) {
  static const char from[] = "\"objective\": \"carpet_phase\",";
  char *text = test_read_text(data("opt-carpet.json"));
  char *at = text ? strstr(text, from) : NULL, *end = at ? strstr(at, "\"variables\"") : NULL;
  mo_problem *A = NULL;
  if (end) {
    static const char to[] = "\"objective\": \"carpet_area\", ";
    size_t head = (size_t)(at - text), tail = strlen(end);
    char *edited = malloc(head + sizeof to + tail);
    if (edited) {
      memcpy(edited, text, head);
      memcpy(edited + head, to, sizeof to - 1);
      memcpy(edited + head + sizeof to - 1, end, tail + 1);
      mo_error err;
      CHECK_OK(mo_problem_parse(edited, strlen(edited), "opt-carpet-area.json", MO_PROBLEM_OPTIMIZE, &A, &err), err);
    }
    free(edited);
  }
  free(text);
  return A;
}

static void carpet_objectives(void) {
  const double d0 = 6e-4;
  mo_error err;
  mo_problem *P = NULL;
  CHECK_OK(mo_problem_load(data("opt-carpet.json"), MO_PROBLEM_OPTIMIZE, &P, &err), err);
  if (!P) return;
  mo_eval e;
  CHECK(evaluate_at(P, d0, &e) == MO_OK);
  double phi0 = e.metric[MO_METRIC_carpet_row_phase_rad];
  CHECK(P->obj.ntarget == 1 && P->obj.target[0].metric == MO_METRIC_carpet_row_phase_rad);
  double want = pow((phi0 - P->obj.target[0].value) / M_PI, 2);
  printf("carpet_phase at %.2g m: row phase %.9g rad, f %.6g (expected %.6g), %d parts\n", d0, phi0, e.f, want, e.parts);
  CHECK(e.f == want && e.parts == 4);
  mo_problem *A = carpet_area_problem();
  mo_eval a;
  if (A && evaluate_at(A, d0, &a) == MO_OK) {
    printf("carpet_area at %.2g m: mean area %.9g m^2, f %.9g\n", d0, a.metric[MO_METRIC_carpet_area_mean_m2], a.f);
    CHECK(a.f == -a.metric[MO_METRIC_carpet_area_mean_m2] / MO_AREA_SCALE && a.parts == 4);
  } else {
    CHECK(0);
  }
  mo_problem_free(A);
  P->obj.target[0].value = phi0;
  mo_optimize_options o = mo_default_optimize_options();
  o.threads = 1;
  o.strategy = "fixed";
  o.starts = 1;
  o.max_evals = 40;
  mo_opt_result *R = NULL;
  CHECK_OK(mo_optimize(P, &o, &R, &err), err);
  if (R && R->best >= 0) {
    const mo_task_result *B = &R->task[R->best];
    printf("carpet_phase search: bore %.9g m (d0 %.2g), f %.3g, %ld evaluations\n", B->x_best[0], d0, B->f_best, B->evals);
    CHECK(fabs(B->x_best[0] / d0 - 1.0) < 1e-3);
    CHECK(B->f_best < 1e-8);
  } else {
    CHECK(0);
  }
  mo_opt_result_free(R);
  mo_problem_free(P);
}

int main(void) {
  TEST_INIT();
  known_optimum();
  determinism();
  seeded_starts();
  enumeration();
  grids();
  carpet_objectives();
  TEST_MAIN_END();
}
