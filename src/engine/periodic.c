/*
 * engine/periodic.c: the periodic steady state (methods in
 * engine/periodic.h).
 *
 * Units: the state u is the ODE state of engine/system.h (m^3, or kg at
 * level 3); residuals are dimensionless (volume change over the curve's
 * volume range).  Newton's matrix is solved densely (GSL LU with partial
 * pivoting, ndyn <= MO_SHOOT_DENSE_MAX); KINSOL's preconditioner uses the
 * stepper's linear-solver kind (engine/steppers/sunglue.h).  Every
 * SUNDIALS and GSL return value is checked.  Buffers are made once per
 * shooting or mixing run (engine/periodic.h), never per step or cycle.
 */
#include "engine/periodic.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_complex_math.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <kinsol/kinsol.h>
#include <sunlinsol/sunlinsol_spgmr.h>

#include "engine/steppers/method.h"
#include "engine/steppers/stepper.h"
#include "engine/steppers/sunglue.h"
#include "engine/system.h"

/* Newton-Krylov: Krylov subspace (GMRES restarts after it), Newton
 * iterations, the residual KINSOL stops at as a fraction of periodic_tol
 * (its norm is the scaled max norm, the periodic residual's), and the
 * largest Newton step in scaled units per sqrt(N) (KINSOL's default,
 * 1000 |u0|, would stop a start at rest). */
#define MO_NK_KRYLOV_DIM 50
#define MO_NK_MAX_ITERS 20
/* KINSOL stops when a scaled Newton step falls below this: no step that small moves the state measurably (the
 * residual test, MO_NK_FTOL_FRACTION x periodic_tol, is the one that converges) */
#define MO_NK_STEP_TOL 1e-12
#define MO_NK_FTOL_FRACTION 0.5
#define MO_NK_MAX_STEP 1e3

/* Auto's cost model in plain-cycle equivalents of wall time, measured on
 * the Fig. 4 array (cvode-bdf, 4 sensitivity columns without error
 * control: one evaluation costs about 2.5 plain cycles, under load): dense Newton from
 * the trajectory takes about MO_SHOOT_EXPECTED_EVALS evaluations plus the
 * partial cycle to the section and the recorded cycle, each evaluation
 * 1 + MO_SENS_COLUMN_COST x ndyn plain cycles. */
#define MO_SHOOT_EXPECTED_EVALS 5.0
#define MO_SENS_COLUMN_COST 0.4

const char *mo_periodic_used_name(int used) {
#define MO_USED_NAME(id, name) name,
  static const char *const names[] = {MO_PERIODIC_USED_LIST(MO_USED_NAME)};
#undef MO_USED_NAME
  return used >= 0 && used < MO_USED_COUNT ? names[used] : "?";
}

/* ---- cycling -------------------------------------------------------------------- */

/* The contraction rate of cycling, as measured: the ratio of successive
 * residuals, taken only while the earlier one is above periodic_tol (below
 * it the residual approaches the integrator's noise and the ratio means
 * nothing).  And the last rise of the residual to between periodic_tol
 * and MO_RISE_BAND x periodic_tol (engine/periodic.h): the distance
 * estimate assumes that the residual shrinks every cycle. */
typedef struct contraction {
  double prev; /* the last residual */
  double rho;  /* the last meaningful ratio (0: none yet) */
  int rho_at;  /* the residual (1, 2, ...) that rho is the ratio of */
  double rho_before; /* the ratio before rho, if it was the ratio of residual rho_at - 1 (else 0) */
  int n;       /* residuals seen */
  int rise_at; /* the residual (1, 2, ...) that last rose within MO_RISE_BAND x tol (0: none) */
  double rise_from, rise_to;
  int settle;  /* the first residuals kept out of the trend's history: the cycle after a tightening moves to the new map */
} contraction;

static contraction contraction_start(void) {
  contraction k = {INFINITY, 0.0, 0, 0.0, 0, 0, 0.0, 0.0, 0};
  return k;
}

/* Keep the residual r in the history, and note a rise to it from k->prev within the band. */
static void note_rise(mo_data *d, contraction *k, double r, double tol) {
  k->n++;
  if (k->n > k->settle) {
    d->stats.residuals[(k->n - k->settle - 1) % MO_RESIDUAL_HISTORY] = r;
    d->stats.nresiduals = k->n - k->settle;
  }
  if (isfinite(k->prev) && r > k->prev && r >= tol && r < MO_RISE_BAND * tol) {
    k->rise_at = k->n;
    k->rise_from = k->prev;
    k->rise_to = r;
  }
  d->stats.rise_from = k->rise_at ? k->rise_from : 0.0;
  d->stats.rise_to = k->rise_at ? k->rise_to : 0.0;
  d->stats.rise_ago = k->rise_at ? k->n - k->rise_at : 0;
}

/* Whether cycling has converged: the residual r of the last cycle is below
 * tol, and so is the distance to the periodic state it implies,
 * r rho / (1 - rho) (a small residual means little when rho is near 1: the
 * state then creeps).  Sets d->stats.converged and the estimate. */
static int cycling_converged(mo_data *d, contraction *k, double r, double tol) {
  note_rise(d, k, r, tol);
  if (isfinite(k->prev) && k->prev > tol && k->prev > 0.0) {
    k->rho_before = k->rho_at == k->n - 1 ? k->rho : 0.0;
    k->rho = r / k->prev;
    k->rho_at = k->n;
  }
  k->prev = r;
  double dist = k->rho < 1.0 ? r * k->rho / (1.0 - k->rho) : INFINITY;
  d->stats.periodic_distance = dist;
  d->stats.converged = r < tol && dist < tol;
  return d->stats.converged;
}

/* Whether a ratio is at most max (0: none). */
static int ratio_within(double rho, double max) { return rho > 0.0 && rho <= max; }

/* Whether to record the next cycle ahead of a converged one (engine/periodic.h): the residual r of the last cycle
 * and the one before are at or above tol, their ratio is at most MO_AHEAD_RHO_SINGLE or it and the ratio before are
 * at most MO_AHEAD_RHO_MAX, and at the last ratio the next residual and its distance estimate are below tol. */
static int converges_next(const contraction *k, double r, double tol) {
  if (!(r >= tol) || k->rho_at != k->n) return 0;
  int steady = ratio_within(k->rho, MO_AHEAD_RHO_MAX) && ratio_within(k->rho_before, MO_AHEAD_RHO_MAX);
  if (!steady && !ratio_within(k->rho, MO_AHEAD_RHO_SINGLE)) return 0;
  double next = k->rho * r;
  return next < tol && next * k->rho / (1.0 - k->rho) < tol;
}

static void note(mo_data *d, const char *fmt, const char *what);
static int recoverable(int st);

/* ---- the trend of an unconverged run ------------------------------------------ */

const char *mo_trend_name(int kind) {
#define MO_TREND_NAME(id, name) name,
  static const char *const names[] = {MO_TREND_LIST(MO_TREND_NAME)};
#undef MO_TREND_NAME
  return kind >= 0 && kind < MO_TREND_COUNT ? names[kind] : "?";
}

/* The window's residuals, oldest first, into w; their number. */
static int trend_window(const mo_stats *s, double *w) {
  int n = s->nresiduals < MO_RESIDUAL_HISTORY ? s->nresiduals : MO_RESIDUAL_HISTORY;
  for (int j = 0; j < n; ++j) w[j] = s->residuals[(s->nresiduals - n + j) % MO_RESIDUAL_HISTORY];
  return n;
}

/* The least-squares line of log w against the cycle: its slope (the contraction per cycle is its exponential) and
 * the slope's standard error from the scatter about the line. */
