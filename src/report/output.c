/* output.c: summary.json and timeseries.csv (see report/output.h). */
#include "report/output.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/fsutil.h"
#include "physics/kinematics.h"
#include "engine/steppers/method.h"

json_t *mo_json_num(double x) { return isfinite(x) ? json_real(x) : json_null(); }

static void setn(json_t *o, const char *k, double x) { json_object_set_new(o, k, mo_json_num(x)); }
static void seti(json_t *o, const char *k, long x) { json_object_set_new(o, k, json_integer(x)); }
static void sets(json_t *o, const char *k, const char *s) { json_object_set_new(o, k, json_string(s)); }

json_t *mo_summary_json(const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  json_t *o = json_object();
  if (!o) return NULL;
  sets(o, "scene", m->name);
  sets(o, "file", m->file);
  seti(o, "model_level", m->set.model_level);
  setn(o, "period_s", m->period);
  seti(o, "cycles_simulated", d->stats.cycles);
  json_object_set_new(o, "converged", json_boolean(d->stats.converged));
  setn(o, "periodic_residual", d->stats.residual);
  setn(o, "periodic_tol", m->set.periodic_tol);

  json_t *sv = json_object();
  sets(sv, "method", m->ndyn > 0 ? mo_method_name(m->set.method) : "quasi-static");
  /* tolerances are reported even for quasi-static scenes (no integrator ran) */
  setn(sv, "rtol", m->set.rtol);
  setn(sv, "atol", m->set.atol);
  if (m->ndyn > 0) {
    if (!mo_method_adaptive(m->set.method)) setn(sv, "step_s", m->set.fixed_step);
    sets(sv, "linear_solver", m->set.use_band ? "band" : "dense");
  }
  seti(sv, "ode_size", m->ndyn);
  seti(sv, "steps", d->stats.steps);
  seti(sv, "cycle_steps", d->stats.cycle_steps);
  seti(sv, "rhs_evals", d->stats.rhs_evals);
  seti(sv, "jac_evals", d->stats.jac_evals);
  seti(sv, "err_test_fails", d->stats.err_fails);
  seti(sv, "nonlinear_iters", d->stats.nl_iters);
  seti(sv, "restarts", d->stats.restarts);
  json_object_set_new(sv, "corner_stop", json_boolean(m->set.corner_stop));
  json_object_set_new(sv, "corner_reinit", json_boolean(m->set.corner_reinit));
  setn(sv, "wall_s", d->stats.wall_s);
  json_object_set_new(o, "solver", sv);

  json_t *acts = json_array();
  for (int a = 0; a < m->nact; ++a) {
    const mo_actuator *A = &m->act[a];
    const mo_act_metrics *am = &mt->act[a];
    json_t *ja = json_object();
    sets(ja, "id", A->id);
    sets(ja, "curve", A->curve->name);
    sets(ja, "kind", A->kind == MO_ACT_PRESSURE ? "pressure-controlled" : "dynamic");
    if (A->kind == MO_ACT_PRESSURE) sets(ja, "source", m->src_id[A->src]);
    setn(ja, "stroke", am->stroke);
    setn(ja, "stroke_volume_m3", am->stroke_volume);
    setn(ja, "volume_min_m3", am->v_min);
    setn(ja, "volume_max_m3", am->v_max);
    setn(ja, "pressure_min_Pa", am->p_min);
    setn(ja, "pressure_max_Pa", am->p_max);
    setn(ja, "kappa_min_1_per_m", am->kappa_min);
    setn(ja, "kappa_max_1_per_m", am->kappa_max);
    setn(ja, "t_mid_rise_s", am->t_rise);
    setn(ja, "t_mid_fall_s", am->t_fall);
    json_t *sn = json_array();
    for (int s = 0; s < d->nsnap; ++s) {
      const mo_snap *x = &d->snaps[s];
      if (x->act != a) continue;
      json_t *js = json_object();
      setn(js, "t_s", x->t);
      if (x->dynamic) setn(js, "t_end_s", x->t_end);
      sets(js, "direction", x->dir > 0 ? "inflation" : "deflation");
      sets(js, "kind", x->dynamic ? "dynamic" : "quasi-static");
      seti(js, "from_branch", x->from);
      seti(js, "to_branch", x->to);
      setn(js, "v_before_m3", x->v_before);
      setn(js, "v_after_m3", x->v_after);
      if (!x->dynamic) setn(js, "p_Pa", x->p);
      json_array_append_new(sn, js);
    }
    json_object_set_new(ja, "snaps", sn);
    json_array_append_new(acts, ja);
  }
  json_object_set_new(o, "actuators", acts);

  json_t *rs = json_array();
  for (int e = 0; e < m->nedge; ++e) {
    json_t *jr = json_object();
    sets(jr, "id", m->edge[e].id);
    sets(jr, "law", mo_law_name(m->edge[e].law.law));
    setn(jr, "reynolds_max", mt->re_max[e]);
    json_array_append_new(rs, jr);
  }
  json_object_set_new(o, "restrictors", rs);

  if (mt->has_cilium) {
    json_t *c = json_object();
    setn(c, "swept_area_m2", mt->area);
    setn(c, "swept_area_signed_m2", mt->area_signed);
    setn(c, "swept_area_mm2", mt->area * 1e6);
    setn(c, "net_flow_speed_m_s", mt->flow_speed);
    setn(c, "channel_height_m", m->cilium.channel_height);
    json_object_set_new(o, "cilium", c);
  }
  if (mt->has_array) {
    json_t *c = json_object();
    setn(c, "delay_inflation_s", mt->delay_inflation);
    setn(c, "delay_deflation_s", mt->delay_deflation);
    setn(c, "wave_speed_inflation_m_s", mt->speed_inflation);
    setn(c, "wave_speed_deflation_m_s", mt->speed_deflation);
    setn(c, "phase_inflation_rad", mt->phase_inflation);
    setn(c, "phase_deflation_rad", mt->phase_deflation);
    setn(c, "spacing_m", m->array.spacing);
    json_t *st = json_array(), *ids = json_array(), *tr = json_array(), *tf = json_array(), *dr = json_array();
    for (int i = 0; i < m->array.n; ++i) {
      int a = m->array.act[i];
      json_array_append_new(st, mo_json_num(mt->act[a].stroke));
      json_array_append_new(ids, json_string(m->act[a].id));
      json_array_append_new(tr, mo_json_num(mt->act[a].t_rise));
      json_array_append_new(tf, mo_json_num(mt->act[a].t_fall));
      json_array_append_new(dr, mo_json_num(mt->act[a].drop_max));
    }
    json_object_set_new(c, "actuators", ids);
    json_object_set_new(c, "stroke", st);
    json_object_set_new(c, "t_mid_rise_s", tr);
    json_object_set_new(c, "t_mid_fall_s", tf);
    json_object_set_new(c, "tip_drop_max_m", dr);
    json_object_set_new(o, "metachrony", c);
  }
  if (d->stats.mass_balance_ok) {
    json_t *mb = json_object();
    setn(mb, "supplied", d->stats.supplied);
    setn(mb, "stored", d->stats.stored);
    setn(mb, "relative_error", mt->mass_balance_error);
    sets(mb, "unit", m->set.model_level == 3 ? "kg" : "m3");
    json_object_set_new(o, "mass_balance", mb);
  }
  json_t *w = json_array();
  for (int i = 0; i < mt->nwarn; ++i) json_array_append_new(w, json_string(mt->warn[i]));
  json_object_set_new(o, "warnings", w);
  return o;
}

