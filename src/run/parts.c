/* run/parts.c: a network's independent parts, integrated apart (method and rule in run/parts.h). */
#include "run/parts.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"
#include "base/hooks.h"
#include "base/jsonpath.h"
#include "engine/record.h"
#include "engine/sim.h"
#include "engine/steppers/method.h"
#include "analysis/pipe.h"
#include "analysis/stream.h"
#include "report/result.h"

/* One part: its view for the analysis, its scene, model and data. */
typedef struct part {
  int *act, *edge, *src, *cil; /* model indices (the view's lists) */
  mo_part_view view;
  mo_spec spec;      /* the part's scene: a shallow copy of the whole spec over its own element arrays */
  mo_model *m;
  mo_data *d;
  mo_stats before;   /* its stats before the analysis's replays */
  int rep;           /* the part integrated for it: itself, or the first part of which it is a twin (m, d NULL) */
} part;

typedef struct parts {
  int n;
  part *p;
  int *comp;           /* the part of each actuator */
  int *sstart, *slist; /* the sources feeding part q: slist[sstart[q] .. sstart[q + 1]), ascending */
  int *local;          /* each actuator's index in its part */
  unsigned char *path; /* each actuator's flag: the whole model samples its state change (a carpet tip path) */
  int nrep;            /* the parts integrated (the rest are twins) */
  const mo_part_view **group; /* scratch: the views of one part and its twins */
} parts;

static void parts_free(parts *P);

/* ---- the parts of a model ------------------------------------------------------------ */

static int find_root(int *up, int a) {
  while (up[a] != a) {
    up[a] = up[up[a]];
    a = up[a];
  }
  return a;
}

/* The connected components of the actuators through the restrictors between them (sources cut), numbered in
 * the order of their first actuator: comp[a] (up: nact scratch), and their count. */
static int components(const mo_model *m, int *comp, int *up) {
  for (int a = 0; a < m->nact; ++a) up[a] = a;
  for (int e = 0; e < m->nedge; ++e) {
    int a = m->edge[e].act_a, b = m->edge[e].act_b;
    if (a < 0 || b < 0) continue;
    int ra = find_root(up, a), rb = find_root(up, b);
    if (ra != rb) up[ra > rb ? ra : rb] = ra < rb ? ra : rb; /* the smaller index is the root */
  }
  int n = 0;
  for (int a = 0; a < m->nact; ++a) {
    int r = find_root(up, a); /* r <= a: its number is set */
    comp[a] = r == a ? n++ : comp[r];
  }
  return n;
}

/* The part an edge belongs to: its actuator end's. */
static int edge_part(const mo_model *m, const int *comp, int e) {
  return comp[m->edge[e].act_a >= 0 ? m->edge[e].act_a : m->edge[e].act_b];
}

static int cmp_pair(const void *x, const void *y) {
  const int *a = x, *b = y;
  return a[0] != b[0] ? (a[0] > b[0]) - (a[0] < b[0]) : (a[1] > b[1]) - (a[1] < b[1]);
}

/* Every part's sources (P->sstart, P->slist) from the (part, source) pairs of the restrictors' ends, sorted. */
static int find_sources(const mo_model *m, parts *P) {
  size_t cap = 2 * (size_t)(m->nedge > 0 ? m->nedge : 1);
  int *pair = malloc(2 * cap * sizeof *pair);
  P->sstart = calloc((size_t)P->n + 1, sizeof *P->sstart);
  P->slist = malloc(cap * sizeof *P->slist);
  if (!pair || !P->sstart || !P->slist) {
    free(pair);
    return MO_ENOMEM;
  }
  int np = 0;
  for (int e = 0; e < m->nedge; ++e) {
    int ends[2] = {m->edge[e].a.src, m->edge[e].b.src};
    for (int k = 0; k < 2; ++k)
      if (ends[k] >= 0) {
        pair[2 * np] = edge_part(m, P->comp, e);
        pair[2 * np + 1] = ends[k];
        np++;
      }
  }
  qsort(pair, (size_t)np, 2 * sizeof *pair, cmp_pair);
  int k = 0;
  for (int i = 0; i < np; ++i) {
    if (i > 0 && pair[2 * i] == pair[2 * i - 2] && pair[2 * i + 1] == pair[2 * i - 1]) continue;
    P->slist[k++] = pair[2 * i + 1];
    P->sstart[pair[2 * i] + 1]++;
  }
  for (int q = 0; q < P->n; ++q) P->sstart[q + 1] += P->sstart[q];
  free(pair);
  return MO_OK;
}

