/* run/fidelity.c: the model-fidelity ladder and "model": "auto" from cheap
 * indicators (see run/fidelity.h for the indicators and the rule). */
#include "run/fidelity.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis.h"
#include "analysis/metric.h"
#include "base/jsonpath.h"
#include "engine/fallback.h"
#include "engine/model.h"
#include "engine/sim.h"
#include "engine/system.h"
#include "physics/restrictor.h"
#include "report/summary.h"

static void headline(const mo_model *m, const mo_data *d, const mo_metrics *mt, mo_level_result *L) {
  int ids[4], n = 0;
  if (mt->has_cilium) ids[n++] = MO_METRIC_swept_area_m2;
  if (mt->has_array) {
    ids[n++] = MO_METRIC_phase_inflation_rad;
    ids[n++] = MO_METRIC_phase_deflation_rad;
    ids[n++] = MO_METRIC_stroke_ratio;
  }
  L->nmetric = 0;
  for (int i = 0; i < n; ++i) {
    snprintf(L->metric_name[L->nmetric], sizeof L->metric_name[0], "%s", mo_metric_name(ids[i]));
    L->metric[L->nmetric++] = mo_metric_get(ids[i], m, d, mt);
  }
  for (int a = 0; n == 0 && a < m->nact && L->nmetric < MO_FID_METRICS; ++a) {
    snprintf(L->metric_name[L->nmetric], sizeof L->metric_name[0], "stroke_volume_%s", m->act[a].id);
    L->metric[L->nmetric++] = mt->act[a].stroke_volume;
  }
}

double mo_fidelity_diff(const mo_level_result *a, const mo_level_result *b) {
  double worst = 0.0;
  for (int k = 0; k < a->nmetric && k < b->nmetric; ++k) {
    double x = a->metric[k], y = b->metric[k];
    if (!isfinite(x) || !isfinite(y)) {
      if (isfinite(x) != isfinite(y)) return INFINITY;
      continue;
    }
    double den = fmax(fabs(x), fabs(y));
    double r = den > 0.0 ? fabs(x - y) / den : 0.0;
    if (r > worst) worst = r;
  }
  return worst;
}

/* One level's simulation, kept while its indicators are read. */
typedef struct level_run {
  mo_model *m;
  mo_data *d;
  mo_metrics *mt;
} level_run;

static void level_run_free(level_run *r) {
  mo_metrics_free(r->mt);
  mo_data_free(r->d);
  mo_model_free(r->m);
  memset(r, 0, sizeof *r);
}

static void level_fill(const level_run *r, mo_level_result *L) {
  L->ok = 1;
  L->wall_s = r->d->stats.wall_s;
  L->steps = r->d->stats.steps;
  L->cycles = r->d->stats.cycles;
  headline(r->m, r->d, r->mt, L);
  L->nedge = r->m->nedge < 32 ? r->m->nedge : 32;
  for (int e = 0; e < L->nedge; ++e) {
    snprintf(L->edge_id[e], sizeof L->edge_id[0], "%s", r->m->edge[e].id);
    L->re_max[e] = r->mt->re_max[e];
  }
}

/*
 * Simulate spec at level lv into L and r (like: the data whose settings the
 * run takes, mo_data_take_settings, or NULL; rows: the
 * timeseries rows too).  A level that cannot be built or run for the scene
 * is reported in L (not ok) and returns MO_OK; running out of memory or an
 * interruption is returned.
 */
static int level_simulate(const mo_spec *spec, int lv, const mo_data *like, int rows, mo_level_result *L,
                          level_run *r, mo_error *err) {
  memset(L, 0, sizeof *L);
  memset(r, 0, sizeof *r);
  L->level = lv;
  mo_error e2;
  int st = mo_model_build(spec, lv, &r->m, &e2);
  if (st == MO_OK) st = mo_data_make(r->m, &r->d, &e2);
  if (st == MO_OK && like) mo_data_take_settings(r->d, like);
  if (st == MO_OK) st = mo_simulate_or_fall_back(spec, &r->m, &r->d, &e2); /* "method": "auto" falls back as in a run */
  if (st == MO_OK) st = mo_metrics_compute_rows(r->m, r->d, rows, &r->mt, &e2);
  if (st == MO_OK) {
    level_fill(r, L);
    return MO_OK;
  }
  level_run_free(r);
  if (st == MO_ENOMEM || st == MO_EINTERRUPTED) return mo_fail(err, st, "%s", e2.msg);
  snprintf(L->msg, sizeof L->msg, "%s", e2.msg);
  return MO_OK;
}

