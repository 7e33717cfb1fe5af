/* cli/cmd_optimize.c: `morpho optimize` (see cli/cli.h). */
#include <stdio.h>

#include "base/hooks.h"
#include "base/outset.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/console.h"
#include "cli/dist.h"
#include "design/algorithm.h"
#include "design/optimize.h"
#include "report/plot.h"

/* Most worker threads a search may use. */
#define MAX_THREADS 64

/* What the user must know about the best design, whatever --quiet says:
 * no periodic state, its warnings, and each variable that ends on a bound. */
static void warn_best(const mo_problem *P, const mo_opt_result *R, const mo_hooks *hooks) {
  if (R->best < 0) return;
  const mo_task_result *B = &R->task[R->best];
  if (B->best.invalid)
    mo_log(hooks, MO_LOG_WARNING, "no converged design found: the best is a transient (%s)", B->best.msg);
  else if (B->best.ok && !B->best.converged)
    mo_log(hooks, MO_LOG_WARNING, "the best design has no periodic state (allowed by simulate.allow_unconverged)");
  if (B->best.nwarn > 0)
    mo_log(hooks, MO_LOG_WARNING, "the best design's run has %d warning%s (%s): see optimum.json best.summary.warnings",
           B->best.nwarn, B->best.nwarn == 1 ? "" : "s", B->best.warn_codes);
  for (int k = 0; k < P->design.ncont; ++k) {
    int b = mo_var_on_bound(P, k, B->x_best[k]);
    const mo_var *v = &P->design.var[P->design.cont[k]];
    if (b)
      mo_log(hooks, MO_LOG_WARNING, "variable %s ends on its %s bound (%g, limit %g): the optimum may lie beyond it", v->name,
             b < 0 ? "lower" : "upper", B->x_best[k], b < 0 ? v->lo : v->hi);
  }
}

/* A --max-time stop, announced on the console (not only in optimum.json). */
static void warn_timeout(const mo_opt_result *R, const mo_hooks *hooks) {
  if (!R->timed_out) return;
  int ran = 0;
  for (int t = 0; t < R->ntask; ++t) ran += R->task[t].ran;
  mo_log(hooks, MO_LOG_WARNING,
         "morpho optimize: stopped by the time limit (--max-time or the block's max_time) after %.1f s, %d of %d "
         "tasks ran: the optimum is the best found so far",
         R->wall_s, ran, R->ntask);
}

static void print_result(const mo_problem *P, const mo_opt_result *R, const char *dir) {
  if (R->best >= 0) {
    const mo_task_result *B = &R->task[R->best];
    char lab[512];
    mo_opt_comb_label(P, B->comb, lab, sizeof lab);
    if (B->best.invalid)
      printf("no converged design: the least unconverged (residual %.3g) is combination %s, start %d", B->best.residual, lab,
             B->start);
    else
      printf("best %s = %.6g (combination %s, start %d)", mo_objective_label(&P->obj), mo_objective_display(&P->obj, B->f_best),
             lab, B->start);
    char layout[64];
    printf("; %d starts, %ld evaluations, %ld failed, %.1f s on %s%s; stopped: %s\n", R->ntask, R->evals, R->failures,
           R->wall_s, mo_cli_dist_layout(R->threads, layout, sizeof layout), R->interrupted ? " (interrupted)" : "",
           mo_stop_name(R->stop));
  } else {
    printf("no design evaluated%s\n", R->interrupted ? " (interrupted)" : "");
  }
  printf("wrote %s/optimum.json, %s/history.csv, %s/best-scene.json", dir, dir, dir);
  if (mo_plot_available()) printf(", %s/convergence.png", dir);
  printf(", %s/" MO_OUTSET_MANIFEST "\n", dir);
}

/* --algorithm against the loaded block (argv[alg_at]): exit 2 before the search if it cannot run it. */
static int check_algorithm(const mo_cli_search *cs, const mo_optimize_options *o, int alg_at) {
  char why[MO_ERROR_MAX];
  if (!o->algorithm ||
      mo_algorithm_unfit(mo_algorithm_parse(o->algorithm), cs->P->design.ncont, cs->P->obj.ncons, why, sizeof why) == 0)
    return -1;
  if (cs->leader) fprintf(stderr, "morpho optimize: argv[%d]: --algorithm: %s\n", alg_at, why);
  return 2;
}

