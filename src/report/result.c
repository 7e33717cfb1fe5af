/* report/result.c: results of a run (see report/result.h, morpho/result.h). */
#include "report/result.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/fsutil.h"
#include "base/jsonpath.h"
#include "base/outset.h"
#include "base/strbuf.h"
#include "report/summary.h"

void mo_result_free(mo_result *r) {
  if (!r) return;
  free(r->stroke);
  mo_warnings_free(&r->warn);
  mo_series_free(&r->series);
  mo_series_free(&r->kymo);
  mo_series_free(&r->phase);
  free(r->summary);
  free(r);
}

static int copy_metrics(const mo_model *m, const mo_data *d, const mo_metrics *mt, mo_result *r) {
  for (int id = 0; id < MO_METRIC_COUNT; ++id) r->metric[id] = mo_metric_indexed(id) ? NAN : mo_metric_get(id, m, d, mt);
  r->nstroke = m->array.n > 0 ? m->array.n : m->nact;
  r->stroke = malloc((size_t)(r->nstroke > 0 ? r->nstroke : 1) * sizeof *r->stroke);
  if (!r->stroke) return MO_ENOMEM;
  for (int i = 0; i < r->nstroke; ++i) {
    mo_metric_ref ref = {MO_METRIC_stroke, i};
    r->stroke[i] = mo_metric_value(&ref, m, d, mt);
  }
  r->converged = d->stats.converged;
  r->cycles = d->stats.cycles;
  return MO_OK;
}

static int make_summary(const mo_model *m, const mo_data *d, const mo_metrics *mt, const char *note, mo_result *r) {
  long failures = mo_json_failures();
  json_t *sum = mo_summary_json(m, d, mt);
  if (!sum) return MO_ENOMEM;
  if (note && note[0]) mo_json_put(sum, "model_choice", json_string(note));
  r->summary = mo_json_failures() == failures ? mo_json_text(sum) : NULL; /* no summary that lost a member */
  json_decref(sum);
  return r->summary ? MO_OK : MO_ENOMEM;
}

int mo_result_make(const mo_model *m, mo_data *d, const mo_metrics *mt, const char *note, mo_result **out, mo_error *err) {
  *out = NULL;
  mo_result *r = calloc(1, sizeof *r);
  if (!r) return mo_fail(err, MO_ENOMEM, "out of memory");
  int st = copy_metrics(m, d, mt, r);
  if (st == MO_OK) st = mo_warnings_append(&r->warn, &mt->warn);
  if (st == MO_OK && r->warn.lost) st = MO_ENOMEM; /* no result without its warnings */
  if (st == MO_OK) st = make_summary(m, d, mt, note, r);
  if (st != MO_OK) {
    mo_result_free(r);
    return mo_fail(err, st, "out of memory");
  }
  if ((st = mo_series_build(m, d, &r->series, err)) != MO_OK ||
      (st = mo_series_kymograph(m, d, &r->kymo, err)) != MO_OK ||
      (st = mo_series_phase_map(m, mt, &r->phase, err)) != MO_OK) {
    mo_result_free(r);
    return st;
  }
  *out = r;
  return MO_OK;
}

int mo_result_add_json(mo_result *r, const char *key, const json_t *value, mo_error *err) {
  long failures = mo_json_failures();
  json_t *sum = json_loads(r->summary, 0, NULL); /* the summary this module wrote: NULL only for want of memory */
  if (sum) mo_json_put(sum, key, json_deep_copy(value));
  char *text = sum && mo_json_failures() == failures ? mo_json_text(sum) : NULL; /* nothing read or built with a loss */
  json_decref(sum);
  if (!text) return mo_fail(err, MO_ENOMEM, "out of memory adding %s to the summary", key);
  free(r->summary);
  r->summary = text;
  return MO_OK;
}

int mo_analyze(const mo_model *m, mo_data *d, mo_result **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_analyze: no place for the result (out is NULL)");
  *out = NULL;
  if (!m || !d) return mo_fail(err, MO_EARG, "mo_analyze: NULL model or data");
  if (d->model != m) return mo_fail(err, MO_EARG, "mo_analyze: the data was last simulated with another model");
  mo_metrics *mt = NULL;
  int st = mo_metrics_compute_rows(m, d, 1, &mt, err);
  if (st == MO_OK) st = mo_result_make(m, d, mt, NULL, out, err);
  mo_metrics_free(mt);
  return st;
}

/* ---- accessors ----------------------------------------------------------------- */

int mo_result_metric(const mo_result *r, const char *name, double *value, mo_error *err) {
  if (!value) return mo_fail(err, MO_EARG, "mo_result_metric: no place for the value (value is NULL)");
  *value = NAN;
  mo_metric_ref ref;
  if (!r || !name) return mo_fail(err, MO_EARG, "mo_result_metric: NULL argument");
  if (mo_metric_parse(name, &ref) != 0)
    return mo_fail(err, MO_EARG, "unknown metric '%s', expected one of %s", name, mo_metric_names());
  if (ref.id == MO_METRIC_stroke)
    *value = ref.index < r->nstroke ? r->stroke[ref.index] : NAN;
  else
    *value = r->metric[ref.id];
  return MO_OK;
}

