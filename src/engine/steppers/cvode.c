/*
 * engine/steppers/cvode.c: CVODES steppers (see engine/steppers/cvode.h).
 *
 * Equations: y' = f(t, y) of engine/system.h; quadrature Q' = supply(t, y)
 * (the flow out of the imposed-pressure nodes).  Method: CVODE BDF with
 * Newton and a dense or band direct solver (analytic or difference-quotient
 * Jacobian) or a CSR one (the tree solver or KLU, with the Newton matrix
 * I - gamma J formed by cv_linsys from the analytic Jacobian: sunglue.h's
 * mo_csr_system), or Adams-Moulton with fixed-point iteration.  Tolerances:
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
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "engine/steppers/method.h"
#include "engine/steppers/nvector.h"
#include "engine/steppers/sunglue.h"
#include "engine/system.h"

typedef struct cv_stepper {
  mo_sun_stepper sun; /* first: the common SUNDIALS stepper (sun.y is the state) */
  N_Vector yq, abstol;
  SUNMatrix A;
  SUNLinearSolver LS;
  SUNNonlinearSolver NLS;
  int quad;           /* the supply quadrature (simulate.mass_balance) is on */
  /* forward sensitivities (engine/periodic.c's monodromy) */
  int ns;             /* columns allocated in yS */
  N_Vector *yS;       /* their values (seed, or carried across restarts) */
  realtype *yS_atol;  /* their absolute tolerances (MO_SENS_ATOL), ns of them: set at every start */
  int sens_init;      /* CVodeSensInit done */
  int sens_on;        /* computed in the current integration */
  int seeded;         /* yS holds a seed for the next start */
  int sens_stale;     /* sens_off's CVodeSensToggleOff failed: CVODE still integrates them (sens_retire) */
  int roots_on;       /* CVODE locates the roots (CVodeRootInit with the model's nroot) */
  mo_csr_system csr;  /* M = I - gamma J for the CSR solvers (cv_linsys) */
} cv_stepper;

/* Tolerances of the sensitivities (dimensionless d y(t) / d y(t0)): a
 * Newton iteration on the periodic map converges with a Jacobian good to a
 * few digits, and tighter sensitivity tolerances only cost steps. */
#define MO_SENS_RTOL 1e-5
#define MO_SENS_ATOL 1e-5

_Static_assert(CV_SUCCESS == MO_SUN_SUCCESS && CV_TSTOP_RETURN == MO_SUN_TSTOP_RETURN &&
                   CV_ROOT_RETURN == MO_SUN_ROOT_RETURN && CV_TOO_MUCH_WORK == MO_SUN_TOO_MUCH_WORK,
               "CVODE's return codes are those of engine/steppers/sunglue.h");

/* CVODE's user data is the stepper, where its linear system lives (cv_linsys);
 * the callbacks take the mo_data from it. */
static mo_data *data_of(void *ud) { return ((cv_stepper *)ud)->sun.base.d; }

static int cv_rhs(realtype t, N_Vector y, N_Vector ydot, void *ud) { return mo_sun_rhs(t, y, ydot, data_of(ud)); }

static int cv_root_fn(realtype t, N_Vector y, realtype *g, void *ud) { return mo_sun_roots(t, y, g, data_of(ud)); }

static int cv_jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector tmp1, N_Vector tmp2,
                  N_Vector tmp3) {
  return mo_sun_jac(t, y, fy, J, data_of(ud), tmp1, tmp2, tmp3);
}

static int cv_quad(realtype t, N_Vector y, N_Vector qdot, void *ud) {
  mo_data *d = data_of(ud);
  int r = mo_system_rhs(d->model, d, t, N_VGetArrayPointer(y), d->ydot);
  if (r) return r;
  NV_Ith_S(qdot, 0) = mo_system_supply(d->model, d);
  return 0;
}

/* s_i' = J(t, y) s_i for every column: the edge slopes at (t, y), then one
 * Jacobian-vector product per column. */
static int cv_sens_rhs(int ns, realtype t, N_Vector y, N_Vector ydot, N_Vector *yS, N_Vector *ySdot, void *ud,
                       N_Vector tmp1, N_Vector tmp2) {
  (void)ydot;
  (void)tmp2;
  mo_data *d = data_of(ud);
  int r = mo_system_rhs(d->model, d, t, N_VGetArrayPointer(y), N_VGetArrayPointer(tmp1));
  if (r) return r;
  for (int i = 0; i < ns; ++i) mo_system_jvp(d->model, d, N_VGetArrayPointer(yS[i]), N_VGetArrayPointer(ySdot[i]));
  return 0;
}

