/*
 * analysis.c: metrics of the converged cycle (definitions in
 * analysis/analysis.h).
 */
#include "analysis/analysis.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/pipe.h"
#include "analysis/stream.h"
#include "engine/periodic.h"
#include "engine/sim.h"
#include "engine/steppers/method.h"
#include "engine/system.h"
#include "physics/kinematics.h"

double mo_wrap_delay(double delay, double T) {
  double x = fmod(delay, T);
  if (x > 0.5 * T) x -= T;
  if (x <= -0.5 * T) x += T;
  return x;
}

double mo_sample_kappa(const mo_model *m, mo_accels ac, const double *v, int a) {
  double k;
  mo_curve_kappa(m->act[a].curve, &ac.k[a], v[a], &k, NULL);
  return k;
}

static double node_pressure(const mo_model *m, mo_accels ac, const double *v, const double *ps, int act, int src) {
  if (act >= 0 && m->act[act].kind == MO_ACT_DYNAMIC) {
    double p;
    mo_curve_pressure(m->act[act].curve, &ac.p[act], v[act], &p, NULL);
    return p;
  }
  return ps[src];
}

double mo_sample_flow(const mo_model *m, mo_accels ac, const double *v, const double *ps, int e) {
  const mo_edge *ed = &m->edge[e];
  double pa = node_pressure(m, ac, v, ps, ed->act_a, ed->a.src), pb = node_pressure(m, ac, v, ps, ed->act_b, ed->b.src);
  return mo_flow(&ed->law, pa - pb, NULL);
}

void mo_sample_tip(const mo_model *m, mo_accels ac, const double *v, double *kbuf, double *x, double *y) {
  const mo_model_cilium *c = &m->cilium;
  for (int s = 0; s < c->nseg; ++s) kbuf[s] = mo_sample_kappa(m, ac, v, c->act[s]);
  mo_chain_tip(c->nseg, kbuf, c->length, c->gap, x, y);
}

static const double *trace_v(const mo_model *m, const mo_data *d, int i) { return d->trace.v + (size_t)i * m->nact; }

double mo_trace_kappa(const mo_model *m, mo_data *d, int i, int a) {
  return mo_sample_kappa(m, mo_data_accels(d), trace_v(m, d, i), a);
}

double mo_trace_flow(const mo_model *m, mo_data *d, int i, int e) {
  return mo_sample_flow(m, mo_data_accels(d), trace_v(m, d, i), d->trace.ps + (size_t)i * m->nsrc, e);
}

void mo_trace_tip(const mo_model *m, mo_data *d, int i, double *kbuf, double *x, double *y) {
  mo_sample_tip(m, mo_data_accels(d), trace_v(m, d, i), kbuf, x, y);
}

void mo_metrics_free(mo_metrics *mt) {
  if (!mt) return;
  free(mt->act);
  free(mt->re_max);
  mo_carpet_metrics_free(&mt->carpet);
  mo_warnings_free(&mt->warn);
  free(mt);
}

/* A warning of the run (one that cannot be stored is counted in mt->warn.lost, and no result is made: report/result.c). */
#define warn(mt, check, element, ...) ((void)mo_warn(&(mt)->warn, MO_CHECK_##check, element, __VA_ARGS__))

/* ---- the passes ------------------------------------------------------------------ */

/* Feed every sample of the kept trace to the analyser's current pass. */
static void feed_trace(mo_analyzer *an, const mo_model *m, mo_data *d) {
  const mo_trace *tr = &d->trace;
  for (int i = 0; i < tr->n; ++i)
    mo_analyzer_sample(an, tr->t[i], tr->flag[i], tr->v + (size_t)i * m->nact, tr->ps + (size_t)i * m->nsrc);
}

/* The resolution fraction of a pass: a streamed cycle's (analysis/stream.h);
 * a kept trace's passes take every sample, also one taken live. */
static double pass_resolution(const mo_model *m) { return m->set.keep == MO_KEEP_STREAM ? m->set.stream_dv : 0.0; }

/* One pass over the recorded cycle: from the trace, or by replaying it. */
static int run_pass(mo_analyzer *an, const mo_model *m, mo_data *d, int pass, mo_error *err) {
  int stream = m->set.keep == MO_KEEP_STREAM;
  int st = mo_analyzer_begin(an, d, pass, pass_resolution(m), err);
  if (st != MO_OK) return st;
  if (stream) {
    mo_sink sink = mo_analyzer_sink(an);
    st = mo_pipe_run(m, d, &sink, mo_sim_replay, err);
    if (st == MO_OK && an->failed) st = mo_fail(err, MO_ENOMEM, "out of memory for the analysis of the replayed cycle");
  } else {
    feed_trace(an, m, d);
  }
  mo_analyzer_end(an, d);
  return st;
}

