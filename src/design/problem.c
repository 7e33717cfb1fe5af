/*
 * design/problem.c: design problems and their evaluation (see design/problem.h).
 */
#include "design/problem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/jsonpath.h"
#include "base/suggest.h"
#include "design/algorithm.h"
#include "design/optimize.h"
#include "engine/sim.h"
#include "engine/trueperiod.h"
#include "morpho/init.h"
#include "morpho/scene.h"
#include "report/summary.h"
#include "run/parts.h"

#define PFAIL(P, path, key, ...) mo_loc_fail((P)->file, (P)->loc, err, MO_ESCENE, path, key, __VA_ARGS__)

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

/* "unknown metric 'name', expected one of ..." with a "did you mean". */
static int fail_metric(mo_problem *P, const char *where, const char *name, mo_error *err) {
  char msg[MO_ERROR_MAX];
  snprintf(msg, sizeof msg, "unknown metric '%.200s', expected one of %s", name, mo_metric_names());
  mo_suggest_append(msg, sizeof msg, name, mo_metric_name_list(), MO_METRIC_COUNT);
  return PFAIL(P, where, 0, "%s", msg);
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
  if (mo_metric_parse(c->name, &c->ref) != 0) return fail_metric(P, pm, c->name, err);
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

/* Whether the scene has the analysis block an objective needs (mo_objective_needs). */
static int scene_has(const mo_problem *P, const char *block) {
  return !strcmp(block, "cilium") ? P->has_cilium : !strcmp(block, "array") ? P->has_array : !strcmp(block, "carpet") && P->has_carpet;
}

/* "objective", its scene requirement and "phase" */
static int parse_objective(mo_problem *P, mo_error *err) {
  mo_objective *o = &P->obj;
  json_t *obj = json_object_get(P->block, "objective");
  if (!obj || !json_is_string(obj)) return PFAIL(P, "optimize", 0, "missing 'objective', expected %s", mo_objective_names());
  const char *on = json_string_value(obj);
  int kind = mo_objective_parse(on);
  if (kind < 0) {
    const char *names[MO_OBJ_COUNT];
    for (int k = 0; k < MO_OBJ_COUNT; ++k) names[k] = mo_objective_name(k);
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "unknown objective '%.200s', expected %s", on, mo_objective_names());
    mo_suggest_append(msg, sizeof msg, on, names, MO_OBJ_COUNT);
    return PFAIL(P, "optimize.objective", 0, "%s", msg);
  }
  o->kind = (mo_obj_kind)kind;
  const char *needs = mo_objective_needs(kind);
  if (!scene_has(P, needs))
    return PFAIL(P, "optimize.objective", 0, "'%s' needs a%s \"%s\" block in the scene%s, expected a%s %s scene", on,
                 needs[0] == 'a' ? "n" : "", needs, strcmp(needs, "carpet") ? "" : " (or a carpet pattern)",
                 needs[0] == 'a' ? "n" : "", needs);
  json_t *ph = json_object_get(P->block, "phase");
  if (ph) {
    const char *v = json_is_string(ph) ? json_string_value(ph) : "";
    if (!strcmp(v, "min")) o->which = MO_PHASE_MIN;
    else if (!strcmp(v, "inflation")) o->which = MO_PHASE_INFLATION;
    else if (!strcmp(v, "deflation")) o->which = MO_PHASE_DEFLATION;
    else return PFAIL(P, "optimize.phase", 0, "is not \"inflation\", \"deflation\" or \"min\", expected one of them");
  }
  return MO_OK;
}

/* The metrics the problem's objective takes targets of (ids, and their names as keys, NULL-terminated) and
 * the names as text for a message ("a", "a and/or b"); how many. */
static int target_keys(const mo_objective *o, int ids[MO_MAX_TARGETS], const char *keys[MO_MAX_TARGETS + 1], char *text,
                       size_t cap) {
  int n = 0;
  text[0] = '\0';
  for (int k = 0; k < MO_MAX_TARGETS; ++k) {
    int id = mo_objective_target_metric(o->kind, k);
    if (id < 0) continue;
    ids[n] = id;
    keys[n] = mo_metric_name(id);
    size_t len = strlen(text);
    snprintf(text + len, cap - len, "%s%s", n ? " and/or " : "", keys[n]);
    n++;
  }
  keys[n] = NULL;
  return n;
}

