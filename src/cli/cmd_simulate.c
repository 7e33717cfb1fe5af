/* cli/cmd_simulate.c: `morpho simulate` (see cli/cli.h). */
#include <math.h>
#include <stdio.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "report/phasemap.h"
#include "report/plot.h"
#include "base/hooks.h"
#include "cli/console.h"
#include "engine/steppers/method.h"
#include "run/run.h"

static void print_summary(const mo_run *r, const char *dir) {
  const mo_metrics *mt = r->metrics;
  const mo_stats *s = &r->data->stats;
  printf("%s: period %g s, %d cycle%s (residual %.2e%s), %ld steps, %.3f s\n", r->model->name, r->model->period,
         s->cycles, s->cycles == 1 ? "" : "s", s->residual, s->converged ? "" : ", NOT converged", s->steps, s->wall_s);
  if (r->model_note[0]) printf("  %s\n", r->model_note);
  if (mt->has_cilium) printf("  swept area %.4g mm^2\n", mt->area * 1e6);
  if (mt->has_array)
    printf("  wave speed %.4g mm/s inflation, %.4g mm/s deflation; phase %.4g pi / %.4g pi rad\n", mt->speed_inflation * 1e3,
           mt->speed_deflation * 1e3, mt->phase_inflation / M_PI, mt->phase_deflation / M_PI);
  printf("  wrote %s/summary.json, %s/timeseries.csv, %s/manifest.json\n", dir, dir, dir);
}

int mo_cmd_simulate(int argc, char **argv) {
  mo_run_opts o = mo_run_opts_default();
  const char *scene = NULL, *out = NULL;
  int quiet = 0;
  const mo_opt opts[] = {
      {"--out", MO_OPT_STRING, &out, "DIR", "output folder (default results/<scene name>/)", 0, 0, NULL, NULL},
      {"--samples", MO_OPT_INT, &o.samples, "N", "timeseries points over one period (default 2000)", 2, 10000000, NULL, NULL},
      {"--rtol", MO_OPT_POSITIVE, &o.rtol, "X", "relative tolerance (default 1e-7)", 0, 0, NULL, NULL},
      {"--atol", MO_OPT_POSITIVE, &o.atol, "X", "absolute tolerance, m^3 (default rtol x the smallest curve volume range)", 0, 0,
       NULL, NULL},
      {"--method", MO_OPT_CHOICE, &o.method, "NAME", "integration method (default cvode-bdf)", 0, 0, mo_method_name_list(), NULL},
      {"--step", MO_OPT_POSITIVE, &o.fixed_step, "H", "step of the fixed-step methods, s", 0, 0, NULL, NULL},
      {"--quiet", MO_OPT_FLAG, &quiet, NULL, "print nothing but warnings and errors", 0, 0, NULL, NULL},
  };
  const mo_command cmd = {"simulate", "SCENE.json", 1, &scene,
                          "Simulate a scene to its periodic steady state and write summary.json and\n"
                          "timeseries.csv (the converged cycle) into DIR.",
                          opts, (int)(sizeof opts / sizeof opts[0]), 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  mo_error err;
  int st;
  mo_console con;
  mo_hooks hooks = mo_console_start(&con, quiet);
  mo_run r;
  char dir[4096];
  st = mo_run_load(&r, scene, &o, &err);
  if (st == MO_OK) st = mo_args_out_dir(out, r.model->name, dir, sizeof dir, &err);
  if (st == MO_OK) {
    mo_data_set_hooks(r.data, &hooks);
    st = mo_run_exec(&r, &err);
  }
  if (st == MO_OK) st = mo_run_write(&r, dir, &err);
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    mo_run_free(&r);
    return mo_cli_exit_code(st);
  }
  for (int i = 0; i < r.metrics->nwarn; ++i) mo_log(&hooks, MO_LOG_WARNING, "%s", r.metrics->warn[i]);
  if (r.metrics->has_carpet && mo_plot_available() && mo_phase_map_plot(r.model, dir, &hooks, &err) != MO_OK)
    mo_log(&hooks, MO_LOG_WARNING, "phase map not drawn: %s", err.msg);
  if (!quiet) print_summary(&r, dir);
  mo_run_free(&r);
  return 0;
}
