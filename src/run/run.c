/* run/run.c: the shared scene pipeline (see run/run.h). */
#include "run/run.h"

#include <stdio.h>
#include <string.h>

#include "base/jsonpath.h"
#include "engine/sim.h"
#include "engine/trueperiod.h"
#include "run/fidelity.h"
#include "run/parts.h"
#include "report/result.h"

mo_run_opts mo_run_opts_default(void) {
  mo_run_opts o;
  memset(&o, 0, sizeof o);
  o.level = MO_LEVEL_SCENE;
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
  if (o->level != MO_LEVEL_SCENE) spec->sim.model_level = o->level;
  if (o->keep_tolerances) spec->sim.periodic_tighten = 0;
}

int mo_run_load_scene(mo_run *r, mo_scene *scene, const mo_run_opts *o, mo_error *err) {
  memset(r, 0, sizeof *r);
  r->scene = scene;
  int st = mo_scene_spec(scene, &r->spec, err);
  if (st != MO_OK) return st;
  mo_run_apply(r->spec, o);
  if ((st = mo_model_build(r->spec, MO_LEVEL_SCENE, &r->model, err)) != MO_OK) return st;
  return mo_data_make(r->model, &r->data, err);
}

int mo_run_load(mo_run *r, const char *path, const mo_run_opts *o, mo_error *err) {
  memset(r, 0, sizeof *r);
  mo_scene *scene = NULL;
  int st = mo_scene_load(path, &scene, err);
  if (st != MO_OK) return st;
  st = mo_run_load_scene(r, scene, o, err);
  r->scene = scene;
  r->own_scene = 1;
  return st;
}

/* "model": "auto": choose the level from the indicators; the chosen level's
 * full-accuracy run becomes the run's model, data and metrics. */
static int choose_level(mo_run *r, mo_fid_auto *A, mo_error *err) {
  mo_fid_keep k;
  int st = mo_fidelity_auto(r->spec, r->model, r->spec->sim.auto_tol, r->data, A, &k, err);
  if (st != MO_OK) return st;
  mo_data_free(r->data);
  mo_model_free(r->model);
  mo_metrics_free(r->metrics);
  r->model = k.model;
  r->data = k.data;
  r->metrics = k.metrics;
  snprintf(r->model_note, sizeof r->model_note, "model \"auto\": %s", A->why);
  return MO_OK;
}

/* The chosen level's run, again over its true period when it turned out
 * subharmonic (engine/trueperiod.h). */
static int auto_true_period(mo_run *r, mo_error *err) {
  if (r->data->stats.subharmonic < 2) return MO_OK;
  int st = mo_simulate_over_subharmonic(r->spec, &r->model, &r->data, err);
  mo_metrics_free(r->metrics);
  r->metrics = NULL;
  return st == MO_OK ? mo_metrics_compute_rows(r->model, r->data, 1, &r->metrics, err) : st;
}

static int exec_auto(mo_run *r, mo_error *err) {
  mo_fid_auto A;
  int st = choose_level(r, &A, err);
  if (st == MO_OK) st = auto_true_period(r, err);
  if (st == MO_OK) st = mo_result_make(r->model, r->data, r->metrics, r->model_note, &r->result, err);
  if (st != MO_OK) return st;
  long since = mo_json_failures();
  json_t *fj = mo_fid_auto_json(&A);
  st = mo_json_failures() == since ? mo_result_add_json(r->result, "fidelity", fj, err)
                                   : mo_fail(err, MO_ENOMEM, "out of memory for the fidelity summary");
  json_decref(fj);
  return st;
}

/* The network whole: one integrator over every actuator. */
static int exec_whole(mo_run *r, mo_error *err) {
  int st;
  if ((st = mo_simulate_true_period(r->spec, &r->model, &r->data, err)) != MO_OK) return st;
  mo_metrics_free(r->metrics);
  r->metrics = NULL;
  if ((st = mo_metrics_compute_rows(r->model, r->data, 1, &r->metrics, err)) != MO_OK) return st;
  return mo_result_make(r->model, r->data, r->metrics, r->model_note, &r->result, err);
}

int mo_run_exec(mo_run *r, mo_error *err) {
  r->model_note[0] = '\0';
  mo_result_free(r->result);
  r->result = NULL;
  if (r->spec->sim.model_level == -1) return exec_auto(r, err);
  int used = 0;
  json_t *note = NULL;
  int st = mo_parts_exec(r, &used, &note, err); /* its independent parts apart, where that pays (run/parts.h) */
  if (st == MO_OK && !used) st = exec_whole(r, err);
  if (st == MO_OK && note) st = mo_result_add_json(r->result, "parts", note, err);
  json_decref(note);
  return st;
}

int mo_run_write(const mo_run *r, const char *dir, mo_error *err) {
  return mo_result_write_set(r->result, dir, r->data ? r->data->hooks.interrupt : NULL, NULL, NULL, err);
}

void mo_run_free(mo_run *r) {
  mo_result_free(r->result);
  mo_metrics_free(r->metrics);
  mo_data_free(r->data);
  mo_model_free(r->model);
  if (r->own_scene) mo_scene_free(r->scene);
  memset(r, 0, sizeof *r);
}

mo_simulate_options mo_default_simulate_options(void) {
  mo_simulate_options def;
  memset(&def, 0, sizeof def);
  def.hooks = mo_default_hooks();
  return def;
}

int mo_simulate_scene(mo_scene *scene, const mo_hooks *hooks, mo_result **out, mo_error *err) {
  mo_simulate_options def = mo_default_simulate_options();
  if (hooks) def.hooks = *hooks;
  return mo_simulate_scene_with(scene, &def, out, err);
}

int mo_simulate_scene_with(mo_scene *scene, const mo_simulate_options *o, mo_result **out, mo_error *err) {
  if (!out) return mo_fail(err, MO_EARG, "mo_simulate_scene: no place for the result (out is NULL)");
  *out = NULL;
  if (!scene) return mo_fail(err, MO_EARG, "mo_simulate_scene: no scene given");
  mo_simulate_options d0 = mo_default_simulate_options();
  if (!o) o = &d0;
  mo_run r;
  int st = mo_run_load_scene(&r, scene, NULL, err);
  if (st == MO_OK) {
    mo_data_set_hooks(r.data, &o->hooks);
    mo_data_set_analysis_thread(r.data, o->analysis_thread);
    st = mo_run_exec(&r, err);
  }
  if (st == MO_OK) {
    *out = r.result;
    r.result = NULL;
  }
  mo_run_free(&r);
  return st;
}
