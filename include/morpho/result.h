/*
 * morpho/result.h: what a simulation found.
 *
 * A result is self-contained: it keeps the metrics of the converged cycle,
 * the recorded series on the output grid and the summary, and needs
 * neither the model nor the data once made.
 *
 * Metrics are read by name (mo_metric_count and mo_metric_name list them):
 *   double a;  mo_result_metric(r, "swept_area_m2", &a, &err);
 * Series are columns over the converged cycle (t_s first):
 *   int j = mo_result_series_find(r, "x_tip_m");
 *   double *x = malloc(mo_result_series_rows(r) * sizeof *x);
 *   mo_result_series_column(r, j, x, mo_result_series_rows(r));
 * mo_result_summary_json gives the whole summary (README, "Outputs").
 */
#ifndef MORPHO_RESULT_H
#define MORPHO_RESULT_H

#include <stddef.h>

#include "morpho/export.h"
#include "morpho/status.h"

MO_BEGIN_DECLS

/** The result of one simulation (opaque). */
typedef struct mo_result mo_result;

struct mo_model;
struct mo_data;

/** Analyse the run in data (after mo_simulate) into a new result. */
MO_API int mo_analyze(const struct mo_model *model, struct mo_data *data, mo_result **out, mo_error *err);

/** Free a result; NULL is a no-op. */
MO_API void mo_result_free(mo_result *result);

/* ---- metrics --------------------------------------------------------------- */

/** Number of named metrics. */
MO_API int mo_metric_count(void);

/** Name of metric i, e.g. "swept_area_m2" or "stroke[i]" (NULL if out of range). */
MO_API const char *mo_metric_name(int i);

/** Its unit, e.g. "m^2" ("1" for a pure number). */
MO_API const char *mo_metric_unit(int i);

/** Its meaning in a few words. */
MO_API const char *mo_metric_description(int i);

/**
 * The value of a metric ("stroke[2]" for an indexed one).  A metric the
 * scene does not define (a phase without an array) is NaN.  Returns MO_OK,
 * or MO_EARG for an unknown name.
 */
MO_API int mo_result_metric(const mo_result *result, const char *name, double *value, mo_error *err);

/** True if the run reached its periodic steady state. */
MO_API int mo_result_converged(const mo_result *result);

/** Cycles simulated. */
MO_API int mo_result_cycles(const mo_result *result);

/* ---- warnings ---------------------------------------------------------------- */

/** Number of warnings (no convergence, extrapolated curves, ...). */
MO_API int mo_result_warning_count(const mo_result *result);

/** Warning i, one line naming the element and the value (NULL if out of range). */
MO_API const char *mo_result_warning(const mo_result *result, int i);

/** The code of warning i, e.g. "flow-regime" (README, "Warnings"; NULL if out of range). */
MO_API const char *mo_result_warning_code(const mo_result *result, int i);

/** The id of the element warning i is about ("" for the scene; NULL if out of range). */
MO_API const char *mo_result_warning_element(const mo_result *result, int i);

/** The hint at the likely fix of warning i (NULL if out of range). */
MO_API const char *mo_result_warning_hint(const mo_result *result, int i);

/* ---- series ---------------------------------------------------------------------- */

/** Columns of the recorded series (t_s, p_<source>_Pa, v_<actuator>_m3, ...). */
MO_API int mo_result_series_columns(const mo_result *result);

/** Rows: points of the output grid over one period. */
MO_API int mo_result_series_rows(const mo_result *result);

/** Name of column j (NULL if out of range). */
MO_API const char *mo_result_series_name(const mo_result *result, int j);

/** Index of the column with this name, or -1. */
MO_API int mo_result_series_find(const mo_result *result, const char *name);

/** Copy column j into buf (at most n values); returns the number copied, or -1. */
MO_API int mo_result_series_column(const mo_result *result, int j, double *buf, size_t n);

/** The whole table, row-major (rows x columns), owned by the result. */
MO_API const double *mo_result_series_data(const mo_result *result);

/* ---- files and text ------------------------------------------------------------- */

/**
 * The summary as JSON text into buf (cap bytes, NUL-terminated if cap > 0).
 * Returns the length of the whole text, so a call with cap 0 sizes buf;
 * 0 (and "") when out of memory for it (the text is never empty).
 */
MO_API size_t mo_result_summary_json(const mo_result *result, char *buf, size_t cap);

/**
 * Write summary.json and timeseries.csv into dir (created if needed).  The
 * two appear together or not at all (README, "Outputs").
 */
MO_API int mo_result_write(const mo_result *result, const char *dir, mo_error *err);

MO_END_DECLS

#endif
