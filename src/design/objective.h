/*
 * design/objective.h: objectives and constraints of a search.
 *
 * Objectives (minimised internally as f, scaled to order 1):
 *   swept_area   f = -A / MO_AREA_SCALE (100 mm^2)          (maximise A)
 *   flow_rate    f = -v / MO_FLOW_SCALE (1 mm/min), v = 0.5 A / (T h)
 *                (the paper's net flow speed: efficiency 0.5, frequency
 *                1/T, channel height h)
 *   phase        without targets: f = -phi / pi with phi the inflation,
 *                deflation or smaller phase shift ("phase": ...);
 *                with targets: f = sum ((phi - phi*) / pi)^2 over the given
 *                targets (least squares)
 *   carpet_area  f = -A_mean / MO_AREA_SCALE, A_mean the mean swept area of
 *                a carpet's cilia (maximise it)
 *   carpet_phase without a target: f = -phi_row / pi, phi_row the mean
 *                neighbour phase shift along the carpet's rows; with one
 *                ("targets": {"carpet_row_phase_rad": phi*}):
 *                f = ((phi_row - phi*) / pi)^2
 * An objective with targets is the same least squares whatever its kind
 * (mo_objective_value); its kind only says which metrics they may name.
 * plus, optionally, w (1 - U) with U = smallest / largest array stroke
 * ("stroke_uniformity": {"weight": w}).  Constraints are metric >= or <=
 * value (analysis/metric.h), as c = (value - metric) / s <= 0 (or the
 * reverse), s = |value| (1 if value is 0).  A constraint counts as met
 * within MO_FEASIBILITY_TOL.
 * Adding an objective: one X(...) line and its value and display functions
 * in objective.c.
 */
#ifndef MORPHO_DESIGN_OBJECTIVE_H
#define MORPHO_DESIGN_OBJECTIVE_H

#include "analysis/analysis.h"
#include "analysis/metric.h"
#include "engine/data.h"
#include "engine/model.h"

/* X(id, name, scene block it needs, display label, label with targets (NULL: it takes none), the metrics
 *   "targets" may name (-1: none; every one a phase in rad, so its error is scaled by pi)) */
#define MO_OBJECTIVE_LIST(X)                                                                                    \
  X(AREA, swept_area, "cilium", "swept area (mm^2)", NULL, -1, -1)                                              \
  X(FLOW, flow_rate, "cilium", "net flow speed (mm/min)", NULL, -1, -1)                                         \
  X(PHASE, phase, "array", "phase shift (pi rad)", "phase error sum ((phi - phi*)/pi)^2",                      \
    MO_METRIC_phase_inflation_rad, MO_METRIC_phase_deflation_rad)                                             \
  X(CARPET_AREA, carpet_area, "carpet", "mean swept area of the carpet's cilia (mm^2)", NULL, -1, -1)          \
  X(CARPET_PHASE, carpet_phase, "carpet", "row phase shift of the carpet (pi rad)",                           \
    "row phase error ((phi - phi*)/pi)^2", MO_METRIC_carpet_row_phase_rad, -1)

/** Most targets an objective takes (the metric columns of MO_OBJECTIVE_LIST). */
#define MO_MAX_TARGETS 2

/** A target of a least-squares objective: a metric (MO_METRIC_*, a phase in rad) and its value. */
typedef struct mo_target {
  int metric;
  double value;
} mo_target;

/** Objective kinds. */
typedef enum mo_obj_kind {
#define MO_OBJECTIVE_ENUM(id, name, needs, label, lsq_label, t0, t1) MO_OBJ_##id,
  MO_OBJECTIVE_LIST(MO_OBJECTIVE_ENUM)
#undef MO_OBJECTIVE_ENUM
  MO_OBJ_COUNT
} mo_obj_kind;

/** Scale of the swept-area objective: 100 mm^2, in m^2. */
#define MO_AREA_SCALE 1e-4
/** Scale of the flow-rate objective: 1 mm/min, in m/s. */
#define MO_FLOW_SCALE (1e-3 / 60.0)
/** A constraint value c <= this counts as satisfied (c is relative to the bound). */
#define MO_FEASIBILITY_TOL 1e-6
/** Most constraints a problem may have. */
#define MO_MAX_CONS 16

/** Which phase shift a phase objective maximises. */
typedef enum mo_phase_which { MO_PHASE_MIN, MO_PHASE_INFLATION, MO_PHASE_DEFLATION } mo_phase_which;

/** A constraint metric >= value or metric <= value. */
typedef struct mo_constraint {
  char name[64];      /**< metric name as written */
  mo_metric_ref ref;  /**< parsed metric */
  int geq;            /**< 1: metric >= value; 0: metric <= value */
  double value;       /**< bound */
} mo_constraint;

/** The objective and constraints. */
typedef struct mo_objective {
  mo_obj_kind kind;
  mo_phase_which which;          /**< phase objectives without targets */
  int ntarget;                   /**< targets (0: the quantity is maximised) */
  mo_target target[MO_MAX_TARGETS];
  double uniformity_weight;      /**< weight of 1 - stroke uniformity */
  int ncons;
  mo_constraint cons[MO_MAX_CONS];
} mo_objective;

/** The objective of a name, or -1. */
int mo_objective_parse(const char *name);

/** Name of an objective kind. */
const char *mo_objective_name(int kind);

/** The scene block it needs ("cilium", "array" or "carpet"; a carpet may also come from a pattern). */
const char *mo_objective_needs(int kind);

/** The names as text: "\"swept_area\", \"flow_rate\", ...". */
const char *mo_objective_names(void);

/** The metric that target k of an objective kind may name (MO_METRIC_*), or -1 (k < MO_MAX_TARGETS). */
int mo_objective_target_metric(int kind, int k);

/** Whether f is a least-squares error against targets (minimised as shown) rather than a quantity maximised. */
int mo_objective_least_squares(const mo_objective *obj);

/** Objective value f of a run's metrics (NaN if the run does not define it). */
double mo_objective_value(const mo_objective *obj, const mo_model *m, const mo_data *d, const mo_metrics *mt);

/** Constraint values c[k] of a run (MO_PENALTY where a metric is undefined). */
void mo_constraint_values(const mo_objective *obj, const mo_model *m, const mo_data *d, const mo_metrics *mt, double *c);

/** The largest constraint value (0 without constraints). */
double mo_constraint_violation(const mo_objective *obj, const double *c);

/**
 * The maximised quantity in report units, from f: mm^2 (swept_area,
 * carpet_area), mm/min (flow_rate), pi rad (phase and carpet_phase without
 * targets); f itself for least squares.
 */
double mo_objective_display(const mo_objective *obj, double f);

/** Label of that quantity, e.g. "swept area (mm^2)". */
const char *mo_objective_label(const mo_objective *obj);

#endif
