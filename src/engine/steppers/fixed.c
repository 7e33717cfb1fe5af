/*
 * step_fixed.c: fixed-step steppers (see engine/steppers/fixed.h).
 *
 * Equations: y' = f(t, y) of engine/system.h; y is the volume change dv_i
 * of each dynamic actuator (m^3; gas mass in kg at level 3), t in s.
 *
 * Methods, with the step h = settings.fixed_step (s) on the grid
 * t_k = t0 + k h from the last start() (or the last step ending on tstop);
 * the step that would pass tstop is shortened to end exactly on it
 * (tstop = INFINITY: never shortened):
 *   euler   y+ = y + h f(t, y)                                  order 1
 *   rk4     y+ = y + h/6 (k1 + 2 k2 + 2 k3 + k4), classical      order 4
 *   beuler  y+ = y + h f(t + h, y+)                              order 1
 * Backward Euler solves F(Y) = Y - y - h f(t + h, Y) = 0 by Newton from
 * Y = y with the analytic Jacobian: (I - h df/dy) dY = -F(Y), dense LU
 * with partial pivoting refactored every iteration, converged when
 * |dY_i| <= max(rtol |Y_i| + atol * scale_i, 1e-10 |Y_i|) for every i; as
 * Newton converges quadratically the remaining error is then far below the
 * tolerance.  No convergence in 20 iterations (or a singular matrix, which
 * an unstable branch of a PV curve can make at large h) is an error: a
 * fixed-step method does not retry with a smaller step.
 *
 * Stability: for y' = lambda y explicit Euler is stable for h < 2/|lambda|,
 * rk4 for h < ~2.785/|lambda|; backward Euler for every h > 0.  An unstable
 * step grows the state until it is not finite (MO_EDIVERGED here) or leaves
 * the curves' range (MO_EDIVERGED from the simulator's bound check).
 *
 * Dense output: euler and rk4 use the cubic Hermite interpolant of (y, f) at
 * both ends of the step (f at the end is the next step's first stage, so it
 * costs nothing).  beuler uses its own collocation polynomial, the straight
 * line between the step's ends: at the large steps backward Euler is used
 * for (h >> 1/|lambda|), the derivative at the start of a step is that of
 * the fast transient the step does not resolve, and a cubic through it
 * overshoots by many times the step's change (about 3x the jump for
 * h = 20/|lambda|), which would corrupt the recorded trace; the line is
 * first-order accurate, like the method, and stays between the end values.
 * Roots: as in step_gsl.c, sign changes of the branch-boundary functions
 * between step ends, located by bisection on the interpolant.
 *
 * Counters: steps, rhs_evals (every RHS call), jac_evals and lin_setups
 * (one Jacobian and one LU per Newton iteration), nl_iters, nl_fails.
 *
 * Everything is allocated in make(); start() re-reads h and the tolerances
 * from the model the data is bound to.
 */
#include "engine/steppers/fixed.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine/steppers/method.h"
#include "engine/steppers/span.h"
#include "engine/system.h"

#define FX_NEWTON_MAX 20

/* The methods' real stability intervals [-limit, 0] for h lambda: forward
 * Euler |1 + z| <= 1 gives 2; classical RK4's
 * |1 + z + z^2/2 + z^3/6 + z^4/24| = 1 has its real root at z = -2.7852935634. */
#define FX_EULER_STABILITY 2.0
#define FX_RK4_STABILITY 2.785293563405282
/* Power iterations per step for the dominant eigenvalue (warm-started from
 * the previous step's vector, see fx_stability). */
#define FX_POWER_ITERS 4

typedef struct fx_stepper {
  mo_stepper base;
  int n, nr;
  double h;         /* fixed step, s */
  double t0;        /* grid origin: the last start or step onto tstop, s */
  long k;           /* steps since the last start */
  double rtol;
  double *atol;     /* atol * scale_i */
  mo_span sp;       /* the last internal step, its dense output and roots */
  double *k2, *k3, *k4, *ys; /* Runge-Kutta stages and stage state */
  double *M;                 /* Newton matrix I - h J (row-major), then its LU */
  int *piv;                  /* row interchanges of the LU */
  double *dy;                /* Newton right-hand side, then the update */
  double *ev, *ew;           /* power iteration: dominant eigenvector estimate, scratch */
  long unstable;             /* explicit steps beyond the linear stability limit */
  double worst_ratio, worst_t; /* largest h |lambda| / limit since the run's start, and when */
  long steps, nrhs, njac, nlu, nl_iters, nl_fails;
} fx_stepper;

