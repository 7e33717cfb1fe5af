/* report/summary.c: summary.json (see report/summary.h). */
#include "report/summary.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/fsutil.h"
#include "base/jsonpath.h"
#include "physics/kinematics.h"
#include "engine/check.h"
#include "engine/periodic.h"
#include "engine/steppers/method.h"


/* A rows x cols matrix of doubles as a JSON array of rows. */
static json_t *grid_json(const double *v, int rows, int cols, double scale) {
  json_t *g = json_array();
  for (int r = 0; r < rows; ++r) {
    json_t *row = json_array();
    for (int c = 0; c < cols; ++c) mo_json_push(row, mo_json_num(v[r * cols + c] * scale));
    mo_json_push(g, row);
  }
  return g;
}

/* The carpet's wave and its per-cilium phase and area maps. */
static json_t *carpet_json(const mo_model *m, const mo_carpet_metrics *k) {
  json_t *c = json_object();
  mo_json_set_int(c, "rows", k->rows);
  mo_json_set_int(c, "cols", k->cols);
  mo_json_set_num(c, "spacing_m", m->carpet.spacing);
  mo_json_set_num(c, "row_spacing_m", m->carpet.row_spacing);
  mo_json_set_num(c, "row_delay_s", k->row_delay);
  mo_json_set_num(c, "row_phase_rad", k->row_phase);
  mo_json_set_num(c, "row_wave_speed_m_s", k->row_speed);
  mo_json_set_num(c, "across_delay_s", k->across_delay);
  mo_json_set_num(c, "area_mean_mm2", k->area_mean * 1e6);
  mo_json_set_num(c, "area_min_mm2", k->area_min * 1e6);
  mo_json_set_int(c, "cilia_without_stroke", k->nflat);
  mo_json_put(c, "phase_rad", grid_json(k->phase, k->rows, k->cols, 1.0));
  mo_json_put(c, "t_mid_rise_s", grid_json(k->t_rise, k->rows, k->cols, 1.0));
  mo_json_put(c, "swept_area_mm2", grid_json(k->area, k->rows, k->cols, 1e6));
  return c;
}

/* An unconverged run's last residuals and what they show (engine/periodic.h, mo_periodic_trend). */
static json_t *trend_json(const mo_model *m, const mo_data *d) {
  mo_trend t = mo_periodic_trend(&d->stats, m->set.periodic_tol);
  json_t *o = json_object(), *w = json_array();
  mo_json_set_str(o, "kind", mo_trend_name(t.kind));
  for (int j = 0; j < t.n; ++j) mo_json_push(w, mo_json_num(t.window[j]));
  mo_json_put(o, "last_residuals", w);
  if (t.kind != MO_TREND_NONE) mo_json_set_num(o, "rate_per_cycle", t.rate);
  if (t.kind == MO_TREND_SHRINKING) mo_json_set_int(o, "more_cycles", t.more_cycles);
  return o;
}

/* How the periodic state was found, and what it cost. */
static json_t *periodic_json(const mo_model *m, const mo_data *d) {
  json_t *p = json_object();
  mo_json_set_str(p, "setting", mo_periodic_name(m->set.periodic));
  int u = d->stats.periodic_used;
  mo_json_set_str(p, "used", mo_periodic_used_name(u));
  if (d->periodic_note[0]) mo_json_set_str(p, "note", d->periodic_note);
  if (m->set.periodic == MO_PERIODIC_SHOOT && m->ndyn > 0) {
    json_t *s = json_object();
    mo_json_set_str(s, "setting", mo_shoot_start_name(m->set.shoot_start));
    mo_json_set_str(s, "used", mo_shoot_start_name(m->set.shoot_settled ? MO_SHOOT_START_SETTLED : MO_SHOOT_START_TRAJECTORY));
    if (m->set.shoot_start == MO_SHOOT_START_AUTO) mo_json_set_str(s, "reason", m->set.shoot_why);
    mo_json_put(p, "start", s);
  }
  mo_json_set_int(p, "newton_iterations", d->stats.newton_iters);
  if (u == MO_USED_CYCLE || u == MO_USED_FALLBACK || u == MO_USED_ANDERSON)
    mo_json_set_num(p, "distance_estimate", d->stats.periodic_distance);
  if (u == MO_USED_ANDERSON) { /* engine/periodic.h */
    mo_json_set_int(p, "anderson_iterations", d->stats.anderson_iters);
    mo_json_set_int(p, "anderson_resets", d->stats.anderson_resets);
    mo_json_set_num(p, "anderson_contraction", d->stats.anderson_rho);
  }
  if (!d->stats.converged) mo_json_put(p, "trend", trend_json(m, d));
  if (d->stats.tightenings > 0) { /* auto's cycling at a floor (engine/periodic.h) */
    mo_json_set_int(p, "tightened", d->stats.tightenings);
    mo_json_set_num(p, "rtol_used", mo_data_rtol(d));
    mo_json_set_num(p, "atol_used", mo_data_atol(d));
  }
  mo_json_set_num(p, "cycle_equivalents", m->period > 0.0 ? d->stats.integrated_s / m->period : NAN);
  mo_json_set_int(p, "recorded_cycles", d->stats.recorded_cycles);
  mo_json_put(p, "recorded_ahead", json_boolean(d->stats.recorded_ahead));
  mo_json_set_int(p, "replays", d->stats.replays);
  mo_json_set_int(p, "threaded_analysis_passes", d->stats.threaded_passes);
  return p;
}

