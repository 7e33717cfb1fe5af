/*
 * engine/sim.h: simulate a network to its periodic steady state.
 *
 * Method.  Time is cut at every waveform corner, so that on each segment
 * every source pressure is linear in t.  On a segment:
 *  - pressure-controlled actuators follow their rising branch; the times at
 *    which the imposed pressure passes a branch's peak (inflating) or valley
 *    (deflating) are solved exactly from the linear pressure, and the
 *    actuator snaps to the nearest rising branch at the same pressure
 *    (paper Eq. 5, Overvelde et al.);
 *  - the dynamic actuators' ODE (engine/system.h) is integrated by the
 *    scene's method with the corner as stop time (and, by default, a
 *    restart there, since dP/dt jumps);
 *  - samples are recorded on a uniform analysis grid and a uniform output
 *    grid, at every snap (with points traced through the snap's volumes) and
 *    at every root of a dynamic actuator's branch-boundary functions.
 * Whole cycles are repeated until the state at the end of a cycle differs
 * from its start by less than periodic_tol (max over actuators of
 * |dv(T) - dv(0)| / volume range of its curve; pressure-controlled
 * actuators must also be back on the same branch), or max_cycles is hit.
 * The recorded cycle is then the converged one.
 */
#ifndef MORPHO_SIM_H
#define MORPHO_SIM_H

#include "engine/data.h"
#include "engine/model.h"
#include "morpho/simulate.h"
#include "base/error.h"

/**
 * Simulate to the periodic steady state and record the converged (or last)
 * cycle: its samples go to the trace (model keep = MO_KEEP_TRACE) and to
 * sink (if not NULL), in time order.  On success d->snaps and d->stats
 * describe that cycle.  (The public mo_simulate, run/simulate.c, passes
 * the analyser's sink for a streamed cycle.)
 */
int mo_sim_run(const mo_model *m, mo_data *d, const mo_sink *sink, mo_error *err);

/**
 * Integrate the recorded cycle of the last mo_sim_run again from its saved
 * start, feeding sink: the same samples in the same order (the integrator
 * starts afresh there in both).  d->stats keeps the run's values, plus the
 * replay's work (counters, integrated_s, replays).
 */
int mo_sim_replay(const mo_model *m, mo_data *d, const mo_sink *sink, mo_error *err);

/** Volume of pressure-controlled actuator a on its current branch at pressure P. */
double mo_sim_pc_volume(const mo_model *m, mo_data *d, int a, double P);

/**
 * One period of the cycle map from corner k0 (engine/cycle.h) starting at
 * the dynamic state u with the branches given: Phi(u) into phi and, when M
 * is not NULL (CVODE methods), the monodromy dPhi/du into M (ndyn x ndyn,
 * column-major) from forward sensitivities.  For diagnostics and tests.
 */
int mo_sim_monodromy(const mo_model *m, mo_data *d, int k0, const double *u, const int *branch, double *phi,
                     double *M, mo_error *err);

#endif