/* "targets" of a least-squares objective: {METRIC: value} for the metrics its kind takes (objective.h). */
static int parse_targets(mo_problem *P, mo_error *err) {
  mo_objective *o = &P->obj;
  json_t *tg = json_object_get(P->block, "targets");
  if (!tg) return MO_OK;
  int ids[MO_MAX_TARGETS];
  const char *keys[MO_MAX_TARGETS + 1];
  char names[200];
  if (target_keys(o, ids, keys, names, sizeof names) == 0)
    return PFAIL(P, "optimize.targets", 1, "only applies to an objective with targets, expected the phase or carpet_phase objective");
  if (!json_is_object(tg)) return PFAIL(P, "optimize.targets", 0, "is not an object, expected a target %s in rad", names);
  int st = check_keys(P, tg, "optimize.targets", keys, err);
  if (st != MO_OK) return st;
  o->ntarget = 0;
  for (int k = 0; keys[k]; ++k) { /* in the objective's order, whatever the file's */
    json_t *t = json_object_get(tg, keys[k]);
    if (!t) continue;
    char at[600];
    snprintf(at, sizeof at, "optimize.targets.%s", keys[k]);
    if (!json_is_number(t) || !isfinite(json_number_value(t))) return PFAIL(P, at, 0, "is not a number, expected a phase in rad");
    o->target[o->ntarget].metric = ids[k];
    o->target[o->ntarget++].value = json_number_value(t);
  }
  if (o->ntarget == 0) return PFAIL(P, "optimize.targets", 0, "is empty, expected a target %s", names);
  return MO_OK;
}

/* "constraints" and "stroke_uniformity" (a weight, or a constraint) */
static int parse_constraints(mo_problem *P, mo_error *err) {
  mo_objective *o = &P->obj;
  json_t *su = json_object_get(P->block, "stroke_uniformity");
  json_t *cons = json_object_get(P->block, "constraints");
  if (cons && !json_is_array(cons)) return PFAIL(P, "optimize.constraints", 0, "is not an array, expected a list of {\"metric\": ..., \">=\": ...}");
  size_t nc = cons ? json_array_size(cons) : 0;
  if (nc + (su ? 1 : 0) > MO_MAX_CONS) return PFAIL(P, "optimize.constraints", 0, "has more than %d constraints", MO_MAX_CONS);
  int st;
  for (size_t i = 0; i < nc; ++i) {
    char w[64];
    snprintf(w, sizeof w, "optimize.constraints[%zu]", i);
    if ((st = parse_constraint(P, json_array_get(cons, i), w, &o->cons[o->ncons], err)) != MO_OK) return st;
    o->ncons++;
  }
  if (!su) return MO_OK;
  static const char *const ukeys[] = {"weight", ">=", NULL};
  if (!json_is_object(su)) return PFAIL(P, "optimize.stroke_uniformity", 0, "is not an object, expected {\"weight\": w} or {\">=\": value}");
  if ((st = check_keys(P, su, "optimize.stroke_uniformity", ukeys, err)) != MO_OK) return st;
  if ((st = get_num(P, su, "optimize.stroke_uniformity", "weight", 0.0, 1e6, &o->uniformity_weight, err)) != MO_OK) return st;
  json_t *ge = json_object_get(su, ">=");
  if (ge) {
    if (!json_is_number(ge)) return PFAIL(P, "optimize.stroke_uniformity.>=", 0, "is not a number, expected a bound in [0, 1]");
    mo_constraint *c = &o->cons[o->ncons++];
    snprintf(c->name, sizeof c->name, "stroke_uniformity");
    c->ref.id = MO_METRIC_stroke_uniformity;
    c->ref.index = 0;
    c->geq = 1;
    c->value = json_number_value(ge);
  }
  if (!P->has_array) return PFAIL(P, "optimize.stroke_uniformity", 1, "needs an \"array\" block in the scene");
  return MO_OK;
}

