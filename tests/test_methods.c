/*
 * test_methods.c: the GSL and fixed-step integration methods.
 *
 * Methods: gsl-rkf45, gsl-rk8pd, gsl-msbdf, gsl-bsimp (adaptive) and euler,
 * rk4, beuler (fixed step h).  Reference solutions:
 *   - the RC circuit (test_analytic.c): p = k dv behind a tube of
 *     conductance G, tau = 1 / (G k),
 *       step  P = P0:    dv = (P0/k) (1 - exp(-t/tau))
 *       ramp  P = a t:   dv = (a/k) (t - tau (1 - exp(-t/tau)))
 *     errors are relative to the response scale P0/k (step), a T/k (ramp);
 *   - configuration 4 (a snapping tip): cvode-bdf at rtol 1e-10.
 *
 * 1. RC step and ramp against the exact solution (bounds below, each with
 *    its justification).
 * 2. Configuration 4: swept area within 1e-3 of cvode-bdf (rtol 1e-10) for
 *    the adaptive methods at rtol 1e-8 and the fixed-step ones at a small
 *    step; beuler at a step too large for its Newton iteration fails
 *    cleanly with MO_ESOLVER, and a too small step budget with MO_EWORK.
 * 3. Observed order on the RC ramp: the slope of log(error) against log(h)
 *    over four halvings; euler and beuler 1, rk4 4, each within +-0.3.
 * 4. Stability on rc-stiff.json (tau = 1 ms, lambda = -1/tau, explicit
 *    Euler stable for h < h* = 2 tau): euler at 0.95 h* reaches the exact
 *    steady value, at 1.05 h* fails with MO_EDIVERGED; beuler at 10 h* is
 *    stable, monotone and exact at steady state.
 * 5. Roots: the tip's dynamic snaps on configuration 4 (times of entering
 *    and leaving the unstable region) agree with cvode-bdf's to 1e-3 s.
 * 6. Interface: advance() and step() straight on the stepper over the
 *    first rise of configuration 4: roots returned in order with
 *    root_flags, never past tstop, exactly on tout, step() returning the
 *    rest of a step after a root without a new step, dense() inside it.
 * 7. Configuration 4 with the simulator's other corner modes (no restart
 *    at corners; no stop at corners): the area as in 2.
 * 8. Rebinding: data run with one model and then bound to another of the
 *    same shape keeps its stepper, which must read the new settings and
 *    reset completely: the second run repeats a fresh one exactly (also
 *    from level 1 to level 3, where the error scales change).
 * 9. network.json: three coupled dynamic actuators (3 x 3 non-symmetric
 *    Jacobian, snaps) against cvode-bdf.
 * 10. methods-chain.json: a stiff linear 2 x 2 system against its exact
 *    solution; backward Euler at h |lambda| = 20 reproduces its own
 *    recurrence with exactly two Newton iterations per step.
 * 11. A fixed step (simulate.fixed_step, --step) given with an adaptive
 *    method (cvode-bdf, gsl-rkf45, or one that auto chooses) is reported
 *    once as a step-unused warning of the model; with euler, rk4 and
 *    beuler, or without a fixed step, it is not.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/steppers/method.h"
#include "physics/restrictor.h"
#include "run/run.h"
#include "engine/sim.h"
#include "engine/steppers/stepper.h"
#include "engine/system.h"
#include "testutil.h"

static const char *src_path(const char *rel) { return test_source("%s", rel); }

#define CONFIG4 "problems/fig3-config4.json"

/* Load and run a scene with a method; rtol and h 0 keep the scene's. */
static int run(const char *rel, const char *method, double rtol, double h, mo_run *r, mo_error *err) {
  memset(r, 0, sizeof *r);
  mo_error_clear(err);
  mo_run_opts o = mo_run_opts_default();
  o.method = method;
  o.rtol = rtol;
  o.fixed_step = h;
  int st = mo_run_load(r, src_path(rel), &o, err);
  if (st == MO_OK) st = mo_run_exec(r, err);
  return st;
}

/* Load a scene, change its simulate settings, recompile and run;
 * corner_reinit, corner_stop, max_steps < 0 keep the scene's. */
static int run_tweaked(const char *rel, const char *method, double rtol, double h, int corner_reinit, int corner_stop,
                       int max_steps, mo_run *r, mo_error *err) {
  memset(r, 0, sizeof *r);
  mo_error_clear(err);
  mo_run_opts o = mo_run_opts_default();
  o.method = method;
  o.rtol = rtol;
  o.fixed_step = h;
  int st = mo_run_load(r, src_path(rel), &o, err);
  if (st != MO_OK) return st;
  mo_model_free(r->model);
  mo_data_free(r->data);
  r->model = NULL;
  r->data = NULL;
  if (corner_reinit >= 0) r->spec->sim.corner_reinit = corner_reinit;
  if (corner_stop >= 0) r->spec->sim.corner_stop = corner_stop;
  if (max_steps >= 0) r->spec->sim.max_steps = max_steps;
  st = mo_model_build(r->spec, MO_LEVEL_SCENE, &r->model, err);
  if (st == MO_OK) st = mo_data_make(r->model, &r->data, err);
  if (st == MO_OK) st = mo_run_exec(r, err);
  return st;
}

/* ---- 1. RC circuit against the exact solution ----------------------------------- */

/* Largest error over the recorded trace, relative to the response scale. */
static double rc_error(const mo_run *r, int ramp, double *tau_out) {
  const double k = 1e11, P0 = 1e5, a = 4e4;
  double tau = 1.0 / (r->model->edge[0].law.G * k);
  if (tau_out) *tau_out = tau;
  double T = r->model->period, scale = ramp ? a * T / k : P0 / k;
  const mo_trace *tr = &r->data->trace;
  double maxerr = 0.0;
  for (int i = 0; i < tr->n; ++i) {
    double t = tr->t[i];
    double exact = ramp ? (a / k) * (t - tau * (1.0 - exp(-t / tau))) : (P0 / k) * (1.0 - exp(-t / tau));
    double e = fabs(tr->v[i] - exact) / scale;
    if (!(e <= maxerr)) maxerr = e; /* NaN propagates */
  }
  return maxerr;
}

