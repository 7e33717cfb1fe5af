/*
 * test_methods_sundials.c: the ARKODE and IDA steppers against exact
 * solutions and against CVODE.
 *
 * 1. RC circuit (tests/data/rc-step.json, rc-ramp.json: tau = 1 s) against
 *    its exact solution (see test_analytic.c) for arkode-erk, arkode-dirk,
 *    ida and cvode-adams at the scenes' rtol 1e-11 (atol 1e-20 m^3, i.e.
 *    pure relative control).  The circuit is contractive, so local errors
 *    do not grow: the global error is C rtol of the response with a
 *    method-dependent C (measured at rtol 1e-11: arkode-erk 3.2e-13,
 *    arkode-dirk 4.8e-13, cvode-adams 3.4e-12, ida 7.1e-11, i.e. C = 0.03
 *    for the RK pairs, whose error estimate is of the embedded lower-order
 *    solution, up to 7 for IDA's BDF).  Bounds: 1e-11 (erk, dirk), 1e-10
 *    (adams), 1e-9 (ida): 14-30x the measured error, so they hold across
 *    compilers and optimisation levels but catch a tolerance that is not
 *    passed through (rtol x1000 moves the error by ~1000x) and, by orders
 *    of magnitude, any error in the flow law, a sign or the waveform (a 1 %
 *    change of G gives ~4e-3 on the step response).
 * 2. The paper's scenes: ida at rtol 1e-10 against cvode-bdf at rtol 1e-10
 *    on config 4 (swept area, strokes) and the Fig. 4 array (delays,
 *    strokes): 1e-6 relative (measured 2.6e-7 for the area, <1e-7 for the
 *    rest).  That is near the floor of the metrics themselves: they are
 *    computed from samples that follow each integrator's own steps, which
 *    moves them by up to a few 1e-6 between two methods at rtol 1e-10
 *    (arkode-erk 3.7e-6, arkode-dirk 3.4e-6), so the volumes on the uniform
 *    output grid are compared too: 1e-6 of each actuator's volume scale
 *    (measured ~1e-8).  arkode-dirk at rtol 1e-8 against the same
 *    reference: 1e-4 on the metrics, 1e-5 on the volumes (measured 2e-7).
 *    arkode-erk and cvode-adams at the default rtol on config 4: they
 *    complete (the scene is not stiff enough to stall an explicit method)
 *    and agree to 1e-4; a run that fails must fail cleanly with MO_EWORK.
 * 3. tests/data/network.json (darcy and laminar tubes, two sources, a
 *    pressure-controlled actuator): ida against cvode-bdf, both at rtol
 *    1e-10, on the output grid of every actuator's volume and at the end:
 *    1e-6 of the actuator's volume scale (measured 1e-8 and 1e-10).
 *    tests/data/config4-darcy.json with ida at rtol 1e-3, 1e-5 and 1e-6
 *    completes and agrees with cvode-bdf at 1e-10 (area, strokes) to 300
 *    rtol (measured 15-35 rtol; cvode-bdf itself at those rtols: 24-345).
 *    The Darcy flow reverses there, which at 1e-3 and 1e-5 needs the
 *    stepper's recovery from a Newton failure (consistent re-initialisation).
 * 4. Dynamic snaps of config 4 (the tip crossing its unstable region under
 *    the ODE): every method finds the same snaps as cvode-bdf, at times
 *    within 1e-3 s (measured: 1e-9 s for ida to 1e-5 s for cvode-adams).
 * 5. Interface: ida refuses model level 3 (MO_EARG); the counters are
 *    filled; no method but CVODES tracks the supply (mass balance off); a
 *    step limit ends a run with MO_EWORK "method NAME: too much work at t =
 *    ..."; the
 *    RC step response with corner stops off (advance() and step() without
 *    a stop time) is as exact as with them.
 * Runtime: well under 1 s.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "physics/restrictor.h"
#include "run/run.h"
#include "testutil.h"

static const char *scene(const char *dir, const char *name) { return test_source("%s/%s", dir, name); }

/* Load and run a scene with a method and rtol (0: keep the scene's), an
 * optional level (-2: keep) and an optional tweak of the spec. */
