/* engine/steppers/sunglue.c: what the SUNDIALS steppers share (see engine/steppers/sunglue.h). */
#include "engine/steppers/sunglue.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include "base/hooks.h"
#include "engine/steppers/method.h"
#include "engine/system.h"
#include "engine/tree.h"

/* An unrecoverable right-hand-side failure (SUNDIALS: a negative return)
 * that finish() reports as the interrupt: one call to CVode or ARKODE
 * integrates a whole waveform segment, so the flag is read here too, not
 * only between the calls. */
#define MO_SUN_RHS_STOP (-1)

int mo_sun_rhs(realtype t, N_Vector y, N_Vector ydot, void *data) {
  mo_data *d = data;
  if (mo_stop_requested(&d->hooks)) return MO_SUN_RHS_STOP;
  return mo_system_rhs(d->model, d, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
}

void mo_sun_add_dense(void *ctx, int i, int j, double v) {
  SUNMatrix J = ctx;
  SM_ELEMENT_D(J, i, j) += v;
}

static void add_band(void *ctx, int i, int j, double v) {
  SUNMatrix J = ctx;
  SM_ELEMENT_B(J, i, j) += v;
}

/* p's row starts and columns into a CSR SUNMatrix; -1 if J is not one of p's size and room. */
static int put_pattern(SUNMatrix J, const mo_csr *p) {
  if (SUNMatGetID(J) != SUNMATRIX_SPARSE || SM_SPARSETYPE_S(J) != CSR_MAT || SM_NNZ_S(J) < p->nnz ||
      SM_ROWS_S(J) != p->n)
    return -1;
  sunindextype *ptr = SM_INDEXPTRS_S(J), *col = SM_INDEXVALS_S(J);
  for (int i = 0; i <= p->n; ++i) ptr[i] = p->rowptr[i];
  for (int k = 0; k < p->nnz; ++k) col[k] = p->col[k];
  return 0;
}

int mo_sun_sparse_begin(SUNMatrix J, const mo_csr *p, mo_csr_fill *f) {
  if (put_pattern(J, p) != 0) return -1;
  mo_csr_fill_begin(f, p, SM_DATA_S(J));
  return 0;
}

/* df/dy's values on pattern p into val, from the edge slopes of the last right-hand side. */
static void csr_values(mo_data *d, double t, const double *y, const mo_csr *p, double *val) {
  mo_csr_fill f;
  mo_csr_fill_begin(&f, p, val);
  mo_system_jacobian(d->model, d, t, y, mo_csr_add, &f);
}

int mo_csr_system_make(mo_csr_system *s, const mo_csr *p, SUNMatrix A) {
  memset(s, 0, sizeof *s);
  s->p = p;
  if (put_pattern(A, p) != 0) return MO_EINTERNAL;
  s->j = calloc((size_t)(p->nnz > 0 ? p->nnz : 1), sizeof *s->j);
  s->diag = malloc((size_t)(p->n > 0 ? p->n : 1) * sizeof *s->diag);
  if (!s->j || !s->diag) return MO_ENOMEM;
  for (int i = 0; i < p->n; ++i)
    if ((s->diag[i] = mo_csr_find(p, i, i)) < 0) return MO_EINTERNAL;
  return MO_OK;
}

void mo_csr_system_free(mo_csr_system *s) {
  free(s->j);
  free(s->diag);
  memset(s, 0, sizeof *s);
}

/* J's values at (t, y), from the edge slopes of a fresh right-hand side (into tmp). */
static int csr_jacobian(mo_csr_system *s, mo_data *d, double t, N_Vector y, N_Vector tmp) {
  int r = mo_system_rhs(d->model, d, t, N_VGetArrayPointer(y), N_VGetArrayPointer(tmp));
  if (r == 0) csr_values(d, t, N_VGetArrayPointer(y), s->p, s->j);
  return r;
}

int mo_csr_system_fill(mo_csr_system *s, mo_data *d, double t, N_Vector y, N_Vector tmp, SUNMatrix A, int jok,
                       double gamma) {
  int r = jok ? 0 : csr_jacobian(s, d, t, y, tmp);
  if (r) return r;
  const int nnz = s->p->nnz, n = s->p->n;
  const double *j = s->j;
  double *a = SM_DATA_S(A);
  for (int k = 0; k < nnz; ++k) a[k] = -gamma * j[k];
  for (int i = 0; i < n; ++i) a[s->diag[i]] += 1.0;
  return 0;
}

int mo_sun_assemble(mo_data *d, double t, const double *y, SUNMatrix J) {
  if (SUNMatGetID(J) == SUNMATRIX_SPARSE) {
    if (put_pattern(J, &d->model->jac) != 0) return -1;
    csr_values(d, t, y, &d->model->jac, SM_DATA_S(J));
    return 0;
  }
  if (SUNMatZero(J) != SUNMAT_SUCCESS) return -1;
  int band = SUNMatGetID(J) == SUNMATRIX_BAND;
  mo_system_jacobian(d->model, d, t, y, band ? add_band : mo_sun_add_dense, J);
  return 0;
}

int mo_sun_jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data, N_Vector tmp1, N_Vector tmp2,
               N_Vector tmp3) {
  (void)fy;
  (void)tmp2;
  (void)tmp3;
  mo_data *d = data;
  /* refresh the edge slopes at (t, y): fy may come from another point */
  int r = mo_system_rhs(d->model, d, t, N_VGetArrayPointer(y), N_VGetArrayPointer(tmp1));
  if (r) return r;
  return mo_sun_assemble(d, t, N_VGetArrayPointer(y), J);
}

