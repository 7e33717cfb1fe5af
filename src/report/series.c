/* report/series.c: the recorded series as a table (see report/series.h). */
#include "report/series.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/record.h"
#include "analysis/stream.h"
#include "base/fmt.h"
#include "base/strbuf.h"

void mo_series_free(mo_series *s) {
  for (int j = 0; s->name && j < s->ncol; ++j) free(s->name[j]);
  free(s->name);
  free(s->v);
  memset(s, 0, sizeof *s);
}

static int make_names(mo_series *s, int ncol, void (*name)(const mo_model *, int, char *, size_t),
                      const mo_model *m) {
  s->name = calloc((size_t)(ncol > 0 ? ncol : 1), sizeof *s->name);
  if (!s->name) return -1;
  for (int j = 0; j < ncol; ++j) {
    char buf[512];
    name(m, j, buf, sizeof buf);
    if (!(s->name[j] = strdup(buf))) return -1;
    s->ncol++;
  }
  return 0;
}

static void kymo_name(const mo_model *m, int j, char *buf, size_t cap) {
  if (j == 0) snprintf(buf, cap, "t_s");
  else snprintf(buf, cap, "d_%s_m", m->act[m->array.act[j - 1]].id);
}

/* Take over the rows the analyser filled for this run (first-touching a
 * copy of a Figure 4 table's 90 pages took longer than formatting it). */
static int take_rows(mo_series *s, mo_rows *rows) {
  long nrow;
  s->v = mo_rows_take(rows, &nrow);
  if (!s->v && !(s->v = malloc(sizeof *s->v))) return -1;
  s->nrow = (int)nrow;
  return 0;
}

/* Rows from the kept trace's output samples. */
static int trace_rows(const mo_model *m, mo_data *d, mo_series *s, int ncol) {
  const mo_trace *tr = &d->trace;
  int nrow = 0;
  for (int i = 0; i < tr->n; ++i) nrow += (tr->flag[i] & MO_SAMPLE_OUTPUT) != 0;
  s->v = malloc((size_t)(nrow > 0 ? nrow : 1) * (size_t)(ncol > 0 ? ncol : 1) * sizeof *s->v);
  double *kbuf = malloc((size_t)(m->cilium.nseg > 0 ? m->cilium.nseg : 1) * sizeof *kbuf);
  if (!s->v || !kbuf) {
    free(kbuf);
    return -1;
  }
  for (int i = 0; i < tr->n; ++i) {
    if (!(tr->flag[i] & MO_SAMPLE_OUTPUT)) continue;
    mo_record_row(m, mo_data_accels(d), tr->t[i], tr->v + (size_t)i * m->nact, tr->ps + (size_t)i * m->nsrc, kbuf,
                  s->v + (size_t)s->nrow * (size_t)ncol);
    s->nrow++;
  }
  free(kbuf);
  return 0;
}

static mo_analyzer *rows_of_run(mo_data *d) {
  mo_analyzer *an = d->analyzer;
  return an && an->rows_serial == d->run_serial && d->run_serial != 0 ? an : NULL;
}

int mo_series_build(const mo_model *m, mo_data *d, mo_series *s, mo_error *err) {
  memset(s, 0, sizeof *s);
  int ncol = mo_record_ncol(m);
  mo_analyzer *an = rows_of_run(d);
  int bad = make_names(s, ncol, mo_record_name, m);
  if (!bad && an && an->want_rows && an->rows.ncol == ncol) bad = take_rows(s, &an->rows);
  else if (!bad && m->set.keep == MO_KEEP_TRACE) bad = trace_rows(m, d, s, ncol);
  else if (!bad) {
    mo_series_free(s);
    return mo_fail(err, MO_EINTERNAL, "the timeseries of a streamed run needs mo_metrics_compute_rows first");
  }
  if (bad) {
    mo_series_free(s);
    return mo_fail(err, MO_ENOMEM, "out of memory for the series (%d columns)", ncol);
  }
  return MO_OK;
}

int mo_series_kymograph(const mo_model *m, mo_data *d, mo_series *s, mo_error *err) {
  memset(s, 0, sizeof *s);
  int ncol = mo_kymo_ncol(m);
  if (ncol == 0) return MO_OK;
  mo_analyzer *an = rows_of_run(d);
  if (!an || an->kymo.ncol != ncol)
    return mo_fail(err, MO_EINTERNAL, "the kymograph needs mo_metrics_compute_rows first");
  if (make_names(s, ncol, kymo_name, m) != 0 || take_rows(s, &an->kymo) != 0) {
    mo_series_free(s);
    return mo_fail(err, MO_ENOMEM, "out of memory for the kymograph (%d columns)", ncol);
  }
  return MO_OK;
}

