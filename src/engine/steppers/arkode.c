/*
 * step_arkode.c: SUNDIALS ARKODE steppers (see engine/steppers/arkode.h).
 *
 * Equations: y' = f(t, y) of engine/system.h (levels 0-2: y = the volume
 * changes dv_i of the dynamic actuators, m^3; level 3: their gas masses,
 * kg), with the root functions g_k = dv_d(k) - v_k of the branch boundaries.
 *
 * Methods:
 *   arkode-erk   ERKStep, explicit Runge-Kutta of order 4 (ERKStepSetOrder(4):
 *                ARKODE's default 4th-order table, ARKODE_ZONNEVELD_5_3_4,
 *                5 stages with an embedded 3rd-order error estimate).  No
 *                Jacobian; on stiff networks the step is limited by
 *                stability, and a run may end with MO_EWORK.
 *   arkode-dirk  ARKStep with the implicit part only (fi = f, fe = NULL),
 *                order 4 (ARKStepSetOrder(4): ARKODE's default 4th-order
 *                implicit table, ARKODE_SDIRK_5_3_4, an L-stable 5-stage
 *                SDIRK; every stage is implicit, so it is not an ESDIRK as
 *                method.h's description says), modified Newton with a dense
 *                or band direct solver and the analytic Jacobian df/dy
 *                assembled by mo_system_jacobian (as cv_jac in step_cvode.c).
 * Tolerances: scalar rtol, atol scaled per component by mo_system_scale
 * (as CVODE).  Dense output is ARKODE's Hermite interpolant over the last
 * step (ARK/ERKStepGetDky), which also locates the roots.
 *
 * Every SUNDIALS return value is checked; callbacks return >0 on a
 * recoverable error (non-finite state) so that ARKODE retries with a
 * smaller step.  The counters are harvested before each re-initialisation
 * (ReInit resets them).  ARKODE has no quadrature here: supplied() is NaN.
 */
#include "engine/steppers/arkode.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "engine/steppers/method.h"
#include "engine/steppers/sunglue.h"
#include "engine/system.h"

/* Order of both methods (the ERK and the DIRK table). */
#define ARK_ORDER 4

typedef struct ark_stepper {
  mo_stepper base;
  void *mem;
  int erk;            /* 1: ERKStep, 0: ARKStep (implicit only) */
  N_Vector y, abstol, yd;
  SUNMatrix A;
  SUNLinearSolver LS;
  int n;
  int band;
  double t;           /* time of the last return (or of the start) */
  int fresh;          /* re-initialised, not evolved since: live counters are stale */
  mo_stats acc;       /* counters harvested before each re-initialisation */
} ark_stepper;

/* ---- callbacks --------------------------------------------------------------- */

/* ---- ERKStep / ARKStep dispatch ------------------------------------------------ */

static int ark_set_stop(ark_stepper *s, double tstop) {
  return s->erk ? ERKStepSetStopTime(s->mem, tstop) : ARKStepSetStopTime(s->mem, tstop);
}

static int ark_evolve(ark_stepper *s, double tout, double *t, int task) {
  realtype tr = s->t;
  s->fresh = 0;
  int flag = s->erk ? ERKStepEvolve(s->mem, tout, s->y, &tr, task) : ARKStepEvolve(s->mem, tout, s->y, &tr, task);
  *t = tr;
  return flag;
}

static int ark_root_info(ark_stepper *s, int *flags) {
  return s->erk ? ERKStepGetRootInfo(s->mem, flags) : ARKStepGetRootInfo(s->mem, flags);
}

static const char *ark_flag_name(const ark_stepper *s, int flag) {
  return s->erk ? ERKStepGetReturnFlagName(flag) : ARKStepGetReturnFlagName(flag);
}

/* Add the live counters to into.  ReInit zeroes the step and evaluation
 * counters at once but the nonlinear and linear solver counters only at
 * the first step after it: between a ReInit and that step the true count
 * since the ReInit is 0, so a fresh memory contributes nothing. */
