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
#include "physics/curve.h"

/* Components of K up to MO_GROWTH_SMALL_MAX states are solved through their symmetric form (symmetric_top): a
 * Cholesky factor and Jacobi rotations on the stack, quicker than the general solver on the 3-state blocks of a
 * tree's falling leaves; larger ones, or where the form fails, by gsl_eigen_nonsymm. */
_Static_assert(1 << (MO_GROWTH_CLASSES - 1) == MO_GROWTH_BLOCK_MAX, "the size classes end at MO_GROWTH_BLOCK_MAX");
#define MO_GROWTH_JACOBI_SWEEPS 30 /* cyclic sweeps at most (quadratic convergence: 6-10 suffice for n <= 8) */
#define MO_GROWTH_JACOBI_TOL 1e-14 /* stop when the off-diagonal norm is this fraction of the diagonal's */
#define MO_GROWTH_SYM_RTOL 1e-6    /* L_ab and L_ba from the Jacobian must agree to this (relative) */

/* ---- make and free ------------------------------------------------------------ */

/* The exact stretch's scratch: the dense Jacobian and its eigenvalue solver. */
static int make_exact(mo_growth *g, int n, int nedge) {
  g->J = calloc((size_t)n * (size_t)n, sizeof *g->J);
  g->slopes = calloc((size_t)n + 2 * (size_t)nedge, sizeof *g->slopes);
  g->eval = gsl_vector_complex_alloc((size_t)n);
  g->ws = gsl_eigen_nonsymm_alloc((size_t)n);
  return g->J && g->slopes && g->eval && g->ws ? MO_OK : MO_ENOMEM;
}

/* Size class of a block of sz states: the smallest k with 2^k >= sz. */
static int size_class(int sz) {
  int k = 0;
  while ((1 << k) < sz) ++k;
  return k;
}

/* The episodes' per-state lists of indices. */
#define MO_GROWTH_INTS(X) X(fall) X(fall_old) X(comp) X(kpos) X(klist) X(kwork) X(inc_start)

/* The episodes' scratch: per-state lists, the incidence, one block and a workspace per size class. */
static int make_local(mo_growth *g, int n, int nedge) {
  size_t z = (size_t)n;
#define MO_GROWTH_ALLOC_INT(f) g->f = malloc((z + 1) * sizeof *g->f);
  MO_GROWTH_INTS(MO_GROWTH_ALLOC_INT)
#undef MO_GROWTH_ALLOC_INT
  g->cstart = malloc((z + 1) * sizeof *g->cstart);
  g->kslope = malloc(z * sizeof *g->kslope);
  g->rate = calloc(z, sizeof *g->rate);
  g->episode = calloc(z, sizeof *g->episode);
  g->episode_from = malloc(z * sizeof *g->episode_from);
  g->inc_edge = malloc((2 * (size_t)nedge + 1) * sizeof *g->inc_edge);
  g->estamp = calloc((size_t)nedge + 1, sizeof *g->estamp);
  g->rowsum = malloc(z * sizeof *g->rowsum);
  int top = size_class(n < MO_GROWTH_BLOCK_MAX ? n : MO_GROWTH_BLOCK_MAX);
  g->block = malloc(((size_t)1 << (2 * top)) * sizeof *g->block);
  int bad = !g->cstart || !g->kslope || !g->rate || !g->episode || !g->episode_from || !g->inc_edge || !g->estamp ||
            !g->rowsum || !g->block;
#define MO_GROWTH_CHECK_INT(f) bad |= !g->f;
  MO_GROWTH_INTS(MO_GROWTH_CHECK_INT)
#undef MO_GROWTH_CHECK_INT
  for (int k = 0; k <= top && !bad; ++k) {
    g->class_eval[k] = gsl_vector_complex_alloc((size_t)1 << k);
    g->class_ws[k] = gsl_eigen_nonsymm_alloc((size_t)1 << k);
    bad |= !g->class_eval[k] || !g->class_ws[k];
  }
  if (bad) return MO_ENOMEM;
  for (int i = 0; i < n; ++i) g->comp[i] = -1;
  return MO_OK;
}

