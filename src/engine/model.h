/*
 * engine/model.h: the compiled, immutable network model.
 *
 * Compiling a spec resolves ids, classifies nodes and precomputes what the
 * simulator needs.  Nodes are sources (imposed pressure P_s(t)) and
 * actuators.  Restrictors with law "none" join nodes rigidly; every
 * actuator in a rigid group that contains a source is pressure-controlled
 * (quasi-static: p = P_s(t), volume from branch tracking on its PV curve,
 * paper Eq. 5).  The other actuators are dynamic: their volume changes dv_i
 * are the ODE state, with (paper Eqs. 1-2, on any graph)
 *     d dv_i/dt = sum_{edges e into i} q_e - sum_{edges e out of i} q_e,
 *     q_e = law_e(p_from - p_to),   p_i = p_i(dv_i) from the PV curve.
 * A model is shared read-only between threads; all mutable state is in
 * mo_data (engine/data.h).
 */
#ifndef MORPHO_MODEL_H
#define MORPHO_MODEL_H

#include "engine/check.h"
#include "physics/curve.h"
#include "physics/restrictor.h"
#include "load/spec.h"
#include "engine/sparse.h"
#include "morpho/simulate.h"
#include "base/error.h"
#include "physics/waveform.h"

/**
 * Most corners of all sources in one scene period.  Each corner is a stop
 * (and with corner_reinit a restart) of the integrator: a million per cycle
 * is beyond any run that finishes, and 8 MB of corner times.  A source whose
 * period is tiny beside the longest one (1 ns beside 18 s) is refused at
 * load rather than overflowing the count.
 */
#define MO_MAX_CORNERS 1000000

/**
 * Times closer than MO_TIME_RESOLUTION x the scene period are one time: two
 * corners that close are merged at compile time, and the simulator treats a
 * sample, an event or a return that close to a time as at it.  Both must use
 * the same resolution, or a corner kept apart would be stepped over as a
 * point already reached.  1e-12 is about 4500 ulps of a time near the
 * period (2^-52 = 2.2e-16 relative), so a sum of a few thousand corner
 * times and step lengths stays within it.
 */
#define MO_TIME_RESOLUTION 1e-12

/**
 * How close the ratio of the scene period to a source's period must be to
 * an integer, relative to the ratio, for the period to divide the scene's:
 * the periods are typed in decimal, so 1.2 s and 3.6 s have a ratio 3 only
 * to rounding (a few 1e-16), and a ratio off by 1e-9 or more is a typo.
 */
#define MO_PERIOD_RATIO_TOL 1e-9

/** Kinds of actuator. */
typedef enum mo_act_kind {
  MO_ACT_DYNAMIC = 0, /**< volume is ODE state */
  MO_ACT_PRESSURE     /**< pressure-controlled, quasi-static */
} mo_act_kind;

/** A compiled actuator. */
typedef struct mo_actuator {
  const char *id;        /**< id (owned by the model's string pool) */
  const mo_curve *curve; /**< PV/KV curve (owned by the curve cache) */
  mo_act_kind kind;      /**< dynamic or pressure-controlled */
  int src;               /**< source index for pressure-controlled, else -1 */
  int dyn;               /**< index in the ODE state for dynamic, else -1 */
  double v0;             /**< initial volume change, m^3 */
  int has_v0;            /**< v0 given explicitly */
  double vscale;         /**< volume scale of its curve (table range), m^3 */
  double V0;             /**< unpressurised inner gas volume (level 3), m^3 */
} mo_actuator;

/** An end of an active edge: a dynamic actuator or an imposed pressure. */
typedef struct mo_end {
  int dyn; /**< ODE index, or -1 */
  int src; /**< source index whose pressure this end has, or -1 */
} mo_end;

/** A compiled restrictor with at least one dynamic end. */
typedef struct mo_edge {
  int res;          /**< index of the restrictor in the scene */
  const char *id;   /**< restrictor id */
  mo_end a, b;      /**< from and to; flow positive from a to b */
  int act_a, act_b; /**< actuator indices of the ends, or -1 for a source */
  mo_flow_law law;  /**< flow law and coefficients */
} mo_edge;

/** The cilium, if the scene has one. */
typedef struct mo_model_cilium {
  int nseg;           /**< number of segments (0: none) */
  int *act;           /**< actuator index of each segment, base first */
  double *length;     /**< segment lengths, m */
  double gap;         /**< rigid length between segments, m */
  double channel_height; /**< channel height of the net-flow estimate, m */
} mo_model_cilium;

