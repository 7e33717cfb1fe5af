/*
 * test_periodic.c: the periodic steady state by cycling and by shooting
 * (engine/periodic.h).
 *
 * 1. Monodromy.  The sensitivities' dPhi/du equals central difference
 *    quotients of the cycle map (step 1e-4 of the volume range) on
 *    tests/data/slow-array.json, entry by entry within 1e-2 of the largest
 *    entry: the quotients' truncation error is O(h^2 Phi''') and the
 *    sensitivities carry tolerances of 1e-5.
 * 2. Agreement.  Shooting (from the trajectory, and from the settled state)
 *    reaches the periodic state cycling reaches on the Fig. 4 array and on
 *    Fig. 3 configuration 4: delays within 1e-5 T and strokes and areas
 *    within 5e-5 relative.  Both runs end within periodic_tol (1e-6 of the
 *    volume range per cycle) of a fixed point of the numerical cycle map,
 *    whose own accuracy is set by rtol 1e-7 per cycle; measured
 *    differences are 1e-7 T and 7e-6 relative.  The default start (auto)
 *    is the settled state on both (their slowest modes decay within the
 *    hold before the section), says so in summary.json, and takes at most
 *    4 cycle-equivalents on the array; the trajectory fewer than cycling's
 *    10.
 * 3. A creeping scene (slow-array): cycling's answer is honest (converged
 *    only when the distance estimate is below periodic_tol too), auto
 *    shoots there, costs a fifth of cycling's cycle-equivalents, and
 *    agrees with cycling; on the paper's scenes auto cycles, exactly as
 *    "cycle" does (deterministic).
 * 4. The event-changing case: problems/stiff-chain.json, whose last
 *    actuator's snap is marginal (the settled start finds a second periodic
 *    state with that snap 1 s later, so the default start there is the
 *    trajectory).  Shooting may fall back to cycling,
 *    but a run is reported converged exactly when its recorded cycle's
 *    residual is below periodic_tol, and a fallback says why.
 * 5. An unsteady residual (engine/periodic.h, MO_RISE_BAND): the carpet of
 *    problems/ at periodic_tol 1e-6 converges only after its residual rose
 *    from 1.38e-6 to 1.41e-6 (a few cycles before the end): the run says
 *    so (periodic-unsteady, with the rise between periodic_tol and
 *    MO_RISE_BAND x periodic_tol); at its own periodic_tol (3e-6) it does
 *    not, nor do the paper's scenes, the stiff chain and chain-64, whose
 *    residuals shrink every cycle or wander below periodic_tol.
 * 6. Backtracking (engine/periodic.h): on tests/data/patterns.json the
 *    third full Newton step raises the residual (measured 0.203 -> 0.685),
 *    its half lowers it (0.106), and at the fifth neither the step nor its
 *    halves do: shooting gives up there, saying so, before
 *    MO_SHOOT_MAX_ITERS (measured 4 iterations), and cycling converges.  A
 *    step accepted without the residual test runs to the iteration limit.
 * 7. A source that jumps at the section.  tests/data/rc-plateau.json is a
 *    linear RC (linear curve, laminar tube) behind a pressure-controlled
 *    a0, fed by a square wave (rise and fall 0): its longest flat segment
 *    ends at the fall, the section.  The cycle map is affine, so one Newton
 *    step reaches the periodic state to round-off.  With the delay set to 0
 *    the square wave jumps at t = 0, the cycle's start: the RC time
 *    (1/398 s) is far below the 10 s hold, so cycling converges within 3
 *    cycles (measured 2).  Both residuals compare the cycle's ends from the
 *    same side of the jump: from opposite sides a0's volume differs by its
 *    stroke, a third of its curve's volume range, in every cycle.
 * 8. The trend of an unconverged run (mo_periodic_trend), which the
 *    not-periodic warning turns into advice.  On made-up residuals: a
 *    geometric sequence shrinks at its ratio (to round-off) and needs the
 *    cycles that reach tol (1 - rho) / rho; a wander stalls; a residual of
 *    0.1 or more is a state still changing; three residuals, or a zero
 *    one, tell nothing.  Measured: the slow array cut at 30 cycles is
 *    shrinking, and the cycles it predicts come within 15 % of the ones
 *    cycling takes (measured 143 against 156: the rate over its last 8
 *    cycles, 0.928, is a little faster than its slowest mode's); the stiff
 *    chain at periodic_tol 1e-10 stalls at rtol 1e-7, 1e-8 and 1e-9, and
 *    the floor it stalls at falls by more than 10 over the two decades of
 *    rtol (measured: the largest residual of the last 8 cycles 2.7e-6,
 *    5.6e-7, 7.5e-8), as the advice to tighten rtol assumes; the Fig. 4
 *    array cut at 4 cycles (residual 0.26) is still changing.
 * 9. Auto at a floor (engine/periodic.h, MO_AUTO_TIGHTEN): the stiff chain
 *    at periodic_tol 1e-7 stalls at rtol 1e-7 (plain cycling: 40 cycles,
 *    not converged, no tightening); auto tightens the tolerances (measured
 *    once, to rtol 1e-8), converges (measured in 14 cycles), says so in
 *    its note and summary.json, and its delay agrees with a plain run at
 *    rtol 1e-9 within 1e-6 T (measured 3.2e-8 T; the stalled run's is
 *    1.9e-7 T off).  So too without the restarts at the corners
 *    ("corner_reinit": false), where only the restart that the tightening
 *    asks for (mo_cycle.retol) brings the new tolerances in.
 * 10. Recording ahead (engine/periodic.h, MO_AHEAD_RHO_MAX).  The Fig. 4
 *    array's residuals shrink by 0.113 a cycle, so the cycle after
 *    8.6e-6 is recorded at once, converges (9.7e-7) and is the result:
 *    10 cycles, where a converged cycle and then a recorded one took 11
 *    (measured before the change).  It agrees with a run to periodic_tol
 *    1e-8 as shooting does with cycling (case 2's bounds: the state is
 *    within about 1.2e-7 of the volume range of the fixed point).  The
 *    stiff chain (ratios 0.053, 0.067) likewise: 6 cycles for 7; the
 *    carpet (one plunge, from 0.77 to 3.9e-6) 3 for 4.  The slow array
 *    (0.93 a cycle) is not recorded ahead (its distance estimate alone
 *    rules that out above a ratio of 0.5).  The threshold itself: a linear
 *    RC (tests/data/rc-plateau.json, its tube's bore set for a contraction
 *    of exactly 0.25 or 0.4 a cycle) is recorded ahead at 0.25 and not at
 *    0.4, where the prediction and the distance estimate would allow it.
 * 11. Anderson mixing (engine/periodic.h, MO_ANDERSON_DEPTH), every run
 *    by cvode-bdf so that all iterate one cycle map (auto's method choice
 *    depends on whether it may shoot).  On the creeping chain of 24
 *    (tests/data/slow-chain.json, too large to shoot densely) cycling takes
 *    481 cycles; auto mixes (summary.json says "anderson" and counts the
 *    mixed cycles), as "anderson" does, each in at most a fifth of
 *    cycling's cycles (measured 62 and 62).  On the slow array "anderson"
 *    takes at most 0.3 of cycling's 156 (22).  The convergence test claims
 *    that the recorded cycle's start lies within periodic_tol (of each
 *    curve's volume range) of the periodic state; so it does, against a run
 *    mixed to periodic_tol 1e-10 (residual 3e-14 and 9e-13): measured
 *    2.7e-8 and 7.8e-8, where the distance estimates read 1.7e-7 and
 *    2.4e-7, and the estimate is at least half the distance measured.  Its
 *    contraction is the slowest mode's: on the slow array within 0.01 of
 *    the largest eigenvalue of the monodromy (CVODES sensitivities at the
 *    reference's start): measured 0.9335 against 0.9347, where cycling's
 *    ratios before mixing read 0.8978, and the case fails without the Ritz
 *    values.  It fails too when the mixed state is never used (481
 *    cycles).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_complex_math.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_errno.h>

#include "engine/periodic.h"
#include "engine/sim.h"
#include "report/summary.h"
#include "run/run.h"
#include "testutil.h"
#include "testscene.h"

static const char *scene(const char *dir, const char *name) { return test_source("%s/%s.json", dir, name); }


/* What summary.json says the run used ("periodic.used"), as a string compared with want. */
static int summary_used_is(const mo_run *r, const char *want) {
  json_t *sum = mo_summary_json(r->model, r->data, r->metrics);
  const char *used = sum ? json_string_value(json_object_get(json_object_get(sum, "periodic"), "used")) : NULL;
  int same = used && !strcmp(used, want);
  if (!same) fprintf(stderr, "summary.json periodic.used: '%s', expected '%s'\n", used ? used : "(none)", want);
  json_decref(sum);
  return same;
}

