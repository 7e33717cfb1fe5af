/*
 * engine/data.h: all mutable simulation state, separate from the model.
 *
 * One mo_data serves one thread: it owns its SUNDIALS context, the
 * integrator memory, the GSL interpolation accelerators, the scratch
 * buffers of the right-hand side and the recorded trace of the converged
 * cycle.  Everything is sized when the data is made, so neither the
 * right-hand side nor the time-step loop allocates.  A data made for one
 * model can be reused for another of the same shape (mo_data_compatible).
 */
#ifndef MORPHO_DATA_H
#define MORPHO_DATA_H

#include <gsl/gsl_interp.h>
#include <sundials/sundials_context.h>

#include "engine/growth.h"
#include "engine/model.h"
#include "morpho/hooks.h"
#include "morpho/simulate.h"
#include "base/error.h"

/* The longest subharmonic cycling looks for, in periods of the drive
 * (engine/periodic.h); it sizes the ring of cycle-start states. */
#define MO_SUBHARMONIC_MAX 8

/** Sample flags in the trace. */
enum {
  MO_SAMPLE_ANALYSIS = 1, /**< on the analysis grid */
  MO_SAMPLE_OUTPUT = 2,   /**< on the timeseries grid */
  MO_SAMPLE_SNAP = 4,     /**< traced through a quasi-static snap */
  MO_SAMPLE_ROOT = 8,     /**< at a dynamic actuator's branch boundary */
  MO_SAMPLE_STEP = 16,    /**< following the integrator's steps */
  MO_SAMPLE_FIRST = 32,   /**< the cycle's first sample (t = 0) */
  MO_SAMPLE_LAST = 64     /**< the cycle's closing sample (t = T) */
};

/** Whether the recorded cycle is kept whole or streamed (model settings). */
typedef enum mo_keep {
  MO_KEEP_TRACE = 0, /**< every sample of every actuator in d->trace */
  MO_KEEP_STREAM     /**< samples go to the sink only; nothing grows with steps x N */
} mo_keep;

/**
 * A consumer of the recorded cycle's samples, called in time order.  At
 * each call v holds the volume of every actuator (m^3) and ps every source
 * pressure (Pa) at time t since the cycle start; flags are MO_SAMPLE_*.
 */
typedef struct mo_sink {
  void (*sample)(void *ctx, mo_data *d, double t, unsigned flags, const double *v, const double *ps);
  /** Called when a recorded cycle begins (a later one replaces an earlier one); may be NULL. */
  void (*begin)(void *ctx, mo_data *d);
  void *ctx;
} mo_sink;

/** Recorded samples over one cycle (times relative to the cycle start). */
typedef struct mo_trace {
  int cap;                /**< capacity in samples */
  int n;                  /**< samples recorded */
  int overflow;           /**< samples dropped for lack of room */
  double *t;              /**< time since the cycle start, s */
  double *v;              /**< volumes, n x nact, m^3 */
  double *ps;             /**< source pressures, n x nsrc, Pa */
  unsigned char *flag;    /**< MO_SAMPLE_* bits */
} mo_trace;

/** A snap-through event of one actuator. */
typedef struct mo_snap {
  double t;        /**< start time in the cycle, s */
  double t_end;    /**< end time (== t for a quasi-static snap), s */
  int act;         /**< actuator index */
  int dir;         /**< +1 inflation (past a peak), -1 deflation (past a valley) */
  int from, to;    /**< rising branches left and reached */
  double v_before; /**< volume before, m^3 */
  double v_after;  /**< volume after, m^3 */
  double p;        /**< pressure at the snap (quasi-static), Pa */
  int dynamic;     /**< 1: traversed by the ODE; 0: quasi-static jump */
} mo_snap;

/** A dynamic actuator crossing a branch boundary (root of the ODE). */
typedef struct mo_crossing {
  double t;  /**< time in the cycle, s */
  int root;  /**< root function index (model->root_*) */
  int dir;   /**< +1 volume increasing, -1 decreasing */
} mo_crossing;

/** Residuals of the current run of cycles that mo_stats keeps for their trend (engine/periodic.h, mo_periodic_trend). */
#define MO_RESIDUAL_HISTORY 8