static void fit_log(const double *w, int n, double *slope, double *se) {
  double xm = 0.5 * (n - 1), ym = 0.0, sxx = 0.0, sxy = 0.0, ss = 0.0;
  for (int j = 0; j < n; ++j) ym += log(w[j]) / n;
  for (int j = 0; j < n; ++j) {
    sxx += (j - xm) * (j - xm);
    sxy += (j - xm) * (log(w[j]) - ym);
  }
  *slope = sxy / sxx;
  for (int j = 0; j < n; ++j) {
    double e = log(w[j]) - ym - *slope * (j - xm);
    ss += e * e;
  }
  *se = sqrt(ss / (n - 2) / sxx);
}

static int rises_in(const double *w, int n) {
  int rises = 0;
  for (int j = 1; j < n; ++j) rises += w[j] > w[j - 1];
  return rises;
}

static void window_range(mo_trend *t, const double *w, int n) {
  double logsum = 0.0;
  t->lo = t->hi = w[n - 1];
  for (int j = 0; j < n; ++j) {
    t->lo = fmin(t->lo, w[j]);
    t->hi = fmax(t->hi, w[j]);
    logsum += log(w[j]);
  }
  t->level = exp(logsum / n);
}

mo_trend mo_periodic_trend(const mo_stats *s, double tol) {
  mo_trend t = {.kind = MO_TREND_NONE, .rate = NAN, .last = NAN, .lo = NAN, .hi = NAN, .level = NAN};
  const double *w = t.window;
  int n = t.n = trend_window(s, t.window);
  if (n < MO_TREND_MIN_RESIDUALS) return t;
  for (int j = 0; j < n; ++j)
    if (!(w[j] > 0.0) || !isfinite(w[j])) return t; /* a zero or failed residual: no trend to read */
  window_range(&t, w, n);
  t.last = w[n - 1];
  double slope, se;
  fit_log(w, n, &slope, &se);
  t.rate = exp(slope);
  int falls = slope + MO_TREND_SIGNIFICANCE * se < 0.0; /* a fall that the scatter does not explain */
  if (t.last >= MO_TREND_CHANGING_RESIDUAL) {
    t.kind = MO_TREND_CHANGING;
  } else if (t.rate >= MO_TREND_STALL_RATE || !falls || 2 * rises_in(w, n) > n - 1) {
    t.kind = MO_TREND_STALLED;
  } else {
    t.kind = MO_TREND_SHRINKING;
    double target = tol * fmin(1.0, (1.0 - t.rate) / t.rate); /* cycling_converged: residual and distance below tol */
    t.more_cycles = t.last < target ? 1 : (int)ceil(log(target / t.last) / log(t.rate));
  }
  return t;
}

/* ---- subharmonics -------------------------------------------------------------- */

/* The ring of cycle-start states (d->v_hist) of one run of cycles. */
typedef struct subharm {
  int n;      /* cycle starts stored */
  int k_seen; /* the k found at the last cycle end (0: none) */
} subharm;

/* Largest |v_end - v_then| / volume range over the actuators. */
static double distance_to(const mo_model *m, const double *v_end, const double *v_then) {
  double res = 0.0;
  for (int i = 0; i < m->nact; ++i) {
    double e = fabs(v_end[i] - v_then[i]) / m->act[i].vscale;
    if (e > res) res = e;
  }
  return res;
}

int mo_subharmonic_order(const mo_model *m, const double *hist, int n, const double *v_end, double residual, double *rk) {
  size_t na = (size_t)m->nact;
  double tol = m->set.periodic_tol;
  *rk = INFINITY;
  if (!(residual > MO_SUBHARMONIC_GAP * tol)) return 0;
  for (int j = 2; j <= MO_SUBHARMONIC_MAX && j <= n; ++j) {
    *rk = distance_to(m, v_end, hist + (size_t)((n - j) % MO_SUBHARMONIC_MAX) * na);
    if (*rk < tol) return j;
  }
  return 0;
}

/* After a cycle: store its start, and whether the state has repeated every
 * k periods but not every one at this and the last cycle end (the smallest
 * such k).  Sets d->stats.subharmonic when found. */
static int subharmonic_found(mo_cycle *r, subharm *h) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  size_t na = (size_t)m->nact;
  memcpy(d->v_hist + (size_t)(h->n % MO_SUBHARMONIC_MAX) * na, d->v_cycle, na * sizeof *d->v_cycle);
  h->n++;
  double rk;
  int k = mo_subharmonic_order(m, d->v_hist, h->n, d->v_cycle + na, d->stats.residual, &rk);
  int found = k && k == h->k_seen;
  h->k_seen = k;
  if (found) {
    d->stats.subharmonic = k;
    d->stats.subharmonic_residual = rk;
  }
  return found;
}

int mo_trend_at_floor(const mo_trend *t, double tol) {
  return t->kind == MO_TREND_STALLED && t->hi < MO_AUTO_ASYMPTOTIC && t->level >= MO_AUTO_FLOOR_MARGIN * tol;
}

/* Whether auto may tighten the tolerances once more (engine/periodic.h). */
static int may_tighten(const mo_cycle *r) {
  const mo_model *m = r->m;
  const mo_data *d = r->d;
  if (m->set.periodic != MO_PERIODIC_AUTO || !m->set.periodic_tighten || m->ndyn == 0 || !mo_method_adaptive(m->set.method))
    return 0;
  return d->stats.tightenings < MO_AUTO_TIGHTEN_MAX && mo_data_rtol(d) * MO_AUTO_TIGHTEN >= MO_AUTO_RTOL_MIN;
}

/* Tighten an adaptive method's tolerances by MO_AUTO_TIGHTEN, noting why, and restart at the next cycle with the
 * state kept; the contraction is measured afresh (into *k). */
static void tighten(mo_cycle *r, contraction *k, const char *why) {
  mo_data *d = r->d;
  char what[224];
  snprintf(what, sizeof what, "%s at rtol %g: went on at rtol %g", why, mo_data_rtol(d), mo_data_rtol(d) * MO_AUTO_TIGHTEN);
  note(d, "%s", what);
  d->tol_scale *= MO_AUTO_TIGHTEN;
  d->stats.tightenings++;
  r->retol = 1;
  *k = contraction_start();
  k->settle = 1;
  d->stats.nresiduals = 0;
}

/* Whether auto may tighten and its last residuals (their trend into *t) stall at a floor against the residual need
 * that its convergence test asks for (engine/periodic.h, mo_trend_at_floor). */
static int stalled_at_floor(const mo_cycle *r, double need, mo_trend *t) {
  if (!may_tighten(r) || r->d->stats.nresiduals < MO_RESIDUAL_HISTORY) return 0;
  *t = mo_periodic_trend(&r->d->stats, need);
  return mo_trend_at_floor(t, need);
}

/* Auto's cycling at a floor (engine/periodic.h): tighten; 1 if it did. */
static int tighten_at_floor(mo_cycle *r, contraction *k) {
  const mo_model *m = r->m;
  mo_trend t;
  if (!stalled_at_floor(r, m->set.periodic_tol, &t)) return 0;
  char why[160];
  snprintf(why, sizeof why, "cycling stalled between %.3g and %.3g (periodic_tol %.3g)", t.lo, t.hi, m->set.periodic_tol);
  tighten(r, k, why);
  return 1;
}

/* Auto's answer to a converged recorded cycle that grew a perturbation past MO_GROWTH_EFOLDS_MAX without twins
 * (engine/periodic.h): tighten and cycle on; 1 if it did. */
