/*
 * engine/check.c: the warning registry (engine/check.h) and the checks on a
 * compiled model, in the phases mo_check_model names:
 *  - sizes: every restrictor's bore within [MO_BORE_MIN_M, MO_BORE_MAX_M]
 *    and length up to MO_TUBE_MAX_M, every initial volume within
 *    MO_VOLUME_FAR_FACTOR table ranges of its curve's table;
 *  - topology: a source that no restrictor touches (unless a pattern feeds
 *    the network from delayed copies of it); two identical
 *    restrictors (same ends either way, law, bore, length and core) in
 *    parallel, found by sorting the restrictors by those keys (n log n);
 *    consecutive cilium segments that no restrictor joins, unless each is
 *    fed by a source (pressure-controlled, or a restrictor from a source:
 *    the paper's configuration 1 sequences two sources);
 *  - pressures: in each connected part of the network (union-find over all
 *    restrictors, rigid or not) the sources' highest pressure P bounds
 *    every pressure a passive network reaches, so an actuator there whose
 *    curve snaps first at p_snap > P never snaps (a curve without a snap:
 *    P below MO_PRESSURE_LOW_FRACTION of its table's highest pressure), and
 *    P above MO_PRESSURE_FAR_FACTOR times that pressure is far off its table;
 *  - settings (mo_check_settings, after the method is chosen): a fixed step
 *    given to an adaptive method, which ignores it.
 */
#include "engine/check.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/model.h"
#include "engine/steppers/method.h"
#include "load/spec.h"

typedef struct check_info {
  const char *code, *what, *hint;
} check_info;

static const check_info checks[MO_CHECK_COUNT] = {
#define MO_CHECK_INFO(id, code, what, hint) {code, what, hint},
    MO_CHECK_LIST(MO_CHECK_INFO)
#undef MO_CHECK_INFO
};

const char *mo_check_code(int k) { return k >= 0 && k < MO_CHECK_COUNT ? checks[k].code : "?"; }
const char *mo_check_what(int k) { return k >= 0 && k < MO_CHECK_COUNT ? checks[k].what : ""; }
const char *mo_check_hint(int k) { return k >= 0 && k < MO_CHECK_COUNT ? checks[k].hint : ""; }

/* ---- the list ------------------------------------------------------------------- */

static int push(mo_warnings *L, int check, const char *element, const char *msg) {
  mo_warning *nw = realloc(L->w, (size_t)(L->n + 1) * sizeof *nw);
  if (!nw) {
    L->lost++;
    return MO_ENOMEM;
  }
  L->w = nw;
  mo_warning *w = &L->w[L->n];
  w->check = check;
  w->element = strdup(element ? element : "");
  w->msg = strdup(msg);
  if (!w->element || !w->msg) {
    free(w->element);
    free(w->msg);
    L->lost++;
    return MO_ENOMEM;
  }
  L->n++;
  return MO_OK;
}

int mo_warn(mo_warnings *L, int check, const char *element, const char *fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return push(L, check, element, buf);
}

int mo_warnings_append(mo_warnings *dst, const mo_warnings *src) {
  dst->lost += src->lost;
  for (int i = 0; i < src->n; ++i)
    if (push(dst, src->w[i].check, src->w[i].element, src->w[i].msg) != MO_OK) return MO_ENOMEM;
  return MO_OK;
}

int mo_warnings_count(const mo_warnings *L, int check) {
  int n = 0;
  for (int i = 0; i < L->n; ++i) n += L->w[i].check == check;
  return n;
}

void mo_warnings_free(mo_warnings *L) {
  for (int i = 0; i < L->n; ++i) {
    free(L->w[i].element);
    free(L->w[i].msg);
  }
  free(L->w);
  L->w = NULL;
  L->n = 0;
  L->lost = 0;
}

void mo_warning_line(const mo_warning *w, char *buf, size_t len) {
  const char *hint = mo_check_hint(w->check);
  snprintf(buf, len, "%s [%s]%s%s", w->msg, mo_check_code(w->check), hint[0] ? "; hint: " : "", hint);
}

int mo_warn_named(int *seen) { return ++*seen <= MO_WARN_NAMED_MAX; }

