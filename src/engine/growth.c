/* engine/growth.c: the recorded cycle's growth of perturbations (see engine/growth.h). */
#include "engine/growth.h"

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_vector.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "engine/data.h"
#include "engine/steppers/method.h"
#include "engine/system.h"

int mo_growth_make(mo_growth *g, int n, int nedge, mo_error *err) {
  memset(g, 0, sizeof *g);
  if (n <= 0 || n > MO_GROWTH_MAX_N) return MO_OK;
  g->J = calloc((size_t)n * (size_t)n, sizeof *g->J);
  g->f = calloc((size_t)n, sizeof *g->f);
  g->slopes = calloc((size_t)n + 2 * (size_t)nedge, sizeof *g->slopes);
  g->eval = gsl_vector_complex_alloc((size_t)n);
  g->ws = gsl_eigen_nonsymm_alloc((size_t)n);
  if (!g->J || !g->f || !g->slopes || !g->eval || !g->ws) {
    mo_growth_free(g);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  g->n = n;
  g->nedge = nedge;
  return MO_OK;
}

void mo_growth_free(mo_growth *g) {
  free(g->J);
  free(g->f);
  free(g->slopes);
  if (g->eval) gsl_vector_complex_free(g->eval);
  if (g->ws) gsl_eigen_nonsymm_free(g->ws);
  memset(g, 0, sizeof *g);
}

const char *mo_growth_why_not(const mo_model *m) {
  if (m->ndyn == 0) return "no dynamic actuators";
  if (!mo_method_implicit(m->set.method)) return "an explicit method: its steps cannot outrun a growing mode";
  if (m->set.model_level != 1 && m->set.model_level != 2) return "model level 3: the state is gas mass";
  if (m->ndyn > MO_GROWTH_MAX_N) return "the ODE has more than " MO_GROWTH_STR(MO_GROWTH_MAX_N) " states";
  return NULL;
}

void mo_growth_begin(mo_growth *g, const mo_model *m) {
  g->computed = g->n == m->ndyn && !mo_growth_why_not(m);
  g->solves = g->eig_failures = 0;
  g->run = g->efolds = g->rate_max = g->lambda = 0.0;
  g->run_from = g->from = g->to = g->t_solved = 0.0;
  g->falling = 0;
}

/* The dynamic actuators on a falling part of their curves (the slopes of the last right-hand side), one bit each. */
static uint32_t falling_set(const mo_model *m, const mo_data *d) {
  uint32_t set = 0;
  for (int i = 0; i < m->ndyn; ++i)
    if (d->dp_dyn[i] < 0.0) set |= (uint32_t)1 << i;
  return set;
}

static void add_entry(void *ctx, int i, int j, double value) {
  mo_growth *g = ctx;
  g->J[(size_t)i * (size_t)g->n + (size_t)j] += value;
}

/* The largest real part of J's eigenvalues at (t, y) (real for levels 1-2, engine/growth.h); NAN if the solve failed. */
static double largest_eigenvalue(mo_growth *g, const mo_model *m, mo_data *d, double t, const double *y) {
  g->solves++;
  memset(g->J, 0, (size_t)g->n * (size_t)g->n * sizeof *g->J);
  mo_system_jacobian(m, d, t, y, add_entry, g);
  gsl_matrix_view A = gsl_matrix_view_array(g->J, (size_t)g->n, (size_t)g->n);
  if (gsl_eigen_nonsymm(&A.matrix, g->eval, g->ws) != 0) return NAN;
  double best = -INFINITY;
  for (int k = 0; k < g->n; ++k) best = fmax(best, GSL_REAL(gsl_vector_complex_get(g->eval, (size_t)k)));
  return best;
}

/* Whether x moved from x0 by more than MO_GROWTH_SLOPE_CHANGE of its size. */
static int moved(double x, double x0) { return fabs(x - x0) > MO_GROWTH_SLOPE_CHANGE * fabs(x0); }

/* Whether a curve slope or a restrictor's dq/dp moved since the last solve. */
static int slopes_moved(const mo_growth *g, const mo_data *d) {
  const double *s = g->slopes;
  for (int i = 0; i < g->n; ++i)
    if (moved(d->dp_dyn[i], s[i])) return 1;
  for (int e = 0; e < g->nedge; ++e)
    if (moved(d->ga_edge[e], s[g->n + 2 * e]) || moved(d->gb_edge[e], s[g->n + 2 * e + 1])) return 1;
  return 0;
}

static void keep_slopes(mo_growth *g, const mo_data *d) {
  double *s = g->slopes;
  memcpy(s, d->dp_dyn, (size_t)g->n * sizeof *s);
  for (int e = 0; e < g->nedge; ++e) {
    s[g->n + 2 * e] = d->ga_edge[e];
    s[g->n + 2 * e + 1] = d->gb_edge[e];
  }
}

/* Whether lambda_+ must be solved for again at t (MO_GROWTH_SLOPE_CHANGE, MO_GROWTH_SOLVE_EFOLDS). */
static int solve_due(const mo_growth *g, const mo_data *d, uint32_t falling, double t) {
  return falling != g->falling || !(g->lambda > 0.0) || g->lambda * (t - g->t_solved) > MO_GROWTH_SOLVE_EFOLDS ||
         slopes_moved(g, d);
}

void mo_growth_step(mo_growth *g, const mo_model *m, mo_data *d, double t0, double t_prev, double t, const double *y) {
  if (!g->computed || !(t > t_prev)) return;
  uint32_t falling = mo_system_rhs(m, d, t, y, g->f) == 0 ? falling_set(m, d) : 0;
  if (falling && solve_due(g, d, falling, t)) {
    keep_slopes(g, d);
    double lambda = largest_eigenvalue(g, m, d, t, y);
    if (isnan(lambda)) g->eig_failures++;
    g->lambda = isnan(lambda) ? 0.0 : lambda;
    g->t_solved = t;
  }
  g->falling = falling;
  if (!falling || !(g->lambda > 0.0)) {
    g->run = 0.0; /* the stretch ends (the largest one is kept below, as it grows) */
    return;
  }
  if (g->run == 0.0) g->run_from = t_prev - t0;
  g->run += g->lambda * (t - t_prev);
  g->rate_max = fmax(g->rate_max, g->lambda);
  if (g->run > g->efolds) {
    g->efolds = g->run;
    g->from = g->run_from;
    g->to = t - t0;
  }
}
