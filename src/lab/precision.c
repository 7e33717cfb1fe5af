/*
 * precision.c: work-precision charts (method in lab/precision.h).
 */
#include "lab/precision.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "analysis/analysis.h"
#include "base/clock.h"
#include "base/fsutil.h"
#include "base/hooks.h"
#include "engine/steppers/method.h"
#include "engine/model.h"
#include "report/plot.h"
#include "engine/sim.h"
#include "load/scene.h"
#include "load/spec.h"
#include "base/strbuf.h"

mo_wp_options mo_wp_options_default(void) {
  mo_wp_options o;
  o.runs = 3;
  o.budget_s = 10.0;
  o.max_steps = 1000000;
  o.hooks = mo_default_hooks();
  return o;
}

void mo_wp_free(mo_wp_result *r) {
  if (!r) return;
  free(r->pt);
  free(r);
}

#define NOUT 2001
#define WP_LADDER_MAX_CYCLES 8 /* runs from the reference's periodic state */

/* What a run leaves for comparison. */
typedef struct snapshot {
  int nact, n;
  double *v;        /* n x nact on the output grid */
  double area, phase_inf, phase_def;
  double *stroke;   /* nact curvature (or volume) strokes */
  int nsnap;
  mo_snap *snaps;
  int has_cilium, has_array;
} snapshot;

static void snap_free(snapshot *s) {
  free(s->v);
  free(s->stroke);
  free(s->snaps);
  memset(s, 0, sizeof *s);
}

static int take(const mo_model *m, const mo_data *d, const mo_metrics *mt, snapshot *s, mo_error *err) {
  memset(s, 0, sizeof *s);
  s->nact = m->nact;
  s->v = malloc((size_t)NOUT * (size_t)m->nact * sizeof *s->v);
  s->stroke = malloc((size_t)m->nact * sizeof *s->stroke);
  s->snaps = malloc((size_t)(d->nsnap > 0 ? d->nsnap : 1) * sizeof *s->snaps);
  if (!s->v || !s->stroke || !s->snaps) return mo_fail(err, MO_ENOMEM, "out of memory");
  for (int i = 0; i < d->trace.n; ++i) {
    if (!(d->trace.flag[i] & MO_SAMPLE_OUTPUT)) continue;
    if (s->n >= NOUT) break;
    memcpy(s->v + (size_t)s->n * m->nact, d->trace.v + (size_t)i * m->nact, (size_t)m->nact * sizeof *s->v);
    s->n++;
  }
  if (s->n != NOUT) return mo_fail(err, MO_EINTERNAL, "output grid has %d samples, expected %d", s->n, NOUT);
  for (int a = 0; a < m->nact; ++a) s->stroke[a] = mt->act[a].stroke_volume;
  s->has_cilium = mt->has_cilium;
  s->has_array = mt->has_array;
  s->area = mt->area;
  s->phase_inf = mt->phase_inflation;
  s->phase_def = mt->phase_deflation;
  s->nsnap = d->nsnap;
  memcpy(s->snaps, d->snaps, (size_t)d->nsnap * sizeof *d->snaps);
  return MO_OK;
}

static double rel(double x, double r) { return fabs(x - r) / fmax(fabs(r), 1e-300); }