int mo_warn_more(mo_warnings *L, int check, int seen, const char *what) {
  if (seen <= MO_WARN_NAMED_MAX) return MO_OK;
  return mo_warn(L, check, "", "%d more %s", seen - MO_WARN_NAMED_MAX, what);
}

/* ---- sizes ------------------------------------------------------------------------ */

static int check_sizes(const mo_spec *s, mo_model *m) {
  int nb = 0, nl = 0, nv = 0, st = MO_OK;
  for (int r = 0; r < s->nres && st == MO_OK; ++r) {
    const mo_spec_restrictor *R = &s->res[r];
    if (R->law == MO_LAW_NONE) continue;
    if ((R->diameter < MO_BORE_MIN_M || R->diameter > MO_BORE_MAX_M) && mo_warn_named(&nb))
      st = mo_warn(&m->warn, MO_CHECK_BORE_SIZE, R->id, "restrictor '%s': bore %g m is outside %g to %g m", R->id,
                   R->diameter, MO_BORE_MIN_M, MO_BORE_MAX_M);
    if (st == MO_OK && R->length > MO_TUBE_MAX_M && mo_warn_named(&nl))
      st = mo_warn(&m->warn, MO_CHECK_TUBE_LENGTH, R->id, "restrictor '%s': length %g m is above %g m", R->id,
                   R->length, MO_TUBE_MAX_M);
  }
  for (int a = 0; a < m->nact && st == MO_OK; ++a) {
    const mo_curve *c = m->act[a].curve;
    double v0 = m->act[a].v0, far = MO_VOLUME_FAR_FACTOR * m->act[a].vscale;
    if (m->act[a].has_v0 && (v0 < c->v[0] - far || v0 > c->v[c->n - 1] + far) && mo_warn_named(&nv))
      st = mo_warn(&m->warn, MO_CHECK_VOLUME_FAR, m->act[a].id,
                   "actuator '%s': initial_volume %g ml is far outside its curve table [%g, %g] ml", m->act[a].id,
                   v0 * 1e6, c->v[0] * 1e6, c->v[c->n - 1] * 1e6);
  }
  if (st == MO_OK) st = mo_warn_more(&m->warn, MO_CHECK_BORE_SIZE, nb, "restrictors have bores outside the plausible range");
  if (st == MO_OK) st = mo_warn_more(&m->warn, MO_CHECK_TUBE_LENGTH, nl, "restrictors are longer than 100 m");
  if (st == MO_OK) st = mo_warn_more(&m->warn, MO_CHECK_VOLUME_FAR, nv, "actuators start far outside their curve tables");
  return st;
}

/* ---- topology ------------------------------------------------------------------------ */

static int check_sources_connected(const mo_spec *s, const int *node_res, mo_model *m) {
  int *deg = calloc((size_t)(s->nsrc > 0 ? s->nsrc : 1), sizeof *deg);
  if (!deg) return MO_ENOMEM;
  for (int r = 0; r < 2 * s->nres; ++r)
    if (node_res[r] < s->nsrc) deg[node_res[r]]++;
  int st = MO_OK, seen = 0;
  for (int i = 0; i < s->nsrc && st == MO_OK; ++i)
    if (!deg[i] && !s->src[i].copied && mo_warn_named(&seen))
      st = mo_warn(&m->warn, MO_CHECK_SOURCE_UNCONNECTED, s->src[i].id, "source '%s' is connected to nothing: no restrictor has it as an end",
                   s->src[i].id);
  free(deg);
  return st == MO_OK ? mo_warn_more(&m->warn, MO_CHECK_SOURCE_UNCONNECTED, seen, "sources are connected to nothing") : st;
}

/* A restrictor's identity for the parallel check: its ends in order, its law and sizes. */
typedef struct res_key {
  int lo, hi, law, index;
  double d, L, dp0;
} res_key;

static int cmp_key(const void *pa, const void *pb) {
  const res_key *a = pa, *b = pb;
  if (a->lo != b->lo) return a->lo < b->lo ? -1 : 1;
  if (a->hi != b->hi) return a->hi < b->hi ? -1 : 1;
  if (a->law != b->law) return a->law < b->law ? -1 : 1;
  if (a->d != b->d) return a->d < b->d ? -1 : 1;
  if (a->L != b->L) return a->L < b->L ? -1 : 1;
  if (a->dp0 != b->dp0) return a->dp0 < b->dp0 ? -1 : 1;
  return (a->index > b->index) - (a->index < b->index);
}