static int tighten_for_growth(mo_cycle *r, contraction *k) {
  const mo_growth *g = &r->d->growth;
  if (!g->computed || !(g->efolds > (double)MO_GROWTH_EFOLDS_MAX) || g->twin_a >= 0 || !may_tighten(r)) return 0;
  char why[160];
  snprintf(why, sizeof why, "the recorded cycle grew a perturbation by e^%.3g (unstable-growth)", g->efolds);
  tighten(r, k, why);
  return 1;
}

/* Whether the next cycle is recorded after the last one, whose residual is r: it converged, or it is predicted to
 * (converges_next). */
static int record_next(const contraction *k, int converged, double r, double tol) {
  return converged || converges_next(k, r, tol);
}

/* Cycles from the current state (cycle index *c on) until a recorded cycle
 * converges: one is recorded after a converged cycle, or ahead of one
 * (engine/periodic.h); the last allowed cycle is recorded anyway.  record:
 * record the first of them (the cycle before converged, or is predicted
 * to).  r->fresh applies to the first of them (a state set by shooting). */
static int cycle_from(mo_cycle *r, int *c, int record, contraction *k) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  subharm h = {0, 0};
  for (; *c < m->set.max_cycles; ++*c) {
    int last = *c == m->set.max_cycles - 1 || d->stats.subharmonic > 1;
    r->record = record || last;
    d->stats.recorded_cycles += r->record;
    d->stats.recorded_ahead = record && !d->stats.converged; /* recorded although the cycle before did not converge */
    int st = mo_cycle_run(r, *c);
    r->fresh = r->retol = 0;
    if (st != MO_OK) return st;
    int converged = cycling_converged(d, k, d->stats.residual, m->set.periodic_tol);
    if (r->record && converged && !last && tighten_for_growth(r, k)) {
      record = 0;
      continue;
    }
    if (r->record && (converged || last)) {
      ++*c;
      return MO_OK;
    }
    record = record_next(k, converged, d->stats.residual, m->set.periodic_tol);
    if (!converged && !subharmonic_found(r, &h) && tighten_at_floor(r, k)) record = 0; /* a prediction at the old tolerances */
  }
  return MO_OK;
}

/* ---- Anderson mixing (engine/periodic.h) ----------------------------------------- */

/* The mixing's buffers: type, name, length (n states, na actuators, q = MO_ANDERSON_DEPTH). */
#define ANDERSON_BUFFERS(X)                                                                          \
  X(double, w, n)      /* weights of the least squares: 1 / each state's scale */                    \
  X(double, u, n)      /* the start state of the cycle being run */                                  \
  X(double, f, n)      /* its residual Phi(u) - u */                                                 \
  X(double, g, n)      /* its end state Phi(u) */                                                    \
  X(double, f_prev, n) /* the same of the cycle before */                                            \
  X(double, g_prev, n)                                                                               \
  X(double, next, n)   /* the mixed start of the next cycle */                                       \
  X(int, b_end, na)    /* the branches at the last cycle's end (where a failed mixed cycle goes back to) */ \
  X(double, dF, n * q) /* columns j = 0 .. k-1 of the differences of f (weighted) and of g, n apart */ \
  X(double, dG, n * q)                                                                               \
  X(double, Q, n * q)  /* their QR */                                                                \
  X(double, R, q * q)                                                                                \
  X(double, gamma, q)                                                                                \
  X(double, QU, n * q) /* the QR of the weighted differences of the starts, dU = W dG - dF */          \
  X(double, RU, q * q)                                                                               \
  X(double, B, q * q)  /* QU' dF */

/* The mixing's state: the differences of the last cycle maps. */
typedef struct anderson {
  int n, depth;    /* states; columns kept at most */
  int k;           /* columns held, the newest last */
  int have_prev;   /* f_prev and g_prev hold a cycle */
  int mixed;       /* the cycle being run started from a mixed state */
  double rho;      /* the distance estimate's contraction: cycling's when mixing began, or a larger Ritz value */
  gsl_matrix *H;   /* I + QU' dF RU^-1, of which the Ritz values (q x q, a k x k view used) */
  gsl_vector_complex *eval;
  gsl_eigen_nonsymm_workspace *ws[MO_ANDERSON_DEPTH]; /* for k = 1 .. q */
#define ANDERSON_FIELD(type, name, len) type *name;
  ANDERSON_BUFFERS(ANDERSON_FIELD)
#undef ANDERSON_FIELD
} anderson;

static void anderson_free(anderson *a) {
#define ANDERSON_FREE(type, name, len) free(a->name);
  ANDERSON_BUFFERS(ANDERSON_FREE)
#undef ANDERSON_FREE
  if (a->H) gsl_matrix_free(a->H);
  if (a->eval) gsl_vector_complex_free(a->eval);
  for (int k = 0; k < MO_ANDERSON_DEPTH; ++k)
    if (a->ws[k]) gsl_eigen_nonsymm_free(a->ws[k]);
}

/* Each state's scale: its actuator's volume range (level 3, a gas mass: the mass at the start). */
static void anderson_weights(anderson *a, const mo_model *m, const double *y) {
  for (int i = 0; i < a->n; ++i) {
    double scale = m->set.model_level >= 3 ? fabs(y[i]) : m->act[m->dyn_act[i]].vscale;
    a->w[i] = scale > 0.0 ? 1.0 / scale : 1.0;
  }
}

static int anderson_make(anderson *a, mo_cycle *r, double rho) {
  memset(a, 0, sizeof *a);
  const mo_model *m = r->m;
  size_t n = (size_t)m->ndyn, na = (size_t)(m->nact > 0 ? m->nact : 1), q = MO_ANDERSON_DEPTH;
  a->n = m->ndyn;
  a->depth = MO_ANDERSON_DEPTH;
  int bad = 0;
#define ANDERSON_MAKE(type, name, len) bad |= !(a->name = malloc((len) * sizeof(type)));
  ANDERSON_BUFFERS(ANDERSON_MAKE)
#undef ANDERSON_MAKE
  bad |= !(a->H = gsl_matrix_alloc(q, q)) || !(a->eval = gsl_vector_complex_alloc(q));
  for (size_t k = 0; k < q; ++k) bad |= !(a->ws[k] = gsl_eigen_nonsymm_alloc(k + 1));
  if (bad) {
    anderson_free(a);
    return mo_fail(r->err, MO_ENOMEM, "out of memory for Anderson mixing (%d states)", m->ndyn);
  }
  anderson_weights(a, m, r->d->y);
  a->rho = rho;
  return MO_OK;
}

/* Forget the differences: the map changed (a tightening), or the last mixed step did not help. */
static void anderson_reset(anderson *a) {
  a->k = 0;
  a->have_prev = 0;
}

/* Keep the differences of the last two cycle maps (the oldest column dropped when full). */
static void push_differences(anderson *a) {
  size_t n = (size_t)a->n;
  if (a->have_prev) {
    if (a->k == a->depth) {
      memmove(a->dF, a->dF + n, (size_t)(a->k - 1) * n * sizeof *a->dF);
      memmove(a->dG, a->dG + n, (size_t)(a->k - 1) * n * sizeof *a->dG);
      a->k--;
    }
    double *df = a->dF + (size_t)a->k * n, *dg = a->dG + (size_t)a->k * n;
    for (size_t i = 0; i < n; ++i) {
      df[i] = a->w[i] * (a->f[i] - a->f_prev[i]);
      dg[i] = a->g[i] - a->g_prev[i];
    }
    a->k++;
  }
  memcpy(a->f_prev, a->f, n * sizeof *a->f);
  memcpy(a->g_prev, a->g, n * sizeof *a->g);
  a->have_prev = 1;
}

static double dot(const double *x, const double *y, int n) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += x[i] * y[i];
  return s;
}