static void compare(const snapshot *ref, const snapshot *s, double T, mo_wp_point *p) {
  p->err_max = p->err_rms = 0.0;
  for (int a = 0; a < ref->nact; ++a) {
    double st = ref->stroke[a];
    if (!(st > 0.0)) continue;
    double sq = 0.0, mx = 0.0;
    for (int i = 0; i < NOUT; ++i) {
      double e = fabs(s->v[(size_t)i * ref->nact + a] - ref->v[(size_t)i * ref->nact + a]) / st;
      if (e > mx) mx = e;
      sq += e * e;
    }
    if (mx > p->err_max) p->err_max = mx;
    double rms = sqrt(sq / NOUT);
    if (rms > p->err_rms) p->err_rms = rms;
  }
  if (ref->has_cilium) {
    p->err_metric = rel(s->area, ref->area);
  } else if (ref->has_array) {
    p->err_metric = fmax(rel(s->phase_inf, ref->phase_inf), rel(s->phase_def, ref->phase_def));
  } else {
    p->err_metric = 0.0;
    for (int a = 0; a < ref->nact; ++a)
      if (ref->stroke[a] > 0.0) p->err_metric = fmax(p->err_metric, rel(s->stroke[a], ref->stroke[a]));
  }
  if (!isfinite(p->err_metric)) p->err_metric = INFINITY;
  /* snaps: the k-th snap of each actuator, direction and kind, in order */
  p->err_snap = 0.0;
  for (int i = 0; i < ref->nsnap; ++i) {
    const mo_snap *r = &ref->snaps[i];
    int k = 0;
    for (int j = 0; j < i; ++j) k += ref->snaps[j].act == r->act && ref->snaps[j].dir == r->dir && ref->snaps[j].dynamic == r->dynamic;
    int found = 0;
    for (int j = 0, c = 0; j < s->nsnap; ++j) {
      const mo_snap *x = &s->snaps[j];
      if (x->act != r->act || x->dir != r->dir || x->dynamic != r->dynamic) continue;
      if (c++ == k) {
        p->err_snap = fmax(p->err_snap, fabs(mo_wrap_delay(x->t - r->t, T)));
        found = 1;
        break;
      }
    }
    if (!found) p->err_snap = T; /* a missed snap */
  }
  int extra = s->nsnap - ref->nsnap;
  if (extra > 0) p->err_snap = T; /* a spurious one */
}

const char *mo_wp_label(const mo_wp_point *p) { return p->dense ? "cvode-bdf-dense" : mo_method_name(p->method); }

/* Simulate the spec as configured, `runs` times (minimum wall), and take a
 * snapshot.  Runs of a few milliseconds are repeated up to 5 x runs times,
 * until 0.1 s of them, since their minimum is what the Pareto check compares. */
static int run_spec(const mo_spec *spec, int level, int runs, double wall_limit, double *wall, mo_stats *stats,
                    snapshot *snap, mo_error *err) {
  mo_model *m = NULL;
  mo_data *d = NULL;
  mo_metrics *mt = NULL;
  int st = mo_model_build(spec, level, &m, err);
  if (st == MO_OK) st = mo_data_make(m, &d, err);
  if (d) d->wall_limit = wall_limit;
  *wall = INFINITY;
  double total = 0.0;
  for (int k = 0; st == MO_OK && (k < runs || (runs > 1 && k < 5 * runs && total < 0.1)); ++k) {
    double t0 = mo_now_s();
    st = mo_simulate(m, d, err);
    double w = mo_now_s() - t0;
    total += w;
    if (w < *wall) *wall = w;
    if (w > 2.0) break; /* slow runs are not repeated */
  }
  if (st == MO_OK) st = mo_metrics_compute(m, d, &mt, err);
  if (st == MO_OK) {
    *stats = d->stats;
    st = take(m, d, mt, snap, err);
  }
  mo_metrics_free(mt);
  mo_data_free(d);
  mo_model_free(m);
  return st;
}

/* Where a run starts: the actuators' initial volumes it sets. */
typedef struct wp_start {
  const int *has;   /* per actuator: an initial volume is given (NULL: every one) */
  const double *v;  /* initial volumes, m^3 */
  int periodic;     /* the reference's periodic state: a few cycles suffice */
} wp_start;

static void configure(mo_spec *spec, const mo_spec_simulate *orig, int method, double knob, const wp_start *at) {
  spec->sim = *orig;
  snprintf(spec->sim.method, sizeof spec->sim.method, "%s", mo_method_name(method));
  if (mo_method_adaptive(method)) {
    spec->sim.rtol = knob;
    spec->sim.atol = 0.0; /* the default rule: rtol x the smallest curve volume range */
  } else {
    spec->sim.fixed_step = knob;
  }
  spec->sim.samples = NOUT;
  spec->sim.keep = MO_KEEP_TRACE; /* the errors are taken from the whole trace, however large */
  spec->sim.periodic_tighten = 0; /* each run at its own tolerances (engine/periodic.h) */
  for (int a = 0; a < spec->nact; ++a) {
    spec->act[a].has_initial = at->has ? at->has[a] : 1;
    spec->act[a].initial_volume = at->v[a];
  }
}

