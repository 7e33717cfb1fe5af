/*
 * engine/model.c: compile a spec into an immutable model (see
 * engine/model.h), in the phases mo_model_build names: unique ids, the
 * restrictors' ends, rigid groups (union-find over "none" links), the
 * actuators' kinds (pressure-controlled if their rigid group holds a
 * source), waveforms with the scene period and its corners, the imposed
 * pressures against the curves, active edges (restrictors with a dynamic
 * end), reachability of every dynamic actuator from an imposed pressure,
 * root functions at the unstable regions of dynamic actuators' curves, the
 * cilium, array and carpet, and the resolved solver settings.
 *
 * Ids are looked up in a hash map (base/idmap.h) and reachability is a
 * union-find, so compiling is linear in the size of the network (patterns
 * make networks of up to MO_PATTERN_MAX_ELEMENTS actuators).  Every
 * message about an element is at the element's origin (load/spec.h):
 * "restrictors[3].from" for one written by hand, the template for one a
 * pattern generated ("patterns[0].tube"), with its id in the text.
 */
#include "engine/model.h"
#include "engine/sparse.h"
#include "engine/tree.h"
#include "engine/system.h"
#include "engine/record.h"

#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/steppers/method.h"
#include "engine/steppers/choose.h"
#include "engine/periodic.h"
#include "base/idmap.h"
#include "base/suggest.h"
#include "load/scene.h"

