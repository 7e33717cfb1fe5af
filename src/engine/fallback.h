/*
 * engine/fallback.h: "method": "auto" again with its fallback method after
 * a solver failure.
 *
 * When the method that "auto" chose (engine/steppers/choose.h) fails with a
 * solver error (MO_ESOLVER: an error-test or corrector failure, too much
 * work, a diverged solution) on a network of up to MO_AUTO_FALLBACK_MAX_N
 * states, the scene is compiled again with MO_AUTO_FALLBACK_METHOD and run
 * from its start.  The fallback's model keeps the choice ("auto", the
 * stiffness it saw) and says which method failed and how; its warnings
 * carry "method-fallback" (engine/check.h), so that the switch is never
 * silent, and the growth of its run is measured as any implicit run's is
 * (engine/growth.h).  A method the scene names is never replaced; nor is a
 * failure other than the solver's (bad input, an interrupt, memory), and a
 * fallback that fails too returns its own failure with the first one's.
 * Runs go through here wherever a scene is simulated to its periodic state:
 * a run and a design's evaluation (engine/trueperiod.h), and each level of
 * the fidelity ladder and of "model": "auto" (run/fidelity.c).
 */
#ifndef MORPHO_ENGINE_FALLBACK_H
#define MORPHO_ENGINE_FALLBACK_H

#include "base/error.h"
#include "engine/data.h"
#include "engine/model.h"
#include "load/spec.h"

/**
 * Simulate *model on *data; after a solver failure that the fallback
 * applies to, replace both by the fallback's (the data keeps its hooks) and
 * simulate that.  On failure *model and *data are still the caller's to
 * free.
 */
int mo_simulate_or_fall_back(const mo_spec *spec, mo_model **model, mo_data **data, mo_error *err);

/**
 * Compile spec (the scene of like) again at like's level, with like's
 * method and its fallback marks when like is a fallback's model, so that a
 * recompilation (over a subharmonic's true period, engine/trueperiod.h)
 * keeps the method that ran.
 */
int mo_model_rebuild(const mo_spec *spec, const mo_model *like, mo_model **out, mo_error *err);

#endif