/** The metachronal array, if the scene has one. */
typedef struct mo_model_array {
  int n;                 /**< number of actuators (0: none) */
  int *act;              /**< actuator indices in array order */
  double spacing;        /**< m */
  double segment_length; /**< m */
} mo_model_array;

/** What the timeseries records (the resolved "simulate.record"). */
typedef struct mo_record {
  int sources;  /**< p_<source>_Pa columns */
  int nact;     /**< recorded actuators: v, p and kappa columns, d for array members */
  int *act;     /**< their indices, in scene order */
  int tip;      /**< x_tip_m, y_tip_m of the cilium */
  int narr;     /**< recorded array members (d_<actuator>_m columns) */
  int *arr;     /**< their positions in the array */
  int nedge;    /**< recorded restrictor flows */
  int *edge;    /**< their active-edge indices */
  int reduced;  /**< "auto" left columns out: the full table would exceed MO_RECORD_AUTO_CELLS */
} mo_record;

/**
 * The carpet, if the scene has one (a "carpet" pattern or block): a grid of
 * rows x cols two-segment cilia, for the analysis of the metachronal wave
 * along each row and the phase map over the grid.  Cilium (r, c), 0-based,
 * is entry r * cols + c (row-major); c runs along the row, the direction in
 * which a carpet pattern feeds its bases one from the next.  Cilium (r, c)
 * stands at x = c * spacing, y = r * row_spacing.
 */
typedef struct mo_model_carpet {
  int rows, cols;        /**< grid size (0: no carpet) */
  int *base, *tip;       /**< actuator index of each cilium's base and tip segment, rows * cols each */
  double spacing;        /**< distance between neighbouring cilia along a row, m */
  double row_spacing;    /**< distance between neighbouring rows, m */
  double seg_length[2];  /**< lengths of the base and the tip segment, m */
  double gap;            /**< rigid length between the segments, m */
  double channel_height; /**< channel height of the net-flow estimate, m */
} mo_model_carpet;

/** Solver and analysis settings, resolved. */
typedef struct mo_settings {
  int method;            /**< mo_method id (engine/steppers/method.h) */
  int method_auto;       /**< "method": "auto" chose it (engine/steppers/choose.h) */
  double method_lambda;  /**< auto: dominant |Jacobian eigenvalue| at the corners, 1/s */
  double method_nstab;   /**< auto: explicit steps per period its stability needs */
  double method_cycles;  /**< auto: cycles to the periodic state predicted by the slowest mode */
  double method_lambda_min; /**< the slowest |Jacobian eigenvalue| at the corners, 1/s (0: not computed;
                                 the method choice computes it up to MO_AUTO_EXPLICIT_MAX_N states) */
  char method_why[400];  /**< auto: the reason */
  int method_failed;     /**< auto: the chosen method, when it failed and this model is its fallback's
                              (engine/fallback.h); -1 otherwise */
  char method_failure[400]; /**< auto: that method's failure ("" if none) */
  double rtol, atol;     /**< tolerances (atol in m^3) */
  int linsol;            /**< mo_linsol (load/spec.h): the Newton iterations' linear solver */
  int mu, ml;            /**< Jacobian bandwidths (of the pattern jac) */
  int corner_reinit;     /**< restart the integrator at waveform corners */
  int periodic_tighten;  /**< auto's cycling may tighten the tolerances at a floor (engine/periodic.h) */
  int corner_stop;       /**< stop exactly at corners (else step across them) */
  double max_step;       /**< largest integrator step, s (INFINITY: none) */
  int mass_balance;      /**< integrate the supplied volume (CVODE methods) */
  int max_cycles;        /**< periodic steady-state cycle limit */
  double periodic_tol;   /**< relative periodic residual tolerance */
  int samples;           /**< timeseries grid points per period */
  int analysis_samples;  /**< uniform analysis grid points per period */
  int analysis_substeps; /**< samples per integrator step (dense output) */
  int analysis_fine;     /**< finest step-following resolution, cells per period */
  double sample_dv;      /**< a step that moves an actuator more than this fraction of its
                              volume range is sampled by state change (0: by time only) */
  double analysis_tol;   /**< relative analysis error estimate above which the analysis warns */
  int snap_path_points;  /**< points traced through a quasi-static snap */
  double fixed_step;     /**< step of fixed-step methods, s */
  int max_steps;         /**< step limit per cycle */
  int model_level;       /**< fidelity level 0..3 (compiled level) */
  int keep;              /**< mo_keep: the recorded cycle kept whole, or streamed */
  int periodic;          /**< mo_periodic (load/spec.h): cycle, shoot, anderson or auto (engine/periodic.h) */
  int shoot_start;       /**< the "shoot_start" setting (mo_shoot_start, load/spec.h) */
  int shoot_settled;     /**< shooting starts from the settled state (else the trajectory); auto resolved */
  char shoot_why[256];   /**< auto: the reason */
  int strict;            /**< "strict": the command line fails on any warning */
  int allow_unconverged; /**< "allow_unconverged": an unconverged run is a warning, not a failure */
  double stream_dv;      /**< streamed analysis: an actuator's sample is skipped when its
                              volume moved less than this fraction of its curve's range
                              since its last analysed sample (the periodic tolerance) */
} mo_settings;