typedef struct rc_case {
  const char *method;
  double rtol, h;
  double bound_step, bound_ramp;
} rc_case;

static void rc_accuracy(void) {
  /*
   * Bounds (tau = 1 s, T = 5 s):
   *  adaptive, rtol 1e-8: every step's local error is held to ~rtol |y|
   *    and the dense output's to the same.  GSL controls the error per
   *    step, so on the contractive RC decay the global error can collect
   *    the local errors of about one decay time, tau / h_avg steps.  The
   *    one-step methods (rkf45, rk8pd, bsimp: 25-45 steps per tau, local
   *    errors well below the tolerance) measure 4e-9 to 6e-9: bound 1e-7 =
   *    10 rtol.  msbdf (40-60 steps per tau, BDF error constants near the
   *    tolerance) measures 1.5e-7 (cvode-bdf at the same rtol 3e-8): bound
   *    5e-7 = 50 rtol.  Without the dense-output control bsimp's error is
   *    2.8e-2 (cubics over 0.25 s steps): these bounds catch that.
   *  euler, h = 1e-3: the global error solves e' = -e/tau + (h/2) y'', so
   *    e = (h/2) (t/tau) e^{-t/tau} P0/k for the step, at most h/(2e tau)
   *    = 1.84e-4 (measured 1.84e-4); for the ramp (h/2)(a/k)(t/tau)e^{-t/tau}
   *    relative to a T/k: h/(2 e T) = 3.7e-5.  Bounds 1.2x these.
   *  beuler, h = 1e-3: the same leading error with the opposite sign
   *    (measured equal to euler's to 1e-3 of it); same bounds.
   *  rk4, h = 0.05: global error ~ (h^4/120) (t/tau) e^{-t/tau} <= 1.9e-8
   *    plus the Hermite interpolant's h^4/384 max|y''''| = 1.6e-8: bound
   *    5e-8 (measured 2.0e-8 step / 4.0e-9 ramp).
   */
  static const rc_case cases[] = {
      {"gsl-rkf45", 1e-8, 0, 1e-7, 1e-7}, {"gsl-rk8pd", 1e-8, 0, 1e-7, 1e-7}, {"gsl-msbdf", 1e-8, 0, 5e-7, 5e-7},
      {"gsl-bsimp", 1e-8, 0, 1e-7, 1e-7}, {"euler", 0, 1e-3, 2.2e-4, 4.4e-5},  {"beuler", 0, 1e-3, 2.2e-4, 4.4e-5},
      {"rk4", 0, 0.05, 5e-8, 5e-8},
  };
  printf("1. RC circuit against the exact solution\n");
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    const rc_case *rc = &cases[c];
    for (int ramp = 0; ramp <= 1; ++ramp) {
      mo_run r;
      mo_error err;
      int st = run(ramp ? "tests/data/rc-ramp.json" : "tests/data/rc-step.json", rc->method, rc->rtol, rc->h, &r, &err);
      CHECK_OK(st, err);
      if (st == MO_OK) {
        double tau, e = rc_error(&r, ramp, &tau);
        double bound = ramp ? rc->bound_ramp : rc->bound_step;
        printf("  %-10s %-5s steps %6ld rhs %7ld  max error %.3g (bound %.3g)\n", rc->method, ramp ? "ramp" : "step",
               r.data->stats.steps, r.data->stats.rhs_evals, e, bound);
        CHECK_CLOSE(tau, 1.0, 1e-9, 0.0);
        CHECK(r.data->trace.n > 500);
        CHECK(e < bound);
      }
      mo_run_free(&r);
    }
  }
}

/* ---- 2 and 5. configuration 4 against cvode-bdf ---------------------------------- */

typedef struct snaps {
  int n;
  double t[8], t_end[8];
  int dir[8];
} snaps;

static void tip_snaps(const mo_run *r, snaps *s) {
  int tip = mo_model_actuator(r->model, "tip");
  s->n = 0;
  for (int i = 0; i < r->data->nsnap && s->n < 8; ++i) {
    const mo_snap *x = &r->data->snaps[i];
    if (x->act != tip || !x->dynamic) continue;
    s->t[s->n] = x->t;
    s->t_end[s->n] = x->t_end;
    s->dir[s->n] = x->dir;
    s->n++;
  }
}

typedef struct c4_case {
  const char *method;
  double rtol, h;
} c4_case;

static double c4_area_ref = NAN; /* cvode-bdf's swept area at rtol 1e-10 */

