/* analysis/carpet.c: the metachronal wave of a carpet (see analysis/carpet.h). */
#include "analysis/carpet.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis.h"
#include "base/error.h"

void mo_tip_reset(mo_tip_acc *t) { memset(t, 0, sizeof *t); }

/* Pairs (i, i+1), i >= 1, relative to vertex 0, as physics/kinematics.c's shoelace. */
void mo_tip_add(mo_tip_acc *t, double x, double y) {
  if (t->n == 0) {
    t->x0 = x;
    t->y0 = y;
  } else if (t->n >= 2) {
    double xa = t->xp - t->x0, ya = t->yp - t->y0, xb = x - t->x0, yb = y - t->y0;
    t->sum += xa * yb - xb * ya;
  }
  t->xp = x;
  t->yp = y;
  t->n++;
}

double mo_tip_area(const mo_tip_acc *t) { return t->n >= 3 ? 0.5 * t->sum : 0.0; }

int mo_carpet_metrics_make(const mo_model *m, mo_carpet_metrics *c) {
  memset(c, 0, sizeof *c);
  size_t n = (size_t)m->carpet.rows * (size_t)m->carpet.cols;
  if (n == 0) return MO_OK;
  c->area = malloc(n * sizeof *c->area);
  c->phase = malloc(n * sizeof *c->phase);
  c->t_rise = malloc(n * sizeof *c->t_rise);
  if (!c->area || !c->phase || !c->t_rise) {
    mo_carpet_metrics_free(c);
    return MO_ENOMEM;
  }
  c->rows = m->carpet.rows;
  c->cols = m->carpet.cols;
  return MO_OK;
}

void mo_carpet_metrics_free(mo_carpet_metrics *c) {
  free(c->area);
  free(c->phase);
  free(c->t_rise);
  memset(c, 0, sizeof *c);
}

/* Mean wrapped delay between cilia i and j over the pairs (i, j) of the
 * grid one step apart along (dr, dc). */
static double mean_delay(const mo_carpet_metrics *c, double T, int dr, int dc) {
  double s = 0.0;
  int n = 0;
  for (int r = 0; r + dr < c->rows; ++r)
    for (int k = 0; k + dc < c->cols; ++k) {
      double a = c->t_rise[r * c->cols + k], b = c->t_rise[(r + dr) * c->cols + k + dc];
      if (!isfinite(a) || !isfinite(b)) continue;
      s += mo_wrap_delay(b - a, T);
      n++;
    }
  return n ? s / n : NAN;
}

void mo_carpet_finish(const mo_model *m, const mo_tip_acc *tips, mo_carpet_metrics *c) {
  if (c->rows == 0) return;
  double T = m->period;
  int n = c->rows * c->cols;
  double t0 = c->t_rise[0];
  c->area_mean = 0.0;
  c->area_min = INFINITY;
  c->nflat = 0;
  for (int i = 0; i < n; ++i) {
    c->area[i] = fabs(mo_tip_area(&tips[i]));
    c->area_mean += c->area[i] / n;
    if (c->area[i] < c->area_min) c->area_min = c->area[i];
    if (!isfinite(c->t_rise[i])) c->nflat++;
    double ph = fmod((c->t_rise[i] - t0) / T, 1.0);
    if (ph < 0.0) ph += 1.0;
    c->phase[i] = isfinite(c->t_rise[i]) && isfinite(t0) ? 2.0 * M_PI * ph : NAN;
  }
  c->row_delay = c->cols > 1 ? mean_delay(c, T, 0, 1) : NAN;
  c->across_delay = c->rows > 1 ? mean_delay(c, T, 1, 0) : NAN;
  c->row_phase = 2.0 * M_PI * c->row_delay / T;
  c->row_speed = c->row_delay != 0.0 ? m->carpet.spacing / c->row_delay : NAN;
}