/* Configure the spec for ladder point p from at: from the reference's
 * periodic state with at most WP_LADDER_MAX_CYCLES cycles, or from the
 * scene's own initial state with its own cycle limit, as `morpho simulate`
 * runs it. */
static void setup_point(mo_spec *spec, const mo_spec_simulate *orig, const mo_wp_point *p, const wp_start *at,
                        const mo_wp_options *o) {
  configure(spec, orig, p->method, p->knob, at);
  if (p->dense) snprintf(spec->sim.linear_solver, sizeof spec->sim.linear_solver, "dense");
  spec->sim.max_steps = o->max_steps;
  int cap = at->periodic && orig->max_cycles > WP_LADDER_MAX_CYCLES;
  spec->sim.max_cycles = cap ? WP_LADDER_MAX_CYCLES : orig->max_cycles;
}

/* Settings of the reference and of its cross-check: tight, finely analysed. */
#define WP_REF_RTOL 1e-12
#define WP_FINE_ANALYSIS_SAMPLES 8192
#define WP_FINE_SUBSTEPS 16
#define WP_FINE_CELLS 262144
#define WP_REF_PERIODIC_TOL 1e-10
#define WP_REF_MAX_STEPS 50000000

/* One chart in the making. */
typedef struct wp_ctx {
  const mo_wp_options *o;
  mo_error *err;
  mo_scene *scene;
  mo_spec *spec;          /* the scene's spec, reconfigured for each run */
  mo_spec_simulate orig;  /* its own settings */
  int level;
  int def_method;         /* the method of the scene's own setting ("auto": the one it chooses) */
  mo_wp_result *R;
  int cap;                /* room for ladder points */
  snapshot ref, cur;
  double *v0;             /* the reference's cycle-start volumes */
  int *own_has_initial;   /* the scene's own initial volumes */
  double *own_initial;
  wp_start periodic, own; /* the two starts: from v0, and the scene's own */
} wp_ctx;

static void fine_analysis(mo_spec *spec) {
  spec->sim.analysis_samples = WP_FINE_ANALYSIS_SAMPLES;
  spec->sim.analysis_substeps = WP_FINE_SUBSTEPS;
  spec->sim.analysis_fine = WP_FINE_CELLS;
  spec->sim.max_steps = WP_REF_MAX_STEPS;
}

static int wp_load(wp_ctx *c, const char *scene) {
  int st = mo_scene_load(scene, &c->scene, c->err);
  if (st == MO_OK) st = mo_scene_spec(c->scene, &c->spec, c->err);
  if (st != MO_OK) return st;
  c->level = c->spec->sim.model_level < 0 ? 1 : c->spec->sim.model_level;
  size_t na = (size_t)(c->spec->nact > 0 ? c->spec->nact : 1);
  c->own_has_initial = malloc(na * sizeof *c->own_has_initial);
  c->own_initial = malloc(na * sizeof *c->own_initial);
  if (!c->own_has_initial || !c->own_initial) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (int a = 0; a < c->spec->nact; ++a) {
    c->own_has_initial[a] = c->spec->act[a].has_initial;
    c->own_initial[a] = c->spec->act[a].initial_volume;
  }
  c->own = (wp_start){c->own_has_initial, c->own_initial, 0};
  c->orig = c->spec->sim;
  mo_model *m = NULL;
  if ((st = mo_model_build(c->spec, c->level, &m, c->err)) != MO_OK) return st;
  c->def_method = m->set.method;
  int is_auto = m->set.method_auto;
  char why[sizeof m->set.method_why];
  snprintf(why, sizeof why, "%s", m->set.method_why);
  mo_model_free(m);
  c->R = calloc(1, sizeof *c->R);
  c->cap = MO_METHOD_COUNT * 10;
  if (c->R) c->R->pt = calloc((size_t)c->cap, sizeof *c->R->pt);
  if (!c->R || !c->R->pt) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  snprintf(c->R->scene, sizeof c->R->scene, "%s", c->spec->name);
  c->R->method_auto = is_auto;
  snprintf(c->R->method_why, sizeof c->R->method_why, "%s", why);
  c->R->def = -1;
  c->R->ladder.rival = -1;
  return MO_OK;
}

/* cvode-bdf at rtol 1e-12 with a fine analysis, to a tight periodic state;
 * its cycle-start state is where every other run starts. */
