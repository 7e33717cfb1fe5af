/*
 * cli/bench/bench.h: `morpho bench`, timings (never asserted in tests).
 *
 *   morpho bench [scenes | optimizer]     (both without a word)
 *     scenes     wall time of simulating each paper scene (median of --runs
 *                runs) and per simulated cycle
 *     optimizer  simulations per second on configuration 4, wall time of the
 *                Figure S5 sweep on 1 and 2 threads, and the speed-up of 2
 *                threads over 1 on one multistart search
 *     nvector    solver time with morpho's vector operations and with
 *                SUNDIALS' serial ones, in turn (cli/bench/nvector.c)
 *   morpho bench precision SCENE.json    work-precision chart (lab/precision.h)
 * Results go to stdout and to results/bench/ (CSV and a markdown table).
 * Each benchmark is one file here; adding one is a file and a line in the
 * list of bench.c.
 */
#ifndef MORPHO_CLI_BENCH_H
#define MORPHO_CLI_BENCH_H

#include "base/error.h"
#include "base/strbuf.h"

/** What every benchmark gets: the options and the markdown summary it adds to. */
typedef struct bench_ctx {
  const char *problems, *out;
  int runs;
  mo_strbuf md;
} bench_ctx;

/** Median of n values (sorts a copy; n >= 1). */
double mo_median(const double *x, int n);

/** `morpho bench nvector`: morpho's vector operations against SUNDIALS' serial ones. */
int mo_bench_nvector(bench_ctx *B, mo_error *err);

/** `morpho bench precision ARGS`; returns the exit status. */
int mo_bench_precision(int argc, char **argv);

#endif
