/*
 * morpho/simulate.h: compile a scene and simulate it to its periodic state.
 *
 * As in MuJoCo, a scene compiles into an immutable model, and all mutable
 * state lives in a data object made for it:
 *
 *   mo_model *m;  mo_model_compile(scene, &m, &err);
 *   mo_data *d;   mo_data_make(m, &d, &err);
 *   mo_simulate(m, d, &err);            // to the periodic steady state
 *   mo_result *r; mo_analyze(m, d, &r, &err);   // morpho/result.h
 *
 * or, in one call that also resolves "model": "auto",
 *
 *   mo_simulate_scene(scene, NULL, &r, &err);
 *
 * A model may be shared by any number of threads; each thread needs its
 * own data (which holds its SUNDIALS context, integrator memory, spline
 * accelerators and scratch).  A data may be reused for further runs of its
 * model, or of another model of the same shape.  Failures of a run return
 * MO_ESOLVER, MO_EWORK, MO_EDIVERGED, MO_ENOSTATE or MO_EINTERRUPTED with a
 * message that names the method and the time.
 */
#ifndef MORPHO_SIMULATE_H
#define MORPHO_SIMULATE_H

#include "morpho/export.h"
#include "morpho/hooks.h"
#include "morpho/result.h"
#include "morpho/scene.h"
#include "morpho/status.h"

MO_BEGIN_DECLS

/** A compiled model (opaque, immutable). */
typedef struct mo_model mo_model;

/** Mutable simulation state of one thread (opaque). */
typedef struct mo_data mo_data;

/** Fidelity level of a model: the scene's "model" setting ("auto" compiles level 1). */
#define MO_LEVEL_SCENE (-2)

/**
 * Compile a scene at a fidelity level: 0 quasi-static, 1 the paper's
 * incompressible model, 2 regime-aware restrictors, 3 compressible gas, or
 * MO_LEVEL_SCENE.  Semantic errors of the scene (unknown ids, a rigid group
 * without a source, periods that do not divide) return MO_ESCENE.
 */
MO_API int mo_model_compile(mo_scene *scene, int level, mo_model **out, mo_error *err);

/** Free a model; NULL is a no-op. */
MO_API void mo_model_free(mo_model *model);

/** The scene period (the longest source period), s. */
MO_API double mo_model_period(const mo_model *model);

/** The fidelity level the model was compiled at. */
MO_API int mo_model_level(const mo_model *model);

/** Number of actuators. */
MO_API int mo_model_actuator_count(const mo_model *model);

/** Id of actuator i (NULL if out of range). */
MO_API const char *mo_model_actuator_id(const mo_model *model, int i);

/** Size of the ODE state (the dynamic actuators). */
MO_API int mo_model_state_size(const mo_model *model);

/** Make data for a model. */
MO_API int mo_data_make(const mo_model *model, mo_data **out, mo_error *err);

/** Free data; NULL is a no-op. */
MO_API void mo_data_free(mo_data *data);

/** Callbacks and interrupt flag for the data's runs (copied; NULL: none). */
MO_API void mo_data_set_hooks(mo_data *data, const mo_hooks *hooks);

/**
 * Let the analysis of the converged cycle run on a thread of its own beside
 * the integrator, taking the samples as they are integrated: 1 on, 0 off
 * (the default).  The results are the same bit for bit either way.  It pays
 * with a second core free and a scene of 32 actuators or more (smaller ones
 * stay inline); leave it off for data that already run one per core, as
 * the optimiser's workers do.
 */
MO_API void mo_data_set_analysis_thread(mo_data *data, int on);

/** Simulate to the periodic steady state (the data is reset first). */
MO_API int mo_simulate(const mo_model *model, mo_data *data, mo_error *err);

/**
 * Compile, simulate and analyse a scene in one call.  With "model": "auto"
 * the fidelity level is chosen first (README, "Numerics and fidelity").
 * hooks may be NULL.
 */
MO_API int mo_simulate_scene(mo_scene *scene, const mo_hooks *hooks, mo_result **out, mo_error *err);

/** How mo_simulate_scene_with runs a scene (start from mo_default_simulate_options()). */
typedef struct mo_simulate_options {
  mo_hooks hooks;      /**< callbacks and interrupt flag (default: none) */
  int analysis_thread; /**< as mo_data_set_analysis_thread (default 0) */
} mo_simulate_options;

/** No hooks, the analysis on the calling thread. */
MO_API mo_simulate_options mo_default_simulate_options(void);

/** mo_simulate_scene with the options o (NULL: the defaults). */
MO_API int mo_simulate_scene_with(mo_scene *scene, const mo_simulate_options *o, mo_result **out, mo_error *err);

MO_END_DECLS

#endif