/* Every carpet cilium's base and tip in one part (a needle joins them; a cilium across parts has no tip path). */
static int cilia_whole(const mo_model *m, const int *comp) {
  int nc = m->carpet.rows * m->carpet.cols;
  for (int i = 0; i < nc; ++i)
    if (comp[m->carpet.base[i]] != comp[m->carpet.tip[i]]) return 0;
  return 1;
}

/* ---- twins ---------------------------------------------------------------------------- */

/* Two actuators compiled alike (ids aside). */
static int same_actuator(const mo_actuator *a, const mo_actuator *b) {
  return a->curve == b->curve && a->kind == b->kind && a->src == b->src && a->v0 == b->v0 && a->has_v0 == b->has_v0 &&
         a->vscale == b->vscale && a->V0 == b->V0;
}

static int same_law(const mo_flow_law *a, const mo_flow_law *b) {
  return a->law == b->law && a->diameter == b->diameter && a->length == b->length && a->mu == b->mu && a->rho == b->rho &&
         a->G == b->G && a->K == b->K && a->dp0 == b->dp0 && a->s0 == b->s0;
}

/* Two ends alike: the same source, or actuators at the same index in their parts. */
static int same_end(const parts *P, int act_a, mo_end ea, int act_b, mo_end eb) {
  if (act_a < 0 || act_b < 0) return act_a < 0 && act_b < 0 && ea.src == eb.src;
  return P->local[act_a] == P->local[act_b];
}

/* The j-th carpet cilia of parts p and q with their base and tip at the same places in their parts (a carpet
 * block may list a row's cilia in another order than its actuators). */
static int same_cilium(const mo_model *m, const parts *P, int cp, int cq) {
  return P->local[m->carpet.base[cp]] == P->local[m->carpet.base[cq]] &&
         P->local[m->carpet.tip[cp]] == P->local[m->carpet.tip[cq]];
}

/* Parts p and q twins: fed by the same sources, their actuators, tip-path flags and restrictors alike in order,
 * each restrictor between the same local ends, and their carpet cilia at the same places.  Their scenes then
 * compile to the same models but for the ids, their runs are the same bit for bit, and the analysis may copy
 * each element's state from p to q in order (test_parts, section 9). */
static int twins(const mo_model *m, const parts *P, int p, int q) {
  const mo_part_view *a = &P->p[p].view, *b = &P->p[q].view;
  if (a->nact != b->nact || a->nedge != b->nedge || a->nsrc != b->nsrc || a->ncil != b->ncil) return 0;
  if (memcmp(a->src, b->src, (size_t)a->nsrc * sizeof *a->src) != 0) return 0;
  for (int j = 0; j < a->nact; ++j)
    if (!same_actuator(&m->act[a->act[j]], &m->act[b->act[j]]) || P->path[a->act[j]] != P->path[b->act[j]]) return 0;
  for (int j = 0; j < a->nedge; ++j) {
    const mo_edge *x = &m->edge[a->edge[j]], *y = &m->edge[b->edge[j]];
    if (!same_law(&x->law, &y->law) || !same_end(P, x->act_a, x->a, y->act_a, y->a) ||
        !same_end(P, x->act_b, x->b, y->act_b, y->b))
      return 0;
  }
  for (int j = 0; j < a->ncil; ++j)
    if (!same_cilium(m, P, a->cil[j], b->cil[j])) return 0;
  return 1;
}

/* Each part's rep: the first part it is a twin of (itself if none), and the count of reps.  Past
 * MO_PARTS_MAX_PARTS reps the rule runs the network whole, so the search stops there (it is O(parts x reps)). */
