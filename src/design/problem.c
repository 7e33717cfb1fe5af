/*
 * problem.c: design problems and their evaluation (see design/problem.h).
 */
#include "design/problem.h"

#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/sim.h"

#define PFAIL(P, path, key, ...) mo_loc_fail((P)->file, (P)->loc, err, MO_ESCENE, path, key, __VA_ARGS__)

/* ---- algorithms ---------------------------------------------------------------- */

typedef struct algo {
  const char *name;
  int id;
} algo;

static const algo algos[] = {
    {"LN_BOBYQA", NLOPT_LN_BOBYQA},     {"LN_SBPLX", NLOPT_LN_SBPLX},     {"LN_NELDERMEAD", NLOPT_LN_NELDERMEAD},
    {"LN_COBYLA", NLOPT_LN_COBYLA},     {"GN_DIRECT_L", NLOPT_GN_DIRECT_L}, {"GN_CRS2_LM", NLOPT_GN_CRS2_LM},
    {"GN_ISRES", NLOPT_GN_ISRES},       {"GN_MLSL_LDS", NLOPT_GN_MLSL_LDS}, {"AUGLAG", NLOPT_AUGLAG},
};

int mo_algorithm_parse(const char *name) {
  if (!strncmp(name, "NLOPT_", 6)) name += 6;
  for (size_t i = 0; i < sizeof algos / sizeof algos[0]; ++i)
    if (!strcmp(algos[i].name, name)) return algos[i].id;
  return -1;
}

static const char *algo_list(void) {
  return "LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD, LN_COBYLA, GN_DIRECT_L, GN_CRS2_LM, GN_ISRES, GN_MLSL_LDS";
}

/* ---- objective --------------------------------------------------------------- */

double mo_objective_value(const mo_objective *o, const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  (void)d;
  double f = NAN;
  switch (o->kind) {
  case MO_OBJ_AREA: f = mt->has_cilium ? -mt->area / 1e-4 : NAN; break;
  case MO_OBJ_FLOW: f = mt->has_cilium ? -mt->flow_speed / (1e-3 / 60.0) : NAN; break;
  case MO_OBJ_PHASE:
    if (!mt->has_array) break;
    if (o->has_target_inf || o->has_target_def) {
      f = 0.0;
      if (o->has_target_inf) f += pow((mt->phase_inflation - o->target_inf) / M_PI, 2);
      if (o->has_target_def) f += pow((mt->phase_deflation - o->target_def) / M_PI, 2);
    } else {
      double phi = o->which == MO_PHASE_INFLATION   ? mt->phase_inflation
                   : o->which == MO_PHASE_DEFLATION ? mt->phase_deflation
                                                    : fmin(mt->phase_inflation, mt->phase_deflation);
      f = -phi / M_PI;
    }
    break;
  }
  if (o->uniformity_weight > 0.0) {
    mo_metric_ref u;
    mo_metric_parse("stroke_uniformity", &u);
    double U = mo_metric_value(&u, m, d, mt);
    f += o->uniformity_weight * (1.0 - (isfinite(U) ? U : 0.0));
  }
  return f;
}

double mo_objective_display(const mo_objective *o, double f) {
  switch (o->kind) {
  case MO_OBJ_AREA: return -f * 100.0;
  case MO_OBJ_FLOW: return -f;
  case MO_OBJ_PHASE: return (o->has_target_inf || o->has_target_def) ? f : -f;
  }
  return f;
}

const char *mo_objective_label(const mo_objective *o) {
  if (o->uniformity_weight > 0.0) return "objective (scaled, with the stroke-uniformity term)";
  switch (o->kind) {
  case MO_OBJ_AREA: return "swept area (mm^2)";
  case MO_OBJ_FLOW: return "net flow speed (mm/min)";
  case MO_OBJ_PHASE: return (o->has_target_inf || o->has_target_def) ? "phase error sum ((phi - phi*)/pi)^2" : "phase shift (pi rad)";
  }
  return "objective";
}

/* ---- loading ---------------------------------------------------------------- */

void mo_problem_free(mo_problem *P) {
  if (!P) return;
  free(P->file);
  if (P->scene) json_decref(P->scene);
  if (P->block) json_decref(P->block);
  mo_jsonloc_free(P->loc);
  mo_curve_cache_free(P->cache);
  mo_design_free(&P->design);
  free(P);
}

static int check_keys(mo_problem *P, const json_t *o, const char *where, const char *const *allowed, mo_error *err) {
  return mo_check_keys(P->file, P->loc, err, o, where, allowed);
}