/* ---- right-hand side and Jacobian ----------------------------------------------- */

static int fx_rhs(fx_stepper *s, double t, const double *y, double *f) {
  mo_data *d = s->base.d;
  s->nrhs++;
  return mo_system_rhs(d->model, d, t, y, f);
}

typedef struct newton_ctx {
  double *M;
  int n;
  double mh; /* -h */
} newton_ctx;

/* M += -h df_i/dy_j */
static void add_newton(void *ctx, int i, int j, double v) {
  newton_ctx *c = ctx;
  c->M[(size_t)i * (size_t)c->n + (size_t)j] += c->mh * v;
}

/*
 * In-place LU with partial pivoting of the row-major n x n matrix a
 * (Doolittle, unit lower triangle).  Own code because GSL 2.7's
 * gsl_linalg_LU_decomp allocates its pivot vector on every call, and the
 * time-step loop must not allocate.  Returns 0, or -1 if a pivot is zero or
 * not finite (singular matrix).
 */
static int lu_decomp(double *a, int n, int *piv) {
  for (int k = 0; k < n; ++k) {
    int p = k;
    double big = fabs(a[(size_t)k * n + k]);
    for (int i = k + 1; i < n; ++i) {
      double v = fabs(a[(size_t)i * n + k]);
      if (v > big) {
        big = v;
        p = i;
      }
    }
    piv[k] = p;
    if (!(big > 0.0) || !isfinite(big)) return -1;
    if (p != k)
      for (int j = 0; j < n; ++j) {
        double tmp = a[(size_t)k * n + j];
        a[(size_t)k * n + j] = a[(size_t)p * n + j];
        a[(size_t)p * n + j] = tmp;
      }
    double inv = 1.0 / a[(size_t)k * n + k];
    for (int i = k + 1; i < n; ++i) {
      double l = a[(size_t)i * n + k] * inv;
      a[(size_t)i * n + k] = l;
      if (l != 0.0)
        for (int j = k + 1; j < n; ++j) a[(size_t)i * n + j] -= l * a[(size_t)k * n + j];
    }
  }
  return 0;
}

/* Solve (LU) x = b in place in b, with the interchanges of lu_decomp. */
static void lu_solve(const double *a, int n, const int *piv, double *b) {
  for (int k = 0; k < n; ++k) {
    if (piv[k] != k) {
      double tmp = b[k];
      b[k] = b[piv[k]];
      b[piv[k]] = tmp;
    }
    for (int j = 0; j < k; ++j) b[k] -= a[(size_t)k * n + j] * b[j];
  }
  for (int k = n - 1; k >= 0; --k) {
    for (int j = k + 1; j < n; ++j) b[k] -= a[(size_t)k * n + j] * b[j];
    b[k] /= a[(size_t)k * n + k];
  }
}

/* ---- failures ------------------------------------------------------------------- */

static const char *fx_name(const fx_stepper *s) { return mo_method_name(s->base.method); }

static int fx_diverged(const fx_stepper *s, mo_error *err, double t) {
  return mo_fail(err, MO_EDIVERGED, "method %s: solution diverged at t = %.6g s (state is not finite)", fx_name(s), t);
}

/* ---- the methods ------------------------------------------------------------------- */

static int fx_rk4(fx_stepper *s, double h, mo_error *err) {
  int n = s->n;
  double t = s->sp.ta, tm = s->sp.ta + 0.5 * h;
  const double *k1 = s->sp.fa;
  for (int i = 0; i < n; ++i) s->ys[i] = s->sp.ya[i] + 0.5 * h * k1[i];
  if (fx_rhs(s, tm, s->ys, s->k2)) return fx_diverged(s, err, t);
  for (int i = 0; i < n; ++i) s->ys[i] = s->sp.ya[i] + 0.5 * h * s->k2[i];
  if (fx_rhs(s, tm, s->ys, s->k3)) return fx_diverged(s, err, t);
  for (int i = 0; i < n; ++i) s->ys[i] = s->sp.ya[i] + h * s->k3[i];
  if (fx_rhs(s, s->sp.tb, s->ys, s->k4)) return fx_diverged(s, err, t);
  for (int i = 0; i < n; ++i) s->sp.yb[i] = s->sp.ya[i] + h / 6.0 * (k1[i] + 2.0 * (s->k2[i] + s->k3[i]) + s->k4[i]);
  return MO_OK;
}

