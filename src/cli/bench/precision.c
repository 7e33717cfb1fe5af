/* cli/bench/precision.c: `morpho bench precision` (see cli/bench/bench.h). */
#include <stdio.h>

#include "cli/args.h"
#include "cli/bench/bench.h"
#include "cli/console.h"
#include "engine/steppers/method.h"
#include "lab/precision.h"

static void print_chart(const mo_wp_result *R, const char *dir) {
  printf("%s: reference %.3f s; cross-check %s differs by %.2e (volumes) and %.2e (%s)\n", R->scene, R->ref_wall_s,
         R->cross_method, R->cross_err_max, R->cross_err_metric, R->metric);
  if (R->def >= 0) {
    printf("default %s at rtol %g: %s", mo_method_name(R->pt[R->def].method), R->pt[R->def].knob,
           R->pareto_ok ? "on the Pareto front" : "NOT on the Pareto front");
    const mo_wp_retimed *l = &R->ladder;
    if (l->rival >= 0)
      printf("; fastest rival at no larger error %s at %g, %.0f%% of the default's time (%d candidates, %d rounds)",
             mo_wp_label(&R->pt[l->rival]), R->pt[l->rival].knob, 100.0 * l->rival_s / l->def_s, l->candidates, l->rounds);
    printf("\n");
    const mo_wp_retimed *w = &R->rest;
    if (w->done && w->rival >= 0)
      printf("from the initial state: default %.3g ms (error %.1e), fastest at no larger error %s at %g %.3g ms (%.0f%%; "
             "%d candidates, %d rounds)\n", w->def_s * 1e3, w->def_err, mo_wp_label(&R->pt[w->rival]), R->pt[w->rival].knob,
             w->rival_s * 1e3, 100.0 * w->rival_s / w->def_s, w->candidates, w->rounds);
    else if (w->done)
      printf("from the initial state: default %.3g ms (error %.1e), no other of %d candidates reaches its error\n",
             w->def_s * 1e3, w->def_err, w->candidates);
  }
  printf("wrote %s/work-precision.csv, work-precision.png\n", dir);
}

int mo_bench_precision(int argc, char **argv) {
  mo_wp_options o = mo_wp_options_default();
  const char *scene = NULL, *out = NULL;
  int quiet = 0;
  const mo_opt opts[] = {
      {"--out", MO_OPT_STRING, &out, "DIR", "output folder (default results/<scene name>/)", 0, 0, NULL, NULL},
      {"--runs", MO_OPT_INT, &o.runs, "N", "repetitions per run, the minimum wall time kept (default 3; runs of ms up to 5N)", 1,
       100, NULL, NULL},
      {"--budget", MO_OPT_POSITIVE, &o.budget_s, "S", "wall-time limit of one run; a method's ladder stops there (default 10)", 0,
       0, NULL, NULL},
      {"--quiet", MO_OPT_FLAG, &quiet, NULL, "no progress notes", 0, 0, NULL, NULL},
  };
  const mo_command cmd = {"bench precision", "SCENE.json", 1, &scene,
                          "Run every method over a ladder of tolerances (fixed-step methods: of step\n"
                          "sizes) against a cvode-bdf reference at rtol 1e-12, and write\n"
                          "work-precision.csv and work-precision.png (error against wall time).",
                          opts, (int)(sizeof opts / sizeof opts[0]), 3};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  mo_error err;
  int st;
  mo_console con;
  o.hooks = mo_console_start(&con, quiet);
  mo_wp_result *R = NULL;
  st = mo_wp_run(scene, &o, &R, &err);
  if (st == MO_OK) {
    char dir[4096];
    st = mo_args_out_dir(out, R->scene, dir, sizeof dir, &err);
    if (st == MO_OK) st = mo_wp_write(R, dir, &err);
    if (st == MO_OK) print_chart(R, dir);
  }
  if (st != MO_OK) mo_cli_print_failure("bench precision", st, err.msg);
  mo_wp_free(R);
  return mo_cli_exit_code(st);
}