static void find_twins(const mo_model *m, parts *P) {
  P->nrep = 0;
  for (int p = 0; p < P->n; ++p) {
    int r = p;
    for (int q = 0; q < p && r == p && P->nrep <= MO_PARTS_MAX_PARTS; ++q)
      if (P->p[q].rep == q && twins(m, P, q, p)) r = q;
    P->p[p].rep = r;
    P->nrep += r == p;
  }
}

/* ---- the rule ------------------------------------------------------------------------- */

/* The rule of run/parts.h on a model whose parts P holds: 1 (apart) or 0, with why. */
static int rule(const mo_run *r, const parts *P, char *why, size_t cap) {
  const mo_model *m = r->model;
  const char *no = NULL;
  if (!r->spec->sim.split) no = "\"split\" is false";
  else if (m->nact < MO_PARTS_MIN_ACTUATORS) no = "fewer actuators than it pays for (MO_PARTS_MIN_ACTUATORS)";
  else if (m->npc > 0) no = "some actuators are pressure-controlled";
  else if (m->cilium.nseg > 0) no = "the scene has a \"cilium\" block";
  else if (r->data->wall_limit > 0.0) no = "the run has a wall-time limit, which one integrator keeps";
  else if (P->nrep > MO_PARTS_MAX_PARTS) no = "more distinct parts than MO_PARTS_MAX_PARTS (each has an integrator and data of its own)";
  else if (!cilia_whole(m, P->comp)) no = "a carpet cilium's base and tip lie in different parts";
  else if ((double)(m->set.samples + 2) * m->nact > (double)MO_PARTS_MAX_OUT_CELLS) no = "its output samples would not fit";
  if (!why || !cap) return no ? 0 : 1;
  if (no) snprintf(why, cap, "%s", no);
  else if (P->nrep < P->n) snprintf(why, cap, "%d parts, %d distinct: each integrated once for its twins (parts alike but for their ids)", P->n, P->nrep);
  else snprintf(why, cap, "%d parts, integrated apart", P->n);
  return no ? 0 : 1;
}

static int part_lists(const mo_model *m, parts *P);

/* The parts of the run's model: P->comp, P->n, their sources, lists and twins (their models not made); MO_ENOMEM. */
static int find_parts(const mo_model *m, parts *P) {
  size_t na = (size_t)(m->nact > 0 ? m->nact : 1);
  P->comp = malloc(na * sizeof *P->comp);
  P->local = malloc(na * sizeof *P->local);
  P->path = calloc(na, 1);
  int *up = malloc(na * sizeof *up);
  int st = P->comp && P->local && P->path && up ? MO_OK : MO_ENOMEM;
  if (st == MO_OK) P->n = m->nact > 0 ? components(m, P->comp, up) : 1;
  free(up);
  if (st == MO_OK) st = find_sources(m, P);
  if (st == MO_OK && !(P->p = calloc((size_t)P->n, sizeof *P->p))) st = MO_ENOMEM;
  if (st == MO_OK && !(P->group = calloc((size_t)P->n, sizeof *P->group))) st = MO_ENOMEM;
  if (st == MO_OK) st = part_lists(m, P);
  for (int k = 0; st == MO_OK && k < m->npath; ++k) P->path[m->dyn_act[m->path_dyn[k]]] = 1;
  if (st == MO_OK) find_twins(m, P);
  return st;
}

int mo_parts_count(const mo_run *r, char *why, size_t cap) {
  if (why && cap) why[0] = '\0';
  parts P = {0};
  int apart = find_parts(r->model, &P) == MO_OK && P.n > 1 ? rule(r, &P, why, cap) : 0;
  int n = apart == 1 ? P.n : 1;
  parts_free(&P);
  return n;
}

/* ---- making the parts ------------------------------------------------------------------ */

static void part_free(part *pt) {
  mo_data_free(pt->d);
  mo_model_free(pt->m);
  free(pt->spec.act);
  free(pt->spec.res);
  free(pt->spec.src);
  free(pt->act);
  free(pt->edge);
  free(pt->src);
  free(pt->cil);
}

static void parts_free(parts *P) {
  for (int i = 0; P->p && i < P->n; ++i) part_free(&P->p[i]);
  free(P->p);
  free(P->comp);
  free(P->sstart);
  free(P->slist);
  free(P->local);
  free(P->path);
  free(P->group);
  memset(P, 0, sizeof *P);
}