int mo_metrics_begin_live(const mo_model *m, mo_data *d, mo_sink *sink, mo_error *err) {
  mo_analyzer *an;
  int st = mo_analyzer_get(m, d, &an, err);
  if (st == MO_OK) st = mo_analyzer_begin(an, d, 1, pass_resolution(m), err);
  if (st == MO_OK) *sink = mo_analyzer_sink(an);
  return st;
}

void mo_metrics_end_live(mo_data *d) {
  if (d->analyzer && d->analyzer->pass == 1) mo_analyzer_end(d->analyzer, d);
}

/* ---- what follows from the passes ------------------------------------------------ */

/* Samples outside a curve table: any (extrapolated), and far outside (a
 * likely unit slip, MO_VOLUME_FAR_FACTOR table ranges). */
static void warn_outside(const mo_model *m, mo_metrics *mt) {
  int nbad = 0, nfar = 0;
  for (int a = 0; a < m->nact; ++a) {
    const mo_act_metrics *am = &mt->act[a];
    if (!am->outside) continue;
    const mo_curve *c = m->act[a].curve;
    double beyond = am->outside_v < c->v[0] ? c->v[0] - am->outside_v : am->outside_v - c->v[c->n - 1];
    if (beyond > MO_VOLUME_FAR_FACTOR * m->act[a].vscale && mo_warn_named(&nfar))
      warn(mt, VOLUME_FAR, m->act[a].id, "actuator '%s' reaches %g ml, far outside its curve table [%g, %g] ml", m->act[a].id,
           am->outside_v * 1e6, c->v[0] * 1e6, c->v[c->n - 1] * 1e6);
    if (!mo_warn_named(&nbad)) continue;
    warn(mt, CURVE_EXTRAPOLATED, m->act[a].id,
         "actuator '%s': %d sample%s outside its curve table [%g, %g] ml (farthest %g ml), linearly extrapolated",
         m->act[a].id, am->outside, am->outside == 1 ? "" : "s", c->v[0] * 1e6, c->v[c->n - 1] * 1e6,
         am->outside_v * 1e6);
  }
  (void)mo_warn_more(&mt->warn, MO_CHECK_VOLUME_FAR, nfar, "actuators reach volumes far outside their curve tables");
  (void)mo_warn_more(&mt->warn, MO_CHECK_CURVE_EXTRAPOLATED, nbad,
                     "actuators have samples outside their curve tables (linearly extrapolated)");
}

/* Restrictors whose largest Reynolds number is beyond the range of the law they were compiled with. */
static void warn_regime(const mo_model *m, mo_metrics *mt) {
  int seen = 0;
  for (int e = 0; e < m->nedge; ++e) {
    const mo_edge *ed = &m->edge[e];
    double lim = mo_law_re_max(ed->law.law);
    if (!(mt->re_max[e] > lim) || !mo_warn_named(&seen)) continue;
    warn(mt, FLOW_REGIME, ed->id, "restrictor '%s': Reynolds number %.4g is beyond the %s law's range (Re <= %g)", ed->id,
         mt->re_max[e], mo_law_name(ed->law.law), lim);
  }
  (void)mo_warn_more(&mt->warn, MO_CHECK_FLOW_REGIME, seen, "restrictors are beyond their laws' Reynolds range");
}

static void array_metrics(const mo_model *m, mo_metrics *mt) {
  double T = m->period;
  mt->has_array = 1;
  double si = 0.0, sd = 0.0;
  int ni = 0, nd = 0;
  for (int i = 1; i < m->array.n; ++i) {
    const mo_act_metrics *p = &mt->act[m->array.act[i - 1]], *q = &mt->act[m->array.act[i]];
    if (isfinite(p->t_rise) && isfinite(q->t_rise)) {
      si += mo_wrap_delay(q->t_rise - p->t_rise, T);
      ni++;
    }
    if (isfinite(p->t_fall) && isfinite(q->t_fall)) {
      sd += mo_wrap_delay(q->t_fall - p->t_fall, T);
      nd++;
    }
  }
  mt->delay_inflation = ni ? si / ni : NAN;
  mt->delay_deflation = nd ? sd / nd : NAN;
  mt->speed_inflation = (ni && mt->delay_inflation != 0.0) ? m->array.spacing / mt->delay_inflation : NAN;
  mt->speed_deflation = (nd && mt->delay_deflation != 0.0) ? m->array.spacing / mt->delay_deflation : NAN;
  mt->phase_inflation = ni ? 2.0 * M_PI * mt->delay_inflation / T : NAN;
  mt->phase_deflation = nd ? 2.0 * M_PI * mt->delay_deflation / T : NAN;
}