int mo_growth_make(mo_growth *g, int n, int nedge, mo_error *err) {
  memset(g, 0, sizeof *g);
  if (n <= 0) return MO_OK;
  g->f = calloc((size_t)n, sizeof *g->f);
  int st = !g->f ? MO_ENOMEM : n <= MO_GROWTH_EXACT_MAX_N ? make_exact(g, n, nedge) : make_local(g, n, nedge);
  if (st != MO_OK) {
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
#define MO_GROWTH_FREE_INT(f) free(g->f);
  MO_GROWTH_INTS(MO_GROWTH_FREE_INT)
#undef MO_GROWTH_FREE_INT
  free(g->cstart);
  free(g->kslope);
  free(g->rate);
  free(g->episode);
  free(g->episode_from);
  free(g->inc_edge);
  free(g->estamp);
  free(g->rowsum);
  free(g->block);
  for (int k = 0; k < MO_GROWTH_CLASSES; ++k) {
    if (g->class_eval[k]) gsl_vector_complex_free(g->class_eval[k]);
    if (g->class_ws[k]) gsl_eigen_nonsymm_free(g->class_ws[k]);
  }
  memset(g, 0, sizeof *g);
}

const char *mo_growth_why_not(const mo_model *m) {
  if (m->ndyn == 0) return "no dynamic actuators";
  if (!mo_method_implicit(m->set.method)) return "an explicit method: its steps cannot outrun a growing mode";
  if (m->set.model_level != 1 && m->set.model_level != 2) return "model level 3: the state is gas mass";
  return NULL;
}

static void build_incidence(mo_growth *g, const mo_model *m);

/* The episodes start afresh: no actuator falling, none in K, no restrictor stamped; the model's incidence. */
static void local_begin(mo_growth *g, const mo_model *m) {
  build_incidence(g, m);
  memset(g->estamp, 0, (size_t)g->nedge * sizeof *g->estamp);
  g->stamp = 0;
  for (int q = 0; q < g->nk; ++q) g->comp[g->klist[q]] = -1;
  g->nfall = g->nk = g->ncomp = 0;
  for (int i = 0; i < g->n; ++i) {
    g->episode[i] = 0.0;
    g->episode_from[i] = NAN;
  }
}

void mo_growth_begin(mo_growth *g, const mo_model *m) {
  g->computed = g->n > 0 && g->n == m->ndyn && g->nedge == m->nedge && !mo_growth_why_not(m);
  g->local = g->computed && g->n > MO_GROWTH_EXACT_MAX_N;
  g->solves = g->eig_failures = g->gershgorin = 0;
  g->run = g->efolds = g->rate_max = g->lambda = 0.0;
  g->run_from = g->from = g->to = g->t_solved = 0.0;
  g->falling = 0;
  g->twin_a = g->twin_b = -1;
  if (g->local) local_begin(g, m);
}

/* ---- twins --------------------------------------------------------------------- */

/* Whether dynamic state i lies in an unstable region of its curve (between two rising branches: physics/curve.h):
 * the episodes' "falling", decided by the branches' volume bounds, a few comparisons, without a curve evaluation. */
static int unstable_at(const mo_model *m, const double *y, int i) { return mo_curve_branch_at(m->dyn_curve[i], y[i]) < 0; }

/* Whether two restrictors' laws and coefficients are the same. */
static int same_law(const mo_flow_law *a, const mo_flow_law *b) {
  return a->law == b->law && a->diameter == b->diameter && a->length == b->length && a->mu == b->mu && a->rho == b->rho &&
         a->G == b->G && a->K == b->K && a->dp0 == b->dp0;
}

/* Whether restrictor e at state i and f at state j correspond when i and j swap places: the same law and
 * coefficients (every law's flow is odd in the drop, so the direction does not matter) and the same far end, or
 * each the other twin. */
static int corresponds(const mo_model *m, int e, int i, int f, int j) {
  const mo_edge *x = &m->edge[e], *z = &m->edge[f];
  if (!same_law(&x->law, &z->law)) return 0;
  const mo_end *xf = x->a.dyn == i ? &x->b : &x->a, *zf = z->a.dyn == j ? &z->b : &z->a;
  if (xf->dyn == j && zf->dyn == i) return 1;
  int xa = x->a.dyn == i ? x->act_b : x->act_a, za = z->a.dyn == j ? z->act_b : z->act_a; /* the actuator, or -1 */
  return xa == za && xf->src == zf->src;
}

/* The restrictors at state v into out (at most cap), through the incidence where it is built; their number. */
static int edges_at(const mo_growth *g, const mo_model *m, int v, int *out, int cap) {
  int k = 0;
  if (g->local) {
    for (int q = g->inc_start[v]; q < g->inc_start[v + 1] && k < cap; ++q) out[k++] = g->inc_edge[q];
    return k;
  }
  for (int e = 0; e < m->nedge && k < cap; ++e)
    if (m->edge[e].a.dyn == v || m->edge[e].b.dyn == v) out[k++] = e;
  return k;
}

/* Whether swapping states i and j maps the restrictors at i one to one onto those at j (corresponds), so that the
 * two see the same network: siblings of a tree, not two neighbours joined by a wide tube.  Correspondence is an
 * equivalence, so a greedy matching finds one where there is one. */
static int mirror(const mo_growth *g, const mo_model *m, int i, int j) {
  enum { CAP = MO_GROWTH_MIRROR_DEGREE_MAX + 1 }; /* one more, to see a degree beyond the limit */
  int ei[CAP], ej[CAP];
  int ni = edges_at(g, m, i, ei, CAP), nj = edges_at(g, m, j, ej, CAP);
  if (ni != nj || ni > MO_GROWTH_MIRROR_DEGREE_MAX) return 0;
  unsigned char used[CAP] = {0};
  for (int a = 0; a < ni; ++a) {
    int b = 0;
    while (b < nj && (used[b] || !corresponds(m, ei[a], i, ej[b], j))) ++b;
    if (b == nj) return 0;
    used[b] = 1;
  }
  return 1;
}

/* Whether dynamic states i and j are twins: actuators of one curve at volumes equal to MO_GROWTH_TWIN_RTOL whose
 * restrictors mirror each other. */
static int twins(const mo_growth *g, const mo_model *m, const double *y, int i, int j) {
  if (m->act[m->dyn_act[i]].curve != m->act[m->dyn_act[j]].curve) return 0;
  if (!(fabs(y[i] - y[j]) <= MO_GROWTH_TWIN_RTOL * fmax(fabs(y[i]), fabs(y[j])))) return 0;
  return mirror(g, m, i, j);
}

/* A new largest growth: a twin pair among the falling set (bits), kept while the same stretch grows. */
static void note_twins_exact(mo_growth *g, const mo_model *m, const double *y, uint32_t falling, int new_stretch) {
  if (new_stretch) g->twin_a = g->twin_b = -1;
  if (g->twin_a >= 0) return;
  for (int i = 0; i < g->n; ++i) {
    if (!(falling >> i & 1)) continue;
    for (int j = i + 1; j < g->n; ++j)
      if ((falling >> j & 1) && twins(g, m, y, i, j)) {
        g->twin_a = i;
        g->twin_b = j;
        return;
      }
  }
}

/* The same for the episode of f: a falling twin in its component of K. */
static void note_twin_local(mo_growth *g, const mo_model *m, const double *y, int f, int new_episode) {
  if (new_episode) g->twin_a = g->twin_b = -1;
  if (g->twin_a >= 0) return;
  int c = g->comp[f];
  if (c < 0) return;
  for (int q = g->cstart[c]; q < g->cstart[c + 1]; ++q) {
    int v = g->klist[q];
    if (v != f && unstable_at(m, y, v) && twins(g, m, y, f, v)) {
      g->twin_a = f;
      g->twin_b = v;
      return;
    }
  }
}

/* ---- the exact stretch (up to MO_GROWTH_EXACT_MAX_N states) ------------------------------ */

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

static void exact_step(mo_growth *g, const mo_model *m, mo_data *d, double t0, double t_prev, double t, const double *y,
                       int rhs_ok) {
  uint32_t falling = rhs_ok ? falling_set(m, d) : 0;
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
    int new_stretch = g->from != g->run_from;
    g->efolds = g->run;
    g->from = g->run_from;
    g->to = t - t0;
    note_twins_exact(g, m, y, falling, new_stretch);
  }
}

