/* cli/cmd_simulate.c: `morpho simulate` (see cli/cli.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "report/phasemap.h"
#include "report/plot.h"
#include "base/hooks.h"
#include "cli/console.h"
#include "cli/heap.h"
#include "engine/steppers/method.h"
#include "load/spec.h"
#include "run/run.h"

/* The files of the run's set (report/result.c writes the tables only for an
 * array and a carpet) and the phase map, if it was drawn. */
static void print_written(const mo_run *r, const char *dir, int phase_png) {
  printf("  wrote %s/summary.json, %s/timeseries.csv", dir, dir);
  if (r->model->array.n > 0) printf(", %s/kymograph.csv", dir);
  if (r->metrics->has_carpet) printf(", %s/phase-map.csv", dir);
  if (phase_png) printf(", %s/phase-map.png", dir);
  printf(", %s/manifest.json\n", dir);
}

static void print_summary(const mo_run *r, const char *dir, int phase_png) {
  const mo_metrics *mt = r->metrics;
  const mo_stats *s = &r->data->stats;
  printf("%s: period %g s, %d cycle%s (residual %.2e%s), %ld steps, %.3f s\n", r->model->name, r->model->period,
         s->cycles, s->cycles == 1 ? "" : "s", s->residual, s->converged ? "" : ", NOT converged", s->steps, s->wall_s);
  if (r->model_note[0]) printf("  %s\n", r->model_note);
  if (mt->has_cilium) printf("  swept area %.4g mm^2\n", mt->area * 1e6);
  if (mt->has_array)
    printf("  wave speed %.4g mm/s inflation, %.4g mm/s deflation; phase %.4g pi / %.4g pi rad\n", mt->speed_inflation * 1e3,
           mt->speed_deflation * 1e3, mt->phase_inflation / M_PI, mt->phase_deflation / M_PI);
  print_written(r, dir, phase_png);
}

/* Exit status of a finished run (its outputs are written): 1 without a
 * periodic state unless allowed (README, "Warnings"), 1 with any warning
 * under strict, else 0. */
static int verdict(const mo_run *r, int nwarn, int strict, int allow_unconverged) {
  const mo_stats *s = &r->data->stats;
  if (!s->converged && !allow_unconverged) {
    fprintf(stderr,
            "error: %s: no periodic steady state after %d cycle%s (residual %.3g); its metrics are from a transient (outputs written; "
            "--allow-unconverged or \"simulate\": {\"allow_unconverged\": true} accepts them)\n",
            r->model->file, s->cycles, s->cycles == 1 ? "" : "s", s->residual);
    return 1;
  }
  if (strict && nwarn > 0) {
    fprintf(stderr, "error: %s: %d warning%s under strict (outputs written)\n", r->model->file, nwarn, nwarn == 1 ? "" : "s");
    return 1;
  }
  return 0;
}

/* A scene error about a setting that a command-line option gave (the
 * option overrides the scene's) is the option's: its message is put at
 * argv, as the option's own checks put theirs. */
static void blame_option(const mo_command *cmd, int argc, char **argv, int given, const char *option, const char *setting,
                         mo_error *err) {
  char key[64];
  snprintf(key, sizeof key, ": %s: ", setting);
  const char *what = given ? strstr(err->msg, key) : NULL;
  if (!what) return;
  char msg[sizeof err->msg];
  snprintf(msg, sizeof msg, "morpho simulate: argv[%d]: %s: %s", mo_args_position(cmd, argc, argv, option), option,
           what + strlen(key));
  snprintf(err->msg, sizeof err->msg, "%s", msg);
}

