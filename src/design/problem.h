/*
 * design/problem.h: a design problem (scene + design space + objective) and
 * the per-thread evaluator that simulates one design.
 *
 * The problem is loaded once and shared read-only by every worker: the
 * scene tree without its optimize/sweep block, the design variables
 * (design/design.h), the objective and constraints (design/objective.h) or
 * the sweep's columns, and every curve any design needs, loaded up front
 * and frozen.  Each worker makes its own evaluator, which turns a design
 * into a scene tree, a spec, a model and a run on its own data.  A design
 * whose simulation fails gets the finite penalty f = MO_PENALTY and
 * infeasible constraints; it is counted, never NaN or Inf.
 */
#ifndef MORPHO_DESIGN_PROBLEM_H
#define MORPHO_DESIGN_PROBLEM_H

#include <jansson.h>

#include "analysis/analysis.h"
#include "analysis/metric.h"
#include "base/error.h"
#include "base/jsonloc.h"
#include "design/design.h"
#include "design/objective.h"
#include "engine/data.h"
#include "engine/model.h"
#include "load/spec.h"
#include "morpho/hooks.h"
#include "morpho/search.h"

/** Objective value of a failed simulation (finite, far above any real f). */
#define MO_PENALTY 1e3

/* An evaluation without a periodic state (and without
 * "simulate.allow_unconverged") is no valid design: it is infeasible with
 * the violation MO_UNCONVERGED_VIOLATION + log10(residual / periodic_tol)
 * (at least 1, far above MO_FEASIBILITY_TOL) and its objective is
 * MO_UNCONVERGED_F + the same logarithm: above any converged design's f
 * (objectives are scaled to order 1, design/objective.h) and below a failed
 * run's MO_PENALTY, so that the search is steered from failures toward
 * convergence and never prefers a transient. */
#define MO_UNCONVERGED_F 10.0
#define MO_UNCONVERGED_VIOLATION 1.0

/* A failed evaluation (no simulation, or an undefined objective) is
 * infeasible with this violation, above any unconverged one (its excess is
 * a logarithm, tens at most), so that no valid design, converged or not,
 * ever loses to a failure; with constraints a failure's c[k] = MO_PENALTY
 * already gives it. */
#define MO_FAILED_VIOLATION MO_PENALTY

/** Most metrics a sweep writes as columns. */
#define MO_MAX_SWEEP_METRICS 16
/* Variables of a sweep: a line or a grid. */
#define MO_MAX_SWEEP_VARS 2

/** Optimiser settings (the optimize block; the command line overrides). */
/* The largest seed, of the block and of --seed alike: the seed is a 32-bit unsigned (NLopt's nlopt_srand
 * takes an unsigned long, the Sobol shift is drawn from it). */
#define MO_SEED_MAX 4294967295L

typedef struct mo_opt_settings {
  int algorithm;        /**< design/algorithm.h id */
  int local;            /**< local algorithm for MLSL (an id) */
  int strategy;         /**< design/optimize.h mo_strategy ("strategy"; default race) */
  int starts;           /**< fixed strategy: multistart points (Sobol) per combination */
  long max_total_evals; /**< evaluations of the whole search (0: the strategy's default) */
  unsigned seed;        /**< rotates the Sobol starts; task k's stochastic algorithm uses seed + k; 0..MO_SEED_MAX */
  int max_evals;        /**< evaluations per start */
  double max_time;      /**< wall-clock limit of the whole search, s (0: none) */
  double xtol_rel;      /**< relative tolerance on the scaled variables */
  double ftol_rel;      /**< relative tolerance on f */
  double initial_step;  /**< initial step in the scaled box */
} mo_opt_settings;

/** An immutable design problem shared by every worker. */
struct mo_problem {
  char *file;            /**< scene file */
  json_t *scene;         /**< the scene without its optimize/sweep blocks */
  json_t *block;         /**< the optimize or sweep block */
  mo_jsonloc *loc;       /**< positions in the scene file */
  mo_curve_cache *cache; /**< every curve any design needs, frozen */
  mo_design design;      /**< variables */
  mo_objective obj;      /**< objective (optimize) */
  mo_opt_settings set;   /**< settings (optimize) */
  int is_sweep;          /**< loaded from a sweep block */
  int has_cilium, has_array, has_carpet; /**< the scene's analysis blocks (a carpet: its block or pattern) */
  char ref_scene[4096];  /**< sweep: reference scene for a normalised column ("" none) */
  char ref_metric[64];   /**< its metric */
  mo_metric_ref ref_ref;
  int nmetrics;          /**< sweep: metrics written as columns */
  char metric_name[MO_MAX_SWEEP_METRICS][64];
  mo_metric_ref metric[MO_MAX_SWEEP_METRICS];
};

/** One evaluated design. */
typedef struct mo_eval {
  int ok;                         /**< simulation succeeded */
  double f;                       /**< objective (MO_PENALTY if failed) */
  double c[MO_MAX_CONS];          /**< constraint values (<= 0 feasible) */
  double metric[MO_METRIC_COUNT]; /**< every metric (indexed ones: element 0); NaN if undefined */
  int cycles;                     /**< cycles simulated (0 if it failed) */
  int parts;                      /**< independent parts it was integrated in, apart (0: whole; run/parts.h) */
  int converged;                  /**< the run reached its periodic state */
  double residual;                /**< its periodic residual */
  int invalid;                    /**< not converged and not allowed to be: infeasible (MO_UNCONVERGED_*) */
  double excess;                  /**< then log10(residual / periodic_tol), at least 0 */
  int nwarn;                      /**< warnings of the run (engine/check.h) */
  char warn_codes[256];           /**< their distinct codes, ";"-separated */
  char msg[MO_ERROR_MAX];         /**< failure message */
} mo_eval;

/** Per-thread evaluator: its own scene copy, spec, model and data. */
typedef struct mo_evaluator {
  const mo_problem *P;
  mo_spec *spec;
  mo_model *model;
  mo_data *data;
  mo_metrics *metrics;
  mo_interrupt *interrupt; /**< checked by the simulator (may be NULL) */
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

/** The largest constraint value of an evaluation: MO_UNCONVERGED_VIOLATION and more if invalid, MO_FAILED_VIOLATION if failed. */
double mo_eval_violation(const mo_problem *P, const mo_eval *e);

/* A continuous variable within MO_BOUND_TOL of a bound in the scaled box
 * [0, 1] ends on it: the default xtol_rel is 1e-4, so an optimum pressed
 * against a bound stops within a few xtol of it; 1e-3 leaves a margin. */
#define MO_BOUND_TOL 1e-3

/** Whether continuous variable k (0..ncont-1) at physical value x ends on a bound: -1 lower, +1 upper, 0 neither. */
int mo_var_on_bound(const mo_problem *P, int k, double x);

/** The continuous variables of x that end on a bound, as [{variable, bound, value}] (a new reference). */
json_t *mo_bounds_json(const mo_problem *P, const double *x);

/** The scene tree of a design (a new reference), e.g. for best-scene.json. */
json_t *mo_problem_scene_of(const mo_problem *P, int comb, const double *x);

/** An evaluation record as JSON: ok, objective, every metric, constraints, failure. */
json_t *mo_eval_json(const mo_problem *P, const mo_eval *e);

#endif