static int get_num(mo_problem *P, const json_t *o, const char *where, const char *key, double lo, double hi,
                   double *out, mo_error *err) {
  json_t *v = json_object_get(o, key);
  if (!v) return MO_OK;
  char p[600];
  snprintf(p, sizeof p, "%s.%s", where, key);
  if (!json_is_number(v)) return PFAIL(P, p, 0, "is not a number, expected a number in [%g, %g]", lo, hi);
  double x = json_number_value(v);
  if (!(x >= lo && x <= hi)) return PFAIL(P, p, 0, "is %g, expected a number in [%g, %g]", x, lo, hi);
  *out = x;
  return MO_OK;
}

static int parse_constraint(mo_problem *P, const json_t *o, const char *where, mo_constraint *c, mo_error *err) {
  static const char *const keys[] = {"metric", ">=", "<=", NULL};
  if (!json_is_object(o)) return PFAIL(P, where, 0, "is not an object, expected {\"metric\": NAME, \">=\": value}");
  int st = check_keys(P, o, where, keys, err);
  if (st != MO_OK) return st;
  json_t *m = json_object_get(o, "metric");
  char pm[600];
  snprintf(pm, sizeof pm, "%s.metric", where);
  if (!m || !json_is_string(m)) return PFAIL(P, where, 0, "missing 'metric', expected a metric name (%s)", mo_metric_names());
  snprintf(c->name, sizeof c->name, "%s", json_string_value(m));
  if (mo_metric_parse(c->name, &c->ref) != 0)
    return PFAIL(P, pm, 0, "unknown metric '%s', expected one of %s", c->name, mo_metric_names());
  json_t *ge = json_object_get(o, ">="), *le = json_object_get(o, "<=");
  if ((ge != NULL) == (le != NULL)) return PFAIL(P, where, 0, "needs exactly one of \">=\" and \"<=\", expected a bound");
  json_t *b = ge ? ge : le;
  char pb[600];
  snprintf(pb, sizeof pb, "%s.%s", where, ge ? ">=" : "<=");
  if (!json_is_number(b) || !isfinite(json_number_value(b))) return PFAIL(P, pb, 0, "is not a number, expected the bound's value");
  c->geq = ge != NULL;
  c->value = json_number_value(b);
  return MO_OK;
}

