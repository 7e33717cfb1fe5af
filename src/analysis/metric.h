/*
 * analysis/metric.h: the registry of named scalar metrics of a run.
 *
 * One list (MO_METRIC_LIST) gives every metric its name, unit and meaning;
 * objectives, constraints, sweep columns, the optimiser's evaluation
 * records, the public mo_result_metric and every help text that lists
 * metrics are made from it.  Adding a metric: one X(...) line here and its
 * getter `metric_<name>` in metric.c.
 *
 * Metrics a scene does not define (a phase without an array, an area
 * without a cilium) are NaN.  An indexed metric is written name[i]:
 * stroke[i] is the curvature stroke of the i-th array actuator (of actuator
 * i when the scene has no array).
 */
#ifndef MORPHO_ANALYSIS_METRIC_H
#define MORPHO_ANALYSIS_METRIC_H

#include "analysis/analysis.h"
#include "engine/data.h"
#include "engine/model.h"

/* X(name, index suffix ("" or "[i]"), unit, description) */
#define MO_METRIC_LIST(X)                                                                                       \
  X(swept_area_m2, "", "m^2", "area enclosed by the cilium tip over the cycle")                                  \
  X(swept_area_signed_m2, "", "m^2", "the same, counter-clockwise positive")                                    \
  X(net_flow_speed_m_s, "", "m/s", "the paper's net flow estimate 0.5 A / (T h)")                               \
  X(area_rate_m2_s, "", "m^2/s", "swept area per unit time, A / T")                                             \
  X(phase_inflation_rad, "", "rad", "mean neighbour phase shift of the array on inflation, 2 pi delay / T")     \
  X(phase_deflation_rad, "", "rad", "the same on deflation")                                                    \
  X(phase_min_rad, "", "rad", "the smaller of the two phase shifts")                                            \
  X(delay_inflation_s, "", "s", "mean neighbour delay of the mid-stroke crossings on inflation")                \
  X(delay_deflation_s, "", "s", "the same on deflation")                                                        \
  X(wave_speed_inflation_m_s, "", "m/s", "array spacing / delay on inflation")                                  \
  X(wave_speed_deflation_m_s, "", "m/s", "array spacing / delay on deflation")                                  \
  X(stroke, "[i]", "1/m", "curvature stroke of the i-th array actuator (of actuator i without an array)")          \
  X(stroke_ratio, "", "1", "last array stroke / first")                                                         \
  X(stroke_uniformity, "", "1", "smallest array stroke / largest")                                              \
  X(carpet_row_delay_s, "", "s", "carpet: mean delay between neighbouring cilia along the rows (base mid-stroke rise)") \
  X(carpet_row_phase_rad, "", "rad", "carpet: the same as a phase shift, 2 pi delay / T")                            \
  X(carpet_row_wave_speed_m_s, "", "m/s", "carpet: spacing / row delay")                                           \
  X(carpet_across_delay_s, "", "s", "carpet: mean delay between neighbouring rows")                                \
  X(carpet_area_mean_m2, "", "m^2", "carpet: mean swept area of the cilia's tips")                                 \
  X(carpet_area_min_m2, "", "m^2", "carpet: smallest swept area of a cilium's tip")                                \
  X(period_s, "", "s", "the scene period")                                                                      \
  X(cycles, "", "1", "cycles simulated to the periodic steady state")

/** Metric identifiers. */
typedef enum mo_metric_id {
#define MO_METRIC_ENUM(name, suffix, unit, desc) MO_METRIC_##name,
  MO_METRIC_LIST(MO_METRIC_ENUM)
#undef MO_METRIC_ENUM
  MO_METRIC_COUNT
} mo_metric_id;

/** A parsed metric name. */
typedef struct mo_metric_ref {
  int id;    /**< mo_metric_id */
  int index; /**< element of an indexed metric */
} mo_metric_ref;

/** Parse a metric name ("swept_area_m2", "stroke[2]"); returns 0, or -1 if unknown. */
int mo_metric_parse(const char *name, mo_metric_ref *out);

/** Its value for a run (NaN when the scene does not define it; d may be NULL). */
double mo_metric_value(const mo_metric_ref *ref, const mo_model *m, const mo_data *d, const mo_metrics *mt);

/** Value of a metric by id (index 0 for indexed ones). */
double mo_metric_get(int id, const mo_model *m, const mo_data *d, const mo_metrics *mt);

/** Whether a metric is indexed. */
int mo_metric_indexed(int id);

/** Comma-separated list of the metric names (indexed ones as name[i]), for messages. */
const char *mo_metric_names(void);

/** The same names as a list of MO_METRIC_COUNT (for "did you mean"). */
const char *const *mo_metric_name_list(void);

#endif