static void config4(void) {
  printf("2./5. configuration 4: swept area and dynamic snaps against cvode-bdf (rtol 1e-10)\n");
  mo_run ref;
  mo_error err;
  int st = run(CONFIG4, "cvode-bdf", 1e-10, 0, &ref, &err);
  CHECK_OK(st, err);
  if (st != MO_OK) {
    mo_run_free(&ref);
    return;
  }
  double area_ref = ref.metrics->area;
  c4_area_ref = area_ref;
  snaps sref;
  tip_snaps(&ref, &sref);
  printf("  cvode-bdf  area %.10g mm^2, %d dynamic snaps:", area_ref * 1e6, sref.n);
  for (int i = 0; i < sref.n; ++i) printf(" [%.6f, %.6f] s", sref.t[i], sref.t_end[i]);
  printf("\n");
  /* one snap on inflation and one on deflation */
  CHECK(sref.n == 2);
  CHECK(sref.n == 2 && sref.dir[0] == +1 && sref.dir[1] == -1);
  /*
   * Steps: the adaptive methods at rtol 1e-8 (measured area errors 3e-7 to
   * 2e-5).  Fixed steps: the area error is first order for euler and
   * beuler (measured 2.2e-4 at h = 1e-4 s, 2.2e-3 at 1e-3 s) and fourth
   * order for rk4 (4e-6 at 1e-3 s, 3e-4 at 1e-2 s): h = 1e-4, 1e-4, 1e-3
   * stay 4x inside 1e-3 at 0.2 s of run time together.  Explicit Euler is
   * practical here: the stiffest part of the tip's curve, its bottom
   * (dp/dv = 3.5e12 Pa/m^3 behind G = 1.13e-10 m^3/(s Pa)), has
   * |lambda| ~ 400 /s, so h = 1e-4 s is far inside 2/|lambda| = 5 ms.
   */
  static const c4_case cases[] = {
      {"gsl-rkf45", 1e-8, 0}, {"gsl-rk8pd", 1e-8, 0}, {"gsl-msbdf", 1e-8, 0}, {"gsl-bsimp", 1e-8, 0},
      {"euler", 0, 1e-4},     {"rk4", 0, 1e-3},       {"beuler", 0, 1e-4},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    mo_run r;
    st = run(CONFIG4, cases[c].method, cases[c].rtol, cases[c].h, &r, &err);
    CHECK_OK(st, err);
    if (st == MO_OK) {
      double rel = fabs(r.metrics->area - area_ref) / area_ref;
      snaps s;
      tip_snaps(&r, &s);
      double dt = 0.0;
      for (int i = 0; i < s.n && i < sref.n; ++i) {
        dt = fmax(dt, fabs(s.t[i] - sref.t[i]));
        dt = fmax(dt, fabs(s.t_end[i] - sref.t_end[i]));
      }
      printf("  %-10s steps %7ld rhs %8ld jac %5ld fails %5ld wall %.3f s  area rel %.2e  snaps %d, max |dt| %.2e s\n",
             cases[c].method, r.data->stats.steps, r.data->stats.rhs_evals, r.data->stats.jac_evals,
             r.data->stats.err_fails, r.data->stats.wall_s, rel, s.n, dt);
      CHECK(r.data->stats.converged);
      CHECK(rel < 1e-3);
      CHECK(s.n == sref.n);
      for (int i = 0; i < s.n && i < sref.n; ++i) CHECK(s.dir[i] == sref.dir[i]);
      CHECK(dt < 1e-3);
    }
    mo_run_free(&r);
  }
  mo_run_free(&ref);

  /* beuler at h = 0.1 s: Newton cannot follow the snap (on the unstable
   * branch df/dy = +25 /s, so the Newton matrix 1 - h df/dy changes sign
   * between the iterates) and says so */
  mo_run r;
  st = run(CONFIG4, "beuler", 0, 0.1, &r, &err);
  printf("  beuler h = 0.1 s: %s: %s\n", mo_status_name(st), err.msg);
  CHECK(st == MO_ESOLVER);
  CHECK(strstr(err.msg, "method beuler: Newton iteration did not converge at t = ") != NULL);
  mo_run_free(&r);

  /* a step budget too small (max_steps 500; the first segment, 1 s, needs
   * ~1000 adaptive steps at rtol 1e-10): MO_EWORK, from the stepper inside
   * one advance() or from the simulator's per-cycle count between the
   * advance() calls that return at roots.  A fixed step of 1e-4 s takes
   * 180000 steps per 18 s cycle, so it cannot fit 500: bad input at load
   * (engine/model.c, check_step_limits), located at simulate.fixed_step */
  static const char *const work[] = {"gsl-rkf45", "gsl-bsimp", "euler", "beuler"};
  for (size_t i = 0; i < sizeof work / sizeof work[0]; ++i) {
    int adaptive = mo_method_adaptive(mo_method_parse(work[i]));
    st = run_tweaked(CONFIG4, work[i], adaptive ? 1e-10 : 0, adaptive ? 0 : 1e-4, -1, -1, 500, &r, &err);
    printf("  %-10s max_steps 500: %s: %s\n", work[i], mo_status_name(st), err.msg);
    CHECK(st == (adaptive ? MO_EWORK : MO_ESCENE));
    char want[128];
    if (adaptive)
      snprintf(want, sizeof want, "method %s: too much work at t = ", work[i]);
    else
      snprintf(want, sizeof want, "simulate.fixed_step: is 0.0001 s: the 18 s period takes more than max_steps (500)");
    CHECK(adaptive ? strstr(err.msg, want) == err.msg : strstr(err.msg, want) != NULL);
    mo_run_free(&r);
  }
}

/* ---- 3. observed order on the RC ramp ------------------------------------------- */

static void order(const char *method, const double *h, int nh, double expected) {
  double lx[8], ly[8];
  printf("  %-7s", method);
  for (int i = 0; i < nh; ++i) {
    mo_run r;
    mo_error err;
    int st = run("tests/data/rc-ramp.json", method, 0, h[i], &r, &err);
    CHECK_OK(st, err);
    double e = st == MO_OK ? rc_error(&r, 1, NULL) : NAN;
    mo_run_free(&r);
    printf(" h %.4g: %.3e", h[i], e);
    lx[i] = log(h[i]);
    ly[i] = log(e);
  }
  /* least-squares slope of log(error) against log(h) */
  double mx = 0.0, my = 0.0;
  for (int i = 0; i < nh; ++i) {
    mx += lx[i] / nh;
    my += ly[i] / nh;
  }
  double sxy = 0.0, sxx = 0.0;
  for (int i = 0; i < nh; ++i) {
    sxy += (lx[i] - mx) * (ly[i] - my);
    sxx += (lx[i] - mx) * (lx[i] - mx);
  }
  double p = sxy / sxx;
  printf("  -> order %.3f (expected %g)\n", p, expected);
  CHECK(fabs(p - expected) < 0.3);
}

static void orders(void) {
  /*
   * Errors are the largest over the trace, so they include the dense output
   * between steps: Hermite (error O(h^4)) for euler and rk4, the straight
   * line (O(h^2)) for beuler, both of at least the method's order.  The step
   * sizes keep every error in the asymptotic range and far above round-off:
   * euler/beuler errors 7e-4..9e-5 (the O(h^2) part is below 2 % of them),
   * rk4 1.2e-6..2.4e-10 (h <= 0.2 tau; at h = tau the RK4 stability
   * function is no longer close to e^{-h}).  +-0.3 leaves room for the pre-asymptotic
   * h^{p+1} terms and still rejects a method of the neighbouring order.
   */
  printf("3. observed order on the RC ramp (max error over the trace)\n");
  static const double h1[] = {0.02, 0.01, 0.005, 0.0025};
  static const double h4[] = {0.2, 0.1, 0.05, 0.025};
  order("euler", h1, 4, 1.0);
  order("beuler", h1, 4, 1.0);
  order("rk4", h4, 4, 4.0);
}