static int wp_reference(wp_ctx *c) {
  mo_spec *spec = c->spec;
  mo_wp_result *R = c->R;
  configure(spec, &c->orig, MO_METHOD_CVODE_BDF, WP_REF_RTOL, &c->own);
  fine_analysis(spec);
  spec->sim.periodic_tol = WP_REF_PERIODIC_TOL;
  spec->sim.max_cycles = c->orig.max_cycles > 400 ? c->orig.max_cycles : 400;
  mo_stats stats;
  double wall;
  mo_log(&c->o->hooks, MO_LOG_INFO, "%s: reference (cvode-bdf, rtol 1e-12) ...", spec->name);
  int st = run_spec(spec, c->level, 1, 0.0, &wall, &stats, &c->ref, c->err);
  if (st != MO_OK) return st;
  R->ref_wall_s = wall;
  mo_model *m = NULL;
  if (mo_model_build(spec, c->level, &m, c->err) == MO_OK) {
    R->period = m->period;
    R->ndyn = m->ndyn;
    R->band = m->set.linsol != MO_LINSOL_DENSE;
  }
  mo_model_free(m);
  snprintf(R->metric, sizeof R->metric, "%s", c->ref.has_cilium ? "swept area" : c->ref.has_array ? "phase shifts" : "strokes");
  c->v0 = malloc((size_t)spec->nact * sizeof *c->v0);
  if (!c->v0) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  memcpy(c->v0, c->ref.v, (size_t)spec->nact * sizeof *c->v0);
  c->periodic = (wp_start){NULL, c->v0, 1};
  return MO_OK;
}

/* Another formulation at the same tolerance: IDA, else GSL's bsimp. */
static void wp_cross_check(wp_ctx *c) {
  const int cm[2] = {MO_METHOD_IDA, MO_METHOD_GSL_BSIMP};
  for (int k = 0; k < 2; ++k) {
    configure(c->spec, &c->orig, cm[k], WP_REF_RTOL, &c->periodic);
    fine_analysis(c->spec);
    mo_stats stats;
    double wall;
    mo_error e2;
    mo_log(&c->o->hooks, MO_LOG_INFO, "%s: cross-check (%s, rtol 1e-12) ...", c->spec->name, mo_method_name(cm[k]));
    int ok = run_spec(c->spec, c->level, 1, 0.0, &wall, &stats, &c->cur, &e2) == MO_OK;
    if (ok) {
      mo_wp_point p;
      memset(&p, 0, sizeof p);
      compare(&c->ref, &c->cur, c->R->period, &p);
      snprintf(c->R->cross_method, sizeof c->R->cross_method, "%s", mo_method_name(cm[k]));
      c->R->cross_err_max = p.err_max;
      c->R->cross_err_metric = p.err_metric;
    }
    snap_free(&c->cur);
    if (ok) return;
  }
}

/* The ladder's knobs: rtol 1e-3 ... 1e-10, or fixed steps T/2^8 ... T/2^18; their count. */
static int wp_knobs(const mo_wp_result *R, int adaptive, double knobs[10]) {
  int nk = 0;
  if (adaptive)
    for (int e = 3; e <= 10; ++e) knobs[nk++] = pow(10.0, -e);
  else
    for (int e = 8; e <= 18; e += 2) knobs[nk++] = R->period / pow(2.0, e);
  return nk;
}

/* Run one point of a ladder; a run over the budget or out of work stops
 * the rest of it (*stop, with the reason in why).  Only running out of
 * memory is returned; the point's own status is in p. */
