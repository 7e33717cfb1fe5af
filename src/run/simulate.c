/*
 * run/simulate.c: the public mo_simulate (morpho/simulate.h).
 *
 * The engine integrates and records the converged cycle (engine/sim.h);
 * a cycle that is streamed rather than kept (model keep = MO_KEEP_STREAM)
 * has its first analysis pass taken while it is integrated, so that
 * mo_analyze then needs only one replay (analysis/stream.h).  So does a
 * kept cycle when the pass can go to the analysis thread (analysis/pipe.h):
 * it then overlaps the integration, where reading the trace afterwards
 * would come after it.
 */
#include "morpho/simulate.h"

#include "analysis/analysis.h"
#include "analysis/pipe.h"
#include "engine/sim.h"

static int live_first_pass(const mo_model *m, const mo_data *d) {
  return m->set.keep == MO_KEEP_STREAM || mo_pipe_wanted(m, d);
}

int mo_simulate(const mo_model *m, mo_data *d, mo_error *err) {
  if (!m || !d) return mo_fail(err, MO_EARG, "mo_simulate: NULL model or data");
  if (!live_first_pass(m, d)) return mo_sim_run(m, d, NULL, err);
  mo_sink live;
  int st = mo_metrics_begin_live(m, d, &live, err);
  if (st != MO_OK) return st;
  st = mo_pipe_run(m, d, &live, mo_sim_run, err);
  mo_metrics_end_live(d);
  return st;
}
