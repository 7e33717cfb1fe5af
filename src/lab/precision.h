/*
 * lab/precision.h: work-precision charts (`morpho bench precision`).
 *
 * Reference.  The scene is solved by CVODE BDF at rtol 1e-12 with a fine
 * analysis and periodic tolerance 1e-10, and cross-checked by an
 * independent formulation (IDA on the DAE form at rtol 1e-12; GSL bsimp if
 * IDA cannot run the scene); their disagreement is reported.
 * Runs.  Every method runs over a ladder of tolerances (rtol 1e-3 ... 1e-10)
 * or of fixed steps (h = T / 2^k), from the reference's converged
 * cycle-start state (at most 8 cycles), with the scene's other settings;
 * the wall time is the minimum over repeated runs.  A failure is kept with
 * its reason; a method that ran out of work (steps per cycle, or the
 * run's wall-time budget) is not run further down its ladder.
 * Errors, over the whole converged cycle on the uniform output grid:
 *   err_max    max over actuators and time of |dv - dv_ref| / stroke_ref
 *   err_rms    max over actuators of the RMS of the same
 *   err_metric relative error of the headline metric (swept area; for an
 *              array the worse of the two phase shifts; else the strokes)
 *   err_snap   largest snap-time error, s (the period if a snap is missing)
 * Where the default linear solver is band, cvode-bdf also runs with the
 * dense solver ("cvode-bdf-dense") to show what the band solver buys.
 * Pareto check: the scene's default method and tolerance must not be beaten
 * by another run that reaches the same err_max in under half the time.  The
 * fastest such run (the rival) is reported either way, so that the margin
 * shows.  The verdict rests on the default and every run that could be its
 * rival timed again in turn (the machine's speed drifts between the
 * ladders, which run minutes apart).
 * From rest.  A run from the reference's periodic state starts at a
 * distance from its own periodic state that grows with its error, so a
 * looser tolerance pays extra cycles for its error twice (the stiff chain:
 * 2 cycles at rtol 1e-8; at 1e-7, whose cycle map is noisy at about
 * periodic_tol, 4 cycles or 8 from one build to the next, the luck of the
 * wander).  A user's run starts from the
 * scene's initial state, where every tolerance has the same transient to
 * cross.  So the default is also timed as `morpho simulate` runs it: from
 * the scene's initial state with its own cycle limit, in turn with every
 * run that the ladder put at no larger error within 2x of the default's
 * time; the rival there is the fastest of them whose error from that
 * start is no larger than the default's (R->rest).  The goal for the
 * default method: within MO_WP_NEAR_FASTEST of that rival.
 */
#ifndef MORPHO_PRECISION_H
#define MORPHO_PRECISION_H

#include "base/error.h"
#include "morpho/hooks.h"

/** The default is off the Pareto front when another run reaches its error in under this fraction
 * of its time. */
#define MO_WP_PARETO_BEATEN 0.5

/** The default is near the fastest run at its accuracy when it takes at most this many times
 * that run's time (issue 7, item 5: the goal for the default method). */
#define MO_WP_NEAR_FASTEST 1.1

/** From rest, the default is timed against every run at no larger error that the ladder
 * timed within this many times the default's time. */
#define MO_WP_REST_SLOWER 2.0

/** The default and its candidate rivals timed in turn from one start. */
typedef struct mo_wp_retimed {
  int done;                   /**< the timings ran (else why says what failed) */
  int candidates, rounds;
  int rival;                  /**< the fastest candidate at no larger error from this start; -1: none */
  double def_s, rival_s;      /**< minimum wall times, s */
  double def_err, rival_err;  /**< err_max of these runs from this start */
  char why[MO_ERROR_MAX];
} mo_wp_retimed;

/** One run of the ladder. */
typedef struct mo_wp_point {
  int method;         /**< mo_method id */
  double knob;        /**< rtol, or the step h in s for fixed-step methods */
  int status;         /**< MO_OK, or why it failed; -1: skipped */
  char msg[MO_ERROR_MAX]; /**< failure or skip reason */
  double wall_s;      /**< minimum wall time of mo_simulate, s */
  long steps, rhs_evals, jac_evals;
  int cycles;
  double err_max, err_rms, err_metric, err_snap;
  int is_default;     /**< the scene's default method and tolerance */
  int dense;          /**< cvode-bdf forced to the dense solver (scenes whose default is band) */
} mo_wp_point;

/** A scene's chart. */
typedef struct mo_wp_result {
  char scene[128];        /**< scene name */
  char metric[64];        /**< headline metric name */
  double period;          /**< s */
  int ndyn;               /**< ODE size */
  int band;               /**< the default linear solver is band */
  int npt;
  mo_wp_point *pt;
  double ref_wall_s;      /**< reference run wall time */
  char cross_method[32];  /**< cross-check method */
  double cross_err_max;   /**< its err_max against the reference */
  double cross_err_metric;
  int method_auto;        /**< the scene's method is "auto" (the default): def is the method it chose */
  char method_why[400];   /**< why it chose it (engine/steppers/choose.h) */
  int def;                /**< index of the default run (-1 if none) */
  int pareto_ok;          /**< the default is on the Pareto front: no rival in ladder takes
                               under half its time */
  mo_wp_retimed ladder;   /**< the default and its candidate rivals (every other run at no larger
                               err_max that the ladder timed faster, else the fastest of those)
                               timed again in turn from the reference's periodic state; when
                               that timing fails, rounds 0 and the ladder's own times */
  mo_wp_retimed rest;     /**< the default as `morpho simulate` runs it: from the scene's initial
                               state, with its own cycle limit, against every run at no larger
                               error the ladder timed within MO_WP_REST_SLOWER of it */
} mo_wp_result;

/** A run's method as charted: its name, or "cvode-bdf-dense" for the dense-solver variant. */
const char *mo_wp_label(const mo_wp_point *p);

/** Options. */
typedef struct mo_wp_options {
  int runs;          /**< repetitions for the minimum wall time (default 3) */
  double budget_s;   /**< wall-time limit of one run; a method's ladder stops after a run
                          reaches it (default 10 s) */
  int max_steps;     /**< step limit per cycle (default 1e6) */
  mo_hooks hooks;    /**< progress notes go to hooks.log (MO_LOG_INFO) */
} mo_wp_options;

/** Defaults. */
mo_wp_options mo_wp_options_default(void);

/** Run the ladder of every method on a scene file. */
int mo_wp_run(const char *scene, const mo_wp_options *o, mo_wp_result **out, mo_error *err);

/** Free a result; NULL is a no-op. */
void mo_wp_free(mo_wp_result *r);

/** Write DIR/work-precision.csv and DIR/work-precision.png. */
int mo_wp_write(const mo_wp_result *r, const char *dir, mo_error *err);

#endif