static int fx_newton_fail(fx_stepper *s, mo_error *err, double h, const char *why) {
  s->nl_fails++;
  return mo_fail(err, MO_ESOLVER, "method %s: Newton iteration did not converge at t = %.6g s (h = %.6g s)%s", fx_name(s),
                 s->sp.ta, h, why);
}

static int fx_beuler(fx_stepper *s, double h, mo_error *err) {
  mo_data *d = s->base.d;
  const mo_model *m = d->model;
  int n = s->n;
  double t = s->sp.tb;
  double *Y = s->sp.yb, *f = s->sp.fb;
  memcpy(Y, s->sp.ya, (size_t)n * sizeof *Y);
  for (int it = 0; it < FX_NEWTON_MAX; ++it) {
    if (fx_rhs(s, t, Y, f)) return fx_newton_fail(s, err, h, " (the iterate is not finite)");
    for (int i = 0; i < n; ++i) s->dy[i] = -(Y[i] - s->sp.ya[i] - h * f[i]);
    memset(s->M, 0, (size_t)n * (size_t)n * sizeof *s->M);
    for (int i = 0; i < n; ++i) s->M[(size_t)i * n + i] = 1.0;
    newton_ctx c = {s->M, n, -h};
    mo_system_jacobian(m, d, t, Y, add_newton, &c);
    s->njac++;
    s->nlu++;
    if (lu_decomp(s->M, n, s->piv) != 0) return fx_newton_fail(s, err, h, " (the Newton matrix I - h J is singular)");
    lu_solve(s->M, n, s->piv, s->dy);
    s->nl_iters++;
    int ok = 1;
    for (int i = 0; i < n; ++i) {
      double dyi = s->dy[i];
      Y[i] += dyi;
      double tol = fmax(s->rtol * fabs(Y[i]) + s->atol[i], 1e-10 * fabs(Y[i]));
      if (!(fabs(dyi) <= tol)) ok = 0;
    }
    if (ok) return MO_OK;
  }
  return fx_newton_fail(s, err, h, "");
}

/* Explicit stability: a step is linearly stable when h |lambda| stays inside
 * the method's stability interval on the negative real axis (2 for Euler,
 * 2.785 for RK4), lambda the Jacobian's dominant eigenvalue at the step's
 * start.  1-D: the Jacobian itself; else a few power iterations per step,
 * warm-started from the previous step's vector (the Jacobian changes
 * slowly), on J v products from the edge slopes of the last right-hand side
 * (evaluated at ya).  Steps beyond the limit are counted and reported as a
 * warning: a nonlinear PV curve or flow law can cap the growing oscillation
 * into a bounded but meaningless trace (it must not pass silently), while a
 * law that is stiff only in a tiny region (the Darcy law's laminar core) may
 * violate the linear limit there without harm.  An oscillation that grows
 * is caught as divergence by the simulator. */
static void fx_stability(fx_stepper *s, double h) {
  const mo_data *d = s->base.d;
  const mo_model *m = d->model;
  int n = s->n;
  double lam = 0.0;
  if (n == 1) {
    double one = 1.0;
    mo_system_jvp(m, d, &one, s->ew);
    lam = fabs(s->ew[0]);
  } else {
    for (int it = 0; it < FX_POWER_ITERS; ++it) {
      mo_system_jvp(m, d, s->ev, s->ew);
      double nrm = 0.0;
      for (int i = 0; i < n; ++i) nrm += s->ew[i] * s->ew[i];
      nrm = sqrt(nrm);
      if (!(nrm > 0.0) || !isfinite(nrm)) break;
      for (int i = 0; i < n; ++i) s->ev[i] = s->ew[i] / nrm;
      lam = nrm;
    }
  }
  double limit = s->base.method == MO_METHOD_EULER ? FX_EULER_STABILITY : FX_RK4_STABILITY;
  double ratio = h * lam / limit;
  if (ratio > 1.0 + 1e-12) s->unstable++;
  if (ratio > s->worst_ratio) {
    s->worst_ratio = ratio;
    s->worst_t = s->sp.ta;
  }
}