/* Every part's lists of model indices, each of its own size: one pass over the model to count, one to fill. */
static int part_lists(const mo_model *m, parts *P) {
  int nc = m->carpet.rows * m->carpet.cols;
  for (int a = 0; a < m->nact; ++a) P->p[P->comp[a]].view.nact++;
  for (int e = 0; e < m->nedge; ++e) P->p[edge_part(m, P->comp, e)].view.nedge++;
  for (int i = 0; i < nc; ++i) P->p[P->comp[m->carpet.base[i]]].view.ncil++;
  for (int q = 0; q < P->n; ++q) {
    part *pt = &P->p[q];
    mo_part_view *v = &pt->view;
    v->nsrc = P->sstart[q + 1] - P->sstart[q];
    pt->act = malloc((size_t)(v->nact > 0 ? v->nact : 1) * sizeof *pt->act);
    pt->edge = malloc((size_t)(v->nedge > 0 ? v->nedge : 1) * sizeof *pt->edge);
    pt->src = malloc((size_t)(v->nsrc > 0 ? v->nsrc : 1) * sizeof *pt->src);
    pt->cil = malloc((size_t)(v->ncil > 0 ? v->ncil : 1) * sizeof *pt->cil);
    if (!pt->act || !pt->edge || !pt->src || !pt->cil) return MO_ENOMEM;
    memcpy(pt->src, P->slist + P->sstart[q], (size_t)v->nsrc * sizeof *pt->src);
    v->act = pt->act;
    v->edge = pt->edge;
    v->src = pt->src;
    v->cil = pt->cil;
    v->nact = v->nedge = v->ncil = 0; /* counters again, for the fill */
  }
  for (int a = 0; a < m->nact; ++a) {
    part *pt = &P->p[P->comp[a]];
    P->local[a] = pt->view.nact;
    pt->act[pt->view.nact++] = a;
  }
  for (int e = 0; e < m->nedge; ++e) {
    part *pt = &P->p[edge_part(m, P->comp, e)];
    pt->edge[pt->view.nedge++] = e;
  }
  for (int i = 0; i < nc; ++i) {
    part *pt = &P->p[P->comp[m->carpet.base[i]]];
    pt->cil[pt->view.ncil++] = i;
  }
  return MO_OK;
}

/* The spec's source with this id, or -1. */
static int spec_source(const mo_spec *s, const char *id) {
  for (int i = 0; i < s->nsrc; ++i)
    if (strcmp(s->src[i].id, id) == 0) return i;
  return -1;
}

/* The part's scene: the whole spec's settings over its own actuators, restrictors and sources, with the whole
 * model's method, linear solver and tolerances, streamed, recording nothing. */
static int part_spec(const mo_spec *s, const mo_model *m, part *pt, mo_error *err) {
  const mo_part_view *v = &pt->view;
  mo_spec *ps = &pt->spec;
  *ps = *s;
  ps->act = malloc((size_t)v->nact * sizeof *ps->act);
  ps->res = malloc((size_t)(v->nedge > 0 ? v->nedge : 1) * sizeof *ps->res);
  ps->src = malloc((size_t)(v->nsrc > 0 ? v->nsrc : 1) * sizeof *ps->src);
  if (!ps->act || !ps->res || !ps->src) return mo_fail(err, MO_ENOMEM, "out of memory for the parts of the network");
  ps->nact = v->nact;
  ps->nres = v->nedge;
  ps->nsrc = v->nsrc;
  for (int j = 0; j < v->nact; ++j) ps->act[j] = s->act[v->act[j]];
  for (int j = 0; j < v->nedge; ++j) ps->res[j] = s->res[m->edge[v->edge[j]].res];
  for (int j = 0; j < v->nsrc; ++j) {
    int i = spec_source(s, m->src_id[v->src[j]]);
    if (i < 0) return mo_fail(err, MO_EINTERNAL, "parts: source '%s' is not in the scene", m->src_id[v->src[j]]);
    ps->src[j] = s->src[i];
  }
  ps->npat = 0;
  ps->pat = NULL;
  ps->cilium.present = ps->array.present = ps->carpet.present = 0;
  ps->pool = NULL;
  ps->npool = ps->cappool = 0;
  mo_spec_simulate *sim = &ps->sim;
  snprintf(sim->method, sizeof sim->method, "%s", mo_method_name(m->set.method));
  snprintf(sim->linear_solver, sizeof sim->linear_solver, "%s", mo_linsol_name(m->set.linsol));
  sim->rtol = m->set.rtol;
  sim->atol = m->set.atol;
  sim->keep = MO_KEEP_STREAM;
  memset(&sim->record, 0, sizeof sim->record);
  sim->record.mode = MO_RECORD_NONE;
  sim->split = 0;
  return MO_OK;
}