/* The text goes out in chunks of this many bytes, through one buffer: a
 * first-touched page costs about 8 us on the VM this was measured on (the
 * "touch" column of `morpho bench process`), so the 150 pages of a whole
 * Figure 4 table held as one string would cost more than formatting it. */
#define CSV_CHUNK (64 * 1024)

/* The output buffer of mo_series_write_csv. */
typedef struct csv_out {
  mo_csv_put put;
  void *ctx;
  char *buf, *o, *end; /* end: room left for one more field and its separator */
  int bad;             /* -1 a write failed, -2 interrupted */
  const mo_interrupt *stop;
} csv_out;

static void csv_flush(csv_out *c) {
  size_t n = (size_t)(c->o - c->buf);
  if (!c->bad && n && c->put(c->ctx, c->buf, n) != 0) c->bad = -1;
  if (!c->bad && mo_interrupt_raised(c->stop)) c->bad = -2; /* Ctrl-C during a long table: stop at the next chunk */
  c->o = c->buf;
}

/* The header and the rows with mo_fmt_g10: the bytes of "%.10g", without printf's cost. */
int mo_series_write_csv_to(const mo_series *s, mo_csv_put put, void *ctx, const mo_interrupt *stop) {
  csv_out c = {put, ctx, malloc(CSV_CHUNK), NULL, NULL, 0, stop};
  if (!c.buf) return -1;
  c.o = c.buf;
  c.end = c.buf + CSV_CHUNK - MO_FMT_G10_MAX - 1;
  for (int j = 0; j < s->ncol; ++j) {
    size_t n = strlen(s->name[j]);
    if (n + 2 > (size_t)(c.end - c.o)) csv_flush(&c);
    if (n + 2 > (size_t)(c.end - c.o)) { /* a name longer than the buffer: straight out */
      if (put(ctx, s->name[j], n) != 0) c.bad = -1;
      n = 0;
    }
    memcpy(c.o, s->name[j], n);
    c.o += n;
    *c.o++ = j + 1 < s->ncol ? ',' : '\n';
  }
  if (s->ncol == 0) *c.o++ = '\n';
  for (int i = 0; !c.bad && i < s->nrow; ++i) {
    const double *row = s->v + (size_t)i * (size_t)s->ncol;
    for (int j = 0; j < s->ncol; ++j) {
      if (c.o >= c.end) csv_flush(&c);
      if (j) *c.o++ = ',';
      c.o += mo_fmt_g10(c.o, row[j]);
    }
    *c.o++ = '\n';
  }
  csv_flush(&c);
  free(c.buf);
  return c.bad;
}

static int put_stream(void *fp, const char *p, size_t n) { return fwrite(p, 1, n, fp) == n ? 0 : -1; }

int mo_series_write_csv_until(const mo_series *s, FILE *fp, const mo_interrupt *stop) {
  return mo_series_write_csv_to(s, put_stream, fp, stop);
}

int mo_series_write_csv(const mo_series *s, FILE *fp) { return mo_series_write_csv_to(s, put_stream, fp, NULL); }

char *mo_series_csv(const mo_series *s, size_t *len) {
  char *text = NULL;
  size_t n = 0;
  FILE *fp = open_memstream(&text, &n);
  if (!fp) return NULL;
  int bad = mo_series_write_csv(s, fp);
  if (fclose(fp) != 0 || bad) {
    free(text);
    return NULL;
  }
  *len = n;
  return text;
}

static const char *const phase_cols[] = {"row", "col", "x_m", "y_m", "t_mid_rise_s", "phase_rad", "swept_area_m2"};

static void phase_name(const mo_model *m, int j, char *buf, size_t cap) {
  (void)m;
  snprintf(buf, cap, "%s", phase_cols[j]);
}

int mo_series_phase_map(const mo_model *m, const mo_metrics *mt, mo_series *s, mo_error *err) {
  memset(s, 0, sizeof *s);
  if (!mt->has_carpet) return MO_OK;
  const mo_carpet_metrics *k = &mt->carpet;
  int ncol = (int)(sizeof phase_cols / sizeof phase_cols[0]);
  size_t n = (size_t)k->rows * (size_t)k->cols;
  if (make_names(s, ncol, phase_name, m) != 0 || !(s->v = malloc(n * (size_t)ncol * sizeof *s->v))) {
    mo_series_free(s);
    return mo_fail(err, MO_ENOMEM, "out of memory for the phase map");
  }
  for (int r = 0; r < k->rows; ++r)
    for (int c = 0; c < k->cols; ++c) {
      double *row = s->v + (size_t)s->nrow++ * (size_t)ncol;
      int i = r * k->cols + c;
      row[0] = r + 1;
      row[1] = c + 1;
      row[2] = c * m->carpet.spacing;
      row[3] = r * m->carpet.row_spacing;
      row[4] = k->t_rise[i];
      row[5] = k->phase[i];
      row[6] = k->area[i];
    }
  return MO_OK;
}
