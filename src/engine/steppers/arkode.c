/*
 * engine/steppers/arkode.c: SUNDIALS ARKODE steppers (see engine/steppers/arkode.h).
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
 *                assembled by mo_system_jacobian (engine/steppers/sunglue.c).
 * Tolerances: scalar rtol, atol scaled per component by mo_system_scale
 * (as CVODE).  Dense output is ARKODE's Hermite interpolant over the last
 * step (ARK/ERKStepGetDky), which also locates the roots.
 *
 * Every SUNDIALS return value is checked; callbacks return >0 on a
 * recoverable error (non-finite state) so that ARKODE retries with a
 * smaller step.  advance, step, dense output and the counters are the
 * common SUNDIALS stepper's (engine/steppers/sunglue.h).  ARKODE has no
 * quadrature here: supplied() is NaN.
 */
#include "engine/steppers/arkode.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>

#include "engine/steppers/method.h"
#include "engine/steppers/nvector.h"
#include "engine/steppers/sunglue.h"
#include "engine/system.h"

/* Order of both methods (the ERK and the DIRK table). */
#define ARK_ORDER 4

typedef struct ark_stepper {
  mo_sun_stepper sun; /* first: the common SUNDIALS stepper */
  int erk;            /* 1: ERKStep, 0: ARKStep (implicit only) */
  N_Vector abstol;
  SUNMatrix A;
  SUNLinearSolver LS;
} ark_stepper;

_Static_assert(ARK_SUCCESS == MO_SUN_SUCCESS && ARK_TSTOP_RETURN == MO_SUN_TSTOP_RETURN &&
                   ARK_ROOT_RETURN == MO_SUN_ROOT_RETURN && ARK_TOO_MUCH_WORK == MO_SUN_TOO_MUCH_WORK,
               "ARKODE's return codes are those of engine/steppers/sunglue.h");

/* ---- the two packages as the common stepper sees them ------------------------------ */

static int erk_evolve(mo_sun_stepper *ss, double tout, double tstop, double *t, int one_step) {
  (void)tstop;
  realtype tr = ss->t;
  int flag = ERKStepEvolve(ss->mem, tout, ss->y, &tr, one_step ? ARK_ONE_STEP : ARK_NORMAL);
  *t = tr;
  return flag;
}

static int dirk_evolve(mo_sun_stepper *ss, double tout, double tstop, double *t, int one_step) {
  (void)tstop;
  realtype tr = ss->t;
  int flag = ARKStepEvolve(ss->mem, tout, ss->y, &tr, one_step ? ARK_ONE_STEP : ARK_NORMAL);
  *t = tr;
  return flag;
}

static int erk_dky(void *mem, double t, N_Vector out) { return ERKStepGetDky(mem, t, 0, out); }
static int dirk_dky(void *mem, double t, N_Vector out) { return ARKStepGetDky(mem, t, 0, out); }

/* ARKStep counts the explicit and implicit right-hand sides apart */
static int dirk_num_rhs(void *mem, long *v) {
  long fe = 0, fi = 0;
  int f = ARKStepGetNumRhsEvals(mem, &fe, &fi);
  *v = fe + fi;
  return f;
}

static const mo_sun_pkg erk_pkg = {
    "ERKStep", erk_evolve, ERKStepSetStopTime, ERKStepGetRootInfo, erk_dky, ERKStepGetReturnFlagName,
    {ERKStepGetNumSteps, ERKStepGetNumRhsEvals, ERKStepGetNumErrTestFails, NULL, NULL, NULL, NULL, NULL},
    NULL, mo_sun_horizon_period,
    NULL, NULL, NULL, /* no root scan: the package's own root finding */
};

static const mo_sun_pkg dirk_pkg = {
    "ARKStep", dirk_evolve, ARKStepSetStopTime, ARKStepGetRootInfo, dirk_dky, ARKStepGetReturnFlagName,
    {ARKStepGetNumSteps, dirk_num_rhs, ARKStepGetNumErrTestFails, ARKStepGetNumNonlinSolvIters,
     ARKStepGetNumNonlinSolvConvFails, ARKStepGetNumJacEvals, ARKStepGetNumLinSolvSetups, ARKStepGetNumLinRhsEvals},
    NULL, mo_sun_horizon_period,
    NULL, NULL, NULL, /* no root scan: the package's own root finding */
};

/* ---- set-up -------------------------------------------------------------------- */

static int set_tolerances(ark_stepper *s, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  const mo_model *m = ss->base.d->model;
  const mo_data *d = ss->base.d;
  mo_sun_abstol(d, s->abstol, ss->n);
  double rtol = mo_data_rtol(d);
  int f = s->erk ? ERKStepSVtolerances(ss->mem, rtol, s->abstol) : ARKStepSVtolerances(ss->mem, rtol, s->abstol);
  if (f != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "%s SVtolerances failed: %s", ss->pkg->name, ss->base.d->solver_msg);
  f = s->erk ? ERKStepSetMaxNumSteps(ss->mem, m->set.max_steps) : ARKStepSetMaxNumSteps(ss->mem, m->set.max_steps);
  if (f != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "%s SetMaxNumSteps failed", ss->pkg->name);
  double hmax = isfinite(m->set.max_step) ? m->set.max_step : 0.0;
  f = s->erk ? ERKStepSetMaxStep(ss->mem, hmax) : ARKStepSetMaxStep(ss->mem, hmax);
  if (f != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "%s SetMaxStep failed", ss->pkg->name);
  return MO_OK;
}