static int wp_point(wp_ctx *c, mo_wp_point *p, int adaptive, int *stop, char *why, size_t nwhy) {
  const mo_wp_options *o = c->o;
  setup_point(c->spec, &c->orig, p, &c->periodic, o);
  mo_error e2;
  mo_stats stats;
  double wall;
  int st = run_spec(c->spec, c->level, o->runs, o->budget_s, &wall, &stats, &c->cur, &e2);
  if (st == MO_ENOMEM) {
    *c->err = e2;
    return st;
  }
  p->status = st;
  const char *kind = adaptive ? "rtol" : "h   ";
  if (p->status == MO_OK) {
    p->wall_s = wall;
    p->steps = stats.steps;
    p->rhs_evals = stats.rhs_evals;
    p->jac_evals = stats.jac_evals;
    p->cycles = stats.cycles;
    compare(&c->ref, &c->cur, c->R->period, p);
    mo_log(&o->hooks, MO_LOG_INFO, "%s: %-15s %s %-9.3g %8.4f s  err %.2e  metric %.2e", c->spec->name, mo_wp_label(p), kind,
           p->knob, wall, p->err_max, p->err_metric);
    if (wall > o->budget_s) {
      *stop = 1;
      snprintf(why, nwhy, "skipped: the previous run of this method took %.1f s (budget %.0f s)", wall, o->budget_s);
    }
  } else {
    snprintf(p->msg, sizeof p->msg, "%s", e2.msg);
    mo_log(&o->hooks, MO_LOG_INFO, "%s: %-15s %s %-9.3g failed: %s", c->spec->name, mo_wp_label(p), kind, p->knob, e2.msg);
    if (p->status == MO_EWORK && (adaptive || strstr(e2.msg, "wall-time limit"))) {
      *stop = 1;
      snprintf(why, nwhy, "skipped: a looser tolerance already needed too much work");
    }
  }
  snap_free(&c->cur);
  return MO_OK;
}

/* The ladder of one method: every knob in turn, the default marked; the rest is skipped once one
 * run is over the budget or out of work. */
static int wp_ladder(wp_ctx *c, int meth, int dense) {
  mo_wp_result *R = c->R;
  int adaptive = mo_method_adaptive(meth);
  double knobs[10];
  int nk = wp_knobs(R, adaptive, knobs);
  double default_rtol = c->orig.rtol > 0.0 ? c->orig.rtol : MO_DEFAULT_RTOL;
  int stop = 0;
  char stop_why[256] = "";
  for (int k = 0; k < nk && R->npt < c->cap; ++k) {
    mo_wp_point *p = &R->pt[R->npt++];
    memset(p, 0, sizeof *p);
    p->method = meth;
    p->dense = dense;
    p->knob = knobs[k];
    p->is_default = !dense && meth == c->def_method && adaptive && fabs(knobs[k] / default_rtol - 1.0) < 1e-9;
    if (p->is_default) R->def = R->npt - 1;
    if (stop) {
      p->status = -1;
      snprintf(p->msg, sizeof p->msg, "%s", stop_why);
      continue;
    }
    int st = wp_point(c, p, adaptive, &stop, stop_why, sizeof stop_why);
    if (st != MO_OK) return st;
  }
  return MO_OK;
}

/* Every method's ladder, and cvode-bdf with the dense solver where band is the default. */
static int wp_ladders(wp_ctx *c) {
  for (int mv = 0; mv < MO_METHOD_COUNT; ++mv) {
    int st = wp_ladder(c, mv, 0);
    if (st != MO_OK) return st;
  }
  return c->R->band ? wp_ladder(c, MO_METHOD_CVODE_BDF, 1) : MO_OK;
}

/* The Pareto verdict compares wall times measured minutes apart, and on a
 * shared machine the speed drifts by tens of per cent over that time.  So
 * the default and its candidate rivals (cand[0..nc-1]) are timed again in
 * turn (default, c1, c2, ..., default, c1, ...) from at (the reference's
 * periodic state or the scene's own initial state), for at least WP_RETIME_MIN_ROUNDS rounds and until
 * each has run WP_RETIME_ENOUGH_S, at most WP_RETIME_MAX_ROUNDS rounds
 * (WP_RETIME_SLOW_ROUNDS once they take WP_RETIME_SLOW_S together).  The
 * minimum of each goes into best[0] (the default) and best[1..nc], and
 * each run's err_max from this start into errs (from its first round). */