static int run_with(const char *path, const char *method, double rtol, int level, void (*tweak)(mo_spec *),
                    mo_run *r, mo_error *err) {
  mo_run_opts o = mo_run_opts_default();
  o.method = method;
  o.rtol = rtol;
  o.level = level;
  int st = mo_run_load(r, path, &o, err);
  if (st == MO_OK && tweak) {
    mo_model_free(r->model);
    mo_data_free(r->data);
    r->model = NULL;
    r->data = NULL;
    tweak(r->spec);
    st = mo_model_build(r->spec, MO_LEVEL_SCENE, &r->model, err);
    if (st == MO_OK) st = mo_data_make(r->model, &r->data, err);
  }
  if (st == MO_OK) st = mo_run_exec(r, err);
  return st;
}

static int run_ok(const char *path, const char *method, double rtol, void (*tweak)(mo_spec *), mo_run *r) {
  mo_error err;
  int st = run_with(path, method, rtol, -2, tweak, r, &err);
  CHECK_OK(st, err);
  return st == MO_OK;
}

static double rel(double a, double b) { return fabs(a - b) / fabs(b); }

static void stats_line(const char *what, const mo_run *r) {
  const mo_stats *s = &r->data->stats;
  printf("  %-34s steps %7ld rhs %8ld jac %6ld setups %6ld nl %7ld errfail %5ld nlfail %4ld wall %.3f s\n", what,
         s->steps, s->rhs_evals, s->jac_evals, s->lin_setups, s->nl_iters, s->err_fails, s->nl_fails, s->wall_s);
}

/* ---- 1. RC circuit ----------------------------------------------------------- */

static void no_corner_stop(mo_spec *s) { s->sim.corner_stop = 0; }
static void few_steps(mo_spec *s) { s->sim.max_steps = 50; }

/* Bound on the error of each method at the scenes' rtol 1e-11 (see the header). */
static double rc_bound(const char *method) {
  if (!strcmp(method, "arkode-erk") || !strcmp(method, "arkode-dirk")) return 1e-11;
  if (!strcmp(method, "cvode-adams")) return 1e-10;
  return 1e-9; /* ida */
}

static void rc(const char *name, int ramp, const char *method, void (*tweak)(mo_spec *)) {
  mo_run r;
  if (!run_ok(scene("tests/data", name), method, 0.0, tweak, &r)) {
    mo_run_free(&r);
    return;
  }
  const double k = 1e11;
  double tau = 1.0 / (r.model->edge[0].law.G * k);
  CHECK_CLOSE(tau, 1.0, 1e-9, 0.0);
  double P0 = 1e5, a = 4e4, T = r.model->period;
  double scale = ramp ? a * T / k : P0 / k;
  double maxerr = 0.0;
  const mo_trace *tr = &r.data->trace;
  for (int i = 0; i < tr->n; ++i) {
    double t = tr->t[i];
    double exact = ramp ? (a / k) * (t - tau * (1.0 - exp(-t / tau))) : (P0 / k) * (1.0 - exp(-t / tau));
    double e = fabs(tr->v[i] - exact) / scale;
    if (e > maxerr) maxerr = e;
  }
  printf("  %-12s %-12s %s %5d samples, %6ld steps, max error %.3g of the response\n", name, method,
         tweak ? "no corner stops" : "corner stops   ", tr->n, r.data->stats.steps, maxerr);
  CHECK(tr->n > 500);
  CHECK(r.model->set.rtol == 1e-11); /* the bounds are for this tolerance */
  CHECK(maxerr < rc_bound(method));
  mo_run_free(&r);
}

/* ---- 2. scene metrics against cvode-bdf ------------------------------------------ */

