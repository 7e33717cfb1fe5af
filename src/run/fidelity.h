/*
 * run/fidelity.h: the model-fidelity ladder and "model": "auto".
 *
 * Levels (each adds one effect to the one below):
 *   0  quasi-static: every restrictor is rigid, every actuator sits at its
 *      source's pressure on its current rising branch (paper Eq. 5);
 *   1  the paper's model: incompressible flow through the scene's laws;
 *   2  regime-aware restrictors: laminar f = 64/Re below Re 2300, Blasius
 *      above 4000, a smooth blend in between (physics/restrictor.h);
 *   3  compressible isothermal gas: the state is the gas mass of each
 *      dynamic actuator, whose gas volume is its unpressurised inner volume
 *      plus dv, with the regime-aware laws at each tube's mean density
 *      (laminar compressible Hagen-Poiseuille flow at low Re).
 * The ladder (mo_fidelity_run, `morpho fidelity`) simulates every level
 * and reports the headline metrics (swept area; phase shifts and stroke
 * ratio of an array; else the strokes), their change from the level below,
 * the cost and each restrictor's largest Reynolds number.  Its choice is the
 * cheapest level whose headline metrics agree with those of every more
 * detailed level within model_tol (relative; default 1 %).  Comparing with
 * the next level only would be fooled when a level adds nothing for this
 * scene but a later one does (laminar tubes: level 2 = level 1, yet
 * compressibility moves level 3).
 *
 * "model": "auto" (mo_fidelity_auto) makes the same choice without the whole
 * ladder, from cheap indicators:
 *   - structure: with no dynamic actuator no restrictor carries flow and
 *     every level is the same model: level 0, one run;
 *   - quasi-static: level 0 (full accuracy, it has no ODE) against the
 *     paper's level 1 run at screening accuracy (rtol = model_tol *
 *     MO_FID_SCREEN_RTOL, periodic_tol = model_tol * MO_FID_SCREEN_PTOL);
 *     their change c0 fires when above model_tol (the dynamics matter);
 *   - regime, per restrictor whose law has fixed friction: r = f_regime(Re)
 *     / f_law(Re) at its largest Reynolds number in the level-1 run (1 for
 *     laminar below Re 2300); the regime-aware law scales its RC times by
 *     about r, so the change it makes is predicted as |r - 1| c0;
 *   - gas, per dynamic actuator: the gas compliance against the membrane's,
 *     g = (V0 + v_max) (p_max - p_min) / ((p_atm + p_min) stroke volume)
 *     (gas volume x pressure swing against the stroke, at the most compliant
 *     corner), which adds g to each RC time: predicted change g c0.
 * An effect's indicator fires when its predicted change exceeds model_tol.
 * The candidate is the most detailed level whose indicator fires (0 if
 * none).  It is then confirmed: it is simulated at full accuracy and the
 * ladder's rule is applied to the levels run (0, 1 screened, the
 * candidate).  A level between that was not run is judged by the
 * indicators: below a quiet one it stands for the level under it; under
 * level 3, level 2 is not run even when the regime indicator fires (level
 * 3 contains its laws, and the gas indicator predicts the change from 2 to
 * 3; a screened level 2 also cost up to 3.5e6 steps on the stiff chain at
 * rtol 1e-4, against 1.2e4 at the default).  The chosen level's
 * full-accuracy run is the result; only when the confirmation rejects the
 * candidate for a level that ran at screening accuracy is that level run
 * once more.
 */
#ifndef MORPHO_RUN_FIDELITY_H
#define MORPHO_RUN_FIDELITY_H

#include "base/error.h"
#include "load/spec.h"
#include "analysis/analysis.h"
#include "engine/data.h"
#include "engine/model.h"
#include "morpho/hooks.h"

#include <jansson.h>

/* X(level, name, what it adds to the level below) */
#define MO_FIDELITY_LEVELS(X)                                                          \
  X(0, "quasi-static", "every restrictor rigid")                                       \
  X(1, "incompressible (paper)", "flow through the scene's restrictor laws")          \
  X(2, "regime-aware tubes", "laminar, transitional and turbulent friction by Re")   \
  X(3, "compressible gas", "isothermal air: gas mass as state")

/** Number of fidelity levels. */
#define MO_LEVEL_COUNT 4

/** Name of a level, e.g. "regime-aware tubes". */
const char *mo_fidelity_level_name(int level);

/** Headline metrics kept per level. */
#define MO_FID_METRICS 8

/** One level of the ladder. */
typedef struct mo_level_result {
  int level;                      /**< 0..3 */
  int ok;                         /**< it compiled and simulated */
  char msg[MO_ERROR_MAX];         /**< why not */
  double wall_s;                  /**< simulation wall time, s */
  long steps;                     /**< integrator steps */
  int cycles;                     /**< cycles to periodic steady state */
  int nmetric;
  char metric_name[MO_FID_METRICS][48];
  double metric[MO_FID_METRICS];
  int nedge;                      /**< active restrictors */
  char edge_id[32][64];           /**< their ids (first 32) */
  double re_max[32];              /**< their largest Reynolds numbers */
} mo_level_result;

