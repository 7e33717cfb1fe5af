/*
 * engine/record.c: resolve "simulate.record" (load/spec.h) into the
 * model's record selection (engine/model.h), and "simulate.analysis" into
 * whether the recorded cycle is kept whole or streamed (engine/data.h).
 */
#include "engine/record.h"

#include <stdlib.h>
#include <string.h>

#include "base/suggest.h"
#include "engine/data.h"

static int *index_list(int n) { return malloc((size_t)(n > 0 ? n : 1) * sizeof(int)); }

/* Cells of the full table: t, sources, v/p/kappa per actuator, tip, array drops, flows. */
static long full_cells(const mo_model *m) {
  long ncol = 1 + m->nsrc + 3L * m->nact + (m->cilium.nseg > 0 ? 2 : 0) + m->array.n + m->nedge;
  return ncol * (long)m->set.samples;
}

static int record_everything(mo_model *m, mo_record *r) {
  r->sources = 1;
  r->tip = m->cilium.nseg > 0;
  r->act = index_list(m->nact);
  r->edge = index_list(m->nedge);
  if (!r->act || !r->edge) return MO_ENOMEM;
  for (int a = 0; a < m->nact; ++a) r->act[r->nact++] = a;
  for (int e = 0; e < m->nedge; ++e) r->edge[r->nedge++] = e;
  return MO_OK;
}

static int touches_source(const mo_edge *e) { return e->a.src >= 0 || e->b.src >= 0; }

static int record_sources(mo_model *m, mo_record *r) {
  r->sources = 1;
  r->tip = m->cilium.nseg > 0;
  r->act = index_list(0);
  r->edge = index_list(m->nedge);
  if (!r->act || !r->edge) return MO_ENOMEM;
  for (int e = 0; e < m->nedge; ++e)
    if (touches_source(&m->edge[e])) r->edge[r->nedge++] = e;
  return MO_OK;
}

static int record_nothing(mo_record *r) {
  r->act = index_list(0);
  r->edge = index_list(0);
  return r->act && r->edge ? MO_OK : MO_ENOMEM;
}

static int edge_of_restrictor(const mo_model *m, const char *id) {
  for (int e = 0; e < m->nedge; ++e)
    if (!strcmp(m->edge[e].id, id)) return e;
  return -1;
}

static int restrictor_exists(const mo_model *m, const char *id) {
  for (int i = 0; i < m->nres; ++i)
    if (!strcmp(m->res_id[i], id)) return 1;
  return 0;
}

static int custom_actuators(const mo_spec *s, mo_model *m, mo_record *r, mo_error *err) {
  const mo_spec_record *w = &s->sim.record;
  unsigned char *want = calloc((size_t)(m->nact > 0 ? m->nact : 1), 1);
  if (!want) return mo_fail(err, MO_ENOMEM, "out of memory");
  for (int a = 0; a < m->nact; ++a) want[a] = (unsigned char)w->act_all;
  for (int i = 0; i < w->nact; ++i) {
    int a = mo_model_actuator(m, w->act[i]);
    if (a < 0) {
      char path[96];
      snprintf(path, sizeof path, "simulate.record.actuators[%d]", i);
      free(want);
      char msg[MO_ERROR_MAX];
      snprintf(msg, sizeof msg, "unknown actuator '%.200s', expected an actuator id", w->act[i]);
      const char **ids = malloc((size_t)(m->nact > 0 ? m->nact : 1) * sizeof *ids);
      for (int j = 0; ids && j < m->nact; ++j) ids[j] = m->act[j].id;
      if (ids) mo_suggest_append(msg, sizeof msg, w->act[i], ids, m->nact);
      free(ids);
      return mo_spec_fail(s, err, MO_ESCENE, path, 0, "%s", msg);
    }
    want[a] = 1;
  }
  int k = 0;
  for (int a = 0; a < m->nact; ++a)
    if (want[a] && k++ % w->every == 0) r->act[r->nact++] = a;
  free(want);
  return MO_OK;
}

