/*
 * step_cvode.c: CVODES steppers (see engine/steppers/cvode.h).
 *
 * Equations: y' = f(t, y) of engine/system.h; quadrature Q' = supply(t, y)
 * (the flow out of the imposed-pressure nodes).  Method: CVODE BDF with
 * Newton and a dense or band direct solver (analytic or difference-quotient
 * Jacobian), or Adams-Moulton with fixed-point iteration.  Tolerances:
 * scalar rtol, atol scaled per component by mo_system_scale.  Every
 * SUNDIALS return value is checked; callbacks return >0 on a recoverable
 * error (non-finite state) so that CVODE retries with a smaller step.
 */
#include "engine/steppers/cvode.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "engine/steppers/method.h"
#include "engine/steppers/sunglue.h"
#include "engine/system.h"

typedef struct cv_stepper {
  mo_stepper base;
  void *mem;
  N_Vector y, yq, abstol, yd;
  SUNMatrix A;
  SUNLinearSolver LS;
  SUNNonlinearSolver NLS;
  int n;
  int band;
  int quad;           /* the supply quadrature (simulate.mass_balance) is on */
  mo_stats acc;       /* counters harvested before each re-initialisation */
} cv_stepper;

static int cv_quad(realtype t, N_Vector y, N_Vector qdot, void *ud) {
  mo_data *d = ud;
  int r = mo_system_rhs(d->model, d, t, N_VGetArrayPointer(y), d->ydot);
  if (r) return r;
  NV_Ith_S(qdot, 0) = mo_system_supply(d->model, d);
  return 0;
}

/* Add the live counters to into. */
static void harvest(cv_stepper *s, mo_stats *into) {
  long v;
  if (!s->mem) return;
  /* after a ReInit the linear-solver counters stay stale until a step is
   * taken: nothing happened since the last start, so add nothing */
  if (CVodeGetNumSteps(s->mem, &v) != CV_SUCCESS || v == 0) return;
  into->steps += v;
  if (CVodeGetNumRhsEvals(s->mem, &v) == CV_SUCCESS) into->rhs_evals += v;
  if (CVodeGetNumErrTestFails(s->mem, &v) == CV_SUCCESS) into->err_fails += v;
  if (CVodeGetNumNonlinSolvIters(s->mem, &v) == CV_SUCCESS) into->nl_iters += v;
  if (CVodeGetNumNonlinSolvConvFails(s->mem, &v) == CV_SUCCESS) into->nl_fails += v;
  if (s->LS) {
    if (CVodeGetNumJacEvals(s->mem, &v) == CV_SUCCESS) into->jac_evals += v;
    if (CVodeGetNumLinSolvSetups(s->mem, &v) == CV_SUCCESS) into->lin_setups += v;
    if (CVodeGetNumLinRhsEvals(s->mem, &v) == CV_SUCCESS) into->rhs_evals += v;
  }
  if (s->quad && CVodeGetQuadNumRhsEvals(s->mem, &v) == CV_SUCCESS) into->rhs_evals += v;
}

static int fail_at(const cv_stepper *s, mo_error *err, int status, const char *what, double t) {
  return mo_sun_fail(s->base.d, s->base.method, err, status, what, t);
}