static int uf_find(int *parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

static void uf_union(int *parent, int a, int b) {
  a = uf_find(parent, a);
  b = uf_find(parent, b);
  if (a != b) parent[b < a ? a : b] = b < a ? b : a;
}

void mo_model_free(mo_model *m) {
  if (!m) return;
  free(m->name);
  free(m->file);
  for (int i = 0; i < m->nsrc; ++i) {
    if (m->src_id) free(m->src_id[i]);
    if (m->wf) mo_waveform_free(m->wf[i]);
  }
  free(m->src_id);
  free(m->wf);
  for (int i = 0; m->act && i < m->nact; ++i) {
    free((char *)m->act[i].id);
    mo_curve_free(m->act[i].curve);
  }
  free(m->act);
  free(m->dyn_act);
  free(m->dyn_curve);
  free(m->dyn_vlo);
  free(m->dyn_vhi);
  free(m->pc_act);
  free(m->edge);
  for (int i = 0; i < m->nres; ++i) free(m->res_id ? m->res_id[i] : NULL);
  free(m->res_id);
  free(m->corner);
  free(m->corner_jump);
  free(m->root_dyn);
  free(m->root_v);
  free(m->root_kind);
  free(m->root_branch);
  free(m->cilium.act);
  free(m->cilium.length);
  free(m->array.act);
  mo_record_free(&m->record);
  mo_csr_free(&m->jac);
  free(m->path_dyn);
  free(m->carpet.base);
  free(m->carpet.tip);
  mo_warnings_free(&m->warn);
  free(m);
}

int mo_model_actuator(const mo_model *m, const char *id) {
  for (int i = 0; i < m->nact; ++i)
    if (strcmp(m->act[i].id, id) == 0) return i;
  return -1;
}

int mo_model_source(const mo_model *m, const char *id) {
  for (int i = 0; i < m->nsrc; ++i)
    if (strcmp(m->src_id[i], id) == 0) return i;
  return -1;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Node numbering: sources 0..nsrc-1, then actuators. */
static const char *node_id(const mo_spec *s, int node) {
  return node < s->nsrc ? s->src[node].id : s->act[node - s->nsrc].id;
}

static const mo_spec_origin *node_origin(const mo_spec *s, int node) {
  return node < s->nsrc ? &s->src[node].at : &s->act[node - s->nsrc].at;
}

#define SFAIL(path, key, ...) mo_spec_fail(s, err, MO_ESCENE, path, key, __VA_ARGS__)

/* Corners of waveform w over the scene period T, at most (its period repeats T / period times). */
static double corners_per_scene_period(const mo_waveform *w, double T) { return nearbyint(T / w->period) * (double)(w->n - 1); }

/* A source much faster than the longest one would need more corners than
 * can be stored or stepped through: refuse it, naming it. */
static int check_corner_count(const mo_spec *s, const mo_model *m, double T, int longest, mo_error *err) {
  double total = 0.0, worst = 0.0;
  int iw = 0;
  for (int i = 0; i < s->nsrc; ++i) {
    double c = corners_per_scene_period(m->wf[i], T);
    total += c;
    if (c > worst) {
      worst = c;
      iw = i;
    }
  }
  if (total <= MO_MAX_CORNERS) return MO_OK;
  return mo_spec_elem_fail(s, err, &s->src[iw].at, "waveform",
                           "period %g s repeats %.3g times in the scene period %g s (of source '%s'): %.3g corners per "
                           "scene period, expected at most %g (periods closer to the longest one)",
                           m->wf[iw]->period, T / m->wf[iw]->period, T, s->src[longest].id, total, (double)MO_MAX_CORNERS);
}

static int compile_waveforms(const mo_spec *s, mo_model *m, mo_error *err) {
  int st0;
  m->src_id = calloc((size_t)s->nsrc, sizeof *m->src_id);
  m->wf = calloc((size_t)s->nsrc, sizeof *m->wf);
  if (!m->src_id || !m->wf) return mo_fail(err, MO_ENOMEM, "out of memory");
  m->nsrc = s->nsrc;
  double T = 0.0;
  int longest = 0;
  for (int i = 0; i < s->nsrc; ++i) {
    const mo_spec_waveform *w = &s->src[i].wf;
    m->src_id[i] = strdup(s->src[i].id);
    if (!m->src_id[i]) return mo_fail(err, MO_ENOMEM, "out of memory");
    mo_error e2;
    int st = w->shape == MO_SHAPE_TRAPEZOID
                 ? mo_waveform_trapezoid(&w->trap, &m->wf[i], &e2)
                 : mo_waveform_points(w->npoints, w->pt, w->pp, w->delay, &m->wf[i], &e2);
    if (st == MO_ENOMEM) return mo_fail(err, st, "%s", e2.msg);
    if (st != MO_OK) return mo_spec_elem_fail(s, err, &s->src[i].at, "waveform", "%s", e2.msg);
    if (m->wf[i]->period > T) {
      T = m->wf[i]->period;
      longest = i;
    }
  }
  for (int i = 0; i < s->nsrc; ++i) {
    double r = T / m->wf[i]->period;
    if (fabs(r - nearbyint(r)) > MO_PERIOD_RATIO_TOL * r)
      return mo_spec_elem_fail(s, err, &s->src[i].at, "waveform",
                               "period %g s does not divide the scene period %g s (of source '%s'), expected periods that divide the longest one",
                               m->wf[i]->period, T, s->src[longest].id);
  }
  m->drive_period = T;
  m->period_multiple = s->sim.period_multiple > 1 ? s->sim.period_multiple : 1;
  T *= m->period_multiple;
  if ((st0 = check_corner_count(s, m, T, longest, err)) != MO_OK) return st0;
  m->period = T;
  /* corners of all sources over one (multiple) scene period, merged */
  int total = 0;
  for (int i = 0; i < s->nsrc; ++i) total += mo_waveform_corners(m->wf[i], 0.0, T, NULL, 0);
  m->corner = malloc((size_t)(total + 1) * sizeof *m->corner);
  if (!m->corner) return mo_fail(err, MO_ENOMEM, "out of memory");
  int n = 0;
  m->corner[n++] = 0.0;
  for (int i = 0; i < s->nsrc; ++i)
    n += mo_waveform_corners(m->wf[i], 0.0, T, m->corner + n, total + 1 - n);
  qsort(m->corner, (size_t)n, sizeof *m->corner, cmp_double);
  int u = 0;
  for (int i = 0; i < n; ++i)
    if (u == 0 || m->corner[i] - m->corner[u - 1] > MO_TIME_RESOLUTION * T) m->corner[u++] = m->corner[i];
  m->ncorner = u;
  m->corner_jump = calloc((size_t)u, 1);
  if (!m->corner_jump) return mo_fail(err, MO_ENOMEM, "out of memory");
  for (int j = 1; j < u; ++j)
    m->corner_jump[j] = (unsigned char)mo_system_source_jumps(m, m->corner[j - 1], m->corner[j], j + 1 < u ? m->corner[j + 1] : T);
  return MO_OK;
}

static int compile_roots(mo_model *m, mo_error *err) {
  int n = 0;
  for (int d = 0; d < m->ndyn; ++d) {
    const mo_curve *c = m->act[m->dyn_act[d]].curve;
    for (int b = 0; b < c->nbranch; ++b) n += isfinite(c->branch[b].v_lo) + isfinite(c->branch[b].v_hi);
  }
  m->nroot = n;
  if (n == 0) return MO_OK;
  m->root_dyn = malloc((size_t)n * sizeof *m->root_dyn);
  m->root_v = malloc((size_t)n * sizeof *m->root_v);
  m->root_kind = malloc((size_t)n * sizeof *m->root_kind);
  m->root_branch = malloc((size_t)n * sizeof *m->root_branch);
  if (!m->root_dyn || !m->root_v || !m->root_kind || !m->root_branch) return mo_fail(err, MO_ENOMEM, "out of memory");
  int k = 0;
  for (int d = 0; d < m->ndyn; ++d) {
    const mo_curve *c = m->act[m->dyn_act[d]].curve;
    for (int b = 0; b < c->nbranch; ++b) {
      if (isfinite(c->branch[b].v_lo)) {
        m->root_dyn[k] = d;
        m->root_v[k] = c->branch[b].v_lo;
        m->root_branch[k] = b;
        m->root_kind[k++] = -1;
      }
      if (isfinite(c->branch[b].v_hi)) {
        m->root_dyn[k] = d;
        m->root_v[k] = c->branch[b].v_hi;
        m->root_branch[k] = b;
        m->root_kind[k++] = +1;
      }
    }
  }
  return MO_OK;
}

/* Each ODE component's volume bounds for the divergence check (engine/sim.c):
 * ten volume ranges beyond its curve's table, per component in one array so
 * that the check after every step reads no actuator. */
#define MO_DIVERGED_RANGES 10.0

static int compile_bounds(mo_model *m, mo_error *err) {
  size_t n = (size_t)(m->ndyn > 0 ? m->ndyn : 1);
  m->dyn_vlo = malloc(n * sizeof *m->dyn_vlo);
  m->dyn_vhi = malloc(n * sizeof *m->dyn_vhi);
  if (!m->dyn_vlo || !m->dyn_vhi) return mo_fail(err, MO_ENOMEM, "out of memory");
  for (int d = 0; d < m->ndyn; ++d) {
    const mo_curve *c = m->dyn_curve[d];
    double range = m->act[m->dyn_act[d]].vscale;
    m->dyn_vlo[d] = c->v[0] - MO_DIVERGED_RANGES * range;
    m->dyn_vhi[d] = c->v[c->n - 1] + MO_DIVERGED_RANGES * range;
  }
  return MO_OK;
}

/* "did you mean" over the scene's node ids: sources (if sources) and actuators. */
static void suggest_node(const mo_spec *s, int sources, const char *id, char *msg, size_t cap) {
  int n = (sources ? s->nsrc : 0) + s->nact, k = 0;
  const char **ids = malloc((size_t)(n > 0 ? n : 1) * sizeof *ids);
  if (!ids) return;
  for (int i = 0; sources && i < s->nsrc; ++i) ids[k++] = s->src[i].id;
  for (int i = 0; i < s->nact; ++i) ids[k++] = s->act[i].id;
  mo_suggest_append(msg, cap, id, ids, n);
  free(ids);
}

/* The actuator id at path of a kinematic block: known, with a curvature curve (use: what it is for). */
static int kin_actuator(const mo_spec *s, const mo_model *m, const mo_idmap *nodes, const char *path, const char *id,
                        const char *use, mo_error *err, int *a) {
  int node = mo_idmap_get(nodes, id);
  *a = node >= s->nsrc ? node - s->nsrc : -1;
  if (*a < 0) {
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "unknown actuator '%.200s', expected an actuator id", id);
    suggest_node(s, 0, id, msg, sizeof msg);
    return SFAIL(path, 0, "%s", msg);
  }
  if (!m->act[*a].curve->kappa)
    return SFAIL(path, 0, "actuator '%s' has a curve without a kappa column, expected a curvature-volume curve%s", id, use);
  return MO_OK;
}

static int compile_cilium(const mo_spec *s, mo_model *m, const mo_idmap *nodes, int *seen, mo_error *err) {
  const mo_spec_cilium *ci = &s->cilium;
  m->cilium.act = malloc((size_t)ci->nseg * sizeof *m->cilium.act);
  m->cilium.length = malloc((size_t)ci->nseg * sizeof *m->cilium.length);
  if (!m->cilium.act || !m->cilium.length) return mo_fail(err, MO_ENOMEM, "out of memory");
  m->cilium.nseg = ci->nseg;
  m->cilium.gap = ci->gap;
  m->cilium.channel_height = ci->channel_height;
  for (int i = 0; i < ci->nseg; ++i) {
    char path[64];
    snprintf(path, sizeof path, "cilium.segments[%d]", i);
    int a, st = kin_actuator(s, m, nodes, path, ci->segments[i], " for a cilium segment", err, &a);
    if (st != MO_OK) return st;
    if (seen[a] >= 0) return SFAIL(path, 0, "actuator '%s' is already segment %d, expected each actuator once", ci->segments[i], seen[a]);
    seen[a] = i;
    m->cilium.act[i] = a;
    m->cilium.length[i] = ci->seg_length[i];
  }
  return MO_OK;
}

static int compile_array(const mo_spec *s, mo_model *m, const mo_idmap *nodes, int *seen, mo_error *err) {
  const mo_spec_array *ar = &s->array;
  m->array.act = malloc((size_t)ar->n * sizeof *m->array.act);
  if (!m->array.act) return mo_fail(err, MO_ENOMEM, "out of memory");
  m->array.n = ar->n;
  m->array.spacing = ar->spacing;
  m->array.segment_length = ar->segment_length;
  for (int i = 0; i < ar->n; ++i) {
    char path[64];
    if (ar->by_pattern) /* one string, the pattern's id */
      snprintf(path, sizeof path, "array.actuators");
    else
      snprintf(path, sizeof path, "array.actuators[%d]", i);
    int a, st = kin_actuator(s, m, nodes, path, ar->actuators[i], "", err, &a);
    if (st != MO_OK) return st;
    if (seen[a] >= 0) return SFAIL(path, 0, "actuator '%s' is already at position %d, expected each actuator once", ar->actuators[i], seen[a]);
    seen[a] = i;
    m->array.act[i] = a;
  }
  return MO_OK;
}

static int compile_carpet(const mo_spec *s, mo_model *m, const mo_idmap *nodes, int *seen, mo_error *err) {
  const mo_spec_carpet *cp = &s->carpet;
  int n = cp->rows * cp->cols;
  m->carpet.base = malloc((size_t)n * sizeof *m->carpet.base);
  m->carpet.tip = malloc((size_t)n * sizeof *m->carpet.tip);
  if (!m->carpet.base || !m->carpet.tip) return mo_fail(err, MO_ENOMEM, "out of memory");
  m->carpet.rows = cp->rows;
  m->carpet.cols = cp->cols;
  m->carpet.spacing = cp->spacing;
  m->carpet.row_spacing = cp->row_spacing;
  m->carpet.seg_length[0] = cp->seg_length[0];
  m->carpet.seg_length[1] = cp->seg_length[1];
  m->carpet.gap = cp->gap;
  m->carpet.channel_height = cp->channel_height;
  static const char *const part[2] = {"base", "tip"};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2; ++j) {
      char path[96];
      const char *id = j ? cp->tip[i] : cp->base[i];
      if (cp->at.pattern >= 0) /* generated: the pattern's template of the segment */
        snprintf(path, sizeof path, "%s.%s", cp->at.path, part[j]);
      else
        snprintf(path, sizeof path, "carpet.cilia[%d][%d]", i, j);
      int a, st = kin_actuator(s, m, nodes, path, id, " for a cilium segment", err, &a);
      if (st != MO_OK) return st;
      if (seen[a] >= 0)
        return SFAIL(path, 0, "actuator '%s' is already the %s of cilium %d (row %d, column %d, 0-based row-major index), expected each actuator once in the carpet",
                     id, part[seen[a] % 2], seen[a] / 2, seen[a] / 2 / cp->cols + 1, seen[a] / 2 % cp->cols + 1);
      seen[a] = 2 * i + j;
      (j ? m->carpet.tip : m->carpet.base)[i] = a;
    }
  return MO_OK;
}