/* The integrator's settings and counters. */
static json_t *method_choice_json(const mo_model *m) {
  json_t *ch = json_object();
  mo_json_set_str(ch, "setting", "auto");
  mo_json_set_str(ch, "chosen", mo_method_name(m->set.method));
  mo_json_set_num(ch, "dominant_eigenvalue_1_per_s", m->set.method_lambda);
  mo_json_set_num(ch, "explicit_stability_steps_per_period", m->set.method_nstab);
  mo_json_set_num(ch, "predicted_cycles", m->set.method_cycles);
  mo_json_set_str(ch, "reason", m->set.method_why);
  if (m->set.method_failed >= 0) { /* engine/fallback.h: the choice failed, the fallback ran */
    mo_json_set_str(ch, "chosen", mo_method_name(m->set.method_failed));
    mo_json_set_str(ch, "failure", m->set.method_failure);
    mo_json_set_str(ch, "fallback", mo_method_name(m->set.method));
  }
  return ch;
}

/* The recorded cycle's largest growing stretch (engine/growth.h). */
static json_t *growth_json(const mo_model *m, const mo_growth *g) {
  json_t *gj = json_object();
  mo_json_put(gj, "computed", json_boolean(g->computed));
  if (!g->computed) {
    mo_json_set_str(gj, "why_not", mo_growth_why_not(m));
    return gj;
  }
  mo_json_set_str(gj, "kind", g->local ? "episodes" : "stretch");
  mo_json_set_num(gj, "efolds", g->efolds);
  mo_json_set_int(gj, "efolds_max", MO_GROWTH_EFOLDS_MAX);
  if (g->twin_a >= 0) {
    json_t *tw = json_array();
    mo_json_push(tw, json_string(m->act[m->dyn_act[g->twin_a]].id));
    mo_json_push(tw, json_string(m->act[m->dyn_act[g->twin_b]].id));
    mo_json_put(gj, "twins", tw);
  }
  mo_json_set_num(gj, "from_s", g->from);
  mo_json_set_num(gj, "to_s", g->to);
  mo_json_set_num(gj, "rate_max_1_per_s", g->rate_max);
  mo_json_set_int(gj, "eigenvalue_solves", g->solves);
  if (g->eig_failures) mo_json_set_int(gj, "eigenvalue_failures", g->eig_failures);
  if (g->gershgorin) mo_json_set_int(gj, "gershgorin_bounds", g->gershgorin);
  return gj;
}

static json_t *solver_json(const mo_model *m, const mo_data *d) {
  json_t *sv = json_object();
  mo_json_set_str(sv, "method", m->ndyn > 0 ? mo_method_name(m->set.method) : "quasi-static");
  /* tolerances are reported even for quasi-static scenes (no integrator ran) */
  mo_json_set_num(sv, "rtol", m->set.rtol);
  mo_json_set_num(sv, "atol", m->set.atol);
  if (m->ndyn > 0) {
    if (!mo_method_adaptive(m->set.method)) mo_json_set_num(sv, "step_s", m->set.fixed_step);
    mo_json_set_str(sv, "linear_solver", mo_linsol_name(m->set.linsol));
  }
  mo_json_set_int(sv, "ode_size", m->ndyn);
  if (m->set.method_auto) mo_json_put(sv, "method_choice", method_choice_json(m));
  mo_json_set_int(sv, "steps", d->stats.steps);
  mo_json_set_int(sv, "cycle_steps", d->stats.cycle_steps);
  mo_json_set_int(sv, "rhs_evals", d->stats.rhs_evals);
  mo_json_set_int(sv, "jac_evals", d->stats.jac_evals);
  mo_json_set_int(sv, "err_test_fails", d->stats.err_fails);
  mo_json_set_int(sv, "nonlinear_iters", d->stats.nl_iters);
  mo_json_set_int(sv, "restarts", d->stats.restarts);
  mo_json_put(sv, "corner_stop", json_boolean(m->set.corner_stop));
  mo_json_put(sv, "corner_reinit", json_boolean(m->set.corner_reinit));
  if (m->ndyn > 0) mo_json_put(sv, "unstable_growth", growth_json(m, &d->growth));
  mo_json_set_num(sv, "wall_s", d->stats.wall_s);
  return sv;
}

