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
 *    "periodic_tighten": false: by default "periodic": "auto" sees the
 *    growth in the converged recorded cycle, tightens the tolerances and
 *    cycles on (engine/periodic.h), and the run comes out right (the delay
 *    within 1e-4 s, no warning).  a1 and a2 are not twins: their volumes
 *    agree to 1e-9 where the tube is 25 mm wide (tests/data/wide-tube-25.json),
 *    but one is fed from the supply and the other feeds a3, so that run
 *    warns of unstable-growth (whose remedy, a tighter rtol, works) and not
 *    of unstable-synchrony.
 * 4. The scenes of problems/ that an implicit method runs with at most
 *    MO_GROWTH_EXACT_MAX_N states (the stiff chain) grow less than
 *    MO_GROWTH_EFOLDS_MAX: no warning.
 * 5. More states (above MO_GROWTH_EXACT_MAX_N): the episodes.  tests/data/wide-tube-33.json (case 3's
 *    array and 29 more actuators on the supply) gives case 3's answers:
 *    about 14 e-foldings where the run is right, over 1e6 and the warning
 *    where ida at rtol 1e-7 carries a1 and a2 over their peak together.
 * 6. Twins.  tests/data/tree-63.json, a binary tree of 63 identical
 *    actuators: siblings deflate at the same instant, in step through a
 *    growth of some 53 e-foldings, so "unstable-synchrony" (once) names two
 *    of them, and "unstable-growth" stays silent.  tests/data/
 *    tree-63-graded.json differs in its tubes by parts in 1e6: the growth
 *    splits t-32 and t-33 (deflations 0.08 s apart) and stays below 40, no
 *    warning.  tests/data/tree-3.json, the root and two leaves, is
 *    measured by the exact stretch: twins found, growth 8.3, no warning.
 * 7. chain-64 of problems/ by the episodes: below the limit, no warning.
 * 8. A solve of the episodes takes K's restrictors at the step's state,
 *    not from whatever right-hand side ran last (test_solve_state).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "analysis/metric.h"
#include "engine/check.h"
#include "engine/growth.h"
#include "engine/system.h"
#include "physics/curve.h"
#include "run/run.h"
#include "testutil.h"

/* Delay of the wide-tube array's inflation wave from the three runs that resolve the growth (measured: ida at
 * rtol 1e-9 and 1e-10, gsl-bsimp at 1e-7 and 1e-9 all within 5e-6 s of it). */
#define WIDE_DELAY_S 1.77946

typedef struct outcome {
  int ok;
  mo_growth g;   /* the growth's results (its scratch pointers cleared: the run is freed) */
  int warned;    /* unstable-growth warnings */
  int synced;    /* unstable-synchrony warnings */
  char twin_a[32], twin_b[32]; /* the twins' ids, or "" */
  double delay;  /* delay_inflation_s */
  double snap_t, snap_end; /* the first actuator's first snap */
  double deflate[2]; /* the deflation snaps of the actuators named by leaf[] (NAN: none) */
} outcome;

/* The actuators whose deflation snaps outcome.deflate records (NULL: none). */
static const char *leaf[2];

/* The results the cases read, without the scratch that mo_run_free frees. */
static mo_growth growth_results(const mo_growth *g) {
  mo_growth r;
  memset(&r, 0, sizeof r);
  r.computed = g->computed;
  r.local = g->local;
  r.eig_failures = g->eig_failures;
  r.efolds = g->efolds;
  r.from = g->from;
  r.to = g->to;
  r.twin_a = g->twin_a;
  return r;
}