/* ---- 4. stability on the stiff RC circuit ------------------------------------------ */

static void stability(void) {
  printf("4. stability on rc-stiff (tau = 1 ms)\n");
  const char *scene = "tests/data/rc-stiff.json";
  mo_run r;
  mo_error err;
  /* the limit from the scene itself: lambda = -G k */
  memset(&r, 0, sizeof r);
  mo_run_opts o = mo_run_opts_default();
  int st = mo_run_load(&r, src_path(scene), &o, &err);
  CHECK_OK(st, err);
  double tau = st == MO_OK ? 1.0 / (r.model->edge[0].law.G * 1e11) : 1e-3;
  mo_run_free(&r);
  CHECK_CLOSE(tau, 1e-3, 1e-9, 0.0);
  double hstar = 2.0 * tau;
  const double vinf = 1e5 / 1e11;

  /* just below the limit: |1 - h/tau| = 0.9, the error decays as 0.9^n and
   * is at round-off long before t = T (2600 steps) */
  st = run(scene, "euler", 0, 0.95 * hstar, &r, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    double vend = r.data->trace.v[r.data->trace.n - 1];
    /* 0.9^n < 1e-12 from n = 263 steps, t = 0.5 s, on */
    double late = 0.0;
    for (int i = 0; i < r.data->trace.n; ++i)
      if (r.data->trace.t[i] > 0.6) late = fmax(late, fabs(r.data->trace.v[i] - vinf) / vinf);
    printf("  euler  h = 0.95 h*: ok, final %.15g m^3 (exact %.15g), max error after 0.6 s %.2e\n", vend, vinf, late);
    CHECK_CLOSE(vend, vinf, 1e-12, 0.0);
    CHECK(late < 1e-10);
    /* the stability estimate of a 1-D linear system is |J| itself: h |lambda| / 2 = 0.95 */
    CHECK(r.data->stats.unstable_steps == 0);
    CHECK_CLOSE(r.data->stats.worst_stability, 0.95, 1e-9, 0.0);
  }
  mo_run_free(&r);

  /* just above: |1 - h/tau| = 1.1, the error grows as 1.1^n; ten curve ranges
   * are reached after ~40 steps */
  st = run(scene, "euler", 0, 1.05 * hstar, &r, &err);
  printf("  euler  h = 1.05 h*: %s: %s\n", mo_status_name(st), err.msg);
  CHECK(st == MO_EDIVERGED);
  CHECK(strstr(err.msg, "method euler: solution diverged at t = ") != NULL);
  /* every step so far was beyond the limit, by 5 %: the stepper counted them */
  mo_stats fx;
  memset(&fx, 0, sizeof fx);
  if (r.data && r.data->stepper) r.data->stepper->ops->stats(r.data->stepper, &fx);
  printf("  euler  h = 1.05 h*: %ld of %ld steps beyond the limit, worst ratio %.6g\n", fx.unstable_steps, fx.steps,
         fx.worst_stability);
  CHECK(fx.steps > 0 && fx.unstable_steps == fx.steps);
  CHECK_CLOSE(fx.worst_stability, 1.05, 1e-9, 0.0);
  mo_run_free(&r);

  /* backward Euler at 10 h*: amplification r = 1/(1 + h/tau) = 1/21, so the
   * step-end error is exactly vinf r^n (the exact solution has decayed to
   * e^{-20 n}): monotone, no overshoot, O(tau/h) after the first step and
   * then geometrically smaller; the steady value is exact.  Inside the first
   * step no interpolant of the step ends can follow the 1 ms transient, so
   * the error is measured on the step grid. */
  double h = 10.0 * hstar;
  st = run(scene, "beuler", 0, h, &r, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    const mo_trace *tr = &r.data->trace;
    double rr = 1.0 / (1.0 + h / tau), worst = 0.0, vmax = 0.0;
    int nchk = 0;
    for (int i = 0; i < tr->n; ++i) {
      vmax = fmax(vmax, tr->v[i]);
      double t = tr->t[i], q = t / h;
      long n = lround(q);
      if (n < 1 || fabs(q - (double)n) > 1e-6) continue;
      double exact = vinf * (1.0 - exp(-t / tau));
      double e = fabs(tr->v[i] - exact) / vinf;
      double bound = pow(rr, (double)n) * (1.0 + 1e-9) + 1e-12;
      if (e / bound > worst) worst = e / bound;
      ++nchk;
    }
    double vend = tr->v[tr->n - 1];
    printf("  beuler h = 10 h*: ok, %d step-end samples, max error / (1/21)^n = %.6f, max volume %.15g, final %.15g\n",
           nchk, worst, vmax, vend);
    CHECK(nchk > 100);
    CHECK(worst <= 1.0);
    CHECK(worst > 0.99); /* the error is the BE error, not smaller by luck */
    CHECK(vmax <= vinf * (1.0 + 1e-12));
    CHECK_CLOSE(vend, vinf, 1e-12, 0.0);
  }
  mo_run_free(&r);
}

/* ---- 6. the stepper interface, directly --------------------------------------------- */

typedef struct rootlog {
  int n;
  double t[8];
  int k[8], dir[8];
} rootlog;

static void log_roots(const mo_data *d, int nroot, double t, rootlog *L) {
  for (int k = 0; k < nroot; ++k) {
    if (!d->root_flags[k] || L->n >= 8) continue;
    L->t[L->n] = t;
    L->k[L->n] = k;
    L->dir[L->n] = d->root_flags[k];
    L->n++;
  }
}

/* Integrate config 4's tip over its first rise [0, 1] s (source 0 -> 3e5 Pa)
 * with advance() to a grid (use_step 0) or with step() (use_step 1). */