/* ---- the episodes (more than MO_GROWTH_EXACT_MAX_N states) ------------------------------- */

/* The restrictors at each dynamic state (inc_start, inc_edge: a CSR of the model's incidence), for this model. */
static void build_incidence(mo_growth *g, const mo_model *m) {
  memset(g->inc_start, 0, ((size_t)g->n + 1) * sizeof *g->inc_start);
  for (int e = 0; e < m->nedge; ++e) {
    if (m->edge[e].a.dyn >= 0) g->inc_start[m->edge[e].a.dyn + 1]++;
    if (m->edge[e].b.dyn >= 0) g->inc_start[m->edge[e].b.dyn + 1]++;
  }
  for (int i = 0; i < g->n; ++i) g->inc_start[i + 1] += g->inc_start[i];
  int *fill = g->kwork; /* scratch until the first solve */
  memcpy(fill, g->inc_start, (size_t)g->n * sizeof *fill);
  for (int e = 0; e < m->nedge; ++e) {
    if (m->edge[e].a.dyn >= 0) g->inc_edge[fill[m->edge[e].a.dyn]++] = e;
    if (m->edge[e].b.dyn >= 0) g->inc_edge[fill[m->edge[e].b.dyn]++] = e;
  }
}

/* The dynamic state at restrictor e's other end from v, or -1 (a source). */
static int other_end(const mo_model *m, int e, int v) {
  const mo_edge *ed = &m->edge[e];
  return ed->a.dyn == v ? ed->b.dyn : ed->a.dyn;
}

