/*
 * engine/trueperiod.h: simulate over the true period of a subharmonic.
 *
 * When cycling finds that the state repeats every k periods of the drive
 * and not every one (d->stats.subharmonic = k, engine/periodic.h), the
 * scene is compiled again over k periods (spec sim.period_multiple = k)
 * and simulated: its periodic state is then a fixed point of the k T map,
 * and the recorded cycle, the analysis and the summary cover k T.
 */
#ifndef MORPHO_ENGINE_TRUEPERIOD_H
#define MORPHO_ENGINE_TRUEPERIOD_H

#include "base/error.h"
#include "engine/data.h"
#include "engine/model.h"
#include "load/spec.h"

/**
 * Simulate *model on *data (with "method": "auto"'s fallback after a solver
 * failure, engine/fallback.h); after a subharmonic of order k, compile spec
 * (the model's) again at its level over k periods (spec->sim.period_multiple
 * is restored afterwards), replacing *model and *data (the data keeps its
 * hooks), and simulate that.  On failure *model and *data are still the
 * caller's to free (either may be NULL).
 */
int mo_simulate_true_period(mo_spec *spec, mo_model **model, mo_data **data, mo_error *err);

/**
 * The second half of mo_simulate_true_period, for a *data that has been
 * simulated already: nothing unless it found a subharmonic.
 */
int mo_simulate_over_subharmonic(mo_spec *spec, mo_model **model, mo_data **data, mo_error *err);

#endif