/* What summary.json says shooting started from ("periodic.start.used"), compared with want. */
static int summary_start_is(const mo_run *r, const char *want) {
  json_t *sum = mo_summary_json(r->model, r->data, r->metrics);
  json_t *start = sum ? json_object_get(json_object_get(sum, "periodic"), "start") : NULL;
  const char *used = json_string_value(json_object_get(start, "used"));
  int same = used && !strcmp(used, want);
  if (!same) fprintf(stderr, "summary.json periodic.start.used: '%s', expected '%s'\n", used ? used : "(none)", want);
  json_decref(sum);
  return same;
}

/* Run a scene file with KEY = VALUE pairs (NULL-terminated) set. */
static int run_file(mo_run *r, const char *file, const char *const *kv) {
  mo_error err;
  memset(r, 0, sizeof *r);
  mo_scene *sc = NULL;
  int st = mo_scene_load(file, &sc, &err);
  if (st == MO_OK && !test_has_simulate(sc)) st = mo_scene_set(sc, "simulate", "{}", &err);
  for (int k = 0; st == MO_OK && kv[k]; k += 2) st = mo_scene_set(sc, kv[k], kv[k + 1], &err);
  if (st == MO_OK) st = mo_run_load_scene(r, sc, NULL, &err);
  r->own_scene = 1;
  if (!r->scene) r->scene = sc;
  if (st == MO_OK) st = mo_run_exec(r, &err);
  if (st != MO_OK) fprintf(stderr, "%s: %s\n", file, err.msg);
  return st;
}

static int run_set(mo_run *r, const char *dir, const char *name, const char *const *kv) { return run_file(r, scene(dir, name), kv); }

/* Run a scene with "simulate.periodic" (and shoot_start) set. */
static int run_with(mo_run *r, const char *file, const char *periodic, const char *start) {
  const char *kv[] = {"simulate.periodic", periodic, start ? "simulate.shoot_start" : NULL, start, NULL};
  return run_file(r, file, kv);
}

static double cycle_equivalents(const mo_run *r) { return r->data->stats.integrated_s / r->model->period; }