static void warn_array(const mo_model *m, mo_metrics *mt) {
  int nmulti = 0, nflat = 0;
  for (int i = 0; i < m->array.n; ++i) {
    const mo_act_metrics *am = &mt->act[m->array.act[i]];
    const char *id = m->act[m->array.act[i]].id;
    if ((am->n_rise > 1 || am->n_fall > 1) && mo_warn_named(&nmulti))
      warn(mt, ARRAY_CROSSINGS, id,
           "array actuator '%s' crosses the middle of its stroke %d times rising and %d times falling in a cycle; the first after its minimum/maximum is used",
           id, am->n_rise, am->n_fall);
    if (am->n_rise == 0 && mo_warn_named(&nflat))
      warn(mt, ARRAY_FLAT, id, "array actuator '%s' has no curvature stroke; its delays are undefined", id);
  }
  (void)mo_warn_more(&mt->warn, MO_CHECK_ARRAY_CROSSINGS, nmulti, "array actuators cross the middle of their stroke more than once per cycle");
  (void)mo_warn_more(&mt->warn, MO_CHECK_ARRAY_FLAT, nflat, "array actuators have no curvature stroke; their delays are undefined");
}

static void mass_balance(const mo_model *m, const mo_data *d, mo_metrics *mt) {
  mt->mass_balance_error = NAN;
  if (m->ndyn <= 0 || !d->stats.mass_balance_ok) return;
  double scale = 0.0;
  for (int i = 0; i < m->ndyn; ++i) scale += m->act[m->dyn_act[i]].vscale * mo_system_scale(m, i);
  double mag = fabs(d->stats.stored) > scale ? fabs(d->stats.stored) : scale;
  mt->mass_balance_error = fabs(d->stats.supplied - d->stats.stored) / mag;
  if (mt->mass_balance_error > MO_MASS_BALANCE_TOL)
    warn(mt, MASS_BALANCE, "", "mass balance: supplied %g and stored %g differ by %.3g of the volume scale", d->stats.supplied,
         d->stats.stored, mt->mass_balance_error);
}

/* An unconverged run: what its last residuals show (mo_periodic_trend), and so what would converge it. */
static void trend_advice(const mo_model *m, const mo_data *d, const mo_trend *t, char *out, size_t cap) {
  if (t->kind == MO_TREND_CHANGING)
    snprintf(out, cap, "; the state still changes by %.3g of a volume range per cycle (snaps that differ from cycle to cycle, or a front still filling the network): raise simulate.max_cycles",
             t->last);
  else if (t->kind == MO_TREND_SHRINKING)
    snprintf(out, cap, "; over the last %d cycles the residual shrank by %.3g per cycle: about %d more cycles reach periodic_tol (raise simulate.max_cycles to %d or more)",
             t->n, t->rate, t->more_cycles, m->set.max_cycles + t->more_cycles);
  else if (t->kind == MO_TREND_STALLED && mo_method_adaptive(m->set.method))
    snprintf(out, cap, "; the residual has stopped shrinking (between %.3g and %.3g over the last %d cycles): the cycle map is computed only to rtol %g, and its error can hold the residual there, so more cycles will not lower it; tighten simulate.rtol (and simulate.atol where the scene sets it), or loosen periodic_tol to about %.2g",
             t->lo, t->hi, t->n, mo_data_rtol(d), t->hi);
  else if (t->kind == MO_TREND_STALLED)
    snprintf(out, cap, "; the residual has stopped shrinking (between %.3g and %.3g over the last %d cycles): the fixed step's error can hold it there, so more cycles will not lower it; refine simulate.fixed_step, or loosen periodic_tol to about %.2g",
             t->lo, t->hi, t->n, t->hi);
  else
    out[0] = '\0';
}