/* The package as the common stepper sees it. */
static int cv_evolve(mo_sun_stepper *ss, double tout, double tstop, double *t, int one_step) {
  (void)tstop;
  realtype tr = ss->t;
  int flag = CVode(ss->mem, tout, ss->y, &tr, one_step ? CV_ONE_STEP : CV_NORMAL);
  *t = tr;
  return flag;
}

static int cv_dky(void *mem, double t, N_Vector out) { return CVodeGetDky(mem, t, 0, out); }

static int cv_dky_k(void *mem, double t, int k, N_Vector out) { return CVodeGetDky(mem, t, k, out); }

static int cv_last_step(void *mem, double *h) {
  realtype v = 0.0;
  int flag = CVodeGetLastStep(mem, &v);
  *h = v;
  return flag;
}

/* Largest order of the methods (CVODE's defaults): the scan's polynomial degree. */
#define CV_BDF_QMAX 5
#define CV_ADAMS_QMAX 12

/* the linear solver's counters (BDF) and the quadrature's evaluations */
static void cv_more_counters(mo_sun_stepper *ss, mo_stats *into) {
  const cv_stepper *s = (const cv_stepper *)ss;
  long v;
  if (s->LS) {
    if (CVodeGetNumJacEvals(ss->mem, &v) == CV_SUCCESS) into->jac_evals += v;
    if (CVodeGetNumLinSolvSetups(ss->mem, &v) == CV_SUCCESS) into->lin_setups += v;
    if (CVodeGetNumLinRhsEvals(ss->mem, &v) == CV_SUCCESS) into->rhs_evals += v;
  }
  if (s->quad && CVodeGetQuadNumRhsEvals(ss->mem, &v) == CV_SUCCESS) into->rhs_evals += v;
}

static const mo_sun_pkg cvode_pkg = {
    "CVODE",
    cv_evolve,
    CVodeSetStopTime,
    CVodeGetRootInfo,
    cv_dky,
    CVodeGetReturnFlagName,
    {CVodeGetNumSteps, CVodeGetNumRhsEvals, CVodeGetNumErrTestFails, CVodeGetNumNonlinSolvIters,
     CVodeGetNumNonlinSolvConvFails, NULL, NULL, NULL},
    cv_more_counters,
    NULL, /* without a stop time tout may be infinite */
    cv_dky_k,
    CVodeGetLastOrder,
    cv_last_step,
};