int mo_result_converged(const mo_result *r) { return r ? r->converged : 0; }

int mo_result_cycles(const mo_result *r) { return r ? r->cycles : 0; }

int mo_result_warning_count(const mo_result *r) { return r ? r->warn.n : 0; }

static const mo_warning *warning_at(const mo_result *r, int i) { return r && i >= 0 && i < r->warn.n ? &r->warn.w[i] : NULL; }

const char *mo_result_warning(const mo_result *r, int i) { return warning_at(r, i) ? warning_at(r, i)->msg : NULL; }

const char *mo_result_warning_code(const mo_result *r, int i) {
  return warning_at(r, i) ? mo_check_code(warning_at(r, i)->check) : NULL;
}

const char *mo_result_warning_element(const mo_result *r, int i) { return warning_at(r, i) ? warning_at(r, i)->element : NULL; }

const char *mo_result_warning_hint(const mo_result *r, int i) {
  return warning_at(r, i) ? mo_check_hint(warning_at(r, i)->check) : NULL;
}

int mo_result_series_columns(const mo_result *r) { return r ? r->series.ncol : 0; }

int mo_result_series_rows(const mo_result *r) { return r ? r->series.nrow : 0; }

const char *mo_result_series_name(const mo_result *r, int j) {
  return r && j >= 0 && j < r->series.ncol ? r->series.name[j] : NULL;
}

int mo_result_series_find(const mo_result *r, const char *name) {
  for (int j = 0; r && name && j < r->series.ncol; ++j)
    if (!strcmp(r->series.name[j], name)) return j;
  return -1;
}

int mo_result_series_column(const mo_result *r, int j, double *buf, size_t n) {
  if (!r || j < 0 || j >= r->series.ncol || (!buf && n > 0)) return -1;
  size_t k = (size_t)r->series.nrow < n ? (size_t)r->series.nrow : n;
  for (size_t i = 0; i < k; ++i) buf[i] = r->series.v[i * (size_t)r->series.ncol + (size_t)j];
  return (int)k;
}

const double *mo_result_series_data(const mo_result *r) { return r ? r->series.v : NULL; }

size_t mo_result_summary_json(const mo_result *r, char *buf, size_t cap) {
  return mo_text_out(r ? r->summary : NULL, buf, cap);
}

/* The files of a result, in commit order: the tables, then the summary. */
enum { OUT_TIMESERIES, OUT_KYMOGRAPH, OUT_PHASEMAP, OUT_SUMMARY, OUT_COUNT };
static const char *const out_name[OUT_COUNT] = {"timeseries.csv", "kymograph.csv", "phase-map.csv", "summary.json"};

/* A table's text into file i of the set, checksummed on the way. */
typedef struct set_file {
  mo_outset *o;
  int i;
} set_file;

static int put_set_file(void *ctx, const char *p, size_t n) {
  set_file *f = ctx;
  return mo_outset_write(f->o, f->i, p, n);
}

/* File i of the set written to its temporary (not yet committed). */
static int stage_file(const mo_result *r, mo_outset *o, int i, mo_error *err) {
  const mo_series *table[OUT_SUMMARY] = {&r->series, &r->kymo, &r->phase};
  if (i != OUT_TIMESERIES && i != OUT_SUMMARY && table[i]->ncol == 0) return MO_OK; /* no array, no carpet */
  FILE *fp = mo_outset_open(o, i, 1, err);
  if (!fp) return MO_EIO;
  int bad;
  if (i == OUT_SUMMARY) {
    bad = mo_outset_write(o, i, r->summary, strlen(r->summary));
  } else {
    setvbuf(fp, NULL, _IONBF, 0); /* the writer's own 64 KB chunks go out as they are, one write each */
    set_file f = {o, i};
    bad = mo_series_write_csv_to(table[i], put_set_file, &f, o->stop);
  }
  if (bad == -2) return mo_fail(err, MO_EINTERRUPTED, "%s: interrupted while writing %s, nothing written", o->dir, out_name[i]);
  if (bad) return mo_fail(err, MO_EIO, "%s/%s: write failed", o->dir, out_name[i]);
  return MO_OK;
}

int mo_result_write_set(const mo_result *r, const char *dir, const mo_interrupt *stop,
                        void (*at_step)(void *user, int k, const char *step), void *user, mo_error *err) {
  if (!r || !dir) return mo_fail(err, MO_EARG, "mo_result_write: NULL argument");
  mo_outset o;
  int st = mo_outset_begin(&o, dir, out_name, OUT_COUNT, stop, err);
  if (st != MO_OK) return st;
  o.at_step = at_step;
  o.user = user;
  /* atomic, not fsynced: a run is quick to repeat, and the fsyncs took longer than the solver */
  for (int i = 0; st == MO_OK && i < OUT_COUNT; ++i) st = stage_file(r, &o, i, err);
  if (st == MO_OK) return mo_outset_commit(&o, err);
  mo_outset_abort(&o);
  return st;
}

int mo_result_write(const mo_result *r, const char *dir, mo_error *err) {
  return mo_result_write_set(r, dir, NULL, NULL, NULL, err);
}
