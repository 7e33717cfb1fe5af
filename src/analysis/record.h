/*
 * analysis/record.h: the recorded columns of a run, filled sample by sample.
 *
 * The timeseries has the columns that the model's record selection
 * (engine/model.h, mo_record; the scene's "simulate.record") names, SI
 * units in their names:
 *     t_s, p_<source>_Pa, v_<actuator>_m3, p_<actuator>_Pa,
 *     kappa_<actuator>_1_per_m, x_tip_m and y_tip_m (a cilium),
 *     d_<actuator>_m (the tip drop of each recorded array actuator),
 *     q_<restrictor>_m3_s,
 * one row per point of the converged cycle's output grid.  The kymograph
 * has t_s and d_<actuator>_m for every array actuator, whatever is
 * recorded, on at most MO_KYMO_MAX_CELLS values (output rows are thinned
 * evenly when the array is long).  Both are filled from a sample (every
 * actuator's volume and every source's pressure at one time), so the same
 * code serves a kept trace and a streamed cycle.
 */
#ifndef MORPHO_ANALYSIS_RECORD_H
#define MORPHO_ANALYSIS_RECORD_H

#include "base/error.h"
#include "engine/data.h"
#include "analysis/analysis.h"
#include "engine/model.h"

/** Most values the kymograph keeps (rows x actuators): 32 MB of doubles. */
#define MO_KYMO_MAX_CELLS (1L << 22)

/** A growing table of rows with a fixed number of columns. */
typedef struct mo_rows {
  int ncol;  /**< columns */
  long nrow; /**< rows filled */
  long cap;  /**< rows it may hold */
  size_t room; /**< doubles allocated */
  double *v; /**< nrow x ncol, row-major */
} mo_rows;

/** Columns of the timeseries. */
int mo_record_ncol(const mo_model *m);

/** Name of timeseries column j into buf (cap bytes). */
void mo_record_name(const mo_model *m, int j, char *buf, size_t cap);

/**
 * One timeseries row at time t (since the cycle start) from a sample's
 * volumes v (every actuator) and source pressures ps; kbuf holds one
 * double per cilium segment.
 */
void mo_record_row(const mo_model *m, mo_accels ac, double t, const double *v, const double *ps, double *kbuf,
                   double *row);

/** Columns of the kymograph (t and one per array actuator; 0 without an array). */
int mo_kymo_ncol(const mo_model *m);

/** Every how many output rows the kymograph keeps one. */
int mo_kymo_stride(const mo_model *m);

/** One kymograph row (t, then the tip drop of every array actuator, m). */
void mo_kymo_row(const mo_model *m, mo_accels ac, double t, const double *v, double *row);

/**
 * The first timeseries column of the array's tip drops when the record
 * holds every array actuator in array order (its d columns are then the
 * kymograph's), else -1.
 */
int mo_record_array_column(const mo_model *m);

/** The kymograph row of a timeseries row whose drops start at column d0 (mo_record_array_column). */
void mo_kymo_row_from(const mo_model *m, const double *series_row, int d0, double *row);

/** Empty the table and make room for cap rows of ncol columns. */
int mo_rows_reset(mo_rows *r, int ncol, long cap);

/** The next row to fill (NULL when full). */
double *mo_rows_next(mo_rows *r);

/** Free a table's storage. */
void mo_rows_free(mo_rows *r);

/**
 * Hand the filled rows over to the caller (free() them), leaving the table
 * empty with no storage (ncol -1: no table until the next reset); *nrow
 * gets the rows filled.  NULL when there is nothing to take.
 */
double *mo_rows_take(mo_rows *r, long *nrow);

#endif