/** The compiled model. */
typedef struct mo_model {
  char *name;                  /**< scene name */
  char *file;                  /**< scene file */
  mo_fluid fluid;              /**< fluid */
  double period;               /**< period simulated and analysed: period_multiple x drive_period, s */
  double drive_period;         /**< scene period (longest source period), s */
  int period_multiple;         /**< k > 1: a subharmonic's true period k T (spec sim.period_multiple) */
  int nsrc;                    /**< sources */
  char **src_id;               /**< their ids */
  mo_waveform **wf;            /**< their waveforms */
  int nact;                    /**< actuators */
  mo_actuator *act;
  int ndyn;                    /**< dynamic actuators (ODE size) */
  int *dyn_act;                /**< actuator index of each ODE component */
  const mo_curve **dyn_curve;  /**< its curve (the right-hand side's loop reads these, not the 64-byte actuators) */
  double *dyn_vlo, *dyn_vhi;   /**< each component's divergence bounds (ten volume ranges beyond its curve), m^3 */
  int npc;                     /**< pressure-controlled actuators */
  int *pc_act;                 /**< their actuator indices */
  int nedge;                   /**< active edges */
  mo_edge *edge;
  int nres;                    /**< restrictors in the scene (all laws) */
  char **res_id;               /**< their ids */
  int ncorner;                 /**< waveform corners in [0, period) */
  double *corner;              /**< sorted, first is 0 */
  unsigned char *corner_jump;  /**< a source jumps at corner j (0 for j = 0: the cycle's start is the analysis's wrap) */
  int nroot;                   /**< root functions (dynamic snap boundaries) */
  int *root_dyn;               /**< ODE index of each root function */
  double *root_v;              /**< volume of each boundary, m^3 */
  int *root_kind;              /**< +1: peak (top of a branch), -1: valley (bottom) */
  int *root_branch;            /**< branch whose top or bottom the root marks */
  mo_model_cilium cilium;
  mo_model_array array;
  mo_model_carpet carpet;
  mo_settings set;
  mo_csr jac;                  /**< sparsity pattern of the ODE Jacobian df/dy (engine/sparse.h) */
  mo_record record;            /**< timeseries columns */
  int npath;                   /**< dynamic actuators that move a tip path (cilium and carpet segments) */
  int *path_dyn;               /**< their ODE indices: the cycle is sampled by their state change */
  double unpressurised_volume; /**< default inner gas volume at dv = 0 (level 3), m^3 */
  double auto_tol;             /**< tolerance of "model": "auto" */
  mo_warnings warn;            /**< compile-time warnings (engine/check.h) */
} mo_model;

/**
 * Compile a spec into a model at a fidelity level (0: quasi-static, every
 * restrictor rigid; 1: the scene's laws; 2: regime-aware laws; 3:
 * compressible gas), or at the scene's own level with MO_LEVEL_SCENE
 * (level 1 for "auto": run/run.h chooses).  Semantic errors (unknown ids,
 * rigid groups without a source, periods that do not divide) return
 * MO_ESCENE with a located message.  The model holds its own references to
 * the curves, so it may outlive the spec.
 */
int mo_model_build(const mo_spec *spec, int level, mo_model **out, mo_error *err);


/**
 * The linear solver that "linear_solver": "auto" picks for an n x n
 * Jacobian whose pattern is (1) or is not (0) a forest (the rule and its
 * measurements: model.c).
 */
int mo_model_auto_linsol(int n, int forest);

/** Index of the actuator with this id, or -1. */
int mo_model_actuator(const mo_model *m, const char *id);

/** Index of the source with this id, or -1. */
int mo_model_source(const mo_model *m, const char *id);

#endif