int mo_write_json(const char *path, const json_t *v, mo_error *err) {
  char *text = json_dumps(v, JSON_INDENT(2) | JSON_REAL_PRECISION(12));
  if (!text) return mo_fail(err, MO_ENOMEM, "out of memory");
  size_t len = strlen(text);
  char *withnl = realloc(text, len + 2);
  if (!withnl) {
    free(text);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  withnl[len] = '\n';
  withnl[len + 1] = '\0';
  int st = mo_write_file(path, withnl, len + 1, err);
  free(withnl);
  return st;
}

int mo_write_timeseries(const char *path, const mo_model *m, mo_data *d, mo_error *err) {
  mo_afile f;
  int st = mo_afile_open(&f, path, err);
  if (st != MO_OK) return st;
  FILE *fp = f.fp;
  fprintf(fp, "t_s");
  for (int s = 0; s < m->nsrc; ++s) fprintf(fp, ",p_%s_Pa", m->src_id[s]);
  for (int a = 0; a < m->nact; ++a) fprintf(fp, ",v_%s_m3", m->act[a].id);
  for (int a = 0; a < m->nact; ++a) fprintf(fp, ",p_%s_Pa", m->act[a].id);
  for (int a = 0; a < m->nact; ++a) fprintf(fp, ",kappa_%s_1_per_m", m->act[a].id);
  if (m->cilium.nseg > 0) fprintf(fp, ",x_tip_m,y_tip_m");
  for (int i = 0; i < m->array.n; ++i) fprintf(fp, ",d_%s_m", m->act[m->array.act[i]].id);
  for (int e = 0; e < m->nedge; ++e) fprintf(fp, ",q_%s_m3_s", m->edge[e].id);
  fprintf(fp, "\n");
  const mo_trace *tr = &d->trace;
  double kbuf[256];
  double *kb = m->cilium.nseg <= 256 ? kbuf : malloc((size_t)m->cilium.nseg * sizeof *kb);
  if (!kb) {
    mo_afile_abort(&f);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  for (int i = 0; i < tr->n; ++i) {
    if (!(tr->flag[i] & MO_SAMPLE_OUTPUT)) continue;
    fprintf(fp, "%.10g", tr->t[i]);
    for (int s = 0; s < m->nsrc; ++s) fprintf(fp, ",%.10g", tr->ps[(size_t)i * m->nsrc + s]);
    for (int a = 0; a < m->nact; ++a) fprintf(fp, ",%.10g", tr->v[(size_t)i * m->nact + a]);
    for (int a = 0; a < m->nact; ++a) {
      double p;
      if (m->act[a].kind == MO_ACT_PRESSURE)
        p = tr->ps[(size_t)i * m->nsrc + m->act[a].src];
      else
        mo_curve_pressure(m->act[a].curve, d->acc_p[a], tr->v[(size_t)i * m->nact + a], &p, NULL);
      fprintf(fp, ",%.10g", p);
    }
    for (int a = 0; a < m->nact; ++a) fprintf(fp, ",%.10g", mo_trace_kappa(m, d, i, a));
    if (m->cilium.nseg > 0) {
      double x, y;
      mo_trace_tip(m, d, i, kb, &x, &y);
      fprintf(fp, ",%.10g,%.10g", x, y);
    }
    for (int j = 0; j < m->array.n; ++j) {
      int a = m->array.act[j];
      fprintf(fp, ",%.10g", mo_arc_drop(mo_trace_kappa(m, d, i, a), m->array.segment_length));
    }
    for (int e = 0; e < m->nedge; ++e) fprintf(fp, ",%.10g", mo_trace_flow(m, d, i, e));
    fprintf(fp, "\n");
  }
  if (kb != kbuf) free(kb);
  return mo_afile_commit(&f, err);
}
