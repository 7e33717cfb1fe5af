/*
 * test_scan.c: the branch-boundary roots located one function at a time
 * (engine/steppers/scan.h).
 *
 *  - analytic: on a step whose polynomial for one component is a known
 *    cubic through the root value at t*, the scan returns t* to CVODE's
 *    time tolerance 100 u (|t| + |h|) (the bracket's upper end, where g has
 *    its new sign); its direction is that of g;
 *  - two roots at different times in one step come back in time order,
 *    then the step's end; two at the same time come back together, flagged
 *    and listed in function order, and the flags are cleared after;
 *  - a step without a sign change reports nothing and moves the bracket on;
 *  - against CVODE: stepping configuration 4 (BDF, and Adams with its
 *    polynomials of degree up to 12) and a chain of 64 (BDF) through
 *    their first waveform segment from rest, once with the scan and once
 *    with CVODE's own root finding (the stepper's scan removed), meets the
 *    same roots (function, direction) in the same order, at times within
 *    twice CVODE's tolerance 100 u (|t| + |h|): both locate the zero of the
 *    same polynomial to that tolerance (the Illinois method on each).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <float.h>

#include "engine/data.h"
#include "engine/model.h"
#include "engine/steppers/scan.h"
#include "engine/steppers/stepper.h"
#include "engine/steppers/sunglue.h"
#include "engine/system.h"
#include "morpho/scene.h"
#include "testutil.h"
#include "testscene.h"


/* A synthetic step: every component constant at base[i], except those with
 * a cubic c0 + c1 tau + c2 tau^2 + c3 tau^3 (tau = t - t_hi). */
typedef struct poly {
  int n;
  double t_hi;
  double *base, *D;
  int ncub;
  int idx[4];
  double c[4][4];
} poly;

static const double *poly_deriv(void *ctx, double t, int j) {
  poly *p = ctx;
  (void)t;
  for (int i = 0; i < p->n; ++i) p->D[i] = j == 0 ? p->base[i] : 0.0;
  static const double fact[] = {1, 1, 2, 6};
  for (int q = 0; q < p->ncub; ++q) p->D[p->idx[q]] = j <= 3 ? p->c[q][j] * fact[j] : 0.0;
  return p->D;
}

static void poly_state(const poly *p, double tau, double *y) {
  for (int i = 0; i < p->n; ++i) y[i] = p->base[i];
  for (int q = 0; q < p->ncub; ++q) {
    const double *c = p->c[q];
    y[p->idx[q]] = c[0] + tau * (c[1] + tau * (c[2] + tau * c[3]));
  }
}

/* A cubic through v at tau = tr (in (-h, 0)) with slope sl there:
 * y = v + sl (tau - tr) + 0.3 sl (tau - tr)^3 / h^2, expanded in tau. */
static void cubic_through(poly *p, int q, int i, double v, double tr, double sl, double h) {
  p->idx[q] = i;
  double a = 0.3 * sl / (h * h);
  p->c[q][0] = v - sl * tr - a * tr * tr * tr;
  p->c[q][1] = sl + 3 * a * tr * tr;
  p->c[q][2] = -3 * a * tr;
  p->c[q][3] = a;
}

/* Scan the step (t_hi - h, t_hi] of p from its own start state: the roots found. */
static int scan_poly_step(mo_scan *s, const mo_model *m, mo_data *d, poly *p, double h, double *ylo, double *yhi) {
  poly_state(p, -h, ylo);
  poly_state(p, 0.0, yhi);
  mo_scan_begin(s, m, d, p->t_hi - h, ylo);
  return mo_scan_step(s, m, d, p->t_hi, h, yhi, 3, poly_deriv, p);
}

