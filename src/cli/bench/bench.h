/*
 * cli/bench/bench.h: `morpho bench`, timings (never asserted in tests).
 *
 *   morpho bench [scenes | optimizer | process]     (all without a word)
 *     scenes     wall time of simulating each paper scene (median of --runs
 *                runs) and per simulated cycle
 *     optimizer  simulations per second on configuration 4, wall time of the
 *                Figure S5 sweep on 1 and 2 threads, and the speed-up of 2
 *                threads over 1 on one multistart search
 *     process    the whole `morpho simulate` process on each paper scene
 *                against the solver time its summary reports, with the
 *                phases of a run (cli/bench/process.c); --against BINARY
 *                times another build of the tool in turn with this one
 *     nvector    solver time with morpho's vector operations and with
 *                SUNDIALS' serial ones, in turn (cli/bench/nvector.c)
 *     search     search strategies at one budget of evaluations: best so far
 *                against evaluations over seeds, gap to the best known
 *                (cli/bench/search.c; not run by a bare `morpho bench`)
 *   morpho bench precision SCENE.json    work-precision chart (lab/precision.h)
 * Results go to stdout and to results/bench/ (CSV and a markdown table).
 * Each benchmark is one file here; adding one is a file and a line in the
 * list of bench.c.
 */
#ifndef MORPHO_CLI_BENCH_H
#define MORPHO_CLI_BENCH_H

#include "base/error.h"
#include "base/strbuf.h"

/** The options of a bench run, and the markdown it collects. */
typedef struct bench_ctx {
  const char *problems, *out;
  const char *against; /**< process: another morpho binary to time in turn, or NULL */
  int runs, runs_given; /**< repetitions; whether --runs gave them (else each bench's default) */
  int quick;            /**< --quick: fewer repetitions or seeds */
  int seeds;            /**< search: seeds (0: the default) */
  const char *only;     /**< search: one problem (NULL: all three) */
  int assemble_only;    /**< search: only rebuild search.md from the problems' last tables */
  mo_strbuf md;
} bench_ctx;

/** The paper's scenes (problems/<name>.json), in the order of the tables. */
extern const char *const mo_paper_scenes[];
extern const int mo_paper_scene_count;

/** Median of n values (sorts a copy; n >= 1). */
double mo_median(const double *x, int n);

/** `morpho bench process`: the whole command against the solver, into B->out/process.csv and B->md. */
int mo_bench_process(bench_ctx *B, mo_error *err);

/**
 * `morpho bench process --phases SCENE --out DIR`: one simulate of SCENE
 * in this process with its phases timed, printed as one CSV line (s):
 * load, compile, solve, analysis, format, write.  Returns the exit status.
 */
int mo_bench_process_phases(const char *scene, const char *out);

/** `morpho bench nvector`: morpho's vector operations against SUNDIALS' serial ones. */
int mo_bench_nvector(bench_ctx *B, mo_error *err);

/** `morpho bench search`: strategies compared at one budget (cli/bench/search.c), into B->out/search.md. */
int mo_bench_search(bench_ctx *B, mo_error *err);

/** `morpho bench precision ARGS`; returns the exit status. */
int mo_bench_precision(int argc, char **argv);

#endif