static int same_key(const res_key *a, const res_key *b) {
  return a->lo == b->lo && a->hi == b->hi && a->law == b->law && a->d == b->d && a->L == b->L && a->dp0 == b->dp0;
}

static int check_parallel(const mo_spec *s, const int *node_res, mo_model *m) {
  if (s->nres < 2) return MO_OK;
  res_key *k = malloc((size_t)s->nres * sizeof *k);
  if (!k) return MO_ENOMEM;
  for (int r = 0; r < s->nres; ++r) {
    int a = node_res[2 * r], b = node_res[2 * r + 1];
    const mo_spec_restrictor *R = &s->res[r];
    k[r] = (res_key){a < b ? a : b, a < b ? b : a, (int)R->law, r, R->diameter, R->length, R->dp0};
  }
  qsort(k, (size_t)s->nres, sizeof *k, cmp_key);
  int st = MO_OK, seen = 0;
  for (int i = 1; i < s->nres && st == MO_OK; ++i) {
    if (!same_key(&k[i - 1], &k[i]) || k[i].law == MO_LAW_NONE || !mo_warn_named(&seen)) continue;
    const mo_spec_restrictor *A = &s->res[k[i - 1].index], *B = &s->res[k[i].index];
    st = mo_warn(&m->warn, MO_CHECK_PARALLEL_RESTRICTORS, B->id,
                 "restrictors '%s' and '%s' are identical (%s, bore %g m, length %g m) and both join '%s' and '%s': together they conduct as one of twice the conductance",
                 A->id, B->id, mo_law_name(A->law), A->diameter, A->length, A->from, A->to);
  }
  free(k);
  return st == MO_OK ? mo_warn_more(&m->warn, MO_CHECK_PARALLEL_RESTRICTORS, seen, "pairs of identical restrictors are in parallel") : st;
}

/* A restrictor joins nodes x and y (either way). */
static int joined(const mo_spec *s, const int *node_res, int x, int y) {
  for (int r = 0; r < s->nres; ++r)
    if ((node_res[2 * r] == x && node_res[2 * r + 1] == y) || (node_res[2 * r] == y && node_res[2 * r + 1] == x)) return 1;
  return 0;
}

/* Actuator a is pressure-controlled, or a restrictor joins it to a source. */
static int fed_by_source(const mo_spec *s, const int *node_res, const mo_model *m, int a) {
  if (m->act[a].kind == MO_ACT_PRESSURE) return 1;
  for (int r = 0; r < s->nres; ++r) {
    int x = node_res[2 * r], y = node_res[2 * r + 1];
    if ((x == s->nsrc + a && y < s->nsrc) || (y == s->nsrc + a && x < s->nsrc)) return 1;
  }
  return 0;
}

static int check_segments(const mo_spec *s, const int *node_res, mo_model *m) {
  const mo_model_cilium *c = &m->cilium;
  for (int i = 1; i < c->nseg; ++i) {
    int a = c->act[i - 1], b = c->act[i];
    if (joined(s, node_res, s->nsrc + a, s->nsrc + b)) continue;
    int fa = fed_by_source(s, node_res, m, a), fb = fed_by_source(s, node_res, m, b);
    if (fa && fb) continue;
    const char *lone = fa ? m->act[b].id : m->act[a].id;
    if (mo_warn(&m->warn, MO_CHECK_SEGMENTS_APART, m->act[b].id,
                "cilium segments '%s' and '%s' are not joined to each other: no restrictor links them, and '%s' is fed by no source of its own",
                m->act[a].id, m->act[b].id, lone) != MO_OK)
      return MO_ENOMEM;
  }
  return MO_OK;
}

/* ---- pressures against the curves ---------------------------------------------------- */