/* ---- 1 ------------------------------------------------------------------------------ */

static void monodromy(void) {
  mo_run r;
  mo_error err;
  memset(&r, 0, sizeof r);
  CHECK_OK(mo_run_load(&r, scene("tests/data", "slow-array"), NULL, &err), err);
  if (!r.model) return;
  const mo_model *m = r.model;
  int n = m->ndyn, k0 = 2; /* the corner at the end of the rise */
  double *u = malloc((size_t)n * sizeof *u), *phi = malloc((size_t)n * sizeof *phi);
  double *pp = malloc((size_t)n * sizeof *pp), *pm = malloc((size_t)n * sizeof *pm);
  double *M = malloc((size_t)n * (size_t)n * sizeof *M), *w = malloc((size_t)n * sizeof *w);
  int *b = calloc((size_t)m->nact, sizeof *b);
  for (int i = 0; i < n; ++i) u[i] = (0.3 + 0.1 * i) * m->act[m->dyn_act[i]].vscale;
  CHECK_OK(mo_sim_monodromy(m, r.data, k0, u, b, phi, M, &err), err);
  double big = 0.0, worst = 0.0;
  for (int i = 0; i < n * n; ++i) big = fmax(big, fabs(M[i]));
  for (int j = 0; j < n; ++j) {
    double h = 1e-4 * m->act[m->dyn_act[j]].vscale;
    memcpy(w, u, (size_t)n * sizeof *w);
    w[j] = u[j] + h;
    CHECK_OK(mo_sim_monodromy(m, r.data, k0, w, b, pp, NULL, &err), err);
    w[j] = u[j] - h;
    CHECK_OK(mo_sim_monodromy(m, r.data, k0, w, b, pm, NULL, &err), err);
    for (int i = 0; i < n; ++i) worst = fmax(worst, fabs((pp[i] - pm[i]) / (2.0 * h) - M[(size_t)j * n + i]));
  }
  printf("monodromy: largest entry %.3g, largest difference from central quotients %.3g\n", big, worst);
  CHECK(big > 0.1 && worst <= 1e-2 * big);
  free(u);
  free(phi);
  free(pp);
  free(pm);
  free(M);
  free(w);
  free(b);
  mo_run_free(&r);
}

/* ---- 2 ------------------------------------------------------------------------------ */

static void agree(const mo_run *a, const mo_run *b) {
  const mo_metrics *x = a->metrics, *y = b->metrics;
  double T = a->model->period;
  CHECK(a->data->stats.converged && b->data->stats.converged);
  for (int i = 0; i < x->nact; ++i) {
    CHECK_CLOSE(y->act[i].stroke, x->act[i].stroke, 5e-5, 1e-9);
    if (isfinite(x->act[i].t_rise)) CHECK_CLOSE(y->act[i].t_rise, x->act[i].t_rise, 0.0, 1e-5 * T);
  }
  if (x->has_array) {
    CHECK_CLOSE(y->delay_inflation, x->delay_inflation, 0.0, 1e-5 * T);
    CHECK_CLOSE(y->delay_deflation, x->delay_deflation, 0.0, 1e-5 * T);
  }
  if (x->has_cilium) CHECK_CLOSE(y->area, x->area, 5e-5, 0.0);
}

static void agreement(void) {
  const char *names[] = {"fig4-metachrony", "fig3-config4"};
  for (int k = 0; k < 2; ++k) {
    mo_run c, t, s, a;
    int ok = run_with(&c, scene("problems", names[k]), "\"cycle\"", NULL) == MO_OK;
    ok &= run_with(&t, scene("problems", names[k]), "\"shoot\"", "\"trajectory\"") == MO_OK;
    ok &= run_with(&s, scene("problems", names[k]), "\"shoot\"", "\"settled\"") == MO_OK;
    ok &= run_with(&a, scene("problems", names[k]), "\"shoot\"", NULL) == MO_OK;
    CHECK(ok);
    if (ok) {
      printf("%s: cycle %.2f, shoot from the trajectory %.2f, from the settled state %.2f, by default %.2f "
             "cycle-equivalents (%s)\n", names[k], cycle_equivalents(&c), cycle_equivalents(&t), cycle_equivalents(&s),
             cycle_equivalents(&a), a.model->set.shoot_why);
      CHECK(t.data->stats.periodic_used == MO_USED_SHOOT && s.data->stats.periodic_used == MO_USED_SHOOT);
      agree(&c, &t);
      agree(&c, &s);
      printf("  recorded residuals: cycle %.3g, trajectory %.3g, settled %.3g\n", c.data->stats.residual,
             t.data->stats.residual, s.data->stats.residual);
      CHECK(cycle_equivalents(&t) < cycle_equivalents(&c));
      /* the default start is the settled one here, the same run */
      CHECK(a.model->set.shoot_settled && summary_start_is(&a, "settled") && summary_start_is(&t, "trajectory"));
      CHECK(a.data->stats.integrated_s == s.data->stats.integrated_s && a.data->stats.steps == s.data->stats.steps);
      if (k == 0) CHECK(cycle_equivalents(&a) <= 4.0 + 1e-9);
    }
    mo_run_free(&c);
    mo_run_free(&t);
    mo_run_free(&s);
    mo_run_free(&a);
  }
}

/* ---- 3 ------------------------------------------------------------------------------ */