static void keep_outputs(outcome *o, const mo_run *r) {
  const mo_model *m = r->model;
  const mo_growth *g = &r->data->growth;
  o->g = growth_results(g);
  if (g->twin_a >= 0) {
    snprintf(o->twin_a, sizeof o->twin_a, "%s", m->act[m->dyn_act[g->twin_a]].id);
    snprintf(o->twin_b, sizeof o->twin_b, "%s", m->act[m->dyn_act[g->twin_b]].id);
  }
  o->warned = mo_warnings_count(&r->metrics->warn, MO_CHECK_UNSTABLE_GROWTH);
  o->synced = mo_warnings_count(&r->metrics->warn, MO_CHECK_UNSTABLE_SYNCHRONY);
  o->delay = mo_metric_get(MO_METRIC_delay_inflation_s, m, r->data, r->metrics);
  o->snap_t = r->data->nsnap > 0 ? r->data->snaps[0].t : NAN;
  o->snap_end = r->data->nsnap > 0 ? r->data->snaps[0].t_end : NAN;
  for (int k = 0; k < 2; ++k) {
    o->deflate[k] = NAN;
    for (int s = 0; leaf[k] && s < r->data->nsnap; ++s)
      if (r->data->snaps[s].dir < 0 && !strcmp(m->act[r->data->snaps[s].act].id, leaf[k])) o->deflate[k] = r->data->snaps[s].t;
  }
}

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
  keep_outputs(&o, &r);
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
  outcome wider = run_scene_with("tests/data/wide-tube-25.json", "ida", 0.0, 0);
  printf("wide tube of 25 mm by ida at rtol 1e-7: delay %.6g s, %.3g e-foldings, twins '%s' '%s', %d unstable-growth, "
         "%d unstable-synchrony\n", wider.delay, wider.g.efolds, wider.twin_a, wider.twin_b, wider.warned, wider.synced);
  CHECK(wider.ok && fabs(wider.delay - WIDE_DELAY_S) > 0.1 && wider.g.efolds > 1e6);
  CHECK(wider.g.twin_a < 0 && wider.warned == 1 && wider.synced == 0);
}

