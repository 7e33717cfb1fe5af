/* cli/cmd_sweep.c: `morpho sweep` (see cli/cli.h). */
#include <stdio.h>

#include "base/hooks.h"
#include "base/outset.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/console.h"
#include "cli/dist.h"
#include "design/sweep.h"
#include "report/plot.h"

/* Most worker threads a sweep may use. */
#define MAX_THREADS 64

static void print_summary(const mo_sweep_result *R, const char *dir) {
  int ok = 0;
  for (int k = 0; k < R->npoint; ++k) ok += R->pt[k].ran && R->pt[k].eval.ok;
  char layout[64];
  printf("%d points (%d x %d), %d ok, %.2f s on %s%s\n", R->npoint, R->n1, R->n2, ok, R->wall_s,
         mo_cli_dist_layout(R->threads, layout, sizeof layout), R->interrupted ? " (interrupted)" : "");
  printf("wrote %s/sweep.csv", dir);
  if (mo_plot_available()) printf(", %s/sweep.png", dir);
  printf(", %s/" MO_OUTSET_MANIFEST "\n", dir);
}

/* Points without a periodic state or with warnings, whatever --quiet says. */
static void warn_points(const mo_sweep_result *R, const mo_hooks *hooks) {
  int nconv = 0, nwarned = 0;
  for (int k = 0; k < R->npoint; ++k) {
    nconv += R->pt[k].ran && R->pt[k].eval.ok && !R->pt[k].eval.converged;
    nwarned += R->pt[k].ran && R->pt[k].eval.nwarn > 0;
  }
  if (nconv)
    mo_log(hooks, MO_LOG_WARNING, "%d of %d points have no periodic steady state (sweep.csv column converged)", nconv,
           R->npoint);
  if (nwarned)
    mo_log(hooks, MO_LOG_WARNING, "%d of %d points have warnings (sweep.csv columns warnings, warning_codes)", nwarned,
           R->npoint);
}

static int run_sweep(const char *scene, const char *out, int quiet, int resume, mo_sweep_options *o) {
  mo_cli_search cs;
  int rc = mo_cli_search_open(&cs, "sweep", scene, MO_PROBLEM_SWEEP, out, quiet);
  if (rc >= 0) return rc;
  o->hooks = cs.hooks;
  o->journal = cs.journal;
  o->resume = resume;
  mo_error err;
  mo_sweep_result *R = NULL;
  int st = mo_sweep(cs.P, o, &R, &err);
  mo_console_end_line(&cs.con);
  if (st == MO_OK && cs.leader) st = mo_sweep_write_files(cs.P, R, cs.dir, "", &o->hooks, &err);
  if (st != MO_OK) {
    if (cs.leader) mo_cli_print_failure("sweep", st, err.msg);
    rc = mo_status_is_input(st) ? 2 : 1;
  } else {
    if (cs.leader) warn_points(R, &o->hooks);
    if (!quiet && cs.leader) print_summary(R, cs.dir);
    rc = R->interrupted ? 130 : 0;
  }
  mo_sweep_result_free(R);
  mo_problem_free(cs.P);
  return rc;
}

int mo_cmd_sweep(int argc, char **argv) {
  mo_sweep_options o = mo_default_sweep_options();
  const char *scene = NULL, *out = NULL;
  int quiet = 0, resume = 0;
  const mo_opt opts[] = {
      {"--out", MO_OPT_STRING, &out, "DIR", "output folder (default results/<scene name>/)", 0, 0, NULL, NULL},
      {"--threads", MO_OPT_INT, &o.threads, "N", "worker threads (default 2)", 1, MAX_THREADS, NULL, NULL},
      {"--resume", MO_OPT_FLAG, &resume, NULL, "skip the points finished in DIR/journal.txt (same scene only)", 0, 0, NULL, NULL},
      {"--quiet", MO_OPT_FLAG, &quiet, NULL, "no progress; print nothing but warnings and errors", 0, 0, NULL, NULL},
  };
  const mo_command cmd = {"sweep", "SCENE.json", 1, &scene,
                          "Evaluate the scene's \"sweep\" block, a 1-D or 2-D grid of design values,\n"
                          "in parallel, and write sweep.csv and sweep.png into DIR.  Each finished\n"
                          "point is recorded in DIR/journal.txt; --resume continues from it.  Under\n"
                          "`mpirun -n K`, the points are spread over K ranks x --threads.",
                          opts, (int)(sizeof opts / sizeof opts[0]), 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  if ((rc = mo_cli_dist_begin("sweep")) >= 0) return rc;
  rc = run_sweep(scene, out, quiet, resume, &o);
  return mo_cli_dist_end(rc);
}
