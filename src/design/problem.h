/*
 * design/problem.h: a design problem (scene + design space + objective) and
 * the per-thread evaluator that simulates one design.
 *
 * Objectives (all minimised internally as f, scaled to order 1):
 *   swept_area   f = -A / (100 mm^2)                        (maximise A)
 *   flow_rate    f = -v / (1 mm/min), v = 0.5 A / (T h)     (the paper's net
 *                flow speed: efficiency 0.5, frequency 1/T, channel height h)
 *   phase        without targets: f = -phi / pi with phi the inflation,
 *                deflation or smaller phase shift ("phase": ...);
 *                with targets: f = sum ((phi - phi*) / pi)^2 over the given
 *                targets (least squares)
 * plus, optionally, w (1 - U) with U = smallest / largest array stroke
 * ("stroke_uniformity": {"weight": w}).  Constraints are metric >= or <=
 * value (analysis/metric.h names), as c(x) = (value - metric)/s <= 0 (or the
 * reverse), s = max(|value|, 1e-300).  A design whose simulation fails gets
 * the finite penalty f = MO_PENALTY and infeasible constraints; it is
 * counted, never NaN or Inf.
 */
#ifndef MORPHO_PROBLEM_H
#define MORPHO_PROBLEM_H

#include <jansson.h>
#include <signal.h>

#include "analysis/analysis.h"
#include "engine/data.h"
#include "design/design.h"
#include "base/jsonloc.h"
#include "analysis/metric.h"
#include "engine/model.h"
#include "load/spec.h"
#include "morpho/status.h"

/** Objective value of a failed simulation (finite, far above any real f). */
#define MO_PENALTY 1e3

/** Most constraints a problem may have. */
#define MO_MAX_CONS 16

/** Objective kinds. */
typedef enum mo_obj_kind { MO_OBJ_AREA, MO_OBJ_FLOW, MO_OBJ_PHASE } mo_obj_kind;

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
  int has_target_inf, has_target_def;
  double target_inf, target_def; /**< rad */
  double uniformity_weight;      /**< weight of 1 - stroke uniformity */
  int ncons;
  mo_constraint cons[MO_MAX_CONS];
} mo_objective;

/** Optimiser settings (the optimize block; the command line overrides). */
typedef struct mo_opt_settings {
  char algorithm[32];   /**< NLopt name without "NLOPT_", e.g. "LN_BOBYQA" */
  char local[32];       /**< local algorithm for MLSL / AUGLAG */
  int starts;           /**< multistart points (Sobol) per combination */
  unsigned seed;        /**< seed (start k uses seed + k) */
  int max_evals;        /**< evaluations per start */
  double max_time;      /**< wall-clock limit of the whole search, s (0: none) */
  double xtol_rel;      /**< relative tolerance on the scaled variables */
  double ftol_rel;      /**< relative tolerance on f */
  double initial_step;  /**< initial step in the scaled box */
} mo_opt_settings;

/** An immutable design problem shared by every worker. */
typedef struct mo_problem {
  char *file;            /**< scene file */
  json_t *scene;         /**< the scene without its optimize/sweep blocks */
  json_t *block;         /**< the optimize or sweep block */
  mo_jsonloc *loc;       /**< positions in the scene file */
  mo_curve_cache *cache; /**< every curve any design needs, frozen */
  mo_design design;      /**< variables */
  mo_objective obj;      /**< objective (optimize) */
  mo_opt_settings set;   /**< settings (optimize) */
  int is_sweep;          /**< loaded from a sweep block */
  char ref_scene[4096];  /**< sweep: reference scene for a normalised column ("" none) */
  char ref_metric[64];   /**< its metric */
  mo_metric_ref ref_ref;
  int nmetrics;          /**< sweep: metrics written as columns */
  char metric_name[16][64];
  mo_metric_ref metric[16];
} mo_problem;

/** One evaluated design. */
typedef struct mo_eval {
  int ok;                   /**< simulation succeeded */
  double f;                 /**< objective (MO_PENALTY if failed) */
  double c[MO_MAX_CONS];    /**< constraint values (<= 0 feasible) */
  double area, flow_speed;  /**< m^2, m/s (NaN if no cilium) */
  double phase_inf, phase_def; /**< rad (NaN if no array) */
  double stroke_ratio, uniformity; /**< array strokes last/first, min/max */
  double period;            /**< s */
  int cycles;               /**< cycles simulated */
  char msg[MO_ERROR_MAX];     /**< failure message */
} mo_eval;

/**
 * Load a scene file with its "optimize" (sweep = 0) or "sweep" (sweep = 1)
 * block.  Input errors are MO_ESCENE with located messages.
 */
int mo_problem_load(const char *path, int sweep, mo_problem **out, mo_error *err);

/** Free a problem; NULL is a no-op. */
void mo_problem_free(mo_problem *P);

/** Parse an NLopt algorithm name ("LN_BOBYQA" or "NLOPT_LN_BOBYQA"); -1 if unknown. */
int mo_algorithm_parse(const char *name);

/** Per-thread evaluator: its own scene copy, spec, model and data. */
typedef struct mo_evaluator {
  const mo_problem *P;
  mo_spec *spec;
  mo_model *model;
  mo_data *data;
  mo_metrics *metrics;
  volatile sig_atomic_t *interrupt; /**< checked by the simulator (may be NULL) */
  long evals, failures;
} mo_evaluator;

/** Make an evaluator (in the thread that will use it). */
int mo_evaluator_make(const mo_problem *P, mo_evaluator **out, mo_error *err);

/** Free an evaluator; NULL is a no-op. */
void mo_evaluator_free(mo_evaluator *E);

/**
 * Evaluate the design (combination comb, continuous physical values x).
 * A failed simulation is not an error: out->ok = 0, out->f = MO_PENALTY.
 * Returns MO_EINTERRUPTED if interrupted, MO_ENOMEM / MO_EINTERNAL on
 * internal failures, else MO_OK.  E->model / E->metrics describe the last
 * successful evaluation.
 */
int mo_evaluate(mo_evaluator *E, int comb, const double *x, mo_eval *out);

/**
 * The scene tree of a design (a new reference), e.g. for best-scene.json.
 */
json_t *mo_problem_scene_of(const mo_problem *P, int comb, const double *x);

/** Objective value of a run's metrics (exposed for reports and tests). */
double mo_objective_value(const mo_objective *obj, const mo_model *m, const mo_data *d, const mo_metrics *mt);

/**
 * The maximised quantity in report units, from f: mm^2 (swept_area), mm/min
 * (flow_rate), pi rad (phase without targets); f itself for least squares.
 */
double mo_objective_display(const mo_objective *obj, double f);

/** Label of that quantity, e.g. "swept area (mm^2)". */
const char *mo_objective_label(const mo_objective *obj);

#endif