static int drive(const char *method, int use_step, rootlog *L) {
  mo_run r;
  mo_error err;
  memset(&r, 0, sizeof r);
  mo_run_opts o = mo_run_opts_default();
  o.method = method;
  o.rtol = 1e-8;
  o.fixed_step = 1e-4;
  int st = mo_run_load(&r, src_path(CONFIG4), &o, &err);
  CHECK_OK(st, err);
  if (st != MO_OK) {
    mo_run_free(&r);
    return st;
  }
  const mo_model *m = r.model;
  mo_data *d = r.data;
  CHECK(m->ndyn == 1 && m->nroot == 2);
  mo_stepper *s = NULL;
  st = mo_stepper_make(m, d, &s, &err);
  CHECK_OK(st, err);
  if (st != MO_OK) {
    mo_run_free(&r);
    return st;
  }
  double ta = 0.0, tb = 1.0;
  mo_system_segment(m, d, ta, tb);
  double y[1] = {0.0}, yd[1];
  int tip = mo_model_actuator(m, "tip");
  y[0] = m->act[tip].v0;
  st = s->ops->start(s, ta, y, &err);
  CHECK_OK(st, err);
  L->n = 0;
  double t = ta;
  int bad = 0;
  if (!use_step) {
    /* advance to a grid of 100 outputs: each return is exactly on tout or at
     * a root before it */
    for (int j = 1; j <= 100 && st == MO_OK; ++j) {
      double tout = ta + (tb - ta) * j / 100.0;
      for (;;) {
        double tret;
        int root = 0;
        st = s->ops->advance(s, tout, tb, y, &tret, &root, &err);
        if (st != MO_OK) break;
        if (!(tret >= t && tret <= tout)) bad++;
        if (!root && tret != tout) bad++;
        t = tret;
        if (!root) break;
        log_roots(d, m->nroot, tret, L);
      }
    }
  } else {
    long steps0 = s->ops->steps(s);
    int pending_root = 0;
    for (int it = 0; it < 10000000 && st == MO_OK && t < tb; ++it) {
      double tprev = t, tret;
      int root = 0;
      long before = s->ops->steps(s);
      st = s->ops->step(s, tb, y, &tret, &root, &err);
      if (st != MO_OK) break;
      long after = s->ops->steps(s);
      if (!(tret > tprev && tret <= tb)) bad++;
      /* after a root, the next call returns the same step's rest */
      if (pending_root && after != before) bad++;
      if (!pending_root && after != before + 1) bad++;
      /* dense output inside what was just returned */
      double tm = 0.5 * (tprev + tret);
      if (s->ops->dense(s, tm, yd, &err) != MO_OK || !isfinite(yd[0])) bad++;
      pending_root = root;
      t = tret;
      if (root) log_roots(d, m->nroot, tret, L);
    }
    (void)steps0;
  }
  CHECK_OK(st, err);
  CHECK(bad == 0);
  CHECK(t == tb);
  s->ops->free(s);
  mo_run_free(&r);
  return st;
}

static void interface(void) {
  printf("6. stepper interface on config 4's first rise (roots: k, direction, time)\n");
  rootlog ref;
  drive("cvode-bdf", 0, &ref);
  /* entering the unstable region over the peak, then leaving it over the
   * valley, both increasing */
  CHECK(ref.n == 2);
  static const char *const methods[] = {"gsl-rkf45", "gsl-rk8pd", "gsl-msbdf", "gsl-bsimp", "euler", "rk4", "beuler"};
  for (size_t i = 0; i < sizeof methods / sizeof methods[0]; ++i) {
    for (int use_step = 0; use_step <= 1; ++use_step) {
      rootlog L;
      if (drive(methods[i], use_step, &L) != MO_OK) continue;
      printf("  %-10s %-7s", methods[i], use_step ? "step" : "advance");
      for (int j = 0; j < L.n; ++j) printf(" (%d, %+d, %.6f)", L.k[j], L.dir[j], L.t[j]);
      printf("\n");
      CHECK(L.n == ref.n);
      for (int j = 0; j < L.n && j < ref.n; ++j) {
        CHECK(L.k[j] == ref.k[j] && L.dir[j] == ref.dir[j]);
        CHECK(fabs(L.t[j] - ref.t[j]) < 1e-3);
      }
    }
  }
}

/* ---- 7. the simulator's other corner modes ------------------------------------------ */

static void corner_modes(void) {
  /*
   * corner_reinit off: start() only once, the stepper runs through the
   * corners (every step still ends on each corner: tstop), and once more for
   * each time "periodic": "auto" tightened the tolerances at a floor
   * (engine/periodic.h: gsl-bsimp at rtol 1e-8 with corner_stop off stalls
   * here, once, and then converges).  corner_stop off:
   * tstop = INFINITY, steps cross the waveform's kinks and the sources are
   * evaluated globally.  The adaptive methods' error control resolves the
   * kinks; the fixed steps cross them with a local error of order h^2 times
   * the jump in slope, at the steps used above far below 1e-3 of the area.
   * Same settings and bound as section 2.
   */
  printf("7. configuration 4 with corner_reinit off, and with corner_stop off\n");
  static const c4_case cases[] = {
      {"gsl-rkf45", 1e-8, 0}, {"gsl-rk8pd", 1e-8, 0}, {"gsl-msbdf", 1e-8, 0}, {"gsl-bsimp", 1e-8, 0},
      {"euler", 0, 1e-4},     {"rk4", 0, 1e-3},       {"beuler", 0, 1e-4},
  };
  for (int mode = 0; mode < 2; ++mode) {
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
      mo_run r;
      mo_error err;
      int st = run_tweaked(CONFIG4, cases[c].method, cases[c].rtol, cases[c].h, 0, mode == 0, -1, &r, &err);
      CHECK_OK(st, err);
      if (st == MO_OK) {
        double rel = fabs(r.metrics->area - c4_area_ref) / c4_area_ref;
        printf("  %-14s %-10s steps %7ld restarts %3ld  area rel %.2e\n", mode == 0 ? "no reinit" : "no corner stop",
               cases[c].method, r.data->stats.steps, r.data->stats.restarts, rel);
        CHECK(r.data->stats.restarts == 1 + r.data->stats.tightenings);
        /* without stop times the steps cross the corners at a different
         * phase every cycle, so the cycle-to-cycle noise can reach the
         * periodic tolerance (gsl-bsimp: 1.2e-6 at rtol 1e-8): there only a
         * near-periodic state is required */
        CHECK(r.data->stats.converged || (mode == 1 && r.data->stats.residual < 1e-4));
        CHECK(rel < 1e-3);
      }
      mo_run_free(&r);
    }
  }
}

