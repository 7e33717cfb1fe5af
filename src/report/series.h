/*
 * report/series.h: the recorded series of a run as a table.
 *
 * The columns are those the scene records (analysis/record.h); one row per
 * point of the converged cycle's output grid (t from 0 to one period).
 * timeseries.csv is this table, values as printf's "%.10g" writes them
 * (byte for byte, by the faster base/fmt.h); kymograph.csv the kymograph
 * of an array.
 */
#ifndef MORPHO_REPORT_SERIES_H
#define MORPHO_REPORT_SERIES_H

#include <stdio.h>

#include "analysis/analysis.h"
#include "base/error.h"
#include "morpho/hooks.h"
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
 * the rows mo_metrics_compute_rows filled, which it takes over (without a
 * copy; a second build of the same run comes from the kept trace, or needs
 * mo_metrics_compute_rows again), or from the kept trace.
 */
int mo_series_build(const mo_model *m, mo_data *d, mo_series *out, mo_error *err);

/**
 * The kymograph of the run (t_s and d_<actuator>_m of every array
 * actuator; empty without an array), after mo_metrics_compute_rows, whose
 * rows it takes over.
 */
int mo_series_kymograph(const mo_model *m, mo_data *d, mo_series *out, mo_error *err);

/** Free a table's contents (safe on a zeroed one). */
void mo_series_free(mo_series *s);

/** Write the table as CSV to fp, streamed through a small buffer; 0, or -1 on a write error. */
int mo_series_write_csv(const mo_series *s, FILE *fp);

/** The same, stopping with -2 at the next 64 KB chunk once stop is raised (NULL: never). */
int mo_series_write_csv_until(const mo_series *s, FILE *fp, const mo_interrupt *stop);

/** Where the CSV text goes, n bytes at a time: 0, or -1 on a write error. */
typedef int (*mo_csv_put)(void *ctx, const char *p, size_t n);

/** The same through put (mo_series_write_csv_until writes to a stream). */
int mo_series_write_csv_to(const mo_series *s, mo_csv_put put, void *ctx, const mo_interrupt *stop);

/** The table as CSV text (a new string; NULL when out of memory). */
char *mo_series_csv(const mo_series *s, size_t *len);

/**
 * The carpet's phase map (empty without a carpet): one row per cilium,
 * row-major, with columns row, col (1-based), x_m, y_m, t_mid_rise_s,
 * phase_rad and swept_area_m2 (analysis/carpet.h).  phase-map.csv.
 */
int mo_series_phase_map(const mo_model *m, const mo_metrics *mt, mo_series *out, mo_error *err);

#endif