static int run_optimize(const char *scene, const char *out, int quiet, int resume, mo_optimize_options *o, int alg_at) {
  mo_cli_search cs;
  int rc = mo_cli_search_open(&cs, "optimize", scene, MO_PROBLEM_OPTIMIZE, out, quiet);
  if (rc >= 0) return rc;
  if ((rc = check_algorithm(&cs, o, alg_at)) >= 0) {
    mo_problem_free(cs.P);
    return rc;
  }
  o->hooks = cs.hooks;
  o->journal = cs.journal;
  o->resume = resume;
  mo_error err;
  mo_opt_result *R = NULL;
  int st = mo_optimize(cs.P, o, &R, &err);
  mo_console_end_line(&cs.con);
  if (st != MO_OK) {
    if (cs.leader) mo_cli_print_failure("optimize", st, err.msg);
    mo_problem_free(cs.P);
    return mo_status_is_input(st) ? 2 : 1;
  }
  if (cs.leader) st = mo_opt_write_files(cs.P, R, cs.dir, 1, &o->hooks, &err);
  if (st != MO_OK) mo_cli_print_failure("optimize", st, err.msg);
  if (st == MO_OK && cs.leader) warn_timeout(R, &o->hooks);
  if (st == MO_OK && cs.leader) warn_best(cs.P, R, &o->hooks);
  if (st == MO_OK && !quiet && cs.leader) print_result(cs.P, R, cs.dir);
  rc = st != MO_OK ? 1 : (R->interrupted ? 130 : 0);
  mo_opt_result_free(R);
  mo_problem_free(cs.P);
  return rc;
}

int mo_cmd_optimize(int argc, char **argv) {
  mo_optimize_options o = mo_default_optimize_options();
  const char *scene = NULL, *out = NULL;
  int quiet = 0, resume = 0, total = 0;
  long seed = -1;
  const mo_opt opts[] = {
      {"--out", MO_OPT_STRING, &out, "DIR", "output folder (default results/<scene name>/)", 0, 0, NULL, NULL},
      {"--threads", MO_OPT_INT, &o.threads, "N", "worker threads (default 2)", 1, MAX_THREADS, NULL, NULL},
      {"--seed", MO_OPT_LONG, &seed, "S", "random seed (default: the block's, else 1)", 0, MO_SEED_MAX, NULL, NULL},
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
      {"--resume", MO_OPT_FLAG, &resume, NULL, "skip the starts finished in DIR/journal.txt (same scene and settings only)",
       0, 0, NULL, NULL},
      {"--quiet", MO_OPT_FLAG, &quiet, NULL, "no progress; print nothing but warnings and errors", 0, 0, NULL, NULL},
  };
  const mo_command cmd = {"optimize", "SCENE.json", 1, &scene,
                          "Search the scene's \"optimize\" block: NLopt multistart (Sobol starts) over\n"
                          "worker threads, every combination of categorical variables searched\n"
                          "separately, in rounds that give more starts to the combinations still in\n"
                          "contention until the stopping rule or the budget ends the search.  Writes optimum.json, history.csv, best-scene.json and\n"
                          "convergence.png into DIR.  Ctrl-C stops cleanly and still writes the best\n"
                          "design found so far.  Each finished start is recorded in DIR/journal.txt;\n"
                          "--resume continues from it.  Under `mpirun -n K`, the starts are spread\n"
                          "over K ranks x --threads.",
                          opts, (int)(sizeof opts / sizeof opts[0]), 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  o.max_total_evals = total;
  if (seed >= 0) {
    o.seed_set = 1;
    o.seed = (unsigned)seed;
  }
  if ((rc = mo_cli_dist_begin("optimize")) >= 0) return rc;
  rc = run_optimize(scene, out, quiet, resume, &o, mo_args_position(&cmd, argc, argv, "--algorithm"));
  return mo_cli_dist_end(rc);
}
