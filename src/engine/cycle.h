/*
 * engine/cycle.h: one cycle of the simulator, as the periodic-state
 * strategies (engine/periodic.c) drive it.
 *
 * A cycle integrates the dynamic state d->y and steps the pressure-
 * controlled branches d->branch over one period [c T, (c + 1) T) (method in
 * engine/sim.h).  Its periodic residual, max over actuators of
 * |dv(T) - dv(0)| / (the volume range of its curve), with 1 for a
 * pressure-controlled actuator that ends on another branch, goes into
 * d->stats.residual, and converged into d->stats.converged.  Both ends are
 * seen from the left (the sources of the segment that ends there), so a
 * source that jumps at the cycle's start adds nothing.
 */
#ifndef MORPHO_ENGINE_CYCLE_H
#define MORPHO_ENGINE_CYCLE_H

#include "base/error.h"
#include "engine/data.h"
#include "engine/model.h"

/** The state of one run of the simulator across its cycles. */
typedef struct mo_cycle {
  const mo_model *m;
  mo_data *d;
  mo_error *err;
  double t0, T, eps;   /**< cycle start, period, time tolerance (s) */
  double t_dyn;        /**< time the dynamic state d->y is at */
  long cycle_steps0;   /**< stepper steps at the cycle's start */
  long wall_read_at;   /**< steps into the cycle at the last reading of the clock against the wall-time limit */
  int record;          /**< record the next cycle (trace and sink) */
  int fresh;           /**< restart the integrator at the next cycle's start */
  int retol;           /**< restart it there, the state kept: the tolerances changed (engine/periodic.c) */
  long fine_last;      /**< last fine cell that received a step sample */
  long nrec;           /**< samples recorded in this cycle */
  const mo_sink *sink; /**< consumer of the recorded samples (NULL: the trace only) */
} mo_cycle;

/** Integrate cycle c from the current state; the residual into d->stats (see above). */
int mo_cycle_run(mo_cycle *r, int c);

/**
 * One period of the cycle map from corner k0 of cycle c, unrecorded: from
 * t = c T + corner[k0] to one period later, restarting the integrator there
 * if r->fresh.  The residual into d->stats as for mo_cycle_run.  When
 * y_zero is not NULL it receives the state (and b_zero the branches) where
 * the span passes phase 0, the start of the next cycle (k0 = 0: the start).
 */
int mo_cycle_map(mo_cycle *r, int c, int k0, double *y_zero, int *b_zero);

/**
 * Integrate nseg corner segments unrecorded from corner k0 of the cycle
 * starting at t0, restarting there if r->fresh; y_zero/b_zero as above.
 */
int mo_cycle_span(mo_cycle *r, double t0, int k0, int nseg, double *y_zero, int *b_zero);

/** Volumes of all actuators at time t of the current state into out (nact). */
void mo_cycle_volumes(mo_cycle *r, double t, double *out);

#endif