static int uf_root(int *parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

static double table_p_max(const mo_curve *c) {
  double p = -INFINITY;
  for (int k = 0; k < c->n; ++k)
    if (c->p[k] > p) p = c->p[k];
  return p;
}

/* The highest source pressure of each connected part, by node (sources 0..nsrc-1, then actuators). */
static int part_pressures(const mo_spec *s, const int *node_res, const mo_model *m, int *parent, double *pmax) {
  int nn = s->nsrc + s->nact;
  for (int i = 0; i < nn; ++i) {
    parent[i] = i;
    pmax[i] = -INFINITY;
  }
  for (int r = 0; r < s->nres; ++r) {
    int a = uf_root(parent, node_res[2 * r]), b = uf_root(parent, node_res[2 * r + 1]);
    if (a != b) parent[a] = b;
  }
  for (int i = 0; i < s->nsrc; ++i) {
    double lo, hi;
    mo_waveform_range(m->wf[i], &lo, &hi);
    int g = uf_root(parent, i);
    if (hi > pmax[g]) pmax[g] = hi;
  }
  return MO_OK;
}

static int check_pressures(const mo_spec *s, const int *node_res, mo_model *m) {
  int nn = s->nsrc + s->nact;
  int *parent = malloc((size_t)(nn > 0 ? nn : 1) * sizeof *parent);
  double *pmax = malloc((size_t)(nn > 0 ? nn : 1) * sizeof *pmax);
  int st = parent && pmax ? part_pressures(s, node_res, m, parent, pmax) : MO_ENOMEM;
  int nlow = 0, nhigh = 0;
  for (int a = 0; a < m->nact && st == MO_OK; ++a) {
    double P = pmax[uf_root(parent, s->nsrc + a)];
    if (!isfinite(P)) continue;
    const mo_curve *c = m->act[a].curve;
    const char *id = m->act[a].id;
    double top = table_p_max(c);
    if (c->nbranch > 1 && P < c->branch[0].p_hi) {
      if (mo_warn_named(&nlow))
        st = mo_warn(&m->warn, MO_CHECK_PRESSURE_LOW, id,
                     "actuator '%s' (curve %s): its sources reach at most %g Pa, below its first snap at %g Pa: it never snaps", id,
                     c->name, P, c->branch[0].p_hi);
    } else if (c->nbranch <= 1 && P < MO_PRESSURE_LOW_FRACTION * top) {
      if (mo_warn_named(&nlow))
        st = mo_warn(&m->warn, MO_CHECK_PRESSURE_LOW, id,
                     "actuator '%s' (curve %s): its sources reach at most %g Pa, %.2g of its table's highest pressure %g Pa: it barely moves",
                     id, c->name, P, P / top, top);
    } else if (P > MO_PRESSURE_FAR_FACTOR * top && mo_warn_named(&nhigh)) {
      st = mo_warn(&m->warn, MO_CHECK_PRESSURE_HIGH, id,
                   "actuator '%s' (curve %s): its sources reach %g Pa, %.3g times its table's highest pressure %g Pa", id, c->name, P,
                   P / top, top);
    }
  }
  if (st == MO_OK) st = mo_warn_more(&m->warn, MO_CHECK_PRESSURE_LOW, nlow, "actuators are driven below their first snap");
  if (st == MO_OK) st = mo_warn_more(&m->warn, MO_CHECK_PRESSURE_HIGH, nhigh, "actuators are driven far beyond their tables");
  free(parent);
  free(pmax);
  return st;
}

int mo_check_model(const mo_spec *s, const int *node_res, mo_model *m, mo_error *err) {
  int st = check_sizes(s, m);
  if (st == MO_OK) st = check_sources_connected(s, node_res, m);
  if (st == MO_OK) st = check_parallel(s, node_res, m);
  if (st == MO_OK) st = check_segments(s, node_res, m);
  if (st == MO_OK) st = check_pressures(s, node_res, m);
  return st == MO_OK ? MO_OK : mo_fail(err, MO_ENOMEM, "out of memory for the model's warnings");
}

int mo_check_settings(const mo_spec *s, mo_model *m, mo_error *err) {
  int st = MO_OK;
  if (s->sim.fixed_step > 0.0 && m->ndyn > 0 && mo_method_adaptive(m->set.method))
    st = mo_warn(&m->warn, MO_CHECK_STEP_UNUSED, "",
                 "simulate.fixed_step %g s is not used: method %s is adaptive (rtol, atol); only euler, rk4 and beuler take a step",
                 s->sim.fixed_step, mo_method_name(m->set.method));
  return st == MO_OK ? MO_OK : mo_fail(err, MO_ENOMEM, "out of memory for the model's warnings");
}
