/*
 * step_gsl.c: GSL odeiv2 steppers (see engine/steppers/gsl.h).
 *
 * Equations: y' = f(t, y) of engine/system.h; y is the volume change dv_i
 * of each dynamic actuator (m^3; gas mass in kg at level 3), t in s.
 *
 * Method: gsl_odeiv2_evolve_apply with the GSL step types rkf45 (explicit
 * Runge-Kutta-Fehlberg 4(5)), rk8pd (explicit Prince-Dormand 8(9)), msbdf
 * (variable-order BDF, Newton with the analytic Jacobian) and bsimp
 * (Bader-Deuflhard semi-implicit extrapolation, analytic Jacobian).  The
 * implicit types get df/dy as a dense row-major array assembled through
 * mo_system_jacobian and df/dt from mo_system_dfdt.  Error control is GSL's
 * scaled standard control (a_y = 1, a_dydt = 0): the step is accepted when
 *     |err_i| <= atol * mo_system_scale(i) + rtol |y_i|   for every i.
 * The GSL objects live in a gsl_odeiv2_driver (msbdf reads its control
 * through the driver), but the driver itself is never applied: every step
 * is one gsl_odeiv2_evolve_apply towards tstop, so that steps end exactly
 * on tstop and never go past it.
 *
 * Dense output: the cubic Hermite interpolant of (y, f) at both ends of the
 * last internal step, f at the end being the step's exact dydt_out (one
 * extra RHS evaluation where GSL does not provide it).  GSL controls the
 * error at step ends only, and the high-order types (rk8pd, bsimp) take
 * steps far longer than a cubic can follow (on configuration 4 at rtol
 * 1e-6 bsimp crosses the 90 ms snap-through in three steps: 8 % error in
 * the swept area, 6 ms in the snap time).  So the interpolant's own error
 * is estimated from the defect at the quarter points (two RHS evaluations,
 * see gs_dense_ratio) and held to the same tolerance: a step failing it is
 * redone shorter, and the next step starts no longer than the interpolant
 * allows.
 *
 * Roots: the branch-boundary functions g_k are evaluated at every step end;
 * a sign change between the last returned point and the step end is
 * located by bisection on the interpolant to 1e-12 of the step; the
 * earliest root (and every other g_k changing sign within that bracket) is
 * reported, and the rest of the step is returned by the next call without
 * integrating again.
 *
 * Counters: steps are accepted steps; rhs_evals every RHS call (GSL's, the
 * Jacobian's refresh of the edge slopes, the interpolant checks);
 * err_fails the steps GSL rejected plus those redone for the interpolant.
 * GSL does not expose its Newton iterations (nl_iters stays 0).
 *
 * A non-finite state seen by the RHS is a recoverable error for GSL (the
 * evolve object halves the step); only when no smaller step helps does the
 * stepper report divergence.  Everything is allocated in make(); start()
 * re-reads the tolerances from the model the data is bound to.
 */
#include "engine/steppers/gsl.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include "engine/steppers/method.h"
#include "engine/steppers/span.h"
#include "engine/system.h"

/* Two error scales count as the same to this fraction (they are products of the same constants). */
#define GS_SCALE_SAME 1e-12
/* First step (Hairer, Norsett and Wanner's guess): a change of GS_FIRST_STEP_CHANGE of the error weight, at most
 * GS_FIRST_STEP_MAX and at least GS_FIRST_STEP_MIN of the period; the control corrects it within a few steps. */
#define GS_FIRST_STEP_CHANGE 0.01
#define GS_FIRST_STEP_MAX 1e-3
#define GS_FIRST_STEP_MIN 1e-14
/* The driver's hstart, s: a placeholder, every start sets the first step. */
#define GS_HSTART_PLACEHOLDER 1e-6

/* status returned by the callbacks for a non-finite state: any code other
 * than GSL_SUCCESS, GSL_EFAULT and GSL_EBADFUNC makes evolve retry smaller */
#define GS_NONFINITE GSL_EDOM