static int parse_optimize(mo_problem *P, mo_error *err) {
  static const char *const keys[] = {"objective", "phase", "targets", "stroke_uniformity", "constraints", "variables",
                                     "period", "algorithm", "local_algorithm", "starts", "seed", "max_evals",
                                     "max_time", "xtol_rel", "ftol_rel", "initial_step", NULL};
  const char *W = "optimize";
  json_t *b = P->block;
  int st = check_keys(P, b, W, keys, err);
  if (st != MO_OK) return st;
  mo_objective *o = &P->obj;
  json_t *obj = json_object_get(b, "objective");
  if (!obj || !json_is_string(obj))
    return PFAIL(P, W, 0, "missing 'objective', expected \"swept_area\", \"flow_rate\" or \"phase\"");
  const char *on = json_string_value(obj);
  if (!strcmp(on, "swept_area")) o->kind = MO_OBJ_AREA;
  else if (!strcmp(on, "flow_rate")) o->kind = MO_OBJ_FLOW;
  else if (!strcmp(on, "phase")) o->kind = MO_OBJ_PHASE;
  else return PFAIL(P, "optimize.objective", 0, "unknown objective '%s', expected \"swept_area\", \"flow_rate\" or \"phase\"", on);
  json_t *root = P->scene;
  if (o->kind != MO_OBJ_PHASE && !json_object_get(root, "cilium"))
    return PFAIL(P, "optimize.objective", 0, "'%s' needs a \"cilium\" block in the scene, expected a cilium scene", on);
  if (o->kind == MO_OBJ_PHASE && !json_object_get(root, "array"))
    return PFAIL(P, "optimize.objective", 0, "'phase' needs an \"array\" block in the scene, expected an array scene");
  json_t *ph = json_object_get(b, "phase");
  if (ph) {
    const char *v = json_is_string(ph) ? json_string_value(ph) : "";
    if (!strcmp(v, "min")) o->which = MO_PHASE_MIN;
    else if (!strcmp(v, "inflation")) o->which = MO_PHASE_INFLATION;
    else if (!strcmp(v, "deflation")) o->which = MO_PHASE_DEFLATION;
    else return PFAIL(P, "optimize.phase", 0, "is not \"inflation\", \"deflation\" or \"min\", expected one of them");
  }
  json_t *tg = json_object_get(b, "targets");
  if (tg) {
    static const char *const tkeys[] = {"phase_inflation_rad", "phase_deflation_rad", NULL};
    if (!json_is_object(tg)) return PFAIL(P, "optimize.targets", 0, "is not an object, expected {\"phase_inflation_rad\": ..., \"phase_deflation_rad\": ...}");
    if ((st = check_keys(P, tg, "optimize.targets", tkeys, err)) != MO_OK) return st;
    json_t *ti = json_object_get(tg, "phase_inflation_rad"), *td = json_object_get(tg, "phase_deflation_rad");
    if (ti && !json_is_number(ti)) return PFAIL(P, "optimize.targets.phase_inflation_rad", 0, "is not a number, expected a phase in rad");
    if (td && !json_is_number(td)) return PFAIL(P, "optimize.targets.phase_deflation_rad", 0, "is not a number, expected a phase in rad");
    if (!ti && !td) return PFAIL(P, "optimize.targets", 0, "is empty, expected a target phase_inflation_rad and/or phase_deflation_rad");
    if (o->kind != MO_OBJ_PHASE) return PFAIL(P, "optimize.targets", 1, "only applies to the phase objective");
    o->has_target_inf = ti != NULL;
    o->has_target_def = td != NULL;
    o->target_inf = ti ? json_number_value(ti) : 0.0;
    o->target_def = td ? json_number_value(td) : 0.0;
  }
  json_t *su = json_object_get(b, "stroke_uniformity");
  json_t *cons = json_object_get(b, "constraints");
  if (cons && !json_is_array(cons)) return PFAIL(P, "optimize.constraints", 0, "is not an array, expected a list of {\"metric\": ..., \">=\": ...}");
  size_t nc = cons ? json_array_size(cons) : 0;
  if (nc + (su ? 1 : 0) > MO_MAX_CONS) return PFAIL(P, "optimize.constraints", 0, "has more than %d constraints", MO_MAX_CONS);
  for (size_t i = 0; i < nc; ++i) {
    char w[64];
    snprintf(w, sizeof w, "optimize.constraints[%zu]", i);
    if ((st = parse_constraint(P, json_array_get(cons, i), w, &o->cons[o->ncons], err)) != MO_OK) return st;
    o->ncons++;
  }
  if (su) {
    static const char *const ukeys[] = {"weight", ">=", NULL};
    if (!json_is_object(su)) return PFAIL(P, "optimize.stroke_uniformity", 0, "is not an object, expected {\"weight\": w} or {\">=\": value}");
    if ((st = check_keys(P, su, "optimize.stroke_uniformity", ukeys, err)) != MO_OK) return st;
    if ((st = get_num(P, su, "optimize.stroke_uniformity", "weight", 0.0, 1e6, &o->uniformity_weight, err)) != MO_OK) return st;
    json_t *ge = json_object_get(su, ">=");
    if (ge) {
      if (!json_is_number(ge)) return PFAIL(P, "optimize.stroke_uniformity.>=", 0, "is not a number, expected a bound in [0, 1]");
      mo_constraint *c = &o->cons[o->ncons++];
      snprintf(c->name, sizeof c->name, "stroke_uniformity");
      mo_metric_parse("stroke_uniformity", &c->ref);
      c->geq = 1;
      c->value = json_number_value(ge);
    }
    if (!json_object_get(root, "array"))
      return PFAIL(P, "optimize.stroke_uniformity", 1, "needs an \"array\" block in the scene");
  }
  mo_opt_settings *s = &P->set;
  s->starts = 4;
  s->seed = 1;
  s->max_evals = 200;
  s->max_time = 0.0;
  s->xtol_rel = 1e-4;
  s->ftol_rel = 1e-7;
  s->initial_step = 0.1;
  double v;
  v = s->starts;
  if ((st = get_num(P, b, W, "starts", 1, 10000, &v, err)) != MO_OK) return st;
  s->starts = (int)v;
  v = s->seed;
  if ((st = get_num(P, b, W, "seed", 0, 4294967295.0, &v, err)) != MO_OK) return st;
  s->seed = (unsigned)v;
  v = s->max_evals;
  if ((st = get_num(P, b, W, "max_evals", 1, 1e8, &v, err)) != MO_OK) return st;
  s->max_evals = (int)v;
  if ((st = get_num(P, b, W, "max_time", 0, 1e9, &s->max_time, err)) != MO_OK) return st;
  if ((st = get_num(P, b, W, "xtol_rel", 0, 1, &s->xtol_rel, err)) != MO_OK) return st;
  if ((st = get_num(P, b, W, "ftol_rel", 0, 1, &s->ftol_rel, err)) != MO_OK) return st;
  if ((st = get_num(P, b, W, "initial_step", 1e-6, 1, &s->initial_step, err)) != MO_OK) return st;
  json_t *al = json_object_get(b, "algorithm"), *lo = json_object_get(b, "local_algorithm");
  int ncont = P->design.ncont;
  snprintf(s->algorithm, sizeof s->algorithm, "%s", o->ncons ? "LN_COBYLA" : ncont >= 2 ? "LN_BOBYQA" : "LN_SBPLX");
  snprintf(s->local, sizeof s->local, "%s", ncont >= 2 ? "LN_BOBYQA" : "LN_SBPLX");
  if (al) {
    if (!json_is_string(al) || mo_algorithm_parse(json_string_value(al)) < 0 || mo_algorithm_parse(json_string_value(al)) == NLOPT_AUGLAG)
      return PFAIL(P, "optimize.algorithm", 0, "unknown algorithm, expected one of %s", algo_list());
    const char *n = json_string_value(al);
    snprintf(s->algorithm, sizeof s->algorithm, "%s", strncmp(n, "NLOPT_", 6) ? n : n + 6);
  }
  if (lo) {
    int id = json_is_string(lo) ? mo_algorithm_parse(json_string_value(lo)) : -1;
    if (id < 0 || strncmp(json_is_string(lo) ? json_string_value(lo) + (strncmp(json_string_value(lo), "NLOPT_", 6) ? 0 : 6) : "", "LN_", 3))
      return PFAIL(P, "optimize.local_algorithm", 0, "is not a local derivative-free algorithm, expected LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD or LN_COBYLA");
    const char *n = json_string_value(lo);
    snprintf(s->local, sizeof s->local, "%s", strncmp(n, "NLOPT_", 6) ? n : n + 6);
  }
  if (!strcmp(s->algorithm, "LN_BOBYQA") && ncont < 2)
    return PFAIL(P, al ? "optimize.algorithm" : W, 0, "LN_BOBYQA needs at least 2 continuous variables (have %d), expected LN_SBPLX or LN_COBYLA", ncont);
  if (!strcmp(s->local, "LN_BOBYQA") && ncont < 2) snprintf(s->local, sizeof s->local, "LN_SBPLX");
  return MO_OK;
}