/* One snap-through of the recorded cycle. */
static json_t *snap_json(const mo_snap *x) {
  json_t *js = json_object();
  mo_json_set_num(js, "t_s", x->t);
  if (x->dynamic) mo_json_set_num(js, "t_end_s", x->t_end);
  mo_json_set_str(js, "direction", x->dir > 0 ? "inflation" : "deflation");
  mo_json_set_str(js, "kind", x->dynamic ? "dynamic" : "quasi-static");
  mo_json_set_int(js, "from_branch", x->from);
  mo_json_set_int(js, "to_branch", x->to);
  mo_json_set_num(js, "v_before_m3", x->v_before);
  mo_json_set_num(js, "v_after_m3", x->v_after);
  if (!x->dynamic) mo_json_set_num(js, "p_Pa", x->p);
  return js;
}

/* One actuator's metrics, with an empty "snaps" array that *snaps is set to. */
static json_t *actuator_json(const mo_model *m, int a, const mo_act_metrics *am, json_t **snaps) {
  const mo_actuator *A = &m->act[a];
  json_t *ja = json_object();
  mo_json_set_str(ja, "id", A->id);
  mo_json_set_str(ja, "curve", A->curve->name);
  mo_json_set_str(ja, "kind", A->kind == MO_ACT_PRESSURE ? "pressure-controlled" : "dynamic");
  if (A->kind == MO_ACT_PRESSURE) mo_json_set_str(ja, "source", m->src_id[A->src]);
  mo_json_set_num(ja, "stroke", am->stroke);
  mo_json_set_num(ja, "stroke_volume_m3", am->stroke_volume);
  mo_json_set_num(ja, "volume_min_m3", am->v_min);
  mo_json_set_num(ja, "volume_max_m3", am->v_max);
  mo_json_set_num(ja, "pressure_min_Pa", am->p_min);
  mo_json_set_num(ja, "pressure_max_Pa", am->p_max);
  mo_json_set_num(ja, "kappa_min_1_per_m", am->kappa_min);
  mo_json_set_num(ja, "kappa_max_1_per_m", am->kappa_max);
  mo_json_set_num(ja, "t_mid_rise_s", am->t_rise);
  mo_json_set_num(ja, "t_mid_fall_s", am->t_fall);
  *snaps = json_array();
  mo_json_put(ja, "snaps", *snaps);
  return ja;
}

/* Every actuator with its snaps in the order they were recorded: one pass
 * over the snaps of all actuators, so the cost is linear in both counts. */
static json_t *actuators_json(const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  json_t *acts = json_array();
  json_t **snaps = malloc((size_t)(m->nact > 0 ? m->nact : 1) * sizeof *snaps);
  if (!acts || !snaps) {
    free(snaps);
    json_decref(acts);
    return NULL;
  }
  for (int a = 0; a < m->nact; ++a) mo_json_push(acts, actuator_json(m, a, &mt->act[a], &snaps[a]));
  for (int s = 0; s < d->nsnap; ++s) {
    const mo_snap *x = &d->snaps[s];
    if (x->act >= 0 && x->act < m->nact) mo_json_push(snaps[x->act], snap_json(x));
  }
  free(snaps);
  return acts;
}

static json_t *restrictors_json(const mo_model *m, const mo_metrics *mt) {
  json_t *rs = json_array();
  for (int e = 0; e < m->nedge; ++e) {
    json_t *jr = json_object();
    mo_json_set_str(jr, "id", m->edge[e].id);
    mo_json_set_str(jr, "law", mo_law_name(m->edge[e].law.law));
    mo_json_set_num(jr, "reynolds_max", mt->re_max[e]);
    mo_json_push(rs, jr);
  }
  return rs;
}

/* The two-segment cilium's swept area and flow. */
static json_t *cilium_json(const mo_model *m, const mo_metrics *mt) {
  json_t *c = json_object();
  mo_json_set_num(c, "swept_area_m2", mt->area);
  mo_json_set_num(c, "swept_area_signed_m2", mt->area_signed);
  mo_json_set_num(c, "swept_area_mm2", mt->area * 1e6);
  mo_json_set_num(c, "net_flow_speed_m_s", mt->flow_speed);
  mo_json_set_num(c, "analysis_error_estimate", mt->area_error);
  mo_json_set_int(c, "analysis_refinements", mt->refinements);
  mo_json_set_num(c, "sample_dv", mt->sample_dv);
  mo_json_set_num(c, "channel_height_m", m->cilium.channel_height);
  return c;
}