/* Drop column j of the differences. */
static void drop_column(anderson *a, int j) {
  size_t n = (size_t)a->n;
  memmove(a->dF + (size_t)j * n, a->dF + (size_t)(j + 1) * n, (size_t)(a->k - j - 1) * n * sizeof *a->dF);
  memmove(a->dG + (size_t)j * n, a->dG + (size_t)(j + 1) * n, (size_t)(a->k - j - 1) * n * sizeof *a->dG);
  a->k--;
}

/* Orthonormalise the k columns of Q (n apart) in place by modified
 * Gram-Schmidt, their coefficients into R (row stride ldr).  Returns the
 * first column within MO_ANDERSON_DEPENDENT (relative) of the span of those
 * before it, or k. */
static int gram_schmidt(double *Q, double *R, int ldr, int n, int k) {
  for (int j = 0; j < k; ++j) {
    double *q = Q + (size_t)j * (size_t)n;
    double norm0 = sqrt(dot(q, q, n));
    for (int i = 0; i < j; ++i) {
      const double *qi = Q + (size_t)i * (size_t)n;
      double rij = dot(qi, q, n);
      R[i * ldr + j] = rij;
      for (int l = 0; l < n; ++l) q[l] -= rij * qi[l];
    }
    double rjj = sqrt(dot(q, q, n));
    if (!(rjj > MO_ANDERSON_DEPENDENT * norm0)) return j;
    R[j * ldr + j] = rjj;
    for (int l = 0; l < n; ++l) q[l] /= rjj;
  }
  return k;
}

/* QR of the weighted differences of f into Q, R, a dependent one dropped
 * (and the factorisation redone).  Returns the columns kept. */
static int factor_differences(anderson *a) {
  for (;;) {
    memcpy(a->Q, a->dF, (size_t)a->k * (size_t)a->n * sizeof *a->Q);
    int j = gram_schmidt(a->Q, a->R, a->depth, a->n, a->k);
    if (j == a->k) return a->k;
    drop_column(a, j);
  }
}

/* The mixed start of the next cycle into y: g - dG gamma, gamma minimising |w f - dF gamma|. */
static void mixed_state(anderson *a, double *y) {
  int n = a->n, k = factor_differences(a);
  for (int j = k - 1; j >= 0; --j) { /* R gamma = Q' (w f), back substitution */
    const double *q = a->Q + (size_t)j * (size_t)n;
    double s = 0.0;
    for (int l = 0; l < n; ++l) s += q[l] * a->w[l] * a->f[l];
    for (int i = j + 1; i < k; ++i) s -= a->R[j * a->depth + i] * a->gamma[i];
    a->gamma[j] = s / a->R[j * a->depth + j];
  }
  memcpy(y, a->g, (size_t)n * sizeof *y);
  for (int j = 0; j < k; ++j) {
    const double *dg = a->dG + (size_t)j * (size_t)n;
    for (int l = 0; l < n; ++l) y[l] -= a->gamma[j] * dg[l];
  }
}

/* QR of the weighted differences of the starts, dU = W dG - dF (the k
 * columns the mix kept), into QU, RU; 0 if one is dependent. */
static int factor_starts(anderson *a) {
  size_t n = (size_t)a->n;
  for (size_t l = 0; l < (size_t)a->k * n; ++l) a->QU[l] = a->w[l % n] * a->dG[l] - a->dF[l];
  return gram_schmidt(a->QU, a->RU, a->depth, a->n, a->k) == a->k;
}

/* The largest modulus among the Ritz values of the cycle map on the span of
 * the differences: the eigenvalues of H = I + QU' dF RU^-1 (dF ~ (M - I) dU,
 * so H is M projected on that span).  0 if they cannot be had. */
static double ritz_largest(anderson *a) {
  int n = a->n, k = a->k, q = a->depth;
  if (!factor_starts(a)) return 0.0;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) a->B[i * q + j] = dot(a->QU + (size_t)i * (size_t)n, a->dF + (size_t)j * (size_t)n, n);
  for (int i = 0; i < k; ++i) /* row i of B RU^-1: x RU = B_i, forward over the columns */
    for (int j = 0; j < k; ++j) {
      double x = a->B[i * q + j];
      for (int l = 0; l < j; ++l) x -= gsl_matrix_get(a->H, (size_t)i, (size_t)l) * a->RU[l * q + j];
      gsl_matrix_set(a->H, (size_t)i, (size_t)j, x / a->RU[j * q + j]);
    }
  gsl_matrix_view h = gsl_matrix_submatrix(a->H, 0, 0, (size_t)k, (size_t)k);
  for (int i = 0; i < k; ++i) gsl_matrix_set(&h.matrix, (size_t)i, (size_t)i, gsl_matrix_get(&h.matrix, (size_t)i, (size_t)i) + 1.0);
  gsl_vector_complex_view ev = gsl_vector_complex_subvector(a->eval, 0, (size_t)k);
  if (gsl_eigen_nonsymm(&h.matrix, &ev.vector, a->ws[k - 1]) != GSL_SUCCESS) return 0.0;
  double top = 0.0;
  for (int j = 0; j < k; ++j) top = fmax(top, gsl_complex_abs(gsl_vector_complex_get(&ev.vector, (size_t)j)));
  return top;
}

/* Raise the distance estimate's contraction to the largest Ritz value below 1 (engine/periodic.h). */
static void note_slowest(anderson *a) {
  double top = ritz_largest(a);
  if (top < 1.0 && top > a->rho) a->rho = top;
}

/* After a cycle from a->u, whose end state is d->y and residual res: its
 * differences kept (all forgotten first when the residual rose, by more than
 * MO_ANDERSON_RISE: the mixed step did not help) and the mixed start of the
 * next cycle computed into a->next.  Returns the distance that the mixing
 * predicts from the cycle's end to the periodic state, max_i w_i |next_i -
 * end_i| (0: no differences yet, the next start is the end). */
static double mix(mo_data *d, anderson *a, double res, int rose, double tol) {
  memcpy(a->g, d->y, (size_t)a->n * sizeof *a->g);
  memcpy(a->b_end, d->branch, (size_t)d->nact * sizeof *a->b_end);
  for (int i = 0; i < a->n; ++i) a->f[i] = a->g[i] - a->u[i];
  if (rose) {
    anderson_reset(a);
    d->stats.anderson_resets++;
  }
  push_differences(a);
  if (a->k == 0) {
    memcpy(a->next, a->g, (size_t)a->n * sizeof *a->next);
    return 0.0;
  }
  mixed_state(a, a->next);
  if (a->k >= MO_ANDERSON_RITZ_MIN_K && res >= MO_ANDERSON_RITZ_ABOVE * tol) note_slowest(a);
  double dist = 0.0;
  for (int i = 0; i < a->n; ++i) dist = fmax(dist, a->w[i] * fabs(a->next[i] - a->g[i]));
  return dist;
}

/* Whether a mixed cycle converged: its residual r below tol, and so the
 * distance to the periodic state, the larger of the mixing's prediction
 * (step) and r rho / (1 - rho) at cycling's contraction when mixing began
 * (the mixing's own ratios say nothing of the slowest mode's share). */
static int mixed_converged(mo_data *d, contraction *k, const anderson *a, double r, double step, double tol) {
  note_rise(d, k, r, tol);
  k->prev = r;
  double dist = fmax(step, r * a->rho / (1.0 - a->rho));
  d->stats.anderson_rho = a->rho;
  d->stats.periodic_distance = dist;
  d->stats.converged = r < tol && dist < tol;
  return d->stats.converged;
}