/* The cilium, the array and the carpet, each naming every actuator at most once. */
static int compile_kinematics(const mo_spec *s, mo_model *m, const mo_idmap *nodes, mo_error *err) {
  int *seen = malloc((size_t)(m->nact > 0 ? m->nact : 1) * sizeof *seen);
  if (!seen) return mo_fail(err, MO_ENOMEM, "out of memory");
  int st = MO_OK;
  const int present[3] = {s->cilium.present, s->array.present, s->carpet.present};
  for (int k = 0; k < 3 && st == MO_OK; ++k) {
    if (!present[k]) continue;
    for (int i = 0; i < m->nact; ++i) seen[i] = -1;
    st = k == 0 ? compile_cilium(s, m, nodes, seen, err)
                : k == 1 ? compile_array(s, m, nodes, seen, err) : compile_carpet(s, m, nodes, seen, err);
  }
  free(seen);
  return st;
}

/*
 * "linear_solver": "auto" from the size, the bandwidth and the shape of the
 * Jacobian's pattern.  Measured with `morpho bench scale --crossover --runs 2`
 * (CPU time per step of one cycle, cvode-bdf at rtol 1e-7, best of 2, the
 * solvers in turn at every N; 2-core VM, idle), in us per step:
 *
 *     N            4     8    16    32    64    128    256
 *     chain dense  1.19  1.45  2.34  5.08 15.8   53.6  195
 *           band   1.20  1.40  1.96  3.17  5.76  10.1   19.8
 *           KLU    1.20  1.38  1.89  2.92  5.16   9.02  17.5
 *           tree   1.15  1.34  1.84  2.84  5.06   8.82  17.0
 *     tree  dense  1.19  1.58  2.58  6.29 22.9   99.6  490
 *           band   1.21  1.59  2.50  5.78 19.3   86.9  422
 *           KLU    1.20  1.47  1.95  2.89  4.88   7.70  14.4
 *           tree   1.13  1.35  1.79  2.72  4.54   6.98  13.2
 *
 * Up to N = 8 all are within 5-10 % (the right-hand side and the vector
 * operations dominate) and dense is kept there: it needs no pattern and is
 * what the paper's scenes have always used.  From 16 dense, and on a tree's
 * wide band also band, grow as N^2-N^3, while KLU and the tree solver stay
 * linear.  On a forest (no loop of restrictors: chains, trees, carpets) the
 * tree solver (engine/tree.h) is 2-9 % faster than KLU at every N (3 % at
 * N = 256 of a chain, 9 % of a tree) and the band solver 7-14 % slower than
 * KLU from 16 on.  (Measured before the tree solver, band beat KLU by 8 % at
 * N = 32 on a loaded machine; idle it no longer does, and a tridiagonal
 * pattern, the only one narrow enough to have used it, is a chain: a
 * forest.)  So: dense up to 8, the tree solver on forests, KLU on every
 * other pattern; band is never chosen.
 */