/* The end of the episodes of the actuators in the old falling list (ascending, n_old of them) that the new one
 * (g->fall, ascending) no longer holds: a merge of the two lists. */
static void end_episodes(mo_growth *g, const int *old, int n_old) {
  int k = 0;
  for (int a = 0; a < n_old; ++a) {
    while (k < g->nfall && g->fall[k] < old[a]) ++k;
    if (k < g->nfall && g->fall[k] == old[a]) continue;
    g->episode[old[a]] = 0.0;
    g->episode_from[old[a]] = NAN;
  }
}

/* The actuators in an unstable region of their curves (unstable_at), ascending, into g->fall; whether the set
 * changed. */
static int collect_falling(mo_growth *g, const mo_model *m, const double *y) {
  int k = 0, changed = 0;
  for (int i = 0; i < g->n; ++i) {
    if (!unstable_at(m, y, i)) continue;
    changed |= k >= g->nfall || g->fall[k] != i;
    g->kwork[k++] = i;
  }
  changed |= k != g->nfall;
  if (!changed) return 0;
  memcpy(g->fall_old, g->fall, (size_t)g->nfall * sizeof *g->fall);
  int n_old = g->nfall;
  memcpy(g->fall, g->kwork, (size_t)k * sizeof *g->fall);
  g->nfall = k;
  end_episodes(g, g->fall_old, n_old);
  return 1;
}

/* Whether the components' rates must be solved for again: a slope of K moved by MO_GROWTH_SLOPE_CHANGE (from the
 * curves at y, K's members only), or, at level 2 (where the conductances move with the flow too), the kept rate
 * grew by MO_GROWTH_SOLVE_EFOLDS.  At level 1 the conductances are constant and J = -L D moves with the slopes. */
static int local_solve_due(const mo_growth *g, const mo_model *m, mo_data *d, const double *y, double t) {
  if (g->nk == 0) return 1;
  if (m->set.model_level == 2 && g->lambda * (t - g->t_solved) > MO_GROWTH_SOLVE_EFOLDS) return 1;
  for (int q = 0; q < g->nk; ++q) {
    int v = g->klist[q];
    mo_system_pressure_one(m, d, v, y[v]);
    if (moved(d->dp_dyn[v], g->kslope[q])) return 1;
  }
  return 0;
}

/* K = the falling set and its neighbours (comp -2: in K, no component yet), into kwork. */
static void mark_k(mo_growth *g, const mo_model *m) {
  for (int q = 0; q < g->nk; ++q) g->comp[g->klist[q]] = -1;
  int nk = 0;
  for (int a = 0; a < g->nfall; ++a) {
    g->comp[g->fall[a]] = -2;
    g->kwork[nk++] = g->fall[a];
  }
  for (int a = 0; a < g->nfall; ++a) {
    int f = g->fall[a];
    for (int k = g->inc_start[f]; k < g->inc_start[f + 1]; ++k) {
      int j = other_end(m, g->inc_edge[k], f);
      if (j >= 0 && g->comp[j] == -1) {
        g->comp[j] = -2;
        g->kwork[nk++] = j;
      }
    }
  }
  g->nk = nk;
}

