/*
 * report/result.h: the result object of morpho/result.h.
 *
 * A result is self-contained: every non-indexed metric's value, the
 * strokes (the indexed stroke[i]), the warnings, the series table and the
 * summary as JSON text, taken from the model, data and metrics of a run.
 */
#ifndef MORPHO_REPORT_RESULT_H
#define MORPHO_REPORT_RESULT_H

#include "analysis/analysis.h"
#include "analysis/metric.h"
#include "engine/data.h"
#include "engine/model.h"
#include "morpho/result.h"
#include "report/series.h"

#include <jansson.h>

struct mo_result {
  double metric[MO_METRIC_COUNT]; /**< non-indexed metrics (NaN if undefined) */
  int nstroke;
  double *stroke;                 /**< stroke[i] */
  int converged, cycles;
  mo_warnings warn;               /**< the run's warnings (engine/check.h) */
  mo_series series;               /**< the recorded series */
  mo_series kymo;                 /**< the kymograph of an array (empty without one) */
  mo_series phase;                /**< the phase map of a carpet (empty without one) */
  char *summary;                  /**< summary.json's text */
};

/**
 * Make a result from a run.  note, if not NULL or empty, is added to the
 * summary as "model_choice" (how "model": "auto" chose the level).
 */
int mo_result_make(const mo_model *m, mo_data *d, const mo_metrics *mt, const char *note, mo_result **out, mo_error *err);

/** Add (or replace) a top-level entry of the summary (a copy of value). */
int mo_result_add_json(mo_result *r, const char *key, const json_t *value, mo_error *err);
/**
 * Write the result's files into dir as one set with a manifest
 * (base/outset.h): summary.json, timeseries.csv and, with an array or a
 * carpet, kymograph.csv and phase-map.csv.  A raised stop flag (NULL:
 * never) aborts with MO_EINTERRUPTED and writes nothing; at_step (NULL:
 * none) is the set's test hook.  mo_result_write is this without either.
 */
int mo_result_write_set(const mo_result *r, const char *dir, const mo_interrupt *stop,
                        void (*at_step)(void *user, int k, const char *step), void *user, mo_error *err);

#endif
