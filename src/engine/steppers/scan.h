/*
 * engine/steppers/scan.h: the branch-boundary roots located one function at
 * a time, on the integrator's own interpolating polynomial.
 *
 * Root function g_k depends on one state component, y_i with
 * i = model->root_dyn[k] (engine/system.h, mo_system_root_one).  After each
 * step (t_lo, t_hi] the scan evaluates every g_k at t_hi, O(nroot), as any
 * root finder does.  For each g_k that changed sign it takes component i of
 * the step's polynomial,
 *     y_i(t) = sum_{j=0..q} D_ji (t - t_hi)^j / j!,   D_j = d^j y/dt^j at t_hi,
 * (the package's derivatives of its dense output, CVodeGetDky of order j,
 * so the polynomial is the one CVODE's own root finding interpolates), and
 * finds the zero of g_k(y_i(t)) by the Illinois method to CVODE's time
 * tolerance, 100 u (|t_hi| + |h|).  The root returned is the bracket's upper
 * end, where g_k already has its new sign, as CVODE returns it.  Roots whose
 * times agree within the tolerance are returned together.
 *
 * Cost: the q + 1 derivative vectors of a step with a sign change and a
 * scalar iteration per root.  CVODE's root finding instead interpolates the
 * whole state and evaluates all nroot functions at every iteration: O(N)
 * per iteration and so O(N^2) per cycle of a network whose N actuators all
 * snap (on a chain of 10^4 it was 17 % of all samples, results/SCALE.md).
 */
#ifndef MORPHO_STEPPERS_SCAN_H
#define MORPHO_STEPPERS_SCAN_H

#include "engine/data.h"
#include "engine/model.h"

typedef struct mo_scan_hit {
  double t; /**< s */
  int k;    /**< root function */
  int dir;  /**< +1 g_k increasing, -1 decreasing */
} mo_scan_hit;

typedef struct mo_scan {
  int nr, qmax;
  int on;             /**< locating roots (set by mo_scan_begin) */
  double t_lo;        /**< time of g_lo */
  double *g_lo, *g_hi;
  int *changed, nchanged;
  double *coef;       /**< D_ji / j! of the changed functions' components, (qmax + 1) x nr */
  mo_scan_hit *hit;
  int nhit, next;
  double ttol;        /**< the last step's time tolerance, s */
  double t_end;       /**< the step's end, returned after its roots */
  int pending;        /**< roots or the step's end still to return */
} mo_scan;

/** The package's j-th derivative of its dense output at t (valid in the last step); a pointer to n values, NULL on failure. */
typedef const double *(*mo_scan_deriv_fn)(void *ctx, double t, int j);

/** Allocate for nr root functions and polynomials of degree up to qmax. */
int mo_scan_alloc(mo_scan *s, int nr, int qmax);
void mo_scan_free(mo_scan *s);

/** Start locating roots from (t, y): g_lo = g(y); drops anything pending. */
void mo_scan_begin(mo_scan *s, const mo_model *m, mo_data *d, double t, const double *y);

/** Stop locating roots (until the next mo_scan_begin). */
void mo_scan_off(mo_scan *s);

/**
 * After a step to t_hi of size h with state y_hi and polynomial degree q:
 * the number of roots found in (t_lo, t_hi], -1 if a derivative could not
 * be had.  The roots, then the step's end, are pending (mo_scan_next).
 */
int mo_scan_step(mo_scan *s, const mo_model *m, mo_data *d, double t_hi, double h, const double *y_hi, int q,
                 mo_scan_deriv_fn deriv, void *ctx);

/** What the next return is: 1 a root at *t, 0 the step's end at *t, -1 nothing pending. */
int mo_scan_peek(const mo_scan *s, double *t);

/**
 * The next return of a step with roots: 1 with the time of the next group
 * of roots in *t, its functions flagged in d->root_flags and listed in
 * d->root_list (the last group's flags cleared); 0 with the step's end in
 * *t when no root is left (nothing pending after that).
 */
int mo_scan_next(mo_scan *s, mo_data *d, double *t);

#endif