static void harvest(ark_stepper *s, mo_stats *into) {
  long v, w;
  if (!s->mem || s->fresh) return;
  if (s->erk) {
    if (ERKStepGetNumSteps(s->mem, &v) == ARK_SUCCESS) into->steps += v;
    if (ERKStepGetNumRhsEvals(s->mem, &v) == ARK_SUCCESS) into->rhs_evals += v;
    if (ERKStepGetNumErrTestFails(s->mem, &v) == ARK_SUCCESS) into->err_fails += v;
    return;
  }
  if (ARKStepGetNumSteps(s->mem, &v) == ARK_SUCCESS) into->steps += v;
  if (ARKStepGetNumRhsEvals(s->mem, &v, &w) == ARK_SUCCESS) into->rhs_evals += v + w;
  if (ARKStepGetNumErrTestFails(s->mem, &v) == ARK_SUCCESS) into->err_fails += v;
  if (ARKStepGetNumNonlinSolvIters(s->mem, &v) == ARK_SUCCESS) into->nl_iters += v;
  if (ARKStepGetNumNonlinSolvConvFails(s->mem, &v) == ARK_SUCCESS) into->nl_fails += v;
  if (ARKStepGetNumJacEvals(s->mem, &v) == ARKLS_SUCCESS) into->jac_evals += v;
  if (ARKStepGetNumLinSolvSetups(s->mem, &v) == ARK_SUCCESS) into->lin_setups += v;
  if (ARKStepGetNumLinRhsEvals(s->mem, &v) == ARKLS_SUCCESS) into->rhs_evals += v;
}

static int fail_at(const ark_stepper *s, mo_error *err, int status, const char *what, double t) {
  return mo_sun_fail(s->base.d, s->base.method, err, status, what, t);
}

/* ---- set-up -------------------------------------------------------------------- */

static int set_tolerances(ark_stepper *s, mo_error *err) {
  const mo_model *m = s->base.d->model;
  for (int i = 0; i < s->n; ++i) NV_Ith_S(s->abstol, i) = m->set.atol * mo_system_scale(m, i);
  int f = s->erk ? ERKStepSVtolerances(s->mem, m->set.rtol, s->abstol)
                 : ARKStepSVtolerances(s->mem, m->set.rtol, s->abstol);
  if (f != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "%sStepSVtolerances failed: %s", s->erk ? "ERK" : "ARK", s->base.d->solver_msg);
  f = s->erk ? ERKStepSetMaxNumSteps(s->mem, m->set.max_steps) : ARKStepSetMaxNumSteps(s->mem, m->set.max_steps);
  if (f != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "%sStepSetMaxNumSteps failed", s->erk ? "ERK" : "ARK");
  double hmax = isfinite(m->set.max_step) ? m->set.max_step : 0.0;
  f = s->erk ? ERKStepSetMaxStep(s->mem, hmax) : ARKStepSetMaxStep(s->mem, hmax);
  if (f != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "%sStepSetMaxStep failed", s->erk ? "ERK" : "ARK");
  return MO_OK;
}

