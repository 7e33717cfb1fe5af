/*
 * report/output.h: run results as files.
 *
 * summary.json: scene, period, cycles, periodic residual, solver settings
 * and statistics, per-actuator strokes and snaps, cilium swept area,
 * metachronal delays/speeds/phases and strokes, Reynolds numbers, mass
 * balance and warnings.  timeseries.csv: the converged cycle on the uniform
 * output grid.  SI units throughout; column names carry them
 * (t_s, p_<id>_Pa, v_<id>_m3, kappa_<id>_1_per_m, x_tip_m, ...).
 * Both files are written atomically.
 */
#ifndef MORPHO_OUTPUT_H
#define MORPHO_OUTPUT_H

#include <jansson.h>

#include "analysis/analysis.h"
#include "engine/data.h"
#include "engine/model.h"
#include "morpho/status.h"

/** The summary of a run as a new JSON object (NULL when out of memory). */
json_t *mo_summary_json(const mo_model *m, const mo_data *d, const mo_metrics *mt);

/** Write a JSON value to path atomically (2-space indent, sorted as built). */
int mo_write_json(const char *path, const json_t *v, mo_error *err);

/** Write the converged cycle's output grid as CSV to path atomically. */
int mo_write_timeseries(const char *path, const mo_model *m, mo_data *d, mo_error *err);

/** A JSON number, or null for NaN/Inf. */
json_t *mo_json_num(double x);

#endif
