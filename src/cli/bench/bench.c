/*
 * cli/bench/bench.c: `morpho bench` scenes and optimizer (see
 * cli/bench/bench.h).  Wall times are measured with CLOCK_MONOTONIC around
 * the library calls only (no file output).
 */
#define _DEFAULT_SOURCE /* wait4 */
#include "cli/bench/bench.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <errno.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "base/clock.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/console.h"
#include "base/fsutil.h"
#include "engine/steppers/method.h"
#include "design/optimize.h"
#include "lab/precision.h"
#include "run/run.h"
#include "engine/sim.h"
#include "base/strbuf.h"
#include "design/sweep.h"


static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

double mo_median(const double *x, int n) {
  double *c = malloc((size_t)n * sizeof *c);
  if (!c) return NAN;
  memcpy(c, x, (size_t)n * sizeof *c);
  qsort(c, (size_t)n, sizeof *c, cmp_d);
  double m = n % 2 ? c[n / 2] : 0.5 * (c[n / 2 - 1] + c[n / 2]);
  free(c);
  return m;
}

extern char **environ;

static double tv_s(struct timeval t) { return (double)t.tv_sec + 1e-6 * (double)t.tv_usec; }

int mo_bench_spawn(char *const *argv, const char *out_path, mo_spawn_cost *cost, mo_error *err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out_path ? out_path : "/dev/null", O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid;
  struct rusage ru;
  memset(&ru, 0, sizeof ru);
  double t0 = mo_now_s();
  int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
  int status = 0;
  if (rc == 0) wait4(pid, &status, 0, &ru);
  cost->wall = mo_now_s() - t0;
  cost->cpu = tv_s(ru.ru_utime) + tv_s(ru.ru_stime);
  cost->minflt = ru.ru_minflt;
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return mo_fail(err, MO_EIO, "%s: cannot start (%s)", argv[0], strerror(rc));
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return mo_fail(err, MO_ESOLVER, "'%s %s %s' failed (status %d)", argv[0], argv[1], argv[2] ? argv[2] : "", status);
  return MO_OK;
}

const char *const mo_paper_scenes[] = {"fig3-config1", "fig3-config2", "fig3-config3", "fig3-config4", "fig4-metachrony"};
const int mo_paper_scene_count = (int)(sizeof mo_paper_scenes / sizeof mo_paper_scenes[0]);

static int bench_scenes(bench_ctx *B, mo_error *err) {
  mo_strbuf csv = {0};
  mo_sb_printf(&csv, "scene,method,rtol,runs,median_wall_s,min_wall_s,cycles,median_wall_per_cycle_s,steps,rhs_evals\n");
  mo_sb_printf(&B->md, "## Simulating the paper's scenes\n\nMedian of %d runs of `mo_simulate` (load and file output "
                       "excluded), default settings.\n\n| scene | method | cycles | median wall | per cycle | steps |\n"
                       "|---|---|---|---|---|---|\n",
               B->runs);
  printf("%-18s %-12s %7s %12s %12s %8s\n", "scene", "method", "cycles", "median wall", "per cycle", "steps");
  for (int i = 0; i < mo_paper_scene_count; ++i) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s.json", B->problems, mo_paper_scenes[i]);
    mo_run r;
    mo_run_opts o = mo_run_opts_default();
    int st = mo_run_load(&r, path, &o, err);
    double *w = calloc((size_t)B->runs, sizeof *w);
    if (!w) st = mo_fail(err, MO_ENOMEM, "out of memory");
    for (int k = 0; st == MO_OK && k < B->runs; ++k) {
      double t0 = mo_now_s();
      st = mo_simulate(r.model, r.data, err);
      w[k] = mo_now_s() - t0;
    }
    if (st != MO_OK) {
      free(w);
      mo_run_free(&r);
      mo_sb_free(&csv);
      return st;
    }
    double med = mo_median(w, B->runs), mn = w[0];
    for (int k = 1; k < B->runs; ++k) mn = fmin(mn, w[k]);
    int cyc = r.data->stats.cycles;
    const char *meth = r.model->ndyn ? mo_method_name(r.model->set.method) : "quasi-static";
    printf("%-18s %-12s %7d %10.3f ms %10.3f ms %8ld\n", mo_paper_scenes[i], meth, cyc, med * 1e3, med / cyc * 1e3,
           r.data->stats.steps);
    mo_sb_printf(&csv, "%s,%s,%g,%d,%.6g,%.6g,%d,%.6g,%ld,%ld\n", mo_paper_scenes[i], meth, r.model->set.rtol, B->runs, med, mn,
                 cyc, med / cyc, r.data->stats.steps, r.data->stats.rhs_evals);
    mo_sb_printf(&B->md, "| %s | %s | %d | %.3f ms | %.3f ms | %ld |\n", mo_paper_scenes[i], meth, cyc, med * 1e3,
                 med / cyc * 1e3, r.data->stats.steps);
    free(w);
    mo_run_free(&r);
  }
  mo_sb_printf(&B->md, "\n");
  char path[4096];
  snprintf(path, sizeof path, "%s/scenes.csv", B->out);
  int st = mo_write_file(path, mo_sb_str(&csv), csv.n, err);
  mo_sb_free(&csv);
  return st;
}