/* One step from tb towards tstop (ending on it if the next grid point would
 * pass it); fb is f at the new end. */
static int fx_step_to(fx_stepper *s, double tstop, mo_error *err) {
  int n = s->n;
  double tnext = s->t0 + (double)(s->k + 1) * s->h;
  int on_stop = tnext >= tstop - 1e-9 * s->h;
  if (on_stop) tnext = tstop;
  double h = tnext - s->sp.tb;
  s->sp.ta = s->sp.tb;
  memcpy(s->sp.ya, s->sp.yb, (size_t)n * sizeof *s->sp.ya);
  memcpy(s->sp.fa, s->sp.fb, (size_t)n * sizeof *s->sp.fa);
  s->sp.tb = tnext;
  int st = MO_OK;
  if (s->base.method != MO_METHOD_BEULER) fx_stability(s, h);
  switch (s->base.method) {
  case MO_METHOD_EULER:
    for (int i = 0; i < n; ++i) s->sp.yb[i] = s->sp.ya[i] + h * s->sp.fa[i];
    break;
  case MO_METHOD_RK4:
    st = fx_rk4(s, h, err);
    break;
  default:
    st = fx_beuler(s, h, err);
    break;
  }
  if (st != MO_OK) {
    /* the step is void: collapse it onto its start */
    memcpy(s->sp.yb, s->sp.ya, (size_t)n * sizeof *s->sp.yb);
    memcpy(s->sp.fb, s->sp.fa, (size_t)n * sizeof *s->sp.fb);
    s->sp.tb = s->sp.ta;
    return st;
  }
  if (on_stop) {
    /* a (possibly shortened) step onto tstop: the grid restarts there, so
     * that no later step is longer than h (corner_reinit off) */
    s->t0 = tstop;
    s->k = 0;
  } else {
    s->k++;
  }
  s->steps++;
  for (int i = 0; i < n; ++i)
    if (!isfinite(s->sp.yb[i])) return fx_diverged(s, err, s->sp.tb);
  /* f at the end: the next step's first stage (and the interpolant's slope) */
  if (fx_rhs(s, s->sp.tb, s->sp.yb, s->sp.fb)) return fx_diverged(s, err, s->sp.tb);
  mo_system_roots(s->base.d->model, s->base.d, s->sp.yb, s->sp.gb);
  return MO_OK;
}

/* ---- operations ------------------------------------------------------------------ */

static int fx_start(mo_stepper *base, double t0, const double *y0, mo_error *err) {
  fx_stepper *s = (fx_stepper *)base;
  mo_data *d = base->d;
  const mo_model *m = d->model;
  int n = s->n;
  s->h = m->set.fixed_step;
  if (!(s->h > 0.0) || !isfinite(s->h))
    return mo_fail(err, MO_EARG, "method %s: the fixed step must be positive, got %g s", fx_name(s), s->h);
  s->rtol = m->set.rtol;
  for (int i = 0; i < n; ++i) s->atol[i] = m->set.atol * mo_system_scale(m, i);
  d->solver_msg[0] = '\0';
  /* every simulation starts at t = 0 (later starts are corner restarts):
   * the worst stability ratio is per simulation */
  if (t0 == 0.0) {
    s->worst_ratio = 0.0;
    s->worst_t = 0.0;
  }
  s->t0 = t0;
  s->k = 0;
  memcpy(s->sp.yb, y0, (size_t)n * sizeof *s->sp.yb);
  memcpy(s->sp.ya, y0, (size_t)n * sizeof *s->sp.ya);
  s->sp.ta = s->sp.tb = s->sp.tc = t0;
  if (fx_rhs(s, t0, s->sp.yb, s->sp.fb)) return fx_diverged(s, err, t0);
  memcpy(s->sp.fa, s->sp.fb, (size_t)n * sizeof *s->sp.fa);
  mo_system_roots(m, d, s->sp.yb, s->sp.gb);
  memcpy(s->sp.gc, s->sp.gb, (size_t)s->nr * sizeof *s->sp.gc);
  return MO_OK;
}

static int fx_take(void *s, double tstop, mo_error *err) { return fx_step_to((fx_stepper *)s, tstop, err); }