static int parse_sweep(mo_problem *P, mo_error *err) {
  static const char *const keys[] = {"variables", "period", "metrics", "reference", NULL};
  json_t *b = P->block;
  int st = check_keys(P, b, "sweep", keys, err);
  if (st != MO_OK) return st;
  if (P->design.nvar > 2) return PFAIL(P, "sweep.variables", 0, "has %d variables, expected one or two (a line or a grid)", P->design.nvar);
  json_t *ms = json_object_get(b, "metrics");
  if (ms) {
    if (!json_is_array(ms) || json_array_size(ms) == 0 || json_array_size(ms) > 16)
      return PFAIL(P, "sweep.metrics", 0, "is not a list of 1 to 16 metric names, expected e.g. [\"swept_area_m2\"]");
    for (size_t i = 0; i < json_array_size(ms); ++i) {
      json_t *e = json_array_get(ms, i);
      char w[64];
      snprintf(w, sizeof w, "sweep.metrics[%zu]", i);
      if (!json_is_string(e) || mo_metric_parse(json_string_value(e), &P->metric[P->nmetrics]) != 0)
        return PFAIL(P, w, 0, "unknown metric, expected one of %s", mo_metric_names());
      snprintf(P->metric_name[P->nmetrics], sizeof P->metric_name[0], "%s", json_string_value(e));
      P->nmetrics++;
    }
  } else {
    const char *dflt = json_object_get(P->scene, "cilium") ? "swept_area_m2" : "phase_inflation_rad";
    snprintf(P->metric_name[0], sizeof P->metric_name[0], "%s", dflt);
    mo_metric_parse(dflt, &P->metric[0]);
    P->nmetrics = 1;
    if (!json_object_get(P->scene, "cilium")) {
      snprintf(P->metric_name[1], sizeof P->metric_name[0], "phase_deflation_rad");
      mo_metric_parse("phase_deflation_rad", &P->metric[1]);
      P->nmetrics = 2;
    }
  }
  json_t *ref = json_object_get(b, "reference");
  if (ref) {
    static const char *const rkeys[] = {"scene", "metric", NULL};
    if (!json_is_object(ref)) return PFAIL(P, "sweep.reference", 0, "is not an object, expected {\"scene\": FILE, \"metric\": NAME}");
    if ((st = check_keys(P, ref, "sweep.reference", rkeys, err)) != MO_OK) return st;
    json_t *sc = json_object_get(ref, "scene"), *me = json_object_get(ref, "metric");
    if (!sc || !json_is_string(sc)) return PFAIL(P, "sweep.reference", 0, "missing 'scene', expected a scene file (relative to this one)");
    const char *f = json_string_value(sc);
    const char *slash = strrchr(P->file, '/');
    if (f[0] == '/' || !slash)
      snprintf(P->ref_scene, sizeof P->ref_scene, "%s", f);
    else
      snprintf(P->ref_scene, sizeof P->ref_scene, "%.*s/%s", (int)(slash - P->file), P->file, f);
    FILE *fp = fopen(P->ref_scene, "r");
    if (!fp) return PFAIL(P, "sweep.reference.scene", 0, "cannot open '%s', expected a scene file", P->ref_scene);
    fclose(fp);
    const char *mn = me && json_is_string(me) ? json_string_value(me) : P->metric_name[0];
    if (mo_metric_parse(mn, &P->ref_ref) != 0)
      return PFAIL(P, "sweep.reference.metric", 0, "unknown metric, expected one of %s", mo_metric_names());
    snprintf(P->ref_metric, sizeof P->ref_metric, "%s", mn);
  }
  return MO_OK;
}