/* Simulations per second on configuration 4, one thread, through the
 * optimiser's evaluator (spec from JSON, compile, simulate, analyse). */
static int opt_evaluator_rate(const mo_problem *P, mo_strbuf *csv, double *sims_per_s, mo_error *err) {
  mo_evaluator *E = NULL;
  int st = mo_evaluator_make(P, &E, err);
  /* the scene's own design: NM-low pair, configuration 4's waveform and needle */
  double x[5] = {1.0, 12.0, 5.0, 1.7e-4, 0.010};
  int comb = 1 * 3 + 1;
  mo_eval e;
  int n = 0;
  double t0 = mo_now_s(), t1 = t0;
  while (st == MO_OK && (t1 - t0 < 3.0 || n < 20)) {
    st = mo_evaluate(E, comb, x, &e);
    ++n;
    t1 = mo_now_s();
  }
  if (st == MO_OK && !e.ok) st = mo_fail(err, MO_ESOLVER, "configuration 4 failed in the evaluator: %s", e.msg);
  *sims_per_s = n / (t1 - t0);
  if (st == MO_OK) {
    printf("configuration 4 through the evaluator: %.1f simulations/s on 1 thread (%d runs, %.1f mm^2)\n", *sims_per_s, n,
           e.metric[MO_METRIC_swept_area_m2] * 1e6);
    mo_sb_printf(csv, "config4_simulations_per_second,1,%.6g,1/s\n", *sims_per_s);
  }
  mo_evaluator_free(E);
  return st;
}

/* The S5 sweep on 1 and 2 threads (median of up to 16 runs each). */
static int opt_sweep_times(bench_ctx *B, mo_strbuf *csv, double sweep_w[2], mo_error *err) {
  char path[4096];
  mo_problem *S = NULL;
  snprintf(path, sizeof path, "%s/figS5-sweep.json", B->problems);
  int st = mo_problem_load(path, MO_PROBLEM_SWEEP, &S, err);
  for (int th = 1; st == MO_OK && th <= 2; ++th) {
    double w[16];
    int runs = B->runs < 16 ? B->runs : 16;
    for (int k = 0; st == MO_OK && k < runs; ++k) {
      mo_sweep_result *R = NULL;
      double t0 = mo_now_s();
      mo_sweep_options so = mo_default_sweep_options();
      so.threads = th;
      st = mo_sweep(S, &so, &R, err);
      w[k] = mo_now_s() - t0;
      mo_sweep_result_free(R);
    }
    if (st == MO_OK) {
      sweep_w[th - 1] = mo_median(w, runs);
      printf("Figure S5 sweep (%d points incl. reference): %.3f s on %d thread%s (median of %d)\n", 62, sweep_w[th - 1], th,
             th == 1 ? "" : "s", runs);
      mo_sb_printf(csv, "s5_sweep_wall,%d,%.6g,s\n", th, sweep_w[th - 1]);
    }
  }
  mo_problem_free(S);
  return st;
}

