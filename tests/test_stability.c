/*
 * test_stability.c: the claims of WORK-PRECISION.md's stability table.
 *
 * 1. Explicit adaptive methods on the stiff chain (time constants from
 *    microseconds to tens of seconds) run out of work and say so
 *    ("too much work at t = ..."), with a step budget the implicit BDF
 *    method stays well inside.
 * 2. The Darcy law's laminar core: a core 100 times narrower than the
 *    default (0.01 Pa) gives the same area (1e-4); without any core (dq/ddp
 *    infinite at zero flow) BDF still converges but needs three orders of
 *    magnitude more steps (measured: 2.4 million for 2 cycles instead of
 *    2815), so a budget of 100 000 steps per cycle ends it with "too much
 *    work" -- the core is what keeps the cost finite.
 * 3. Waveform corners: without stop times the default step cap keeps the
 *    answer right (1e-3); without the cap BDF steps over the fall ramp and
 *    the area is off by more than 10 % -- which is why the cap exists.
 * 4. Snaps under fixed steps: backward Euler's error in the tip's snap time
 *    falls with the step at observed order 1 (+-0.3: first-order method).
 * 5. Newton near the fold: backward Euler with a 0.2 s step fails with a
 *    Newton message; adaptive BDF on the same scene does not fail.
 * (The explicit Euler limit h* = 2/|lambda| and the observed orders are in
 * test_methods.c.)
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "run/run.h"
#include "testutil.h"

typedef struct out {
  int st;
  char msg[MO_ERROR_MAX];
  long steps;
  double area, snap_t;
} out;

typedef struct knobs {
  int max_steps;
  double dp0;
  int corner_stop;
  double max_step;
} knobs;

static int run(const char *scene, const char *method, double rtol, double h, const knobs *k, out *o) {
  memset(o, 0, sizeof *o);
  o->area = o->snap_t = NAN;
  mo_run r;
  mo_error err;
  mo_run_opts opts = mo_run_opts_default();
  opts.method = method;
  opts.rtol = rtol;
  opts.fixed_step = h;
  int st = mo_run_load(&r, test_source("%s", scene), &opts, &err);
  if (st == MO_OK && k) {
    mo_model_free(r.model);
    mo_data_free(r.data);
    r.model = NULL;
    r.data = NULL;
    if (k->max_steps > 0) r.spec->sim.max_steps = k->max_steps;
    if (k->dp0 >= 0.0)
      for (int i = 0; i < r.spec->nres; ++i)
        if (r.spec->res[i].law == MO_LAW_DARCY) r.spec->res[i].dp0 = k->dp0;
    if (k->corner_stop >= 0) {
      r.spec->sim.corner_stop = k->corner_stop;
      r.spec->sim.corner_reinit = k->corner_stop;
    }
    if (k->max_step > 0.0) r.spec->sim.max_step = k->max_step;
    st = mo_model_build(r.spec, MO_LEVEL_SCENE, &r.model, &err);
    if (st == MO_OK) st = mo_data_make(r.model, &r.data, &err);
  }
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  o->st = st;
  if (st != MO_OK) {
    snprintf(o->msg, sizeof o->msg, "%s", err.msg);
  } else {
    o->steps = r.data->stats.steps;
    if (r.metrics->has_cilium) o->area = r.metrics->area;
    for (int s = 0; s < r.data->nsnap; ++s)
      if (r.data->snaps[s].dynamic && r.data->snaps[s].dir > 0) {
        o->snap_t = r.data->snaps[s].t;
        break;
      }
  }
  mo_run_free(&r);
  return st;
}

static const knobs none = {0, -1.0, -1, 0.0};

int main(void) {
  TEST_INIT();
  out o, ref;
  /* 1 */
  knobs budget = none;
  budget.max_steps = 20000;
  CHECK(run("problems/stiff-chain.json", "cvode-bdf", 1e-6, 0, &budget, &ref) == MO_OK);
  printf("stiff chain, cvode-bdf: %ld steps\n", ref.steps);
  const char *ex[] = {"gsl-rkf45", "arkode-erk", "cvode-adams"};
  for (int i = 0; i < 3; ++i) {
    run("problems/stiff-chain.json", ex[i], 1e-6, 0, &budget, &o);
    printf("stiff chain, %s: %s\n", ex[i], o.st == MO_OK ? "ok" : o.msg);
    CHECK(o.st == MO_EWORK);
    CHECK(strstr(o.msg, "too much work at t = ") != NULL);
    CHECK(strstr(o.msg, ex[i]) != NULL);
  }
  /* 2 */
  knobs core = none;
  core.dp0 = 1.0;
  CHECK(run("tests/data/config4-darcy.json", "cvode-bdf", 1e-8, 0, &core, &ref) == MO_OK);
  core.dp0 = 1e-2;
  CHECK(run("tests/data/config4-darcy.json", "cvode-bdf", 1e-8, 0, &core, &o) == MO_OK);
  printf("darcy core 1 Pa: %ld steps, area %.6g; 0.01 Pa: %ld steps, area %.6g\n", ref.steps, ref.area, o.steps, o.area);
  CHECK(fabs(o.area - ref.area) < 1e-4 * ref.area);
  core.dp0 = 0.0;
  core.max_steps = 100000;
  run("tests/data/config4-darcy.json", "cvode-bdf", 1e-8, 0, &core, &o);
  printf("darcy without a core: %s\n", o.st == MO_OK ? "ok" : o.msg);
  CHECK(o.st == MO_EWORK);
  CHECK(ref.steps < 100000 / 20); /* the cored run is far inside that budget */
  /* 3 */
  CHECK(run("problems/fig3-config4.json", "cvode-bdf", 1e-10, 0, NULL, &ref) == MO_OK);
  knobs nostop = none;
  nostop.corner_stop = 0;
  CHECK(run("problems/fig3-config4.json", "cvode-bdf", 1e-7, 0, &nostop, &o) == MO_OK);
  printf("no stop times, capped step: %s, area %.6g (reference %.6g)\n", o.st == MO_OK ? "ok" : o.msg, o.area, ref.area);
  CHECK(fabs(o.area - ref.area) < 1e-3 * ref.area);
  nostop.max_step = 1e9;
  /* Without either, the run is wrong by more than 10 %, or it fails: the
   * analysis error estimate asks for a finer sampling, whose replay restarts
   * the integrator without a stop at the corner, and the replay fails. */
  run("problems/fig3-config4.json", "cvode-bdf", 1e-7, 0, &nostop, &o);
  printf("no stop times, no cap: %s, area %.6g (reference %.6g)\n", o.st == MO_OK ? "ok" : o.msg, o.area, ref.area);
  CHECK(o.st != MO_OK || fabs(o.area - ref.area) > 0.1 * ref.area);
  /* 4 */
  double e[3], h[3];
  for (int k = 0; k < 3; ++k) {
    h[k] = 18.0 / pow(2.0, 10 + 2 * k);
    CHECK(run("problems/fig3-config4.json", "beuler", 0, h[k], NULL, &o) == MO_OK);
    e[k] = fabs(o.snap_t - ref.snap_t);
    printf("beuler h = %.3g s: snap error %.3g s\n", h[k], e[k]);
  }
  double order = log(e[0] / e[2]) / log(h[0] / h[2]);
  printf("snap-time order %.2f\n", order);
  CHECK(e[2] < e[1] && e[1] < e[0]);
  CHECK(fabs(order - 1.0) < 0.3);
  /* 5 */
  run("problems/fig3-config4.json", "beuler", 0, 0.2, NULL, &o);
  printf("beuler h = 0.2 s: %s\n", o.st == MO_OK ? "ok" : o.msg);
  CHECK(o.st == MO_ESOLVER);
  CHECK(strstr(o.msg, "Newton") != NULL);
  CHECK(run("problems/fig3-config4.json", "cvode-bdf", 1e-7, 0, NULL, &o) == MO_OK);
  TEST_MAIN_END();
}