/* ---- 8. rebinding: a kept stepper reads the new model ------------------------------ */

static void rebinding(void) {
  /*
   * mo_data_bind keeps the stepper when the method is the same; start()
   * must then take the new model's tolerances / step and reset every
   * internal state (GSL's evolve, step and control).  A run at settings A
   * followed, on the same data, by the model of settings B must repeat a
   * fresh run at B exactly (identical arithmetic: relative 1e-13).
   */
  printf("8. rebinding the data (and its stepper) to a model with other settings\n");
  static const char *const methods[] = {"gsl-rkf45", "gsl-rk8pd", "gsl-msbdf", "gsl-bsimp", "euler", "rk4", "beuler"};
  for (size_t i = 0; i < sizeof methods / sizeof methods[0]; ++i) {
    int adaptive = mo_method_adaptive(mo_method_parse(methods[i]));
    double a_rtol = adaptive ? 1e-6 : 0, a_h = adaptive ? 0 : 4e-4;
    double b_rtol = adaptive ? 1e-8 : 0, b_h = adaptive ? 0 : 1e-4;
    mo_run ra, rb;
    mo_error err;
    int st = run(CONFIG4, methods[i], a_rtol, a_h, &ra, &err);
    CHECK_OK(st, err);
    int stb = run(CONFIG4, methods[i], b_rtol, b_h, &rb, &err);
    CHECK_OK(stb, err);
    if (st == MO_OK && stb == MO_OK) {
      /* the model of settings B, compiled from A's spec */
      mo_run_opts o = mo_run_opts_default();
      o.rtol = b_rtol;
      o.fixed_step = b_h;
      mo_run_apply(ra.spec, &o);
      mo_model *mb = NULL;
      mo_metrics *mt = NULL;
      mo_stepper *kept = ra.data->stepper;
      st = mo_model_build(ra.spec, MO_LEVEL_SCENE, &mb, &err);
      CHECK_OK(st, err);
      if (st == MO_OK) st = mo_simulate(mb, ra.data, &err);
      CHECK_OK(st, err);
      if (st == MO_OK) st = mo_metrics_compute(mb, ra.data, &mt, &err);
      CHECK_OK(st, err);
      if (st == MO_OK) {
        double rel = fabs(mt->area - rb.metrics->area) / rb.metrics->area;
        printf("  %-10s area after rebinding %.12g, fresh %.12g (rel %.1e), stepper kept: %s\n", methods[i], mt->area * 1e6,
               rb.metrics->area * 1e6, rel, ra.data->stepper == kept ? "yes" : "no");
        CHECK(ra.data->stepper == kept);
        CHECK(rel < 1e-13);
        CHECK(ra.data->stats.steps == rb.data->stats.steps);
      }
      mo_metrics_free(mt);
      /* the data is bound to mb now: free it before its model */
      mo_data_free(ra.data);
      ra.data = NULL;
      mo_model_free(mb);
    }
    mo_run_free(&ra);
    mo_run_free(&rb);
  }

  /* level 1 -> level 3 (compressible gas, state in kg): same shape, but
   * another state and error scales (mo_system_scale), so binding remakes
   * the stepper for the new level */
  for (size_t i = 0; i < sizeof methods / sizeof methods[0]; ++i) {
    int adaptive = mo_method_adaptive(mo_method_parse(methods[i]));
    double rtol = adaptive ? 1e-8 : 0, h = adaptive ? 0 : 1e-4;
    mo_run ra, rb;
    mo_error err;
    int st = run(CONFIG4, methods[i], rtol, h, &ra, &err);
    CHECK_OK(st, err);
    memset(&rb, 0, sizeof rb);
    mo_run_opts o = mo_run_opts_default();
    o.method = methods[i];
    o.rtol = rtol;
    o.fixed_step = h;
    o.level = 3;
    int stb = mo_run_load(&rb, src_path(CONFIG4), &o, &err);
    if (stb == MO_OK) stb = mo_run_exec(&rb, &err);
    CHECK_OK(stb, err);
    if (st == MO_OK && stb == MO_OK) {
      mo_metrics *mt = NULL;
      st = mo_simulate(rb.model, ra.data, &err);
      CHECK_OK(st, err);
      if (st == MO_OK) st = mo_metrics_compute(rb.model, ra.data, &mt, &err);
      CHECK_OK(st, err);
      if (st == MO_OK) {
        double rel = fabs(mt->area - rb.metrics->area) / rb.metrics->area;
        printf("  %-10s level 1 -> 3: area %.12g, fresh level 3 %.12g (rel %.1e), stepper made for level %d\n",
               methods[i], mt->area * 1e6, rb.metrics->area * 1e6, rel, ra.data->stepper_level);
        CHECK(ra.data->stepper_level == 3);
        CHECK(rel < 1e-13);
      }
      mo_metrics_free(mt);
      mo_data_free(ra.data);
      ra.data = NULL;
    }
    mo_run_free(&ra);
    mo_run_free(&rb);
  }
}

/* ---- 9. a network of three coupled dynamic actuators -------------------------------- */

/* Volumes on the output grid of a run, for comparing runs sample by sample. */
static int output_grid(const mo_run *r, double *t, double *v, int cap) {
  const mo_trace *tr = &r->data->trace;
  int n = 0, na = r->model->nact;
  for (int i = 0; i < tr->n && n < cap; ++i) {
    if (!(tr->flag[i] & MO_SAMPLE_OUTPUT)) continue;
    t[n] = tr->t[i];
    for (int a = 0; a < na && a < 8; ++a) v[(size_t)n * 8 + a] = tr->v[(size_t)i * na + a];
    ++n;
  }
  return n;
}