static void warn_not_periodic(const mo_model *m, const mo_data *d, mo_metrics *mt) {
  mo_trend t = mo_periodic_trend(&d->stats, m->set.periodic_tol);
  char advice[384], tightened[160] = "";
  trend_advice(m, d, &t, advice, sizeof advice);
  if (d->stats.tightenings > 0) /* auto's cycling at a floor (engine/periodic.h) */
    snprintf(tightened, sizeof tightened, "; cycling stalled, and auto tightened the tolerances %d time%s, to rtol %g",
             d->stats.tightenings, d->stats.tightenings == 1 ? "" : "s", mo_data_rtol(d));
  warn(mt, NOT_PERIODIC, "", "no periodic steady state after %d cycle%s: residual %.3g >= periodic_tol %.3g; metrics are from the last cycle%s%s",
       d->stats.cycles, d->stats.cycles == 1 ? "" : "s", d->stats.residual, m->set.periodic_tol, tightened, advice);
}

/* A converged run whose residual rose within its last MO_RISE_WINDOW residuals (engine/periodic.h). */
static void warn_unsteady(const mo_model *m, const mo_data *d, mo_metrics *mt) {
  if (!d->stats.converged || !(d->stats.rise_to > 0.0) || d->stats.rise_ago >= MO_RISE_WINDOW) return;
  char when[48];
  int ago = d->stats.rise_ago;
  if (ago == 0) snprintf(when, sizeof when, "in the last cycle");
  else snprintf(when, sizeof when, "%d cycle%s before the last", ago, ago == 1 ? "" : "s");
  warn(mt, PERIODIC_UNSTEADY, "", "the periodic residual rose from %.3g to %.3g %s, above periodic_tol %.3g: it no longer shrinks steadily, so the final residual %.3g and distance estimate %.3g (which assumes a steady contraction) claim more than the run resolves, about %.3g",
       d->stats.rise_from, d->stats.rise_to, when, m->set.periodic_tol, d->stats.residual, d->stats.periodic_distance,
       d->stats.rise_to);
}

/* A growth above the limit (engine/growth.h): twins held in step, or a state the run stayed near. */
static void warn_growth(const mo_model *m, const mo_growth *g, mo_metrics *mt) {
  if (g->twin_a >= 0)
    warn(mt, UNSTABLE_SYNCHRONY, "", "actuators '%s' and '%s' stay in step (equal volumes) on a falling part of their curve while the mode that would split them grows by e^%.3g (from t = %.6g to %.6g s, largest growth rate %.3g 1/s), more than the e^%d that takes a rounding error to the stroke: the scene's symmetry holds them together, and in a real network the smallest difference between them would decide which snaps first; the metrics of such twins hold only if they are exactly identical",
         m->act[m->dyn_act[g->twin_a]].id, m->act[m->dyn_act[g->twin_b]].id, g->efolds,
         g->from, g->to, g->rate_max, MO_GROWTH_EFOLDS_MAX);
  else
    warn(mt, UNSTABLE_GROWTH, "", "the recorded cycle amplifies a perturbation by e^%.3g over %.3g s (from t = %.6g to %.6g s, largest growth rate %.3g 1/s), more than the e^%d that takes a rounding error to the stroke: the trajectory may have stayed near a state the system would have left (an implicit method damps a growing mode when its steps are far longer than 1/rate); a metric that depends on when it left is doubtful by up to that long",
         g->efolds, g->to - g->from, g->from, g->to, g->rate_max, MO_GROWTH_EFOLDS_MAX);
}

static void warn_run(const mo_model *m, const mo_data *d, mo_metrics *mt) {
  if (mt->has_cilium && mt->area_error > m->set.analysis_tol)
    warn(mt, ANALYSIS_ERROR, "", "analysis: estimated error of the swept area %.2g (relative, from the tip path at half its sampling), above analysis_tol %.2g; refine with a smaller simulate.sample_dv",
         mt->area_error, m->set.analysis_tol);
  if (!d->stats.converged) warn_not_periodic(m, d, mt);
  warn_unsteady(m, d, mt);
  if (m->period_multiple > 1)
    warn(mt, SUBHARMONIC, "", "the state repeats every %d periods of the drive (%g s), not every period: the metrics are over the true period %g s",
         m->period_multiple, m->drive_period, m->period);
  else if (d->stats.subharmonic > 1)
    warn(mt, SUBHARMONIC, "", "the state repeats every %d periods of the drive (%g s), not every period (k-period residual %.2g): these metrics are of one drive period; simulate over the true period (mo_simulate_scene and morpho simulate do)",
         d->stats.subharmonic, m->drive_period, d->stats.subharmonic_residual);
  if (d->trace.overflow) warn(mt, TRACE_FULL, "", "trace full: %d samples were not recorded", d->trace.overflow);
  if (d->stats.unstable_steps > 0)
    warn(mt, UNSTABLE_STEPS, "", "%ld of %ld explicit steps exceeded the linear stability limit (worst h|lambda| %.3g times the limit, at t = %.6g s): the result may be dominated by a numerical oscillation; use a smaller step or an implicit method",
         d->stats.unstable_steps, d->stats.steps, d->stats.worst_stability, fmod(d->stats.worst_stability_t, m->period));
  if (d->growth.computed && d->growth.efolds > (double)MO_GROWTH_EFOLDS_MAX) warn_growth(m, &d->growth, mt);
  if (d->ncross >= d->cross_cap) warn(mt, SNAPS_CAPPED, "", "too many branch-boundary crossings in one cycle; some dynamic snaps were not recorded");
}

