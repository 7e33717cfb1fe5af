/* engine/steppers/choose.c: "method": "auto" (see engine/steppers/choose.h). */
#include "engine/steppers/choose.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/data.h"
#include "engine/periodic.h"
#include "engine/steppers/method.h"
#include "engine/system.h"
#include "physics/curve.h"
#include "physics/waveform.h"

/* Dominant |eigenvalue| of J at the point of the last mo_system_rhs, by power iteration. */
static double dominant(const mo_model *m, const mo_data *d, double *x, double *jx) {
  int n = m->ndyn;
  for (int i = 0; i < n; ++i) x[i] = 1.0 + 0.1 * i / (n > 1 ? n - 1 : 1); /* not orthogonal to any mode */
  double lam = 0.0;
  for (int it = 0; it < MO_AUTO_POWER_ITERS; ++it) {
    mo_system_jvp(m, d, x, jx);
    double nx = 0.0, nj = 0.0;
    for (int i = 0; i < n; ++i) {
      nx += x[i] * x[i];
      nj += jx[i] * jx[i];
    }
    if (!(nj > 0.0) || !isfinite(nj)) return isfinite(nj) ? lam : INFINITY;
    lam = sqrt(nj / nx);
    double s = 1.0 / sqrt(nj);
    for (int i = 0; i < n; ++i) x[i] = jx[i] * s;
  }
  return lam;
}

/* Dense J (n x n, row-major) at the point of the last mo_system_rhs. */
typedef struct jac_sink {
  double *J;
  int n;
} jac_sink;

static void jac_add(void *ctx, int i, int j, double value) {
  jac_sink *k = ctx;
  k->J[i * k->n + j] += value;
}

/* LU with partial pivoting in place; 0 if singular. */
static int lu(double *A, int n, int *piv) {
  for (int k = 0; k < n; ++k) {
    int p = k;
    for (int i = k + 1; i < n; ++i)
      if (fabs(A[i * n + k]) > fabs(A[p * n + k])) p = i;
    if (!(fabs(A[p * n + k]) > 0.0)) return 0;
    piv[k] = p;
    if (p != k)
      for (int j = 0; j < n; ++j) {
        double t = A[k * n + j];
        A[k * n + j] = A[p * n + j];
        A[p * n + j] = t;
      }
    for (int i = k + 1; i < n; ++i) {
      double f = A[i * n + k] /= A[k * n + k];
      for (int j = k + 1; j < n; ++j) A[i * n + j] -= f * A[k * n + j];
    }
  }
  return 1;
}

static void lu_solve(const double *A, int n, const int *piv, double *x) {
  for (int k = 0; k < n; ++k) {
    double t = x[k];
    x[k] = x[piv[k]];
    x[piv[k]] = t;
    for (int i = k + 1; i < n; ++i) x[i] -= A[i * n + k] * x[k];
  }
  for (int i = n - 1; i >= 0; --i) {
    for (int j = i + 1; j < n; ++j) x[i] -= A[i * n + j] * x[j];
    x[i] /= A[i * n + i];
  }
}

/* Smallest |eigenvalue| of J at the point of the last mo_system_rhs, by inverse iteration (0 if singular). */
static double slowest(const mo_model *m, mo_data *d, double t, const double *y, double *J, int *piv, double *x) {
  int n = m->ndyn;
  memset(J, 0, (size_t)n * (size_t)n * sizeof *J);
  jac_sink k = {J, n};
  mo_system_jacobian(m, d, t, y, jac_add, &k);
  if (!lu(J, n, piv)) return 0.0;
  for (int i = 0; i < n; ++i) x[i] = 1.0 + 0.1 * i / (n > 1 ? n - 1 : 1);
  double mu = 0.0;
  for (int it = 0; it < MO_AUTO_POWER_ITERS; ++it) {
    double nx = 0.0, nz = 0.0;
    for (int i = 0; i < n; ++i) nx += x[i] * x[i];
    lu_solve(J, n, piv, x);
    for (int i = 0; i < n; ++i) nz += x[i] * x[i];
    if (!(nz > 0.0) || !isfinite(nz)) return 0.0;
    mu = sqrt(nz / nx);
    double s = 1.0 / sqrt(nz);
    for (int i = 0; i < n; ++i) x[i] *= s;
  }
  return 1.0 / mu;
}

/* The quasi-static state at source pressure P on branch b of every dynamic
 * actuator's curve; returns how many had P clamped into their branch (at a
 * branch end, where dp/dv may vanish). */
static int corner_state(const mo_model *m, double P, int b, double *v) {
  int clamped = 0;
  for (int i = 0; i < m->ndyn; ++i) {
    const mo_curve *c = m->act[m->dyn_act[i]].curve;
    int bb = b < c->nbranch ? b : c->nbranch - 1;
    const mo_branch *br = &c->branch[bb];
    double Pc = P < br->p_lo ? br->p_lo : P > br->p_hi ? br->p_hi : P;
    clamped += Pc != P;
    v[i] = mo_curve_volume_on_branch(c, NULL, bb, Pc);
  }
  return clamped;
}