#define MO_LINSOL_DENSE_MAX 8     /* dense up to this N: no solver is measurably faster */
int mo_model_auto_linsol(int n, int forest) {
  if (n <= MO_LINSOL_DENSE_MAX) return MO_LINSOL_DENSE;
  return forest ? MO_LINSOL_TREE : MO_LINSOL_SPARSE;
}

/* cvode-bdf-dq's Jacobian is CVODE's own difference quotient, which fills
 * dense and band matrices only: "auto" then keeps to those (band where the
 * band is narrow against N, the rule before the sparse solver). */
#define MO_DQ_BAND_MIN_N 16
static int auto_linsol_dq(int n, int mu, int ml) {
  return n >= MO_DQ_BAND_MIN_N && mu + ml + 1 <= n / 4 ? MO_LINSOL_BAND : MO_LINSOL_DENSE;
}

/* The Jacobian's pattern (once per model), its bandwidths and the linear solver. */
static int compile_linear_solver(const mo_spec *s, mo_model *m, mo_error *err) {
  mo_settings *st = &m->set;
  int r = mo_csr_build(&m->jac, m->ndyn, mo_system_jacobian_calls, m, err);
  if (r != MO_OK) return r;
  /* the band solver stores a symmetric band: the network's pattern is symmetric */
  st->mu = st->ml = m->jac.mu > m->jac.ml ? m->jac.mu : m->jac.ml;
  int chosen = mo_linsol_parse(s->sim.linear_solver);
  int dq = st->method == MO_METHOD_CVODE_BDF_DQ;
  int forest = mo_csr_is_forest(&m->jac);
  if (forest < 0) return mo_fail(err, MO_ENOMEM, "out of memory");
  if (dq && (chosen == MO_LINSOL_SPARSE || chosen == MO_LINSOL_TREE))
    return SFAIL("simulate.linear_solver", 0, "\"%s\" needs the analytic Jacobian, which method %s does not use, "
                 "expected \"auto\", \"dense\" or \"band\" (or method cvode-bdf)", mo_linsol_name(chosen),
                 mo_method_name(st->method));
  if (chosen == MO_LINSOL_TREE && !forest)
    return SFAIL("simulate.linear_solver", 0, "\"tree\" needs a network whose actuators are joined without a loop, "
                 "and this one has a loop of restrictors, expected \"auto\", \"sparse\", \"band\" or \"dense\"");
  if (chosen >= 0) st->linsol = chosen;
  else st->linsol = dq ? auto_linsol_dq(m->ndyn, st->mu, st->ml) : mo_model_auto_linsol(m->ndyn, forest);
  return MO_OK;
}

/* The least absolute tolerance, as a fraction of the smallest curve volume
 * range.  Far below the rounding of the volumes (1e-16 of the range) atol
 * only makes the error control relative: at 1e-40 m^3 the Fig. 4 array,
 * configuration 4, the stiff chain and chain-64 (1.75e-6 m^3 ranges) all
 * ran, at 1e-60 chain-64 failed at t = 0 (CV_ERR_FAILURE), at 1e-200 and
 * 1e-300 all but configuration 4 did.  From MO_RTOL_MAX of the range it
 * passes errors of the size of the motion, as rtol does. */
#define MO_ATOL_MIN_OF_RANGE 1e-30