/* An integer setting within [lo, hi] (a number with a fraction is refused, not truncated). */
static int get_integer(mo_problem *P, const char *key, double lo, double hi, double *out, mo_error *err) {
  json_t *v = json_object_get(P->block, key);
  if (!v) return MO_OK;
  char p[600];
  snprintf(p, sizeof p, "optimize.%s", key);
  if (!json_is_number(v)) return PFAIL(P, p, 0, "is not a number, expected an integer in [%.0f, %.0f]", lo, hi);
  double x = json_number_value(v);
  if (!(x >= lo && x <= hi && x == floor(x))) return PFAIL(P, p, 0, "is %.17g, expected an integer in [%.0f, %.0f]", x, lo, hi);
  *out = x;
  return MO_OK;
}

static int get_count(mo_problem *P, const char *key, double lo, double hi, int *out, mo_error *err) {
  double v = *out;
  int st = get_integer(P, key, lo, hi, &v, err);
  *out = (int)v;
  return st;
}

/* "strategy": race (default) or fixed */
static int parse_strategy(mo_problem *P, mo_error *err) {
  P->set.strategy = MO_STRATEGY_RACE;
  json_t *v = json_object_get(P->block, "strategy");
  if (!v) return MO_OK;
  int id = json_is_string(v) ? mo_strategy_parse(json_string_value(v)) : -1;
  if (id < 0) return PFAIL(P, "optimize.strategy", 0, "is not \"race\" or \"fixed\", expected one of them");
  P->set.strategy = id;
  return MO_OK;
}

/* starts, seed, budgets and tolerances */
static int parse_settings(mo_problem *P, mo_error *err) {
  mo_opt_settings *s = &P->set;
  s->starts = 4;
  s->seed = 1;
  s->max_evals = 200;
  s->max_time = 0.0;
  s->xtol_rel = 1e-4;
  s->ftol_rel = 1e-7;
  s->initial_step = 0.1;
  const char *W = "optimize";
  int st;
  if ((st = get_count(P, "starts", 1, 10000, &s->starts, err)) != MO_OK) return st;
  double seed = s->seed;
  if ((st = get_integer(P, "seed", 0, (double)MO_SEED_MAX, &seed, err)) != MO_OK) return st;
  s->seed = (unsigned)seed;
  if ((st = get_count(P, "max_evals", 1, 1e8, &s->max_evals, err)) != MO_OK) return st;
  double total = 0.0;
  if ((st = get_integer(P, "max_total_evals", 1, 1e12, &total, err)) != MO_OK) return st;
  s->max_total_evals = (long)total;
  if ((st = parse_strategy(P, err)) != MO_OK) return st;
  if ((st = get_num(P, P->block, W, "max_time", 0, 1e9, &s->max_time, err)) != MO_OK) return st;
  if ((st = get_num(P, P->block, W, "xtol_rel", 0, 1, &s->xtol_rel, err)) != MO_OK) return st;
  if ((st = get_num(P, P->block, W, "ftol_rel", 0, 1, &s->ftol_rel, err)) != MO_OK) return st;
  return get_num(P, P->block, W, "initial_step", 1e-6, 1, &s->initial_step, err);
}

/* The algorithm at key (an id into *out), or the default already there. */
static int parse_algorithm_key(mo_problem *P, const char *key, int local_only, int *out, mo_error *err) {
  json_t *v = json_object_get(P->block, key);
  if (!v) return MO_OK;
  char where[64];
  snprintf(where, sizeof where, "optimize.%s", key);
  int id = json_is_string(v) ? mo_algorithm_parse(json_string_value(v)) : -1;
  if (id < 0 || (local_only && mo_algorithm_get(id)->global)) {
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "%s '%s', expected one of %s", local_only ? "is not a local derivative-free algorithm" : "unknown algorithm",
             json_is_string(v) ? json_string_value(v) : "?", mo_algorithm_names(local_only));
    if (json_is_string(v)) mo_suggest_append(msg, sizeof msg, json_string_value(v), mo_algorithm_name_list(), MO_ALGORITHM_COUNT);
    return PFAIL(P, where, 0, "%s", msg);
  }
  *out = id;
  return MO_OK;
}