static int set_tolerances(cv_stepper *s, mo_error *err) {
  const mo_model *m = s->base.d->model;
  for (int i = 0; i < s->n; ++i) NV_Ith_S(s->abstol, i) = m->set.atol * mo_system_scale(m, i);
  if (CVodeSVtolerances(s->mem, m->set.rtol, s->abstol) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSVtolerances failed: %s", s->base.d->solver_msg);
  if (s->quad && CVodeQuadSStolerances(s->mem, m->set.rtol, m->set.atol * mo_system_scale(m, 0)) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeQuadSStolerances failed: %s", s->base.d->solver_msg);
  if (CVodeSetMaxNumSteps(s->mem, m->set.max_steps) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSetMaxNumSteps failed");
  if (CVodeSetMaxStep(s->mem, isfinite(m->set.max_step) ? m->set.max_step : 0.0) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSetMaxStep failed");
  return MO_OK;
}

static int cv_create(cv_stepper *s, double t0, mo_error *err) {
  mo_data *d = s->base.d;
  const mo_model *m = d->model;
  int adams = s->base.method == MO_METHOD_CVODE_ADAMS;
  s->mem = CVodeCreate(adams ? CV_ADAMS : CV_BDF, d->sunctx);
  if (!s->mem) return mo_fail(err, MO_ENOMEM, "CVodeCreate failed");
  if (CVodeSetErrHandlerFn(s->mem, mo_sun_errh, d) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSetErrHandlerFn failed");
  if (CVodeInit(s->mem, mo_sun_rhs, t0, s->y) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeInit failed: %s", d->solver_msg);
  if (CVodeSetUserData(s->mem, d) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeSetUserData failed");
  s->quad = m->set.mass_balance;
  if (s->quad) {
    if (CVodeQuadInit(s->mem, cv_quad, s->yq) != CV_SUCCESS)
      return mo_fail(err, MO_ESOLVER, "CVodeQuadInit failed: %s", d->solver_msg);
    if (CVodeSetQuadErrCon(s->mem, SUNTRUE) != CV_SUCCESS)
      return mo_fail(err, MO_ESOLVER, "CVodeSetQuadErrCon failed");
  }
  int st = set_tolerances(s, err);
  if (st != MO_OK) return st;
  if (adams) {
    s->NLS = SUNNonlinSol_FixedPoint(s->y, 0, d->sunctx);
    if (!s->NLS) return mo_fail(err, MO_ENOMEM, "SUNNonlinSol_FixedPoint failed");
    if (CVodeSetNonlinearSolver(s->mem, s->NLS) != CV_SUCCESS)
      return mo_fail(err, MO_ESOLVER, "CVodeSetNonlinearSolver failed: %s", d->solver_msg);
  } else {
    s->band = m->set.use_band;
    if (s->band) {
      s->A = SUNBandMatrix(s->n, m->set.mu, m->set.ml, d->sunctx);
      s->LS = s->A ? SUNLinSol_Band(s->y, s->A, d->sunctx) : NULL;
    } else {
      s->A = SUNDenseMatrix(s->n, s->n, d->sunctx);
      s->LS = s->A ? SUNLinSol_Dense(s->y, s->A, d->sunctx) : NULL;
    }
    if (!s->A || !s->LS) return mo_fail(err, MO_ENOMEM, "SUNDIALS matrix or linear solver allocation failed");
    if (CVodeSetLinearSolver(s->mem, s->LS, s->A) != CVLS_SUCCESS)
      return mo_fail(err, MO_ESOLVER, "CVodeSetLinearSolver failed: %s", d->solver_msg);
    if (s->base.method == MO_METHOD_CVODE_BDF && CVodeSetJacFn(s->mem, mo_sun_jac) != CVLS_SUCCESS)
      return mo_fail(err, MO_ESOLVER, "CVodeSetJacFn failed");
  }
  if (m->nroot > 0 && CVodeRootInit(s->mem, m->nroot, mo_sun_roots) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeRootInit failed: %s", d->solver_msg);
  return MO_OK;
}

static int cv_start(mo_stepper *base, double t0, const double *y0, mo_error *err) {
  cv_stepper *s = (cv_stepper *)base;
  memcpy(N_VGetArrayPointer(s->y), y0, (size_t)s->n * sizeof *y0);
  NV_Ith_S(s->yq, 0) = 0.0;
  base->d->solver_msg[0] = '\0';
  if (!s->mem) return cv_create(s, t0, err);
  harvest(s, &s->acc);
  if (CVodeReInit(s->mem, t0, s->y) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeReInit failed: %s", base->d->solver_msg);
  NV_Ith_S(s->yq, 0) = 0.0;
  if (s->quad && CVodeQuadReInit(s->mem, s->yq) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeQuadReInit failed: %s", base->d->solver_msg);
  return set_tolerances(s, err);
}

static int cv_advance(mo_stepper *base, double tout, double tstop, double *y, double *tret,
                      int *root, mo_error *err) {
  cv_stepper *s = (cv_stepper *)base;
  mo_data *d = base->d;
  *root = 0;
  if (isfinite(tstop) && CVodeSetStopTime(s->mem, tstop) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSetStopTime failed");
  realtype t = 0.0;
  int flag = CVode(s->mem, tout, s->y, &t, CV_NORMAL);
  *tret = t;
  memcpy(y, N_VGetArrayPointer(s->y), (size_t)s->n * sizeof *y);
  switch (flag) {
  case CV_SUCCESS:
  case CV_TSTOP_RETURN:
    return MO_OK;
  case CV_ROOT_RETURN:
    if (CVodeGetRootInfo(s->mem, d->root_flags) != CV_SUCCESS)
      return mo_fail(err, MO_ESOLVER, "CVodeGetRootInfo failed");
    *root = 1;
    return MO_OK;
  case CV_TOO_MUCH_WORK:
    return fail_at(s, err, MO_EWORK, "too much work", t);
  case CV_TOO_CLOSE:
  case CV_TOO_MUCH_ACC:
  case CV_ERR_FAILURE:
  case CV_CONV_FAILURE:
  case CV_LSETUP_FAIL:
  case CV_LSOLVE_FAIL:
  case CV_RHSFUNC_FAIL:
  case CV_REPTD_RHSFUNC_ERR:
  case CV_UNREC_RHSFUNC_ERR:
  case CV_FIRST_RHSFUNC_ERR:
  case CV_RTFUNC_FAIL:
  default:
    return fail_at(s, err, MO_ESOLVER, CVodeGetReturnFlagName(flag), t);
  }
}

static int cv_step(mo_stepper *base, double tstop, double *y, double *tret, int *root, mo_error *err) {
  cv_stepper *s = (cv_stepper *)base;
  mo_data *d = base->d;
  *root = 0;
  if (CVodeSetStopTime(s->mem, tstop) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeSetStopTime failed");
  realtype t = 0.0;
  int flag = CVode(s->mem, tstop, s->y, &t, CV_ONE_STEP);
  *tret = t;
  memcpy(y, N_VGetArrayPointer(s->y), (size_t)s->n * sizeof *y);
  if (flag == CV_SUCCESS || flag == CV_TSTOP_RETURN) return MO_OK;
  if (flag == CV_ROOT_RETURN) {
    if (CVodeGetRootInfo(s->mem, d->root_flags) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeGetRootInfo failed");
    *root = 1;
    return MO_OK;
  }
  if (flag == CV_TOO_MUCH_WORK) return fail_at(s, err, MO_EWORK, "too much work", t);
  return fail_at(s, err, MO_ESOLVER, CVodeGetReturnFlagName(flag), t);
}

static int cv_dense(mo_stepper *base, double t, double *y, mo_error *err) {
  cv_stepper *s = (cv_stepper *)base;
  int flag = CVodeGetDky(s->mem, t, 0, s->yd);
  if (flag != CV_SUCCESS) return fail_at(s, err, MO_ESOLVER, "dense output outside the last step", t);
  memcpy(y, N_VGetArrayPointer(s->yd), (size_t)s->n * sizeof *y);
  return MO_OK;
}

static void cv_stats(mo_stepper *base, mo_stats *st) {
  cv_stepper *s = (cv_stepper *)base;
  mo_stats_add_counters(st, &s->acc, 1);
  harvest(s, st);
}

static long cv_steps(mo_stepper *base) {
  cv_stepper *s = (cv_stepper *)base;
  long v = 0;
  if (s->mem && CVodeGetNumSteps(s->mem, &v) != CV_SUCCESS) v = 0;
  return s->acc.steps + v;
}

static double cv_supplied(mo_stepper *base) {
  cv_stepper *s = (cv_stepper *)base;
  realtype tq;
  if (!s->mem || !s->quad || CVodeGetQuad(s->mem, &tq, s->yq) != CV_SUCCESS) return NAN;
  return NV_Ith_S(s->yq, 0);
}

static void cv_free(mo_stepper *base) {
  cv_stepper *s = (cv_stepper *)base;
  if (s->mem) CVodeFree(&s->mem);
  if (s->LS) SUNLinSolFree(s->LS);
  if (s->A) SUNMatDestroy(s->A);
  if (s->NLS) SUNNonlinSolFree(s->NLS);
  if (s->y) N_VDestroy(s->y);
  if (s->yq) N_VDestroy(s->yq);
  if (s->abstol) N_VDestroy(s->abstol);
  if (s->yd) N_VDestroy(s->yd);
  free(s);
}

static const mo_stepper_ops cv_ops = {cv_start, cv_advance, cv_step, cv_dense, cv_stats, cv_steps, cv_supplied, cv_free};

int mo_stepper_make_cvode(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  cv_stepper *s = calloc(1, sizeof *s);
  if (!s) return mo_fail(err, MO_ENOMEM, "out of memory");
  s->base.ops = &cv_ops;
  s->base.m = m;
  s->base.d = d;
  s->base.method = m->set.method;
  s->n = m->ndyn;
  s->y = N_VNew_Serial(s->n, d->sunctx);
  s->yq = N_VNew_Serial(1, d->sunctx);
  s->abstol = N_VNew_Serial(s->n, d->sunctx);
  s->yd = N_VNew_Serial(s->n, d->sunctx);
  if (!s->y || !s->yq || !s->abstol || !s->yd) {
    cv_free(&s->base);
    return mo_fail(err, MO_ENOMEM, "N_VNew_Serial failed");
  }
  /* fused vector operations: CVODE then combines several vector updates
   * into one pass, which matters for the small systems of these scenes */
  if (N_VEnableFusedOps_Serial(s->y, SUNTRUE) != 0) {
    cv_free(&s->base);
    return mo_fail(err, MO_ESOLVER, "N_VEnableFusedOps_Serial failed");
  }
  *out = &s->base;
  return MO_OK;
}