int mo_fidelity_run(const mo_spec *spec, double tol, mo_fidelity *out, mo_error *err) {
  memset(out, 0, sizeof *out);
  out->tol = tol;
  for (int lv = 0; lv < MO_LEVEL_COUNT; ++lv) {
    level_run r;
    int st = level_simulate(spec, lv, NULL, 0, &out->lv[lv], &r, err);
    level_run_free(&r);
    if (st != MO_OK) return st;
  }
  /* the cheapest level that agrees with every more detailed one */
  out->chosen = 3;
  double d23 = out->lv[2].ok && out->lv[3].ok ? mo_fidelity_diff(&out->lv[2], &out->lv[3]) : NAN;
  snprintf(out->why, sizeof out->why,
           "level 3, the most detailed: every cheaper level differs from a more detailed one by more than %.3g "
           "(level 2 from level 3 by %.3g)",
           tol, d23);
  for (int lv = 0; lv < 3; ++lv) {
    if (!out->lv[lv].ok) continue;
    double worst = -1.0;
    int worst_k = -1, ok = 1;
    for (int k = lv + 1; k < 4; ++k) {
      if (!out->lv[k].ok) continue;
      double dd = mo_fidelity_diff(&out->lv[lv], &out->lv[k]);
      if (dd > worst) {
        worst = dd;
        worst_k = k;
      }
      if (!(dd <= tol)) ok = 0;
    }
    if (ok) {
      out->chosen = lv;
      if (worst_k >= 0)
        snprintf(out->why, sizeof out->why,
                 "level %d is the cheapest whose headline metrics agree with every more detailed level within %.3g "
                 "(largest difference %.3g, from level %d)",
                 lv, tol, worst, worst_k);
      else
        snprintf(out->why, sizeof out->why, "level %d: no more detailed level could be built", lv);
      break;
    }
  }
  return MO_OK;
}

static const char *const level_names[MO_LEVEL_COUNT] = {
#define MO_LEVEL_NAME(level, name, adds) name,
    MO_FIDELITY_LEVELS(MO_LEVEL_NAME)
#undef MO_LEVEL_NAME
};

const char *mo_fidelity_level_name(int level) { return level >= 0 && level < MO_LEVEL_COUNT ? level_names[level] : "?"; }

/* ---- "model": "auto" -------------------------------------------------------- */

static const char *const indicator_names[] = {
#define MO_FID_IND_NAME(name, level, what) #name,
    MO_FID_INDICATORS(MO_FID_IND_NAME)
#undef MO_FID_IND_NAME
};

const char *mo_fid_indicator_name(int i) { return i >= 0 && i < 3 ? indicator_names[i] : "?"; }

/* The spec at screening accuracy (a shallow copy: only its settings differ). */
static mo_spec screen_spec(const mo_spec *spec, double tol) {
  mo_spec s = *spec;
  double rtol = tol * MO_FID_SCREEN_RTOL;
  if (spec->sim.rtol > rtol) rtol = spec->sim.rtol;
  if (spec->sim.atol > 0.0 && spec->sim.rtol > 0.0) s.sim.atol = spec->sim.atol * rtol / spec->sim.rtol;
  s.sim.rtol = rtol;
  s.sim.periodic_tol = fmax(spec->sim.periodic_tol, tol * MO_FID_SCREEN_PTOL);
  return s;
}

/* The friction factor of a fixed-friction law at Re (NaN: none). */
static double law_friction(const mo_flow_law *law, const mo_fluid *fluid, double Re) {
  if (law->law == MO_LAW_LAMINAR) return Re > 0.0 ? 64.0 / Re : NAN;
  if (law->law == MO_LAW_DARCY) return fluid->friction_factor;
  return NAN;
}