static int compile_settings(const mo_spec *s, mo_model *m, int level, mo_error *err) {
  const mo_spec_simulate *ss = &s->sim;
  mo_settings *st = &m->set;
  st->method_auto = !strcmp(ss->method, "auto");
  st->method_failed = -1;
  st->method = st->method_auto ? MO_METHOD_CVODE_BDF : mo_method_parse(ss->method); /* auto: chosen after compilation */
  if (st->method < 0) {
    char msg[MO_ERROR_MAX];
    snprintf(msg, sizeof msg, "unknown method '%.100s', expected auto or one of %s", ss->method, mo_method_names());
    mo_suggest_append(msg, sizeof msg, ss->method, mo_method_name_list(), MO_METHOD_COUNT);
    return SFAIL("simulate.method", 0, "%s", msg);
  }
  st->rtol = ss->rtol > 0.0 ? ss->rtol : MO_DEFAULT_RTOL;
  double vmin = INFINITY;
  for (int i = 0; i < m->nact; ++i)
    if (m->act[i].vscale < vmin) vmin = m->act[i].vscale;
  /* default atol: rtol times the smallest curve volume range, so that error
   * control is relative to the scale on which actuators move */
  st->atol = ss->atol > 0.0 ? ss->atol : st->rtol * vmin;
  if (ss->atol > 0.0 && !(ss->atol >= MO_ATOL_MIN_OF_RANGE * vmin && ss->atol < MO_RTOL_MAX * vmin))
    return SFAIL("simulate.atol", 0,
                 "is %g m^3, outside the tolerances that control the error, expected %g <= atol < %g m^3 "
                 "(%g to %g of the smallest curve volume range, %g m^3)",
                 ss->atol, MO_ATOL_MIN_OF_RANGE * vmin, MO_RTOL_MAX * vmin, MO_ATOL_MIN_OF_RANGE, MO_RTOL_MAX, vmin);
  st->corner_reinit = ss->corner_reinit;
  st->corner_stop = ss->corner_stop;
  st->mass_balance = ss->mass_balance;
  st->periodic_tighten = ss->periodic_tighten;
  if (!st->corner_stop) st->corner_reinit = 0;
  /* Without stop times an integrator whose step has grown over a hold can
   * step over a whole ramp it never sampled (a silently wrong answer): the
   * default then caps the step at the shortest corner-to-corner segment. */
  st->max_step = INFINITY;
  if (ss->max_step > 0.0) {
    st->max_step = ss->max_step;
  } else if (!st->corner_stop) {
    for (int j = 0; j < m->ncorner; ++j) {
      double len = (j + 1 < m->ncorner ? m->corner[j + 1] : m->period) - m->corner[j];
      if (len > 0.0 && len < st->max_step) st->max_step = len;
    }
  }
  st->max_cycles = ss->max_cycles;
  st->periodic = ss->periodic;
  st->shoot_start = ss->shoot_start;
  st->shoot_settled = ss->shoot_start == MO_SHOOT_START_SETTLED;
  st->periodic_tol = ss->periodic_tol;
  st->samples = ss->samples;
  /* over k drive periods the analysis keeps its resolution per drive period */
  int k = m->period_multiple;
  st->analysis_samples = ss->analysis_samples * k;
  st->analysis_substeps = ss->analysis_substeps;
  st->analysis_fine = ss->analysis_fine * k;
  st->sample_dv = ss->sample_dv;
  st->analysis_tol = ss->analysis_tol;
  st->snap_path_points = ss->snap_path_points;
  st->fixed_step = ss->fixed_step > 0.0 ? ss->fixed_step : m->drive_period / 20000.0;
  st->max_steps = ss->max_steps > INT_MAX / k ? INT_MAX : ss->max_steps * k;
  st->model_level = level;
  st->strict = ss->strict;
  st->allow_unconverged = ss->allow_unconverged;
  return compile_linear_solver(s, m, err);
}

/* A step bound that cannot cover one period within max_steps steps makes
 * every run fail with too much work: bad input, located at its setting (a
 * max_step of 1e-300 s failed at t = 5e-294 s, exit 1).  After the method
 * is chosen: only fixed-step methods take fixed_step. */
static int check_step_limit(const mo_spec *s, const mo_model *m, const char *path, double h, mo_error *err) {
  double least = m->period / (double)m->set.max_steps;
  if (!(h > 0.0) || h >= least) return MO_OK;
  return SFAIL(path, 0, "is %g s: the %g s period takes more than max_steps (%d) steps, expected at least %g s", h, m->period,
               m->set.max_steps, least);
}

static int check_step_limits(const mo_spec *s, const mo_model *m, mo_error *err) {
  int st = check_step_limit(s, m, "simulate.max_step", s->sim.max_step, err);
  if (st == MO_OK && !mo_method_adaptive(m->set.method)) st = check_step_limit(s, m, "simulate.fixed_step", s->sim.fixed_step, err);
  return st;
}

/* Scratch of one compilation. */
typedef struct compile_ctx {
  const mo_spec *s;
  mo_model *m;
  int level;
  mo_error *err;
  int nn;          /* nodes: sources 0..nsrc-1, then actuators */
  int *parent;     /* union-find over rigid links */
  int *group_src;  /* the source of each rigid group's root, or -1 */
  int *group_size; /* nodes in each group */
  int *node_res;   /* the two end nodes of each restrictor */
  int *reach;      /* dynamic actuator reached from an imposed pressure */
  mo_idmap *nodes; /* node of each source and actuator id */
} compile_ctx;

#define CFAIL(c, path, key, ...) mo_spec_fail((c)->s, (c)->err, MO_ESCENE, path, key, __VA_ARGS__)

/* Where an element was written, for a message about another one: "actuators[0] (line 9, column 5)". */
static void describe_origin(const mo_spec *s, const mo_spec_origin *at, char *buf, size_t len) {
  int gen = at->pattern >= 0 && at->pattern < s->npat;
  const char *path = gen ? s->pat[at->pattern].at.path : at->path;
  mo_loc loc = gen ? s->pat[at->pattern].at.loc : at->loc;
  int w = snprintf(buf, len, "%s%s", gen ? "pattern " : "", path);
  if (w >= 0 && (size_t)w < len && loc.line > 0) snprintf(buf + w, len - (size_t)w, " (line %d, column %d)", loc.line, loc.col);
}

/* A duplicate id: at the later element (a generated one at its pattern's id), naming the first. */
static int fail_duplicate(compile_ctx *c, const mo_spec_origin *now, const mo_spec_origin *first, const char *what,
                          const char *id, const char *expected) {
  char before[256];
  describe_origin(c->s, first, before, sizeof before);
  if (now->pattern >= 0) {
    char p[64];
    snprintf(p, sizeof p, "patterns[%d].id", now->pattern);
    return CFAIL(c, p, 0, "generates %s '%s', which %s has too, expected %s", what, id, before, expected);
  }
  return mo_spec_elem_fail(c->s, c->err, now, "id", "duplicate %s '%s', also %s, expected %s", what, id, before, expected);
}