int mo_sun_roots(realtype t, N_Vector y, realtype *g, void *data) {
  (void)t;
  mo_data *d = data;
  mo_system_roots(d->model, d, N_VGetArrayPointer(y), g);
  return 0;
}

void mo_sun_errh(int code, const char *module, const char *function, char *msg, void *data) {
  mo_data *d = data;
  snprintf(d->solver_msg, sizeof d->solver_msg, "%s %s (%d): %s", module, function, code, msg);
}

int mo_sun_fail(const mo_data *d, int method, mo_error *err, int status, const char *what, double t) {
  return mo_fail(err, status, "method %s: %s at t = %.6g s%s%s", mo_method_name(method), what, t,
                 d->solver_msg[0] ? ": " : "", d->solver_msg);
}

int mo_sun_linear_solver(mo_data *d, N_Vector tmpl, int n, int kind, const mo_csr *pattern, SUNMatrix *A,
                         SUNLinearSolver *LS, mo_error *err) {
  const mo_model *m = d->model;
  if (kind == MO_LINSOL_SPARSE || kind == MO_LINSOL_TREE) {
    /* KLU analyses the pattern at its first setup and refactors it after:
     * the pattern (and nnz) never changes, so SUNLinSol_KLUReInit is not needed */
    *A = SUNSparseMatrix(n, n, pattern->nnz > 0 ? pattern->nnz : 1, CSR_MAT, d->sunctx);
    *LS = !*A ? NULL : kind == MO_LINSOL_TREE ? mo_tree_solver(tmpl, *A, pattern, d->sunctx) : SUNLinSol_KLU(tmpl, *A, d->sunctx);
  } else if (kind == MO_LINSOL_BAND) {
    *A = SUNBandMatrix(n, m->set.mu, m->set.ml, d->sunctx);
    *LS = *A ? SUNLinSol_Band(tmpl, *A, d->sunctx) : NULL;
  } else {
    *A = SUNDenseMatrix(n, n, d->sunctx);
    *LS = *A ? SUNLinSol_Dense(tmpl, *A, d->sunctx) : NULL;
  }
  if (!*A || !*LS) return mo_fail(err, MO_ENOMEM, "SUNDIALS matrix or linear solver allocation failed");
  return MO_OK;
}

void mo_sun_abstol(const mo_data *d, N_Vector abstol, int n) {
  const mo_model *m = d->model;
  double *a = N_VGetArrayPointer(abstol);
  for (int i = 0; i < n; ++i) a[i] = mo_data_atol(d) * mo_system_scale(m, i);
}

/* ---- the common stepper ---------------------------------------------------------- */

/* Where each counter goes in mo_stats. */
static long *counter_field(mo_stats *st, int k) {
  switch (k) {
  case MO_SUN_STEPS: return &st->steps;
  case MO_SUN_RHS: return &st->rhs_evals;
  case MO_SUN_ERR_FAILS: return &st->err_fails;
  case MO_SUN_NL_ITERS: return &st->nl_iters;
  case MO_SUN_NL_FAILS: return &st->nl_fails;
  case MO_SUN_JAC: return &st->jac_evals;
  case MO_SUN_LIN_SETUPS: return &st->lin_setups;
  default: return &st->rhs_evals; /* MO_SUN_LIN_RHS */
  }
}

/* After a ReInit the solvers' counters stay stale until a step is taken:
 * nothing has happened since then, so a fresh memory, or one without a step
 * since its start, adds nothing. */
void mo_sun_harvest(mo_sun_stepper *s, mo_stats *into) {
  long steps = 0;
  if (!s->mem || s->fresh || s->pkg->counter[MO_SUN_STEPS](s->mem, &steps) != 0 || steps == 0) return;
  for (int k = 0; k < MO_SUN_NCOUNTER; ++k) {
    long v;
    if (s->pkg->counter[k] && s->pkg->counter[k](s->mem, &v) == 0) *counter_field(into, k) += v;
  }
  if (s->pkg->more_counters) s->pkg->more_counters(s, into);
}