static void creeping_and_auto(void) {
  mo_run c, a;
  int ok = run_with(&c, scene("tests/data", "slow-array"), "\"cycle\"", NULL) == MO_OK;
  ok &= run_with(&a, scene("tests/data", "slow-array"), "\"auto\"", NULL) == MO_OK;
  CHECK(ok);
  if (ok) {
    printf("slow-array: cycle %.1f cycle-equivalents (distance estimate %.2g), auto %.1f (%s)\n", cycle_equivalents(&c),
           c.data->stats.periodic_distance, cycle_equivalents(&a),
           a.data->stats.periodic_used == MO_USED_SHOOT ? "shot" : "did not shoot");
    CHECK(c.data->stats.converged && c.data->stats.periodic_distance < c.model->set.periodic_tol);
    CHECK(a.data->stats.periodic_used == MO_USED_SHOOT);
    CHECK(summary_used_is(&a, "shoot") && summary_used_is(&c, "cycle"));
    CHECK(cycle_equivalents(&a) < 0.2 * cycle_equivalents(&c));
    /* cycling creeps: its delay is good to its distance estimate, not to the residual */
    CHECK_CLOSE(a.metrics->delay_inflation, c.metrics->delay_inflation, 0.0, 5e-4 * c.model->period);
  }
  mo_run_free(&c);
  mo_run_free(&a);
  const char *paper[] = {"fig3-config1", "fig3-config4", "fig4-metachrony"};
  for (int k = 0; k < 3; ++k) {
    mo_run x, y;
    ok = run_with(&x, scene("problems", paper[k]), "\"auto\"", NULL) == MO_OK;
    ok &= run_with(&y, scene("problems", paper[k]), "\"cycle\"", NULL) == MO_OK;
    CHECK(ok);
    if (ok) {
      CHECK(x.data->stats.periodic_used == MO_USED_CYCLE);
      CHECK(x.data->stats.cycles == y.data->stats.cycles);
      CHECK(memcmp(&x.metrics->act[0].stroke, &y.metrics->act[0].stroke, sizeof(double)) == 0);
    }
    mo_run_free(&x);
    mo_run_free(&y);
  }
}

/* ---- 4 ------------------------------------------------------------------------------ */

static void event_changing(void) {
  const char *starts[] = {NULL, "\"settled\""};
  for (int k = 0; k < 2; ++k) {
    mo_run r;
    if (run_with(&r, scene("problems", "stiff-chain"), "\"shoot\"", starts[k]) != MO_OK) {
      CHECK(0);
      continue;
    }
    const mo_stats *st = &r.data->stats;
    if (k == 0) CHECK(!r.model->set.shoot_settled && summary_start_is(&r, "trajectory")); /* auto: it does not settle */
    printf("stiff-chain, shoot from the %s: %s, residual %.3g, %s%s\n", k ? "settled state" : "trajectory",
           st->periodic_used == MO_USED_SHOOT ? "shot" : "fell back to cycling", st->residual,
           st->converged ? "converged" : "not converged", r.data->periodic_note[0] ? "" : "");
    CHECK(st->converged == (st->residual < r.model->set.periodic_tol) || (st->periodic_used != MO_USED_SHOOT && !st->converged));
    if (st->converged) CHECK(st->residual < r.model->set.periodic_tol);
    if (st->periodic_used == MO_USED_FALLBACK) CHECK(r.data->periodic_note[0] != '\0' && summary_used_is(&r, "shoot, then cycle"));
    mo_run_free(&r);
  }
}

/* ---- 5 ------------------------------------------------------------------------------ */

static int unsteady_warnings(const mo_run *r) { return mo_warnings_count(&r->metrics->warn, MO_CHECK_PERIODIC_UNSTEADY); }

static void unsteady(void) {
  mo_run r;
  mo_error err;
  mo_scene *sc = NULL;
  int st = mo_scene_load(scene("problems", "carpet-16x16"), &sc, &err);
  if (st == MO_OK) st = mo_scene_set(sc, "simulate.periodic_tol", "1e-6", &err);
  if (st == MO_OK) st = mo_scene_set(sc, "simulate.split", "false", &err); /* the whole network's wander */
  if (st == MO_OK) st = mo_run_load_scene(&r, sc, NULL, &err);
  r.own_scene = 1;
  if (!r.scene) r.scene = sc;
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  CHECK_OK(st, err);
  if (st == MO_OK) {
    const mo_stats *s = &r.data->stats;
    double tol = r.model->set.periodic_tol;
    printf("carpet at periodic_tol 1e-6: %d cycles, residual rose from %.3g to %.3g, %d residuals before the last\n",
           s->cycles, s->rise_from, s->rise_to, s->rise_ago);
    CHECK(s->converged);
    CHECK(s->rise_to >= tol && s->rise_to < MO_RISE_BAND * tol && s->rise_from < s->rise_to);
    CHECK(s->rise_ago < MO_RISE_WINDOW);
    CHECK(unsteady_warnings(&r) == 1);
  }
  mo_run_free(&r);
  const char *steady[][2] = {{"problems", "carpet-16x16"}, {"problems", "fig3-config4"}, {"problems", "fig4-metachrony"},
                             {"problems", "stiff-chain"}, {"problems", "chain-64"}};
  for (int k = 0; k < (int)(sizeof steady / sizeof steady[0]); ++k) {
    if (run_with(&r, scene(steady[k][0], steady[k][1]), "\"auto\"", NULL) != MO_OK) {
      CHECK(0);
      continue;
    }
    printf("%s: %d cycles, no rise above periodic_tol at the end: %s\n", steady[k][1], r.data->stats.cycles,
           unsteady_warnings(&r) == 0 ? "yes" : "NO");
    CHECK(r.data->stats.converged && unsteady_warnings(&r) == 0);
    mo_run_free(&r);
  }
}