int mo_problem_load(const char *path, int sweep, mo_problem **out, mo_error *err) {
  *out = NULL;
  mo_problem *P = calloc(1, sizeof *P);
  if (!P) return mo_fail(err, MO_ENOMEM, "out of memory");
  P->is_sweep = sweep;
  P->file = strdup(path);
  P->cache = mo_curve_cache_make();
  if (!P->file || !P->cache) {
    mo_problem_free(P);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  mo_spec *spec = NULL;
  int st = mo_spec_load(path, P->cache, &spec, &P->loc, err);
  if (st != MO_OK) {
    mo_problem_free(P);
    return st;
  }
  const char *bname = sweep ? "sweep" : "optimize";
  json_t *block = json_object_get(spec->root, bname);
  if (!block) {
    st = mo_loc_fail(path, P->loc, err, MO_ESCENE, "", 0, "has no \"%s\" block, expected one for morpho %s", bname, bname);
  } else {
    P->block = json_incref(block);
    P->scene = json_deep_copy(spec->root);
    if (!P->scene) st = mo_fail(err, MO_ENOMEM, "out of memory");
  }
  mo_spec_free(spec);
  if (st == MO_OK) {
    json_object_del(P->scene, "optimize");
    json_object_del(P->scene, "sweep");
    char where[64];
    snprintf(where, sizeof where, "%s.variables", bname);
    json_t *vars = json_object_get(P->block, "variables");
    if (!vars) st = mo_loc_fail(path, P->loc, err, MO_ESCENE, bname, 0, "missing 'variables', expected a list of design variables");
    else if (!json_is_array(vars)) st = mo_loc_fail(path, P->loc, err, MO_ESCENE, where, 0, "is not an array, expected a list of design variables");
    else st = mo_design_parse(vars, json_object_get(P->block, "period"), where, path, P->loc, P->scene, sweep, P->cache, &P->design, err);
  }
  if (st == MO_OK) st = sweep ? parse_sweep(P, err) : parse_optimize(P, err);
  if (st != MO_OK) {
    mo_problem_free(P);
    return st;
  }
  mo_curve_cache_freeze(P->cache);
  *out = P;
  return MO_OK;
}

/* ---- evaluation ----------------------------------------------------------------- */

json_t *mo_problem_scene_of(const mo_problem *P, int comb, const double *x) {
  json_t *s = json_deep_copy(P->scene);
  if (!s) return NULL;
  int idx[64];
  if (P->design.ncat > 64) {
    json_decref(s);
    return NULL;
  }
  mo_design_combination(&P->design, comb, idx);
  char why[256];
  if (mo_design_apply(&P->design, s, x, idx, why, sizeof why) != 0) {
    json_decref(s);
    return NULL;
  }
  return s;
}

int mo_evaluator_make(const mo_problem *P, mo_evaluator **out, mo_error *err) {
  mo_evaluator *E = calloc(1, sizeof *E);
  if (!E) return mo_fail(err, MO_ENOMEM, "out of memory");
  E->P = P;
  *out = E;
  return MO_OK;
}

void mo_evaluator_free(mo_evaluator *E) {
  if (!E) return;
  mo_metrics_free(E->metrics);
  mo_data_free(E->data);
  mo_model_free(E->model);
  mo_spec_free(E->spec);
  free(E);
}

static void fail_eval(const mo_problem *P, mo_eval *out, const char *msg) {
  out->ok = 0;
  out->f = MO_PENALTY;
  for (int k = 0; k < P->obj.ncons; ++k) out->c[k] = MO_PENALTY;
  snprintf(out->msg, sizeof out->msg, "%s", msg);
}

int mo_evaluate(mo_evaluator *E, int comb, const double *x, mo_eval *out) {
  const mo_problem *P = E->P;
  memset(out, 0, sizeof *out);
  out->area = out->flow_speed = out->phase_inf = out->phase_def = out->stroke_ratio = out->uniformity = NAN;
  E->evals++;
  json_t *scene = mo_problem_scene_of(P, comb, x);
  if (!scene) return MO_ENOMEM;
  mo_error err;
  mo_spec *spec = NULL;
  int st = mo_spec_from_json(scene, P->file, P->loc, P->cache, &spec, &err);
  json_decref(scene);
  mo_model *model = NULL;
  if (st == MO_OK) st = mo_model_compile(spec, &model, &err);
  if (st != MO_OK) {
    /* a design the scene rejects (e.g. a value out of a field's range) */
    mo_spec_free(spec);
    E->failures++;
    fail_eval(P, out, err.msg);
    return st == MO_ENOMEM ? st : MO_OK;
  }
  if (E->data && !mo_data_compatible(E->data, model)) {
    mo_data_free(E->data);
    E->data = NULL;
  }
  if (!E->data && (st = mo_data_make(model, &E->data, &err)) != MO_OK) {
    mo_model_free(model);
    mo_spec_free(spec);
    return st;
  }
  /* the new model replaces the old one; mo_simulate rebinds the data */
  mo_model_free(E->model);
  mo_spec_free(E->spec);
  E->model = model;
  E->spec = spec;
  E->data->interrupt = E->interrupt;
  st = mo_simulate(model, E->data, &err);
  if (st == MO_EINTERRUPTED) return st;
  if (st == MO_OK) {
    mo_metrics_free(E->metrics);
    E->metrics = NULL;
    st = mo_analyze(model, E->data, &E->metrics, &err);
  }
  if (st != MO_OK) {
    E->failures++;
    fail_eval(P, out, err.msg);
    return st == MO_ENOMEM ? st : MO_OK;
  }
  const mo_metrics *mt = E->metrics;
  out->ok = 1;
  out->cycles = E->data->stats.cycles;
  out->period = model->period;
  if (mt->has_cilium) {
    out->area = mt->area;
    out->flow_speed = mt->flow_speed;
  }
  if (mt->has_array) {
    out->phase_inf = mt->phase_inflation;
    out->phase_def = mt->phase_deflation;
    mo_metric_ref r;
    mo_metric_parse("stroke_ratio", &r);
    out->stroke_ratio = mo_metric_value(&r, model, E->data, mt);
    mo_metric_parse("stroke_uniformity", &r);
    out->uniformity = mo_metric_value(&r, model, E->data, mt);
  }
  if (!P->is_sweep) {
    double f = mo_objective_value(&P->obj, model, E->data, mt);
    if (!isfinite(f)) {
      E->failures++;
      fail_eval(P, out, "the objective is undefined for this design (e.g. no metachronal delay)");
      out->ok = 0;
      return MO_OK;
    }
    out->f = f;
    for (int k = 0; k < P->obj.ncons; ++k) {
      const mo_constraint *c = &P->obj.cons[k];
      double v = mo_metric_value(&c->ref, model, E->data, mt);
      double s = fabs(c->value) > 1e-300 ? fabs(c->value) : 1.0;
      out->c[k] = isfinite(v) ? (c->geq ? (c->value - v) / s : (v - c->value) / s) : MO_PENALTY;
    }
  }
  return MO_OK;
}
