/* run.c: the shared scene pipeline (see run/run.h). */
#include "run/run.h"

#include <stdio.h>
#include <string.h>

#include "lab/fidelity.h"
#include "base/fsutil.h"
#include "report/output.h"
#include "engine/sim.h"

mo_run_opts mo_run_opts_default(void) {
  mo_run_opts o;
  memset(&o, 0, sizeof o);
  o.level = -2;
  return o;
}

void mo_run_apply(mo_spec *spec, const mo_run_opts *o) {
  if (!o) return;
  if (o->method) snprintf(spec->sim.method, sizeof spec->sim.method, "%s", o->method);
  if (o->rtol > 0.0) spec->sim.rtol = o->rtol;
  if (o->atol > 0.0) spec->sim.atol = o->atol;
  if (o->samples > 0) spec->sim.samples = o->samples;
  if (o->analysis_samples > 0) spec->sim.analysis_samples = o->analysis_samples;
  if (o->fixed_step > 0.0) spec->sim.fixed_step = o->fixed_step;
  if (o->level >= -1) spec->sim.model_level = o->level;
}

int mo_run_load(mo_run *r, const char *path, const mo_run_opts *o, mo_curve_cache *cache,
                mo_error *err) {
  memset(r, 0, sizeof *r);
  if (cache) {
    r->cache = cache;
  } else {
    r->cache = mo_curve_cache_make();
    r->own_cache = 1;
    if (!r->cache) return mo_fail(err, MO_ENOMEM, "out of memory");
  }
  int st = mo_spec_load(path, r->cache, &r->spec, &r->loc, err);
  if (st != MO_OK) return st;
  mo_run_apply(r->spec, o);
  if ((st = mo_model_compile(r->spec, &r->model, err)) != MO_OK) return st;
  return mo_data_make(r->model, &r->data, err);
}

int mo_run_exec(mo_run *r, mo_error *err) {
  int st;
  r->model_note[0] = '\0';
  if (r->spec->sim.model_level == -1) {
    mo_fidelity F;
    if ((st = mo_fidelity_run(r->spec, r->spec->sim.auto_tol, &F, err)) != MO_OK) return st;
    mo_model *m = NULL;
    if ((st = mo_model_compile_level(r->spec, F.chosen, &m, err)) != MO_OK) return st;
    mo_data_free(r->data);
    r->data = NULL;
    mo_model_free(r->model);
    r->model = m;
    if ((st = mo_data_make(m, &r->data, err)) != MO_OK) return st;
    snprintf(r->model_note, sizeof r->model_note, "model \"auto\": %s", F.why);
  }
  st = mo_simulate(r->model, r->data, err);
  if (st != MO_OK) return st;
  mo_metrics_free(r->metrics);
  r->metrics = NULL;
  return mo_analyze(r->model, r->data, &r->metrics, err);
}

int mo_run_write(const mo_run *r, const char *dir, mo_error *err) {
  int st = mo_mkdirs(dir, err);
  if (st != MO_OK) return st;
  char path[4096];
  json_t *sum = mo_summary_json(r->model, r->data, r->metrics);
  if (!sum) return mo_fail(err, MO_ENOMEM, "out of memory");
  if (r->model_note[0]) json_object_set_new(sum, "model_choice", json_string(r->model_note));
  snprintf(path, sizeof path, "%s/summary.json", dir);
  st = mo_write_json(path, sum, err);
  json_decref(sum);
  if (st != MO_OK) return st;
  snprintf(path, sizeof path, "%s/timeseries.csv", dir);
  return mo_write_timeseries(path, r->model, r->data, err);
}

void mo_run_free(mo_run *r) {
  mo_metrics_free(r->metrics);
  mo_data_free(r->data);
  mo_model_free(r->model);
  mo_spec_free(r->spec);
  mo_jsonloc_free(r->loc);
  if (r->own_cache) mo_curve_cache_free(r->cache);
  memset(r, 0, sizeof *r);
}