/* ---- 6 ------------------------------------------------------------------------------ */

static void backtracking(void) {
  mo_run r;
  if (run_with(&r, scene("tests/data", "patterns"), "\"shoot\"", NULL) != MO_OK) {
    CHECK(0);
    mo_run_free(&r);
    return;
  }
  const mo_stats *st = &r.data->stats;
  printf("patterns, shoot: %d Newton iterations, %s; %s\n", st->newton_iters,
         st->periodic_used == MO_USED_FALLBACK ? "then cycling" : "no fallback", r.data->periodic_note);
  CHECK(st->periodic_used == MO_USED_FALLBACK && strstr(r.data->periodic_note, "did not lower the residual"));
  CHECK(st->newton_iters >= 3 && st->newton_iters < MO_SHOOT_MAX_ITERS);
  CHECK(st->converged);
  mo_run_free(&r);
}

/* ---- 7 ------------------------------------------------------------------------------ */

static void jump_at_section(void) {
  mo_run r;
  if (run_with(&r, scene("tests/data", "rc-plateau"), "\"shoot\"", NULL) == MO_OK) {
    printf("rc-plateau, shoot: %s in %d Newton iterations, residual %.3g\n", mo_periodic_used_name(r.data->stats.periodic_used),
           r.data->stats.newton_iters, r.data->stats.residual);
    CHECK(r.data->stats.periodic_used == MO_USED_SHOOT && r.data->stats.newton_iters == 1 && r.data->stats.converged);
  } else {
    CHECK(0);
  }
  mo_run_free(&r);
  mo_error err;
  memset(&r, 0, sizeof r);
  mo_scene *sc = NULL;
  int st = mo_scene_load(scene("tests/data", "rc-plateau"), &sc, &err);
  if (st == MO_OK) st = mo_scene_set(sc, "sources[0].waveform.delay", "0", &err);
  if (st == MO_OK) st = mo_scene_set(sc, "simulate.periodic", "\"cycle\"", &err);
  if (st == MO_OK) st = mo_run_load_scene(&r, sc, NULL, &err);
  r.own_scene = 1;
  if (!r.scene) r.scene = sc;
  if (st == MO_OK) st = mo_run_exec(&r, &err);
  if (st != MO_OK) fprintf(stderr, "rc-plateau at delay 0: %s\n", err.msg);
  CHECK(st == MO_OK);
  if (st == MO_OK) {
    printf("rc-plateau at delay 0, cycle: %d cycles, residual %.3g\n", r.data->stats.cycles, r.data->stats.residual);
    CHECK(r.data->stats.converged && r.data->stats.cycles <= 3);
  }
  mo_run_free(&r);
}

/* ---- 8 ------------------------------------------------------------------------------ */

static mo_trend trend_of(const double *r, int n, double tol) {
  mo_stats s;
  memset(&s, 0, sizeof s);
  for (int j = 0; j < n; ++j) s.residuals[j % MO_RESIDUAL_HISTORY] = r[j];
  s.nresiduals = n;
  return mo_periodic_trend(&s, tol);
}

static void trend_made_up(void) {
  double geo[12], wander[8] = {1e-6, 1.5e-6, 0.8e-6, 1.3e-6, 0.9e-6, 1.4e-6, 1.0e-6, 1.2e-6};
  for (int j = 0; j < 12; ++j) geo[j] = 1e-3 * pow(0.9, j);
  mo_trend t = trend_of(geo, 12, 1e-6); /* the ring keeps the last 8 */
  CHECK(t.kind == MO_TREND_SHRINKING && t.n == MO_RESIDUAL_HISTORY);
  CHECK_CLOSE(t.rate, 0.9, 0.0, 1e-12);
  CHECK_CLOSE(t.last, geo[11], 0.0, 0.0);
  int more = (int)ceil(log(1e-6 * (0.1 / 0.9) / geo[11]) / log(0.9));
  CHECK(t.more_cycles == more);
  t = trend_of(wander, 8, 1e-7);
  CHECK(t.kind == MO_TREND_STALLED && t.lo == 0.8e-6 && t.hi == 1.5e-6);
  double zigzag[8] = {1e-5, 2e-5, 0.5e-5, 1.5e-5, 0.4e-5, 1.2e-5, 0.3e-5, 0.9e-5}; /* falls at 0.89 a cycle, but rises 4 times in 7 */
  t = trend_of(zigzag, 8, 1e-7);
  CHECK(t.kind == MO_TREND_STALLED && t.rate < MO_TREND_STALL_RATE);
  double big[5] = {0.7, 0.6, 0.5, 0.4, 0.3};
  CHECK(trend_of(big, 5, 1e-6).kind == MO_TREND_CHANGING);
  CHECK(trend_of(geo, 3, 1e-6).kind == MO_TREND_NONE);
  double zero[5] = {1e-3, 1e-4, 0.0, 1e-5, 1e-6};
  CHECK(trend_of(zero, 5, 1e-9).kind == MO_TREND_NONE);
  /* auto's floor (MO_AUTO_FLOOR_MARGIN), on measured windows: the stiff chain at rtol 1e-7 (periodic_tol 1e-7: tighten)
   * and the chain-1000 at rtol 1e-8 where auto would first tighten (periodic_tol 1e-6: leave it to cycling) */
  double stiff[8] = {1.355e-6, 6.496e-7, 2.564e-6, 7.462e-7, 1.120e-6, 6.356e-7, 1.477e-6, 2.661e-6};
  double chain[8] = {2.998e-06, 1.633e-06, 1.769e-06, 2.519e-06, 2.379e-06, 3.107e-06, 2.985e-06, 2.080e-06};
  t = trend_of(stiff, 8, 1e-7);
  CHECK(t.kind == MO_TREND_STALLED && mo_trend_at_floor(&t, 1e-7));
  t = trend_of(chain, 8, 1e-6);
  CHECK(t.kind == MO_TREND_STALLED && !mo_trend_at_floor(&t, 1e-6) && t.level > 1e-6);
}

