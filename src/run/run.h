/*
 * run/run.h: load, simulate, analyse and write one scene.
 *
 * The pipeline every command shares: scene file -> spec -> model (with
 * command-line overrides applied to the spec's simulate block) -> data ->
 * mo_simulate -> metrics -> result (summary.json and timeseries.csv).
 * With "model": "auto" the fidelity level is chosen before the run
 * (run/fidelity.h).  mo_simulate_scene (morpho/simulate.h) is this
 * pipeline on a caller's scene.
 */
#ifndef MORPHO_RUN_RUN_H
#define MORPHO_RUN_RUN_H

#include "analysis/analysis.h"
#include "base/error.h"
#include "engine/data.h"
#include "engine/model.h"
#include "load/scene.h"
#include "morpho/hooks.h"
#include "morpho/result.h"

/** Overrides of the scene's simulate settings (0 / NULL: keep the scene's). */
typedef struct mo_run_opts {
  const char *method;   /**< integration method name */
  double rtol, atol;    /**< tolerances */
  int samples;          /**< timeseries points */
  int analysis_samples; /**< analysis points */
  double fixed_step;    /**< step of fixed-step methods, s */
  int level;            /**< fidelity level override (MO_LEVEL_SCENE: keep the scene's) */
  int keep_tolerances;  /**< "periodic_tighten": false, whatever the scene says (engine/periodic.h): each run at its own tolerances */
} mo_run_opts;

/** Defaults: no overrides. */
mo_run_opts mo_run_opts_default(void);

/** Everything one run owns. */
typedef struct mo_run {
  mo_scene *scene;       /**< the scene (owned unless borrowed) */
  int own_scene;
  mo_spec *spec;         /**< its checked spec, with the overrides applied (owned by the scene) */
  mo_model *model;       /**< compiled model */
  mo_data *data;         /**< simulation state; its hooks are the run's */
  mo_metrics *metrics;   /**< metrics after mo_run_exec */
  mo_result *result;     /**< the result after mo_run_exec */
  int metrics_only;      /**< the parts' run (run/parts.h) stops at the metrics, with no result (the optimiser's evaluations) */
  int integrate_twins;   /**< the parts' run integrates every part, twins too (tests: twins must not change a bit) */
  char model_note[600];  /**< with "model": "auto": the level chosen and why ("" otherwise) */
} mo_run;

/** Apply overrides to a spec's simulate block. */
void mo_run_apply(mo_spec *spec, const mo_run_opts *o);

/** Load and compile a scene file.  Input errors return MO_ESCENE/MO_ECURVE. */
int mo_run_load(mo_run *r, const char *path, const mo_run_opts *o, mo_error *err);

/** The same for a scene the caller owns (it must outlive the run). */
int mo_run_load_scene(mo_run *r, mo_scene *scene, const mo_run_opts *o, mo_error *err);

/** Simulate, analyse and make the result (choosing the level first for "auto"). */
int mo_run_exec(mo_run *r, mo_error *err);

/** Write summary.json, timeseries.csv (and the other tables) and manifest.json into dir (created if needed),
 *  as one set (report/result.h); Ctrl-C (the data's interrupt flag) while writing aborts it. */
int mo_run_write(const mo_run *r, const char *dir, mo_error *err);

/** Free everything the run owns; safe on a zeroed or partly loaded run. */
void mo_run_free(mo_run *r);

#endif