/* "algorithm" and "local_algorithm", with defaults by the problem's shape */
static int parse_algorithms(mo_problem *P, mo_error *err) {
  mo_opt_settings *s = &P->set;
  int ncont = P->design.ncont;
  s->algorithm = P->obj.ncons ? MO_ALG_LN_COBYLA : ncont >= 2 ? MO_ALG_LN_BOBYQA : MO_ALG_LN_SBPLX;
  s->local = ncont >= 2 ? MO_ALG_LN_BOBYQA : MO_ALG_LN_SBPLX;
  int st = parse_algorithm_key(P, "algorithm", 0, &s->algorithm, err);
  if (st == MO_OK) st = parse_algorithm_key(P, "local_algorithm", 1, &s->local, err);
  if (st != MO_OK) return st;
  char why[MO_ERROR_MAX];
  if (mo_algorithm_unfit(s->algorithm, ncont, P->obj.ncons, why, sizeof why) != 0)
    return PFAIL(P, json_object_get(P->block, "algorithm") ? "optimize.algorithm" : "optimize", 0, "%s", why);
  if (ncont < mo_algorithm_get(s->local)->min_dim) s->local = MO_ALG_LN_SBPLX;
  return MO_OK;
}

static int parse_optimize(mo_problem *P, mo_error *err) {
  static const char *const keys[] = {"objective", "phase", "targets", "stroke_uniformity", "constraints", "variables",
                                     "period", "algorithm", "local_algorithm", "strategy", "starts", "seed", "max_evals",
                                     "max_total_evals", "max_time", "xtol_rel", "ftol_rel", "initial_step", NULL};
  int st = check_keys(P, P->block, "optimize", keys, err);
  if (st == MO_OK) st = parse_objective(P, err);
  if (st == MO_OK) st = parse_targets(P, err);
  if (st == MO_OK) st = parse_constraints(P, err);
  if (st == MO_OK) st = parse_settings(P, err);
  if (st == MO_OK) st = parse_algorithms(P, err);
  return st;
}