static int warned_with(const mo_run *r, const char *text) {
  const mo_warnings *w = &r->metrics->warn;
  for (int k = 0; k < w->n; ++k)
    if (w->w[k].check == MO_CHECK_NOT_PERIODIC && strstr(w->w[k].msg, text)) return 1;
  return 0;
}

static void trend_measured(void) {
  mo_run cut, full;
  const char *cut30[] = {"simulate.periodic", "\"cycle\"", "simulate.max_cycles", "30", NULL};
  const char *cycle[] = {"simulate.periodic", "\"cycle\"", NULL};
  int ok = run_set(&cut, "tests/data", "slow-array", cut30) == MO_OK;
  ok &= run_set(&full, "tests/data", "slow-array", cycle) == MO_OK;
  CHECK(ok);
  if (ok) {
    mo_trend t = mo_periodic_trend(&cut.data->stats, cut.model->set.periodic_tol);
    int predicted = cut.data->stats.cycles + t.more_cycles, took = full.data->stats.cycles;
    printf("slow-array cut at 30 cycles: %s at %.3f per cycle, predicts %d cycles; cycling took %d\n", mo_trend_name(t.kind),
           t.rate, predicted, took);
    CHECK(!cut.data->stats.converged && full.data->stats.converged);
    CHECK(t.kind == MO_TREND_SHRINKING && abs(predicted - took) <= 0.15 * took);
    CHECK(warned_with(&cut, "more cycles reach periodic_tol"));
  }
  mo_run_free(&cut);
  mo_run_free(&full);
  const char *rtols[] = {"1e-7", "1e-8", "1e-9"};
  double hi[3] = {NAN, NAN, NAN};
  for (int k = 0; k < 3; ++k) {
    mo_run r;
    const char *kv[] = {"simulate.periodic", "\"cycle\"", "simulate.periodic_tol", "1e-10", "simulate.max_cycles", "30",
                        "simulate.rtol", rtols[k], NULL};
    if (run_set(&r, "problems", "stiff-chain", kv) != MO_OK) {
      CHECK(0);
      continue;
    }
    mo_trend t = mo_periodic_trend(&r.data->stats, r.model->set.periodic_tol);
    printf("stiff chain at rtol %s, periodic_tol 1e-10: %s, residuals %.3g to %.3g over the last %d cycles\n", rtols[k],
           mo_trend_name(t.kind), t.lo, t.hi, t.n);
    CHECK(!r.data->stats.converged && t.kind == MO_TREND_STALLED);
    CHECK(warned_with(&r, "stopped shrinking"));
    hi[k] = t.hi;
    mo_run_free(&r);
  }
  CHECK(hi[2] < 0.1 * hi[0]);
  mo_run r;
  const char *cut4[] = {"simulate.max_cycles", "4", NULL};
  if (run_set(&r, "problems", "fig4-metachrony", cut4) == MO_OK) {
    CHECK(mo_periodic_trend(&r.data->stats, r.model->set.periodic_tol).kind == MO_TREND_CHANGING);
    CHECK(warned_with(&r, "the state still changes"));
    mo_run_free(&r);
  } else {
    CHECK(0);
  }
}

/* ---- 9 ------------------------------------------------------------------------------ */

static int summary_has(const mo_run *r, const char *key) {
  json_t *sum = mo_summary_json(r->model, r->data, r->metrics);
  int has = sum && json_object_get(json_object_get(sum, "periodic"), key) != NULL;
  json_decref(sum);
  return has;
}