/** Solver statistics (summed over the whole run unless noted). */
typedef struct mo_stats {
  long steps;          /**< accepted steps */
  long rhs_evals;      /**< right-hand side evaluations */
  long jac_evals;      /**< Jacobian evaluations */
  long lin_setups;     /**< linear solver setups */
  long err_fails;      /**< error-test failures */
  long nl_iters;       /**< nonlinear iterations */
  long nl_fails;       /**< nonlinear convergence failures */
  long restarts;       /**< integrator (re)starts */
  long cycle_steps;    /**< accepted steps in the converged cycle */
  double wall_s;       /**< wall time of the run, s */
  int cycles;          /**< cycles simulated */
  int converged;       /**< periodic residual fell below the tolerance */
  double residual;     /**< periodic residual of the last cycle */
  double supplied;     /**< volume supplied by the sources since t = 0, m^3 */
  double stored;       /**< change of the stored volume since t = 0, m^3 */
  int mass_balance_ok; /**< supplied/stored were accumulated (method supports it) */
  long unstable_steps;   /**< explicit fixed steps beyond the linear stability limit */
  double worst_stability;   /**< largest h |lambda| / limit of those steps (this run) */
  double worst_stability_t; /**< and when, s */
  double integrated_s;   /**< time integrated over all passes (cycles, replays), s */
  int replays;           /**< replays of the recorded cycle (streamed analysis) */
  int recorded_cycles;   /**< cycles integrated recorded, the result's and any a later one replaced */
  int recorded_ahead;    /**< the last recorded cycle was recorded ahead of a converged one (engine/periodic.h) */
  int threaded_passes;   /**< analysis passes that ran on a thread of their own (analysis/pipe.h) */
  int periodic_used;     /**< mo_periodic_used (engine/periodic.h) */
  int newton_iters;      /**< Newton iterations of shooting */
  double periodic_distance; /**< cycling: estimated distance to the periodic state (residual x rho / (1 - rho)) */
  int subharmonic;       /**< k > 1: cycling found the state repeating every k periods, not every one (engine/periodic.h) */
  double subharmonic_residual; /**< the k-period residual that found it */
  double rise_from, rise_to; /**< cycling: the last rise of the residual within MO_RISE_BAND x periodic_tol (0: none) */
  int rise_ago;          /**< and how many residuals before the last one it came */
  double residuals[MO_RESIDUAL_HISTORY]; /**< cycling: the last residuals of the current run of cycles, residual i (1, 2, ...) in slot (i - 1) % MO_RESIDUAL_HISTORY */
  int nresiduals;        /**< residuals that run of cycles has seen */
  int tightenings;       /**< times auto's cycling tightened the tolerances at a floor (engine/periodic.h) */
  int anderson_iters;    /**< cycles started from a mixed state (Anderson mixing, engine/periodic.h) */
  int anderson_resets;   /**< times the mixing forgot its differences after a residual rose */
  double anderson_rho;   /**< the contraction of its distance estimate (engine/periodic.h) */
} mo_stats;

/** to += k * from for the solver counters (steps to nl_fails and
 * unstable_steps); the other fields are left alone. */
void mo_stats_add_counters(mo_stats *to, const mo_stats *from, long k);

typedef struct mo_stepper mo_stepper;
typedef struct mo_analyzer mo_analyzer;