int mo_cmd_simulate(int argc, char **argv) {
  mo_run_opts o = mo_run_opts_default();
  const char *scene = NULL, *out = NULL;
  int quiet = 0, strict = 0, allow_unconverged = 0, single_thread = 0;
  const mo_opt opts[] = {
      {"--out", MO_OPT_STRING, &out, "DIR", "output folder (default results/<scene name>/)", 0, 0, NULL, NULL},
      {"--samples", MO_OPT_INT, &o.samples, "N", "timeseries points over one period (default 2000)", 2, 10000000, NULL, NULL},
      {"--rtol", MO_OPT_POSITIVE, &o.rtol, "X", "relative tolerance (default 1e-7)", 0, 0, NULL, NULL},
      {"--atol", MO_OPT_POSITIVE, &o.atol, "X", "absolute tolerance, m^3 (default rtol x the smallest curve volume range)", 0, 0,
       NULL, NULL},
      {"--method", MO_OPT_CHOICE, &o.method, "NAME", "integration method (default auto: from the model's stiffness)", 0, 0,
       mo_method_setting_list(), NULL},
      {"--step", MO_OPT_POSITIVE, &o.fixed_step, "H", "step of the fixed-step methods, s", 0, 0, NULL, NULL},
      {"--quiet", MO_OPT_FLAG, &quiet, NULL, "print nothing but warnings and errors", 0, 0, NULL, NULL},
      {"--single-thread", MO_OPT_FLAG, &single_thread, NULL,
       "analyse a large scene's cycle on the integrator's thread (by default a second thread does it on a machine "
       "with two or more cores; the results are the same)",
       0, 0, NULL, NULL},
      {"--strict", MO_OPT_FLAG, &strict, NULL, "fail (exit 1) on any warning, as \"simulate\": {\"strict\": true}", 0, 0, NULL,
       NULL},
      {"--allow-unconverged", MO_OPT_FLAG, &allow_unconverged, NULL,
       "accept a run without a periodic state (a warning, not exit 1), as \"simulate\": {\"allow_unconverged\": true}", 0, 0,
       NULL, NULL},
  };
  const mo_command cmd = {"simulate", "SCENE.json", 1, &scene,
                          "Simulate a scene to its periodic steady state and write summary.json and\n"
                          "timeseries.csv (the converged cycle) into DIR.",
                          opts, (int)(sizeof opts / sizeof opts[0]), 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  mo_error err;
  int st;
  if (o.rtol > 0.0 && (o.rtol >= MO_RTOL_MAX || o.rtol < MO_RTOL_MIN)) {
    fprintf(stderr, "morpho simulate: argv[%d]: --rtol: %g cannot give an answer, expected %g <= rtol < %g\n",
            mo_args_position(&cmd, argc, argv, "--rtol"), o.rtol, MO_RTOL_MIN, MO_RTOL_MAX);
    return 2;
  }
  mo_cli_heap_for_one_run();
  mo_console con;
  mo_hooks hooks = mo_console_start(&con, quiet);
  mo_run r;
  char dir[4096];
  st = mo_run_load(&r, scene, &o, &err);
  if (st == MO_ESCENE) {
    blame_option(&cmd, argc, argv, o.atol > 0.0, "--atol", "simulate.atol", &err);
    blame_option(&cmd, argc, argv, o.fixed_step > 0.0, "--step", "simulate.fixed_step", &err);
  }
  if (st == MO_OK) st = mo_args_out_dir(out, r.model->name, dir, sizeof dir, &err);
  if (st == MO_OK) {
    mo_data_set_hooks(r.data, &hooks);
    mo_data_set_analysis_thread(r.data, !single_thread && mo_cli_spare_core());
    st = mo_run_exec(&r, &err);
  }
  if (st == MO_OK) st = mo_run_write(&r, dir, &err);
  if (st != MO_OK) {
    if (r.model) mo_console_warnings(&hooks, &r.model->warn); /* a unit slip may be why it failed */
    fprintf(stderr, "%s\n", err.msg);
    mo_run_free(&r);
    return mo_cli_exit_code(st);
  }
  int nwarn = mo_console_warnings(&hooks, &r.metrics->warn);
  int phase_png = r.metrics->has_carpet && mo_plot_available();
  if (phase_png && mo_phase_map_plot(r.model, dir, &hooks, &err) != MO_OK) {
    mo_log(&hooks, MO_LOG_WARNING, "phase map not drawn: %s", err.msg);
    phase_png = 0;
  }
  if (!quiet) print_summary(&r, dir, phase_png);
  rc = verdict(&r, nwarn, strict || r.model->set.strict, allow_unconverged || r.model->set.allow_unconverged);
  mo_run_free(&r);
  return rc;
}