/* The same multistart with 1 and 2 threads. */
static int opt_multistart_times(const mo_problem *P, double ms_w[2], long *evals, mo_error *err) {
  int st = MO_OK;
  for (int th = 1; st == MO_OK && th <= 2; ++th) {
    mo_optimize_options o = mo_default_optimize_options();
    o.threads = th;
    o.starts = 2;
    o.max_evals = 40;
    mo_opt_result *R = NULL;
    st = mo_optimize(P, &o, &R, err);
    if (st == MO_OK) {
      ms_w[th - 1] = R->wall_s;
      *evals = R->evals;
    }
    mo_opt_result_free(R);
  }
  return st;
}

static int bench_optimizer(bench_ctx *B, mo_error *err) {
  char path[4096];
  mo_strbuf csv = {0};
  mo_sb_printf(&csv, "quantity,threads,value,unit\n");
  mo_problem *P = NULL;
  snprintf(path, sizeof path, "%s/opt-waveform-area.json", B->problems);
  int st = mo_problem_load(path, MO_PROBLEM_OPTIMIZE, &P, err);
  double sims_per_s = NAN, sweep_w[2] = {NAN, NAN}, ms_w[2] = {NAN, NAN};
  long ms_evals = 0;
  if (st == MO_OK) st = opt_evaluator_rate(P, &csv, &sims_per_s, err);
  if (st == MO_OK) st = opt_sweep_times(B, &csv, sweep_w, err);
  if (st == MO_OK) st = opt_multistart_times(P, ms_w, &ms_evals, err);
  mo_problem_free(P);
  if (st == MO_OK) {
    double sp = ms_w[0] / ms_w[1];
    printf("multistart (opt-waveform-area, 9 pairings x 2 starts x <= 40 evaluations, %ld evaluations): %.2f s on 1 "
           "thread, %.2f s on 2 threads, speed-up %.2f\n",
           ms_evals, ms_w[0], ms_w[1], sp);
    mo_sb_printf(&csv, "multistart_wall,1,%.6g,s\nmultistart_wall,2,%.6g,s\nmultistart_speedup,2,%.6g,1\n", ms_w[0], ms_w[1], sp);
    mo_sb_printf(&B->md,
                 "## Optimiser\n\n| quantity | 1 thread | 2 threads |\n|---|---|---|\n"
                 "| configuration 4 simulations per second (evaluator: load, compile, simulate, analyse) | %.1f | |\n"
                 "| Figure S5 sweep, 62 points, wall time (median of %d) | %.3f s | %.3f s (speed-up %.2f) |\n"
                 "| multistart, opt-waveform-area with 2 starts x <= 40 evaluations (%ld evaluations) | %.2f s | %.2f s (speed-up %.2f) |\n\n",
                 sims_per_s, B->runs < 16 ? B->runs : 16, sweep_w[0], sweep_w[1], sweep_w[0] / sweep_w[1], ms_evals,
                 ms_w[0], ms_w[1], sp);
    snprintf(path, sizeof path, "%s/optimizer.csv", B->out);
    st = mo_write_file(path, mo_sb_str(&csv), csv.n, err);
  }
  mo_sb_free(&csv);
  return st;
}

/* X(word, function, what it times): the benchmarks a bare `morpho bench` runs */
#define MO_BENCH_LIST(X)                                                       \
  X(scenes, bench_scenes, "simulating the paper's scenes")                      \
  X(optimizer, bench_optimizer, "the evaluator, the S5 sweep and multistart")   \
  X(process, mo_bench_process, "the whole simulate command against its solver") \
  X(nvector, mo_bench_nvector, "morpho's vector operations against SUNDIALS'") \
  X(dist, mo_bench_dist, "the executor's and the journal's cost per task (under mpirun: the messages)") \
  X(fidelity, mo_bench_fidelity, "model auto against the level it chooses")

/* Named benchmarks that a bare `morpho bench` leaves out (they take many minutes). */
#define MO_BENCH_LONG_LIST(X)                                                                        \
  X(scale, mo_bench_scale, "time and memory of chains, trees, carpets against N")                \
  X(periodic, mo_bench_periodic, "cycle, shoot, anderson and auto on every scene of problems/")