#define WP_RETIME_MIN_ROUNDS 5
#define WP_RETIME_ENOUGH_S 0.5
#define WP_RETIME_MAX_ROUNDS 40
#define WP_RETIME_SLOW_ROUNDS 3
#define WP_RETIME_SLOW_S 20.0
static int retime(wp_ctx *c, const wp_start *at, const int *cand, int nc, double *best, double *errs, int *rounds,
                  mo_error *err) {
  mo_wp_result *R = c->R;
  int n = nc + 1;
  double *total = calloc((size_t)n, sizeof *total);
  if (!total) return mo_fail(err, MO_ENOMEM, "out of memory");
  for (int k = 0; k < n; ++k) best[k] = errs[k] = INFINITY;
  int st = MO_OK;
  for (*rounds = 0; st == MO_OK && *rounds < WP_RETIME_MAX_ROUNDS; ++*rounds) {
    double least = INFINITY, sum = 0.0;
    for (int k = 0; k < n; ++k) {
      least = fmin(least, total[k]);
      sum += total[k];
    }
    if (*rounds >= WP_RETIME_MIN_ROUNDS && least >= WP_RETIME_ENOUGH_S) break;
    if (*rounds >= WP_RETIME_SLOW_ROUNDS && sum >= WP_RETIME_SLOW_S) break;
    for (int k = 0; st == MO_OK && k < n; ++k) {
      mo_stats stats;
      snapshot snap;
      memset(&snap, 0, sizeof snap);
      double wall;
      setup_point(c->spec, &c->orig, &R->pt[k == 0 ? R->def : cand[k - 1]], at, c->o);
      st = run_spec(c->spec, c->level, 1, c->o->budget_s, &wall, &stats, &snap, err);
      if (st == MO_OK && *rounds == 0) {
        mo_wp_point p;
        memset(&p, 0, sizeof p);
        compare(&c->ref, &snap, R->period, &p);
        errs[k] = p.err_max;
      }
      snap_free(&snap);
      total[k] += wall;
      if (wall < best[k]) best[k] = wall;
    }
  }
  free(total);
  return st;
}

/* The fastest of best[1..nc] whose errs[k] is no larger than the default's errs[0] (0: none). */
static int fastest_at_accuracy(const double *best, const double *errs, int nc) {
  int r = 0;
  for (int k = 1; k <= nc; ++k)
    if (errs[k] <= errs[0] && (r == 0 || best[k] < best[r])) r = k;
  return r;
}

/* Time the default and the candidates cand[0..nc-1] in turn from at, into
 * w: the rival is the fastest candidate whose error from that start is no
 * larger than the default's.  A failed timing (the wall-time limit on a
 * slowed machine) leaves w->done 0 and says why; only MO_ENOMEM is returned. */
static int timed_verdict(wp_ctx *c, const wp_start *at, const int *cand, int nc, mo_wp_retimed *w) {
  memset(w, 0, sizeof *w);
  w->rival = -1;
  w->candidates = nc;
  double *best = malloc((size_t)(nc + 1) * sizeof *best), *errs = malloc((size_t)(nc + 1) * sizeof *errs);
  mo_error e2;
  int st = best && errs ? retime(c, at, cand, nc, best, errs, &w->rounds, &e2) : mo_fail(&e2, MO_ENOMEM, "out of memory");
  if (st == MO_OK) {
    int r = fastest_at_accuracy(best, errs, nc);
    w->done = 1;
    w->def_s = best[0];
    w->def_err = errs[0];
    w->rival = r > 0 ? cand[r - 1] : -1;
    w->rival_s = r > 0 ? best[r] : NAN;
    w->rival_err = r > 0 ? errs[r] : NAN;
  } else {
    snprintf(w->why, sizeof w->why, "%s", e2.msg);
  }
  free(best);
  free(errs);
  if (st == MO_ENOMEM) *c->err = e2;
  return st == MO_ENOMEM ? st : MO_OK;
}

/* The Pareto check of the default, from the reference's periodic state:
 * its candidate rivals are every other run at no larger error that the
 * ladder timed faster, else the fastest of those at no larger error.  The
 * default is beaten when a rival takes under half its time. */