typedef struct gs_stepper {
  mo_stepper base;
  int n, nr;
  const gsl_odeiv2_step_type *T;
  gsl_odeiv2_system sys;
  gsl_odeiv2_driver *drv; /* owns step, control and evolve */
  double *scale0;         /* per-component scales the control was made with */
  double h;               /* step size to try next, s */
  mo_span sp;             /* the last internal step, its dense output and roots */
  double *jf;      /* RHS scratch of the Jacobian callback */
  double *f1, *f3; /* RHS at the interpolant's quarter points */
  double eps_abs;  /* absolute tolerance of the control (times scale0) */
  int cb_failed;   /* the last callback saw a non-finite state */
  long steps, rhs, jac, fails;
} gs_stepper;

/* ---- callbacks -------------------------------------------------------------- */

static int gs_rhs(double t, const double y[], double dydt[], void *params) {
  gs_stepper *s = params;
  mo_data *d = s->base.d;
  s->rhs++;
  s->cb_failed = mo_system_rhs(d->model, d, t, y, dydt) != 0;
  return s->cb_failed ? GS_NONFINITE : GSL_SUCCESS;
}

typedef struct rowmajor {
  double *a;
  int n;
} rowmajor;

static void add_rowmajor(void *ctx, int i, int j, double v) {
  rowmajor *J = ctx;
  J->a[(size_t)i * (size_t)J->n + (size_t)j] += v;
}

static int gs_jac(double t, const double y[], double *dfdy, double dfdt[], void *params) {
  gs_stepper *s = params;
  mo_data *d = s->base.d;
  const mo_model *m = d->model;
  s->jac++;
  s->rhs++;
  /* the edge slopes must be those at (t, y) */
  s->cb_failed = mo_system_rhs(m, d, t, y, s->jf) != 0;
  if (s->cb_failed) return GS_NONFINITE;
  memset(dfdy, 0, (size_t)s->n * (size_t)s->n * sizeof *dfdy);
  rowmajor J = {dfdy, s->n};
  mo_system_jacobian(m, d, t, y, add_rowmajor, &J);
  mo_system_dfdt(m, d, t, dfdt);
  return GSL_SUCCESS;
}

/* ---- dense output and roots ------------------------------------------------- */

/* ---- failures ----------------------------------------------------------------- */

static const char *gs_name(const gs_stepper *s) { return mo_method_name(s->base.method); }

static int gs_diverged(const gs_stepper *s, mo_error *err, double t) {
  return mo_fail(err, MO_EDIVERGED, "method %s: solution diverged at t = %.6g s (state is not finite)", gs_name(s), t);
}

/* ---- one internal step ---------------------------------------------------------- */

/*
 * Interpolation error of the last step relative to the tolerance.  With
 * e = y - H (H the cubic Hermite interpolant of the exact solution through
 * the step's ends), e ~ c w(t), w = th^2 (1 - th)^2, and the defect
 * D = H' - f(t, H) = -e' + J e.  At th = 1/4 and 3/4, w is equal and w' is
 * opposite, so the J e terms cancel in D(3/4) - D(1/4) = 3 c / (8 h), in
 * stiff and non-stiff steps alike, and the largest error, at the midpoint,
 * is c / 16 = h/6 |D(3/4) - D(1/4)|.  Here H'(3/4) - H'(1/4) = (fb - fa)/2.
 * Two RHS evaluations; a non-finite interpolant counts as infinite error.
 */
static double gs_dense_ratio(gs_stepper *s, double eps_abs, double rtol) {
  double h = s->sp.tb - s->sp.ta;
  if (!(h > 0.0)) return 0.0;
  mo_span_interp(&s->sp, s->sp.ta + 0.25 * h, s->sp.yi);
  if (gs_rhs(s->sp.ta + 0.25 * h, s->sp.yi, s->f1, s) != GSL_SUCCESS) return INFINITY;
  mo_span_interp(&s->sp, s->sp.ta + 0.75 * h, s->sp.yi);
  if (gs_rhs(s->sp.ta + 0.75 * h, s->sp.yi, s->f3, s) != GSL_SUCCESS) return INFINITY;
  double r = 0.0;
  for (int i = 0; i < s->n; ++i) {
    double dd = 0.5 * (s->sp.fb[i] - s->sp.fa[i]) - (s->f3[i] - s->f1[i]);
    double e = h / 6.0 * fabs(dd);
    double tol = eps_abs * s->scale0[i] + rtol * fmax(fabs(s->sp.ya[i]), fabs(s->sp.yb[i]));
    double q = e / tol;
    if (!(q <= r)) r = q; /* NaN propagates as a failure */
  }
  return isnan(r) ? INFINITY : r;
}