/* The part's model was compiled as the whole's: the same actuators in order, method, solver and tolerances. */
static int part_matches(const mo_model *m, const part *pt) {
  const mo_model *q = pt->m;
  if (q->nact != pt->view.nact || q->nsrc != pt->view.nsrc || q->nedge != pt->view.nedge || q->ndyn != q->nact) return 0;
  for (int j = 0; j < q->nact; ++j)
    if (strcmp(q->act[j].id, m->act[pt->act[j]].id) != 0) return 0;
  for (int j = 0; j < q->nsrc; ++j)
    if (strcmp(q->src_id[j], m->src_id[pt->src[j]]) != 0) return 0;
  return q->set.method == m->set.method && q->set.linsol == m->set.linsol && q->set.rtol == m->set.rtol &&
         q->set.atol == m->set.atol && q->set.max_step == m->set.max_step && q->period == m->period;
}

/* The part's model samples its cycle by the state change of the whole's tip-path actuators among its own
 * (its scene has no carpet block to find them by; without them a fast snap is sampled only by time).
 * path: the whole's, one flag per actuator; on: scratch of nact flags. */
static void mark_paths(const part *pt, const unsigned char *path, unsigned char *on) {
  for (int j = 0; j < pt->view.nact; ++j) on[j] = path[pt->act[j]];
  mo_model_mark_paths(pt->m, on);
}

/* Part p: its scene, model and data (the data with the run's hooks and settings). */
static int make_part(const mo_run *r, const parts *P, int p, unsigned char *on, mo_error *err) {
  const mo_model *m = r->model;
  part *pt = &P->p[p];
  int st = part_spec(r->spec, m, pt, err);
  if (st == MO_OK) st = mo_model_build(&pt->spec, m->set.model_level, &pt->m, err);
  if (st == MO_OK && !part_matches(m, pt))
    st = mo_fail(err, MO_EINTERNAL, "parts: part %d did not compile as the whole network's part", p + 1);
  if (st == MO_OK) mark_paths(pt, P->path, on);
  if (st == MO_OK) st = mo_data_make(pt->m, &pt->d, err);
  if (st == MO_OK) mo_data_take_settings(pt->d, r->data);
  return st;
}

/* The model and data of every part integrated (with r->integrate_twins, every part, each its own rep). */
static int make_parts(const mo_run *r, parts *P, mo_error *err) {
  unsigned char *on = calloc((size_t)r->model->nact, 1);
  int st = on ? MO_OK : mo_fail(err, MO_ENOMEM, "out of memory for the parts of the network");
  if (r->integrate_twins) {
    for (int p = 0; p < P->n; ++p) P->p[p].rep = p;
    P->nrep = P->n;
  }
  for (int p = 0; st == MO_OK && p < P->n; ++p)
    if (P->p[p].rep == p) st = make_part(r, P, p, on, err);
  free(on);
  return st;
}

/* ---- running them -------------------------------------------------------------------- */

/* Whether a part's failure sends the run back whole (its integration failed: the whole run has the method
 * fallbacks) rather than failing it (out of memory, an interrupt, an internal error). */
static int retry_whole(int st) {
  return st == MO_ESOLVER || st == MO_EWORK || st == MO_EDIVERGED || st == MO_ENOSTATE;
}

/* Part p's group for the analysis: p and its twins (their views in P->group). */
static mo_part_group group_of(parts *P, int p) {
  int n = 0;
  for (int q = p; q < P->n; ++q)
    if (P->p[q].rep == p) P->group[n++] = &P->p[q].view;
  mo_part_group g = {n, P->group};
  return g;
}

