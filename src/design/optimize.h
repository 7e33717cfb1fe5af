/*
 * design/optimize.h: derivative-free design optimisation with NLopt.
 *
 * Method.  Every combination of the categorical variables gets its own
 * continuous search; each search is a multistart: start k of every
 * combination starts from point k of a Sobol sequence (GSL, skipping its
 * first point) over the scaled box [0, 1]^n, rotated modulo 1 by a shift
 * drawn from the seed (Cranley-Patterson), the initial point of one NLopt
 * run (a local algorithm, or a global one whose random generator is seeded
 * with seed + task number).  The starts run in rounds (design/race.h): the
 * race strategy (default) gives more starts to the combinations still in
 * contention and stops by the Boender-Rinnooy Kan rule; the fixed strategy
 * runs `starts` starts per combination in one round.  Each round is one
 * batch of independent tasks dispatched by run_batch(); its results are
 * stored by task number and read in task order.
 * With constraints, algorithms without constraint support run inside
 * NLopt's augmented Lagrangian (AUGLAG).  The (combination, start) tasks are
 * spread over worker threads; each worker owns an evaluator (its own scene
 * copy, model, data, SUNDIALS context and GSL accelerators) and its own
 * nlopt_opt.  Results are stored by task number and reduced in task order,
 * so the optimum does not depend on the number of threads or on the order
 * in which tasks finish.  The best design is the feasible one with the
 * lowest objective (lowest constraint violation if none is feasible).
 * Stopping: max_evals per task, xtol_rel / ftol_rel; for the whole search
 * the race's stopping rule, max_total_evals (checked between rounds; a last
 * round is cut to fit), max_time, or the interrupt flag (Ctrl-C), which
 * stops every run with nlopt_force_stop and keeps the best design found so
 * far.  optimum.json names the reason ("stop").
 */
#ifndef MORPHO_DESIGN_OPTIMIZE_H
#define MORPHO_DESIGN_OPTIMIZE_H

#include "design/problem.h"
#include "base/error.h"
#include "design/race.h"
#include "morpho/search.h"

/* X(id, name in optimum.json, what it means) */
#define MO_STOP_LIST(X)                                                                                   \
  X(RULE, "stopping_rule", "every combination in contention met the stopping rule (unfound basins)")   \
  X(STARTS, "starts", "the fixed number of starts per combination ran")                                \
  X(BUDGET, "max_total_evals", "the budget of evaluations was spent")                                  \
  X(TIME, "max_time", "the wall-clock limit was reached")                                              \
  X(INTERRUPTED, "interrupted", "interrupted (Ctrl-C)")

typedef enum mo_stop_reason {
#define MO_STOP_ENUM(id, name, what) MO_STOP_##id,
  MO_STOP_LIST(MO_STOP_ENUM)
#undef MO_STOP_ENUM
} mo_stop_reason;

/* X(id, name) */
#define MO_STRATEGY_LIST(X) \
  X(RACE, "race")           \
  X(FIXED, "fixed")

typedef enum mo_strategy {
#define MO_STRATEGY_ENUM(id, name) MO_STRATEGY_##id,
  MO_STRATEGY_LIST(MO_STRATEGY_ENUM)
#undef MO_STRATEGY_ENUM
  MO_STRATEGY_COUNT
} mo_strategy;

/** The strategy of a name, or -1. */
int mo_strategy_parse(const char *name);

/** Name of a strategy. */
const char *mo_strategy_name(int s);

/** The strategy names as a NULL-terminated list. */
const char *const *mo_strategy_name_list(void);

/** One (combination, start) run. */
typedef struct mo_task_result {
  int comb, start;      /**< combination and start number */
  double *u0;           /**< start point, scaled */
  double *x_best;       /**< best point, physical */
  double f_best;        /**< its objective */
  double viol_best;     /**< its largest constraint value (<= 0 feasible) */
  mo_eval best;         /**< its evaluation */
  int nlopt_code;       /**< NLopt's return code */
  long evals, failures; /**< evaluations and failed simulations */
  int nhist, hcap;      /**< history of every evaluation */
  double *hf;           /**< objective per evaluation */
  double *hx;           /**< variables per evaluation (nhist x ncont, physical) */
  double *hv;           /**< largest constraint value per evaluation (<= 0 feasible) */
  int ran;              /**< the task ran (not cut off by an interrupt) */
  int round;            /**< round it ran in (1, 2, ...) */
  long cap;             /**< evaluations it may use (max_evals, less in a last round cut to the budget) */
  double wall_s;        /**< wall time of the task, s */
} mo_task_result;

/** The whole search. */
struct mo_opt_result {
  int ncont;              /**< continuous variables */
  int ntask;              /**< tasks run, over every round */
  int starts;             /**< fixed strategy: starts per combination */
  int strategy;           /**< mo_strategy */
  long budget;            /**< max_total_evals (0: none) */
  int rounds;             /**< rounds run */
  mo_stop_reason stop;    /**< why it stopped */
  mo_race race;           /**< per combination: starts, basins, state */
  mo_task_result *task;   /**< by task number */
  int best;               /**< best task (-1 if none ran) */
  long evals, failures;   /**< totals */
  double wall_s;          /**< wall time of the search */
  int threads;            /**< worker threads used */
  int interrupted;        /**< stopped by the interrupt flag */
  int timed_out;          /**< stopped by max_time */
  char algorithm[32];     /**< algorithm used (after AUGLAG wrapping: the inner one) */
  int auglag;             /**< wrapped in AUGLAG */
  unsigned seed;          /**< seed used */
};

/* mo_optimize, mo_opt_result_free, mo_opt_json, mo_opt_history_csv and
 * mo_opt_write: morpho/search.h. */

/**
 * Write optimum.json, history.csv, best-scene.json and convergence.png
 * (skipped without gnuplot) into dir.  timings = 0 leaves wall times out of
 * optimum.json (for byte-stable comparisons).  gnuplot's own messages go to
 * hooks (may be NULL).
 */
int mo_opt_write_files(const mo_problem *P, const mo_opt_result *R, const char *dir, int timings, const mo_hooks *hooks,
                       mo_error *err);

/** The best task of combination comb, or -1 if none of its tasks ran. */
int mo_opt_comb_best(const mo_opt_result *R, int comb);

/** Name of a stop reason. */
const char *mo_stop_name(mo_stop_reason s);

/** Label of a combination of categorical values, e.g. "M+NM-high" ("-" without any). */
void mo_opt_comb_label(const mo_problem *P, int comb, char *buf, size_t len);

#endif