static void network(void) {
  /*
   * tests/data/network.json: three dynamic actuators with different curves
   * (NM-low, M, NM-high) behind laminar and darcy tubes and two sources, so
   * the Jacobian is 3 x 3 and not symmetric, and two actuators snap
   * through.  Against cvode-bdf at rtol 1e-10 on the 2000-point output
   * grid, error relative to each actuator's curve range.  The snaps are
   * unstable phases (positive eigenvalue) that amplify earlier local
   * errors into a shift of the snap time, so the errors are larger than on
   * the RC circuit: adaptive methods at rtol 1e-8 measure 1.3e-6 (rk8pd) to
   * 4.5e-5 (bsimp), bound 1e-4; euler and beuler at h = 1e-4 s (first
   * order) 3.8e-4, bound 1e-3; rk4 at h = 1e-3 s 1.8e-5, bound 5e-5.
   */
  printf("9. network.json: three coupled dynamic actuators against cvode-bdf (rtol 1e-10)\n");
  const char *scene = "tests/data/network.json";
  enum { CAP = 4096 };
  static double tref[CAP], vref[CAP * 8], t1[CAP], v1[CAP * 8];
  mo_run ref;
  mo_error err;
  int st = run(scene, "cvode-bdf", 1e-10, 0, &ref, &err);
  CHECK_OK(st, err);
  if (st != MO_OK) {
    mo_run_free(&ref);
    return;
  }
  CHECK(ref.model->ndyn == 3);
  int nref = output_grid(&ref, tref, vref, CAP);
  typedef struct nw_case {
    const char *method;
    double rtol, h, bound;
  } nw_case;
  static const nw_case cases[] = {
      {"gsl-rkf45", 1e-8, 0, 1e-4}, {"gsl-rk8pd", 1e-8, 0, 1e-4}, {"gsl-msbdf", 1e-8, 0, 1e-4},
      {"gsl-bsimp", 1e-8, 0, 1e-4}, {"euler", 0, 1e-4, 1e-3},     {"rk4", 0, 1e-3, 5e-5},
      {"beuler", 0, 1e-4, 1e-3},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    mo_run r;
    st = run(scene, cases[c].method, cases[c].rtol, cases[c].h, &r, &err);
    CHECK_OK(st, err);
    if (st == MO_OK) {
      int n = output_grid(&r, t1, v1, CAP);
      CHECK(n == nref);
      double worst = 0.0;
      for (int i = 0; i < n && i < nref; ++i) {
        CHECK(t1[i] == tref[i]);
        for (int k = 0; k < r.model->ndyn; ++k) {
          int a = r.model->dyn_act[k];
          double e = fabs(v1[(size_t)i * 8 + a] - vref[(size_t)i * 8 + a]) / r.model->act[a].vscale;
          if (!(e <= worst)) worst = e;
        }
      }
      printf("  %-10s steps %7ld rhs %8ld jac %6ld  max error %.2e (bound %.2g)", cases[c].method, r.data->stats.steps,
             r.data->stats.rhs_evals, r.data->stats.jac_evals, worst, cases[c].bound);
      printf("\n");
      CHECK(worst < cases[c].bound);
    }
    mo_run_free(&r);
  }
  mo_run_free(&ref);
}

/* ---- 10. a linear chain with a non-symmetric Jacobian, exactly ----------------------- */

typedef struct chain {
  double J[2][2], b[2], yinf[2], l1, l2;
  int a1, a2; /* actuator indices of c1, c2 */
} chain;

static void chain_setup(const mo_run *r, chain *c) {
  const double k1 = 1e11, k2 = 3e11, P0 = 1e5;
  double G1 = r->model->edge[0].law.G, G2 = r->model->edge[1].law.G;
  c->J[0][0] = -(G1 + G2) * k1;
  c->J[0][1] = G2 * k2;
  c->J[1][0] = G2 * k1;
  c->J[1][1] = -G2 * k2;
  c->b[0] = G1 * P0;
  c->b[1] = 0.0;
  c->yinf[0] = P0 / k1;
  c->yinf[1] = P0 / k2;
  double tr = c->J[0][0] + c->J[1][1], det = c->J[0][0] * c->J[1][1] - c->J[0][1] * c->J[1][0];
  double disc = sqrt(tr * tr - 4.0 * det);
  c->l1 = 0.5 * (tr + disc);
  c->l2 = 0.5 * (tr - disc);
  c->a1 = mo_model_actuator(r->model, "c1");
  c->a2 = mo_model_actuator(r->model, "c2");
}

/* y(t) = yinf + expm(J t) (y0 - yinf), y0 = 0; for distinct eigenvalues
 * expm(J t) = (e^{l1 t} (J - l2 I) - e^{l2 t} (J - l1 I)) / (l1 - l2) */
static void chain_exact(const chain *c, double t, double *y) {
  double e1 = exp(c->l1 * t), e2 = exp(c->l2 * t), d = c->l1 - c->l2;
  double E[2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      double Jij = c->J[i][j], I = i == j ? 1.0 : 0.0;
      E[i][j] = (e1 * (Jij - c->l2 * I) - e2 * (Jij - c->l1 * I)) / d;
    }
  for (int i = 0; i < 2; ++i) y[i] = c->yinf[i] - (E[i][0] * c->yinf[0] + E[i][1] * c->yinf[1]);
}

