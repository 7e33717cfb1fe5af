/* cli/cmd_optimize.c: `morpho optimize` (see cli/cli.h). */
#include <stdio.h>

#include "base/hooks.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/console.h"
#include "design/algorithm.h"
#include "design/optimize.h"
#include "report/plot.h"

/* Most worker threads a search may use. */
#define MAX_THREADS 64

static void print_result(const mo_problem *P, const mo_opt_result *R, const char *dir) {
  if (R->best >= 0) {
    const mo_task_result *B = &R->task[R->best];
    char lab[512];
    mo_opt_comb_label(P, B->comb, lab, sizeof lab);
    printf("best %s = %.6g (combination %s, start %d); %d starts, %ld evaluations, %ld failed, %.1f s on %d thread%s; "
           "stopped: %s\n",
           mo_objective_label(&P->obj), mo_objective_display(&P->obj, B->f_best), lab, B->start, R->ntask, R->evals,
           R->failures, R->wall_s, R->threads, R->threads == 1 ? "" : "s", mo_stop_name(R->stop));
  } else {
    printf("no design evaluated%s\n", R->interrupted ? " (interrupted)" : "");
  }
  printf("wrote %s/optimum.json, history.csv, best-scene.json%s\n", dir, mo_plot_available() ? ", convergence.png" : "");
}

int mo_cmd_optimize(int argc, char **argv) {
  mo_optimize_options o = mo_default_optimize_options();
  const char *scene = NULL, *out = NULL;
  int quiet = 0, seed = -1, total = 0;
  const mo_opt opts[] = {
      {"--out", MO_OPT_STRING, &out, "DIR", "output folder (default results/<scene name>/)", 0, 0, NULL, NULL},
      {"--threads", MO_OPT_INT, &o.threads, "N", "worker threads (default 2)", 1, MAX_THREADS, NULL, NULL},
      {"--seed", MO_OPT_INT, &seed, "S", "random seed (default: the block's, else 1)", 0, 2147483647L, NULL, NULL},
      {"--strategy", MO_OPT_CHOICE, &o.strategy, "NAME", "race (adaptive starts, stopping rule; default) or fixed", 0, 0,
       mo_strategy_name_list(), NULL},
      {"--starts", MO_OPT_INT, &o.starts, "N", "fixed strategy: Sobol starts per combination (alone: selects it)", 1, 100000,
       NULL, NULL},
      {"--max-evals", MO_OPT_INT, &o.max_evals, "N", "evaluations per start", 1, 100000000, NULL, NULL},
      {"--max-total-evals", MO_OPT_INT, &total, "N", "evaluations of the whole search (the outer budget)", 1, 2000000000L,
       NULL, NULL},
      {"--max-time", MO_OPT_POSITIVE, &o.max_time, "S", "wall-clock limit of the search, s", 0, 0, NULL, NULL},
      {"--algorithm", MO_OPT_CHOICE, &o.algorithm, "NAME", "NLopt algorithm (default: the block's)", 0, 0,
       mo_algorithm_name_list(), NULL},
      {"--quiet", MO_OPT_FLAG, &quiet, NULL, "no progress; print nothing but warnings and errors", 0, 0, NULL, NULL},
  };
  const mo_command cmd = {"optimize", "SCENE.json", 1, &scene,
                          "Search the scene's \"optimize\" block: NLopt multistart (Sobol starts) over\n"
                          "worker threads, every combination of categorical variables searched\n"
                          "separately, in rounds that give more starts to the combinations still in\n"
                          "contention until the stopping rule or the budget ends the search.  Writes optimum.json, history.csv, best-scene.json and\n"
                          "convergence.png into DIR.  Ctrl-C stops cleanly and still writes the best\n"
                          "design found so far.",
                          opts, (int)(sizeof opts / sizeof opts[0]), 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  mo_error err;
  int st;
  o.max_total_evals = total;
  if (seed >= 0) {
    o.seed_set = 1;
    o.seed = (unsigned)seed;
  }
  mo_console con;
  o.hooks = mo_console_start(&con, quiet);
  mo_problem *P = NULL;
  st = mo_problem_load(scene, MO_PROBLEM_OPTIMIZE, &P, &err);
  if (st != MO_OK) {
    fprintf(stderr, "%s\n", err.msg);
    return mo_cli_exit_code(st);
  }
  mo_opt_result *R = NULL;
  st = mo_optimize(P, &o, &R, &err);
  mo_console_end_line(&con);
  if (st != MO_OK) {
    fprintf(stderr, "morpho optimize: %s\n", err.msg);
    mo_problem_free(P);
    return mo_status_is_input(st) ? 2 : 1;
  }
  char dir[4096];
  mo_args_out_dir(out, mo_problem_name(P), dir, sizeof dir);
  st = mo_opt_write_files(P, R, dir, 1, &o.hooks, &err);
  if (st != MO_OK) fprintf(stderr, "morpho optimize: %s\n", err.msg);
  if (st == MO_OK && !quiet) print_result(P, R, dir);
  rc = st != MO_OK ? 1 : (R->interrupted ? 130 : 0);
  mo_opt_result_free(R);
  mo_problem_free(P);
  return rc;
}