static int parse_sweep(mo_problem *P, mo_error *err) {
  static const char *const keys[] = {"variables", "period", "metrics", "reference", NULL};
  json_t *b = P->block;
  int st = check_keys(P, b, "sweep", keys, err);
  if (st != MO_OK) return st;
  if (P->design.nvar > MO_MAX_SWEEP_VARS)
    return PFAIL(P, "sweep.variables", 0, "has %d variables, expected one or two (a line or a grid)", P->design.nvar);
  json_t *ms = json_object_get(b, "metrics");
  if (ms) {
    if (!json_is_array(ms) || json_array_size(ms) == 0 || json_array_size(ms) > MO_MAX_SWEEP_METRICS)
      return PFAIL(P, "sweep.metrics", 0, "is not a list of 1 to %d metric names, expected e.g. [\"swept_area_m2\"]",
                   MO_MAX_SWEEP_METRICS);
    for (size_t i = 0; i < json_array_size(ms); ++i) {
      json_t *e = json_array_get(ms, i);
      char w[64];
      snprintf(w, sizeof w, "sweep.metrics[%zu]", i);
      if (!json_is_string(e)) return PFAIL(P, w, 0, "is not a string, expected a metric name (%s)", mo_metric_names());
      if (mo_metric_parse(json_string_value(e), &P->metric[P->nmetrics]) != 0) return fail_metric(P, w, json_string_value(e), err);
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
    if (mo_metric_parse(mn, &P->ref_ref) != 0) return fail_metric(P, "sweep.reference.metric", mn, err);
    snprintf(P->ref_metric, sizeof P->ref_metric, "%s", mn);
  }
  return MO_OK;
}

/* The message after its "file:line:col: " (the scene's position of a value
 * the design changed, not where the user wrote the bound). */
static const char *after_location(const char *msg) {
  for (const char *p = strchr(msg, ':'); p; p = strchr(p + 1, ':')) {
    const char *q = p + 1;
    int line = 0, col = 0;
    while (*q >= '0' && *q <= '9') ++q, ++line;
    if (!line || *q != ':') continue;
    for (++q; *q >= '0' && *q <= '9'; ++q) ++col;
    if (col && q[0] == ':' && q[1] == ' ') return q + 2;
  }
  return msg;
}

/* Whether the scene takes the design x (categorical combination 0, its
 * value indices in idx): its spec and model are made as a point's are;
 * MO_OK, else the status and message. */
static int scene_takes(const mo_problem *P, const double *x, const int *idx, mo_error *err) {
  json_t *scene = json_deep_copy(P->scene);
  if (!scene) return mo_fail(err, MO_ENOMEM, "out of memory");
  char why[256];
  int st = MO_OK;
  if (mo_design_apply(&P->design, scene, x, idx, why, sizeof why) != 0) st = mo_fail(err, MO_ESCENE, "%s", why);
  mo_spec *spec = NULL;
  mo_model *model = NULL;
  if (st == MO_OK) st = mo_spec_from_json(scene, P->file, P->loc, P->cache, &spec, err);
  if (st == MO_OK) st = mo_model_build(spec, MO_LEVEL_SCENE, &model, err);
  mo_model_free(model);
  mo_spec_free(spec);
  json_decref(scene);
  return st;
}

/* Each end of continuous variable k, the others at x: MO_OK, or the bound
 * as bad input located at its min or max. */
static int check_ends_of(mo_problem *P, int k, double *x, const int *idx, mo_error *err) {
  const mo_var *v = &P->design.var[P->design.cont[k]];
  for (int end = 0; end < 2; ++end) {
    double keep = x[k];
    x[k] = end ? v->hi : v->lo;
    mo_error inner;
    int st = scene_takes(P, x, idx, &inner);
    x[k] = keep;
    if (st == MO_OK) continue;
    if (!mo_status_is_input(st)) return mo_fail(err, st, "%s", inner.msg);
    char at[600];
    snprintf(at, sizeof at, "%s.%s", v->where, end ? "max" : "min");
    return PFAIL(P, at, 0, "%g is outside what the scene takes: %s", end ? v->hi : v->lo, after_location(inner.msg));
  }
  return MO_OK;
}

/* Both ends of each continuous range (a sweep's grid holds them, a search
 * may go there): each end, the other variables at the scene's own values
 * (or mid-range) and the first categorical combination, must make a valid
 * scene, else the bound is bad input, not a column of failed points or a
 * region of penalised designs.  When that starting design is itself
 * refused (a categorical value, the period coupling), the runs say why. */
static int check_range_ends(mo_problem *P, mo_error *err) {
  const mo_design *D = &P->design;
  double *x = malloc((size_t)(D->ncont > 0 ? D->ncont : 1) * sizeof *x);
  int *idx = malloc((size_t)(D->ncat > 0 ? D->ncat : 1) * sizeof *idx);
  if (!x || !idx) {
    free(x);
    free(idx);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  mo_design_combination(D, 0, idx);
  for (int k = 0; k < D->ncont; ++k) {
    const mo_var *v = &D->var[D->cont[k]];
    x[k] = isfinite(v->baseline) ? v->baseline : mo_var_unscale(v, 0.5);
  }
  mo_error inner;
  int st = scene_takes(P, x, idx, &inner);
  if (st != MO_OK) st = mo_status_is_input(st) ? MO_OK : mo_fail(err, st, "%s", inner.msg);
  else
    for (int k = 0; k < D->ncont && st == MO_OK; ++k) st = check_ends_of(P, k, x, idx, err);
  free(x);
  free(idx);
  return st;
}

/* The scene (checked, which loads its curves), the block, the variables. */
static int problem_from_tree(mo_problem *P, json_t *root, mo_error *err) {
  mo_spec *spec = NULL;
  int st = mo_spec_from_json(root, P->file, P->loc, P->cache, &spec, err);
  if (st == MO_OK) {
    P->has_cilium = spec->cilium.present;
    P->has_array = spec->array.present;
    P->has_carpet = spec->carpet.present;
  }
  mo_spec_free(spec);
  if (st != MO_OK) return st;
  const char *bname = P->is_sweep ? "sweep" : "optimize";
  json_t *block = json_object_get(root, bname);
  if (!block)
    return mo_loc_fail(P->file, P->loc, err, MO_ESCENE, "", 0, "has no \"%s\" block, expected one for morpho %s", bname, bname);
  if (!json_is_object(block)) return PFAIL(P, bname, 0, "is not an object, expected the %s block", bname);
  P->block = json_incref(block);
  P->scene = json_deep_copy(root);
  if (!P->scene) return mo_fail(err, MO_ENOMEM, "out of memory");
  json_object_del(P->scene, "optimize");
  json_object_del(P->scene, "sweep");
  char where[64];
  snprintf(where, sizeof where, "%s.variables", bname);
  json_t *vars = json_object_get(P->block, "variables");
  if (!vars) return PFAIL(P, bname, 0, "missing 'variables', expected a list of design variables");
  if (!json_is_array(vars)) return PFAIL(P, where, 0, "is not an array, expected a list of design variables");
  st = mo_design_parse(vars, json_object_get(P->block, "period"), where, P->file, P->loc, P->scene, P->is_sweep, P->cache,
                       &P->design, err);
  if (st != MO_OK) return st;
  st = P->is_sweep ? parse_sweep(P, err) : parse_optimize(P, err);
  if (st == MO_OK) st = check_range_ends(P, err);
  if (st == MO_OK) mo_curve_cache_freeze(P->cache);
  return st;
}

static mo_problem *problem_alloc(const char *file, mo_problem_kind kind) {
  mo_init();
  mo_problem *P = calloc(1, sizeof *P);
  if (!P) return NULL;
  P->is_sweep = kind == MO_PROBLEM_SWEEP;
  P->file = strdup(file);
  P->cache = mo_curve_cache_make();
  if (!P->file || !P->cache) {
    mo_problem_free(P);
    return NULL;
  }
  return P;
}

/* Parse text or a file (text NULL) into a problem. */
static int problem_make(const char *text, size_t len, const char *file, mo_problem_kind kind, mo_problem **out,
                        mo_error *err) {
  *out = NULL;
  if (kind != MO_PROBLEM_OPTIMIZE && kind != MO_PROBLEM_SWEEP) return mo_fail(err, MO_EARG, "unknown problem kind %d", (int)kind);
  mo_problem *P = problem_alloc(file, kind);
  if (!P) return mo_fail(err, MO_ENOMEM, "out of memory");
  json_t *root = NULL;
  int st = text ? mo_json_parse_text(text, len, file, &root, &P->loc, err) : mo_json_load_file(file, &root, &P->loc, err);
  if (st == MO_OK) st = problem_from_tree(P, root, err);
  if (root) json_decref(root);
  if (st != MO_OK) {
    mo_problem_free(P);
    return st;
  }
  *out = P;
  return MO_OK;
}

int mo_problem_load(const char *path, mo_problem_kind kind, mo_problem **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_problem_load: no place for the problem (out is NULL)");
  *out = NULL;
  if (!path) return mo_fail(err, MO_EARG, "mo_problem_load: no path given");
  return problem_make(NULL, 0, path, kind, out, err);
}

int mo_problem_parse(const char *json, size_t len, const char *origin, mo_problem_kind kind, mo_problem **out,
                     mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_problem_parse: no place for the problem (out is NULL)");
  *out = NULL;
  if (!json) return mo_fail(err, MO_EARG, "mo_problem_parse: no text given");
  if (len > (size_t)MO_MAX_INPUT_BYTES) return mo_fail(err, MO_ESCENE, "problem text of %zu bytes, expected at most %ld", len, MO_MAX_INPUT_BYTES);
  return problem_make(json, len, origin ? origin : "<string>", kind, out, err);
}

const char *mo_problem_name(const mo_problem *P) {
  json_t *n = P ? json_object_get(P->scene, "name") : NULL;
  return n && json_is_string(n) ? json_string_value(n) : "";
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

/* The design's spec and model, or a failed evaluation in out (MO_OK) when the
 * scene rejects the design (a value out of a field's range, say). */
static int build_design(mo_evaluator *E, int comb, const double *x, mo_spec **spec, mo_model **model, mo_eval *out) {
  const mo_problem *P = E->P;
  json_t *scene = mo_problem_scene_of(P, comb, x);
  if (!scene) return MO_ENOMEM;
  mo_error err;
  int st = mo_spec_from_json(scene, P->file, P->loc, P->cache, spec, &err);
  json_decref(scene);
  if (st == MO_OK) st = mo_model_build(*spec, MO_LEVEL_SCENE, model, &err);
  if (st == MO_OK) return MO_OK;
  mo_spec_free(*spec);
  *spec = NULL;
  E->failures++;
  fail_eval(P, out, err.msg);
  return st == MO_ENOMEM ? st : MO_OK;
}

/* Make the evaluator's data fit the model, then make the model its own. */
static int adopt_model(mo_evaluator *E, mo_spec *spec, mo_model *model) {
  mo_error err;
  if (E->data && !mo_data_compatible(E->data, model)) {
    mo_data_free(E->data);
    E->data = NULL;
  }
  if (!E->data && mo_data_make(model, &E->data, &err) != MO_OK) {
    mo_model_free(model);
    mo_spec_free(spec);
    return MO_ENOMEM;
  }
  mo_model_free(E->model); /* mo_simulate rebinds the data to the new model */
  mo_spec_free(E->spec);
  E->model = model;
  E->spec = spec;
  mo_hooks h = mo_default_hooks(); /* workers only watch the interrupt flag */
  h.interrupt = E->interrupt;
  mo_data_set_hooks(E->data, &h);
  return MO_OK;
}

/* How far an invalid evaluation is from convergence: log10(residual / tol), at least 0. */
static double unconverged_excess(const mo_eval *e, double tol) {
  double r = e->residual / tol;
  return isfinite(r) && r > 1.0 ? log10(r) : isfinite(r) ? 0.0 : 1.0 / MO_FEASIBILITY_TOL;
}

double mo_eval_violation(const mo_problem *P, const mo_eval *e) {
  if (!e->ok) return MO_FAILED_VIOLATION;
  double v = mo_constraint_violation(&P->obj, e->c);
  return e->invalid ? fmax(v, MO_UNCONVERGED_VIOLATION + e->excess) : v;
}

/* Objective and constraints of a successful run; a run without its
 * periodic state made infeasible (MO_UNCONVERGED_*) unless allowed. */
static void score(mo_evaluator *E, mo_eval *out) {
  const mo_problem *P = E->P;
  double f = mo_objective_value(&P->obj, E->model, E->data, E->metrics);
  if (!isfinite(f)) {
    E->failures++;
    fail_eval(P, out, "the objective is undefined for this design (e.g. no metachronal delay)");
    return;
  }
  out->f = f;
  mo_constraint_values(&P->obj, E->model, E->data, E->metrics, out->c);
  if (out->converged || E->model->set.allow_unconverged) return;
  double x = unconverged_excess(out, E->model->set.periodic_tol);
  out->invalid = 1;
  out->excess = x;
  out->f = MO_UNCONVERGED_F + x;
  for (int k = 0; k < P->obj.ncons; ++k) out->c[k] = fmax(out->c[k], MO_UNCONVERGED_VIOLATION + x);
  snprintf(out->msg, sizeof out->msg, "no periodic steady state after %d cycles (residual %.3g, periodic_tol %.3g): infeasible",
           out->cycles, out->residual, E->model->set.periodic_tol);
}

/* The run's warning count and distinct codes. */
static void note_warnings(const mo_metrics *mt, mo_eval *out) {
  out->nwarn = mt->warn.n;
  out->warn_codes[0] = '\0';
  for (int k = 0; k < MO_CHECK_COUNT; ++k) {
    if (!mo_warnings_count(&mt->warn, k)) continue;
    size_t len = strlen(out->warn_codes);
    snprintf(out->warn_codes + len, sizeof out->warn_codes - len, "%s%s", len ? ";" : "", mo_check_code(k));
  }
}

/* The design's run and metrics: its independent parts apart where that pays (run/parts.h), as `morpho
 * simulate` runs it, else whole over its true period.  out->parts: the parts it ran in (0: whole). */
static int simulate_design(mo_evaluator *E, mo_eval *out, mo_error *err) {
  mo_metrics_free(E->metrics);
  E->metrics = NULL;
  mo_run r;
  memset(&r, 0, sizeof r);
  r.spec = E->spec;
  r.model = E->model;
  r.data = E->data;
  r.metrics_only = 1;
  int used = 0;
  json_t *note = NULL; /* the summary's "parts" block: no summary here */
  int st = mo_parts_exec(&r, &used, &note, err);
  json_decref(note);
  if (st == MO_OK) out->parts = used;
  if (st != MO_OK || used) {
    E->metrics = r.metrics; /* NULL, or the parts' metrics */
    return st;
  }
  st = mo_simulate_true_period(E->spec, &E->model, &E->data, err);
  return st == MO_OK ? mo_metrics_compute(E->model, E->data, &E->metrics, err) : st;
}

int mo_evaluate(mo_evaluator *E, int comb, const double *x, mo_eval *out) {
  const mo_problem *P = E->P;
  memset(out, 0, sizeof *out);
  for (int k = 0; k < MO_METRIC_COUNT; ++k) out->metric[k] = NAN;
  E->evals++;
  mo_spec *spec = NULL;
  mo_model *model = NULL;
  int st = build_design(E, comb, x, &spec, &model, out);
  if (st != MO_OK || !model) return st;
  if ((st = adopt_model(E, spec, model)) != MO_OK) return st;
  mo_error err;
  st = simulate_design(E, out, &err);
  if (st == MO_EINTERRUPTED) return st;
  if (!E->data) return MO_ENOMEM;
  model = E->model;
  if (st == MO_OK && E->metrics->warn.lost) st = mo_fail(&err, MO_ENOMEM, "out of memory for the run's warnings");
  if (st != MO_OK) {
    E->failures++;
    fail_eval(P, out, err.msg);
    return st == MO_ENOMEM ? st : MO_OK;
  }
  out->ok = 1;
  out->cycles = E->data->stats.cycles;
  out->converged = E->data->stats.converged;
  out->residual = E->data->stats.residual;
  note_warnings(E->metrics, out);
  for (int k = 0; k < MO_METRIC_COUNT; ++k) out->metric[k] = mo_metric_get(k, model, E->data, E->metrics);
  if (!P->is_sweep) score(E, out);
  return MO_OK;
}

int mo_var_on_bound(const mo_problem *P, int k, double x) {
  const mo_var *v = &P->design.var[P->design.cont[k]];
  double u = mo_var_scale(v, x);
  return u <= MO_BOUND_TOL ? -1 : u >= 1.0 - MO_BOUND_TOL ? 1 : 0;
}

json_t *mo_bounds_json(const mo_problem *P, const double *x) {
  json_t *a = json_array();
  for (int k = 0; a && k < P->design.ncont; ++k) {
    int b = mo_var_on_bound(P, k, x[k]);
    if (!b) continue;
    const mo_var *v = &P->design.var[P->design.cont[k]];
    json_t *o = json_object();
    mo_json_put(o, "variable", json_string(v->name));
    mo_json_put(o, "bound", json_string(b < 0 ? "min" : "max"));
    mo_json_put(o, "limit", mo_json_num(b < 0 ? v->lo : v->hi));
    mo_json_put(o, "value", mo_json_num(x[k]));
    mo_json_push(a, o);
  }
  return a;
}

json_t *mo_eval_json(const mo_problem *P, const mo_eval *e) {
  json_t *o = json_object();
  mo_json_put(o, "ok", json_boolean(e->ok));
  mo_json_put(o, "objective", mo_json_num(e->f));
  mo_json_put(o, "objective_display", mo_json_num(mo_objective_display(&P->obj, e->f)));
  for (int k = 0; k < MO_METRIC_COUNT; ++k) {
    if (mo_metric_indexed(k) || k == MO_METRIC_cycles) continue;
    mo_json_put(o, mo_metric_name(k), mo_json_num(e->metric[k]));
  }
  mo_json_put(o, "cycles", json_integer(e->cycles));
  if (e->parts > 0) mo_json_put(o, "parts", json_integer(e->parts));
  if (e->ok) {
    mo_json_put(o, "converged", json_boolean(e->converged));
    mo_json_put(o, "periodic_residual", mo_json_num(e->residual));
    if (e->invalid) mo_json_put(o, "infeasible", json_string("no periodic steady state"));
    mo_json_put(o, "warning_count", json_integer(e->nwarn));
    mo_json_put(o, "warning_codes", json_string(e->warn_codes));
  }
  if (P->obj.ncons) {
    json_t *c = json_array();
    for (int k = 0; k < P->obj.ncons; ++k) {
      json_t *ck = json_object();
      mo_json_put(ck, "metric", json_string(P->obj.cons[k].name));
      mo_json_put(ck, P->obj.cons[k].geq ? ">=" : "<=", mo_json_num(P->obj.cons[k].value));
      /* not the metric's value (that is the evaluation's metric field): (bound - value) / |bound| for ">=",
       * (value - bound) / |bound| for "<=" (objective.c), raised for a run without a periodic state */
      mo_json_put(ck, "violation", mo_json_num(e->c[k]));
      mo_json_put(ck, "satisfied", json_boolean(e->c[k] <= MO_FEASIBILITY_TOL));
      mo_json_push(c, ck);
    }
    mo_json_put(o, "constraints", c);
  }
  if (!e->ok || e->invalid) mo_json_put(o, "failure", json_string(e->msg));
  return o;
}