/* Regime indicator of each fixed-friction restrictor of the level-1 run. */
static void regime_indicators(const level_run *r, mo_fid_auto *A) {
  A->nedge = 0;
  for (int e = 0; e < r->m->nedge && A->nedge < MO_FID_MAX_LIST; ++e) {
    const mo_edge *ed = &r->m->edge[e];
    mo_fid_edge *x = &A->edge[A->nedge++];
    snprintf(x->id, sizeof x->id, "%s", ed->id);
    x->law = mo_law_name(ed->law.law);
    x->re_max = r->mt->re_max[e];
    x->re_valid = mo_law_re_max(ed->law.law);
    double f = law_friction(&ed->law, &r->m->fluid, x->re_max);
    x->ratio = mo_law_fixed_friction(ed->law.law) && isfinite(f) && f > 0.0 ? mo_regime_friction(x->re_max) / f : 1.0;
    x->predicted = fabs(x->ratio - 1.0) * A->qs_change;
  }
}

/* Gas indicator of each dynamic actuator of the level-1 run. */
static void gas_indicators(const level_run *r, mo_fid_auto *A) {
  A->ngas = 0;
  for (int i = 0; i < r->m->ndyn && A->ngas < MO_FID_MAX_LIST; ++i) {
    int a = r->m->dyn_act[i];
    const mo_act_metrics *am = &r->mt->act[a];
    mo_fid_gas *g = &A->gas[A->ngas++];
    snprintf(g->id, sizeof g->id, "%s", r->m->act[a].id);
    g->gas_volume = r->m->act[a].V0 + am->v_max;
    g->swing = am->p_max - am->p_min;
    g->p_abs = MO_P_ATM + am->p_min;
    g->stroke = am->stroke_volume;
    g->ratio = g->stroke > 0.0 && g->p_abs > 0.0 ? g->gas_volume * g->swing / (g->p_abs * g->stroke) : 0.0;
    g->predicted = g->ratio * A->qs_change;
  }
}

/* The three indicators from level 0 and the screened level 1; the candidate. */
static void indicate(const level_run *r1, mo_fid_auto *A) {
  const mo_level_result *L0 = &A->lv[0], *L1 = &A->lv[1];
  A->qs_change = L0->ok ? mo_fidelity_diff(L0, L1) : INFINITY;
  regime_indicators(r1, A);
  gas_indicators(r1, A);
  A->predicted[0] = A->qs_change;
  A->predicted[1] = A->predicted[2] = 0.0;
  for (int e = 0; e < A->nedge; ++e) A->predicted[1] = fmax(A->predicted[1], A->edge[e].predicted);
  for (int g = 0; g < A->ngas; ++g) A->predicted[2] = fmax(A->predicted[2], A->gas[g].predicted);
  A->candidate = 0;
  for (int i = 0; i < 3; ++i) {
    A->fires[i] = A->predicted[i] > A->tol;
    if (A->fires[i]) A->candidate = i + 1;
  }
}

/* Run level lv for the choice: at full accuracy it may become the result. */
static int auto_run(const mo_spec *spec, int lv, int full, int rows, const mo_data *like, mo_fid_auto *A,
                    level_run *r, mo_error *err) {
  mo_spec screened = screen_spec(spec, A->tol);
  int st = level_simulate(full ? spec : &screened, lv, full ? like : NULL, full && rows, &A->lv[lv], r, err);
  if (st != MO_OK) return st;
  A->runs++;
  if (A->lv[lv].ok) {
    A->accuracy[lv] = full ? 2 : 1;
    A->sim_wall_s += A->lv[lv].wall_s;
  }
  return MO_OK;
}

/* The ladder's rule on the levels run: the cheapest agreeing with every more detailed one. */
static int confirm(mo_fid_auto *A) {
  int top = -1;
  for (int lv = MO_LEVEL_COUNT - 1; lv >= 0 && top < 0; --lv)
    if (A->accuracy[lv]) top = lv;
  for (int lv = 0; lv < top; ++lv) {
    if (!A->accuracy[lv]) continue;
    double worst = 0.0;
    int worst_k = top, ok = 1;
    for (int k = lv + 1; k <= top; ++k) {
      if (!A->accuracy[k]) continue;
      double dd = mo_fidelity_diff(&A->lv[lv], &A->lv[k]);
      if (!(dd <= A->tol)) ok = 0;
      if (dd > worst) worst = dd, worst_k = k;
    }
    if (ok) {
      snprintf(A->why, sizeof A->why,
               "level %d agrees with every more detailed level run within %.3g (largest difference %.3g, from level "
               "%d)%s",
               lv, A->tol, worst, worst_k, lv < A->candidate ? "; the indicators' candidate was not confirmed" : "");
      return lv;
    }
  }
  return top;
}

