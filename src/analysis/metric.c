/* analysis/metric.c: the metric registry's getters (see analysis/metric.h). */
#include "analysis/metric.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "morpho/result.h"

typedef double (*metric_getter)(const mo_model *m, const mo_data *d, const mo_metrics *mt, int index);

static double array_stroke(const mo_model *m, const mo_metrics *mt, int i) {
  if (m->array.n > 0) return i >= 0 && i < m->array.n ? mt->act[m->array.act[i]].stroke : NAN;
  return i >= 0 && i < m->nact ? mt->act[i].stroke : NAN;
}

static int array_length(const mo_model *m) { return m->array.n > 0 ? m->array.n : m->nact; }

#define CILIUM(x) (mt->has_cilium ? (x) : NAN)
#define ARRAY(x) (mt->has_array ? (x) : NAN)
#define UNUSED (void)m, (void)d, (void)mt, (void)i

static double metric_swept_area_m2(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CILIUM(mt->area);
}
static double metric_swept_area_signed_m2(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CILIUM(mt->area_signed);
}
static double metric_net_flow_speed_m_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CILIUM(mt->flow_speed);
}
static double metric_area_rate_m2_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CILIUM(mt->area / m->period);
}
static double metric_phase_inflation_rad(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return ARRAY(mt->phase_inflation);
}
static double metric_phase_deflation_rad(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return ARRAY(mt->phase_deflation);
}
static double metric_phase_min_rad(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return ARRAY(fmin(mt->phase_inflation, mt->phase_deflation));
}
static double metric_delay_inflation_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return ARRAY(mt->delay_inflation);
}
static double metric_delay_deflation_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return ARRAY(mt->delay_deflation);
}
static double metric_wave_speed_inflation_m_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return ARRAY(mt->speed_inflation);
}
static double metric_wave_speed_deflation_m_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return ARRAY(mt->speed_deflation);
}
static double metric_stroke(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  (void)d;
  return array_stroke(m, mt, i);
}
static double metric_stroke_ratio(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  double first = array_stroke(m, mt, 0);
  return first > 0.0 ? array_stroke(m, mt, array_length(m) - 1) / first : NAN;
}
static double metric_stroke_uniformity(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  double lo = INFINITY, hi = 0.0;
  for (int k = 0; k < array_length(m); ++k) {
    double s = array_stroke(m, mt, k);
    if (s < lo) lo = s;
    if (s > hi) hi = s;
  }
  return hi > 0.0 ? lo / hi : NAN;
}
#define CARPET(x) (mt->has_carpet ? (x) : NAN)

static double metric_carpet_row_delay_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CARPET(mt->carpet.row_delay);
}
static double metric_carpet_row_phase_rad(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CARPET(mt->carpet.row_phase);
}
static double metric_carpet_row_wave_speed_m_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CARPET(mt->carpet.row_speed);
}
static double metric_carpet_across_delay_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CARPET(mt->carpet.across_delay);
}
static double metric_carpet_area_mean_m2(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CARPET(mt->carpet.area_mean);
}
static double metric_carpet_area_min_m2(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return CARPET(mt->carpet.area_min);
}
static double metric_period_s(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return m->period;
}
static double metric_cycles(const mo_model *m, const mo_data *d, const mo_metrics *mt, int i) {
  UNUSED;
  return d ? (double)d->stats.cycles : NAN;
}

#undef CILIUM
#undef ARRAY
#undef UNUSED

typedef struct metric_info {
  const char *name, *suffix, *unit, *desc;
  metric_getter get;
} metric_info;

static const metric_info metrics[MO_METRIC_COUNT] = {
#define MO_METRIC_INFO(name, suffix, unit, desc) {#name, suffix, unit, desc, metric_##name},
    MO_METRIC_LIST(MO_METRIC_INFO)
#undef MO_METRIC_INFO
};

static const char metric_name_text[] =
#define MO_METRIC_TEXT(name, suffix, unit, desc) ", " #name suffix
    MO_METRIC_LIST(MO_METRIC_TEXT)
#undef MO_METRIC_TEXT
    ;

static const char *const metric_full_names[MO_METRIC_COUNT] = {
#define MO_METRIC_FULL(name, suffix, unit, desc) #name suffix,
    MO_METRIC_LIST(MO_METRIC_FULL)
#undef MO_METRIC_FULL
};

int mo_metric_indexed(int id) { return id >= 0 && id < MO_METRIC_COUNT && metrics[id].suffix[0] != '\0'; }

const char *mo_metric_names(void) { return metric_name_text + 2; }

const char *const *mo_metric_name_list(void) { return metric_full_names; }

int mo_metric_parse(const char *name, mo_metric_ref *out) {
  out->index = 0;
  for (int i = 0; i < MO_METRIC_COUNT; ++i) {
    size_t n = strlen(metrics[i].name);
    if (strncmp(name, metrics[i].name, n) != 0) continue;
    const char *rest = name + n;
    if (!mo_metric_indexed(i)) {
      if (*rest) continue;
      out->id = i;
      return 0;
    }
    if (*rest != '[') continue;
    char *end;
    long k = strtol(rest + 1, &end, 10);
    if (end == rest + 1 || strcmp(end, "]") != 0 || k < 0 || k > 1000000000L) return -1;
    out->id = i;
    out->index = (int)k;
    return 0;
  }
  return -1;
}

double mo_metric_value(const mo_metric_ref *r, const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  if (r->id < 0 || r->id >= MO_METRIC_COUNT) return NAN;
  return metrics[r->id].get(m, d, mt, r->index);
}

double mo_metric_get(int id, const mo_model *m, const mo_data *d, const mo_metrics *mt) {
  mo_metric_ref r = {id, 0};
  return mo_metric_value(&r, m, d, mt);
}

/* ---- public names (morpho/result.h) ------------------------------------------ */

int mo_metric_count(void) { return MO_METRIC_COUNT; }

const char *mo_metric_name(int i) { return i >= 0 && i < MO_METRIC_COUNT ? metric_full_names[i] : NULL; }

const char *mo_metric_unit(int i) { return i >= 0 && i < MO_METRIC_COUNT ? metrics[i].unit : NULL; }

const char *mo_metric_description(int i) { return i >= 0 && i < MO_METRIC_COUNT ? metrics[i].desc : NULL; }
