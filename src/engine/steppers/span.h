/*
 * engine/steppers/span.h: the last internal step of a stepper without its own dense
 * output (the GSL and fixed-step methods), and the roots inside it.
 *
 * The span [ta, tb] keeps the state and derivative at both ends.  Dense
 * output is the cubic Hermite interpolant
 *   y(ta + th h) = H00(th) ya + H01(th) yb + h (H10(th) fa + H11(th) fb),
 * third-order accurate and exact at both ends, or (linear = 1) the straight
 * line, for methods whose steps are far longer than the solution's time
 * constants (backward Euler at h >> tau, where the cubic overshoots).
 * Roots: the branch-boundary functions are evaluated at the ends; on a sign
 * change the earliest root is located by bisection on the interpolant to
 * 1e-12 of the step.
 */
#ifndef MORPHO_SPAN_H
#define MORPHO_SPAN_H

#include "engine/data.h"

/** The last step and the root bookkeeping around it. */
typedef struct mo_span {
  int n, nr;                      /**< state size, root functions */
  int linear;                     /**< straight-line dense output */
  double ta, tb;                  /**< the step, s */
  double *ya, *fa, *yb, *fb;      /**< state and derivative at both ends */
  double tc;                      /**< the last time returned to the simulator */
  double *gc;                     /**< root functions at tc */
  double *gb;                     /**< root functions at tb */
  double *gl, *gh, *gm, *yi;      /**< bisection scratch */
} mo_span;

/** Allocate the buffers (returns MO_OK or MO_ENOMEM). */
int mo_span_alloc(mo_span *s, int n, int nr, int linear);

/** Free the buffers (safe on a zeroed span). */
void mo_span_free(mo_span *s);

/** Dense output at t in [ta, tb] into y. */
void mo_span_interp(const mo_span *s, double t, double *y);

/** The same, exact at both ends. */
void mo_span_state(const mo_span *s, double t, double *y);

/**
 * The earliest root on (tlo, thi], with s->gc at tlo and ghi at thi.  On a
 * root: returns 1, *tr is the end of the final bracket (just past the root),
 * y the state there, s->gc the root functions there, s->tc = *tr, and
 * d->root_flags the direction (+1 up, -1 down) of every function that
 * changed sign in the bracket.  Returns 0 if no function changes sign.
 */
int mo_span_find_root(mo_span *s, mo_data *d, double tlo, double thi, const double *ghi, double *tr, double *y);

/**
 * Return the rest of the last step to the simulator: the earliest root in
 * (tc, tb] if there is one (*root = 1), else the step's end.
 */
void mo_span_return(mo_span *s, mo_data *d, double *y, double *tret, int *root);

/** One internal step of the owning stepper from tb towards tstop (never past
 * it): shifts the span (ta = the old tb) and fills yb, fb and gb at the new
 * end.  On failure the caller returns the state at ta, where the step began. */
typedef int (*mo_span_step_fn)(void *stepper, double tstop, mo_error *err);

/**
 * The stepper op advance() over steps of take: integrate to tout (<= tstop),
 * stopping early at a root; at most max_steps new steps, else MO_EWORK
 * naming method.  On failure y is the last good state (at *tret = tc).
 */
int mo_span_advance(mo_span *s, mo_data *d, mo_span_step_fn take, void *stepper, int method, long max_steps,
                    double tout, double tstop, double *y, double *tret, int *root, mo_error *err);

/** The stepper op step() over take: a new step only once the last is all returned. */
int mo_span_step(mo_span *s, mo_data *d, mo_span_step_fn take, void *stepper, double tstop, double *y, double *tret,
                 int *root, mo_error *err);

/** Dense output for the stepper op: t must lie in the last step (a tiny slack allowed). */
int mo_span_dense(const mo_span *s, int method, double t, double *y, mo_error *err);

#endif