typedef struct bench_entry {
  const char *word;
  int (*fn)(bench_ctx *B, mo_error *err);
} bench_entry;

static const bench_entry benches[] = {
#define MO_BENCH_ENTRY(word, fn, what) {#word, fn},
    MO_BENCH_LIST(MO_BENCH_ENTRY) MO_BENCH_LONG_LIST(MO_BENCH_ENTRY)
#undef MO_BENCH_ENTRY
};

#define NBENCH ((int)(sizeof benches / sizeof benches[0]))
#define MO_BENCH_ONE(word, fn, what) +1
#define NBENCH_BARE (0 MO_BENCH_LIST(MO_BENCH_ONE)) /* the entries of MO_BENCH_LIST come first */
#define BENCH_RUNS 7 /* repetitions for the medians by default (process: its own) */

/* --against (at argv[at]) must name a program to run: exit 2 before anything is written, else -1. */
static int check_against(const mo_command *cmd, const char *path, int at) {
  struct stat st;
  const char *why = stat(path, &st) != 0 ? strerror(errno) : !S_ISREG(st.st_mode) ? "not a regular file"
                                          : access(path, X_OK) != 0                ? "not executable"
                                                                                   : NULL;
  if (!why) return -1;
  mo_shown_path_buf pb;
  fprintf(stderr, "morpho %s: argv[%d]: --against: %s: %s, expected an executable morpho build\n", cmd->name, at,
          mo_shown_path(path, &pb), why);
  return 2;
}

/* The benchmarks asked for (one by its word, search, or all of the bare list) into B->out. */
static int bench_run(bench_ctx B, int which, int search) {
  mo_error err;
  int st = mo_check_out_dir(B.out, "--out", &err);
  if (st != MO_OK) {
    fprintf(stderr, "morpho bench: %s\n", err.msg);
    return 2;
  }
  if ((st = mo_mkdirs(B.out, &err)) != MO_OK) {
    fprintf(stderr, "morpho bench: %s\n", err.msg);
    return 1;
  }
  if (search) {
    st = mo_bench_search(&B, &err);
    if (st == MO_OK) printf("wrote %s/search.md\n", B.out);
    mo_sb_free(&B.md);
    if (st != MO_OK) fprintf(stderr, "morpho bench: %s\n", err.msg);
    return st == MO_OK ? 0 : mo_cli_exit_code(st);
  }
  mo_console con;
  mo_hooks hooks = mo_console_print(&con, 0); /* the benchmarks do not watch the interrupt flag: Ctrl-C ends them */
  mo_ticker tick;
  mo_ticker_start(&tick);
  mo_sb_printf(&B.md, "# morpho bench\n\nWall times on this machine; they vary between runs and machines.\n\n");
  for (int i = 0, k = 0; st == MO_OK && i < NBENCH; ++i) {
    if (which >= 0 ? which != i : i >= NBENCH_BARE) continue;
    mo_console_part(&hooks, &tick, "bench", k++, which >= 0 ? 1 : NBENCH_BARE, benches[i].word);
    st = benches[i].fn(&B, &err);
  }
  if (st == MO_OK) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s.md", B.out, which < 0 ? "BENCH" : benches[which].word);
    st = mo_write_file(path, mo_sb_str(&B.md), B.md.n, &err);
    if (st == MO_OK) printf("wrote %s\n", path);
  }
  mo_sb_free(&B.md);
  if (st != MO_OK) {
    fprintf(stderr, "morpho bench: %s\n", err.msg);
    return mo_cli_exit_code(st);
  }
  return 0;
}