static void test_analytic(void) {
  mo_scene *sc = NULL;
  mo_model *m = NULL;
  mo_data *d = NULL;
  mo_error err;
  CHECK_OK(mo_scene_load(test_source("problems/fig4-metachrony.json"), &sc, &err), err);
  if (sc) CHECK_OK(mo_model_compile(sc, 1, &m, &err), err);
  if (m) CHECK_OK(mo_data_make(m, &d, &err), err);
  if (!d) goto out;
  CHECK(m->nroot >= 2 && m->root_dyn[0] != m->root_dyn[m->nroot - 1]);
  int n = m->ndyn;
  poly p = {n, 5.0, calloc((size_t)n, sizeof(double)), calloc((size_t)n, sizeof(double)), 0, {0}, {{0}}};
  double *ylo = calloc((size_t)n, sizeof *ylo), *yhi = calloc((size_t)n, sizeof *yhi);
  /* every component well away from all its root values */
  for (int i = 0; i < n; ++i) p.base[i] = -1.0;
  mo_scan s;
  CHECK(mo_scan_alloc(&s, m->nroot, 5) == MO_OK);
  double h = 1e-3, ttol = 100.0 * DBL_EPSILON * (fabs(p.t_hi) + h);

  /* one rising root of function 0 at tau = -0.37 */
  int k0 = 0, k1 = m->nroot - 1, i0 = m->root_dyn[k0], i1 = m->root_dyn[k1];
  p.ncub = 1;
  cubic_through(&p, 0, i0, m->root_v[k0], -0.37 * h, 2e-6, h);
  CHECK(scan_poly_step(&s, m, d, &p, h, ylo, yhi) >= 1);
  double t = 0.0;
  int found = 0;
  while (mo_scan_next(&s, d, &t)) {
    for (int j = 0; j < d->nroot_list; ++j)
      if (d->root_list[j] == k0) {
        found = 1;
        CHECK(fabs(t - (p.t_hi - 0.37 * h)) <= 2 * ttol);
        CHECK(t >= p.t_hi - 0.37 * h - ttol);
        CHECK(d->root_flags[k0] == +1);
      }
  }
  CHECK(found);
  CHECK(t == p.t_hi); /* then the step's end */
  CHECK(!mo_scan_next(&s, d, &t));

  /* a step without a change: nothing, and the bracket moves on */
  p.t_hi += h;
  p.ncub = 0;
  for (int i = 0; i < n; ++i) yhi[i] = i == i0 ? m->root_v[k0] + 1e-12 : -1.0;
  for (int i = 0; i < n; ++i) p.base[i] = yhi[i];
  CHECK(mo_scan_step(&s, m, d, p.t_hi, h, yhi, 3, poly_deriv, &p) == 0);
  CHECK(s.t_lo == p.t_hi);

  /* two falling roots at different times: in time order, then the end */
  mo_scan_begin(&s, m, d, p.t_hi, yhi);
  for (int i = 0; i < n; ++i) p.base[i] = -1.0;
  p.t_hi += h;
  p.ncub = 2;
  cubic_through(&p, 0, i0, m->root_v[k0], -0.2 * h, -3e-6, h);
  cubic_through(&p, 1, i1, m->root_v[k1], -0.8 * h, -1e-6, h);
  CHECK(scan_poly_step(&s, m, d, &p, h, ylo, yhi) >= 2);
  double last = -INFINITY;
  int seen0 = 0, seen1 = 0;
  while (mo_scan_next(&s, d, &t)) {
    CHECK(t > last);
    last = t;
    for (int j = 0; j < d->nroot_list; ++j) {
      int k = d->root_list[j];
      if (k == k0) {
        seen0 = 1;
        CHECK(fabs(t - (p.t_hi - 0.2 * h)) <= 2 * ttol && d->root_flags[k0] == -1);
        CHECK(seen1); /* the earlier root came first */
      }
      if (k == k1) {
        seen1 = 1;
        CHECK(fabs(t - (p.t_hi - 0.8 * h)) <= 2 * ttol && d->root_flags[k1] == -1);
      }
    }
  }
  CHECK(seen0 && seen1 && t == p.t_hi);

  /* two roots at one time: one return, both flagged, listed by function */
  p.t_hi += h;
  cubic_through(&p, 0, i0, m->root_v[k0], -0.5 * h, 1e-6, h);
  cubic_through(&p, 1, i1, m->root_v[k1], -0.5 * h, 1e-6, h);
  CHECK(scan_poly_step(&s, m, d, &p, h, ylo, yhi) >= 2);
  int together = 0;
  while (mo_scan_next(&s, d, &t)) {
    int has0 = 0, has1 = 0;
    for (int j = 0; j < d->nroot_list; ++j) {
      has0 |= d->root_list[j] == k0;
      has1 |= d->root_list[j] == k1;
      if (j > 0) CHECK(d->root_list[j - 1] < d->root_list[j]);
    }
    if (has0 && has1) together = 1;
  }
  CHECK(together);
  CHECK(d->root_flags[k0] == 0 && d->root_flags[k1] == 0 && d->nroot_list == 0); /* cleared after */

  mo_scan_free(&s);
  free(p.base);
  free(p.D);
  free(ylo);
  free(yhi);
out:
  mo_data_free(d);
  mo_model_free(m);
  mo_scene_free(sc);
}