/* The data of the run that stands for part p (its rep's). */
static const mo_data *data_of(const parts *P, int p) { return P->p[P->p[p].rep].d; }

/* Simulate every part integrated to its own periodic state: MO_OK with *whole set when the run must go back whole. */
static int run_parts(const mo_run *r, parts *P, int *whole, char *why, size_t cap, mo_error *err) {
  *whole = 0;
  int st = mo_metrics_parts_begin(r->model, r->data, err); /* the analysis's first pass, live */
  if (st != MO_OK) return st;
  for (int p = 0; p < P->n; ++p) {
    part *pt = &P->p[p];
    if (pt->rep != p) continue;
    mo_error perr;
    mo_part_group g = group_of(P, p);
    mo_sink live = mo_metrics_group_sink(r->data, &g);
    st = mo_pipe_run(pt->m, pt->d, &live, mo_sim_run, &perr);
    if (st == MO_OK) mo_metrics_group_end(r->data, &g);
    if (st != MO_OK && retry_whole(st)) {
      snprintf(why, cap, "part %d failed (%.150s), so the network ran whole", p + 1, perr.msg);
      mo_log(&r->data->hooks, MO_LOG_INFO, "part %d of %d failed (%s); simulating the network whole", p + 1, P->n, perr.msg);
      *whole = 1;
      return MO_OK;
    }
    if (st != MO_OK) return mo_fail(err, st, "part %d of %d (from actuator '%s'): %s", p + 1, P->n, pt->m->act[0].id, perr.msg);
    if (pt->d->stats.subharmonic > 1) {
      snprintf(why, cap, "part %d repeats every %d periods, so the network ran whole", p + 1, pt->d->stats.subharmonic);
      mo_log(&r->data->hooks, MO_LOG_INFO, "part %d of %d repeats every %d periods; simulating the network whole", p + 1, P->n,
             pt->d->stats.subharmonic);
      *whole = 1;
      return MO_OK;
    }
  }
  return MO_OK;
}

/* The part whose periodic state is the least settled: unconverged first, then the largest residual. */
static int worst_part(const parts *P) {
  int w = 0;
  for (int p = 1; p < P->n; ++p) {
    const mo_stats *a = &data_of(P, p)->stats, *b = &data_of(P, w)->stats;
    if ((!a->converged && b->converged) || (a->converged == b->converged && a->residual > b->residual)) w = p;
  }
  return w;
}

/* Counters summed, cycles the most, the work weighted by each part's share of the actuators, the rest
 * (periodic fields) the worst part's; a twin's run is its rep's, whose work is counted once. */
static void merge_stats(const mo_model *m, const parts *P, mo_stats *to) {
  const mo_stats *worst = &data_of(P, worst_part(P))->stats;
  *to = *worst;
  mo_stats_add_counters(to, worst, -1); /* the solver counters from zero */
  to->restarts = to->cycle_steps = 0;
  to->supplied = to->stored = 0.0;
  to->integrated_s = 0.0;
  to->wall_s = 0.0;
  to->converged = 1;
  to->mass_balance_ok = 1;
  for (int p = 0; p < P->n; ++p) {
    const mo_stats *s = &data_of(P, p)->stats;
    to->cycles = s->cycles > to->cycles ? s->cycles : to->cycles;
    to->converged = to->converged && s->converged;
    to->mass_balance_ok = to->mass_balance_ok && s->mass_balance_ok;
    to->supplied += s->supplied;
    to->stored += s->stored;
    if (P->p[p].rep != p) continue;
    mo_stats_add_counters(to, s, 1);
    to->restarts += s->restarts;
    to->cycle_steps += s->cycle_steps;
    to->wall_s += s->wall_s;
    to->integrated_s += s->integrated_s * P->p[p].view.nact / m->nact;
    to->recorded_cycles = s->recorded_cycles > to->recorded_cycles ? s->recorded_cycles : to->recorded_cycles;
    to->newton_iters = s->newton_iters > to->newton_iters ? s->newton_iters : to->newton_iters;
    if (s->worst_stability > to->worst_stability) {
      to->worst_stability = s->worst_stability;
      to->worst_stability_t = s->worst_stability_t;
    }
  }
}

