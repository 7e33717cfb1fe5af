/* span.c: Hermite dense output and root location (see engine/steppers/span.h). */
#include "engine/steppers/span.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine/steppers/method.h"
#include "engine/system.h"

int mo_span_alloc(mo_span *s, int n, int nr, int linear) {
  memset(s, 0, sizeof *s);
  s->n = n;
  s->nr = nr;
  s->linear = linear;
  size_t a = (size_t)(n > 0 ? n : 1), b = (size_t)(nr > 0 ? nr : 1);
  s->ya = calloc(a, sizeof *s->ya);
  s->fa = calloc(a, sizeof *s->fa);
  s->yb = calloc(a, sizeof *s->yb);
  s->fb = calloc(a, sizeof *s->fb);
  s->yi = calloc(a, sizeof *s->yi);
  s->gc = calloc(b, sizeof *s->gc);
  s->gb = calloc(b, sizeof *s->gb);
  s->gl = calloc(b, sizeof *s->gl);
  s->gh = calloc(b, sizeof *s->gh);
  s->gm = calloc(b, sizeof *s->gm);
  if (!s->ya || !s->fa || !s->yb || !s->fb || !s->yi || !s->gc || !s->gb || !s->gl || !s->gh || !s->gm) {
    mo_span_free(s);
    return MO_ENOMEM;
  }
  return MO_OK;
}

void mo_span_free(mo_span *s) {
  free(s->ya);
  free(s->fa);
  free(s->yb);
  free(s->fb);
  free(s->yi);
  free(s->gc);
  free(s->gb);
  free(s->gl);
  free(s->gh);
  free(s->gm);
  memset(s, 0, sizeof *s);
}

void mo_span_interp(const mo_span *s, double t, double *y) {
  double h = s->tb - s->ta;
  if (!(h > 0.0)) {
    memcpy(y, s->yb, (size_t)s->n * sizeof *y);
    return;
  }
  double th = (t - s->ta) / h, u = 1.0 - th;
  if (s->linear) {
    for (int i = 0; i < s->n; ++i) y[i] = u * s->ya[i] + th * s->yb[i];
    return;
  }
  double h00 = (1.0 + 2.0 * th) * u * u, h10 = th * u * u;
  double h01 = th * th * (3.0 - 2.0 * th), h11 = -th * th * u;
  for (int i = 0; i < s->n; ++i)
    y[i] = h00 * s->ya[i] + h01 * s->yb[i] + h * (h10 * s->fa[i] + h11 * s->fb[i]);
}

void mo_span_state(const mo_span *s, double t, double *y) {
  if (t == s->tb)
    memcpy(y, s->yb, (size_t)s->n * sizeof *y);
  else if (t == s->ta)
    memcpy(y, s->ya, (size_t)s->n * sizeof *y);
  else
    mo_span_interp(s, t, y);
}

/* g_k changes sign from a to b (a zero at a was reported when it was reached). */
static int changed(double a, double b) { return (a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0); }

static int any_change(const double *a, const double *b, int nr) {
  for (int k = 0; k < nr; ++k)
    if (changed(a[k], b[k])) return 1;
  return 0;
}

/* A root is located to this fraction of its step (bisection on the interpolant; below it the interpolant's own
 * error, rtol-sized, dominates) and never finer than 4 ulps of the time. */
#define SPAN_ROOT_TOL 1e-12
/* Bisection steps at most: 200 halvings reach any representable interval. */
#define SPAN_ROOT_ITERS 200
/* Dense output may be asked this fraction of the step outside it (rounding of the callers' times). */
#define SPAN_DENSE_SLACK 1e-9

int mo_span_find_root(mo_span *s, mo_data *d, double tlo, double thi, const double *ghi, double *tr, double *y) {
  int nr = s->nr;
  if (nr == 0 || !any_change(s->gc, ghi, nr)) return 0;
  memcpy(s->gl, s->gc, (size_t)nr * sizeof *s->gl);
  memcpy(s->gh, ghi, (size_t)nr * sizeof *s->gh);
  double lo = tlo, hi = thi;
  double tol = SPAN_ROOT_TOL * (s->tb - s->ta);
  double floor = 4.0 * DBL_EPSILON * fmax(fabs(lo), fabs(hi));
  if (tol < floor) tol = floor;
  for (int it = 0; it < SPAN_ROOT_ITERS && hi - lo > tol; ++it) {
    double mid = lo + 0.5 * (hi - lo);
    if (!(mid > lo && mid < hi)) break;
    mo_span_interp(s, mid, s->yi);
    mo_system_roots(d->model, d, s->yi, s->gm);
    if (any_change(s->gl, s->gm, nr)) {
      hi = mid;
      memcpy(s->gh, s->gm, (size_t)nr * sizeof *s->gh);
    } else {
      lo = mid;
      memcpy(s->gl, s->gm, (size_t)nr * sizeof *s->gl);
    }
  }
  for (int k = 0; k < nr; ++k) d->root_flags[k] = changed(s->gl[k], s->gh[k]) ? (s->gl[k] < 0.0 ? +1 : -1) : 0;
  *tr = hi;
  mo_span_state(s, hi, y);
  memcpy(s->gc, s->gh, (size_t)nr * sizeof *s->gc);
  s->tc = hi;
  return 1;
}

