/*
 * engine/steppers/sunglue.h: what the SUNDIALS steppers (CVODE, ARKODE's
 * ERKStep and ARKStep, IDA) share.
 *
 * Callbacks take the mo_data as user data.  The right-hand side and root
 * functions are those of engine/system.h; the Jacobian refreshes the edge
 * slopes at (t, y) and assembles df/dy into a dense, band or CSR SUNMatrix; the
 * error handler keeps SUNDIALS' last message in data->solver_msg so that a
 * failure can name it.  The signatures match CVRhsFn/ARKRhsFn,
 * CVLsJacFn/ARKLsJacFn, CVRootFn/ARKRootFn and the *ErrHandlerFn types.
 *
 * A SUNDIALS stepper is a mo_sun_stepper plus its package's own fields.
 * Its package describes itself in a mo_sun_pkg: how to evolve, set a stop
 * time, read the roots and the dense output, name a return flag, and read
 * each counter.  advance(), step(), dense(), stats() and steps() are then
 * the same code for every package (mo_sun_advance ... below): the
 * packages' return codes for success, a stop time, a root and too much
 * work coincide (checked where each package is compiled).
 */
#ifndef MORPHO_STEPPERS_SUNGLUE_H
#define MORPHO_STEPPERS_SUNGLUE_H

#include <nvector/nvector_serial.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include "base/error.h"
#include "engine/data.h"
#include "engine/sparse.h"
#include "engine/steppers/scan.h"
#include "engine/steppers/stepper.h"

/* The return codes the packages share (CV_*, ARK_*, IDA_*). */
#define MO_SUN_SUCCESS 0
#define MO_SUN_TSTOP_RETURN 1
#define MO_SUN_ROOT_RETURN 2
#define MO_SUN_TOO_MUCH_WORK (-1)

/** f(t, y) into ydot (user data: the mo_data). */
int mo_sun_rhs(realtype t, N_Vector y, N_Vector ydot, void *data);

/** df/dy at (t, y) into J, dense or band; tmp1 receives f (the other temporaries are unused). */
int mo_sun_jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data, N_Vector tmp1, N_Vector tmp2,
               N_Vector tmp3);

/** mo_add_fn of a dense SUNMatrix (ctx: the SUNMatrix). */
void mo_sun_add_dense(void *ctx, int i, int j, double v);

/** Assemble df/dy into J (dense, band or CSR on the model's pattern) from the edge slopes of the last right-hand side. */
int mo_sun_assemble(mo_data *d, double t, const double *y, SUNMatrix J);

/**
 * Start an assembly into a CSR SUNMatrix on pattern p: its row starts and
 * columns are set from p (SUNMatZero clears them too), its values zeroed.
 * -1 if J is not a CSR matrix of p's size with room for p's entries.
 */
int mo_sun_sparse_begin(SUNMatrix J, const mo_csr *p, mo_csr_fill *f);

/**
 * The Newton matrix M = I - gamma J on the model's CSR pattern, built by a
 * CVODE linear-system function (CVodeSetLinSysFn) instead of CVLS's own:
 * the pattern goes into A once, J's values are kept here between Jacobian
 * evaluations, and each setup is one pass over the entries.  CVLS's own
 * copies the saved J into A (values, columns and row starts), zeroes all
 * three before each evaluation, copies the result back and then searches
 * each row for its diagonal in SUNMatScaleAddI: 9 % of a 10^4 chain's
 * samples (perf), for the tree and KLU solvers alike.
 */
typedef struct mo_csr_system {
  const mo_csr *p;
  double *j; /**< J's values at the last evaluation (p->nnz) */
  int *diag; /**< CSR position of each row's diagonal (p->n) */
} mo_csr_system;

/**
 * Buffers for pattern p (which has every diagonal entry), and p's pattern
 * written into A, the CSR matrix the fills will use (nothing changes it
 * after: CVLS zeroes A only in its own linear-system function); MO_OK,
 * MO_ENOMEM, or MO_EINTERNAL if A is not a CSR matrix of p's size and room.
 */
int mo_csr_system_make(mo_csr_system *s, const mo_csr *p, SUNMatrix A);

/** Free the buffers (safe on a zeroed one). */
void mo_csr_system_free(mo_csr_system *s);

/**
 * A = I - gamma J (A as given to mo_csr_system_make), with J evaluated
 * afresh at (t, y) unless jok (tmp receives f(t, y) then); 0, or >0 on a
 * recoverable right-hand-side failure.
 */
int mo_csr_system_fill(mo_csr_system *s, mo_data *d, double t, N_Vector y, N_Vector tmp, SUNMatrix A, int jok,
                       double gamma);

/** The branch-boundary root functions at y. */
int mo_sun_roots(realtype t, N_Vector y, realtype *g, void *data);

/** Keep SUNDIALS' message in data->solver_msg. */
void mo_sun_errh(int code, const char *module, const char *function, char *msg, void *data);

/** "method NAME: what at t = ... s: <SUNDIALS' message>" with status. */
int mo_sun_fail(const mo_data *d, int method, mo_error *err, int status, const char *what, double t);

