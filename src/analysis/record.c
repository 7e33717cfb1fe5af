/* analysis/record.c: the recorded columns (see analysis/record.h). */
#include "analysis/record.h"

#include <stdio.h>
#include <stdlib.h>

#include "analysis/analysis.h"
#include "physics/kinematics.h"

int mo_record_ncol(const mo_model *m) {
  const mo_record *r = &m->record;
  return 1 + (r->sources ? m->nsrc : 0) + 3 * r->nact + (r->tip ? 2 : 0) + r->narr + r->nedge;
}

void mo_record_name(const mo_model *m, int j, char *buf, size_t cap) {
  const mo_record *r = &m->record;
  int ns = r->sources ? m->nsrc : 0;
  if (j == 0) {
    snprintf(buf, cap, "t_s");
    return;
  }
  j -= 1;
  if (j < ns) {
    snprintf(buf, cap, "p_%s_Pa", m->src_id[j]);
    return;
  }
  j -= ns;
  static const char *const act_fmt[3] = {"v_%s_m3", "p_%s_Pa", "kappa_%s_1_per_m"};
  if (j < 3 * r->nact) {
    snprintf(buf, cap, act_fmt[j / r->nact], m->act[r->act[j % r->nact]].id);
    return;
  }
  j -= 3 * r->nact;
  if (r->tip && j < 2) {
    snprintf(buf, cap, j == 0 ? "x_tip_m" : "y_tip_m");
    return;
  }
  j -= r->tip ? 2 : 0;
  if (j < r->narr) {
    snprintf(buf, cap, "d_%s_m", m->act[m->array.act[r->arr[j]]].id);
    return;
  }
  j -= r->narr;
  snprintf(buf, cap, "q_%s_m3_s", m->edge[r->edge[j]].id);
}

/* Pressure of actuator a at volume v (its source's for a pressure-controlled one). */
static double act_pressure(const mo_model *m, mo_accels ac, int a, double v, const double *ps) {
  if (m->act[a].kind == MO_ACT_PRESSURE) return ps[m->act[a].src];
  double p;
  mo_curve_pressure(m->act[a].curve, &ac.p[a], v, &p, NULL);
  return p;
}

/* The curvature of actuator a: the row's own kappa column when every actuator is recorded (in
 * index order, so column k0 + a), else evaluated again. */
static double row_kappa(const mo_model *m, mo_accels ac, const double *v, const double *row, int k0, int a) {
  return m->record.nact == m->nact ? row[k0 + a] : mo_sample_kappa(m, ac, v, a);
}

void mo_record_row(const mo_model *m, mo_accels ac, double t, const double *v, const double *ps, double *kbuf,
                   double *row) {
  const mo_record *r = &m->record;
  int c = 0;
  row[c++] = t;
  if (r->sources)
    for (int s = 0; s < m->nsrc; ++s) row[c++] = ps[s];
  for (int i = 0; i < r->nact; ++i) row[c++] = v[r->act[i]];
  for (int i = 0; i < r->nact; ++i) row[c++] = act_pressure(m, ac, r->act[i], v[r->act[i]], ps);
  int k0 = c;
  for (int i = 0; i < r->nact; ++i) row[c++] = mo_sample_kappa(m, ac, v, r->act[i]);
  if (r->tip) {
    mo_sample_tip(m, ac, v, kbuf, &row[c], &row[c + 1]);
    c += 2;
  }
  for (int i = 0; i < r->narr; ++i)
    row[c++] = mo_arc_drop(row_kappa(m, ac, v, row, k0, m->array.act[r->arr[i]]), m->array.segment_length);
  for (int i = 0; i < r->nedge; ++i) row[c++] = mo_sample_flow(m, ac, v, ps, r->edge[i]);
}

int mo_record_array_column(const mo_model *m) {
  const mo_record *r = &m->record;
  if (m->array.n <= 0 || r->narr != m->array.n) return -1;
  for (int i = 0; i < r->narr; ++i)
    if (r->arr[i] != i) return -1;
  return 1 + (r->sources ? m->nsrc : 0) + 3 * r->nact + (r->tip ? 2 : 0);
}

int mo_kymo_ncol(const mo_model *m) { return m->array.n > 0 ? 1 + m->array.n : 0; }

int mo_kymo_stride(const mo_model *m) {
  if (m->array.n <= 0) return 1;
  long rows = MO_KYMO_MAX_CELLS / m->array.n;
  if (rows < 2) rows = 2;
  long stride = ((long)m->set.samples + rows - 1) / rows;
  return stride < 1 ? 1 : (int)stride;
}

void mo_kymo_row(const mo_model *m, mo_accels ac, double t, const double *v, double *row) {
  row[0] = t;
  for (int i = 0; i < m->array.n; ++i)
    row[1 + i] = mo_arc_drop(mo_sample_kappa(m, ac, v, m->array.act[i]), m->array.segment_length);
}

void mo_kymo_row_from(const mo_model *m, const double *series_row, int d0, double *row) {
  row[0] = series_row[0];
  for (int i = 0; i < m->array.n; ++i) row[1 + i] = series_row[d0 + i];
}

int mo_rows_reset(mo_rows *r, int ncol, long cap) {
  size_t need = (size_t)(cap > 0 ? cap : 1) * (size_t)(ncol > 0 ? ncol : 1);
  r->nrow = 0;
  r->ncol = ncol;
  r->cap = cap;
  if (need <= r->room) return MO_OK;
  double *nv = realloc(r->v, need * sizeof *nv);
  if (!nv) {
    r->cap = 0;
    return MO_ENOMEM;
  }
  r->v = nv;
  r->room = need;
  return MO_OK;
}

double *mo_rows_next(mo_rows *r) {
  if (r->nrow >= r->cap) return NULL;
  return r->v + (size_t)(r->nrow++) * (size_t)r->ncol;
}

void mo_rows_free(mo_rows *r) {
  free(r->v);
  r->v = NULL;
  r->ncol = 0;
  r->nrow = r->cap = 0;
  r->room = 0;
}

double *mo_rows_take(mo_rows *r, long *nrow) {
  double *v = r->v;
  *nrow = r->nrow;
  r->v = NULL;
  r->ncol = -1;
  r->nrow = r->cap = 0;
  r->room = 0;
  return v;
}