static int wp_pareto(wp_ctx *c) {
  mo_wp_result *R = c->R;
  R->pareto_ok = 0;
  R->ladder.rival = -1;
  if (R->def < 0 || R->pt[R->def].status != MO_OK) return MO_OK;
  R->pareto_ok = 1;
  const mo_wp_point *d = &R->pt[R->def];
  int *cand = malloc((size_t)R->npt * sizeof *cand), nc = 0, fastest = -1;
  if (!cand) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (int i = 0; i < R->npt; ++i) {
    const mo_wp_point *p = &R->pt[i];
    if (i == R->def || p->status != MO_OK || p->err_max > d->err_max) continue;
    if (p->wall_s < d->wall_s) cand[nc++] = i;
    if (fastest < 0 || p->wall_s < R->pt[fastest].wall_s) fastest = i;
  }
  if (nc == 0 && fastest >= 0) cand[nc++] = fastest;
  int st = MO_OK;
  if (nc > 0) {
    mo_log(&c->o->hooks, MO_LOG_INFO, "%s: timing the default and %d candidate rivals in turn ...", c->spec->name, nc);
    st = timed_verdict(c, &c->periodic, cand, nc, &R->ladder);
    mo_wp_retimed *w = &R->ladder;
    if (st == MO_OK && !w->done) { /* keep the ladder's times */
      w->rounds = 0;
      w->rival = fastest;
      w->def_s = d->wall_s;
      w->rival_s = R->pt[fastest].wall_s;
      w->def_err = d->err_max;
      w->rival_err = R->pt[fastest].err_max;
    }
    if (st == MO_OK && w->rival >= 0 && w->rival_s < MO_WP_PARETO_BEATEN * w->def_s) R->pareto_ok = 0;
  }
  free(cand);
  return st;
}

/* The default as a user runs it: the default and every run at no larger
 * error that the ladder timed within MO_WP_REST_SLOWER times the default,
 * timed in turn from the scene's own initial state with its own cycle
 * limit. */
static int wp_from_rest(wp_ctx *c) {
  mo_wp_result *R = c->R;
  memset(&R->rest, 0, sizeof R->rest);
  R->rest.rival = -1;
  if (R->def < 0 || R->pt[R->def].status != MO_OK) return MO_OK;
  const mo_wp_point *d = &R->pt[R->def];
  int *cand = malloc((size_t)R->npt * sizeof *cand), nc = 0;
  if (!cand) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (int i = 0; i < R->npt; ++i) {
    const mo_wp_point *p = &R->pt[i];
    if (i != R->def && p->status == MO_OK && p->err_max <= d->err_max && p->wall_s <= MO_WP_REST_SLOWER * d->wall_s)
      cand[nc++] = i;
  }
  mo_log(&c->o->hooks, MO_LOG_INFO, "%s: timing the default and %d candidates in turn from the initial state ...",
         c->spec->name, nc);
  int st = timed_verdict(c, &c->own, cand, nc, &R->rest);
  free(cand);
  return st;
}

int mo_wp_run(const char *scene, const mo_wp_options *o, mo_wp_result **out, mo_error *err) {
  *out = NULL;
  wp_ctx c;
  memset(&c, 0, sizeof c);
  c.o = o;
  c.err = err;
  int st = wp_load(&c, scene);
  if (st == MO_OK) st = wp_reference(&c);
  if (st == MO_OK) wp_cross_check(&c);
  if (st == MO_OK) st = wp_ladders(&c);
  if (st == MO_OK) st = wp_pareto(&c);
  if (st == MO_OK) st = wp_from_rest(&c);
  snap_free(&c.ref);
  snap_free(&c.cur);
  free(c.v0);
  free(c.own_has_initial);
  free(c.own_initial);
  mo_scene_free(c.scene);
  if (st != MO_OK) {
    mo_wp_free(c.R);
    return st;
  }
  *out = c.R;
  return MO_OK;
}

static const char *status_text(int st) { return st == MO_OK ? "ok" : st < 0 ? "skipped" : mo_status_name(st); }

/* work-precision.csv: every run, failures with their reason. */
static int wp_csv(const mo_wp_result *R, const char *dir, mo_error *err) {
  int st;
  mo_strbuf b = {0};
  mo_sb_printf(&b, "scene,method,knob_kind,knob,status,wall_s,steps,rhs_evals,jac_evals,cycles,err_max,err_rms,err_metric,err_snap_s,default,message\n");
  for (int i = 0; i < R->npt; ++i) {
    const mo_wp_point *p = &R->pt[i];
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "%s", p->msg);
    for (char *q = msg; *q; ++q)
      if (*q == ',' || *q == '"' || *q == '\n') *q = ';';
    int ok = p->status == MO_OK;
    mo_sb_printf(&b, "%s,%s,%s,%.6g,%s,", R->scene, mo_wp_label(p), mo_method_adaptive(p->method) ? "rtol" : "h",
                 p->knob, status_text(p->status));
    if (ok)
      mo_sb_printf(&b, "%.6g,%ld,%ld,%ld,%d,%.6g,%.6g,%.6g,%.6g,", p->wall_s, p->steps, p->rhs_evals, p->jac_evals, p->cycles,
                   p->err_max, p->err_rms, p->err_metric, p->err_snap);
    else
      mo_sb_printf(&b, ",,,,,,,,,");
    mo_sb_printf(&b, "%d,%s\n", p->is_default, msg);
  }
  char path[4096];
  snprintf(path, sizeof path, "%s/work-precision.csv", dir);
  st = b.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_write_file(path, b.s, b.n, err);
  mo_sb_free(&b);
  return st;
}