static void finish(const mo_model *m, const mo_data *d, mo_metrics *mt) {
  (void)mo_warnings_append(&mt->warn, &m->warn);
  warn_regime(m, mt);
  warn_outside(m, mt);
  if (m->array.n > 0) {
    array_metrics(m, mt);
    warn_array(m, mt);
  }
  mass_balance(m, d, mt);
  warn_run(m, d, mt);
}

/* Refinements of the state-change sampling when the analysis error
 * estimate exceeds analysis_tol / MO_ANALYSIS_SAFETY, and the factor of
 * each.  The estimate (second-order Richardson) ran up to 1.8x below the
 * error against the finest analysis on the S5 sweep (the M pair at 50 um),
 * hence the margin of 3. */
#define MO_ANALYSIS_REFINE_MAX 3
#define MO_ANALYSIS_REFINE_FACTOR 10.0
#define MO_ANALYSIS_SAFETY 3.0

/* Both passes over the recorded cycle (the first may have been taken live). */
static int both_passes(mo_analyzer *an, const mo_model *m, mo_data *d, int have1, mo_error *err) {
  int st = have1 ? MO_OK : run_pass(an, m, d, 1, err);
  return st == MO_OK ? run_pass(an, m, d, 2, err) : st;
}

/* The estimate is above tolerance and sampling can still be refined. */
static int needs_refining(const mo_model *m, const mo_data *d, const mo_metrics *mt, int done) {
  return done < MO_ANALYSIS_REFINE_MAX && m->npath > 0 && m->set.sample_dv > 0.0 && mt->has_cilium &&
         mt->area_error > m->set.analysis_tol / MO_ANALYSIS_SAFETY && d->stats.converged;
}

/* Sample the recorded cycle again at refinement level `level`: a replay
 * that refills the trace (a streamed cycle is replayed by the passes). */
static int resample(const mo_model *m, mo_data *d, double level, mo_error *err) {
  int st = mo_data_refine_sampling(d, m, level, err);
  if (st == MO_OK && m->set.keep == MO_KEEP_TRACE) st = mo_sim_replay(m, d, NULL, err);
  return st;
}

/* One refinement: the finer metrics, or, when the finer replay fails (a
 * replay restarts the integrator, which a scene without stop times at its
 * corners may not survive), the coarser ones kept with a warning and the
 * coarser trace restored. */
static int refine_once(mo_analyzer *an, const mo_model *m, mo_data *d, mo_metrics **keep, int *failed, mo_error *err) {
  mo_metrics *prev = mo_analyzer_take(an);
  double level = d->sample_refine;
  mo_error ferr = {0};
  int st = resample(m, d, level * MO_ANALYSIS_REFINE_FACTOR, &ferr);
  if (st == MO_OK) st = both_passes(an, m, d, 0, &ferr);
  if (st == MO_OK) {
    mo_metrics_free(prev);
    return MO_OK;
  }
  mo_metrics_free(mo_analyzer_take(an));
  if ((st = resample(m, d, level, err)) != MO_OK) {
    mo_metrics_free(prev);
    return st;
  }
  warn(prev, ANALYSIS_REFINE, "", "analysis: the refined sampling (sample_dv %.3g) failed (%s); the metrics are from sample_dv %.3g",
       m->set.sample_dv / (level * MO_ANALYSIS_REFINE_FACTOR), ferr.msg, m->set.sample_dv / level);
  *keep = prev;
  *failed = 1;
  return MO_OK;
}

