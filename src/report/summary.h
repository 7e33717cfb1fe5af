/*
 * report/summary.h: the summary of a run, and JSON output.
 *
 * summary.json: scene, period, cycles, periodic residual, solver settings
 * and statistics, per-actuator strokes and snaps, cilium swept area,
 * metachronal delays/speeds/phases and strokes, Reynolds numbers, mass
 * balance and warnings.  SI units throughout.  JSON is written with a
 * 2-space indent, 12 significant digits and a final newline.
 */
#ifndef MORPHO_REPORT_SUMMARY_H
#define MORPHO_REPORT_SUMMARY_H

#include <jansson.h>

#include "base/jsonpath.h" /* mo_json_num */

#include "analysis/analysis.h"
#include "engine/data.h"
#include "engine/model.h"
#include "base/error.h"

/** The summary of a run as a new JSON object (NULL when out of memory). */
json_t *mo_summary_json(const mo_model *m, const mo_data *d, const mo_metrics *mt);

/** Warnings as a JSON array of {code, element, message, hint} (engine/check.h). */
json_t *mo_warnings_json(const mo_warnings *L);

/** Write a JSON value, built since the failure count was since (base/jsonpath.h), to path atomically (2-space
 *  indent, sorted as built); MO_ENOMEM and nothing written if it lost a member. */
int mo_write_json(const char *path, const json_t *v, long since, mo_error *err);

/** A JSON value as text in morpho's format (a new string; NULL when out of memory). */
char *mo_json_text(const json_t *v);


#endif