void mo_sun_before_reinit(mo_sun_stepper *s) {
  mo_sun_harvest(s, &s->acc);
  s->fresh = 1;
}

static int fail_at(const mo_sun_stepper *s, mo_error *err, int status, const char *what, double t) {
  return mo_sun_fail(s->base.d, s->base.method, err, status, what, t);
}

/* The outcome of an evolve call: the state into y, roots into the data. */
static int finish(mo_sun_stepper *s, int flag, double t, double *y, double *tret, int *root, mo_error *err) {
  *tret = t;
  s->t = t;
  memcpy(y, N_VGetArrayPointer(s->y), (size_t)s->n * sizeof *y);
  if (flag == MO_SUN_SUCCESS || flag == MO_SUN_TSTOP_RETURN) return MO_OK;
  if (flag == MO_SUN_ROOT_RETURN) {
    if (s->pkg->root_info(s->mem, s->base.d->root_flags) != 0)
      return fail_at(s, err, MO_ESOLVER, "reading the roots failed", t);
    *root = 1;
    return MO_OK;
  }
  if (flag == MO_SUN_TOO_MUCH_WORK) return fail_at(s, err, MO_EWORK, "too much work", t);
  if (mo_stop_requested(&s->base.d->hooks)) return mo_fail(err, MO_EINTERRUPTED, "interrupted at t = %.6g s", t);
  char *name = s->pkg->flag_name(flag); /* SUNDIALS allocates the name */
  int st = fail_at(s, err, MO_ESOLVER, name ? name : "failure", t);
  free(name);
  return st;
}

/* ---- roots one function at a time (engine/steppers/scan.h) ---- */

int mo_sun_scan_make(mo_sun_stepper *s, int qmax) {
  const mo_model *m = s->base.d->model;
  if (!s->pkg->dky_k || m->nroot == 0) return MO_OK;
  s->scan = malloc(sizeof *s->scan);
  if (!s->scan) return MO_ENOMEM;
  if (mo_scan_alloc(s->scan, m->nroot, qmax) != MO_OK) {
    free(s->scan);
    s->scan = NULL;
    return MO_ENOMEM;
  }
  return MO_OK;
}

void mo_sun_scan_free(mo_sun_stepper *s) {
  if (!s->scan) return;
  mo_scan_free(s->scan);
  free(s->scan);
  s->scan = NULL;
}

void mo_sun_scan_start(mo_sun_stepper *s, double t0, const double *y0) {
  if (!s->scan) return;
  mo_data *d = s->base.d;
  if (d->roots_needed) mo_scan_begin(s->scan, d->model, d, t0, y0);
  else mo_scan_off(s->scan);
}

static int scanning(const mo_sun_stepper *s) { return s->scan && s->scan->on; }

static const double *scan_deriv(void *ctx, double t, int j) {
  mo_sun_stepper *s = ctx;
  return s->pkg->dky_k(s->mem, t, j, s->yd) == 0 ? N_VGetArrayPointer(s->yd) : NULL;
}

/* The state at t inside the last step, returned. */
static int return_at(mo_sun_stepper *s, double t, double *y, double *tret, mo_error *err) {
  if (s->pkg->dky(s->mem, t, s->yd) != 0) return fail_at(s, err, MO_ESOLVER, "dense output failed", t);
  memcpy(y, N_VGetArrayPointer(s->yd), (size_t)s->n * sizeof *y);
  *tret = t;
  s->t = t;
  return MO_OK;
}

/* The next return of a step with roots: a root (its state from the dense
 * output), else the step's end (its state in s->y). */
static int scan_return(mo_sun_stepper *s, double *y, double *tret, int *root, mo_error *err) {
  double t;
  if (mo_scan_next(s->scan, s->base.d, &t)) {
    *root = 1;
    return return_at(s, t, y, tret, err);
  }
  memcpy(y, N_VGetArrayPointer(s->y), (size_t)s->n * sizeof *y);
  *tret = t;
  s->t = t;
  return MO_OK;
}

/* One step of the package towards tstop (set by the caller); with the
 * scan on, its roots and then its end become the pending returns.  In
 * one-step mode tout only gives the direction and, on the first step after
 * a (re)start, the scale of the initial step. */