/* work-precision.png: two panels, error against wall time, a line per method. */
static int wp_chart(const mo_wp_result *R, const char *dir, mo_error *err) {
  char path[4096];
  int st;
  mo_strbuf s = {0};
  mo_sb_printf(&s,
               "set datafile separator ','\nset logscale xy\nset grid\nset format x '10^{%%L}'\nset format y '10^{%%L}'\n"
               "set multiplot layout 1,2 title 'Work-precision: %s (ODE size %d; reference cvode-bdf at rtol 1e-12)' noenhanced\n"
               "set key outside right top font ',9' noenhanced\n",
               R->scene, R->ndyn);
  const char *panels[2][2] = {{"11", "max volume error / stroke"}, {"13", "headline metric: relative error"}};
  const char *colors[] = {"#08519c", "#6baed6", "#3182bd", "#a63603", "#fd8d3c", "#31a354", "#e31a1c",
                          "#fb9a99", "#756bb1", "#bcbddc", "#636363", "#fdae6b", "#000000"};
  for (int pn = 0; pn < 2; ++pn) {
    mo_sb_printf(&s, "set xlabel '%s'\nset ylabel 'wall time (s)'\n%s", panels[pn][1], pn == 1 ? "unset key\n" : "");
    mo_sb_printf(&s, "plot ");
    int first = 1;
    for (int m = 0; m < MO_METHOD_COUNT + 1; ++m) {
      int any = 0;
      const char *lab = NULL;
      for (int i = 0; i < R->npt; ++i) {
        const mo_wp_point *p = &R->pt[i];
        int mine = m == MO_METHOD_COUNT ? p->dense : (!p->dense && p->method == m);
        if (mine && p->status == MO_OK && p->err_max > 0.0) {
          any = 1;
          lab = mo_wp_label(p);
        }
      }
      if (!any) continue;
      mo_sb_printf(&s, "%s'work-precision.csv' skip 1 u (strcol(2) eq '%s' && strcol(5) eq 'ok' ? ($%s > 1e-16 ? $%s : 1e-16) : 1/0):6 w lp lw 2 pt %d ps 0.9 lc rgb '%s' %st '%s'",
                   first ? "" : ", ", lab, panels[pn][0], panels[pn][0], 1 + m % 12, m == MO_METHOD_COUNT ? "#08519c" : colors[m % 13],
                   m == MO_METHOD_COUNT ? "dt 2 " : "", lab);
      first = 0;
    }
    if (R->def >= 0 && R->pt[R->def].status == MO_OK)
      mo_sb_printf(&s, ", '' skip 1 u ($15 == 1 ? ($%s > 1e-16 ? $%s : 1e-16) : 1/0):6 w p pt 6 ps 3 lw 2 lc rgb 'black' t 'default'", panels[pn][0], panels[pn][0]);
    mo_sb_printf(&s, "\n");
  }
  mo_sb_printf(&s, "unset multiplot\n");
  snprintf(path, sizeof path, "%s/work-precision.png", dir);
  st = s.oom ? mo_fail(err, MO_ENOMEM, "out of memory") : mo_plot(path, 1500, 600, mo_sb_str(&s), NULL, err);
  mo_sb_free(&s);
  return st;
}

int mo_wp_write(const mo_wp_result *R, const char *dir, mo_error *err) {
  int st = mo_mkdirs(dir, err);
  if (st == MO_OK) st = wp_csv(R, dir, err);
  if (st == MO_OK && mo_plot_available()) st = wp_chart(R, dir, err);
  return st;
}