static void compare_metrics(const char *what, const mo_run *r, const mo_run *ref, double tol) {
  const mo_metrics *m = r->metrics, *m0 = ref->metrics;
  if (m0->has_cilium) {
    printf("  %-34s swept area %.12g vs %.12g rel %.2e\n", what, m->area, m0->area, rel(m->area, m0->area));
    CHECK(rel(m->area, m0->area) < tol);
  }
  if (m0->has_array) {
    printf("  %-34s delays %.12g / %.12g s vs %.12g / %.12g rel %.2e / %.2e\n", what, m->delay_inflation,
           m->delay_deflation, m0->delay_inflation, m0->delay_deflation,
           rel(m->delay_inflation, m0->delay_inflation), rel(m->delay_deflation, m0->delay_deflation));
    CHECK(rel(m->delay_inflation, m0->delay_inflation) < tol);
    CHECK(rel(m->delay_deflation, m0->delay_deflation) < tol);
  }
  double worst = 0.0;
  for (int a = 0; a < ref->model->nact; ++a) {
    double e = rel(m->act[a].stroke, m0->act[a].stroke);
    if (e > worst) worst = e;
    CHECK(e < tol);
  }
  printf("  %-34s strokes: worst rel %.2e\n", what, worst);
}

/* The dynamic snaps of r match those of ref (same actuators, directions,
 * branches) at times within dt. */
static void compare_snaps(const char *what, const mo_run *r, const mo_run *ref, double dt) {
  const mo_data *d = r->data, *d0 = ref->data;
  int n = 0, n0 = 0;
  double worst = 0.0;
  for (int i = 0; i < d0->nsnap; ++i) n0 += d0->snaps[i].dynamic;
  for (int i = 0; i < d->nsnap; ++i) n += d->snaps[i].dynamic;
  CHECK(n0 > 0); /* the scene does snap dynamically: the check is not vacuous */
  CHECK(n == n0);
  for (int i = 0, j = 0; i < d0->nsnap && j < d->nsnap;) {
    if (!d0->snaps[i].dynamic) {
      ++i;
      continue;
    }
    if (!d->snaps[j].dynamic) {
      ++j;
      continue;
    }
    const mo_snap *a = &d->snaps[j], *b = &d0->snaps[i];
    CHECK(a->act == b->act && a->dir == b->dir && a->from == b->from && a->to == b->to);
    double e = fabs(a->t - b->t);
    if (e > worst) worst = e;
    CHECK(e < dt);
    ++i;
    ++j;
  }
  printf("  %-34s %d dynamic snaps, worst time difference %.2e s\n", what, n, worst);
}

/* Largest difference of the actuators' volumes on the output grid, relative
 * to each actuator's volume scale. */
static double trace_difference(const mo_run *r, const mo_run *ref) {
  const mo_trace *a = &r->data->trace, *b = &ref->data->trace;
  int na = ref->model->nact;
  double worst = 0.0;
  int i = 0, j = 0, matched = 0;
  while (i < a->n && j < b->n) {
    if (!(a->flag[i] & MO_SAMPLE_OUTPUT)) {
      ++i;
      continue;
    }
    if (!(b->flag[j] & MO_SAMPLE_OUTPUT)) {
      ++j;
      continue;
    }
    CHECK_CLOSE(a->t[i], b->t[j], 0.0, 1e-9);
    for (int k = 0; k < na; ++k) {
      double e = fabs(a->v[(size_t)i * na + k] - b->v[(size_t)j * na + k]) / ref->model->act[k].vscale;
      if (e > worst) worst = e;
    }
    ++matched;
    ++i;
    ++j;
  }
  CHECK(matched == ref->model->set.samples);
  return worst;
}