/* K's connected components (restrictors within K), member by member into klist. */
static void split_components(mo_growth *g, const mo_model *m) {
  int out = 0, nc = 0;
  for (int u = 0; u < g->nk; ++u) {
    int s = g->kwork[u];
    if (g->comp[s] != -2) continue;
    g->cstart[nc] = out;
    g->comp[s] = nc;
    g->klist[out++] = s;
    for (int q = g->cstart[nc]; q < out; ++q) {
      int v = g->klist[q];
      for (int k = g->inc_start[v]; k < g->inc_start[v + 1]; ++k) {
        int j = other_end(m, g->inc_edge[k], v);
        if (j >= 0 && g->comp[j] == -2) {
          g->comp[j] = nc;
          g->klist[out++] = j;
        }
      }
    }
    nc++;
  }
  g->cstart[nc] = out;
  g->ncomp = nc;
  for (int c = 0; c < nc; ++c)
    for (int q = g->cstart[c]; q < g->cstart[c + 1]; ++q) g->kpos[g->klist[q]] = q - g->cstart[c];
}

/* The pressures and slopes of K and its restrictors' other ends, and the restrictors' slopes, at (t, y). */
static void evaluate_k(mo_growth *g, const mo_model *m, mo_data *d, double t, const double *y) {
  mo_system_sources(m, d, t);
  for (int q = 0; q < g->nk; ++q) {
    int v = g->klist[q];
    mo_system_pressure_one(m, d, v, y[v]);
    for (int k = g->inc_start[v]; k < g->inc_start[v + 1]; ++k) {
      int j = other_end(m, g->inc_edge[k], v);
      if (j >= 0 && g->comp[j] < 0) mo_system_pressure_one(m, d, j, y[j]);
    }
  }
  int stamp = ++g->stamp;
  for (int q = 0; q < g->nk; ++q) {
    int v = g->klist[q];
    for (int k = g->inc_start[v]; k < g->inc_start[v + 1]; ++k)
      if (g->estamp[g->inc_edge[k]] != stamp) {
        g->estamp[g->inc_edge[k]] = stamp;
        mo_system_edge_slopes(m, d, g->inc_edge[k]);
      }
    g->kslope[q] = d->dp_dyn[v];
  }
}

/* Where one component's share of df/dy goes: its block (w states a row), or its rows' Gershgorin sums. */
typedef struct block_sink {
  mo_growth *g;
  int c, w;
  double *rowsum; /* NULL: into the block */
} block_sink;

static void add_to_block(void *ctx, int i, int j, double value) {
  block_sink *b = ctx;
  const mo_growth *g = b->g;
  if (g->comp[i] != b->c || g->comp[j] != b->c) return;
  if (b->rowsum) b->rowsum[g->kpos[i]] += i == j ? value : fabs(value);
  else b->g->block[(size_t)g->kpos[i] * (size_t)b->w + (size_t)g->kpos[j]] += value;
}

/* The add calls of component c's restrictors (each once: stamped) into the sink. */
static void emit_component(mo_growth *g, const mo_model *m, const mo_data *d, int c, block_sink *sink) {
  int stamp = ++g->stamp;
  for (int q = g->cstart[c]; q < g->cstart[c + 1]; ++q) {
    int v = g->klist[q];
    for (int k = g->inc_start[v]; k < g->inc_start[v + 1]; ++k) {
      int e = g->inc_edge[k];
      if (g->estamp[e] == stamp) continue;
      g->estamp[e] = stamp;
      mo_system_jacobian_edge(m, d, e, add_to_block, sink);
    }
  }
}

/* The largest row sum of component c's block: every eigenvalue's real part lies below it (Gershgorin). */
static double gershgorin_top(mo_growth *g, const mo_model *m, const mo_data *d, int c) {
  int sz = g->cstart[c + 1] - g->cstart[c];
  memset(g->rowsum, 0, (size_t)sz * sizeof *g->rowsum);
  block_sink sink = {g, c, 0, g->rowsum};
  emit_component(g, m, d, c, &sink);
  double top = -INFINITY;
  for (int a = 0; a < sz; ++a) top = fmax(top, g->rowsum[a]);
  return top;
}

/* Component c's block J_CC into g->block, padded to w states with a diagonal below all of its eigenvalues. */
static void fill_block(mo_growth *g, const mo_model *m, const mo_data *d, int c, int w) {
  int sz = g->cstart[c + 1] - g->cstart[c];
  memset(g->block, 0, (size_t)w * (size_t)w * sizeof *g->block);
  block_sink sink = {g, c, w, NULL};
  emit_component(g, m, d, c, &sink);
  double low = INFINITY;
  for (int a = 0; a < sz; ++a) {
    double off = 0.0;
    for (int b = 0; b < sz; ++b)
      if (b != a) off += fabs(g->block[(size_t)a * (size_t)w + (size_t)b]);
    low = fmin(low, g->block[(size_t)a * (size_t)w + (size_t)a] - off);
  }
  for (int a = sz; a < w; ++a) g->block[(size_t)a * (size_t)w + (size_t)a] = low - 1.0;
}

