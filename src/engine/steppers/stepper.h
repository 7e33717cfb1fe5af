/*
 * engine/steppers/stepper.h: one interface over every time-integration method.
 *
 * A stepper integrates the network ODE (engine/system.h) of one mo_data.
 * The simulator drives it segment by segment between waveform corners:
 * start() at a corner (or once, when corner restarts are off), then
 * advance() to each output time.  advance() never steps past tstop, stops
 * early at a root of the branch-boundary functions (setting
 * data->root_flags), and reports failures as a status with a message that
 * names the method and the time.
 */
#ifndef MORPHO_STEPPER_H
#define MORPHO_STEPPER_H

#include "engine/data.h"
#include "engine/model.h"
#include "base/error.h"

/** Operations of a stepper implementation. */
typedef struct mo_stepper_ops {
  /** (Re)start at t0 from state y0. */
  int (*start)(mo_stepper *s, double t0, const double *y0, mo_error *err);
  /**
   * Integrate to tout (<= tstop, the end of the current smooth segment).
   * On return y holds the state at *tret; *tret < tout only when *root is
   * set, i.e. a branch boundary was crossed (see data->root_flags).
   */
  int (*advance)(mo_stepper *s, double tout, double tstop, double *y, double *tret, int *root,
                 mo_error *err);
  /**
   * Take one internal step towards tstop (never past it).  On return y holds
   * the state at *tret; *root is set if the step ended at a root.  The
   * interval since the previous return is then covered by dense().
   */
  int (*step)(mo_stepper *s, double tstop, double *y, double *tret, int *root, mo_error *err);
  /** State at t inside the last step (dense output), into y. */
  int (*dense)(mo_stepper *s, double t, double *y, mo_error *err);
  /** Add this stepper's counters since make into st. */
  void (*stats)(mo_stepper *s, mo_stats *st);
  /** Accepted steps since make (cheap; used for the per-cycle work limit). */
  long (*steps)(mo_stepper *s);
  /** Volume supplied since the last start (NaN if not tracked). */
  double (*supplied)(mo_stepper *s);
  /** Free the stepper. */
  void (*free)(mo_stepper *s);
  /**
   * Optional (NULL when the method has none): forward sensitivities of the
   * state to its value at the next start().  sens_seed() gives their values
   * there (ns columns of length n, column-major) and switches them on;
   * later start()s carry them across restarts; sens_get() reads them at the
   * last return; sens_off() switches them off.
   */
  int (*sens_seed)(mo_stepper *s, int ns, const double *S0, mo_error *err);
  int (*sens_get)(mo_stepper *s, double *S, mo_error *err);
  void (*sens_off)(mo_stepper *s);
} mo_stepper_ops;

/** Common header of every stepper. */
struct mo_stepper {
  const mo_stepper_ops *ops; /**< implementation */
  const mo_model *m;         /**< model it is bound to (rebinding to a model of another
                                  method or fidelity level remakes the stepper) */
  mo_data *d;                /**< data that owns the stepper */
  int method;                /**< mo_method id */
};

/** Make the stepper of the model's method for data d. */
int mo_stepper_make(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err);

/** Free a stepper; NULL is a no-op. */
void mo_stepper_free(mo_stepper *s);

#endif