int mo_metrics_compute_rows(const mo_model *m, mo_data *d, int rows, mo_metrics **out, mo_error *err) {
  *out = NULL;
  mo_analyzer *an;
  int st = mo_analyzer_get(m, d, &an, err);
  if (st != MO_OK) return st;
  an->want_rows = rows;
  if (an->failed) return mo_fail(err, MO_ENOMEM, "out of memory for the analysis");
  /* pass 1 taken live (mo_metrics_begin_live) over this run's recorded cycle, on every sample the trace kept */
  int have1 = an->mt && an->serial == d->run_serial && (m->set.keep == MO_KEEP_STREAM || d->trace.overflow == 0);
  if ((st = both_passes(an, m, d, have1, err)) != MO_OK) return st;
  int done = 0, failed = 0;
  mo_metrics *mt = NULL;
  while (!failed && needs_refining(m, d, an->mt, done)) {
    if ((st = refine_once(an, m, d, &mt, &failed, err)) != MO_OK) return st;
    if (!failed) done++;
  }
  an->rows_serial = d->run_serial;
  if (!mt) mt = mo_analyzer_take(an);
  mt->refinements = done;
  mt->sample_dv = m->set.sample_dv / d->sample_refine;
  finish(m, d, mt);
  *out = mt;
  return MO_OK;
}

int mo_metrics_parts_begin(const mo_model *m, mo_data *d, mo_error *err) {
  mo_analyzer *an;
  int st = mo_analyzer_get(m, d, &an, err);
  if (st == MO_OK) st = mo_analyzer_begin(an, d, 1, pass_resolution(m), err);
  return st == MO_OK ? mo_analyzer_parts_begin(an, 0, err) : st;
}

mo_sink mo_metrics_group_sink(mo_data *d, const mo_part_group *g) { return mo_analyzer_part_sink(d->analyzer, g->view[0]); }

void mo_metrics_group_end(mo_data *d, const mo_part_group *g) {
  for (int k = 1; k < g->n; ++k) mo_analyzer_copy_part(d->analyzer, g->view[0], g->view[k]);
}

/* Pass 2 over every part's recorded cycle, a part at a time, and the output rows after the last. */
static int parts_pass2(mo_analyzer *an, const mo_model *m, mo_data *d, int nparts, long nout, mo_part_replay_fn replay,
                       void *ctx, mo_error *err) {
  int st = mo_analyzer_begin(an, d, 2, pass_resolution(m), err);
  if (st == MO_OK) st = mo_analyzer_parts_begin(an, nout, err);
  for (int p = 0; st == MO_OK && p < nparts; ++p) st = replay(ctx, p, err);
  an->part = NULL;
  if (st == MO_OK && an->failed) st = mo_fail(err, MO_ENOMEM, "out of memory for the analysis of the parts");
  if (st == MO_OK) st = mo_analyzer_parts_outputs(an, err);
  mo_analyzer_end(an, d);
  return st;
}

int mo_metrics_compute_parts(const mo_model *m, mo_data *d, int nparts, long nout, mo_part_replay_fn replay, void *ctx,
                             mo_metrics **out, mo_error *err) {
  *out = NULL;
  mo_analyzer *an = d->analyzer;
  if (!an || an->pass != 1 || !an->mt) return mo_fail(err, MO_EINTERNAL, "the parts' analysis without its first pass");
  an->part = NULL;
  an->want_rows = 1;
  int st = an->part_mismatch ? mo_fail(err, MO_EINTERNAL, "the parts' recorded cycles began out of turn") : MO_OK;
  if (st == MO_OK && an->failed) st = mo_fail(err, MO_ENOMEM, "out of memory for the analysis");
  mo_analyzer_end(an, d); /* pass 1, taken live: after the parts' snaps were merged into d */
  if (st == MO_OK) st = parts_pass2(an, m, d, nparts, nout, replay, ctx, err);
  if (st != MO_OK) return st;
  an->rows_serial = d->run_serial;
  mo_metrics *mt = mo_analyzer_take(an);
  mt->refinements = 0; /* refinement is for a cilium's area, and parts are never made of a scene with one */
  mt->sample_dv = m->set.sample_dv / d->sample_refine;
  finish(m, d, mt);
  *out = mt;
  return MO_OK;
}

int mo_metrics_compute(const mo_model *m, mo_data *d, mo_metrics **out, mo_error *err) {
  return mo_metrics_compute_rows(m, d, 0, out, err);
}
