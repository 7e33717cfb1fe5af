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
 *     scale      chains, trees and carpets of N = 16 ... 10^4 actuators:
 *                time and memory against N (cli/bench/scale.c); not in a
 *                bare `morpho bench` (it takes many minutes)
 *     dist       the task executor's and the journal's cost per task; under
 *                `mpirun -n K`, with the messages between ranks
 *     fidelity   "model": "auto" against simulating the level it chooses
 *                (cli/bench/fidelity.c)
 *     search     search strategies at one budget of evaluations: best so far
 *                against evaluations over seeds, gap to the best known
 *                (cli/bench/search.c; not run by a bare `morpho bench`)
 *     periodic   cycle, shoot, anderson and auto on every scene of problems/: cycles,
 *                cycle-equivalents, wall time, the difference of the results
 *                (cli/bench/periodic.c; not in a bare `morpho bench`)
 *   morpho bench precision SCENE.json    work-precision chart (lab/precision.h)
 * Results go to stdout and to results/bench/ (CSV and a markdown table).
 * Each benchmark is one file here; adding one is a file and a line in the
 * list of bench.c.
 */
#ifndef MORPHO_CLI_BENCH_H
#define MORPHO_CLI_BENCH_H

#include "base/error.h"
#include "base/strbuf.h"
#include "run/fidelity.h"

/** The options of a bench run, and the markdown it collects. */
typedef struct bench_ctx {
  const char *problems, *out;
  const char *against; /**< process: another morpho binary to time in turn, or NULL */
  int runs, runs_given; /**< repetitions; whether --runs gave them (else each bench's default) */
  int max_n;            /**< scale: largest N (0: all) */
  int crossover;        /**< scale: measure the linear solvers' crossovers instead */
  int quick;            /**< --quick: fewer repetitions or seeds */
  int seeds;            /**< search: seeds (0: the default) */
  const char *only;     /**< search: one problem (NULL: all three) */
  int assemble_only;    /**< search: only rebuild search.md from the problems' last tables */
  mo_strbuf md;
} bench_ctx;

/** The paper's scenes (problems/<name>.json), in the order of the tables. */
extern const char *const mo_paper_scenes[];
extern const int mo_paper_scene_count;

/** The running tool, for benchmarks that spawn it. */
#define MO_BENCH_SELF_EXE "/proc/self/exe"

/** What one child process cost. */
typedef struct mo_spawn_cost {
  double wall;  /**< spawn to exit, s */
  double cpu;   /**< its user + system time, s */
  long minflt;  /**< its minor page faults (pages it touched first) */
} mo_spawn_cost;

/**
 * Run argv (argv[0] a path) with its stdout to the file at out_path (or
 * /dev/null), wait, and fill *cost.  A start failure or a non-zero exit is
 * an error.
 */
int mo_bench_spawn(char *const *argv, const char *out_path, mo_spawn_cost *cost, mo_error *err);

/** Median of n values (sorts a copy; n >= 1). */
double mo_median(const double *x, int n);

/** `morpho bench periodic`: cycle, shoot, anderson and auto on every scene of B->problems, into B->out/periodic.csv and B->md. */
int mo_bench_periodic(bench_ctx *B, mo_error *err);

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
/** dist: the executor's cost per task, with and without a journal (cli/bench/dist.c). */
int mo_bench_dist(bench_ctx *B, mo_error *err);

/** `morpho bench scale`: chains, trees and carpets of N actuators, one child process per point (cli/bench/scale.c). */
int mo_bench_scale(bench_ctx *B, mo_error *err);

/** `morpho bench scale --point FAMILY:N[:SOLVER]`: one point here, printed as a CSV line; the exit status. */
int mo_bench_scale_point(const char *spec);

/** `morpho bench fidelity`: "model": "auto" against its level alone (cli/bench/fidelity.c). */
int mo_bench_fidelity(bench_ctx *B, mo_error *err);

/* X(scene): the scenes of the fidelity cost table (problems/<scene>.json) */
#define MO_FID_COST_SCENES(X)                                                                               \
  X(fig3-config1) X(fig3-config2) X(fig3-config3) X(fig3-config4) X(fig4-metachrony) X(figS5-fine)          \
  X(figS5-sweep) X(figS5-sweep-2d) X(opt-metachrony-phase) X(opt-metachrony-phase-waveform)                 \
  X(opt-waveform-area) X(opt-waveform-flow) X(stiff-chain)
#define MO_FID_COST_MAX 32
extern const char *const mo_fid_cost_scenes[];
extern const int mo_fid_cost_scene_count;

/** One scene's row of the fidelity cost table. */
typedef struct mo_fid_cost {
  char scene[64];
  int runs;             /**< timed pairs */
  int ladder;           /**< the full ladder's level */
  double ladder_wall_s; /**< its summed solver time */
  mo_fid_auto a;        /**< the indicator choice */
  int auto_level;       /**< the level auto ran at in the timed runs */
  double t_auto, t_fixed, ratio; /**< medians: auto, the ladder's level alone, auto / level over pairs */
} mo_fid_cost;

/** Measure one scene of problems/ (runs timed pairs). */
int mo_fid_cost_measure(const char *problems, const char *scene, int runs, mo_fid_cost *c, mo_error *err);

/** The markdown table of n rows. */
void mo_fid_cost_table(const mo_fid_cost *c, int n, mo_strbuf *md);

/** `morpho bench search`: strategies compared at one budget (cli/bench/search.c), into B->out/search.md. */
int mo_bench_search(bench_ctx *B, mo_error *err);

/** `morpho bench precision ARGS`; returns the exit status. */
int mo_bench_precision(int argc, char **argv);

#endif