/**
 * The matrix and direct linear solver of an n x n system of kind mo_linsol:
 * dense; band with the model's bandwidths; or KLU on a CSR matrix with the
 * entries of pattern (used only for sparse).
 */
int mo_sun_linear_solver(mo_data *d, N_Vector tmpl, int n, int kind, const mo_csr *pattern, SUNMatrix *A,
                         SUNLinearSolver *LS, mo_error *err);

/** abstol_i = atol (the data's, mo_data_atol) * the error scale of component i (engine/system.h), for the first n. */
void mo_sun_abstol(const mo_data *d, N_Vector abstol, int n);

/* ---- the common stepper ---------------------------------------------------------- */

/** Counters a package may report (-> mo_stats fields). */
enum {
  MO_SUN_STEPS,      /**< accepted steps */
  MO_SUN_RHS,        /**< right-hand side or residual evaluations */
  MO_SUN_ERR_FAILS,  /**< error-test failures */
  MO_SUN_NL_ITERS,   /**< nonlinear iterations */
  MO_SUN_NL_FAILS,   /**< nonlinear convergence failures */
  MO_SUN_JAC,        /**< Jacobian evaluations */
  MO_SUN_LIN_SETUPS, /**< linear solver setups */
  MO_SUN_LIN_RHS,    /**< right-hand sides of difference-quotient Jacobians */
  MO_SUN_NCOUNTER
};

struct mo_sun_stepper;

/** What a SUNDIALS package is to the common stepper. */
typedef struct mo_sun_pkg {
  const char *name; /**< for messages, e.g. "CVODE" */
  /** Integrate to tout (normal) or one step (one_step); *t gets the time reached. */
  int (*evolve)(struct mo_sun_stepper *s, double tout, double tstop, double *t, int one_step);
  int (*set_stop)(void *mem, double tstop);
  int (*root_info)(void *mem, int *flags);
  int (*dky)(void *mem, double t, N_Vector out);
  char *(*flag_name)(long flag); /**< SUNDIALS' malloc'd name of a return flag */
  int (*counter[MO_SUN_NCOUNTER])(void *mem, long *value); /**< NULL: not reported (or by more_counters) */
  /** Counters that only some of the package's solvers have (the linear
   * solver's, a quadrature's): asking for an absent one is an error that
   * SUNDIALS reports through its handler.  May be NULL. */
  void (*more_counters)(struct mo_sun_stepper *s, mo_stats *into);
  /** tout of a one-step call without a stop time (the scale of the first step). */
  double (*horizon)(const struct mo_sun_stepper *s);
  /** For locating roots one function at a time (engine/steppers/scan.h); NULL: the package's own
   * root finding.  The k-th derivative of the dense output at t, and the polynomial degree and
   * size of the last step. */
  int (*dky_k)(void *mem, double t, int k, N_Vector out);
  int (*last_order)(void *mem, int *q);
  int (*last_step)(void *mem, double *h);
} mo_sun_pkg;

/** The state every SUNDIALS stepper has. */
typedef struct mo_sun_stepper {
  mo_stepper base;
  const mo_sun_pkg *pkg;
  void *mem;          /**< the package's integrator memory */
  N_Vector y;         /**< what the package integrates (its first n entries are the state) */
  N_Vector yd;        /**< dense output scratch */
  int n;              /**< size of the simulator's state */
  double t;           /**< time of the last return (or of the start) */
  int fresh;          /**< re-initialised, not evolved since: the live counters are stale */
  mo_stats acc;       /**< counters harvested before each re-initialisation */
  mo_scan *scan;      /**< roots one function at a time (the package has dky_k), else NULL */
} mo_sun_stepper;

/** Make s->scan for the model's roots when the package can (s->pkg->dky_k): polynomials up to degree qmax. */
int mo_sun_scan_make(mo_sun_stepper *s, int qmax);
void mo_sun_scan_free(mo_sun_stepper *s);

/** At a start: locate the roots from (t0, y0) if the data needs them, else stop. */
void mo_sun_scan_start(mo_sun_stepper *s, double t0, const double *y0);

/** Add the live counters of the package to into (nothing while fresh or before a step). */
void mo_sun_harvest(mo_sun_stepper *s, mo_stats *into);

/** Keep the live counters before a re-initialisation resets them; marks the stepper fresh. */
void mo_sun_before_reinit(mo_sun_stepper *s);

/** The stepper ops advance, step, dense, stats and steps over the package. */
int mo_sun_advance(mo_stepper *base, double tout, double tstop, double *y, double *tret, int *root, mo_error *err);
int mo_sun_step(mo_stepper *base, double tstop, double *y, double *tret, int *root, mo_error *err);
int mo_sun_dense(mo_stepper *base, double t, double *y, mo_error *err);
void mo_sun_stats(mo_stepper *base, mo_stats *st);
long mo_sun_steps(mo_stepper *base);

/** The package's one-step horizon for packages that need a finite tout: one period ahead. */
double mo_sun_horizon_period(const mo_sun_stepper *s);

#endif