/** The whole ladder. */
typedef struct mo_fidelity {
  mo_level_result lv[MO_LEVEL_COUNT];
  double tol;       /**< tolerance of the automatic choice */
  int chosen;       /**< the cheapest adequate level */
  char why[512];    /**< the reason, in words */
} mo_fidelity;

/** Screening accuracy of the auto choice, relative to model_tol (see above):
 *  rtol 1e-2 of it and periodic_tol 1e-1 of it keep the metric errors of a
 *  screened level within 1.1e-3 relative on the paper's array and 8e-4 on
 *  configuration 4 (at model_tol 1e-2, measured against the default
 *  accuracy), a tenth of the tolerance the decision compares with, at 0.2x
 *  (array) and 0.2x (configuration 4) of the default's steps. */
#define MO_FID_SCREEN_RTOL 1e-2
#define MO_FID_SCREEN_PTOL 1e-1

/* X(name, level it decides, what it measures) */
#define MO_FID_INDICATORS(X)                                                                      \
  X(quasi_static, 1, "change of the headline metrics from level 0 to level 1")                     \
  X(regime, 2, "friction of each fixed-friction law against the regime-aware one at its largest Re") \
  X(gas, 3, "gas compliance against the membrane's: (V0 + v_max) dp / ((p_atm + p_min) stroke)")

/** Largest number of restrictors / actuators whose indicators are listed. */
#define MO_FID_MAX_LIST 32

/** The regime indicator of one restrictor. */
typedef struct mo_fid_edge {
  char id[64];
  const char *law;     /**< its law's name */
  double re_max;       /**< largest Reynolds number in the level-1 run */
  double re_valid;     /**< the largest Re its law describes */
  double ratio;        /**< friction factor of the regime law over its own at re_max (1: fixed friction not used) */
  double predicted;    /**< |ratio - 1| x the quasi-static change */
} mo_fid_edge;

/** The gas indicator of one dynamic actuator. */
typedef struct mo_fid_gas {
  char id[64];
  double gas_volume;   /**< V0 + v_max, m^3 */
  double swing;        /**< p_max - p_min, Pa */
  double p_abs;        /**< p_atm + p_min, Pa */
  double stroke;       /**< stroke volume, m^3 */
  double ratio;        /**< gas_volume swing / (p_abs stroke) */
  double predicted;    /**< ratio x the quasi-static change */
} mo_fid_gas;

/** The automatic choice: indicators, the levels run, the decision. */
typedef struct mo_fid_auto {
  double tol;                      /**< model_tol */
  int ndyn;                        /**< dynamic actuators at level 1 */
  double qs_change;                /**< quasi-static indicator c0 (NaN if not computed) */
  int fires[3];                    /**< quasi_static, regime, gas */
  double predicted[3];             /**< largest predicted change of each */
  int nedge;
  mo_fid_edge edge[MO_FID_MAX_LIST];
  int ngas;
  mo_fid_gas gas[MO_FID_MAX_LIST];
  int candidate;                   /**< the level the indicators asked for */
  int accuracy[MO_LEVEL_COUNT];    /**< 0 not run, 1 screening, 2 full */
  mo_level_result lv[MO_LEVEL_COUNT]; /**< the levels run (last run of each) */
  int runs;                        /**< simulations made */
  double sim_wall_s;               /**< their summed solver wall time, s */
  int chosen;
  char why[512];
} mo_fid_auto;

/** The chosen level's full-accuracy run, handed to the caller (who frees it). */
typedef struct mo_fid_keep {
  mo_model *model;
  mo_data *data;       /**< simulated, with the caller's hooks */
  mo_metrics *metrics; /**< with the timeseries rows */
} mo_fid_keep;

/** Relative difference of two levels' headline metrics (max over metrics). */
double mo_fidelity_diff(const mo_level_result *a, const mo_level_result *b);

/**
 * Run levels 0..3 of a spec (its "model" setting ignored) and choose.
 * A level that cannot be built for the scene (e.g. level 0 joining two
 * sources) is reported as not ok and skipped by the choice.
 */
int mo_fidelity_run(const mo_spec *spec, double tol, mo_fidelity *out, mo_error *err);

/**
 * "model": "auto": choose from the indicators (see above).  m1 (may be
 * NULL) is the caller's model of the spec at level 1, which saves a
 * compilation; the full-accuracy runs take like's settings (hooks and
 * analysis thread, mo_data_take_settings; like may be NULL); keep (may be
 * NULL) receives the chosen level's run.
 */
int mo_fidelity_auto(const mo_spec *spec, const mo_model *m1, double tol, const mo_data *like, mo_fid_auto *out,
                     mo_fid_keep *keep, mo_error *err);

/** Name of indicator i (0 quasi_static, 1 regime, 2 gas). */
const char *mo_fid_indicator_name(int i);

/** Add a level's cycles, steps, wall_s and metrics to the JSON object j. */
void mo_level_json_add(const mo_level_result *L, json_t *j);

/** The automatic choice as JSON (summary.json's "fidelity" block). */
json_t *mo_fid_auto_json(const mo_fid_auto *A);

#endif