static void chain_test(void) {
  /*
   * tests/data/methods-chain.json: y' = J y + b with
   * J = [[-11, 30], [10, -30]] /s (eigenvalues -0.745, -40.25 /s), exact
   * solution by the 2 x 2 matrix exponential.  Errors relative to each
   * component's steady value.
   *  a. every method against the exact solution: adaptive at rtol 1e-8 as
   *     in section 1 (bound 10 rtol, msbdf 50 rtol); euler and beuler at
   *     h = 1e-3: the first-order error of each mode is at most
   *     h |lambda| / (2e) of its amplitude, 1.4e-4 for the slow mode, which
   *     carries nearly all of the response (measured 1.40e-4), bound 2.5e-4;
   *     rk4 at h = 0.01: on the fast mode z = h lambda = -0.40 and the
   *     error is at most |z|^4 / (120 e) = 8e-5 of its amplitude, a few
   *     percent of the response (measured 2.1e-6), bound 1e-5.
   *  b. beuler at h = 0.5 s, 20 times the fast time constant, where an
   *     explicit method would diverge: the system is linear, so one Newton
   *     step with the exact Jacobian solves (I - h J) y+ = y + h b exactly
   *     and the second confirms it: exactly 2 iterations per step, and the
   *     step ends equal the backward Euler recurrence computed here to
   *     1e-12.  A wrong (e.g. transposed) Jacobian in the Newton matrix
   *     converges slowly or not at all at h |lambda| = 20.
   */
  printf("10. methods-chain.json: linear 2 x 2 system with a non-symmetric Jacobian, exact solution\n");
  const char *scene = "tests/data/methods-chain.json";
  typedef struct ch_case {
    const char *method;
    double rtol, h, bound;
  } ch_case;
  static const ch_case cases[] = {
      {"gsl-rkf45", 1e-8, 0, 1e-7}, {"gsl-rk8pd", 1e-8, 0, 1e-7}, {"gsl-msbdf", 1e-8, 0, 5e-7},
      {"gsl-bsimp", 1e-8, 0, 1e-7}, {"euler", 0, 1e-3, 2.5e-4},   {"rk4", 0, 0.01, 1e-5},
      {"beuler", 0, 1e-3, 2.5e-4},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    mo_run r;
    mo_error err;
    int st = run(scene, cases[c].method, cases[c].rtol, cases[c].h, &r, &err);
    CHECK_OK(st, err);
    if (st == MO_OK) {
      chain ch;
      chain_setup(&r, &ch);
      const mo_trace *tr = &r.data->trace;
      int na = r.model->nact;
      double worst = 0.0, y[2];
      for (int i = 0; i < tr->n; ++i) {
        chain_exact(&ch, tr->t[i], y);
        double e1 = fabs(tr->v[(size_t)i * na + ch.a1] - y[0]) / ch.yinf[0];
        double e2 = fabs(tr->v[(size_t)i * na + ch.a2] - y[1]) / ch.yinf[1];
        double e = fmax(e1, e2);
        if (!(e <= worst)) worst = e;
      }
      printf("  %-10s steps %6ld rhs %7ld jac %5ld  max error %.2e (bound %.2g)\n", cases[c].method, r.data->stats.steps,
             r.data->stats.rhs_evals, r.data->stats.jac_evals, worst, cases[c].bound);
      CHECK(r.model->ndyn == 2);
      CHECK(fabs(ch.l2 / ch.l1) > 50.0); /* the scene is the stiff one described above */
      CHECK(worst < cases[c].bound);
    }
    mo_run_free(&r);
  }

  /* b. backward Euler at h = 0.5 s against its own recurrence */
  const double h = 0.5;
  mo_run r;
  mo_error err;
  int st = run(scene, "beuler", 0, h, &r, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    chain ch;
    chain_setup(&r, &ch);
    /* M = I - h J, y+ = M^{-1} (y + h b) by Cramer's rule */
    double M00 = 1.0 - h * ch.J[0][0], M01 = -h * ch.J[0][1], M10 = -h * ch.J[1][0], M11 = 1.0 - h * ch.J[1][1];
    double det = M00 * M11 - M01 * M10;
    double yb[2] = {0.0, 0.0}, worst = 0.0;
    const mo_trace *tr = &r.data->trace;
    int na = r.model->nact, n = 0, nchk = 0;
    for (int i = 0; i < tr->n; ++i) {
      double q = tr->t[i] / h;
      long k = lround(q);
      if (fabs(q - (double)k) > 1e-9) continue;
      while (n < k) {
        double r0 = yb[0] + h * ch.b[0], r1 = yb[1] + h * ch.b[1];
        yb[0] = (M11 * r0 - M01 * r1) / det;
        yb[1] = (M00 * r1 - M10 * r0) / det;
        ++n;
      }
      double e1 = fabs(tr->v[(size_t)i * na + ch.a1] - yb[0]) / ch.yinf[0];
      double e2 = fabs(tr->v[(size_t)i * na + ch.a2] - yb[1]) / ch.yinf[1];
      worst = fmax(worst, fmax(e1, e2));
      ++nchk;
    }
    double per = (double)r.data->stats.nl_iters / (double)r.data->stats.steps;
    printf("  beuler h = 0.5 s (h |lambda_max| = %.1f): %d step ends, max deviation from the BE recurrence %.1e, "
           "Newton iterations per step %.3f\n",
           -h * ch.l2, nchk, worst, per);
    CHECK(nchk >= 10);
    CHECK(worst < 1e-12);
    CHECK(r.data->stats.nl_iters == 2 * r.data->stats.steps);
    CHECK(r.data->stats.nl_fails == 0);
  }
  mo_run_free(&r);
}

/* ---- 11. a fixed step an adaptive method ignores ---------------------------------- */

/* The model's step-unused warnings for a method and a fixed step (0: none given). */
static int step_unused(const char *method, double h) {
  mo_run r;
  mo_error err;
  memset(&r, 0, sizeof r);
  mo_run_opts o = mo_run_opts_default();
  o.method = method;
  o.fixed_step = h;
  int st = mo_run_load(&r, src_path(CONFIG4), &o, &err);
  CHECK_OK(st, err);
  int n = st == MO_OK ? mo_warnings_count(&r.model->warn, MO_CHECK_STEP_UNUSED) : -1;
  mo_run_free(&r);
  return n;
}

static void fixed_step_unused(void) {
  CHECK(step_unused("cvode-bdf", 1e-3) == 1);
  CHECK(step_unused("gsl-rkf45", 1e-3) == 1);
  CHECK(step_unused("auto", 1e-3) == 1); /* auto chooses an adaptive method */
  CHECK(step_unused("cvode-bdf", 0.0) == 0);
  CHECK(step_unused("rk4", 1e-3) == 0);
  CHECK(step_unused("beuler", 1e-3) == 0);
}

int main(void) {
  TEST_INIT();
  fixed_step_unused();
  rc_accuracy();
  config4();
  orders();
  stability();
  interface();
  corner_modes();
  rebinding();
  network();
  chain_test();
  TEST_MAIN_END();
}