void mo_span_return(mo_span *s, mo_data *d, double *y, double *tret, int *root) {
  *root = 0;
  if (s->tb > s->tc) {
    if (mo_span_find_root(s, d, s->tc, s->tb, s->gb, tret, y)) {
      *root = 1;
      return;
    }
    memcpy(s->gc, s->gb, (size_t)s->nr * sizeof *s->gc);
    s->tc = s->tb;
  }
  memcpy(y, s->yb, (size_t)s->n * sizeof *y);
  *tret = s->tb;
}

int mo_span_advance(mo_span *s, mo_data *d, mo_span_step_fn take, void *stepper, int method, long max_steps,
                    double tout, double tstop, double *y, double *tret, int *root, mo_error *err) {
  const mo_model *m = d->model;
  *root = 0;
  if (tout > tstop) tout = tstop;
  if (tout <= s->tc) {
    /* nothing to integrate: the state at tout if the last step holds it */
    double t = tout >= s->ta ? tout : s->tc;
    mo_span_state(s, t, y);
    *tret = t;
    return MO_OK;
  }
  long taken = 0;
  for (;;) {
    /* the part of the last step not returned yet, up to tout */
    double tend = s->tb < tout ? s->tb : tout;
    if (tend > s->tc) {
      const double *gend = s->gb;
      if (tend != s->tb) {
        mo_span_interp(s, tend, s->yi);
        mo_system_roots(m, d, s->yi, s->gm);
        gend = s->gm;
      }
      if (mo_span_find_root(s, d, s->tc, tend, gend, tret, y)) {
        *root = 1;
        return MO_OK;
      }
      memcpy(s->gc, gend, (size_t)s->nr * sizeof *s->gc);
      s->tc = tend;
    }
    if (s->tc >= tout) {
      mo_span_state(s, s->tc, y);
      *tret = s->tc;
      return MO_OK;
    }
    if (++taken > max_steps) {
      mo_span_state(s, s->tc, y);
      *tret = s->tc;
      return mo_fail(err, MO_EWORK, "method %s: too much work at t = %.6g s (more than %ld steps in one call)",
                     mo_method_name(method), s->tc, max_steps);
    }
    if (taken % MO_WALL_CHECK_STEPS == 0 && mo_data_past_wall_limit(d)) { /* one call may take max_steps steps */
      mo_span_state(s, s->tc, y);
      *tret = s->tc;
      return mo_fail(err, MO_EWORK, "method %s: too much work at t = %.6g s (more than the %.3g s wall-time limit)",
                     mo_method_name(method), s->tc, d->wall_limit);
    }
    int st = take(stepper, tstop, err);
    if (st != MO_OK) {
      /* the failed step collapsed onto its start, the last time returned */
      mo_span_state(s, s->tc, y);
      *tret = s->tc;
      return st;
    }
  }
}

int mo_span_step(mo_span *s, mo_data *d, mo_span_step_fn take, void *stepper, double tstop, double *y, double *tret,
                 int *root, mo_error *err) {
  *root = 0;
  if (s->tc >= s->tb && s->tb < tstop) {
    int st = take(stepper, tstop, err);
    if (st != MO_OK) {
      mo_span_state(s, s->tc, y);
      *tret = s->tc;
      return st;
    }
  }
  /* the rest of the last step (all of it after a fresh step) */
  mo_span_return(s, d, y, tret, root);
  return MO_OK;
}

int mo_span_dense(const mo_span *s, int method, double t, double *y, mo_error *err) {
  double slack = SPAN_DENSE_SLACK * (s->tb - s->ta) + 4.0 * DBL_EPSILON * fmax(fabs(s->ta), fabs(s->tb));
  if (!(t >= s->ta - slack && t <= s->tb + slack))
    return mo_fail(err, MO_ESOLVER, "method %s: dense output at t = %.9g s outside the last step [%.9g, %.9g] s",
                   mo_method_name(method), t, s->ta, s->tb);
  if (t < s->ta) t = s->ta;
  if (t > s->tb) t = s->tb;
  mo_span_state(s, t, y);
  return MO_OK;
}