/* The roots met by step() over the scene's first waveform segment, from
 * rest, with the scan (own_roots 0) or with CVODE's own root finding (the
 * stepper's scan removed before its first start). */
typedef struct rootseq {
  int n, cap;
  double *t;
  int *k, *dir;
  double hmax;
} rootseq;

static void seq_add(rootseq *q, double t, int k, int dir) {
  if (q->n == q->cap) {
    q->cap = q->cap ? 2 * q->cap : 256;
    q->t = realloc(q->t, (size_t)q->cap * sizeof *q->t);
    q->k = realloc(q->k, (size_t)q->cap * sizeof *q->k);
    q->dir = realloc(q->dir, (size_t)q->cap * sizeof *q->dir);
  }
  q->t[q->n] = t;
  q->k[q->n] = k;
  q->dir[q->n++] = dir;
}

static int roots_of(const char *name, const char *method, int own_roots, rootseq *q, mo_error *err) {
  mo_scene *sc = NULL;
  mo_model *m = NULL;
  mo_data *d = NULL;
  mo_stepper *s = NULL;
  memset(q, 0, sizeof *q);
  char quoted[64];
  snprintf(quoted, sizeof quoted, "\"%s\"", method);
  int st = mo_scene_load(test_source("problems/%s.json", name), &sc, err);
  if (st == MO_OK && !test_has_simulate(sc)) st = mo_scene_set(sc, "simulate", "{}", err);
  if (st == MO_OK) st = mo_scene_set(sc, "simulate.method", quoted, err);
  if (st == MO_OK) st = mo_model_compile(sc, 1, &m, err);
  if (st == MO_OK) st = mo_data_make(m, &d, err);
  if (st == MO_OK) st = mo_stepper_make(m, d, &s, err);
  if (st == MO_OK && own_roots) mo_sun_scan_free((mo_sun_stepper *)s);
  double *y = st == MO_OK ? malloc((size_t)m->ndyn * sizeof *y) : NULL;
  if (st == MO_OK && y) {
    double ta = m->corner[0], tb = m->ncorner > 1 ? m->corner[1] : m->period;
    mo_system_segment(m, d, ta, tb);
    for (int i = 0; i < m->ndyn; ++i) y[i] = m->act[m->dyn_act[i]].v0;
    d->roots_needed = 1;
    st = s->ops->start(s, ta, y, err);
    double t = ta;
    while (st == MO_OK && t < tb) {
      double tret;
      int root = 0;
      st = s->ops->step(s, tb, y, &tret, &root, err);
      if (st == MO_OK && tret - t > q->hmax) q->hmax = tret - t;
      t = tret;
      for (int k = 0; st == MO_OK && root && k < m->nroot; ++k)
        if (d->root_flags[k]) seq_add(q, tret, k, d->root_flags[k]);
    }
  }
  free(y);
  if (s) s->ops->free(s);
  mo_data_free(d);
  mo_model_free(m);
  mo_scene_free(sc);
  return st;
}

static void against_cvode(const char *name, const char *method) {
  mo_error err;
  rootseq a, b;
  CHECK_OK(roots_of(name, method, 0, &a, &err), err);
  CHECK_OK(roots_of(name, method, 1, &b, &err), err);
  /* both locate each root to CVODE's tolerance 100 u (|t| + |h|) on the same polynomial */
  double tol = 2.0 * 100.0 * DBL_EPSILON * (fabs(a.n ? a.t[a.n - 1] : 0.0) + a.hmax), worst = 0.0;
  printf("%s, %s: %d roots scanned, %d by CVODE's root finding\n", name, method, a.n, b.n);
  CHECK(a.n > 0 && a.n == b.n);
  for (int i = 0; i < a.n && i < b.n; ++i) {
    CHECK(a.k[i] == b.k[i] && a.dir[i] == b.dir[i]);
    CHECK(fabs(a.t[i] - b.t[i]) <= tol);
    if (fabs(a.t[i] - b.t[i]) > worst) worst = fabs(a.t[i] - b.t[i]);
  }
  printf("  largest difference %.3g s (tolerance %.3g s)\n", worst, tol);
  free(a.t), free(a.k), free(a.dir), free(b.t), free(b.k), free(b.dir);
}

int main(void) {
  TEST_INIT();
  test_analytic();
  against_cvode("fig3-config4", "cvode-bdf");
  against_cvode("fig3-config4", "cvode-adams");
  against_cvode("chain-64", "cvode-bdf");
  TEST_MAIN_END();
}
