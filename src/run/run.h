/*
 * run/run.h: load, simulate, analyse and write one scene.
 *
 * The pipeline every command shares: scene file -> spec -> model (with
 * command-line overrides applied to the spec's simulate block) -> data ->
 * mo_simulate -> mo_analyze -> summary.json and timeseries.csv.
 */
#ifndef MORPHO_RUN_H
#define MORPHO_RUN_H

#include "analysis/analysis.h"
#include "engine/data.h"
#include "base/jsonloc.h"
#include "engine/model.h"
#include "load/spec.h"
#include "morpho/status.h"

/** Overrides of the scene's simulate settings (0 / NULL: keep the scene's). */
typedef struct mo_run_opts {
  const char *method;   /**< integration method name */
  double rtol, atol;    /**< tolerances */
  int samples;          /**< timeseries points */
  int analysis_samples; /**< analysis points */
  double fixed_step;    /**< step of fixed-step methods, s */
  int level;            /**< fidelity level override (-2: keep the scene's) */
} mo_run_opts;

/** Defaults: no overrides. */
mo_run_opts mo_run_opts_default(void);

/** Everything one run owns. */
typedef struct mo_run {
  mo_curve_cache *cache; /**< curves (owned unless borrowed) */
  int own_cache;
  mo_jsonloc *loc;       /**< positions in the scene text */
  mo_spec *spec;         /**< the scene */
  mo_model *model;       /**< compiled model */
  mo_data *data;         /**< simulation state */
  mo_metrics *metrics;   /**< metrics after mo_run_exec */
  char model_note[600];  /**< with "model": "auto": the level chosen and why ("" otherwise) */
} mo_run;

/** Apply overrides to a spec's simulate block. */
void mo_run_apply(mo_spec *spec, const mo_run_opts *o);

/**
 * Load and compile a scene (cache may be NULL: the run makes its own).
 * Input errors return MO_ESCENE/MO_ECURVE.
 */
int mo_run_load(mo_run *r, const char *path, const mo_run_opts *o, mo_curve_cache *cache,
                mo_error *err);

/**
 * Simulate and analyse.  With "model": "auto" the fidelity ladder
 * (lab/fidelity.h) runs first and the run uses the level it chooses.
 */
int mo_run_exec(mo_run *r, mo_error *err);

/** Write summary.json and timeseries.csv into dir (created if needed). */
int mo_run_write(const mo_run *r, const char *dir, mo_error *err);

/** Free everything the run owns; safe on a zeroed or partly loaded run. */
void mo_run_free(mo_run *r);

#endif