static int erk_create(ark_stepper *s, double t0, mo_error *err) {
  mo_data *d = s->base.d;
  const mo_model *m = d->model;
  s->mem = ERKStepCreate(mo_sun_rhs, t0, s->y, d->sunctx);
  if (!s->mem) return mo_fail(err, MO_ENOMEM, "ERKStepCreate failed");
  if (ERKStepSetErrHandlerFn(s->mem, mo_sun_errh, d) != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ERKStepSetErrHandlerFn failed");
  if (ERKStepSetUserData(s->mem, d) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ERKStepSetUserData failed");
  if (ERKStepSetOrder(s->mem, ARK_ORDER) != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ERKStepSetOrder failed: %s", d->solver_msg);
  int st = set_tolerances(s, err);
  if (st != MO_OK) return st;
  if (m->nroot > 0 && ERKStepRootInit(s->mem, m->nroot, mo_sun_roots) != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ERKStepRootInit failed: %s", d->solver_msg);
  return MO_OK;
}

static int dirk_create(ark_stepper *s, double t0, mo_error *err) {
  mo_data *d = s->base.d;
  const mo_model *m = d->model;
  s->mem = ARKStepCreate(NULL, mo_sun_rhs, t0, s->y, d->sunctx);
  if (!s->mem) return mo_fail(err, MO_ENOMEM, "ARKStepCreate failed");
  if (ARKStepSetErrHandlerFn(s->mem, mo_sun_errh, d) != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ARKStepSetErrHandlerFn failed");
  if (ARKStepSetUserData(s->mem, d) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ARKStepSetUserData failed");
  if (ARKStepSetOrder(s->mem, ARK_ORDER) != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ARKStepSetOrder failed: %s", d->solver_msg);
  int st = set_tolerances(s, err);
  if (st != MO_OK) return st;
  s->band = m->set.use_band;
  if (s->band) {
    s->A = SUNBandMatrix(s->n, m->set.mu, m->set.ml, d->sunctx);
    s->LS = s->A ? SUNLinSol_Band(s->y, s->A, d->sunctx) : NULL;
  } else {
    s->A = SUNDenseMatrix(s->n, s->n, d->sunctx);
    s->LS = s->A ? SUNLinSol_Dense(s->y, s->A, d->sunctx) : NULL;
  }
  if (!s->A || !s->LS) return mo_fail(err, MO_ENOMEM, "SUNDIALS matrix or linear solver allocation failed");
  /* attaching a linear solver selects ARKODE's Newton iteration */
  if (ARKStepSetLinearSolver(s->mem, s->LS, s->A) != ARKLS_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ARKStepSetLinearSolver failed: %s", d->solver_msg);
  if (ARKStepSetJacFn(s->mem, mo_sun_jac) != ARKLS_SUCCESS) return mo_fail(err, MO_ESOLVER, "ARKStepSetJacFn failed");
  if (m->nroot > 0 && ARKStepRootInit(s->mem, m->nroot, mo_sun_roots) != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ARKStepRootInit failed: %s", d->solver_msg);
  return MO_OK;
}

/* ---- operations ---------------------------------------------------------------- */

static int ark_start(mo_stepper *base, double t0, const double *y0, mo_error *err) {
  ark_stepper *s = (ark_stepper *)base;
  memcpy(N_VGetArrayPointer(s->y), y0, (size_t)s->n * sizeof *y0);
  base->d->solver_msg[0] = '\0';
  s->t = t0;
  if (!s->mem) return s->erk ? erk_create(s, t0, err) : dirk_create(s, t0, err);
  harvest(s, &s->acc);
  int f = s->erk ? ERKStepReInit(s->mem, mo_sun_rhs, t0, s->y) : ARKStepReInit(s->mem, NULL, mo_sun_rhs, t0, s->y);
  if (f != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "%sStepReInit failed: %s", s->erk ? "ERK" : "ARK", base->d->solver_msg);
  s->fresh = 1;
  return set_tolerances(s, err);
}

/* Common return handling of advance() and step(). */
static int finish(ark_stepper *s, int flag, double t, double *y, double *tret, int *root, mo_error *err) {
  mo_data *d = s->base.d;
  *tret = t;
  s->t = t;
  memcpy(y, N_VGetArrayPointer(s->y), (size_t)s->n * sizeof *y);
  switch (flag) {
  case ARK_SUCCESS:
  case ARK_TSTOP_RETURN:
    return MO_OK;
  case ARK_ROOT_RETURN:
    if (ark_root_info(s, d->root_flags) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ARKODE GetRootInfo failed");
    *root = 1;
    return MO_OK;
  case ARK_TOO_MUCH_WORK:
    return fail_at(s, err, MO_EWORK, "too much work", t);
  default:
    return fail_at(s, err, MO_ESOLVER, ark_flag_name(s, flag), t);
  }
}

static int ark_advance(mo_stepper *base, double tout, double tstop, double *y, double *tret, int *root,
                       mo_error *err) {
  ark_stepper *s = (ark_stepper *)base;
  *root = 0;
  if (isfinite(tstop) && ark_set_stop(s, tstop) != ARK_SUCCESS)
    return fail_at(s, err, MO_ESOLVER, "setting the stop time failed", tstop);
  double t = s->t;
  int flag = ark_evolve(s, tout, &t, ARK_NORMAL);
  return finish(s, flag, t, y, tret, root, err);
}

static int ark_step(mo_stepper *base, double tstop, double *y, double *tret, int *root, mo_error *err) {
  ark_stepper *s = (ark_stepper *)base;
  *root = 0;
  /* In one-step mode tout only gives the direction and, on the first step
   * after a (re)start, the scale of the initial step: without a stop time
   * use one period ahead, never infinity. */
  double tout = tstop;
  if (isfinite(tstop)) {
    if (ark_set_stop(s, tstop) != ARK_SUCCESS) return fail_at(s, err, MO_ESOLVER, "setting the stop time failed", tstop);
  } else {
    tout = s->t + base->d->model->period;
  }
  double t = s->t;
  int flag = ark_evolve(s, tout, &t, ARK_ONE_STEP);
  return finish(s, flag, t, y, tret, root, err);
}

static int ark_dense(mo_stepper *base, double t, double *y, mo_error *err) {
  ark_stepper *s = (ark_stepper *)base;
  int flag = s->erk ? ERKStepGetDky(s->mem, t, 0, s->yd) : ARKStepGetDky(s->mem, t, 0, s->yd);
  if (flag != ARK_SUCCESS) return fail_at(s, err, MO_ESOLVER, "dense output outside the last step", t);
  memcpy(y, N_VGetArrayPointer(s->yd), (size_t)s->n * sizeof *y);
  return MO_OK;
}

static void ark_stats(mo_stepper *base, mo_stats *st) {
  ark_stepper *s = (ark_stepper *)base;
  mo_stats_add_counters(st, &s->acc, 1);
  harvest(s, st);
}

static long ark_steps(mo_stepper *base) {
  ark_stepper *s = (ark_stepper *)base;
  long v = 0;
  if (s->mem && !s->fresh) {
    int f = s->erk ? ERKStepGetNumSteps(s->mem, &v) : ARKStepGetNumSteps(s->mem, &v);
    if (f != ARK_SUCCESS) v = 0;
  }
  return s->acc.steps + v;
}

static double ark_supplied(mo_stepper *base) {
  (void)base;
  return NAN; /* the supply quadrature is CVODES-only */
}

static void ark_free(mo_stepper *base) {
  ark_stepper *s = (ark_stepper *)base;
  if (s->mem) {
    if (s->erk)
      ERKStepFree(&s->mem);
    else
      ARKStepFree(&s->mem);
  }
  if (s->LS) SUNLinSolFree(s->LS);
  if (s->A) SUNMatDestroy(s->A);
  if (s->y) N_VDestroy(s->y);
  if (s->abstol) N_VDestroy(s->abstol);
  if (s->yd) N_VDestroy(s->yd);
  free(s);
}

static const mo_stepper_ops ark_ops = {ark_start, ark_advance, ark_step, ark_dense, ark_stats, ark_steps, ark_supplied, ark_free};

int mo_stepper_make_arkode(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  if (m->set.method != MO_METHOD_ARKODE_ERK && m->set.method != MO_METHOD_ARKODE_DIRK)
    return mo_fail(err, MO_EINTERNAL, "method %s is not an ARKODE method", mo_method_name(m->set.method));
  ark_stepper *s = calloc(1, sizeof *s);
  if (!s) return mo_fail(err, MO_ENOMEM, "out of memory");
  s->base.ops = &ark_ops;
  s->base.m = m;
  s->base.d = d;
  s->base.method = m->set.method;
  s->erk = m->set.method == MO_METHOD_ARKODE_ERK;
  s->n = m->ndyn;
  s->y = N_VNew_Serial(s->n, d->sunctx);
  s->abstol = N_VNew_Serial(s->n, d->sunctx);
  s->yd = N_VNew_Serial(s->n, d->sunctx);
  if (!s->y || !s->abstol || !s->yd) {
    ark_free(&s->base);
    return mo_fail(err, MO_ENOMEM, "N_VNew_Serial failed");
  }
  *out = &s->base;
  return MO_OK;
}