/* Ids unique among sources and actuators (indexed for the phases that look them up) and among restrictors. */
static int check_unique_ids(compile_ctx *c) {
  const mo_spec *s = c->s;
  if (!(c->nodes = mo_idmap_make(c->nn))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (int i = 0; i < c->nn; ++i) {
    int j = mo_idmap_put(c->nodes, node_id(s, i), i);
    if (j == MO_IDMAP_NOMEM) return mo_fail(c->err, MO_ENOMEM, "out of memory");
    if (j >= 0)
      return fail_duplicate(c, node_origin(s, i), node_origin(s, j), "id", node_id(s, i), "ids unique among sources and actuators");
  }
  mo_idmap *res = mo_idmap_make(s->nres);
  int st = res ? MO_OK : mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (int i = 0; i < s->nres && st == MO_OK; ++i) {
    int j = mo_idmap_put(res, s->res[i].id, i);
    if (j == MO_IDMAP_NOMEM) st = mo_fail(c->err, MO_ENOMEM, "out of memory");
    else if (j >= 0) st = fail_duplicate(c, &s->res[i].at, &s->res[j].at, "restrictor id", s->res[i].id, "unique restrictor ids");
  }
  mo_idmap_free(res);
  return st;
}

static int resolve_restrictor_ends(compile_ctx *c) {
  const mo_spec *s = c->s;
  for (int r = 0; r < s->nres; ++r) {
    const mo_spec_restrictor *R = &s->res[r];
    int a = mo_idmap_get(c->nodes, R->from), b = mo_idmap_get(c->nodes, R->to);
    if (a < 0 || b < 0) {
      const char *id = a < 0 ? R->from : R->to;
      char msg[MO_ERROR_MAX];
      snprintf(msg, sizeof msg, "unknown node '%.200s', expected the id of a source or an actuator", id);
      suggest_node(s, 1, id, msg, sizeof msg);
      return mo_spec_elem_fail(s, c->err, &R->at, a < 0 ? "from" : "to", "%s", msg);
    }
    if (a == b) return mo_spec_elem_fail(s, c->err, &R->at, "to", "joins '%s' to itself, expected two different nodes", R->to);
    c->node_res[2 * r] = a;
    c->node_res[2 * r + 1] = b;
  }
  return MO_OK;
}

/* Union-find over rigid links (level 0 makes every restrictor rigid), and
 * the one source a group may hold. */
static int group_rigid_nodes(compile_ctx *c) {
  const mo_spec *s = c->s;
  for (int i = 0; i < c->nn; ++i) c->parent[i] = i;
  for (int r = 0; r < s->nres; ++r)
    if (s->res[r].law == MO_LAW_NONE || c->level == 0) uf_union(c->parent, c->node_res[2 * r], c->node_res[2 * r + 1]);
  for (int i = 0; i < c->nn; ++i) c->group_src[i] = -1;
  for (int i = 0; i < c->nn; ++i) {
    int g = uf_find(c->parent, i);
    c->group_size[g]++;
    if (i >= s->nsrc) continue;
    if (c->group_src[g] >= 0)
      return mo_spec_elem_fail(s, c->err, &s->src[i].at, NULL,
                               "source '%s' is joined rigidly to source '%s'%s, expected at most one source per rigidly connected group",
                               s->src[i].id, s->src[c->group_src[g]].id,
                               c->level == 0 ? " (model level 0 makes every restrictor rigid)" : " (law \"none\")");
    c->group_src[g] = i;
  }
  return MO_OK;
}

/* Each actuator: pressure-controlled if its rigid group holds a source,
 * else dynamic (a rigid group of actuators without a source is an error). */
static int classify_actuators(compile_ctx *c) {
  const mo_spec *s = c->s;
  mo_model *m = c->m;
  m->act = calloc((size_t)s->nact, sizeof *m->act);
  m->dyn_act = malloc((size_t)s->nact * sizeof *m->dyn_act);
  m->dyn_curve = malloc((size_t)s->nact * sizeof *m->dyn_curve);
  m->pc_act = malloc((size_t)s->nact * sizeof *m->pc_act);
  if (!m->act || !m->dyn_act || !m->dyn_curve || !m->pc_act) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  m->nact = s->nact;
  for (int i = 0; i < s->nact; ++i) {
    mo_actuator *a = &m->act[i];
    a->id = strdup(s->act[i].id);
    if (!a->id) return mo_fail(c->err, MO_ENOMEM, "out of memory");
    a->curve = mo_curve_retain(s->act[i].curve);
    a->vscale = mo_curve_volume_range(a->curve);
    a->v0 = s->act[i].has_initial ? s->act[i].initial_volume : 0.0;
    a->has_v0 = s->act[i].has_initial;
    a->V0 = s->act[i].gas_volume > 0.0 ? s->act[i].gas_volume : s->unpressurised_volume;
    int g = uf_find(c->parent, s->nsrc + i);
    if (c->group_src[g] >= 0) {
      a->kind = MO_ACT_PRESSURE;
      a->src = c->group_src[g];
      a->dyn = -1;
      m->pc_act[m->npc++] = i;
    } else if (c->group_size[g] > 1) {
      return mo_spec_elem_fail(s, c->err, &s->act[i].at, NULL,
                               "'%s' is joined rigidly (law \"none\") to other actuators but to no source, expected a rigid group to contain a pressure source",
                               a->id);
    } else {
      a->kind = MO_ACT_DYNAMIC;
      a->src = -1;
      a->dyn = m->ndyn;
      m->dyn_curve[m->ndyn] = a->curve;
      m->dyn_act[m->ndyn++] = i;
    }
  }
  return MO_OK;
}

/* A given initial volume outside the divergence bounds (compile_bounds),
 * where the check after every step would stop the run at t = 0, is bad
 * input, located at the number: 1e300 m^3 failed every method (exit 1). */
static int check_initial_volumes(const compile_ctx *c) {
  const mo_model *m = c->m;
  for (int d = 0; d < m->ndyn; ++d) {
    int i = m->dyn_act[d];
    const mo_actuator *a = &m->act[i];
    if (!a->has_v0 || (a->v0 >= m->dyn_vlo[d] && a->v0 <= m->dyn_vhi[d])) continue;
    const mo_curve *cv = a->curve;
    return mo_spec_elem_fail(c->s, c->err, &c->s->act[i].at, "initial_volume",
                             "is %g m^3, beyond %g volume ranges of its curve's table (%g to %g m^3), where a run has "
                             "diverged, expected a volume from %g to %g m^3",
                             a->v0, MO_DIVERGED_RANGES, cv->v[0], cv->v[cv->n - 1], m->dyn_vlo[d], m->dyn_vhi[d]);
  }
  return MO_OK;
}

/* A pressure-controlled actuator needs a stable branch at every imposed pressure. */
static int check_pressure_control(compile_ctx *c) {
  mo_model *m = c->m;
  for (int k = 0; k < m->npc; ++k) {
    const mo_actuator *a = &m->act[m->pc_act[k]];
    const mo_curve *cv = a->curve;
    double pmin, pmax;
    mo_waveform_range(m->wf[a->src], &pmin, &pmax);
    double top = cv->branch[cv->nbranch - 1].p_hi, bottom = cv->branch[0].p_lo;
    if (pmax > top || pmin < bottom)
      return mo_spec_elem_fail(c->s, c->err, &c->s->act[m->pc_act[k]].at, NULL,
                               "pressure-controlled '%s' has no stable state at %g Pa (its curve %s has rising branches only between %g and %g Pa), expected a PV curve that rises at its ends",
                               a->id, pmax > top ? pmax : pmin, cv->name, bottom, top);
  }
  return MO_OK;
}

/* The restrictors with a dynamic end become active edges with their laws. */
static int compile_edges(compile_ctx *c) {
  const mo_spec *s = c->s;
  mo_model *m = c->m;
  m->res_id = calloc((size_t)(s->nres > 0 ? s->nres : 1), sizeof *m->res_id);
  m->edge = calloc((size_t)(s->nres > 0 ? s->nres : 1), sizeof *m->edge);
  if (!m->res_id || !m->edge) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  m->nres = s->nres;
  for (int r = 0; r < s->nres; ++r)
    if (!(m->res_id[r] = strdup(s->res[r].id))) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (int r = 0; r < s->nres; ++r) {
    const mo_spec_restrictor *R = &s->res[r];
    if (R->law == MO_LAW_NONE || c->level == 0) continue;
    int na = c->node_res[2 * r], nb = c->node_res[2 * r + 1];
    int act_a = na >= s->nsrc ? na - s->nsrc : -1, act_b = nb >= s->nsrc ? nb - s->nsrc : -1;
    mo_end ea = {act_a >= 0 ? m->act[act_a].dyn : -1, act_a >= 0 ? m->act[act_a].src : na};
    mo_end eb = {act_b >= 0 ? m->act[act_b].dyn : -1, act_b >= 0 ? m->act[act_b].src : nb};
    if (ea.dyn < 0 && eb.dyn < 0) {
      if (mo_warn(&m->warn, MO_CHECK_RESTRICTOR_INERT, R->id,
                  ea.src == eb.src ? "restrictor '%s' joins two nodes of one rigid group: it carries no flow"
                                   : "restrictor '%s' joins two pressure-controlled nodes: its flow does not affect the motion",
                  R->id) != MO_OK)
        return mo_fail(c->err, MO_ENOMEM, "out of memory");
      continue;
    }
    mo_edge *ed = &m->edge[m->nedge++];
    ed->res = r;
    ed->id = m->res_id[r];
    ed->a = ea;
    ed->b = eb;
    ed->act_a = act_a;
    ed->act_b = act_b;
    mo_law law = R->law;
    /* levels 2 and 3 replace the laws of fixed friction by the regime-aware law */
    if (c->level >= 2 && mo_law_fixed_friction(law)) law = MO_LAW_REGIME;
    ed->law = mo_flow_law_make(law, R->diameter, R->length, &s->fluid, R->dp0);
  }
  return MO_OK;
}

/* Every dynamic actuator must be reachable from an imposed pressure: the
 * components of the edges between dynamic actuators (union-find, so that
 * the check is linear in the network), each fed if one of its edges has an
 * imposed end. */
static int check_reachable(compile_ctx *c) {
  mo_model *m = c->m;
  int *fed = c->reach, *up = malloc((size_t)(m->ndyn > 0 ? m->ndyn : 1) * sizeof *up);
  if (!up) return mo_fail(c->err, MO_ENOMEM, "out of memory");
  for (int d = 0; d < m->ndyn; ++d) up[d] = d;
  for (int e = 0; e < m->nedge; ++e)
    if (m->edge[e].a.dyn >= 0 && m->edge[e].b.dyn >= 0) uf_union(up, m->edge[e].a.dyn, m->edge[e].b.dyn);
  for (int e = 0; e < m->nedge; ++e) {
    int x = m->edge[e].a.dyn, y = m->edge[e].b.dyn;
    if ((x < 0) != (y < 0)) fed[uf_find(up, x >= 0 ? x : y)] = 1;
  }
  int lonely = -1;
  for (int d = 0; d < m->ndyn && lonely < 0; ++d)
    if (!fed[uf_find(up, d)]) lonely = d;
  free(up);
  if (lonely < 0) return MO_OK;
  int i = m->dyn_act[lonely];
  return mo_spec_elem_fail(c->s, c->err, &c->s->act[i].at, NULL,
                           "'%s' is not connected to any pressure source, expected a path of restrictors from a source", m->act[i].id);
}

static int compile_ctx_init(compile_ctx *c, const mo_spec *s, int level, mo_error *err) {
  memset(c, 0, sizeof *c);
  c->s = s;
  c->level = level;
  c->err = err;
  c->nn = s->nsrc + s->nact;
  c->parent = malloc((size_t)c->nn * sizeof *c->parent);
  c->group_src = malloc((size_t)c->nn * sizeof *c->group_src);
  c->group_size = calloc((size_t)c->nn, sizeof *c->group_size);
  c->node_res = malloc((size_t)(s->nres > 0 ? s->nres : 1) * 2 * sizeof *c->node_res);
  c->reach = calloc((size_t)c->nn, sizeof *c->reach);
  c->m = calloc(1, sizeof *c->m);
  if (!c->parent || !c->group_src || !c->group_size || !c->node_res || !c->reach || !c->m)
    return mo_fail(err, MO_ENOMEM, "out of memory");
  mo_model *m = c->m;
  m->name = strdup(s->name);
  m->file = strdup(s->file);
  m->fluid = s->fluid;
  m->unpressurised_volume = s->unpressurised_volume;
  m->auto_tol = s->sim.auto_tol;
  return m->name && m->file ? MO_OK : mo_fail(err, MO_ENOMEM, "out of memory");
}

static void compile_ctx_free(compile_ctx *c) {
  free(c->parent);
  free(c->group_src);
  free(c->group_size);
  free(c->node_res);
  free(c->reach);
  mo_idmap_free(c->nodes);
}

/* "method": "auto": the method from the compiled model (engine/steppers/choose.h). */
static int choose_method(mo_model *m, mo_error *err) {
  mo_method_choice ch;
  int st = mo_method_choose(m, &ch, err);
  if (st != MO_OK) return st;
  m->set.method = ch.method;
  m->set.method_lambda = ch.lambda;
  m->set.method_nstab = ch.n_stab;
  m->set.method_cycles = ch.n_cycles;
  m->set.method_lambda_min = isfinite(ch.lambda_min) ? ch.lambda_min : 0.0;
  snprintf(m->set.method_why, sizeof m->set.method_why, "%s", ch.why);
  return MO_OK;
}

/* "shoot_start": "auto", where "periodic": "shoot" may use it: the settled
 * start when the slowest mode decays over the longest hold (the rule and
 * its measurements: engine/periodic.h). */
static int choose_shoot_start(mo_model *m, mo_error *err) {
  mo_settings *s = &m->set;
  if (s->shoot_start != MO_SHOOT_START_AUTO || s->periodic != MO_PERIODIC_SHOOT || m->ndyn == 0) return MO_OK;
  if (!s->method_auto && m->ndyn <= MO_AUTO_EXPLICIT_MAX_N) { /* else the rate is found (or not computed) */
    mo_method_choice ch;
    int st = mo_method_choose(m, &ch, err);
    if (st != MO_OK) return st;
    s->method_lambda_min = isfinite(ch.lambda_min) ? ch.lambda_min : 0.0;
  }
  double rate = s->method_lambda_min, hold;
  mo_periodic_section(m, &hold);
  double decay = rate * hold;
  s->shoot_settled = decay >= MO_SHOOT_SETTLE_TIME_CONSTANTS;
  if (!(rate > 0.0) && m->ndyn > MO_AUTO_EXPLICIT_MAX_N)
    snprintf(s->shoot_why, sizeof s->shoot_why,
             "the slowest mode is not known (it is computed for up to %d states; this ODE has %d): the trajectory",
             MO_AUTO_EXPLICIT_MAX_N, m->ndyn);
  else if (!(rate > 0.0))
    snprintf(s->shoot_why, sizeof s->shoot_why,
             "the slowest mode is not known (the Jacobian is singular, or every corner state sits at a branch end): "
             "the trajectory");
  else
    snprintf(s->shoot_why, sizeof s->shoot_why,
             "the slowest mode (%.3g 1/s) decays by %.3g time constants over the %.4g s hold before the section "
             "(%s %.3g): the %s", rate, decay, hold, s->shoot_settled ? ">=" : "<",
             MO_SHOOT_SETTLE_TIME_CONSTANTS, s->shoot_settled ? "settled state" : "trajectory");
  return MO_OK;
}

int mo_model_build(const mo_spec *s, int level, mo_model **out, mo_error *err) {
  *out = NULL;
  if (level == MO_LEVEL_SCENE) level = s->sim.model_level < 0 ? 1 : s->sim.model_level;
  if (level < 0 || level > 3) return mo_fail(err, MO_EARG, "fidelity level %d, expected 0, 1, 2, 3 or MO_LEVEL_SCENE", level);
  compile_ctx c;
  int st = compile_ctx_init(&c, s, level, err);
  if (st == MO_OK) st = check_unique_ids(&c);
  if (st == MO_OK) st = resolve_restrictor_ends(&c);
  if (st == MO_OK) st = group_rigid_nodes(&c);
  if (st == MO_OK) st = classify_actuators(&c);
  if (st == MO_OK) st = compile_waveforms(s, c.m, err);
  if (st == MO_OK) st = check_pressure_control(&c);
  if (st == MO_OK) st = compile_edges(&c);
  if (st == MO_OK) st = check_reachable(&c);
  if (st == MO_OK) st = compile_roots(c.m, err);
  if (st == MO_OK) st = compile_bounds(c.m, err);
  if (st == MO_OK) st = check_initial_volumes(&c);
  if (st == MO_OK) st = compile_kinematics(s, c.m, c.nodes, err);
  if (st == MO_OK) st = compile_settings(s, c.m, level, err);
  if (st == MO_OK) st = mo_model_compile_record(s, c.m, err);
  if (st == MO_OK) st = mo_model_compile_paths(c.m, err);
  if (st == MO_OK) mo_model_compile_keep(s, c.m);
  if (st == MO_OK) st = mo_check_model(s, c.node_res, c.m, err);
  if (st == MO_OK && c.m->set.method_auto) st = choose_method(c.m, err);
  if (st == MO_OK) st = check_step_limits(s, c.m, err);
  if (st == MO_OK) st = mo_check_settings(s, c.m, err);
  if (st == MO_OK) st = choose_shoot_start(c.m, err);
  compile_ctx_free(&c);
  if (st != MO_OK) {
    mo_model_free(c.m);
    return st;
  }
  *out = c.m;
  return MO_OK;
}

/* ---- public API (morpho/simulate.h) ------------------------------------------ */

int mo_model_compile(mo_scene *scene, int level, mo_model **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_model_compile: no place for the model (out is NULL)");
  *out = NULL;
  if (!scene) return mo_fail(err, MO_EARG, "mo_model_compile: no scene given");
  mo_spec *spec = NULL;
  int st = mo_scene_spec(scene, &spec, err);
  if (st != MO_OK) return st;
  return mo_model_build(spec, level, out, err);
}

double mo_model_period(const mo_model *m) { return m ? m->period : NAN; }

int mo_model_level(const mo_model *m) { return m ? m->set.model_level : -1; }

int mo_model_actuator_count(const mo_model *m) { return m ? m->nact : 0; }

const char *mo_model_actuator_id(const mo_model *m, int i) { return m && i >= 0 && i < m->nact ? m->act[i].id : NULL; }

int mo_model_state_size(const mo_model *m) { return m ? m->ndyn : 0; }