/* Step-size factor for an interpolation error ratio (the error ~ h^4);
 * growth is held to 2x per step because the estimate is noisy where the
 * solution crosses a knot of a (C1, Steffen) curve. */
static double gs_dense_factor(double ratio) {
  if (!(ratio > 0.0)) return 2.0;
  double f = 0.9 * pow(ratio, -0.25);
  return f < 0.2 ? 0.2 : f > 2.0 ? 2.0 : f;
}

/*
 * One internal step towards tstop.  GSL's evolve makes the step meet the
 * tolerance at its end; the step is then also required to meet it in the
 * interior, on the dense output (gs_dense_ratio): otherwise it is redone
 * from its start with a step sized for the interpolant (msbdf takes a
 * repeated start time as a rejection and restores its history), and the
 * next step starts no larger than the interpolant allows.
 */
static int gs_take_step(gs_stepper *s, double tstop, mo_error *err) {
  mo_data *d = s->base.d;
  const mo_model *m = d->model;
  int n = s->n;
  gsl_odeiv2_evolve *e = s->drv->e;
  s->sp.ta = s->sp.tb;
  memcpy(s->sp.ya, s->sp.yb, (size_t)n * sizeof *s->sp.ya);
  memcpy(s->sp.fa, s->sp.fb, (size_t)n * sizeof *s->sp.fa);
  double ratio = 0.0;
  for (int attempt = 0;; ++attempt) {
    double t = s->sp.ta;
    unsigned long failed0 = e->failed_steps;
    s->cb_failed = 0;
    if (isfinite(m->set.max_step) && s->h > m->set.max_step) s->h = m->set.max_step;
    int st = gsl_odeiv2_evolve_apply(e, s->drv->c, s->drv->s, &s->sys, &t, tstop, &s->h, s->sp.yb);
    s->fails += (long)(e->failed_steps - failed0);
    if (st != GSL_SUCCESS) {
      /* keep the stepper consistent: the last step collapses onto its start */
      int from_cb = s->cb_failed;
      memcpy(s->sp.yb, s->sp.ya, (size_t)n * sizeof *s->sp.yb);
      s->sp.tb = s->sp.ta;
      if (from_cb) return gs_diverged(s, err, s->sp.ta);
      return mo_fail(err, MO_ESOLVER, "method %s: GSL error at t = %.6g s (h = %.3g s): %s%s", gs_name(s), s->sp.ta, s->h,
                     gsl_strerror(st), st == GSL_FAILURE ? " (the tolerance cannot be met at any step size)" : "");
    }
    s->sp.tb = t;
    for (int i = 0; i < n; ++i)
      if (!isfinite(s->sp.yb[i])) return gs_diverged(s, err, t);
    if (s->T->gives_exact_dydt_out) {
      memcpy(s->sp.fb, e->dydt_out, (size_t)n * sizeof *s->sp.fb);
    } else if (gs_rhs(t, s->sp.yb, s->sp.fb, s) != GSL_SUCCESS) {
      return gs_diverged(s, err, t);
    }
    ratio = gs_dense_ratio(s, s->eps_abs, mo_data_rtol(d));
    double h = s->sp.tb - s->sp.ta;
    double hnew = h * gs_dense_factor(ratio);
    /* accept, or give up refining (the step is then as good as GSL's) */
    if (ratio <= 1.0 || attempt >= 10 || !(hnew < h) || s->sp.ta + hnew == s->sp.ta) break;
    s->fails++;
    memcpy(s->sp.yb, s->sp.ya, (size_t)n * sizeof *s->sp.yb);
    s->sp.tb = s->sp.ta;
    s->h = hnew;
  }
  s->steps++;
  double hd = (s->sp.tb - s->sp.ta) * gs_dense_factor(ratio);
  if (s->h > hd) s->h = hd;
  mo_system_roots(d->model, d, s->sp.yb, s->sp.gb);
  return MO_OK;
}