static int erk_create(ark_stepper *s, double t0, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  mo_data *d = ss->base.d;
  const mo_model *m = d->model;
  ss->mem = ERKStepCreate(mo_sun_rhs, t0, ss->y, d->sunctx);
  if (!ss->mem) return mo_fail(err, MO_ENOMEM, "ERKStepCreate failed");
  if (ERKStepSetErrHandlerFn(ss->mem, mo_sun_errh, d) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ERKStepSetErrHandlerFn failed");
  if (ERKStepSetUserData(ss->mem, d) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ERKStepSetUserData failed");
  if (ERKStepSetOrder(ss->mem, ARK_ORDER) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ERKStepSetOrder failed: %s", d->solver_msg);
  int st = set_tolerances(s, err);
  if (st != MO_OK) return st;
  if (m->nroot > 0 && ERKStepRootInit(ss->mem, m->nroot, mo_sun_roots) != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ERKStepRootInit failed: %s", d->solver_msg);
  return MO_OK;
}

static int dirk_create(ark_stepper *s, double t0, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  mo_data *d = ss->base.d;
  const mo_model *m = d->model;
  ss->mem = ARKStepCreate(NULL, mo_sun_rhs, t0, ss->y, d->sunctx);
  if (!ss->mem) return mo_fail(err, MO_ENOMEM, "ARKStepCreate failed");
  if (ARKStepSetErrHandlerFn(ss->mem, mo_sun_errh, d) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ARKStepSetErrHandlerFn failed");
  if (ARKStepSetUserData(ss->mem, d) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ARKStepSetUserData failed");
  if (ARKStepSetOrder(ss->mem, ARK_ORDER) != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "ARKStepSetOrder failed: %s", d->solver_msg);
  int st = set_tolerances(s, err);
  if (st == MO_OK) st = mo_sun_linear_solver(d, ss->y, ss->n, m->set.linsol, &m->jac, &s->A, &s->LS, err);
  if (st != MO_OK) return st;
  /* attaching a linear solver selects ARKODE's Newton iteration */
  if (ARKStepSetLinearSolver(ss->mem, s->LS, s->A) != ARKLS_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ARKStepSetLinearSolver failed: %s", d->solver_msg);
  if (ARKStepSetJacFn(ss->mem, mo_sun_jac) != ARKLS_SUCCESS) return mo_fail(err, MO_ESOLVER, "ARKStepSetJacFn failed");
  if (m->nroot > 0 && ARKStepRootInit(ss->mem, m->nroot, mo_sun_roots) != ARK_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "ARKStepRootInit failed: %s", d->solver_msg);
  return MO_OK;
}

/* ---- operations ---------------------------------------------------------------- */

static int ark_start(mo_stepper *base, double t0, const double *y0, mo_error *err) {
  ark_stepper *s = (ark_stepper *)base;
  mo_sun_stepper *ss = &s->sun;
  memcpy(N_VGetArrayPointer(ss->y), y0, (size_t)ss->n * sizeof *y0);
  base->d->solver_msg[0] = '\0';
  ss->t = t0;
  if (!ss->mem) return s->erk ? erk_create(s, t0, err) : dirk_create(s, t0, err);
  mo_sun_before_reinit(ss);
  int f = s->erk ? ERKStepReInit(ss->mem, mo_sun_rhs, t0, ss->y) : ARKStepReInit(ss->mem, NULL, mo_sun_rhs, t0, ss->y);
  if (f != ARK_SUCCESS) return mo_fail(err, MO_ESOLVER, "%s ReInit failed: %s", ss->pkg->name, base->d->solver_msg);
  return set_tolerances(s, err);
}

static double ark_supplied(mo_stepper *base) {
  (void)base;
  return NAN; /* the supply quadrature is CVODES-only */
}

static void ark_free(mo_stepper *base) {
  ark_stepper *s = (ark_stepper *)base;
  if (s->sun.mem) {
    if (s->erk)
      ERKStepFree(&s->sun.mem);
    else
      ARKStepFree(&s->sun.mem);
  }
  if (s->LS) SUNLinSolFree(s->LS);
  if (s->A) SUNMatDestroy(s->A);
  if (s->sun.y) N_VDestroy(s->sun.y);
  if (s->abstol) N_VDestroy(s->abstol);
  if (s->sun.yd) N_VDestroy(s->sun.yd);
  free(s);
}

static const mo_stepper_ops ark_ops = {ark_start, mo_sun_advance, mo_sun_step, mo_sun_dense, mo_sun_stats, mo_sun_steps, ark_supplied, ark_free, NULL, NULL, NULL};

int mo_stepper_make_arkode(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  if (m->set.method != MO_METHOD_ARKODE_ERK && m->set.method != MO_METHOD_ARKODE_DIRK)
    return mo_fail(err, MO_EINTERNAL, "method %s is not an ARKODE method", mo_method_name(m->set.method));
  ark_stepper *s = calloc(1, sizeof *s);
  if (!s) return mo_fail(err, MO_ENOMEM, "out of memory");
  mo_sun_stepper *ss = &s->sun;
  ss->base.ops = &ark_ops;
  ss->base.m = m;
  ss->base.d = d;
  ss->base.method = m->set.method;
  s->erk = m->set.method == MO_METHOD_ARKODE_ERK;
  ss->pkg = s->erk ? &erk_pkg : &dirk_pkg;
  ss->n = m->ndyn;
  ss->y = mo_nvector_make(d->nvector, ss->n, d->sunctx);
  s->abstol = mo_nvector_make(d->nvector, ss->n, d->sunctx);
  ss->yd = mo_nvector_make(d->nvector, ss->n, d->sunctx);
  if (!ss->y || !s->abstol || !ss->yd) {
    ark_free(&ss->base);
    return mo_fail(err, MO_ENOMEM, "N_VNew_Serial failed");
  }
  *out = &ss->base;
  return MO_OK;
}