/* Auto's mixing at a floor: tighten when the residuals stall at or above MO_AUTO_FLOOR_MARGIN times the residual
 * that the distance test asks for, tol (1 - rho) / rho (periodic.h); 1 if it did. */
static int mixed_floor(mo_cycle *r, contraction *k, const anderson *a) {
  double tol = r->m->set.periodic_tol, need = tol * fmin(1.0, (1.0 - a->rho) / a->rho);
  mo_trend t;
  if (!stalled_at_floor(r, need, &t) || !(t.hi < MO_ANDERSON_FLOOR_MAX * tol)) return 0;
  char why[200];
  snprintf(why, sizeof why, "mixed cycling stalled between %.3g and %.3g (its distance test needs %.3g)", t.lo, t.hi, need);
  tighten(r, k, why);
  return 1;
}

/* Start the next cycle from the mixed state. */
static void start_mixed(mo_cycle *r, anderson *a) {
  a->mixed = a->k > 0;
  if (!a->mixed) return; /* a plain cycle: the state runs on */
  memcpy(r->d->y, a->next, (size_t)a->n * sizeof *a->next);
  r->fresh = 1; /* a state set from outside: the integrator restarts at the next cycle's start */
  r->d->stats.anderson_iters++;
}

/* A cycle from a mixed state failed (the mix extrapolates, and may leave the
 * states the method can integrate from): cycle on, unmixed, from the last
 * cycle's end, and say so. */
static int unmixed_from(mo_cycle *r, int *c, contraction *k, anderson *a) {
  mo_data *d = r->d;
  note(d, "Anderson mixing: %s; cycling on from the last cycle's end", r->err->msg);
  memcpy(d->y, a->g, (size_t)a->n * sizeof *a->g);
  memcpy(d->branch, a->b_end, (size_t)d->nact * sizeof *a->b_end);
  anderson_free(a);
  r->fresh = 1;
  return cycle_from(r, c, 0, k);
}

/* Cycles from cycle *c on with Anderson mixing, until a recorded cycle converges (as cycle_from: one is recorded
 * after a converged cycle, which runs on from its end unmixed; the last allowed cycle is recorded anyway).  rho:
 * cycling's contraction when mixing begins (below 1). */
static int anderson_from(mo_cycle *r, int *c, contraction *k, double rho) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  anderson a;
  int st = anderson_make(&a, r, rho);
  if (st != MO_OK) return st;
  d->stats.periodic_used = MO_USED_ANDERSON;
  double tol = m->set.periodic_tol;
  int record = 0;
  for (; *c < m->set.max_cycles; ++*c) {
    int last = *c == m->set.max_cycles - 1;
    r->record = record || last;
    d->stats.recorded_cycles += r->record;
    memcpy(a.u, d->y, (size_t)a.n * sizeof *a.u);
    st = mo_cycle_run(r, *c);
    r->fresh = r->retol = 0;
    if (st != MO_OK && a.mixed && recoverable(st)) return unmixed_from(r, c, k, &a);
    if (st != MO_OK) break;
    a.mixed = 0;
    double res = d->stats.residual, step = mix(d, &a, res, res > MO_ANDERSON_RISE * k->prev, tol);
    int converged = mixed_converged(d, k, &a, res, step, tol);
    if (r->record && converged && !last && tighten_for_growth(r, k)) {
      anderson_reset(&a);
      record = 0;
      continue;
    }
    if (r->record && (converged || last)) {
      ++*c;
      break;
    }
    record = converged;
    if (converged) continue; /* the recorded cycle runs on from this one's end */
    if (mixed_floor(r, k, &a)) {
      anderson_reset(&a);
      continue;
    }
    start_mixed(r, &a);
  }
  anderson_free(&a);
  return st;
}

/* ---- shooting: the shared parts ---------------------------------------------------- */

typedef struct shoot {
  mo_cycle *r;
  int n;            /* ndyn */
  int c;            /* every evaluation runs from c T + corner[k0] */
  int k0;           /* the section: the corner after the longest hold */
  int *b0;          /* branches at the section */
  double *yz;       /* the state where an evaluation passes phase 0, and its branches */
  int *bz;
  double *best_yz;  /* the same for the best evaluation */
  int *best_bz;
  double *u;        /* trial state */
  double *phi;      /* Phi(u) */
  double *best_u;   /* best evaluated state, its Phi and residual */
  double *best_phi;
  int *best_b;      /* branches at the end of the best evaluation */
  double best_res;
  double *M;        /* monodromy, column-major (dense Newton) */
  double *A, *step; /* Newton matrix (row-major) and step */
  gsl_permutation *perm; /* its LU pivots */
  double *seed;     /* identity (dense Newton) */
  int evals;        /* evaluations of Phi */
} shoot;

static void shoot_free(shoot *s) {
  free(s->b0);
  free(s->yz);
  free(s->bz);
  free(s->best_yz);
  free(s->best_bz);
  free(s->u);
  free(s->phi);
  free(s->best_u);
  free(s->best_phi);
  free(s->best_b);
  free(s->M);
  free(s->A);
  free(s->step);
  free(s->seed);
  if (s->perm) gsl_permutation_free(s->perm);
}

static int shoot_make(shoot *s, mo_cycle *r, int c, int k0, int dense) {
  memset(s, 0, sizeof *s);
  const mo_model *m = r->m;
  size_t n = (size_t)(m->ndyn > 0 ? m->ndyn : 1), na = (size_t)(m->nact > 0 ? m->nact : 1);
  s->r = r;
  s->n = m->ndyn;
  s->c = c;
  s->k0 = k0;
  s->b0 = malloc(na * sizeof *s->b0);
  s->yz = malloc(n * sizeof *s->yz);
  s->best_yz = malloc(n * sizeof *s->best_yz);
  s->bz = malloc(na * sizeof *s->bz);
  s->best_bz = malloc(na * sizeof *s->best_bz);
  s->best_b = malloc(na * sizeof *s->best_b);
  s->u = malloc(n * sizeof *s->u);
  s->phi = malloc(n * sizeof *s->phi);
  s->best_u = malloc(n * sizeof *s->best_u);
  s->best_phi = malloc(n * sizeof *s->best_phi);
  int bad = !s->b0 || !s->best_b || !s->u || !s->phi || !s->best_u || !s->best_phi || !s->yz || !s->best_yz ||
            !s->bz || !s->best_bz;
  if (dense && !bad) {
    s->M = malloc(n * n * sizeof *s->M);
    s->A = malloc(n * n * sizeof *s->A);
    s->step = malloc(n * sizeof *s->step);
    s->seed = calloc(n * n, sizeof *s->seed);
    s->perm = gsl_permutation_alloc(n);
    bad = !s->M || !s->A || !s->step || !s->seed || !s->perm;
    for (size_t i = 0; !bad && i < n; ++i) s->seed[i * n + i] = 1.0;
  }
  if (bad) {
    shoot_free(s);
    return mo_fail(r->err, MO_ENOMEM, "out of memory for shooting (%d states)", m->ndyn);
  }
  memcpy(s->b0, r->d->branch, (size_t)m->nact * sizeof *s->b0);
  memcpy(s->u, r->d->y, (size_t)m->ndyn * sizeof *s->u);
  s->best_res = INFINITY;
  return MO_OK;
}

/* A failure of an evaluation that a Newton trial may cause (the trial
 * state is far off), as opposed to one that ends the run. */
static int recoverable(int st) { return st == MO_EDIVERGED || st == MO_EWORK || st == MO_ESOLVER || st == MO_ENOSTATE; }

