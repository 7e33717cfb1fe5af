/* report/series.c: the recorded series as a table (see report/series.h). */
#include "report/series.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis.h"
#include "base/fmt.h"
#include "physics/kinematics.h"

void mo_series_free(mo_series *s) {
  for (int j = 0; s->name && j < s->ncol; ++j) free(s->name[j]);
  free(s->name);
  free(s->v);
  memset(s, 0, sizeof *s);
}

static int add_name(mo_series *s, int cap, const char *fmt, const char *id) {
  if (s->ncol >= cap) return -1;
  char buf[512];
  snprintf(buf, sizeof buf, fmt, id);
  s->name[s->ncol] = strdup(buf);
  return s->name[s->ncol++] ? 0 : -1;
}

/* The column names, in the order mo_series_build fills the rows. */
static int make_names(const mo_model *m, mo_series *s, int cap) {
  int bad = add_name(s, cap, "%s", "t_s");
  for (int i = 0; i < m->nsrc; ++i) bad |= add_name(s, cap, "p_%s_Pa", m->src_id[i]);
  for (int a = 0; a < m->nact; ++a) bad |= add_name(s, cap, "v_%s_m3", m->act[a].id);
  for (int a = 0; a < m->nact; ++a) bad |= add_name(s, cap, "p_%s_Pa", m->act[a].id);
  for (int a = 0; a < m->nact; ++a) bad |= add_name(s, cap, "kappa_%s_1_per_m", m->act[a].id);
  if (m->cilium.nseg > 0) bad |= add_name(s, cap, "%s", "x_tip_m") | add_name(s, cap, "%s", "y_tip_m");
  for (int i = 0; i < m->array.n; ++i) bad |= add_name(s, cap, "d_%s_m", m->act[m->array.act[i]].id);
  for (int e = 0; e < m->nedge; ++e) bad |= add_name(s, cap, "q_%s_m3_s", m->edge[e].id);
  return bad;
}

/* One row from trace sample i. */
static void fill_row(const mo_model *m, mo_data *d, int i, double *kbuf, double *row) {
  const mo_trace *tr = &d->trace;
  int c = 0;
  row[c++] = tr->t[i];
  for (int s = 0; s < m->nsrc; ++s) row[c++] = tr->ps[(size_t)i * m->nsrc + s];
  for (int a = 0; a < m->nact; ++a) row[c++] = tr->v[(size_t)i * m->nact + a];
  for (int a = 0; a < m->nact; ++a) {
    double p;
    if (m->act[a].kind == MO_ACT_PRESSURE)
      p = tr->ps[(size_t)i * m->nsrc + m->act[a].src];
    else
      mo_curve_pressure(m->act[a].curve, d->acc_p[a], tr->v[(size_t)i * m->nact + a], &p, NULL);
    row[c++] = p;
  }
  for (int a = 0; a < m->nact; ++a) row[c++] = mo_trace_kappa(m, d, i, a);
  if (m->cilium.nseg > 0) {
    mo_trace_tip(m, d, i, kbuf, &row[c], &row[c + 1]);
    c += 2;
  }
  for (int j = 0; j < m->array.n; ++j)
    row[c++] = mo_arc_drop(mo_trace_kappa(m, d, i, m->array.act[j]), m->array.segment_length);
  for (int e = 0; e < m->nedge; ++e) row[c++] = mo_trace_flow(m, d, i, e);
}

int mo_series_build(const mo_model *m, mo_data *d, mo_series *s, mo_error *err) {
  memset(s, 0, sizeof *s);
  int cap = 1 + m->nsrc + 3 * m->nact + 2 + m->array.n + m->nedge;
  const mo_trace *tr = &d->trace;
  int nrow = 0;
  for (int i = 0; i < tr->n; ++i) nrow += (tr->flag[i] & MO_SAMPLE_OUTPUT) != 0;
  s->name = calloc((size_t)cap, sizeof *s->name);
  s->v = malloc((size_t)(nrow > 0 ? nrow : 1) * (size_t)cap * sizeof *s->v);
  double *kbuf = malloc((size_t)(m->cilium.nseg > 0 ? m->cilium.nseg : 1) * sizeof *kbuf);
  if (!s->name || !s->v || !kbuf || make_names(m, s, cap) != 0) {
    free(kbuf);
    mo_series_free(s);
    return mo_fail(err, MO_ENOMEM, "out of memory for the series (%d columns x %d rows)", cap, nrow);
  }
  for (int i = 0; i < tr->n; ++i) {
    if (!(tr->flag[i] & MO_SAMPLE_OUTPUT)) continue;
    fill_row(m, d, i, kbuf, s->v + (size_t)s->nrow * (size_t)s->ncol);
    s->nrow++;
  }
  free(kbuf);
  return MO_OK;
}

/* The text goes out in chunks of this many bytes, through one buffer: on
 * this machine a first-touched page costs some 15 us of CPU, so the 150
 * pages of a whole Figure 4 table held as one string took longer than
 * formatting it. */
#define CSV_CHUNK (64 * 1024)

/* The output buffer of mo_series_write_csv. */
typedef struct csv_out {
  FILE *fp;
  char *buf, *o, *end; /* end: room left for one more field and its separator */
  int bad;
} csv_out;

static void csv_flush(csv_out *c) {
  size_t n = (size_t)(c->o - c->buf);
  if (!c->bad && n) c->bad = fwrite(c->buf, 1, n, c->fp) != n;
  c->o = c->buf;
}

/* The header and the rows with mo_fmt_g10: the bytes of "%.10g", without printf's cost. */
int mo_series_write_csv(const mo_series *s, FILE *fp) {
  csv_out c = {fp, malloc(CSV_CHUNK), NULL, NULL, 0};
  if (!c.buf) return -1;
  c.o = c.buf;
  c.end = c.buf + CSV_CHUNK - MO_FMT_G10_MAX - 1;
  for (int j = 0; j < s->ncol; ++j) {
    size_t n = strlen(s->name[j]);
    if (n + 2 > (size_t)(c.end - c.o)) csv_flush(&c);
    if (n + 2 > (size_t)(c.end - c.o)) { /* a name longer than the buffer: straight out */
      c.bad |= fwrite(s->name[j], 1, n, fp) != n;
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
  return c.bad ? -1 : 0;
}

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