/* Largest dominant eigenvalue over the corners and branches. */
static int scan_corners(const mo_model *m, mo_data *d, mo_method_choice *out, mo_error *err) {
  int n = m->ndyn, nb = 1;
  for (int i = 0; i < n; ++i) {
    int k = m->act[m->dyn_act[i]].curve->nbranch;
    if (k > nb) nb = k;
  }
  int small = n <= MO_AUTO_EXPLICIT_MAX_N; /* the slowest mode matters only where explicit is possible */
  double *w = malloc((size_t)(4 * n + (small ? n * n : 0)) * sizeof *w);
  int *piv = malloc((size_t)n * sizeof *piv);
  if (!w || !piv) {
    free(w);
    free(piv);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  double *v = w, *y = w + n, *x = w + 2 * n, *jx = w + 3 * n, *J = w + 4 * n;
  out->lambda_min = INFINITY;
  for (int k = 0; k < m->ncorner; ++k) {
    double t = m->corner[k], t1 = k + 1 < m->ncorner ? m->corner[k + 1] : m->period;
    mo_system_segment(m, d, t, t1);
    mo_system_sources(m, d, t);
    double P = -INFINITY;
    for (int s = 0; s < m->nsrc; ++s)
      if (d->p_src[s] > P) P = d->p_src[s];
    for (int b = 0; b < nb; ++b) {
      int clamped = corner_state(m, P, b, v);
      mo_system_state(m, d, v, y);
      if (mo_system_rhs(m, d, t, y, d->ydot) != 0) continue;
      double lam = dominant(m, d, x, jx);
      if (lam > out->lambda) {
        out->lambda = lam;
        out->t_lambda = t;
      }
      if (small && !clamped) {
        double lo = slowest(m, d, t, y, J, piv, x);
        if (lo > 0.0) out->lambda_min = fmin(out->lambda_min, lo);
      }
    }
  }
  free(w);
  free(piv);
  return MO_OK;
}

/*
 * The linear solver that BDF gets: the one "linear_solver" resolved (the
 * measured dense / sparse / tree rule next to mo_model_auto_linsol in
 * engine/model.c).
 */
static const char *bdf_solver(const mo_model *m) { return mo_linsol_name(m->set.linsol); }

static void verdict(const mo_model *m, mo_method_choice *out) {
  out->n_stab = out->lambda * m->period / MO_AUTO_ERK_STABILITY;
  out->n_cycles = isinf(out->lambda_min) ? 0.0 : out->lambda_min > 0.0 ? log(1.0 / m->set.periodic_tol) / (out->lambda_min * m->period) : INFINITY;
  int shoot = m->set.periodic == MO_PERIODIC_SHOOT || (m->set.periodic == MO_PERIODIC_AUTO && out->n_cycles > MO_AUTO_SLOW_CYCLES);
  int explicit_ok = out->n_stab <= MO_AUTO_STIFF_STEPS && m->ndyn <= MO_AUTO_EXPLICIT_MAX_N && !m->set.mass_balance && !shoot;
  out->method = explicit_ok ? MO_METHOD_ARKODE_ERK : MO_METHOD_CVODE_BDF;
  if (explicit_ok)
    snprintf(out->why, sizeof out->why,
             "non-stiff: the dominant Jacobian eigenvalue at the corners is %.3g 1/s (at t = %.4g s), so an explicit "
             "method needs only %.3g steps per period for stability (<= %.0f), the ODE has %d <= %d states and its "
             "slowest mode predicts %.3g cycles to the periodic state (<= %d, no shooting): arkode-erk",
             out->lambda, out->t_lambda, out->n_stab, MO_AUTO_STIFF_STEPS, m->ndyn, MO_AUTO_EXPLICIT_MAX_N, out->n_cycles,
             MO_AUTO_SLOW_CYCLES);
  else if (m->set.mass_balance)
    snprintf(out->why, sizeof out->why,
             "the mass balance is a CVODES quadrature: cvode-bdf (dominant Jacobian eigenvalue %.3g 1/s, %.3g explicit "
             "steps per period for stability)",
             out->lambda, out->n_stab);
  else if (m->set.periodic == MO_PERIODIC_SHOOT && out->n_stab <= MO_AUTO_STIFF_STEPS && m->ndyn <= MO_AUTO_EXPLICIT_MAX_N)
    snprintf(out->why, sizeof out->why,
             "non-stiff (%.3g explicit steps per period for stability), but \"periodic\": \"shoot\" needs CVODES "
             "sensitivities: cvode-bdf", out->n_stab);
  else if (shoot && out->n_stab <= MO_AUTO_STIFF_STEPS && m->ndyn <= MO_AUTO_EXPLICIT_MAX_N)
    snprintf(out->why, sizeof out->why,
             "non-stiff (%.3g explicit steps per period for stability), but the periodic state may need shooting "
             "(CVODES sensitivities): the slowest mode (%.3g 1/s) predicts %.3g cycles of cycling (> %d): cvode-bdf",
             out->n_stab, out->lambda_min, out->n_cycles, MO_AUTO_SLOW_CYCLES);
  else
    snprintf(out->why, sizeof out->why,
             "%s: the dominant Jacobian eigenvalue at the corners is %.3g 1/s (at t = %.4g s), %.3g explicit steps "
             "per period for stability (limit %.0f), %d states (explicit up to %d): cvode-bdf with the %s solver",
             out->n_stab > MO_AUTO_STIFF_STEPS ? "stiff" : "large", out->lambda, out->t_lambda, out->n_stab,
             MO_AUTO_STIFF_STEPS, m->ndyn, MO_AUTO_EXPLICIT_MAX_N, bdf_solver(m));
}

int mo_method_choose(const mo_model *m, mo_method_choice *out, mo_error *err) {
  memset(out, 0, sizeof *out);
  out->method = MO_METHOD_CVODE_BDF;
  if (m->ndyn == 0) {
    snprintf(out->why, sizeof out->why, "no dynamic actuator: nothing is integrated");
    return MO_OK;
  }
  mo_data *d = NULL;
  int st = mo_data_make(m, &d, err);
  if (st == MO_OK) st = scan_corners(m, d, out, err);
  mo_data_free(d);
  if (st == MO_OK) verdict(m, out);
  return st;
}
