/* design/objective.c: objective values and constraints (see design/objective.h). */
#include "design/objective.h"

#include <math.h>
#include <string.h>

#include "design/problem.h"

/* ---- the objectives: value f (minimised) and display ----------------------------- */

static double value_swept_area(const mo_objective *o, const mo_metrics *mt) {
  (void)o;
  return mt->has_cilium ? -mt->area / MO_AREA_SCALE : NAN;
}
static double display_swept_area(const mo_objective *o, double f) {
  (void)o;
  return -f * 100.0; /* mm^2: f is in units of MO_AREA_SCALE = 100 mm^2 */
}

static double value_flow_rate(const mo_objective *o, const mo_metrics *mt) {
  (void)o;
  return mt->has_cilium ? -mt->flow_speed / MO_FLOW_SCALE : NAN;
}
static double display_flow_rate(const mo_objective *o, double f) {
  (void)o;
  return -f; /* mm/min */
}

static double value_phase(const mo_objective *o, const mo_metrics *mt) {
  if (!mt->has_array) return NAN;
  double phi = o->which == MO_PHASE_INFLATION   ? mt->phase_inflation
               : o->which == MO_PHASE_DEFLATION ? mt->phase_deflation
                                                : fmin(mt->phase_inflation, mt->phase_deflation);
  return -phi / M_PI;
}
static double display_phase(const mo_objective *o, double f) {
  (void)o;
  return -f;
}

static double value_carpet_area(const mo_objective *o, const mo_metrics *mt) {
  (void)o;
  return mt->has_carpet ? -mt->carpet.area_mean / MO_AREA_SCALE : NAN;
}
static double display_carpet_area(const mo_objective *o, double f) { return display_swept_area(o, f); }

static double value_carpet_phase(const mo_objective *o, const mo_metrics *mt) {
  (void)o;
  return mt->has_carpet ? -mt->carpet.row_phase / M_PI : NAN;
}
static double display_carpet_phase(const mo_objective *o, double f) { return display_phase(o, f); }

/* The least squares of an objective with targets: sum ((phi - phi*) / pi)^2, in the order they were read. */
static double target_error(const mo_objective *o, const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  double f = 0.0;
  for (int k = 0; k < o->ntarget; ++k) f += pow((mo_metric_get(o->target[k].metric, m, d, mt) - o->target[k].value) / M_PI, 2);
  return f;
}

/* ---- the registry ------------------------------------------------------------------- */

typedef struct objective_info {
  const char *name, *needs, *label, *lsq_label;
  int targets[MO_MAX_TARGETS];
  double (*value)(const mo_objective *o, const mo_metrics *mt);
  double (*display)(const mo_objective *o, double f);
} objective_info;

static const objective_info objectives[MO_OBJ_COUNT] = {
#define MO_OBJECTIVE_INFO(id, name, needs, label, lsq_label, t0, t1) {#name, needs, label, lsq_label, {t0, t1}, value_##name, display_##name},
    MO_OBJECTIVE_LIST(MO_OBJECTIVE_INFO)
#undef MO_OBJECTIVE_INFO
};

static const char objective_names[] =
#define MO_OBJECTIVE_TEXT(id, name, needs, label, lsq_label, t0, t1) ", \"" #name "\""
    MO_OBJECTIVE_LIST(MO_OBJECTIVE_TEXT)
#undef MO_OBJECTIVE_TEXT
    ;

int mo_objective_parse(const char *name) {
  for (int k = 0; k < MO_OBJ_COUNT; ++k)
    if (!strcmp(objectives[k].name, name)) return k;
  return -1;
}

const char *mo_objective_name(int kind) { return kind >= 0 && kind < MO_OBJ_COUNT ? objectives[kind].name : "?"; }

const char *mo_objective_needs(int kind) { return kind >= 0 && kind < MO_OBJ_COUNT ? objectives[kind].needs : ""; }

const char *mo_objective_names(void) { return objective_names + 2; }

int mo_objective_target_metric(int kind, int k) {
  return kind >= 0 && kind < MO_OBJ_COUNT && k >= 0 && k < MO_MAX_TARGETS ? objectives[kind].targets[k] : -1;
}

int mo_objective_least_squares(const mo_objective *o) { return o->ntarget > 0; }

double mo_objective_value(const mo_objective *o, const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  double f = o->ntarget > 0 ? target_error(o, m, d, mt) : objectives[o->kind].value(o, mt);
  if (o->uniformity_weight > 0.0) {
    double U = mo_metric_get(MO_METRIC_stroke_uniformity, m, d, mt);
    f += o->uniformity_weight * (1.0 - (isfinite(U) ? U : 0.0));
  }
  return f;
}

void mo_constraint_values(const mo_objective *o, const mo_model *m, const mo_data *d, const mo_metrics *mt, double *c) {
  for (int k = 0; k < o->ncons; ++k) {
    const mo_constraint *cn = &o->cons[k];
    double v = mo_metric_value(&cn->ref, m, d, mt);
    double s = fabs(cn->value) > 1e-300 ? fabs(cn->value) : 1.0;
    c[k] = isfinite(v) ? (cn->geq ? (cn->value - v) / s : (v - cn->value) / s) : MO_PENALTY;
  }
}

double mo_constraint_violation(const mo_objective *o, const double *c) {
  double v = -INFINITY;
  for (int k = 0; k < o->ncons; ++k)
    if (c[k] > v) v = c[k];
  return o->ncons ? v : 0.0;
}

double mo_objective_display(const mo_objective *o, double f) { return o->ntarget > 0 ? f : objectives[o->kind].display(o, f); }

const char *mo_objective_label(const mo_objective *o) {
  if (o->uniformity_weight > 0.0) return "objective (scaled, with the stroke-uniformity term)";
  if (o->ntarget > 0) return objectives[o->kind].lsq_label;
  return objectives[o->kind].label;
}