static void scenes(void) {
  static const char *files[] = {"fig3-config4.json", "fig4-metachrony.json"};
  for (int f = 0; f < 2; ++f) {
    const char *file = scene("problems", files[f]);
    char name[4096];
    snprintf(name, sizeof name, "%s", file);
    mo_run ref, ida, dirk;
    printf("%s\n", files[f]);
    if (run_ok(name, "cvode-bdf", 1e-10, NULL, &ref)) {
      stats_line("cvode-bdf rtol 1e-10", &ref);
      if (run_ok(name, "ida", 1e-10, NULL, &ida)) {
        stats_line("ida rtol 1e-10", &ida);
        compare_metrics("ida 1e-10 vs cvode-bdf 1e-10", &ida, &ref, 1e-6);
        double diff = trace_difference(&ida, &ref);
        printf("  %-34s volumes on the output grid: %.2e of the volume scale\n", "ida 1e-10 vs cvode-bdf 1e-10", diff);
        CHECK(diff < 1e-6);
        if (f == 0) compare_snaps("ida 1e-10", &ida, &ref, 1e-3);
      }
      mo_run_free(&ida);
      if (run_ok(name, "arkode-dirk", 1e-8, NULL, &dirk)) {
        stats_line("arkode-dirk rtol 1e-8", &dirk);
        compare_metrics("arkode-dirk 1e-8 vs cvode-bdf 1e-10", &dirk, &ref, 1e-4);
        double diff = trace_difference(&dirk, &ref);
        printf("  %-34s volumes on the output grid: %.2e of the volume scale\n", "arkode-dirk 1e-8 vs cvode-bdf", diff);
        CHECK(diff < 1e-5);
        if (f == 0) compare_snaps("arkode-dirk 1e-8", &dirk, &ref, 1e-3);
      }
      mo_run_free(&dirk);
      if (f == 0) {
        /* the explicit methods at the default rtol: they either agree or fail cleanly */
        static const char *expl[] = {"arkode-erk", "cvode-adams"};
        for (int k = 0; k < 2; ++k) {
          mo_run r;
          mo_error err;
          int st = run_with(name, expl[k], 0.0, -2, NULL, &r, &err);
          char what[64];
          snprintf(what, sizeof what, "%s default rtol", expl[k]);
          if (st == MO_OK) {
            stats_line(what, &r);
            compare_metrics(what, &r, &ref, 1e-4);
            compare_snaps(what, &r, &ref, 1e-3);
          } else {
            printf("  %s: failed: %s\n", what, err.msg);
            CHECK(st == MO_EWORK);
            CHECK(strstr(err.msg, "too much work") != NULL);
          }
          mo_run_free(&r);
        }
      }
    }
    mo_run_free(&ref);
  }
}

/* ---- 3. the branching network ------------------------------------------------------ */

static void network(void) {
  printf("network.json\n");
  char name[4096];
  snprintf(name, sizeof name, "%s", scene("tests/data", "network.json"));
  mo_run ref, ida;
  if (run_ok(name, "cvode-bdf", 1e-10, NULL, &ref) && run_ok(name, "ida", 1e-10, NULL, &ida)) {
    CHECK(ref.model->ndyn == 3 && ref.model->npc == 1 && ref.model->nsrc == 2);
    int darcy = 0;
    for (int e = 0; e < ref.model->nedge; ++e) darcy += ref.model->edge[e].law.law == MO_LAW_DARCY;
    CHECK(darcy == 1);
    stats_line("cvode-bdf rtol 1e-10", &ref);
    stats_line("ida rtol 1e-10", &ida);
    double diff = trace_difference(&ida, &ref);
    int na = ref.model->nact;
    const mo_trace *t1 = &ida.data->trace, *t0 = &ref.data->trace;
    double fin = 0.0, moved = 0.0;
    for (int k = 0; k < na; ++k) {
      double v1 = t1->v[(size_t)(t1->n - 1) * na + k], v0 = t0->v[(size_t)(t0->n - 1) * na + k];
      double e = fabs(v1 - v0) / ref.model->act[k].vscale;
      if (e > fin) fin = e;
      double m = fabs(v0 - t0->v[k]) / ref.model->act[k].vscale;
      if (m > moved) moved = m;
    }
    printf("  ida vs cvode-bdf: trace %.2e, final volumes %.2e of the volume scale (largest change %.2f)\n", diff, fin,
           moved);
    CHECK(moved > 0.1); /* the actuators do move: the comparison is not 0 = 0 */
    CHECK(diff < 1e-6);
    CHECK(fin < 1e-6);
  }
  mo_run_free(&ref);
  mo_run_free(&ida);
  /* at loose tolerances a Darcy flow reversal needs IDA's recovery from a
   * Newton failure (config4-darcy at rtol 1e-3 and 1e-5 fails without it);
   * the recovered runs agree with the reference to their tolerance */
  snprintf(name, sizeof name, "%s", scene("tests/data", "config4-darcy.json"));
  if (run_ok(name, "cvode-bdf", 1e-10, NULL, &ref)) {
    static const double rtols[] = {1e-3, 1e-5, 1e-6};
    for (int k = 0; k < 3; ++k) {
      if (run_ok(name, "ida", rtols[k], NULL, &ida)) {
        char what[128];
        long corner_starts = (long)ida.data->stats.cycles * ida.model->ncorner;
        snprintf(what, sizeof what, "ida rtol %g config4-darcy (%ld recoveries)", rtols[k],
                 ida.data->stats.restarts - corner_starts);
        stats_line(what, &ida);
        compare_metrics(what, &ida, &ref, 300.0 * rtols[k]);
      }
      mo_run_free(&ida);
    }
  }
  mo_run_free(&ref);
}