static int custom_restrictors(const mo_spec *s, mo_model *m, mo_record *r, mo_error *err) {
  const mo_spec_record *w = &s->sim.record;
  if (w->res_all)
    for (int e = 0; e < m->nedge; ++e) r->edge[r->nedge++] = e;
  for (int i = 0; i < w->nres && !w->res_all; ++i) {
    char path[96];
    snprintf(path, sizeof path, "simulate.record.restrictors[%d]", i);
    int e = edge_of_restrictor(m, w->res[i]);
    if (e < 0 && !restrictor_exists(m, w->res[i]))
      return mo_spec_fail(s, err, MO_ESCENE, path, 0, "unknown restrictor '%s', expected a restrictor id", w->res[i]);
    if (e < 0)
      return mo_spec_fail(s, err, MO_ESCENE, path, 0,
                          "restrictor '%s' joins pressure-controlled nodes rigidly and carries no computed flow, expected a restrictor with a dynamic end",
                          w->res[i]);
    /* the loader refuses a repeated id; a spec made otherwise must not overrun the list */
    if (r->nedge == m->nedge)
      return mo_spec_fail(s, err, MO_ESCENE, path, 0, "restrictor '%s' is listed again, expected each id once", w->res[i]);
    r->edge[r->nedge++] = e;
  }
  return MO_OK;
}

static int record_custom(const mo_spec *s, mo_model *m, mo_record *r, mo_error *err) {
  const mo_spec_record *w = &s->sim.record;
  r->sources = w->sources;
  r->tip = w->tip && m->cilium.nseg > 0;
  r->act = index_list(m->nact);
  r->edge = index_list(m->nedge);
  if (!r->act || !r->edge) return mo_fail(err, MO_ENOMEM, "out of memory");
  int st = custom_actuators(s, m, r, err);
  return st == MO_OK ? custom_restrictors(s, m, r, err) : st;
}

/* The recorded array members, in array order. */
static int record_array(mo_model *m, mo_record *r) {
  r->arr = index_list(m->array.n);
  if (!r->arr) return MO_ENOMEM;
  unsigned char *rec = calloc((size_t)(m->nact > 0 ? m->nact : 1), 1);
  if (!rec) return MO_ENOMEM;
  for (int i = 0; i < r->nact; ++i) rec[r->act[i]] = 1;
  for (int i = 0; i < m->array.n; ++i)
    if (rec[m->array.act[i]]) r->arr[r->narr++] = i;
  free(rec);
  return MO_OK;
}

int mo_model_compile_record(const mo_spec *s, mo_model *m, mo_error *err) {
  mo_record *r = &m->record;
  memset(r, 0, sizeof *r);
  int mode = s->sim.record.mode, st;
  if (mode == MO_RECORD_AUTO) {
    r->reduced = full_cells(m) > MO_RECORD_AUTO_CELLS;
    mode = r->reduced ? MO_RECORD_SOURCES : MO_RECORD_ALL;
  }
  if (mode == MO_RECORD_CUSTOM) {
    if ((st = record_custom(s, m, r, err)) != MO_OK) return st;
  } else {
    st = mode == MO_RECORD_ALL ? record_everything(m, r) : mode == MO_RECORD_SOURCES ? record_sources(m, r) : record_nothing(r);
    if (st != MO_OK) return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  if (record_array(m, r) != MO_OK) return mo_fail(err, MO_ENOMEM, "out of memory");
  return MO_OK;
}

void mo_model_mark_paths(mo_model *m, const unsigned char *on) {
  m->npath = 0;
  for (int i = 0; i < m->ndyn; ++i)
    if (on[m->dyn_act[i]]) m->path_dyn[m->npath++] = i;
}

int mo_model_compile_paths(mo_model *m, mo_error *err) {
  m->npath = 0;
  m->path_dyn = index_list(m->ndyn);
  unsigned char *on = calloc((size_t)(m->nact > 0 ? m->nact : 1), 1);
  if (!m->path_dyn || !on) {
    free(on);
    return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  for (int s = 0; s < m->cilium.nseg; ++s) on[m->cilium.act[s]] = 1;
  for (int i = 0; i < m->carpet.rows * m->carpet.cols; ++i) on[m->carpet.base[i]] = on[m->carpet.tip[i]] = 1;
  mo_model_mark_paths(m, on);
  free(on);
  return MO_OK;
}

void mo_model_compile_keep(const mo_spec *s, mo_model *m) {
  mo_settings *st = &m->set;
  st->stream_dv = st->periodic_tol;
  if (s->sim.keep >= 0) {
    st->keep = s->sim.keep;
    return;
  }
  double bytes = (double)mo_trace_samples_bound(m, 1.0) * (double)(m->nact + m->nsrc + 1) * (double)sizeof(double);
  st->keep = bytes <= (double)MO_TRACE_BUDGET_BYTES ? MO_KEEP_TRACE : MO_KEEP_STREAM;
}

void mo_record_free(mo_record *r) {
  free(r->act);
  free(r->arr);
  free(r->edge);
  memset(r, 0, sizeof *r);
}
