/* cli/cmd_sweep.c: `morpho sweep` (see cli/cli.h). */
#include <stdio.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "cli/console.h"
#include "design/sweep.h"
#include "report/plot.h"

/* Most worker threads a sweep may use. */
#define MAX_THREADS 64

int mo_cmd_sweep(int argc, char **argv) {
  mo_sweep_options o = mo_default_sweep_options();
  const char *scene = NULL, *out = NULL;
  int quiet = 0;
  const mo_opt opts[] = {
      {"--out", MO_OPT_STRING, &out, "DIR", "output folder (default results/<scene name>/)", 0, 0, NULL, NULL},
      {"--threads", MO_OPT_INT, &o.threads, "N", "worker threads (default 2)", 1, MAX_THREADS, NULL, NULL},
      {"--quiet", MO_OPT_FLAG, &quiet, NULL, "no progress; print nothing but warnings and errors", 0, 0, NULL, NULL},
  };
  const mo_command cmd = {"sweep", "SCENE.json", 1, &scene,
                          "Evaluate the scene's \"sweep\" block, a 1-D or 2-D grid of design values,\n"
                          "in parallel, and write sweep.csv and sweep.png into DIR.",
                          opts, (int)(sizeof opts / sizeof opts[0]), 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  mo_error err;
  int st;
  mo_console con;
  o.hooks = mo_console_start(&con, quiet);
  mo_problem *P = NULL;
  char dir[4096];
  st = mo_problem_load(scene, MO_PROBLEM_SWEEP, &P, &err);
  if (st == MO_OK) st = mo_args_out_dir(out, mo_problem_name(P), dir, sizeof dir, &err);
  if (st != MO_OK) {
    mo_problem_free(P);
    fprintf(stderr, "%s\n", err.msg);
    return mo_cli_exit_code(st);
  }
  mo_sweep_result *R = NULL;
  st = mo_sweep(P, &o, &R, &err);
  mo_console_end_line(&con);
  if (st == MO_OK) st = mo_sweep_write_files(P, R, dir, "", &o.hooks, &err);
  if (st != MO_OK) {
    fprintf(stderr, "morpho sweep: %s\n", err.msg);
    mo_sweep_result_free(R);
    mo_problem_free(P);
    return 1;
  }
  if (!quiet) {
    int ok = 0;
    for (int k = 0; k < R->npoint; ++k) ok += R->pt[k].ran && R->pt[k].eval.ok;
    printf("%d points (%d x %d), %d ok, %.2f s on %d thread%s%s\nwrote %s/sweep.csv%s\n", R->npoint, R->n1, R->n2, ok,
           R->wall_s, R->threads, R->threads == 1 ? "" : "s", R->interrupted ? " (interrupted)" : "", dir,
           mo_plot_available() ? ", sweep.png" : "");
  }
  rc = R->interrupted ? 130 : 0;
  mo_sweep_result_free(R);
  mo_problem_free(P);
  return rc;
}