/* The array's metachronal wave, and its actuators' strokes and timings in array order. */
static json_t *metachrony_json(const mo_model *m, const mo_metrics *mt) {
  json_t *c = json_object();
  mo_json_set_num(c, "delay_inflation_s", mt->delay_inflation);
  mo_json_set_num(c, "delay_deflation_s", mt->delay_deflation);
  mo_json_set_num(c, "wave_speed_inflation_m_s", mt->speed_inflation);
  mo_json_set_num(c, "wave_speed_deflation_m_s", mt->speed_deflation);
  mo_json_set_num(c, "phase_inflation_rad", mt->phase_inflation);
  mo_json_set_num(c, "phase_deflation_rad", mt->phase_deflation);
  mo_json_set_num(c, "spacing_m", m->array.spacing);
  json_t *st = json_array(), *ids = json_array(), *tr = json_array(), *tf = json_array(), *dr = json_array();
  for (int i = 0; i < m->array.n; ++i) {
    int a = m->array.act[i];
    mo_json_push(st, mo_json_num(mt->act[a].stroke));
    mo_json_push(ids, json_string(m->act[a].id));
    mo_json_push(tr, mo_json_num(mt->act[a].t_rise));
    mo_json_push(tf, mo_json_num(mt->act[a].t_fall));
    mo_json_push(dr, mo_json_num(mt->act[a].drop_max));
  }
  mo_json_put(c, "actuators", ids);
  mo_json_put(c, "stroke", st);
  mo_json_put(c, "t_mid_rise_s", tr);
  mo_json_put(c, "t_mid_fall_s", tf);
  mo_json_put(c, "tip_drop_max_m", dr);
  return c;
}

static json_t *mass_balance_json(const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  json_t *mb = json_object();
  mo_json_set_num(mb, "supplied", d->stats.supplied);
  mo_json_set_num(mb, "stored", d->stats.stored);
  mo_json_set_num(mb, "relative_error", mt->mass_balance_error);
  mo_json_set_str(mb, "unit", m->set.model_level == 3 ? "kg" : "m3");
  return mb;
}

/* The run as a whole: scene, period, convergence. */
static void run_fields(json_t *o, const mo_model *m, const mo_data *d) {
  mo_json_set_str(o, "scene", m->name);
  mo_json_set_str(o, "file", m->file);
  mo_json_set_int(o, "model_level", m->set.model_level);
  mo_json_set_num(o, "period_s", m->period);
  mo_json_set_num(o, "drive_period_s", m->drive_period);
  mo_json_set_int(o, "subharmonic", m->period_multiple > 1 ? m->period_multiple : d->stats.subharmonic > 1 ? d->stats.subharmonic : 1);
  mo_json_set_int(o, "cycles_simulated", d->stats.cycles);
  mo_json_put(o, "converged", json_boolean(d->stats.converged));
  mo_json_set_num(o, "periodic_residual", d->stats.residual);
  mo_json_set_num(o, "periodic_tol", m->set.periodic_tol);
}

json_t *mo_summary_json(const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  json_t *o = json_object();
  if (!o) return NULL;
  run_fields(o, m, d);
  mo_json_put(o, "periodic", periodic_json(m, d));
  mo_json_put(o, "solver", solver_json(m, d));
  mo_json_put(o, "actuators", actuators_json(m, d, mt));
  mo_json_put(o, "restrictors", restrictors_json(m, mt));
  if (mt->has_cilium) mo_json_put(o, "cilium", cilium_json(m, mt));
  if (mt->has_array) mo_json_put(o, "metachrony", metachrony_json(m, mt));
  if (mt->has_carpet) mo_json_put(o, "carpet", carpet_json(m, &mt->carpet));
  if (d->stats.mass_balance_ok) mo_json_put(o, "mass_balance", mass_balance_json(m, d, mt));
  mo_json_put(o, "warnings", mo_warnings_json(&mt->warn));
  return o;
}

json_t *mo_warnings_json(const mo_warnings *L) {
  json_t *w = json_array();
  for (int i = 0; w && i < L->n; ++i) {
    json_t *o = json_object();
    mo_json_set_str(o, "code", mo_check_code(L->w[i].check));
    mo_json_set_str(o, "element", L->w[i].element);
    mo_json_set_str(o, "message", L->w[i].msg);
    mo_json_set_str(o, "hint", mo_check_hint(L->w[i].check));
    mo_json_push(w, o);
  }
  return w;
}

char *mo_json_text(const json_t *v) { return mo_json_dump(v, JSON_INDENT(2) | JSON_REAL_PRECISION(12), 1); }

int mo_write_json(const char *path, const json_t *v, long since, mo_error *err) {
  char *text = mo_json_failures() == since ? mo_json_text(v) : NULL;
  if (!text) return mo_fail(err, MO_ENOMEM, "out of memory");
  int st = mo_write_file(path, text, strlen(text), err);
  free(text);
  return st;
}
