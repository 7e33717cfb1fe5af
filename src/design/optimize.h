/*
 * design/optimize.h: derivative-free design optimisation with NLopt.
 *
 * Method.  Every combination of the categorical variables gets its own
 * continuous search; each search is a multistart: `starts` points of a
 * Sobol sequence (GSL, skipping its first point) over the scaled box
 * [0, 1]^n, each the initial point of one NLopt run (a local algorithm, or
 * a global one whose random generator is seeded with seed + task number).
 * With constraints, algorithms without constraint support run inside
 * NLopt's augmented Lagrangian (AUGLAG).  The (combination, start) tasks are
 * spread over worker threads; each worker owns an evaluator (its own scene
 * copy, model, data, SUNDIALS context and GSL accelerators) and its own
 * nlopt_opt.  Results are stored by task number and reduced in task order,
 * so the optimum does not depend on the number of threads or on the order
 * in which tasks finish.  The best design is the feasible one with the
 * lowest objective (lowest constraint violation if none is feasible).
 * Stopping: max_evals per task, xtol_rel / ftol_rel, max_time for the whole
 * search, or the interrupt flag (Ctrl-C), which stops every run with
 * nlopt_force_stop and keeps the best design found so far.
 */
#ifndef MORPHO_DESIGN_OPTIMIZE_H
#define MORPHO_DESIGN_OPTIMIZE_H

#include "design/problem.h"
#include "base/error.h"
#include "morpho/search.h"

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
  int ran;              /**< the task ran (not cut off by an interrupt) */
  double wall_s;        /**< wall time of the task, s */
} mo_task_result;

/** The whole search. */
struct mo_opt_result {
  int ncont;              /**< continuous variables */
  int ntask;              /**< combinations x starts */
  int starts;             /**< starts per combination */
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

/** Label of a combination of categorical values, e.g. "M+NM-high" ("-" without any). */
void mo_opt_comb_label(const mo_problem *P, int comb, char *buf, size_t len);

#endif
