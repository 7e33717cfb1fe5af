/* engine/steppers/scan.c: roots one function at a time (see engine/steppers/scan.h). */
#include "engine/steppers/scan.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "engine/system.h"

/* CVODE's root time tolerance, 100 u (|t| + |h|) (cvRcheck3), so that the
 * roots agree with those its own root finding gives. */
#define SCAN_TTOL_ULPS 100.0
/* Illinois iterations: the bracket shrinks superlinearly, so this is a guard. */
#define SCAN_MAX_ITER 100

int mo_scan_alloc(mo_scan *s, int nr, int qmax) {
  memset(s, 0, sizeof *s);
  s->nr = nr;
  s->qmax = qmax;
  size_t r = (size_t)(nr > 0 ? nr : 1);
  s->g_lo = malloc(r * sizeof *s->g_lo);
  s->g_hi = malloc(r * sizeof *s->g_hi);
  s->changed = malloc(r * sizeof *s->changed);
  s->coef = malloc((size_t)(qmax + 1) * r * sizeof *s->coef);
  s->hit = malloc(r * sizeof *s->hit);
  if (!s->g_lo || !s->g_hi || !s->changed || !s->coef || !s->hit) {
    mo_scan_free(s);
    return MO_ENOMEM;
  }
  return MO_OK;
}

void mo_scan_free(mo_scan *s) {
  free(s->g_lo);
  free(s->g_hi);
  free(s->changed);
  free(s->coef);
  free(s->hit);
  memset(s, 0, sizeof *s);
}

void mo_scan_begin(mo_scan *s, const mo_model *m, mo_data *d, double t, const double *y) {
  mo_system_roots(m, d, y, s->g_lo);
  s->t_lo = t;
  s->on = 1;
  s->pending = 0;
  s->nhit = s->next = 0;
}

void mo_scan_off(mo_scan *s) {
  s->on = 0;
  s->pending = 0;
}

/* The functions whose sign differs between g_lo and g_hi (a zero counts as positive). */
static int list_changes(mo_scan *s) {
  s->nchanged = 0;
  for (int k = 0; k < s->nr; ++k)
    if ((s->g_lo[k] < 0.0) != (s->g_hi[k] < 0.0)) s->changed[s->nchanged++] = k;
  return s->nchanged;
}

/* coef[j][c] = D_j,i / j! for the component i of each changed function c. */
static int take_coefficients(mo_scan *s, const mo_model *m, double t_hi, int q, mo_scan_deriv_fn deriv, void *ctx) {
  double fact = 1.0;
  for (int j = 0; j <= q; ++j) {
    if (j > 0) fact *= (double)j;
    const double *D = deriv(ctx, t_hi, j);
    if (!D) return -1;
    double *row = s->coef + (size_t)j * (size_t)s->nr;
    for (int c = 0; c < s->nchanged; ++c) row[c] = D[m->root_dyn[s->changed[c]]] / fact;
  }
  return 0;
}

/* g_k at tau = t - t_hi on changed function c's polynomial (Horner). */
static double g_at(const mo_scan *s, const mo_model *m, mo_data *d, int c, int q, double tau) {
  double y = 0.0;
  for (int j = q; j >= 0; --j) y = y * tau + s->coef[(size_t)j * (size_t)s->nr + c];
  return mo_system_root_one(m, d, s->changed[c], y);
}

/* Illinois on [a, b] = [t_lo - t_hi, 0] with g(a) = ga, g(b) = gb of
 * opposite signs: the upper end of the final bracket (g there has gb's sign). */
static double illinois(const mo_scan *s, const mo_model *m, mo_data *d, int c, int q, double a, double ga,
                       double gb, double ttol) {
  double b = 0.0;
  int side = 0;
  for (int it = 0; it < SCAN_MAX_ITER && b - a > ttol; ++it) {
    double x = b - gb * (b - a) / (gb - ga);
    double lo = a + 0.5 * ttol, hi = b - 0.5 * ttol;
    if (!(x > lo)) x = lo;
    if (!(x < hi)) x = hi;
    double gx = g_at(s, m, d, c, q, x);
    if (gx == 0.0) return x;
    if ((gx < 0.0) == (gb < 0.0)) {
      b = x;
      gb = gx;
      if (side == -1) ga *= 0.5;
      side = -1;
    } else {
      a = x;
      ga = gx;
      if (side == +1) gb *= 0.5;
      side = +1;
    }
  }
  return b;
}

static int by_time(const void *pa, const void *pb) {
  const mo_scan_hit *a = pa, *b = pb;
  if (a->t != b->t) return a->t < b->t ? -1 : 1;
  return a->k - b->k;
}

int mo_scan_step(mo_scan *s, const mo_model *m, mo_data *d, double t_hi, double h, const double *y_hi, int q,
                 mo_scan_deriv_fn deriv, void *ctx) {
  s->nhit = s->next = 0;
  mo_system_roots(m, d, y_hi, s->g_hi);
  if (q > s->qmax) q = s->qmax;
  double t_lo = s->t_lo;
  if (list_changes(s) > 0) {
    if (take_coefficients(s, m, t_hi, q, deriv, ctx) != 0) return -1;
    double ttol = SCAN_TTOL_ULPS * DBL_EPSILON * (fabs(t_hi) + fabs(h));
    for (int c = 0; c < s->nchanged; ++c) {
      int k = s->changed[c];
      double tau = illinois(s, m, d, c, q, t_lo - t_hi, s->g_lo[k], s->g_hi[k], ttol);
      s->hit[s->nhit++] = (mo_scan_hit){t_hi + tau, k, s->g_lo[k] < 0.0 ? +1 : -1};
    }
    qsort(s->hit, (size_t)s->nhit, sizeof *s->hit, by_time);
    s->ttol = ttol;
  }
  s->t_end = t_hi;
  s->pending = 1;
  double *g = s->g_lo;
  s->g_lo = s->g_hi;
  s->g_hi = g;
  s->t_lo = t_hi;
  return s->nhit;
}

int mo_scan_peek(const mo_scan *s, double *t) {
  if (!s->pending) return -1;
  if (s->next >= s->nhit) {
    *t = s->t_end;
    return 0;
  }
  *t = s->hit[s->next].t;
  return 1;
}

int mo_scan_next(mo_scan *s, mo_data *d, double *t) {
  for (int i = 0; i < d->nroot_list; ++i) d->root_flags[d->root_list[i]] = 0;
  d->nroot_list = 0;
  if (!s->pending) return 0;
  if (s->next >= s->nhit) {
    s->pending = 0;
    *t = s->t_end;
    return 0;
  }
  double t0 = s->hit[s->next].t;
  while (s->next < s->nhit && s->hit[s->next].t <= t0 + s->ttol) {
    const mo_scan_hit *h = &s->hit[s->next++];
    d->root_flags[h->k] = h->dir;
    int j = d->nroot_list++; /* listed by function, as a full scan of the flags would find them */
    for (; j > 0 && d->root_list[j - 1] > h->k; --j) d->root_list[j] = d->root_list[j - 1];
    d->root_list[j] = h->k;
  }
  *t = s->hit[s->next - 1].t;
  return 1;
}
