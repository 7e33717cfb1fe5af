/*
 * report/series.h: the recorded series of a run as a table.
 *
 * Columns, SI units in their names: t_s, p_<source>_Pa, v_<actuator>_m3,
 * p_<actuator>_Pa, kappa_<actuator>_1_per_m, x_tip_m and y_tip_m (a
 * cilium), d_<actuator>_m (the tip drop of each array actuator, for the
 * kymograph) and q_<restrictor>_m3_s; one row per point of the converged
 * cycle's output grid (t from 0 to one period).  timeseries.csv is this
 * table, values as printf's "%.10g" writes them (byte for byte, by the
 * faster base/fmt.h).
 */
#ifndef MORPHO_REPORT_SERIES_H
#define MORPHO_REPORT_SERIES_H

#include <stdio.h>

#include "base/error.h"
#include "engine/data.h"
#include "engine/model.h"

/** A table of named columns. */
typedef struct mo_series {
  int ncol, nrow;
  char **name; /**< column names */
  double *v;   /**< values, row-major (nrow x ncol) */
} mo_series;

/** Build the table of the run in d (after mo_simulate). */
int mo_series_build(const mo_model *m, mo_data *d, mo_series *out, mo_error *err);

/** Free a table's contents (safe on a zeroed one). */
void mo_series_free(mo_series *s);

/** Write the table as CSV to fp, streamed through a small buffer; 0, or -1 on a write error. */
int mo_series_write_csv(const mo_series *s, FILE *fp);

/** The table as CSV text (a new string; NULL when out of memory). */
char *mo_series_csv(const mo_series *s, size_t *len);

#endif