/* The analysis's replays: their work added (the counters, and the time integrated weighted as above). */
static void add_replays(const mo_model *m, const parts *P, mo_stats *to) {
  for (int p = 0; p < P->n; ++p) {
    const part *pt = &P->p[p];
    if (pt->rep != p) continue;
    const mo_stats *now = &pt->d->stats, *was = &pt->before;
    mo_stats_add_counters(to, now, 1);
    mo_stats_add_counters(to, was, -1);
    to->restarts += now->restarts - was->restarts;
    to->integrated_s += (now->integrated_s - was->integrated_s) * pt->view.nact / m->nact;
    to->replays = now->replays > to->replays ? now->replays : to->replays;
    int threaded = now->threaded_passes - was->threaded_passes;
    to->threaded_passes = threaded > to->threaded_passes ? threaded : to->threaded_passes;
  }
}

/* Every part's snaps, with the whole model's actuator indices. */
static int merge_snaps(const parts *P, mo_data *d, mo_error *err) {
  int n = 0;
  for (int p = 0; p < P->n; ++p) n += data_of(P, p)->nsnap;
  if (n > d->snap_cap) {
    mo_snap *s = realloc(d->snaps, (size_t)n * sizeof *s);
    if (!s) return mo_fail(err, MO_ENOMEM, "out of memory for the snaps of %d parts", P->n);
    d->snaps = s;
    d->snap_cap = n;
  }
  d->nsnap = 0;
  for (int p = 0; p < P->n; ++p)
    for (int k = 0; k < data_of(P, p)->nsnap; ++k) {
      mo_snap x = data_of(P, p)->snaps[k];
      x.act = P->p[p].act[x.act];
      d->snaps[d->nsnap++] = x;
    }
  return MO_OK;
}

/* The growth of perturbations: the part with the largest stretch, its twins in the whole model's states. */
static void merge_growth(const mo_model *m, const parts *P, mo_growth *g) {
  int best = -1;
  int solves = 0, failures = 0, gersh = 0;
  for (int p = 0; p < P->n; ++p) {
    if (P->p[p].rep != p) continue; /* a twin's is its rep's */
    const mo_growth *q = &P->p[p].d->growth;
    solves += q->solves;
    failures += q->eig_failures;
    gersh += q->gershgorin;
    if (q->computed && (best < 0 || q->efolds > P->p[best].d->growth.efolds)) best = p;
  }
  g->computed = best >= 0;
  g->solves = solves;
  g->eig_failures = failures;
  g->gershgorin = gersh;
  g->twin_a = g->twin_b = -1;
  if (best < 0) return;
  const part *pt = &P->p[best];
  const mo_growth *q = &pt->d->growth;
  g->local = q->local;
  g->efolds = q->efolds;
  g->from = q->from;
  g->to = q->to;
  g->rate_max = q->rate_max;
  if (q->twin_a >= 0) {
    g->twin_a = m->act[pt->act[pt->m->dyn_act[q->twin_a]]].dyn;
    g->twin_b = m->act[pt->act[pt->m->dyn_act[q->twin_b]]].dyn;
  }
}

/* The parts' runs into the whole model's data, as if it had run them. */
static int merge_runs(const mo_model *m, const parts *P, mo_data *d, mo_error *err) {
  merge_stats(m, P, &d->stats);
  d->tol_scale = data_of(P, worst_part(P))->tol_scale; /* with its tightenings: the summary's rtol_used and atol_used */
  merge_growth(m, P, &d->growth);
  d->periodic_note[0] = '\0';
  for (int p = 0; p < P->n && !d->periodic_note[0]; ++p)
    if (data_of(P, p)->periodic_note[0])
      snprintf(d->periodic_note, sizeof d->periodic_note, "part %d of %d: %.200s", p + 1, P->n, data_of(P, p)->periodic_note);
  d->run_serial++;
  return merge_snaps(P, d, err);
}

/* Part p's recorded cycle, integrated again, into the whole's analysis (the samples on the analysis thread when
 * the run has one and the part is large enough, analysis/pipe.h), as run_parts took it the first time. */
typedef struct replay_ctx {
  parts *P;
  mo_data *whole;
} replay_ctx;