static int take_step(mo_sun_stepper *s, double tout, double tstop, double *y, double *tret, int *root, mo_error *err) {
  double t = s->t;
  s->fresh = 0;
  int flag = s->pkg->evolve(s, tout, tstop, &t, 1);
  int st = finish(s, flag, t, y, tret, root, err);
  if (st != MO_OK || !scanning(s)) return st;
  mo_data *d = s->base.d;
  int q = 0;
  double h = 0.0;
  if (s->pkg->last_order(s->mem, &q) != 0 || s->pkg->last_step(s->mem, &h) != 0)
    return fail_at(s, err, MO_ESOLVER, "reading the last step failed", t);
  if (mo_scan_step(s->scan, d->model, d, t, h, N_VGetArrayPointer(s->y), q, scan_deriv, s) < 0)
    return fail_at(s, err, MO_ESOLVER, "derivatives of the dense output failed", t);
  return MO_OK;
}

/* step(): the next pending return of the last step (a root, else its end,
 * which comes back even after an advance() returned inside the step, as
 * CVODE's one-step mode returns it), else a new step and its first return. */
static int one_step(mo_sun_stepper *s, double tout, double tstop, double *y, double *tret, int *root, mo_error *err) {
  if (!scanning(s)) return take_step(s, tout, tstop, y, tret, root, err);
  if (!s->scan->pending) {
    int st = take_step(s, tout, tstop, y, tret, root, err);
    if (st != MO_OK) return st;
  }
  return scan_return(s, y, tret, root, err);
}

/* advance() while the roots are scanned: one step at a time (the steps
 * are those of a normal-mode call, which loops over the same steps),
 * stopping at the first root up to tout, else at tout by the dense output
 * (the rest of the step stays pending); at most max_steps steps, as
 * CVODE's normal mode allows. */
static int scan_advance(mo_sun_stepper *s, double tout, double tstop, double *y, double *tret, int *root,
                        mo_error *err) {
  long steps = 0, cap = s->base.d->model->set.max_steps;
  for (;;) {
    double tn;
    if (mo_scan_peek(s->scan, &tn) >= 0) {
      if (tn > tout) return return_at(s, tout, y, tret, err);
      int st = scan_return(s, y, tret, root, err);
      if (st != MO_OK || *root || *tret >= tout) return st;
      continue;
    }
    if (cap > 0 && ++steps > cap) return fail_at(s, err, MO_EWORK, "too much work", s->t);
    int st = take_step(s, tout, tstop, y, tret, root, err); /* tout scales a first step, as in normal mode */
    if (st != MO_OK) return st;
  }
}

int mo_sun_advance(mo_stepper *base, double tout, double tstop, double *y, double *tret, int *root, mo_error *err) {
  mo_sun_stepper *s = (mo_sun_stepper *)base;
  *root = 0;
  if (isfinite(tstop) && s->pkg->set_stop(s->mem, tstop) != 0)
    return fail_at(s, err, MO_ESOLVER, "setting the stop time failed", tstop);
  if (scanning(s)) return scan_advance(s, tout, tstop, y, tret, root, err);
  double t = s->t;
  s->fresh = 0;
  int flag = s->pkg->evolve(s, tout, tstop, &t, 0);
  return finish(s, flag, t, y, tret, root, err);
}

int mo_sun_step(mo_stepper *base, double tstop, double *y, double *tret, int *root, mo_error *err) {
  mo_sun_stepper *s = (mo_sun_stepper *)base;
  *root = 0;
  if (isfinite(tstop) && s->pkg->set_stop(s->mem, tstop) != 0)
    return fail_at(s, err, MO_ESOLVER, "setting the stop time failed", tstop);
  return one_step(s, isfinite(tstop) || !s->pkg->horizon ? tstop : s->pkg->horizon(s), tstop, y, tret, root, err);
}

int mo_sun_dense(mo_stepper *base, double t, double *y, mo_error *err) {
  mo_sun_stepper *s = (mo_sun_stepper *)base;
  if (s->pkg->dky(s->mem, t, s->yd) != 0) return fail_at(s, err, MO_ESOLVER, "dense output outside the last step", t);
  memcpy(y, N_VGetArrayPointer(s->yd), (size_t)s->n * sizeof *y);
  return MO_OK;
}

void mo_sun_stats(mo_stepper *base, mo_stats *st) {
  mo_sun_stepper *s = (mo_sun_stepper *)base;
  mo_stats_add_counters(st, &s->acc, 1);
  mo_sun_harvest(s, st);
}

long mo_sun_steps(mo_stepper *base) {
  mo_sun_stepper *s = (mo_sun_stepper *)base;
  long v = 0;
  if (s->mem && !s->fresh && s->pkg->counter[MO_SUN_STEPS](s->mem, &v) != 0) v = 0;
  return s->acc.steps + v;
}

double mo_sun_horizon_period(const mo_sun_stepper *s) { return s->t + s->base.d->model->period; }