static void why_confirmed(mo_fid_auto *A) {
  int below = -1;
  for (int lv = A->chosen - 1; lv >= 0 && below < 0; --lv)
    if (A->accuracy[lv]) below = lv;
  snprintf(A->why, sizeof A->why,
           "level %d: the %s indicator fired (predicted change %.3g > %.3g) and the level confirms it: it differs "
           "from level %d by %.3g",
           A->chosen, mo_fid_indicator_name(A->chosen - 1), A->predicted[A->chosen - 1], A->tol, below,
           below >= 0 ? mo_fidelity_diff(&A->lv[below], &A->lv[A->chosen]) : NAN);
}

static void keep_run(level_run *r, mo_fid_keep *keep) {
  if (keep) {
    keep->model = r->m;
    keep->data = r->d;
    keep->metrics = r->mt;
    memset(r, 0, sizeof *r);
  }
  level_run_free(r);
}

/* No dynamic actuator: no restrictor carries flow and every level is one model. */
static int auto_static(const mo_spec *spec, const mo_data *like, mo_fid_auto *A, mo_fid_keep *keep, mo_error *err) {
  level_run r;
  int lv = 0, st = auto_run(spec, 0, 1, 1, like, A, &r, err);
  if (st == MO_OK && !A->lv[0].ok) st = auto_run(spec, lv = 1, 1, 1, like, A, &r, err);
  if (st != MO_OK) return st;
  A->chosen = lv;
  snprintf(A->why, sizeof A->why,
           "level %d: no actuator is dynamic, so no restrictor carries flow and every level is the same model", lv);
  keep_run(&r, keep);
  return MO_OK;
}

/* Dynamic actuators at level 1 (from the caller's level-1 model if given). */
static int count_dynamic(const mo_spec *spec, const mo_model *m1, int *ndyn, mo_error *err) {
  if (m1 && mo_model_level(m1) == 1) {
    *ndyn = m1->ndyn;
    return MO_OK;
  }
  mo_model *m = NULL;
  int st = mo_model_build(spec, 1, &m, err);
  if (st == MO_OK) *ndyn = m->ndyn;
  mo_model_free(m);
  return st;
}

int mo_fidelity_auto(const mo_spec *spec, const mo_model *m1, double tol, const mo_data *like, mo_fid_auto *A,
                     mo_fid_keep *keep, mo_error *err) {
  memset(A, 0, sizeof *A);
  if (keep) memset(keep, 0, sizeof *keep);
  A->tol = tol;
  A->qs_change = NAN;
  int st = count_dynamic(spec, m1, &A->ndyn, err);
  if (st != MO_OK) return st;
  if (A->ndyn == 0) return auto_static(spec, like, A, keep, err);
  level_run r0, r1, rc;
  memset(&rc, 0, sizeof rc);
  if ((st = auto_run(spec, 0, 1, 0, like, A, &r0, err)) != MO_OK) return st;
  if ((st = auto_run(spec, 1, 0, 0, NULL, A, &r1, err)) != MO_OK || !A->lv[1].ok) {
    level_run_free(&r0);
    return st != MO_OK ? st : mo_fail(err, MO_ESOLVER, "model \"auto\": level 1 failed: %s", A->lv[1].msg);
  }
  indicate(&r1, A);
  level_run_free(&r1);
  int c = A->candidate;
  /* confirm: the candidate at full accuracy against the levels run below it */
  if (c >= 1) st = auto_run(spec, c, 1, 1, like, A, &rc, err);
  if (st != MO_OK) {
    level_run_free(&r0);
    level_run_free(&rc);
    return st;
  }
  A->chosen = c >= 1 ? confirm(A) : 0;
  if (c == 0)
    snprintf(A->why, sizeof A->why, "level 0: no indicator fired (the quasi-static run changes the metrics by %.3g <= %.3g)",
             A->qs_change, tol);
  else if (A->chosen == c)
    why_confirmed(A);
  if (A->chosen == 0) { /* level 0 ran without the timeseries rows */
    level_run_free(&rc);
    mo_metrics_free(r0.mt);
    r0.mt = NULL;
    if (keep && (st = mo_metrics_compute_rows(r0.m, r0.d, 1, &r0.mt, err)) != MO_OK) {
      level_run_free(&r0);
      return st;
    }
    keep_run(&r0, keep);
    return MO_OK;
  }
  level_run_free(&r0);
  if (A->accuracy[A->chosen] == 2) {
    keep_run(&rc, keep);
    return MO_OK;
  }
  level_run_free(&rc); /* rejected candidate: the chosen level ran only at screening accuracy */
  level_run rf;
  if ((st = auto_run(spec, A->chosen, 1, 1, like, A, &rf, err)) != MO_OK) return st;
  keep_run(&rf, keep);
  return MO_OK;
}