static int replay_part(void *ctx, int p, mo_error *err) {
  const replay_ctx *c = ctx;
  part *pt = &c->P->p[p];
  if (pt->rep != p) return MO_OK; /* its samples came with its rep's */
  mo_part_group g = group_of(c->P, p);
  mo_sink sink = mo_metrics_group_sink(c->whole, &g);
  int st = mo_pipe_run(pt->m, pt->d, &sink, mo_sim_replay, err);
  if (st == MO_OK) mo_metrics_group_end(c->whole, &g);
  return st;
}

static int analyse_parts(mo_run *r, parts *P, mo_error *err) {
  for (int p = 0; p < P->n; ++p)
    if (P->p[p].rep == p) P->p[p].before = P->p[p].d->stats;
  replay_ctx c = {P, r->data};
  int st = mo_metrics_compute_parts(r->model, r->data, P->n, (long)r->model->set.samples + 2, replay_part, &c, &r->metrics,
                                    err);
  if (st == MO_OK) add_replays(r->model, P, &r->data->stats);
  return st;
}

/* The summary's "parts" block of a network with two parts or more (NULL otherwise, or out of memory). */
static json_t *parts_json(const parts *P, int used, const char *why) {
  if (P->n < 2) return NULL;
  json_t *o = json_object();
  mo_json_set_int(o, "count", P->n);
  mo_json_put(o, "apart", json_boolean(used));
  mo_json_set_str(o, "why", why);
  if (used) {
    int lo = data_of(P, 0)->stats.cycles, hi = lo, unconverged = 0, tightened = 0;
    mo_json_set_int(o, "integrated", P->nrep);
    for (int p = 0; p < P->n; ++p) {
      const mo_stats *s = &data_of(P, p)->stats;
      lo = s->cycles < lo ? s->cycles : lo;
      hi = s->cycles > hi ? s->cycles : hi;
      unconverged += !s->converged;
      tightened += s->tightenings > 0;
    }
    mo_json_set_int(o, "cycles_min", lo);
    mo_json_set_int(o, "cycles_max", hi);
    mo_json_set_int(o, "unconverged", unconverged);
    mo_json_set_int(o, "tightened", tightened);
  }
  return o;
}

/* The whole network's run from its parts' (the parts made and run). */
static int run_apart(mo_run *r, parts *P, int *whole, char *why, size_t cap, mo_error *err) {
  double t0 = mo_now_s();
  int st = make_parts(r, P, err);
  if (st == MO_OK) st = run_parts(r, P, whole, why, cap, err);
  if (st != MO_OK || *whole) return st;
  if ((st = merge_runs(r->model, P, r->data, err)) != MO_OK) return st;
  r->data->stats.wall_s = mo_now_s() - t0;
  mo_metrics_free(r->metrics);
  r->metrics = NULL;
  if ((st = analyse_parts(r, P, err)) != MO_OK || r->metrics_only) return st;
  return mo_result_make(r->model, r->data, r->metrics, r->model_note, &r->result, err);
}

int mo_parts_exec(mo_run *r, int *used, json_t **note, mo_error *err) {
  *used = 0;
  *note = NULL;
  if (r->model->nact < MO_PARTS_MIN_ACTUATORS) return MO_OK; /* whole, and too small for a "parts" block to matter */
  parts P = {0};
  char why[240] = "";
  if (find_parts(r->model, &P) != MO_OK) {
    parts_free(&P);
    return mo_fail(err, MO_ENOMEM, "out of memory for the parts of the network");
  }
  int apart = P.n > 1 ? rule(r, &P, why, sizeof why) : 0;
  int st = MO_OK, whole = 1;
  if (apart) st = run_apart(r, &P, &whole, why, sizeof why, err);
  if (st == MO_OK && !whole) *used = P.n;
  long since = mo_json_failures();
  if (st == MO_OK) *note = parts_json(&P, *used > 0, why);
  if (st == MO_OK && P.n > 1 && (!*note || mo_json_failures() != since)) {
    json_decref(*note);
    *note = NULL;
    st = mo_fail(err, MO_ENOMEM, "out of memory for the parts summary");
  }
  parts_free(&P);
  return st;
}