/* Phi(u) into s->phi (and M when sens), residual into d->stats. */
static int evaluate(shoot *s, const double *u, int sens) {
  mo_cycle *r = s->r;
  mo_data *d = r->d;
  const mo_model *m = r->m;
  memcpy(d->y, u, (size_t)s->n * sizeof *u);
  memcpy(d->branch, s->b0, (size_t)m->nact * sizeof *s->b0);
  int st = MO_OK;
  if (sens) st = d->stepper->ops->sens_seed(d->stepper, s->n, s->seed, r->err);
  r->record = 0;
  r->fresh = 1;
  if (st == MO_OK) st = mo_cycle_map(r, s->c, s->k0, s->yz, s->bz);
  s->evals++;
  if (st == MO_OK && sens) st = d->stepper->ops->sens_get(d->stepper, s->M, r->err);
  if (st != MO_OK) return st;
  memcpy(s->phi, d->y, (size_t)s->n * sizeof *s->phi);
  if (d->stats.residual < s->best_res) {
    s->best_res = d->stats.residual;
    memcpy(s->best_u, u, (size_t)s->n * sizeof *u);
    memcpy(s->best_phi, s->phi, (size_t)s->n * sizeof *s->phi);
    memcpy(s->best_b, d->branch, (size_t)m->nact * sizeof *s->best_b);
    memcpy(s->best_yz, s->yz, (size_t)s->n * sizeof *s->yz);
    memcpy(s->best_bz, s->bz, (size_t)m->nact * sizeof *s->bz);
  }
  return MO_OK;
}

/* Leave the data at phase 0 of the best evaluation (a state on its
 * trajectory), for the recorded cycle or for cycling on. */
static void restore_best(shoot *s) {
  mo_data *d = s->r->d;
  if (!isfinite(s->best_res)) return;
  memcpy(d->y, s->best_yz, (size_t)s->n * sizeof *d->y);
  memcpy(d->branch, s->best_bz, (size_t)s->r->m->nact * sizeof *d->branch);
}

/* Why shooting gave up, into d->periodic_note (fmt has one %s: what). */
static void note(mo_data *d, const char *fmt, const char *what) {
  char w[160];
  snprintf(w, sizeof w, "%.159s", what);
  size_t n = strlen(d->periodic_note);
  if (n > 0 && n + 2 < sizeof d->periodic_note) {
    memcpy(d->periodic_note + n, "; ", 3);
    n += 2;
  }
  snprintf(d->periodic_note + n, sizeof d->periodic_note - n, fmt, w);
}

/* ---- dense Newton with the monodromy from sensitivities ----------------------------- */

/* The Newton step (M - I) step = -(Phi(u) - u). */
static int newton_step(shoot *s) {
  int n = s->n;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) s->A[i * n + j] = s->M[(size_t)j * n + i] - (i == j ? 1.0 : 0.0);
    s->step[i] = -(s->phi[i] - s->u[i]);
  }
  gsl_matrix_view A = gsl_matrix_view_array(s->A, (size_t)n, (size_t)n);
  gsl_vector_view x = gsl_vector_view_array(s->step, (size_t)n); /* solved in place */
  int signum, ok = gsl_linalg_LU_decomp(&A.matrix, s->perm, &signum) == 0 &&
                   gsl_linalg_LU_svx(&A.matrix, s->perm, &x.vector) == 0;
  for (int i = 0; ok && i < n; ++i) ok = isfinite(s->step[i]);
  return ok ? 0 : -1;
}

/* Newton iterations; 1 when converged, 0 when Newton gave up (note says
 * why), <0 a fatal status. */
static int dense_newton(shoot *s) {
  mo_cycle *r = s->r;
  mo_data *d = r->d;
  const mo_model *m = r->m;
  int st = evaluate(s, s->u, 1);
  if (st != MO_OK) {
    if (!recoverable(st)) return -st;
    note(d, "shooting: the first evaluation failed (%s); cycling instead", r->err->msg);
    return 0;
  }
  for (int it = 0; it < MO_SHOOT_MAX_ITERS; ++it) {
    if (d->stats.residual < m->set.periodic_tol) return 1;
    d->stats.newton_iters++;
    if (newton_step(s) != 0) {
      note(d, "shooting: %s; cycling from the best state", "the Newton matrix M - I is singular");
      return 0;
    }
    double res0 = d->stats.residual, lambda = 1.0;
    double *u0 = s->best_u; /* the evaluation the step was taken from is the best so far */
    int accepted = 0;
    for (int bt = 0; bt <= MO_SHOOT_BACKTRACKS && !accepted; ++bt, lambda *= 0.5) {
      for (int i = 0; i < s->n; ++i) s->u[i] = u0[i] + lambda * s->step[i];
      st = evaluate(s, s->u, 1);
      if (st != MO_OK && !recoverable(st)) return -st;
      accepted = st == MO_OK && d->stats.residual < res0;
      /* the accepted evaluation is now the best one and its M is current */
    }
    if (!accepted) {
      note(d, "shooting: %s; cycling from the best state", "a Newton step did not lower the residual (the snap sequence may change near the periodic state)");
      return 0;
    }
  }
  if (d->stats.residual < m->set.periodic_tol) return 1;
  note(d, "shooting: %s; cycling from the best state", "no convergence in the Newton iteration limit");
  return 0;
}

/* ---- Newton-Krylov (KINSOL) --------------------------------------------------------- */

typedef struct nk {
  shoot *s;
  int fatal;          /* a status that must end the run */
  SUNMatrix J;        /* the ODE's Jacobian for the preconditioner */
  SUNLinearSolver LS; /* its direct solver */
  N_Vector w;         /* scratch */
  int have_prec;      /* J factored */
} nk;

static int nk_func(N_Vector uv, N_Vector fv, void *ud) {
  nk *k = ud;
  shoot *s = k->s;
  const double *u = N_VGetArrayPointer(uv);
  double *f = N_VGetArrayPointer(fv);
  int st = evaluate(s, u, 0);
  if (st != MO_OK) {
    if (!recoverable(st)) k->fatal = st;
    return k->fatal ? -1 : 1; /* recoverable: KINSOL's line search backs off */
  }
  for (int i = 0; i < s->n; ++i) f[i] = s->phi[i] - u[i];
  return 0;
}

/* J at (t0, u): the slopes of a right-hand side there, assembled and factored. */
static int nk_psetup(N_Vector uv, N_Vector uscale, N_Vector fv, N_Vector fscale, void *ud) {
  (void)uscale;
  (void)fv;
  (void)fscale;
  nk *k = ud;
  shoot *s = k->s;
  mo_data *d = s->r->d;
  double t0 = s->c * s->r->T;
  mo_system_segment(s->r->m, d, t0, t0 + (s->r->m->ncorner > 1 ? s->r->m->corner[1] : s->r->T));
  const double *u = N_VGetArrayPointer(uv);
  k->have_prec = mo_system_rhs(s->r->m, d, t0, u, d->ydot) == 0 && mo_sun_assemble(d, t0, u, k->J) == 0 &&
                 SUNLinSolSetup(k->LS, k->J) == SUNLS_SUCCESS;
  return 0;
}

/* z = (T J)^-1 r - r, or -r without a factored J. */
static int nk_psolve(N_Vector uv, N_Vector uscale, N_Vector fv, N_Vector fscale, N_Vector v, void *ud) {
  (void)uv;
  (void)uscale;
  (void)fv;
  (void)fscale;
  nk *k = ud;
  shoot *s = k->s;
  double *z = N_VGetArrayPointer(v), *w = N_VGetArrayPointer(k->w);
  if (k->have_prec && SUNLinSolSolve(k->LS, k->J, k->w, v, 0.0) == SUNLS_SUCCESS) {
    for (int i = 0; i < s->n; ++i) z[i] = w[i] / s->r->T - z[i];
    return 0;
  }
  for (int i = 0; i < s->n; ++i) z[i] = -z[i];
  return 0;
}

