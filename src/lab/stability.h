/*
 * lab/stability.h: where methods fail, measured (the numerics lab).
 *
 * Each experiment runs real scenes and records what happened:
 *  1. explicit methods on the stiff chain (problems/stiff-chain.json):
 *     steps, or the "too much work" failure, against cvode-bdf;
 *  2. explicit Euler on a linear RC circuit (tau = 1 ms): the limit
 *     h* = 2/|lambda| predicted from the Jacobian's eigenvalue, a run just
 *     below it and one just above;
 *  3. backward Euler far beyond h*, and the observed orders of Euler,
 *     backward Euler and RK4 on the RC ramp;
 *  4. snap-through under fixed steps: the error of the tip's snap time in
 *     configuration 4 against the step, and its observed order;
 *  5. Newton at large steps near a fold (backward Euler on configuration 4);
 *  6. the Darcy law's infinite slope at zero flow: its laminar core's width
 *     from 100 Pa down to none at all;
 *  7. waveform corners: stop times with and without restarts, no stop times
 *     with the default step cap, and no stop times without it;
 *  8. a growing mode (engine/growth.h): the Fig. 4 array with a 10 mm tube
 *     between a1 and a2, by the default (auto, with its fallback,
 *     engine/fallback.h) and the implicit methods: which fail, which damp the
 *     growth (and get a wrong delay, and the unstable-growth warning), which
 *     resolve it.
 * Results are rows of a markdown table; every claim is pinned by
 * tests/test_stability.c.
 */
#ifndef MORPHO_STABILITY_H
#define MORPHO_STABILITY_H

#include "base/error.h"
#include "base/strbuf.h"
#include "morpho/hooks.h"

/**
 * Run the experiments on the scenes in problems_dir (and the test scenes in
 * data_dir) and append their table and notes to md; each row is also
 * logged to hooks (MO_LOG_INFO).
 */
int mo_stability_run(const char *problems_dir, const char *data_dir, mo_strbuf *md, const mo_hooks *hooks, mo_error *err);

#endif