static int fx_advance(mo_stepper *base, double tout, double tstop, double *y, double *tret, int *root, mo_error *err) {
  fx_stepper *s = (fx_stepper *)base;
  return mo_span_advance(&s->sp, base->d, fx_take, s, base->method, base->d->model->set.max_steps, tout, tstop, y, tret,
                         root, err);
}

static int fx_step(mo_stepper *base, double tstop, double *y, double *tret, int *root, mo_error *err) {
  return mo_span_step(&((fx_stepper *)base)->sp, base->d, fx_take, base, tstop, y, tret, root, err);
}

static int fx_dense(mo_stepper *base, double t, double *y, mo_error *err) {
  return mo_span_dense(&((fx_stepper *)base)->sp, base->method, t, y, err);
}

static void fx_stats(mo_stepper *base, mo_stats *st) {
  fx_stepper *s = (fx_stepper *)base;
  st->steps += s->steps;
  st->rhs_evals += s->nrhs;
  st->jac_evals += s->njac;
  st->lin_setups += s->nlu;
  st->nl_iters += s->nl_iters;
  st->nl_fails += s->nl_fails;
  st->unstable_steps += s->unstable;
  if (s->worst_ratio > st->worst_stability) {
    st->worst_stability = s->worst_ratio;
    st->worst_stability_t = s->worst_t;
  }
}

static long fx_steps(mo_stepper *base) { return ((fx_stepper *)base)->steps; }

static double fx_supplied(mo_stepper *base) {
  (void)base;
  return NAN;
}

static void fx_free(mo_stepper *base) {
  fx_stepper *s = (fx_stepper *)base;
  if (!s) return;
  free(s->atol);
  mo_span_free(&s->sp);
  free(s->k2);
  free(s->k3);
  free(s->k4);
  free(s->ys);
  free(s->ev);
  free(s->ew);
  free(s->M);
  free(s->piv);
  free(s->dy);
  free(s);
}

static const mo_stepper_ops fx_ops = {fx_start, fx_advance, fx_step, fx_dense, fx_stats, fx_steps, fx_supplied, fx_free, NULL, NULL, NULL};

static double *fx_alloc(int n) { return malloc((size_t)(n > 0 ? n : 1) * sizeof(double)); }

int mo_stepper_make_fixed(const mo_model *m, mo_data *d, mo_stepper **out, mo_error *err) {
  *out = NULL;
  int method = m->set.method;
  if (method != MO_METHOD_EULER && method != MO_METHOD_RK4 && method != MO_METHOD_BEULER)
    return mo_fail(err, MO_EINTERNAL, "method %s is not a fixed-step method", mo_method_name(method));
  if (m->ndyn < 1) return mo_fail(err, MO_EINTERNAL, "method %s: no dynamic state to integrate", mo_method_name(method));
  fx_stepper *s = calloc(1, sizeof *s);
  if (!s) return mo_fail(err, MO_ENOMEM, "out of memory");
  s->base.ops = &fx_ops;
  s->base.m = m;
  s->base.d = d;
  s->base.method = method;
  s->n = m->ndyn;
  s->nr = m->nroot;
  int n = s->n, nr = s->nr;
  s->atol = fx_alloc(n);
  /* backward Euler's dense output is the straight line (see engine/steppers/span.h) */
  int span_ok = mo_span_alloc(&s->sp, n, nr, method == MO_METHOD_BEULER) == MO_OK;
  s->k2 = fx_alloc(n);
  s->k3 = fx_alloc(n);
  s->k4 = fx_alloc(n);
  s->ys = fx_alloc(n);
  s->ev = fx_alloc(n);
  s->ew = fx_alloc(n);
  for (int i = 0; s->ev && i < n; ++i) s->ev[i] = 1.0 / sqrt((double)n);
  int ok = s->atol && span_ok && s->k2 && s->k3 && s->k4 && s->ys && s->ev && s->ew;
  if (ok && method == MO_METHOD_BEULER) {
    s->M = malloc((size_t)n * (size_t)n * sizeof *s->M);
    s->piv = malloc((size_t)n * sizeof *s->piv);
    s->dy = fx_alloc(n);
    ok = s->M && s->piv && s->dy;
  }
  if (!ok) {
    fx_free(&s->base);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  *out = &s->base;
  return MO_OK;
}
