/*
 * report/series.h: the recorded series of a run as a table.
 *
 * The columns are those the scene records (analysis/record.h); one row per
 * point of the converged cycle's output grid (t from 0 to one period).
 * timeseries.csv is this table, values with 10 significant digits;
 * kymograph.csv the kymograph of an array.
 */
#ifndef MORPHO_REPORT_SERIES_H
#define MORPHO_REPORT_SERIES_H

#include "base/error.h"
#include "engine/data.h"
#include "engine/model.h"

/** A table of named columns. */
typedef struct mo_series {
  int ncol, nrow;
  char **name; /**< column names */
  double *v;   /**< values, row-major (nrow x ncol) */
} mo_series;

/**
 * Build the timeseries of the run in d (columns in analysis/record.h): from
 * the rows mo_metrics_compute_rows filled, or from the kept trace.
 */
int mo_series_build(const mo_model *m, mo_data *d, mo_series *out, mo_error *err);

/**
 * The kymograph of the run (t_s and d_<actuator>_m of every array
 * actuator; empty without an array), after mo_metrics_compute_rows.
 */
int mo_series_kymograph(const mo_model *m, mo_data *d, mo_series *out, mo_error *err);

/** Free a table's contents (safe on a zeroed one). */
void mo_series_free(mo_series *s);

/** The table as CSV text (a new string; NULL when out of memory). */
char *mo_series_csv(const mo_series *s, size_t *len);

#endif
