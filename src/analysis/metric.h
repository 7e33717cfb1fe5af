/*
 * analysis/metric.h: named scalar metrics of a run, for objectives,
 * constraints and sweep columns.
 *
 *   swept_area_m2, swept_area_signed_m2   cilium loop area
 *   net_flow_speed_m_s                    0.5 A / (T h), the paper's estimate
 *   area_rate_m2_s                        A / T (swept area per unit time)
 *   phase_inflation_rad, phase_deflation_rad, phase_min_rad
 *   delay_inflation_s, delay_deflation_s
 *   wave_speed_inflation_m_s, wave_speed_deflation_m_s
 *   stroke[i]          curvature stroke (1/m) of the i-th array actuator
 *                      (of actuator i when the scene has no array)
 *   stroke_ratio       last array stroke / first
 *   stroke_uniformity  smallest array stroke / largest
 *   period_s, cycles
 */
#ifndef MORPHO_METRIC_H
#define MORPHO_METRIC_H

#include "analysis/analysis.h"
#include "engine/data.h"
#include "engine/model.h"

/** A parsed metric name. */
typedef struct mo_metric_ref {
  int id;    /**< which metric */
  int index; /**< element for stroke[i] */
} mo_metric_ref;

/** Parse a metric name; returns 0, or -1 if unknown. */
int mo_metric_parse(const char *name, mo_metric_ref *out);

/** Its value for a run (NaN when the scene does not define it). */
double mo_metric_value(const mo_metric_ref *ref, const mo_model *m, const mo_data *d, const mo_metrics *mt);

/** Comma-separated list of the metric names, for messages. */
const char *mo_metric_names(void);

#endif