/** The mutable state of a simulation. */
typedef struct mo_data {
  const mo_model *model;    /**< model it is currently bound to */
  int nact, ndyn, nsrc, nedge, npc, nroot; /**< shape */
  SUNContext sunctx;        /**< this data's SUNDIALS context */
  mo_stepper *stepper;      /**< integrator memory (created on demand) */
  mo_growth growth;         /**< the recorded cycle's growth of perturbations and its scratch (engine/growth.h) */
  int stepper_method;       /**< method the stepper was made for (-1: none) */
  int stepper_level;        /**< model level it was made for */
  int nvector;              /**< mo_nvector_kind (engine/steppers/nvector.h) of the SUNDIALS
                                 steppers' vectors, read when a stepper is made: morpho's (0,
                                 the default) or the stock serial vector (tests, bench) */

  /* state */
  double t;                 /**< current time, s */
  double *y;                /**< ODE state (ndyn) */
  double *v;                /**< volume of every actuator, m^3 */
  int *branch;              /**< rising branch of pressure-controlled actuators */

  /* source pressures on the current corner-to-corner segment:
   * P_s(t) = seg_p0[s] + seg_slope[s] (t - seg_t0) */
  double seg_t0;
  double *seg_p0, *seg_slope;
  int global_sources;       /**< evaluate waveforms directly (no corner stops) */

  /* right-hand-side scratch */
  double *p_dyn, *dp_dyn;   /**< pressure and dp/dv of each dynamic actuator */
  double *p_src;            /**< source pressures at the evaluation time */
  double *q_edge;           /**< edge flows (m^3/s; kg/s at level 3) */
  double *ga_edge, *gb_edge;/**< d q_edge / d p at the from and to ends */
  double *v_guess;          /**< level 3: last volume found per dynamic actuator */
  double *ydot;             /**< derivative scratch (ndyn) */
  double *ytmp;             /**< state scratch (ndyn) */
  double *v_cycle;          /**< volumes at the cycle's start and end (2 nact) */
  int *b_cycle;             /**< branches at the cycle's start (nact) */
  double *v_hist;           /**< volumes at the start of the last MO_SUBHARMONIC_MAX cycles (a ring, MO_SUBHARMONIC_MAX x nact) */
  double *y_first;          /**< ODE state where the mass balance starts: t = 0, or the last state set from outside (ndyn) */
  gsl_interp_accel *acc_p; /**< PV accelerators per actuator (one block of 2 nact: PV, then KV) */
  gsl_interp_accel *acc_k; /**< KV accelerators per actuator (acc_p + nact) */

  /* quasi-static events of the current segment */
  int qcap, nq;
  mo_snap *qev;

  /* recorded converged cycle */
  mo_trace trace;
  int snap_cap, nsnap;
  mo_snap *snaps;
  int cross_cap, ncross;
  mo_crossing *cross;
  int *root_flags;          /**< per root function, set by the stepper */
  int *root_list;           /**< the flagged functions of the last root return, when the stepper lists them */
  int nroot_list;           /**< their number, or -1: read every entry of root_flags */
  int roots_needed;         /**< the roots must be located from the next start() on; at 0 a stepper may
                                 skip them until a later start() (the simulator sets it, engine/sim.c) */

  /* start of the recorded cycle, for a replay (streamed analysis) */
  double rec_t0;            /**< its start time, s */
  double *rec_y;            /**< dynamic state there (ndyn) */
  int *rec_branch;          /**< branches there (nact) */
  long run_serial;          /**< incremented by every run (identifies the recorded cycle) */

  /* the analysis layer's per-thread state (analysis/stream.h), freed with the data */
  mo_analyzer *analyzer;
  void (*analyzer_free)(mo_analyzer *an);

  mo_stats stats;
  char solver_msg[512];     /**< last message from the integrator */
  double tol_scale;         /**< factor on the model's rtol and atol that the adaptive steppers use (1; auto's cycling tightens it
                                 at a floor, engine/periodic.h), set to 1 when a run binds the data */
  char periodic_note[256];  /**< what the periodic search had to do: why shooting gave up, where auto tightened the tolerances ("" if neither) */
  mo_hooks hooks;           /**< the caller's callbacks and interrupt flag (morpho/hooks.h) */
  int analysis_thread;      /**< the converged cycle's analysis may run on a thread of its own (analysis/pipe.h) */
  double sample_refine;     /**< state-change sampling is this many times finer than the model's (>= 1) */
  double wall_limit;        /**< give up after this many seconds of one mo_simulate (0: none) */
  double wall_start;        /**< monotonic start time of the current mo_simulate */
} mo_data;

/** Steps between two readings of the clock against the wall-time limit (a reading cost 28 ns here). */
#define MO_WALL_CHECK_STEPS 256

/** True once the current mo_simulate has run past the data's wall-time limit (never without one). */
int mo_data_past_wall_limit(const mo_data *d);

/* mo_data_make, mo_data_free, mo_data_set_hooks and mo_data_set_analysis_thread: morpho/simulate.h.  Make
 * allocates everything a run needs. */

/** What the caller set with mo_data_set_hooks, mo_data_set_analysis_thread and the wall limit on from, onto to
 * (a data made in from's place: another fidelity level, the true period of a subharmonic). */
void mo_data_take_settings(mo_data *to, const mo_data *from);

/** The relative and absolute tolerances the adaptive steppers use: the model's times d->tol_scale. */
static inline double mo_data_rtol(const mo_data *d) { return d->model->set.rtol * d->tol_scale; }
static inline double mo_data_atol(const mo_data *d) { return d->model->set.atol * d->tol_scale; }

/** Bytes this data holds (its buffers, the trace's capacity, the integrator's workspace). */
size_t mo_data_bytes(const mo_data *d);

/**
 * Upper bound on the samples of one recorded cycle (what a whole trace must
 * hold), with the state-change sampling refined by a factor refine (>= 1).
 */
long mo_trace_samples_bound(const mo_model *m, double refine);

/**
 * Sample the next recorded (or replayed) cycle refine times finer by state
 * change (sample_dv / refine), growing the trace to match.  mo_data_bind
 * resets it to 1.
 */
int mo_data_refine_sampling(mo_data *d, const mo_model *m, double refine, mo_error *err);

/** True if d has the shape of m (same sizes), so it can be rebound to m. */
int mo_data_compatible(const mo_data *d, const mo_model *m);

/**
 * Rebind compatible data to a model of the same shape, growing the trace if
 * the new model's sampling needs more room.  Resets state and statistics.
 */
int mo_data_bind(mo_data *d, const mo_model *m, mo_error *err);

#endif