/* The largest eigenvalue of a symmetric n x n matrix A (row-major, destroyed) by cyclic Jacobi rotations. */
static double jacobi_top(double *A, int n) {
  for (int sweep = 0; sweep < MO_GROWTH_JACOBI_SWEEPS; ++sweep) {
    double off = 0.0, diag = 0.0;
    for (int i = 0; i < n; ++i) {
      diag += A[i * n + i] * A[i * n + i];
      for (int j = i + 1; j < n; ++j) off += A[i * n + j] * A[i * n + j];
    }
    if (off <= MO_GROWTH_JACOBI_TOL * MO_GROWTH_JACOBI_TOL * diag) break;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        double aij = A[i * n + j];
        if (aij == 0.0) continue;
        double theta = (A[j * n + j] - A[i * n + i]) / (2.0 * aij);
        double tr = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
        double cr = 1.0 / sqrt(tr * tr + 1.0), sr = tr * cr;
        for (int k = 0; k < n; ++k) { /* columns i and j, then rows i and j */
          double aki = A[k * n + i], akj = A[k * n + j];
          A[k * n + i] = cr * aki - sr * akj;
          A[k * n + j] = sr * aki + cr * akj;
        }
        for (int k = 0; k < n; ++k) {
          double aik = A[i * n + k], ajk = A[j * n + k];
          A[i * n + k] = cr * aik - sr * ajk;
          A[j * n + k] = sr * aik + cr * ajk;
        }
      }
  }
  double top = -INFINITY;
  for (int i = 0; i < n; ++i) top = fmax(top, A[i * n + i]);
  return top;
}

/* The block's largest eigenvalue through its symmetric form: from J = -L D, L = -J D^-1 (symmetric, positive
 * definite), its Cholesky factor L = R R', and S = R' (-D) R, similar to J.  0 where the form does not hold
 * (a zero slope, L not symmetric to MO_GROWTH_SYM_RTOL, or no Cholesky factor): the general solver decides. */
static int symmetric_top(mo_growth *g, int c, int sz, double *top) {
  enum { SMALL = MO_GROWTH_SMALL_MAX };
  double L[SMALL * SMALL], S[SMALL * SMALL], D[SMALL];
  const double *B = g->block;
  for (int a = 0; a < sz; ++a) {
    D[a] = g->kslope[g->cstart[c] + a];
    if (!(D[a] != 0.0)) return 0;
  }
  for (int a = 0; a < sz; ++a)
    for (int b = 0; b <= a; ++b) {
      double lab = -B[a * sz + b] / D[b], lba = -B[b * sz + a] / D[a];
      if (fabs(lab - lba) > MO_GROWTH_SYM_RTOL * fmax(fabs(lab), fabs(lba))) return 0;
      L[a * sz + b] = L[b * sz + a] = 0.5 * (lab + lba);
    }
  for (int j = 0; j < sz; ++j) { /* L = R R', R lower, in place */
    double dj = L[j * sz + j];
    for (int k = 0; k < j; ++k) dj -= L[j * sz + k] * L[j * sz + k];
    if (!(dj > 0.0)) return 0;
    L[j * sz + j] = sqrt(dj);
    for (int i = j + 1; i < sz; ++i) {
      double v = L[i * sz + j];
      for (int k = 0; k < j; ++k) v -= L[i * sz + k] * L[j * sz + k];
      L[i * sz + j] = v / L[j * sz + j];
    }
  }
  for (int a = 0; a < sz; ++a)
    for (int b = 0; b < sz; ++b) {
      double v = 0.0;
      for (int k = (a > b ? a : b); k < sz; ++k) v -= L[k * sz + a] * D[k] * L[k * sz + b];
      S[a * sz + b] = v;
    }
  *top = jacobi_top(S, sz);
  return 1;
}

/* Whether component c's small block and slopes are those of the last one solved (identical actuators fed alike
 * give identical blocks: a symmetric tree's falling leaves, all solved once). */