/* ---- operations ------------------------------------------------------------------ */

static int gs_start(mo_stepper *base, double t0, const double *y0, mo_error *err) {
  gs_stepper *s = (gs_stepper *)base;
  mo_data *d = base->d;
  const mo_model *m = d->model;
  int n = s->n;
  /* absolute tolerance atol * scale_i: the control holds the scales of
   * make(); a model of another level rescales them uniformly (eps_abs) */
  double ratio = mo_system_scale(m, 0) / s->scale0[0];
  for (int i = 0; i < n; ++i) {
    double si = mo_system_scale(m, i);
    if (!(fabs(si - ratio * s->scale0[i]) <= GS_SCALE_SAME * fabs(si)))
      return mo_fail(err, MO_EINTERNAL, "method %s: the error scales of the model changed non-uniformly since the stepper was made",
                     gs_name(s));
  }
  double eps_abs = mo_data_atol(d) * ratio, rtol = mo_data_rtol(d);
  s->eps_abs = eps_abs;
  int st = gsl_odeiv2_control_init(s->drv->c, eps_abs, rtol, 1.0, 0.0);
  if (st != GSL_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "method %s: gsl_odeiv2_control_init failed: %s", gs_name(s), gsl_strerror(st));
  if ((st = gsl_odeiv2_evolve_reset(s->drv->e)) != GSL_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "method %s: gsl_odeiv2_evolve_reset failed: %s", gs_name(s), gsl_strerror(st));
  if ((st = gsl_odeiv2_step_reset(s->drv->s)) != GSL_SUCCESS)
    return mo_fail(err, MO_ESOLVER, "method %s: gsl_odeiv2_step_reset failed: %s", gs_name(s), gsl_strerror(st));
  d->solver_msg[0] = '\0';
  memcpy(s->sp.yb, y0, (size_t)n * sizeof *s->sp.yb);
  memcpy(s->sp.ya, y0, (size_t)n * sizeof *s->sp.ya);
  s->sp.ta = s->sp.tb = s->sp.tc = t0;
  if (gs_rhs(t0, s->sp.yb, s->sp.fb, s) != GSL_SUCCESS) return gs_diverged(s, err, t0);
  memcpy(s->sp.fa, s->sp.fb, (size_t)n * sizeof *s->sp.fa);
  mo_system_roots(m, d, s->sp.yb, s->sp.gb);
  memcpy(s->sp.gc, s->sp.gb, (size_t)s->nr * sizeof *s->sp.gc);
  /* first step: a change of ~1% of the error weight per unit of |y|/w
   * (Hairer-Norsett-Wanner's first guess), at most 1e-3 of the period;
   * the control corrects it within a few steps */
  double d0 = 0.0, d1 = 0.0;
  for (int i = 0; i < n; ++i) {
    double w = eps_abs * s->scale0[i] + rtol * fabs(y0[i]);
    if (!(w > 0.0)) w = DBL_MIN;
    d0 = fmax(d0, fabs(y0[i]) / w);
    d1 = fmax(d1, fabs(s->sp.fb[i]) / w);
  }
  double hmax = GS_FIRST_STEP_MAX * m->period;
  double h = d1 > 0.0 ? GS_FIRST_STEP_CHANGE * fmax(d0, 1.0) / d1 : hmax;
  if (!(h <= hmax)) h = hmax;
  if (!(h >= GS_FIRST_STEP_MIN * m->period)) h = GS_FIRST_STEP_MIN * m->period;
  s->h = h;
  return MO_OK;
}

static int gs_take(void *s, double tstop, mo_error *err) { return gs_take_step((gs_stepper *)s, tstop, err); }

static int gs_advance(mo_stepper *base, double tout, double tstop, double *y, double *tret, int *root, mo_error *err) {
  gs_stepper *s = (gs_stepper *)base;
  return mo_span_advance(&s->sp, base->d, gs_take, s, base->method, base->d->model->set.max_steps, tout, tstop, y, tret,
                         root, err);
}

static int gs_step(mo_stepper *base, double tstop, double *y, double *tret, int *root, mo_error *err) {
  return mo_span_step(&((gs_stepper *)base)->sp, base->d, gs_take, base, tstop, y, tret, root, err);
}