static int kin_setup(void *kmem, nk *k, N_Vector u, N_Vector scale, SUNLinearSolver *gmres) {
  shoot *s = k->s;
  const mo_model *m = s->r->m;
  mo_data *d = s->r->d;
  *gmres = SUNLinSol_SPGMR(u, SUN_PREC_RIGHT, MO_NK_KRYLOV_DIM, d->sunctx);
  if (!*gmres) return -1;
  int ok = KINSetErrHandlerFn(kmem, mo_sun_errh, d) == KIN_SUCCESS && KINInit(kmem, nk_func, u) == KIN_SUCCESS &&
           KINSetUserData(kmem, k) == KIN_SUCCESS &&
           KINSetLinearSolver(kmem, *gmres, NULL) == KINLS_SUCCESS &&
           KINSetPreconditioner(kmem, nk_psetup, nk_psolve) == KINLS_SUCCESS &&
           KINSetFuncNormTol(kmem, MO_NK_FTOL_FRACTION * m->set.periodic_tol) == KIN_SUCCESS &&
           KINSetScaledStepTol(kmem, MO_NK_STEP_TOL) == KIN_SUCCESS && KINSetNumMaxIters(kmem, MO_NK_MAX_ITERS) == KIN_SUCCESS &&
           KINSetMaxSetupCalls(kmem, 1) == KIN_SUCCESS &&
           KINSetMaxNewtonStep(kmem, MO_NK_MAX_STEP * sqrt((double)s->n)) == KIN_SUCCESS &&
           KINSetPrintLevel(kmem, 0) == KIN_SUCCESS;
  if (ok) SUNLinSol_SPGMRSetMaxRestarts(*gmres, 2);
  double *sc = N_VGetArrayPointer(scale);
  for (int i = 0; i < s->n; ++i) sc[i] = 1.0 / (m->act[m->dyn_act[i]].vscale * mo_system_scale(m, i));
  return ok ? 0 : -1;
}

/* KINSOL from s->u; 1 when it reports convergence (or the start is
 * periodic already), 0 when it gave up (note says why), <0 a fatal status. */
static int krylov_newton(shoot *s) {
  mo_cycle *r = s->r;
  mo_data *d = r->d;
  int st0 = evaluate(s, s->u, 0);
  if (st0 != MO_OK && !recoverable(st0)) return -st0;
  if (st0 == MO_OK && d->stats.residual < r->m->set.periodic_tol) return 1;
  nk k = {s, 0, NULL, NULL, NULL, 0};
  N_Vector u = N_VNew_Serial(s->n, d->sunctx), scale = N_VNew_Serial(s->n, d->sunctx);
  k.w = N_VNew_Serial(s->n, d->sunctx);
  void *kmem = KINCreate(d->sunctx);
  SUNLinearSolver gmres = NULL;
  int out = 0;
  if (!u || !scale || !k.w || !kmem ||
      mo_sun_linear_solver(d, u, s->n, r->m->set.linsol, &r->m->jac, &k.J, &k.LS, r->err) != MO_OK) {
    note(d, "shooting: %s; cycling instead", "Newton-Krylov could not be set up");
  } else {
    memcpy(N_VGetArrayPointer(u), s->u, (size_t)s->n * sizeof *s->u);
    if (kin_setup(kmem, &k, u, scale, &gmres) != 0) {
      note(d, "shooting: %s; cycling instead", "KINSOL could not be set up");
    } else {
      int flag = KINSol(kmem, u, KIN_LINESEARCH, scale, scale);
      long nni = 0;
      if (KINGetNumNonlinSolvIters(kmem, &nni) == KIN_SUCCESS) d->stats.newton_iters += (int)nni;
      if (k.fatal) out = -k.fatal;
      else if (flag == KIN_SUCCESS || flag == KIN_STEP_LT_STPTOL) out = 1;
      else { char why[64]; snprintf(why, sizeof why, "KINSOL flag %d after %ld iterations", flag, nni); note(d, "shooting: Newton-Krylov stopped (%s); cycling from the best state", why); }
      memcpy(s->u, N_VGetArrayPointer(u), (size_t)s->n * sizeof *s->u);
    }
  }
  if (kmem) KINFree(&kmem);
  if (gmres) SUNLinSolFree(gmres);
  if (k.LS) SUNLinSolFree(k.LS);
  if (k.J) SUNMatDestroy(k.J);
  if (u) N_VDestroy(u);
  if (scale) N_VDestroy(scale);
  if (k.w) N_VDestroy(k.w);
  return out;
}

/* ---- the strategies ------------------------------------------------------------------ */

int mo_periodic_section(const mo_model *m, double *hold) {
  int best = 0;
  double best_len = 0.0;
  for (int j = 0; j < m->ncorner; ++j) {
    double ta = m->corner[j], tb = j + 1 < m->ncorner ? m->corner[j + 1] : m->period, mid = 0.5 * (ta + tb);
    int flat = 1;
    for (int s = 0; s < m->nsrc && flat; ++s) flat = mo_waveform_slope(m->wf[s], mid) == 0.0;
    if (flat && tb - ta > best_len) {
      best_len = tb - ta;
      best = (j + 1) % m->ncorner;
    }
  }
  if (hold) *hold = best_len;
  return best;
}

/* ---- the settled start ------------------------------------------------------------ */

/* Gauss-Seidel sweeps for the settled pressures, and their tolerance
 * relative to the largest source pressure. */
#define MO_SETTLE_SWEEPS 500
#define MO_SETTLE_TOL 1e-10

/* Steady node pressures with the sources held at their values at t:
 * every edge's flow vanishes (one source: all equal its pressure; more:
 * the conductance-weighted balance), by Gauss-Seidel on p_dyn. */
static void settle_pressures(const mo_model *m, mo_data *d, double t, double *p) {
  double pmax = 0.0, pmean = 0.0;
  for (int s = 0; s < m->nsrc; ++s) {
    d->p_src[s] = mo_waveform_eval(m->wf[s], t);
    if (fabs(d->p_src[s]) > pmax) pmax = fabs(d->p_src[s]);
    pmean += d->p_src[s] / m->nsrc;
  }
  for (int i = 0; i < m->ndyn; ++i) p[i] = pmean;
  double dp = 0.01 * (pmax > 0.0 ? pmax : 1.0);
  for (int sweep = 0; sweep < MO_SETTLE_SWEEPS; ++sweep) {
    double change = 0.0;
    for (int i = 0; i < m->ndyn; ++i) d->ydot[i] = d->ytmp[i] = 0.0;
    for (int e = 0; e < m->nedge; ++e) {
      const mo_edge *ed = &m->edge[e];
      double g;
      mo_flow(&ed->law, dp, &g);
      double pa = ed->a.dyn >= 0 ? p[ed->a.dyn] : d->p_src[ed->a.src];
      double pb = ed->b.dyn >= 0 ? p[ed->b.dyn] : d->p_src[ed->b.src];
      if (ed->a.dyn >= 0) { d->ydot[ed->a.dyn] += g * pb; d->ytmp[ed->a.dyn] += g; }
      if (ed->b.dyn >= 0) { d->ydot[ed->b.dyn] += g * pa; d->ytmp[ed->b.dyn] += g; }
    }
    for (int i = 0; i < m->ndyn; ++i) {
      if (!(d->ytmp[i] > 0.0)) continue;
      double q = d->ydot[i] / d->ytmp[i];
      if (fabs(q - p[i]) > change) change = fabs(q - p[i]);
      p[i] = q;
    }
    if (change <= MO_SETTLE_TOL * (pmax > 0.0 ? pmax : 1.0)) break;
  }
}