static int same_as_last(const mo_growth *g, int c, int sz) {
  size_t nb = (size_t)sz * (size_t)sz * sizeof *g->block;
  return sz == g->last_size && !memcmp(g->block, g->last_block, nb) &&
         !memcmp(g->kslope + g->cstart[c], g->last_slope, (size_t)sz * sizeof *g->last_slope);
}

static double keep_last(mo_growth *g, int c, int sz, double top) {
  memcpy(g->last_block, g->block, (size_t)sz * (size_t)sz * sizeof *g->block);
  memcpy(g->last_slope, g->kslope + g->cstart[c], (size_t)sz * sizeof *g->last_slope);
  g->last_size = sz;
  g->last_top = top;
  return top;
}

/* lambda_C of component c: its block's largest eigenvalue (Gershgorin's bound above MO_GROWTH_BLOCK_MAX or on a failure). */
static double component_rate(mo_growth *g, const mo_model *m, const mo_data *d, int c) {
  int sz = g->cstart[c + 1] - g->cstart[c];
  if (sz > MO_GROWTH_BLOCK_MAX) {
    g->gershgorin++;
    return gershgorin_top(g, m, d, c);
  }
  double top;
  if (sz <= MO_GROWTH_SMALL_MAX) {
    fill_block(g, m, d, c, sz);
    if (same_as_last(g, c, sz)) return g->last_top;
    if (symmetric_top(g, c, sz, &top)) return keep_last(g, c, sz, top);
  }
  int k = size_class(sz), w = 1 << k;
  fill_block(g, m, d, c, w);
  gsl_matrix_view A = gsl_matrix_view_array(g->block, (size_t)w, (size_t)w);
  gsl_vector_complex *ev = g->class_eval[k];
  if (gsl_eigen_nonsymm(&A.matrix, ev, g->class_ws[k]) != 0) {
    g->eig_failures++;
    return gershgorin_top(g, m, d, c);
  }
  double best = -INFINITY;
  for (int i = 0; i < w; ++i) best = fmax(best, GSL_REAL(gsl_vector_complex_get(ev, (size_t)i)));
  return best;
}

/* K and its components at (t, y), and each component's rate. */
static void local_solve(mo_growth *g, const mo_model *m, mo_data *d, double t, const double *y) {
  g->solves++;
  g->t_solved = t;
  g->last_size = 0;
  mark_k(g, m);
  split_components(g, m);
  evaluate_k(g, m, d, t, y);
  g->lambda = 0.0;
  for (int c = 0; c < g->ncomp; ++c) {
    double rate = component_rate(g, m, d, c);
    for (int q = g->cstart[c]; q < g->cstart[c + 1]; ++q) g->rate[g->klist[q]] = rate;
    g->lambda = fmax(g->lambda, rate);
  }
}

/* Each falling actuator's episode grows by its component's rate over the step; the largest is kept. */
static void grow_episodes(mo_growth *g, const mo_model *m, const double *y, double t0, double t_prev, double t) {
  for (int a = 0; a < g->nfall; ++a) {
    int f = g->fall[a];
    double rate = g->rate[f] > 0.0 ? g->rate[f] : 0.0;
    if (isnan(g->episode_from[f])) g->episode_from[f] = t_prev - t0;
    g->episode[f] += rate * (t - t_prev);
    g->rate_max = fmax(g->rate_max, rate);
    if (g->episode[f] > g->efolds) {
      int new_episode = g->from != g->episode_from[f] || g->twin_a != f;
      g->efolds = g->episode[f];
      g->from = g->episode_from[f];
      g->to = t - t0;
      note_twin_local(g, m, y, f, new_episode);
    }
  }
}

static void local_step(mo_growth *g, const mo_model *m, mo_data *d, double t0, double t_prev, double t, const double *y) {
  int changed = collect_falling(g, m, y);
  if (g->nfall == 0) return;
  if (changed || local_solve_due(g, m, d, y, t)) local_solve(g, m, d, t, y);
  grow_episodes(g, m, y, t0, t_prev, t);
}

void mo_growth_step(mo_growth *g, const mo_model *m, mo_data *d, double t0, double t_prev, double t, const double *y) {
  if (!g->computed || !(t > t_prev)) return;
  if (g->local) local_step(g, m, d, t0, t_prev, t, y);
  else exact_step(g, m, d, t0, t_prev, t, y, mo_system_rhs(m, d, t, y, g->f) == 0);
}