static void tighten_at_floor(void) {
  mo_run c, a, f;
  const char *cycle[] = {"simulate.periodic", "\"cycle\"", "simulate.periodic_tol", "1e-7", "simulate.max_cycles", "40", NULL};
  const char *autop[] = {"simulate.periodic", "\"auto\"", "simulate.periodic_tol", "1e-7", "simulate.max_cycles", "40", NULL};
  const char *fine[] = {"simulate.periodic", "\"cycle\"", "simulate.periodic_tol", "1e-7", "simulate.max_cycles", "40",
                        "simulate.rtol", "1e-9", NULL};
  int ok = run_set(&c, "problems", "stiff-chain", cycle) == MO_OK;
  ok &= run_set(&a, "problems", "stiff-chain", autop) == MO_OK;
  ok &= run_set(&f, "problems", "stiff-chain", fine) == MO_OK;
  CHECK(ok);
  if (ok) {
    double T = a.model->period;
    printf("stiff chain at periodic_tol 1e-7: cycle %d cycles (%s), auto %d cycles (%s, tightened %d times to rtol %g), "
           "delays off the rtol-1e-9 run by %.2g T and %.2g T\n",
           c.data->stats.cycles, c.data->stats.converged ? "converged" : "not converged", a.data->stats.cycles,
           a.data->stats.converged ? "converged" : "not converged", a.data->stats.tightenings, mo_data_rtol(a.data),
           fabs(c.metrics->delay_inflation - f.metrics->delay_inflation) / T,
           fabs(a.metrics->delay_inflation - f.metrics->delay_inflation) / T);
    CHECK(!c.data->stats.converged && c.data->stats.tightenings == 0 && !summary_has(&c, "tightened"));
    CHECK(f.data->stats.converged);
    CHECK(a.data->stats.converged && a.data->stats.tightenings >= 1 && mo_data_rtol(a.data) < a.model->set.rtol);
    CHECK(strstr(a.data->periodic_note, "went on at rtol") != NULL && summary_has(&a, "rtol_used"));
    CHECK_CLOSE(a.metrics->delay_inflation, f.metrics->delay_inflation, 0.0, 1e-6 * T);
  }
  mo_run_free(&c);
  mo_run_free(&a);
  mo_run_free(&f);
  const char *no_reinit[] = {"simulate.periodic", "\"auto\"", "simulate.periodic_tol", "1e-7", "simulate.max_cycles", "40",
                             "simulate.corner_reinit", "false", NULL};
  if (run_set(&a, "problems", "stiff-chain", no_reinit) == MO_OK) {
    printf("the same without corner restarts: %d cycles (%s), tightened %d times\n", a.data->stats.cycles,
           a.data->stats.converged ? "converged" : "not converged", a.data->stats.tightenings);
    CHECK(a.data->stats.converged && a.data->stats.tightenings >= 1);
    mo_run_free(&a);
  } else {
    CHECK(0);
  }
}

/* ---- 10 ----------------------------------------------------------------------------- */

static void record_ahead(void) {
  const char *names[] = {"fig4-metachrony", "stiff-chain", "carpet-16x16"};
  const int cycles[] = {10, 6, 3};
  const char *tight[] = {"simulate.periodic_tol", "1e-8", NULL}, *whole[] = {"simulate.split", "false", NULL};
  for (int k = 0; k < 3; ++k) {
    mo_run a, t;
    memset(&t, 0, sizeof t);
    int ok = run_set(&a, "problems", names[k], whole) == MO_OK; /* the carpet whole: one recording ahead of all rows */
    if (k == 0) ok &= run_set(&t, "problems", names[k], tight) == MO_OK;
    CHECK(ok);
    if (ok) {
      printf("%s: %d cycles, recorded ahead %d (%d recorded), residual %.3g\n", names[k], a.data->stats.cycles,
             a.data->stats.recorded_ahead, a.data->stats.recorded_cycles, a.data->stats.residual);
      CHECK(a.data->stats.recorded_ahead && a.data->stats.recorded_cycles == 1 && a.data->stats.cycles == cycles[k]);
      if (k == 0) agree(&t, &a);
    }
    mo_run_free(&a);
    mo_run_free(&t);
  }
  const char *slow[] = {"simulate.periodic", "\"cycle\"", NULL};
  mo_run c;
  CHECK(run_set(&c, "tests/data", "slow-array", slow) == MO_OK);
  CHECK(c.data->stats.converged && !c.data->stats.recorded_ahead);
  mo_run_free(&c);
  /* The RC of rc-plateau: its cycle map is affine, the residuals shrink by exactly rho = exp(-T / tau) a cycle,
   * tau proportional to 1 / d^4 (1/398 s at 3 mm).  Bores for rho = 0.25 (recorded ahead) and 0.4 (above
   * MO_AHEAD_RHO_MAX, though its prediction and distance estimate pass). */
  const double rho[] = {0.25, 0.4};
  const int ahead[] = {1, 0};
  for (int k = 0; k < 2; ++k) {
    double T = 20.0, tau = T / log(1.0 / rho[k]), d = 0.003 * pow(tau * 398.0, -0.25);
    char bore[32];
    snprintf(bore, sizeof bore, "%.6g", d);
    const char *kv[] = {"simulate.periodic", "\"cycle\"", "restrictors[1].diameter", bore, NULL};
    mo_run rc;
    CHECK(run_set(&rc, "tests/data", "rc-plateau", kv) == MO_OK);
    if (rc.data) {
      printf("RC with rho %.2f (bore %s m): %d cycles, recorded ahead %d\n", rho[k], bore, rc.data->stats.cycles,
             rc.data->stats.recorded_ahead);
      CHECK(rc.data->stats.converged && rc.data->stats.recorded_ahead == ahead[k]);
    }
    mo_run_free(&rc);
  }
}

/* ---- 11 ----------------------------------------------------------------------------- */

/* Largest distance, in volume ranges, between the recorded cycles' starts of two runs of one scene. */
static double start_distance(const mo_run *a, const mo_run *b) {
  const mo_model *m = a->model;
  const double *va = a->data->trace.v, *vb = b->data->trace.v;
  double dist = 0.0;
  for (int i = 0; i < m->nact; ++i) dist = fmax(dist, fabs(va[i] - vb[i]) / m->act[i].vscale);
  return dist;
}

static int summary_int(const mo_run *r, const char *key) {
  json_t *sum = mo_summary_json(r->model, r->data, r->metrics);
  int v = (int)json_integer_value(json_object_get(json_object_get(sum, "periodic"), key));
  json_decref(sum);
  return v;
}