/* ---- 5. interface ---------------------------------------------------------------------- */

static void interface(void) {
  printf("interface\n");
  char name[4096];
  mo_run r;
  mo_error err;
  snprintf(name, sizeof name, "%s", scene("tests/data", "rc-step.json"));
  int st = run_with(name, "ida", 0.0, 3, NULL, &r, &err);
  printf("  ida at level 3: %s\n", err.msg);
  CHECK(st == MO_EARG);
  CHECK(strstr(err.msg, "method ida: supports model levels 0-2") != NULL);
  mo_run_free(&r);

  /* counters and the mass balance (not tracked) */
  static const char *methods[] = {"arkode-erk", "arkode-dirk", "ida"};
  snprintf(name, sizeof name, "%s", scene("problems", "fig3-config4.json"));
  for (int k = 0; k < 3; ++k) {
    if (run_ok(name, methods[k], 1e-8, NULL, &r)) {
      const mo_stats *s = &r.data->stats;
      CHECK(s->steps > 100 && s->rhs_evals > s->steps && s->cycle_steps > 0 && s->cycle_steps < s->steps);
      CHECK(s->restarts > r.data->stats.cycles); /* a start at every corner */
      if (k > 0) CHECK(s->jac_evals > 0 && s->lin_setups >= s->jac_evals && s->nl_iters >= s->steps);
      CHECK(!s->mass_balance_ok);
      CHECK(isnan(r.metrics->mass_balance_error));
    }
    mo_run_free(&r);
  }
  /* a step limit ends each method cleanly with MO_EWORK and a message that
   * names the method and the time */
  for (int k = 0; k < 3; ++k) {
    int st2 = run_with(name, methods[k], 1e-8, -2, few_steps, &r, &err);
    printf("  %s, max_steps 50: %s\n", methods[k], err.msg);
    CHECK(st2 == MO_EWORK);
    char want[64];
    snprintf(want, sizeof want, "method %s: too much work at t = ", methods[k]);
    CHECK(strstr(err.msg, want) == err.msg);
    mo_run_free(&r);
  }
  /* no corner stops: advance() and step() without a stop time.  The RC
   * step has one segment and a constant source, so no forcing can hide
   * between steps (the ramp's periodic extension jumps back to 0 at T,
   * which a step crossing T smears into the closing sample by design). */
  for (int k = 0; k < 3; ++k) rc("rc-step.json", 0, methods[k], no_corner_stop);
}

int main(void) {
  TEST_INIT();
  printf("RC circuit against the exact solution\n");
  static const char *methods[] = {"arkode-erk", "arkode-dirk", "ida", "cvode-adams"};
  for (int k = 0; k < 4; ++k) {
    rc("rc-step.json", 0, methods[k], NULL);
    rc("rc-ramp.json", 1, methods[k], NULL);
  }
  scenes();
  network();
  interface();
  TEST_MAIN_END();
}