int mo_cmd_bench(int argc, char **argv) {
  if (argc >= 1 && !strcmp(argv[0], "precision")) return mo_bench_precision(argc - 1, argv + 1);
  int which = -1, search = argc >= 1 && !strcmp(argv[0], "search"); /* one benchmark named by its word, or all */
  if (search) {
    argc--;
    argv++;
  }
  for (int i = 0; argc >= 1 && i < NBENCH; ++i)
    if (!strcmp(argv[0], benches[i].word)) which = i;
  if (which >= 0) {
    argc--;
    argv++;
  }
  bench_ctx B;
  memset(&B, 0, sizeof B);
  B.problems = "problems";
  static const char default_out[] = "results/bench";
  B.out = default_out;
  B.runs = -1; /* the default below */
  const char *phases = NULL, *point = NULL;
  const mo_opt opts[] = {
      {"--problems", MO_OPT_STRING, &B.problems, "DIR", "scenes (default problems)", 0, 0, NULL, NULL},
      {"--out", MO_OPT_STRING, &B.out, "DIR", "output folder (default results/bench)", 0, 0, NULL, NULL},
      {"--runs", MO_OPT_INT, &B.runs, "N", "repetitions for medians (default 7; process: 11)", 1, 1000, NULL, NULL},
      {"--against", MO_OPT_STRING, &B.against, "BINARY", "process: also time this morpho build (one with bench process), in turn", 0, 0,
       NULL, NULL},
      {"--quick", MO_OPT_FLAG, &B.quick, NULL, "search: 2 seeds (default 3)", 0, 0, NULL, NULL},
      {"--seeds", MO_OPT_INT, &B.seeds, "N", "search: seeds 1..N", 1, 16, NULL, NULL},
      {"--assemble", MO_OPT_FLAG, &B.assemble_only, NULL, "search: only rebuild search.md from the last tables", 0, 0, NULL,
       NULL},
      {"--problem", MO_OPT_STRING, &B.only, "NAME", "search: only this problem (search.md keeps the others' last results)", 0,
       0, NULL, NULL},
      {"--phases", MO_OPT_STRING, &phases, "SCENE", "process: time the phases of one simulate of SCENE here and print them (with --out DIR for its outputs)",
       0, 0, NULL, NULL},
      {"--max-n", MO_OPT_INT, &B.max_n, "N", "scale: largest N (default 10000; e.g. 1024 for a quick run)", 1, 1000000, NULL, NULL},
      {"--crossover", MO_OPT_FLAG, &B.crossover, NULL, "scale: CPU time per step of dense, band and sparse on chains and trees of 4-256",
       0, 0, NULL, NULL},
      {"--point", MO_OPT_STRING, &point, "FAMILY:N", "scale: run one point here and print it as a CSV line (FAMILY:N[:SOLVER][:thread], thread: with the analysis thread)", 0, 0, NULL, NULL},
  };
  char name[64]; /* "bench scale": the command its messages name */
  snprintf(name, sizeof name, "bench%s%s", which >= 0 || search ? " " : "", search ? "search" : which >= 0 ? benches[which].word : "");
  const mo_command cmd = {name, NULL, 0, NULL,
                          "Timings (nothing here is asserted by the tests): morpho bench [WORD] [options]\n"
                          "with WORD one of"
#define MO_BENCH_HELP(word, fn, what) " " #word " (" what "),"
                          MO_BENCH_LIST(MO_BENCH_HELP) MO_BENCH_LONG_LIST(MO_BENCH_HELP)
#undef MO_BENCH_HELP
                          " search (search strategies at one budget) or precision\n(morpho bench precision --help).  "
                          "Without a word: all but scale, periodic, search and precision.\n"
                          "Writes CSV files and a markdown summary into DIR.",
                          opts, (int)(sizeof opts / sizeof opts[0]), which >= 0 || search ? 3 : 2};
  int rc = mo_args_take(&cmd, argc, argv);
  if (rc >= 0) return rc;
  if (phases && B.out == default_out) { /* its simulate's outputs must not land among the results */
    int at = 0;
    for (int i = 0; i < argc; ++i)
      if (!strcmp(argv[i], "--phases")) at = cmd.offset + i;
    fprintf(stderr, "morpho %s: argv[%d]: --phases: no --out given, expected --out DIR for the simulate's outputs\n", cmd.name, at);
    return 2;
  }
  if (B.against && (rc = check_against(&cmd, B.against, mo_args_position(&cmd, argc, argv, "--against"))) >= 0) return rc;
  if (phases) return mo_bench_process_phases(phases, B.out);
  if (point) return mo_bench_scale_point(point);
  B.runs_given = B.runs > 0;
  if (!B.runs_given) B.runs = BENCH_RUNS;
  return bench_run(B, which, search);
}