/* The largest modulus among the eigenvalues of the monodromy at the state where run ref's recorded cycle starts
 * (the cycle map's slowest mode there; the eigenvalues are the same at every phase of the orbit). */
static double slowest_mode(const char *file, const mo_run *ref) {
  mo_run r;
  mo_error err;
  memset(&r, 0, sizeof r);
  CHECK_OK(mo_run_load(&r, file, NULL, &err), err);
  if (!r.model) return NAN;
  const mo_model *m = r.model;
  int n = m->ndyn;
  double *u = malloc((size_t)n * sizeof *u), *phi = malloc((size_t)n * sizeof *phi);
  double *M = malloc((size_t)n * (size_t)n * sizeof *M);
  int *b = calloc((size_t)m->nact, sizeof *b);
  for (int i = 0; i < n; ++i) u[i] = ref->data->trace.v[m->dyn_act[i]];
  CHECK_OK(mo_sim_monodromy(m, r.data, 0, u, b, phi, M, &err), err);
  gsl_matrix_view mv = gsl_matrix_view_array(M, (size_t)n, (size_t)n); /* its transpose: the same eigenvalues */
  gsl_vector_complex *ev = gsl_vector_complex_alloc((size_t)n);
  gsl_eigen_nonsymm_workspace *ws = gsl_eigen_nonsymm_alloc((size_t)n);
  double top = NAN;
  if (gsl_eigen_nonsymm(&mv.matrix, ev, ws) == GSL_SUCCESS) {
    top = 0.0;
    for (int j = 0; j < n; ++j) top = fmax(top, gsl_complex_abs(gsl_vector_complex_get(ev, (size_t)j)));
  }
  gsl_eigen_nonsymm_free(ws);
  gsl_vector_complex_free(ev);
  free(u);
  free(phi);
  free(M);
  free(b);
  mo_run_free(&r);
  return top;
}

static void anderson_mixing(void) {
  const char *names[] = {"slow-chain", "slow-array"};
  const double share[] = {0.2, 0.3};
  for (int k = 0; k < 2; ++k) {
    /* one method for all (auto's choice depends on whether it may shoot), so that all iterate one cycle map */
    const char *bdf = "\"cvode-bdf\"";
    const char *cyc[] = {"simulate.periodic", "\"cycle\"", "simulate.method", bdf, NULL};
    const char *mix[] = {"simulate.periodic", "\"anderson\"", "simulate.method", bdf, NULL};
    const char *ref_kv[] = {"simulate.periodic", "\"anderson\"", "simulate.periodic_tol", "1e-10", "simulate.method", bdf, NULL};
    const char *none[] = {"simulate.method", bdf, NULL};
    mo_run c, x, a, ref;
    memset(&a, 0, sizeof a);
    int ok = run_set(&c, "tests/data", names[k], cyc) == MO_OK;
    ok &= run_set(&x, "tests/data", names[k], mix) == MO_OK;
    ok &= run_set(&ref, "tests/data", names[k], ref_kv) == MO_OK;
    if (k == 0) ok &= run_set(&a, "tests/data", names[k], none) == MO_OK;
    CHECK(ok);
    if (ok) {
      double tol = c.model->set.periodic_tol;
      printf("%s: cycle %d cycles, anderson %d (%d mixed, distance %.2g, estimate %.2g)", names[k], c.data->stats.cycles,
             x.data->stats.cycles, x.data->stats.anderson_iters, start_distance(&x, &ref), x.data->stats.periodic_distance);
      if (k == 0) printf(", auto %d (%d mixed, distance %.2g)", a.data->stats.cycles, a.data->stats.anderson_iters, start_distance(&a, &ref));
      printf("; reference %d cycles, residual %.2g\n", ref.data->stats.cycles, ref.data->stats.residual);
      CHECK(ref.data->stats.converged && ref.data->stats.residual < 1e-10);
      CHECK(x.data->stats.converged && x.data->stats.periodic_used == MO_USED_ANDERSON && summary_used_is(&x, "anderson"));
      CHECK(x.data->stats.anderson_iters > 0 && summary_int(&x, "anderson_iterations") == x.data->stats.anderson_iters);
      CHECK(x.data->stats.cycles <= share[k] * c.data->stats.cycles);
      CHECK(start_distance(&x, &ref) < tol);
      CHECK(x.data->stats.periodic_distance >= 0.5 * start_distance(&x, &ref)); /* the estimate is one */
      if (k == 1) { /* the contraction it rests on is the slowest mode's (Ritz values of the mix) */
        double top = slowest_mode(scene("tests/data", names[k]), &ref);
        printf("  contraction of the estimate %.4f, slowest mode of the monodromy %.4f\n", x.data->stats.anderson_rho, top);
        CHECK_CLOSE(x.data->stats.anderson_rho, top, 0.0, 0.01);
      }
      if (k == 0) {
        CHECK(a.data->stats.converged && a.data->stats.periodic_used == MO_USED_ANDERSON);
        CHECK(a.data->stats.cycles <= share[k] * c.data->stats.cycles && start_distance(&a, &ref) < tol);
      }
    }
    mo_run_free(&c);
    mo_run_free(&x);
    mo_run_free(&a);
    mo_run_free(&ref);
  }
}

int main(void) {
  TEST_INIT();
  anderson_mixing();
  record_ahead();
  tighten_at_floor();
  trend_made_up();
  trend_measured();
  monodromy();
  agreement();
  creeping_and_auto();
  event_changing();
  unsteady();
  backtracking();
  jump_at_section();
  TEST_MAIN_END();
}