static int set_tolerances(cv_stepper *s, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  const mo_model *m = ss->base.d->model;
  const mo_data *d = ss->base.d;
  mo_sun_abstol(d, s->abstol, ss->n);
  if (CVodeSVtolerances(ss->mem, mo_data_rtol(d), s->abstol) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSVtolerances failed: %s", ss->base.d->solver_msg);
  if (s->quad && CVodeQuadSStolerances(ss->mem, mo_data_rtol(d), mo_data_atol(d) * mo_system_scale(m, 0)) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeQuadSStolerances failed: %s", ss->base.d->solver_msg);
  if (CVodeSetMaxNumSteps(ss->mem, m->set.max_steps) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeSetMaxNumSteps failed");
  if (CVodeSetMaxStep(ss->mem, isfinite(m->set.max_step) ? m->set.max_step : 0.0) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSetMaxStep failed");
  return MO_OK;
}

/* CVODE's linear-system function for the CSR solvers (engine/steppers/sunglue.h). */
static int cv_linsys(realtype t, N_Vector y, N_Vector fy, SUNMatrix A, booleantype jok, booleantype *jcur,
                     realtype gamma, void *ud, N_Vector tmp1, N_Vector tmp2, N_Vector tmp3) {
  (void)fy;
  (void)tmp2;
  (void)tmp3;
  cv_stepper *s = ud;
  *jcur = !jok;
  return mo_csr_system_fill(&s->csr, s->sun.base.d, t, y, tmp1, A, jok, gamma);
}

/* The analytic Jacobian: through cv_linsys on a CSR pattern, else through CVLS's own linear system. */
static int cv_jacobian(cv_stepper *s, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  const mo_model *m = ss->base.d->model;
  int csr = m->set.linsol == MO_LINSOL_SPARSE || m->set.linsol == MO_LINSOL_TREE;
  if (!csr) return CVodeSetJacFn(ss->mem, cv_jac) == CVLS_SUCCESS ? MO_OK : mo_fail(err, MO_ESOLVER, "CVodeSetJacFn failed");
  int st = mo_csr_system_make(&s->csr, &m->jac, s->A);
  if (st != MO_OK) return mo_fail(err, st, "the CSR Newton matrix could not be set up");
  return CVodeSetLinSysFn(ss->mem, cv_linsys) == CVLS_SUCCESS ? MO_OK : mo_fail(err, MO_ESOLVER, "CVodeSetLinSysFn failed");
}

/* Newton with a direct solver (BDF; analytic Jacobian for cvode-bdf), or fixed-point iteration (Adams). */
static int cv_solvers(cv_stepper *s, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  mo_data *d = ss->base.d;
  if (ss->base.method == MO_METHOD_CVODE_ADAMS) {
    s->NLS = SUNNonlinSol_FixedPoint(ss->y, 0, d->sunctx);
    if (!s->NLS) return mo_fail(err, MO_ENOMEM, "SUNNonlinSol_FixedPoint failed");
    if (CVodeSetNonlinearSolver(ss->mem, s->NLS) != CV_SUCCESS)
      return mo_fail(err, MO_ESOLVER, "CVodeSetNonlinearSolver failed: %s", d->solver_msg);
    return MO_OK;
  }
  int st = mo_sun_linear_solver(d, ss->y, ss->n, d->model->set.linsol, &d->model->jac, &s->A, &s->LS, err);
  if (st != MO_OK) return st;
  if (CVodeSetLinearSolver(ss->mem, s->LS, s->A) != CVLS_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSetLinearSolver failed: %s", d->solver_msg);
  return ss->base.method == MO_METHOD_CVODE_BDF ? cv_jacobian(s, err) : MO_OK;
}

static int cv_create(cv_stepper *s, double t0, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  mo_data *d = ss->base.d;
  const mo_model *m = d->model;
  ss->mem = CVodeCreate(ss->base.method == MO_METHOD_CVODE_ADAMS ? CV_ADAMS : CV_BDF, d->sunctx);
  if (!ss->mem) return mo_fail(err, MO_ENOMEM, "CVodeCreate failed");
  if (CVodeSetErrHandlerFn(ss->mem, mo_sun_errh, d) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeSetErrHandlerFn failed");
  if (CVodeInit(ss->mem, cv_rhs, t0, ss->y) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeInit failed: %s", d->solver_msg);
  if (CVodeSetUserData(ss->mem, s) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeSetUserData failed");
  s->quad = m->set.mass_balance;
  if (s->quad) {
    if (CVodeQuadInit(ss->mem, cv_quad, s->yq) != CV_SUCCESS)
      return mo_fail(err, MO_ESOLVER, "CVodeQuadInit failed: %s", d->solver_msg);
    if (CVodeSetQuadErrCon(ss->mem, SUNTRUE) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeSetQuadErrCon failed");
  }
  int st = set_tolerances(s, err);
  if (st == MO_OK) st = cv_solvers(s, err);
  if (st == MO_OK && m->nroot > 0 && !ss->scan && CVodeRootInit(ss->mem, m->nroot, cv_root_fn) != CV_SUCCESS)
    st = mo_fail(err, MO_ESOLVER, "CVodeRootInit failed: %s", d->solver_msg);
  s->roots_on = m->nroot > 0 && !ss->scan;
  return st;
}

/* Root finding on or off as the data asks (d->roots_needed), at a start
 * only: CVODE initialises its root bookkeeping at the first step after an
 * (re)initialisation.  Off, CVODE neither evaluates the nroot functions
 * after every step nor returns at their zeros; the steps themselves are the
 * same, since a root return only interpolates within the step taken. */
static int cv_roots(cv_stepper *s, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  mo_data *d = ss->base.d;
  int want = d->roots_needed && d->model->nroot > 0 && !ss->scan; /* the scan locates them otherwise */
  if (want == s->roots_on) return MO_OK;
  if (CVodeRootInit(ss->mem, want ? d->model->nroot : 0, cv_root_fn) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeRootInit failed: %s", d->solver_msg);
  s->roots_on = want;
  return MO_OK;
}

/* The sensitivities at t (the last return: with the root scan, advance()
 * may return inside the integrator's last step, where CVodeGetSens, which
 * gives them at CVODE's own last return, would not be). */
static int sens_at(cv_stepper *s, double t) { return CVodeGetSensDky(s->sun.mem, t, 0, s->yS); }

/* Sensitivities at a start from yS: the seed, or the values cv_start took
 * at the last return (the restart's state is the state there). */
static int cv_sens_start(cv_stepper *s, mo_error *err) {
  mo_sun_stepper *ss = &s->sun;
  mo_data *d = ss->base.d;
  if (!s->sens_on) return MO_OK;
  s->seeded = 0;
  int flag = s->sens_init ? CVodeSensReInit(ss->mem, CV_STAGGERED, s->yS)
                          : CVodeSensInit(ss->mem, s->ns, CV_STAGGERED, cv_sens_rhs, s->yS);
  if (flag != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeSensInit failed: %s", d->solver_msg);
  s->sens_init = 1;
  flag = CVodeSensSStolerances(ss->mem, MO_SENS_RTOL, s->yS_atol);
  if (flag != CV_SUCCESS || CVodeSetSensErrCon(ss->mem, SUNFALSE) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSensSStolerances failed: %s", d->solver_msg);
  return MO_OK;
}

static int sens_retire(cv_stepper *s, mo_error *err);

static int cv_start(mo_stepper *base, double t0, const double *y0, mo_error *err) {
  cv_stepper *s = (cv_stepper *)base;
  mo_sun_stepper *ss = &s->sun;
  int retired = sens_retire(s, err);
  if (retired != MO_OK) return retired;
  memcpy(N_VGetArrayPointer(ss->y), y0, (size_t)ss->n * sizeof *y0);
  NV_Ith_S(s->yq, 0) = 0.0;
  double t_last = ss->t;
  ss->t = t0;
  base->d->solver_msg[0] = '\0';
  mo_sun_scan_start(ss, t0, y0);
  if (!ss->mem) {
    int st = cv_create(s, t0, err);
    if (st == MO_OK) st = cv_roots(s, err);
    return st == MO_OK ? cv_sens_start(s, err) : st;
  }
  /* the sensitivities at the last return (the restart's state), before the re-initialisation */
  if (s->sens_on && !s->seeded && sens_at(s, t_last) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeGetSensDky failed: %s", base->d->solver_msg);
  if (s->sens_on) s->seeded = 1;
  mo_sun_before_reinit(ss);
  if (CVodeReInit(ss->mem, t0, ss->y) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeReInit failed: %s", base->d->solver_msg);
  if (s->quad && CVodeQuadReInit(ss->mem, s->yq) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeQuadReInit failed: %s", base->d->solver_msg);
  int st = set_tolerances(s, err);
  if (st == MO_OK) st = cv_roots(s, err);
  return st == MO_OK ? cv_sens_start(s, err) : st;
}

static int cv_sens_seed(mo_stepper *base, int ns, const double *S0, mo_error *err) {
  cv_stepper *s = (cv_stepper *)base;
  mo_sun_stepper *ss = &s->sun;
  int retired = sens_retire(s, err);
  if (retired != MO_OK) return retired;
  if (ns != s->ns || !s->yS || !s->yS_atol) {
    if (s->yS) N_VDestroyVectorArray(s->yS, s->ns);
    s->yS = NULL;
    free(s->yS_atol);
    s->yS_atol = NULL;
    s->ns = 0;
    if (s->sens_init && CVodeSensToggleOff(ss->mem) != CV_SUCCESS) return mo_fail(err, MO_ESOLVER, "CVodeSensToggleOff failed");
    if (s->sens_init) CVodeSensFree(ss->mem);
    s->sens_init = 0;
    s->yS = N_VCloneVectorArray(ns, ss->y);
    s->yS_atol = malloc((size_t)(ns > 0 ? ns : 1) * sizeof *s->yS_atol);
    s->ns = ns; /* what cv_free destroys */
    if (!s->yS || !s->yS_atol) return mo_fail(err, MO_ENOMEM, "out of memory for %d sensitivities", ns);
    for (int i = 0; i < ns; ++i) s->yS_atol[i] = MO_SENS_ATOL;
  }
  for (int i = 0; i < ns; ++i) memcpy(N_VGetArrayPointer(s->yS[i]), S0 + (size_t)i * ss->n, (size_t)ss->n * sizeof *S0);
  s->sens_on = 1;
  s->seeded = 1;
  return MO_OK;
}

static int cv_sens_get(mo_stepper *base, double *S, mo_error *err) {
  cv_stepper *s = (cv_stepper *)base;
  mo_sun_stepper *ss = &s->sun;
  if (!s->sens_on || sens_at(s, ss->t) != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeGetSensDky failed: %s", base->d->solver_msg);
  for (int i = 0; i < s->ns; ++i) memcpy(S + (size_t)i * ss->n, N_VGetArrayPointer(s->yS[i]), (size_t)ss->n * sizeof *S);
  return MO_OK;
}

/* sens_off is void (the monodromy's clean-up, stepper.h): a toggle that
 * fails there leaves CVODE integrating the old sensitivities, so it is
 * noted and retried by the stepper's next start or seed, which fail with it
 * if it fails again (sens_retire). */
static void cv_sens_off(mo_stepper *base) {
  cv_stepper *s = (cv_stepper *)base;
  if (s->sens_init && s->sens_on && CVodeSensToggleOff(s->sun.mem) != CV_SUCCESS) s->sens_stale = 1;
  s->sens_on = 0;
  s->seeded = 0;
}

/* The toggle that sens_off could not make, before the stepper is used again. */
static int sens_retire(cv_stepper *s, mo_error *err) {
  if (!s->sens_stale) return MO_OK;
  int flag = CVodeSensToggleOff(s->sun.mem);
  if (flag != CV_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "CVodeSensToggleOff failed after the monodromy (flag %d)%s%s", flag,
                   s->sun.base.d->solver_msg[0] ? ": " : "", s->sun.base.d->solver_msg);
  s->sens_stale = 0;
  return MO_OK;
}

static double cv_supplied(mo_stepper *base) {
  cv_stepper *s = (cv_stepper *)base;
  /* at the last return, which the root scan may put inside CVODE's last step (see sens_at) */
  if (!s->sun.mem || !s->quad || CVodeGetQuadDky(s->sun.mem, s->sun.t, 0, s->yq) != CV_SUCCESS) return NAN;
  return NV_Ith_S(s->yq, 0);
}

static void cv_free(mo_stepper *base) {
  cv_stepper *s = (cv_stepper *)base;
  if (s->yS) N_VDestroyVectorArray(s->yS, s->ns);
  free(s->yS_atol);
  if (s->sun.mem) CVodeFree(&s->sun.mem);
  if (s->LS) SUNLinSolFree(s->LS);
  if (s->A) SUNMatDestroy(s->A);
  mo_csr_system_free(&s->csr);
  if (s->NLS) SUNNonlinSolFree(s->NLS);
  if (s->sun.y) N_VDestroy(s->sun.y);
  if (s->yq) N_VDestroy(s->yq);
  if (s->abstol) N_VDestroy(s->abstol);
  if (s->sun.yd) N_VDestroy(s->sun.yd);
  mo_sun_scan_free(&s->sun);
  free(s);
}

static const mo_stepper_ops cv_ops = {cv_start,    mo_sun_advance, mo_sun_step, mo_sun_dense, mo_sun_stats,
                                      mo_sun_steps, cv_supplied,    cv_free,     cv_sens_seed, cv_sens_get,
                                      cv_sens_off};

int mo_stepper_make_cvode(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  cv_stepper *s = calloc(1, sizeof *s);
  if (!s) return mo_fail(err, MO_ENOMEM, "out of memory");
  mo_sun_stepper *ss = &s->sun;
  ss->base.ops = &cv_ops;
  ss->base.m = m;
  ss->base.d = d;
  ss->base.method = m->set.method;
  ss->pkg = &cvode_pkg;
  ss->n = m->ndyn;
  ss->y = mo_nvector_make(d->nvector, ss->n, d->sunctx);
  s->yq = mo_nvector_make(d->nvector, 1, d->sunctx);
  s->abstol = mo_nvector_make(d->nvector, ss->n, d->sunctx);
  ss->yd = mo_nvector_make(d->nvector, ss->n, d->sunctx);
  if (!ss->y || !s->yq || !s->abstol || !ss->yd) {
    cv_free(&ss->base);
    return mo_fail(err, MO_ENOMEM, "N_VNew_Serial failed");
  }
  if (mo_sun_scan_make(ss, ss->base.method == MO_METHOD_CVODE_ADAMS ? CV_ADAMS_QMAX : CV_BDF_QMAX) != MO_OK) {
    cv_free(&ss->base);
    return mo_fail(err, MO_ENOMEM, "out of memory for the root scan");
  }
  /* fused vector operations: CVODE then combines several vector updates
   * into one pass, which matters for the small systems of these scenes */
  if (mo_nvector_enable_fused(ss->y, SUNTRUE) != 0) {
    cv_free(&ss->base);
    return mo_fail(err, MO_ESOLVER, "enabling the fused vector operations failed");
  }
  *out = &ss->base;
  return MO_OK;
}
