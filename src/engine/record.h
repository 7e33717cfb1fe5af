/*
 * engine/record.h: what a run records, resolved from the scene.
 *
 * "simulate.record" picks the timeseries columns (engine/model.h,
 * mo_record): "auto" (default) records everything unless the table would
 * exceed MO_RECORD_AUTO_CELLS values, and then only the sources (their
 * pressures, the flows out of them, the cilium's tip), which keeps a
 * 10^4-actuator timeseries small; "all", "sources", "none", or an object
 * {"sources", "tip", "actuators": "all" | "none" | [ids], "every": k,
 * "restrictors": "all" | "none" | [ids]}.  "simulate.analysis" ("auto",
 * "trace", "stream") says whether the recorded cycle is kept whole for the
 * analysis or streamed through it (analysis/stream.h); "auto" keeps it when
 * it fits MO_TRACE_BUDGET_BYTES.
 */
#ifndef MORPHO_ENGINE_RECORD_H
#define MORPHO_ENGINE_RECORD_H

#include "base/error.h"
#include "engine/model.h"
#include "load/spec.h"

/** Resolve the record selection into m->record (after the actuators, edges and kinematics). */
int mo_model_compile_record(const mo_spec *s, mo_model *m, mo_error *err);

/** The dynamic actuators whose state change samples the cycle (cilium and carpet segments). */
int mo_model_compile_paths(mo_model *m, mo_error *err);

/** Those actuators anew: the dynamic ones with on[a] set (a part's model, run/parts.h, takes its whole's). */
void mo_model_mark_paths(mo_model *m, const unsigned char *on);

/** Resolve keep and the streaming resolution into m->set (after the other settings and paths). */
void mo_model_compile_keep(const mo_spec *s, mo_model *m);

/** Free a record selection. */
void mo_record_free(mo_record *r);

#endif