static int gs_dense(mo_stepper *base, double t, double *y, mo_error *err) {
  return mo_span_dense(&((gs_stepper *)base)->sp, base->method, t, y, err);
}

static void gs_stats(mo_stepper *base, mo_stats *st) {
  gs_stepper *s = (gs_stepper *)base;
  st->steps += s->steps;
  st->rhs_evals += s->rhs;
  st->jac_evals += s->jac;
  st->err_fails += s->fails;
}

static long gs_steps(mo_stepper *base) { return ((gs_stepper *)base)->steps; }

static double gs_supplied(mo_stepper *base) {
  (void)base;
  return NAN;
}

static void gs_free(mo_stepper *base) {
  gs_stepper *s = (gs_stepper *)base;
  if (!s) return;
  if (s->drv) gsl_odeiv2_driver_free(s->drv);
  free(s->scale0);
  mo_span_free(&s->sp);
  free(s->jf);
  free(s->f1);
  free(s->f3);
  free(s);
}

static const mo_stepper_ops gs_ops = {gs_start, gs_advance, gs_step, gs_dense, gs_stats, gs_steps, gs_supplied, gs_free, NULL, NULL, NULL};

static double *gs_alloc(int n) { return malloc((size_t)(n > 0 ? n : 1) * sizeof(double)); }

int mo_stepper_make_gsl(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  const gsl_odeiv2_step_type *T;
  int implicit = 0;
  switch (m->set.method) {
  case MO_METHOD_GSL_RKF45: T = gsl_odeiv2_step_rkf45; break;
  case MO_METHOD_GSL_RK8PD: T = gsl_odeiv2_step_rk8pd; break;
  case MO_METHOD_GSL_MSBDF: T = gsl_odeiv2_step_msbdf; implicit = 1; break;
  case MO_METHOD_GSL_BSIMP: T = gsl_odeiv2_step_bsimp; implicit = 1; break;
  default: return mo_fail(err, MO_EINTERNAL, "method %s is not a GSL method", mo_method_name(m->set.method));
  }
  if (m->ndyn < 1) return mo_fail(err, MO_EINTERNAL, "method %s: no dynamic state to integrate", mo_method_name(m->set.method));
  gs_stepper *s = calloc(1, sizeof *s);
  if (!s) return mo_fail(err, MO_ENOMEM, "out of memory");
  s->base.ops = &gs_ops;
  s->base.m = m;
  s->base.d = d;
  s->base.method = m->set.method;
  s->n = m->ndyn;
  s->nr = m->nroot;
  s->T = T;
  int n = s->n, nr = s->nr;
  s->scale0 = gs_alloc(n);
  int span_ok = mo_span_alloc(&s->sp, n, nr, 0) == MO_OK;
  s->jf = gs_alloc(n);
  s->f1 = gs_alloc(n);
  s->f3 = gs_alloc(n);
  if (!s->scale0 || !span_ok || !s->jf || !s->f1 || !s->f3) {
    gs_free(&s->base);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  for (int i = 0; i < n; ++i) {
    s->scale0[i] = mo_system_scale(m, i);
    if (!(s->scale0[i] > 0.0)) {
      gs_free(&s->base);
      return mo_fail(err, MO_EINTERNAL, "method %s: error scale of component %d is not positive", mo_method_name(m->set.method), i);
    }
  }
  s->sys.function = gs_rhs;
  s->sys.jacobian = implicit ? gs_jac : NULL;
  s->sys.dimension = (size_t)n;
  s->sys.params = s;
  /* hstart is a placeholder: every start() sets the first step */
  s->drv = gsl_odeiv2_driver_alloc_scaled_new(&s->sys, T, GS_HSTART_PLACEHOLDER, m->set.atol, m->set.rtol, 1.0, 0.0, s->scale0);
  if (!s->drv) {
    gs_free(&s->base);
    return mo_fail(err, MO_ENOMEM, "method %s: gsl_odeiv2_driver_alloc_scaled_new failed", mo_method_name(m->set.method));
  }
  *out = &s->base;
  return MO_OK;
}
