/*
 * morpho/search.h: design searches: sweeps and optimisation.
 *
 * A problem is a scene with an "optimize" or a "sweep" block (README,
 * "Designs"): design variables named by scene paths, an objective and
 * constraints, or a grid.
 *
 *   mo_problem *P;  mo_problem_load("opt.json", MO_PROBLEM_OPTIMIZE, &P, &err);
 *   mo_optimize_options o = mo_default_optimize_options();
 *   mo_opt_result *R;  mo_optimize(P, &o, &R, &err);
 *   mo_opt_write(P, R, "out", &err);     // optimum.json, history.csv, best-scene.json
 *
 * Searches run on worker threads; each worker owns its own model and data.
 * Results are stored by task number and reduced in task order, so they are
 * the same bit for bit with any number of threads, and of MPI ranks when
 * the program runs under mpirun (README, "Distributed runs").  With a
 * journal, each finished task is recorded as it finishes, and resume = 1
 * continues an interrupted run from it, with the same results.
 */
#ifndef MORPHO_SEARCH_H
#define MORPHO_SEARCH_H

#include <stddef.h>

#include "morpho/export.h"
#include "morpho/hooks.h"
#include "morpho/status.h"

MO_BEGIN_DECLS

/** A design problem (opaque, immutable once loaded). */
typedef struct mo_problem mo_problem;

/** Which block a problem is read from. */
typedef enum mo_problem_kind {
  MO_PROBLEM_OPTIMIZE, /**< the "optimize" block */
  MO_PROBLEM_SWEEP     /**< the "sweep" block */
} mo_problem_kind;

/** Read a scene file with its optimize or sweep block. */
MO_API int mo_problem_load(const char *path, mo_problem_kind kind, mo_problem **out, mo_error *err);

/** The same from JSON text (origin as for mo_scene_parse). */
MO_API int mo_problem_parse(const char *json, size_t len, const char *origin, mo_problem_kind kind,
                            mo_problem **out, mo_error *err);

/** Free a problem; NULL is a no-op. */
MO_API void mo_problem_free(mo_problem *problem);

/** The scene's name. */
MO_API const char *mo_problem_name(const mo_problem *problem);

/* ---- sweeps ----------------------------------------------------------------- */

/** A finished sweep (opaque). */
typedef struct mo_sweep_result mo_sweep_result;

/** Options of a sweep. */
typedef struct mo_sweep_options {
  int threads;    /**< worker threads (default 2) */
  mo_hooks hooks; /**< progress, log and interrupt */
  const char *journal; /**< task journal to write (NULL: none), e.g. "DIR/journal.txt" */
  int resume;          /**< skip the tasks finished in the journal (refused if it is another scene's) */
} mo_sweep_options;

/** Defaults: 2 threads, no hooks. */
MO_API mo_sweep_options mo_default_sweep_options(void);

/** Evaluate the grid. */
MO_API int mo_sweep(const mo_problem *problem, const mo_sweep_options *options, mo_sweep_result **out,
                    mo_error *err);

/** Free a sweep result; NULL is a no-op. */
MO_API void mo_sweep_result_free(mo_sweep_result *result);

/** Points of the grid. */
MO_API int mo_sweep_point_count(const mo_sweep_result *result);

/**
 * The table as CSV text (the contents of sweep.csv) into buf; returns the
 * length of the whole text (a call with cap 0 sizes buf); 0 (and "") when
 * out of memory for it (the text is never empty: it has a header).
 */
MO_API size_t mo_sweep_csv(const mo_problem *problem, const mo_sweep_result *result, char *buf, size_t cap);

/** Write sweep.csv and sweep.png (without gnuplot: the CSV only) into dir. */
MO_API int mo_sweep_write(const mo_problem *problem, const mo_sweep_result *result, const char *dir, mo_error *err);

/* ---- optimisation -------------------------------------------------------------- */

/** A finished search (opaque). */
typedef struct mo_opt_result mo_opt_result;

/** Options of a search; zero and NULL fields keep the block's settings. */
typedef struct mo_optimize_options {
  int threads;           /**< worker threads (default 2) */
  int seed_set;          /**< override the block's seed with seed */
  unsigned seed;
  int starts;            /**< fixed strategy: starts per combination (given alone, it selects the fixed strategy) */
  int max_evals;         /**< evaluations per start */
  double max_time;       /**< wall-clock limit of the search, s */
  const char *algorithm; /**< NLopt algorithm name, e.g. "LN_BOBYQA" */
  mo_hooks hooks;        /**< progress, log and interrupt */
  const char *journal;   /**< task journal to write (NULL: none), e.g. "DIR/journal.txt" */
  int resume;            /**< skip the tasks finished in the journal (refused if it is another scene's) */
  const char *strategy;  /**< "race" (adaptive starts, stopping rule) or "fixed" (starts per combination) */
  long max_total_evals;  /**< evaluations of the whole search (the outer budget) */
} mo_optimize_options;

/** Defaults: 2 threads, the block's settings, no hooks. */
MO_API mo_optimize_options mo_default_optimize_options(void);

/** Run the search. */
MO_API int mo_optimize(const mo_problem *problem, const mo_optimize_options *options, mo_opt_result **out,
                       mo_error *err);

/** Free a search result; NULL is a no-op. */
MO_API void mo_opt_result_free(mo_opt_result *result);

/**
 * The search as JSON text (the contents of optimum.json) into buf; returns
 * the length of the whole text (a call with cap 0 sizes buf); 0 (and "")
 * when out of memory for it (the text is never empty).
 */
MO_API size_t mo_opt_json(const mo_problem *problem, const mo_opt_result *result, char *buf, size_t cap);

/** Every evaluation as CSV text (history.csv), as mo_opt_json. */
MO_API size_t mo_opt_history_csv(const mo_problem *problem, const mo_opt_result *result, char *buf, size_t cap);

/** Write optimum.json, history.csv, best-scene.json and convergence.png into dir. */
MO_API int mo_opt_write(const mo_problem *problem, const mo_opt_result *result, const char *dir, mo_error *err);

MO_END_DECLS

#endif
