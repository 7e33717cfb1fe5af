/* metric.c: the metric registry (see analysis/metric.h). */
#include "analysis/metric.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum {
  M_AREA, M_AREA_SIGNED, M_FLOW_SPEED, M_AREA_RATE, M_PHASE_INF, M_PHASE_DEF, M_PHASE_MIN, M_DELAY_INF,
  M_DELAY_DEF, M_SPEED_INF, M_SPEED_DEF, M_STROKE, M_STROKE_RATIO, M_STROKE_UNIF, M_PERIOD, M_CYCLES, M_COUNT
};

static const char *const names[M_COUNT] = {
    "swept_area_m2", "swept_area_signed_m2", "net_flow_speed_m_s", "area_rate_m2_s",
    "phase_inflation_rad", "phase_deflation_rad", "phase_min_rad", "delay_inflation_s",
    "delay_deflation_s", "wave_speed_inflation_m_s", "wave_speed_deflation_m_s", "stroke[i]",
    "stroke_ratio", "stroke_uniformity", "period_s", "cycles"};

const char *mo_metric_names(void) {
  return "swept_area_m2, swept_area_signed_m2, net_flow_speed_m_s, area_rate_m2_s, phase_inflation_rad, "
         "phase_deflation_rad, phase_min_rad, delay_inflation_s, delay_deflation_s, wave_speed_inflation_m_s, "
         "wave_speed_deflation_m_s, stroke[i], stroke_ratio, stroke_uniformity, period_s, cycles";
}

int mo_metric_parse(const char *name, mo_metric_ref *out) {
  out->index = 0;
  if (!strncmp(name, "stroke[", 7)) {
    char *end;
    long i = strtol(name + 7, &end, 10);
    if (end == name + 7 || strcmp(end, "]") != 0 || i < 0) return -1;
    out->id = M_STROKE;
    out->index = (int)i;
    return 0;
  }
  for (int i = 0; i < M_COUNT; ++i) {
    if (i == M_STROKE) continue;
    if (!strcmp(names[i], name)) {
      out->id = i;
      return 0;
    }
  }
  return -1;
}

static double array_stroke(const mo_model *m, const mo_metrics *mt, int i) {
  if (m->array.n > 0) return i < m->array.n ? mt->act[m->array.act[i]].stroke : NAN;
  return i < m->nact ? mt->act[i].stroke : NAN;
}

double mo_metric_value(const mo_metric_ref *r, const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  switch (r->id) {
  case M_AREA: return mt->has_cilium ? mt->area : NAN;
  case M_AREA_SIGNED: return mt->has_cilium ? mt->area_signed : NAN;
  case M_FLOW_SPEED: return mt->has_cilium ? mt->flow_speed : NAN;
  case M_AREA_RATE: return mt->has_cilium ? mt->area / m->period : NAN;
  case M_PHASE_INF: return mt->has_array ? mt->phase_inflation : NAN;
  case M_PHASE_DEF: return mt->has_array ? mt->phase_deflation : NAN;
  case M_PHASE_MIN: return mt->has_array ? fmin(mt->phase_inflation, mt->phase_deflation) : NAN;
  case M_DELAY_INF: return mt->has_array ? mt->delay_inflation : NAN;
  case M_DELAY_DEF: return mt->has_array ? mt->delay_deflation : NAN;
  case M_SPEED_INF: return mt->has_array ? mt->speed_inflation : NAN;
  case M_SPEED_DEF: return mt->has_array ? mt->speed_deflation : NAN;
  case M_STROKE: return array_stroke(m, mt, r->index);
  case M_STROKE_RATIO: {
    int n = m->array.n > 0 ? m->array.n : m->nact;
    double a = array_stroke(m, mt, 0);
    return a > 0.0 ? array_stroke(m, mt, n - 1) / a : NAN;
  }
  case M_STROKE_UNIF: {
    int n = m->array.n > 0 ? m->array.n : m->nact;
    double lo = INFINITY, hi = 0.0;
    for (int i = 0; i < n; ++i) {
      double s = array_stroke(m, mt, i);
      if (s < lo) lo = s;
      if (s > hi) hi = s;
    }
    return hi > 0.0 ? lo / hi : NAN;
  }
  case M_PERIOD: return m->period;
  case M_CYCLES: return d ? (double)d->stats.cycles : NAN;
  }
  return NAN;
}