/* ---- the choice as JSON ------------------------------------------------------ */

void mo_level_json_add(const mo_level_result *L, json_t *j) {
  mo_json_put(j, "cycles", json_integer(L->cycles));
  mo_json_put(j, "steps", json_integer(L->steps));
  mo_json_put(j, "wall_s", json_real(L->wall_s));
  json_t *mm = json_object();
  for (int k = 0; k < L->nmetric; ++k) mo_json_put(mm, L->metric_name[k], mo_json_num(L->metric[k]));
  mo_json_put(j, "metrics", mm);
}

static json_t *auto_levels_json(const mo_fid_auto *A) {
  json_t *ls = json_array();
  for (int lv = 0; lv < MO_LEVEL_COUNT; ++lv) {
    if (!A->accuracy[lv]) continue;
    const mo_level_result *L = &A->lv[lv];
    json_t *j = json_object();
    mo_json_put(j, "level", json_integer(lv));
    mo_json_put(j, "accuracy", json_string(A->accuracy[lv] == 2 ? "full" : "screening"));
    mo_level_json_add(L, j);
    mo_json_push(ls, j);
  }
  return ls;
}

static json_t *indicator_json(const mo_fid_auto *A, int i) {
  json_t *j = json_object();
  mo_json_put(j, "fires", json_boolean(A->fires[i]));
  mo_json_put(j, "predicted_change", mo_json_num(A->predicted[i]));
  if (i == 1) {
    json_t *es = json_array();
    for (int e = 0; e < A->nedge; ++e) {
      const mo_fid_edge *x = &A->edge[e];
      json_t *o = json_object();
      mo_json_put(o, "id", json_string(x->id));
      mo_json_put(o, "law", json_string(x->law));
      mo_json_put(o, "reynolds_max", mo_json_num(x->re_max));
      mo_json_put(o, "law_valid_up_to_re", mo_json_num(x->re_valid));
      mo_json_put(o, "friction_ratio", mo_json_num(x->ratio));
      mo_json_put(o, "predicted_change", mo_json_num(x->predicted));
      mo_json_push(es, o);
    }
    mo_json_put(j, "restrictors", es);
  }
  if (i == 2) {
    json_t *gs = json_array();
    for (int g = 0; g < A->ngas; ++g) {
      const mo_fid_gas *x = &A->gas[g];
      json_t *o = json_object();
      mo_json_put(o, "id", json_string(x->id));
      mo_json_put(o, "gas_volume_m3", mo_json_num(x->gas_volume));
      mo_json_put(o, "pressure_swing_Pa", mo_json_num(x->swing));
      mo_json_put(o, "p_abs_min_Pa", mo_json_num(x->p_abs));
      mo_json_put(o, "stroke_volume_m3", mo_json_num(x->stroke));
      mo_json_put(o, "compliance_ratio", mo_json_num(x->ratio));
      mo_json_put(o, "predicted_change", mo_json_num(x->predicted));
      mo_json_push(gs, o);
    }
    mo_json_put(j, "actuators", gs);
  }
  return j;
}

json_t *mo_fid_auto_json(const mo_fid_auto *A) {
  json_t *o = json_object();
  mo_json_put(o, "setting", json_string("auto"));
  mo_json_put(o, "chosen_level", json_integer(A->chosen));
  mo_json_put(o, "reason", json_string(A->why));
  mo_json_put(o, "tolerance", json_real(A->tol));
  mo_json_put(o, "dynamic_actuators", json_integer(A->ndyn));
  mo_json_put(o, "candidate_level", json_integer(A->candidate));
  json_t *ind = json_object();
  if (A->ndyn > 0)
    for (int i = 0; i < 3; ++i) mo_json_put(ind, mo_fid_indicator_name(i), indicator_json(A, i));
  mo_json_put(o, "indicators", ind);
  mo_json_put(o, "levels_run", auto_levels_json(A));
  mo_json_put(o, "simulations", json_integer(A->runs));
  mo_json_put(o, "solver_wall_s", json_real(A->sim_wall_s));
  return o;
}