static void test_problems(void) {
  outcome o = run_scene("problems/stiff-chain.json", "auto", 0.0);
  CHECK(o.ok);
  CHECK(o.g.computed);
  CHECK(o.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(o.warned == 0);
}

/* 5. Episodes: the wide tube among 33 states, right and wrong, as case 3 by the exact stretch. */
static void test_episodes_wide_tube(void) {
  outcome good = run_scene("tests/data/wide-tube-33.json", "ida", 1e-9);
  outcome bsimp = run_scene("tests/data/wide-tube-33.json", "gsl-bsimp", 0.0);
  outcome bad = run_scene_with("tests/data/wide-tube-33.json", "ida", 0.0, 0);
  outcome exact = run_scene("tests/data/wide-tube.json", "ida", 1e-9);
  CHECK(good.ok && bsimp.ok && bad.ok && exact.ok);
  /* the 29 more actuators hang on an imposed pressure: the same dynamics, the same growth (to the steps' differences) */
  CHECK_CLOSE(good.g.efolds, exact.g.efolds, 0.05, 0.0);
  CHECK(good.g.computed && good.g.local && bsimp.g.local && bad.g.local);
  printf("wide tube among 33 states: %.4g e-foldings by ida at 1e-9, %.4g by gsl-bsimp, %.3g by ida at 1e-7\n", good.g.efolds,
         bsimp.g.efolds, bad.g.efolds);
  CHECK_CLOSE(good.delay, WIDE_DELAY_S, 0.0, 1e-4);
  CHECK(good.g.efolds > 1.0 && good.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(bsimp.g.efolds > 1.0 && bsimp.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(good.warned == 0 && bsimp.warned == 0 && good.synced == 0);
  CHECK(fabs(bad.delay - WIDE_DELAY_S) > 0.1);
  CHECK(bad.g.efolds > 1e6);
  CHECK(bad.warned == 1 && bad.synced == 0);
  CHECK(bad.g.twin_a < 0);
}

/* 6. Twins: the symmetric tree of 63 keeps siblings in step through a growth above the limit (synchrony, not the
 *    integrator's growth warning); the graded one splits them, one deflating 0.08 s after the other. */
static void test_twins(void) {
  leaf[0] = "t-32";
  leaf[1] = "t-33";
  outcome sym = run_scene("tests/data/tree-63.json", "auto", 0.0);
  outcome graded = run_scene("tests/data/tree-63-graded.json", "auto", 0.0);
  leaf[0] = leaf[1] = NULL;
  outcome small = run_scene("tests/data/tree-3.json", "cvode-bdf", 0.0);
  CHECK(sym.ok && graded.ok && small.ok);
  CHECK(small.g.computed && !small.g.local && small.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(!strcmp(small.twin_a, "t-2") && !strcmp(small.twin_b, "t-3") && small.synced == 0 && small.warned == 0);
  printf("tree of 63: %.4g e-foldings, twins %s and %s, deflating at %.6g and %.6g s; graded: %.4g, at %.6g and %.6g s\n",
         sym.g.efolds, sym.twin_a, sym.twin_b, sym.deflate[0], sym.deflate[1], graded.g.efolds, graded.deflate[0],
         graded.deflate[1]);
  CHECK(sym.g.local && sym.g.efolds > MO_GROWTH_EFOLDS_MAX);
  CHECK(sym.synced == 1 && sym.warned == 0);
  CHECK(!strcmp(sym.twin_a, "t-32") && !strcmp(sym.twin_b, "t-33")); /* siblings: the first leaves in heap order */
  CHECK(sym.deflate[0] == sym.deflate[1]);
  CHECK(graded.g.local && graded.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(graded.synced == 0 && graded.warned == 0 && graded.g.twin_a < 0);
  CHECK(fabs(graded.deflate[1] - graded.deflate[0]) > 0.05);
}

/* 7. The larger scenes of problems/ that an implicit method runs: chain-64 grows little. */
static void test_problems_episodes(void) {
  outcome chain = run_scene("problems/chain-64.json", "auto", 0.0);
  CHECK(chain.ok && chain.g.computed && chain.g.local);
  CHECK(chain.g.efolds > 1.0 && chain.g.efolds < MO_GROWTH_EFOLDS_MAX);
  CHECK(chain.warned == 0 && chain.synced == 0);
}

/* 8. An episode's solve evaluates K's restrictors at the step's own state: with every restrictor's dq/dp in d
 *    zeroed (as if the last right-hand side had been elsewhere), a step with a1 put in its curve's unstable region
 *    solves the same rate as with them fresh. */
static double one_growing_step(mo_run *r, const double *y, int stale) {
  const mo_model *m = r->model;
  mo_data *d = r->data;
  double f[64];
  (void)mo_system_rhs(m, d, 1.0, y, f); /* checked by the caller */
  if (stale)
    for (int e = 0; e < m->nedge; ++e) d->ga_edge[e] = d->gb_edge[e] = 0.0;
  mo_growth_begin(&d->growth, m);
  mo_growth_step(&d->growth, m, d, 0.0, 1.0, 1.0 + 1e-6, y);
  return d->growth.rate_max;
}

static void test_solve_state(void) {
  mo_run_opts opts = mo_run_opts_default();
  opts.method = "ida";
  mo_run r;
  mo_error err;
  int st = mo_run_load(&r, test_source("tests/data/wide-tube-33.json"), &opts, &err);
  CHECK(st == MO_OK);
  if (st != MO_OK) return;
  const mo_model *m = r.model;
  CHECK(m->ndyn == 33 && m->ndyn <= 64);
  double y[64];
  int a1 = -1;
  for (int i = 0; i < m->ndyn; ++i) {
    const mo_curve *c = m->dyn_curve[i];
    const mo_branch *b = &c->branch[0];
    y[i] = 0.5 * (c->v[b->k_lo] + c->v[b->k_hi]); /* on the first rising branch, between its knots */
    if (!strcmp(m->act[m->dyn_act[i]].id, "a1")) a1 = i;
  }
  CHECK(a1 >= 0 && m->dyn_curve[a1]->nbranch >= 2);
  y[a1] = 0.5 * (m->dyn_curve[a1]->branch[0].v_hi + m->dyn_curve[a1]->branch[1].v_lo); /* between the branches */
  double f[64];
  CHECK(mo_system_rhs(m, r.data, 1.0, y, f) == 0); /* a state the right-hand side takes */
  double fresh = one_growing_step(&r, y, 0), stale = one_growing_step(&r, y, 1);
  printf("a solve's rate with the restrictors fresh %.6g 1/s, with them zeroed before the step %.6g 1/s\n", fresh,
         stale);
  CHECK(r.data->growth.local && fresh > 0.0);
  CHECK_CLOSE(stale, fresh, 1e-12, 0.0);
  mo_run_free(&r);
}

int main(void) {
  test_analytic();
  test_explicit();
  test_wide_tube();
  test_problems();
  test_episodes_wide_tube();
  test_twins();
  test_problems_episodes();
  test_solve_state();
  TEST_MAIN_END();
}