/* The branch an actuator is on at pressure P after the pressure came up
 * (dir > 0: snapping up from the lowest branch) or down (from the top). */
static int settled_branch(const mo_curve *c, double P, int dir) {
  int b = dir > 0 ? 0 : c->nbranch - 1;
  for (int k = 0; k < c->nbranch; ++k) {
    if (dir > 0 && P > c->branch[b].p_hi && b + 1 < c->nbranch) b = mo_curve_snap_target(c, b, P, +1);
    else if (dir < 0 && P < c->branch[b].p_lo && b > 0) b = mo_curve_snap_target(c, b, P, -1);
    if (b < 0) return dir > 0 ? c->nbranch - 1 : 0;
  }
  return b;
}

/* The state at the section if the network had settled there: every
 * actuator at the steady pressure, on the branch the last ramp left it
 * on.  Cheap, and near the periodic state when the hold is long; then
 * Newton starts inside its basin. */
static void settled_guess(const mo_cycle *r, int k0) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  double t = m->corner[k0];
  int jprev = (k0 + m->ncorner - 1) % m->ncorner;
  double ta = m->corner[jprev], tb = jprev + 1 < m->ncorner ? m->corner[jprev + 1] : m->period;
  int dir = m->nsrc > 0 && mo_waveform_slope(m->wf[0], 0.5 * (ta + tb)) < 0.0 ? -1 : +1;
  double *p = d->p_dyn;
  settle_pressures(m, d, t, p);
  for (int i = 0; i < m->ndyn; ++i) {
    int a = m->dyn_act[i];
    const mo_curve *c = m->act[a].curve;
    d->ydot[i] = mo_curve_volume_on_branch(c, &d->acc_p[a], settled_branch(c, p[i], dir), p[i]);
  }
  for (int k = 0; k < m->npc; ++k) {
    int a = m->pc_act[k];
    d->branch[a] = settled_branch(m->act[a].curve, d->p_src[m->act[a].src], dir);
  }
  mo_system_state(m, d, d->ydot, d->y);
}

/* The recorded cycle c from phase 0 of the best evaluation. */
static int record_best(shoot *s, int c) {
  mo_cycle *r = s->r;
  restore_best(s);
  r->record = 1;
  r->fresh = 1;
  int st = mo_cycle_run(r, c);
  if (st == MO_OK && !r->d->stats.converged)
    note(r->d, "shooting: %s; cycling on", "the recorded cycle from the Newton solution was not converged");
  return st;
}

/* Shoot from the settled guess, or from the current state at the start of
 * cycle *c integrated to the section; iterate there, record the cycle
 * after; cycle on from the best state when shooting fails. */
static int shoot_from(mo_cycle *r, int *c, int settled) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int dense = m->ndyn <= MO_SHOOT_DENSE_MAX && d->stepper->ops->sens_seed != NULL;
  int k0 = mo_periodic_section(m, NULL);
  r->fresh = 1;
  int st = MO_OK;
  if (settled) settled_guess(r, k0);
  else if (k0 > 0) st = mo_cycle_span(r, *c * r->T, 0, k0, NULL, NULL);
  shoot s;
  if (st != MO_OK || (st = shoot_make(&s, r, *c, k0, dense)) != MO_OK) return st;
  int got = dense ? dense_newton(&s) : krylov_newton(&s);
  if (dense) d->stepper->ops->sens_off(d->stepper);
  if (got < 0) {
    shoot_free(&s);
    return -got;
  }
  *c += 1;
  int recorded = 0;
  st = MO_OK;
  if (got == 1) {
    st = record_best(&s, (*c)++);
    recorded = st == MO_OK && d->stats.converged;
    if (st != MO_OK && recoverable(st)) st = MO_OK;
  }
  d->stats.periodic_used = recorded ? MO_USED_SHOOT : MO_USED_FALLBACK;
  if (!recorded && st == MO_OK) {
    restore_best(&s);
    r->fresh = 1;
    contraction k = contraction_start();
    st = cycle_from(r, c, 0, &k);
  }
  shoot_free(&s);
  return st;
}

/* Plain-cycle equivalents of wall time that dense shooting is expected to
 * take (auto uses no other shooting: see periodic.h). */
static double shooting_cost(const mo_cycle *r) {
  return 2.0 + MO_SHOOT_EXPECTED_EVALS * (1.0 + MO_SENS_COLUMN_COST * r->m->ndyn);
}

/* Cycles still needed from residuals r1 then r2 at contraction r2 / r1. */
static double cycles_needed(double r1, double r2, double tol) {
  if (!(r2 > tol)) return 1.0;
  if (!(r1 > 0.0) || !(r2 < r1)) return INFINITY;
  return ceil(log(tol / r2) / log(r2 / r1)) + 1.0;
}

/* Cycle while the residual shrinks; shoot (densely) once, in the
 * asymptotic regime, it has shrunk by less than MO_AUTO_STALL per cycle
 * twice in a row and cycling is then predicted to cost more than
 * MO_AUTO_GAIN times shooting. */
static int auto_from(mo_cycle *r, int *c) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int dense = m->ndyn <= MO_SHOOT_DENSE_MAX && d->stepper->ops->sens_seed != NULL;
  int mix = m->set.periodic == MO_PERIODIC_ANDERSON;
  contraction k = contraction_start();
  subharm h = {0, 0};
  double prev_ratio = 0.0;
  for (int j = 0; *c < m->set.max_cycles - 1; ++j) {
    r->record = 0;
    int st = mo_cycle_run(r, (*c)++);
    r->fresh = r->retol = 0;
    if (st != MO_OK) return st;
    double prev = k.prev, res = d->stats.residual, ratio = res / prev;
    int converged = cycling_converged(d, &k, res, m->set.periodic_tol);
    if (record_next(&k, converged, res, m->set.periodic_tol)) return cycle_from(r, c, 1, &k);
    if (subharmonic_found(r, &h)) return cycle_from(r, c, 0, &k);
    if (tighten_at_floor(r, &k)) {
      prev_ratio = 0.0;
      continue;
    }
    int stalled = j >= MO_AUTO_PROBE_CYCLES - 1 && res < MO_AUTO_ASYMPTOTIC && ratio > MO_AUTO_STALL &&
                  prev_ratio > MO_AUTO_STALL;
    double needed = cycles_needed(prev, res, m->set.periodic_tol);
    if (!mix && dense && stalled && needed > MO_AUTO_GAIN * shooting_cost(r)) return shoot_from(r, c, 0);
    int steady = ratio < 1.0 && prev_ratio < 1.0 && fabs(ratio - prev_ratio) <= MO_ANDERSON_STEADY;
    if (stalled && steady && (mix || (!dense && needed > MO_AUTO_MIX_CYCLES)))
      return anderson_from(r, c, &k, fmax(ratio, prev_ratio));
    prev_ratio = ratio;
  }
  return cycle_from(r, c, 0, &k);
}

int mo_periodic_solve(mo_cycle *r) {
  const mo_model *m = r->m;
  mo_data *d = r->d;
  int c = 0;
  d->periodic_note[0] = '\0';
  d->stats.periodic_used = MO_USED_CYCLE;
  r->fresh = 0;
  contraction k = contraction_start();
  if (m->ndyn == 0 || m->set.periodic == MO_PERIODIC_CYCLE) return cycle_from(r, &c, 0, &k);
  if (m->set.periodic == MO_PERIODIC_SHOOT) return shoot_from(r, &c, m->set.shoot_settled);
  return auto_from(r, &c); /* auto, and anderson (which mixes where auto would shoot or mix) */
}
